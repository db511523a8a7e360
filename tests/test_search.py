"""Chapter 3's object-search setting over several houses (`MultiSearchTask`, for chapter 5.4.2): the
stacked tables, the rows the inputs look up, a flat learner and its test policy on two houses."""
import numpy as np
import pytest

from vgpl_edu.agents.search import MultiSearchTask, SearchInputs, SearchTables, SearchTask
from vgpl_edu.world.catalog import label_of
from vgpl_edu.world.generate import generate_house


@pytest.fixture(scope="module")
def two_rooms():
    rooms = [generate_house(s, preset="single_room", room_types=(kind,)) for s, kind in ((2, "living_room"),
                                                                                          (7, "kitchen"))]
    tasks = []
    for room in rooms:
        probe = SearchTask(room, tuple(room.categories))
        tasks.append(SearchTask(room, tuple(probe.context.searchable[:3]), max_steps=60))
    return MultiSearchTask(tuple(tasks))


def test_the_tables_stack_house_after_house_over_the_union_of_categories(two_rooms):
    first, second = (t.tables for t in two_rooms.tasks)
    both = two_rooms.tables
    assert both.categories == tuple(sorted(set(first.categories) | set(second.categories), key=label_of))
    assert both.pose_offset.tolist() == [0, len(first.depth)] and len(both.depth) == len(first.depth) + len(second.depth)
    for h, t in enumerate((first, second)):
        rows = slice(both.pose_offset[h], both.pose_offset[h] + len(t.depth))
        assert np.array_equal(both.depth[rows], t.depth)
        for c in both.categories:
            stacked = both.channels[rows, both.channel(c)]
            assert np.array_equal(stacked, t.channels[:, t.channel(c)] if c in t.categories else np.zeros_like(stacked))
    # the lookups the agents make gather what the dense table (zeros where a house lacks a category) holds
    dense = np.zeros(both.channels.shape, np.float32)
    for h, t in enumerate((first, second)):
        for c in t.categories:
            dense[both.pose_offset[h]:both.pose_offset[h] + len(t.depth), both.channel(c)] = t.channels[:, t.channel(c)]
    rng = np.random.default_rng(0)
    rows = rng.integers(len(both.depth), size=(5, 4))
    cols = rng.integers(len(both.categories), size=5)
    assert np.array_equal(both.channels[rows], dense[rows]) and np.array_equal(np.asarray(both.channels), dense)
    assert np.array_equal(both.channels[rows, cols[:, None]], dense[rows, cols[:, None]])
    info = {"house": np.array([0, 1, 1]), "pose_id": np.array([5, 0, 9])}
    assert both.rows(info).tolist() == [5, len(first.depth), len(first.depth) + 9]
    assert first.rows({"pose_id": np.array([3])}).tolist() == [3]  # one house: the pose ids themselves
    with pytest.raises(ValueError, match="one image size"):
        SearchTables.stack([first, SearchTask(two_rooms.tasks[1].house, two_rooms.tasks[1].targets, size=5).tables])


def test_the_env_and_the_inputs_follow_each_episode_into_its_house(two_rooms):
    env = two_rooms.env(6)
    obs, info = env.reset(seed=0)
    inputs = SearchInputs(6, two_rooms.tables)
    inputs.start(np.arange(6), two_rooms.tables.rows(info), obs["target"])
    for _ in range(70):  # past the 60-step cap: every env ends at least one episode
        obs, _, _, _, info = env.step(np.random.default_rng(0).integers(6, size=6))
        state = inputs.step(obs, info)
        assert np.array_equal(inputs.state()["poses"][:, -1], two_rooms.tables.rows(info))
        assert state["poses"].max() < len(two_rooms.tables.depth)
    env.close()
    tests = two_rooms.test_tasks(4, seed=3)
    assert [t["house"] for t in tests] == [0] * 4 + [1] * 4
    assert tests[4:] == [{"house": 1, **t} for t in two_rooms.tasks[1].test_tasks(4, 4)]


class _CountingEnv:
    """A vector env that keeps what its episodes did: each ended episode's (env, steps, success) and
    the steps of the episodes still running."""

    def __init__(self, env):
        self.env, self.ended, self.running = env, [], None

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self.running = info["steps"].copy()
        return obs, info

    def step(self, actions):
        obs, reward, terminated, truncated, info = self.env.step(actions)
        for i in np.flatnonzero(terminated | truncated):
            self.ended.append((int(i), int(info["final_info"]["steps"][i]), bool(terminated[i])))
        self.running = info["steps"].copy()
        return obs, reward, terminated, truncated, info

    def __getattr__(self, name):
        return getattr(self.env, name)


def test_a_flat_learner_trains_and_tests_on_two_houses(two_rooms, monkeypatch):
    from vgpl_edu.agents.common import TrainConfig
    from vgpl_edu.agents.flat import train_dqn
    from vgpl_edu.agents.search import FlatPolicy
    from vgpl_edu.evaluation import evaluate

    made, env_of = [], MultiSearchTask.env

    def counting_env(self, *args, **kwargs):
        made.append(_CountingEnv(env_of(self, *args, **kwargs)))
        return made[-1]

    with monkeypatch.context() as m:
        m.setattr(MultiSearchTask, "env", counting_env)
        nets, record = train_dqn(two_rooms, TrainConfig(steps=640, num_envs=8, learning_starts=64, seed=0))
    assert nets["net"].trunk.reduce.in_channels == len(two_rooms.tables.categories)
    (env,) = made
    # 640 steps on 8 envs: 80 per env, and each env's ended episodes and its running one take all 80;
    # the 60-step cap ends at least one episode per env, a truncated one after exactly 60 steps
    for i in range(8):
        assert sum(steps for j, steps, _ in env.ended if j == i) + env.running[i] == 80
        assert any(j == i for j, _, _ in env.ended)
    assert all(steps == 60 for _, steps, success in env.ended if not success)
    assert all(1 <= steps <= 60 for _, steps, _ in env.ended)
    assert record["episodes"] == len(env.ended) >= 8  # every ended episode counted, successes and failures
    tests = two_rooms.test_tasks(3, seed=0)
    env = two_rooms.env(len(tests))
    result = evaluate(FlatPolicy(two_rooms, nets["net"], seed=0), env, len(tests), seed=0, tasks=tests, progress=False)
    env.close()
    assert {r.house for r in result.records} == {0, 1} and all(r.steps <= 60 for r in result.records)


def test_bad_sets_are_refused(two_rooms):
    a, b = two_rooms.tasks
    with pytest.raises(ValueError, match="one SearchTask per house"):
        MultiSearchTask(())
    with pytest.raises(ValueError, match="must share max_steps"):
        MultiSearchTask((a, SearchTask(b.house, b.targets, max_steps=61)))
    with pytest.raises(ValueError, match="appears twice"):
        MultiSearchTask((a, a))
