"""The playback helpers of notebooks 01 and 02 (issue 16): a Table 2.1 test episode and a Figure 3.3
run as `vgpl_edu.playback` records, with the chapter's reward, Phi, the goal test and the options."""
from __future__ import annotations

import numpy as np
import pytest

from vgpl_edu.agents.a2c import A2CConfig, search_env
from vgpl_edu.agents.baselines import RandomPolicy
from vgpl_edu.envs.object_search import ObjectSearchEnv
from vgpl_edu.envs.records import EpisodeRecord
from vgpl_edu.evaluation import EvaluationResult
from vgpl_edu.experiments import hiem as exp_hiem
from vgpl_edu.experiments import reward_from_vision as table21
from vgpl_edu.playback import HouseMap
from vgpl_edu.rewards import reward_sequence
from vgpl_edu.vision.dataset import house_from_key
from vgpl_edu.vision.search_scene import GRID, SearchScene
from vgpl_edu.world.catalog import label_of


def _shortest_path(lattice, dist: np.ndarray, start: int) -> list[int]:
    """Pose ids from `start` down the distances to a goal (dist 0), one action at a time."""
    path = [int(start)]
    while dist[path[-1]] > 0:
        nxt = lattice.next_pose[path[-1]]
        path.append(int(nxt[np.argmin(dist[nxt])]))
    return path


def _record(path: list[int], target: str, success: bool, house: int = 0, episode: int = 0) -> EpisodeRecord:
    return EpisodeRecord(episode=episode, seed=0, target=target, success=success, steps=len(path) - 1, min_steps=0,
                         total_reward=0.0, discounted_reward=0.0, path=list(path), house=house)


# ---------------------------------------------------------------- chapter 2 (Table 2.1)
@pytest.fixture(scope="module")
def scene_2_1():
    """Table 2.1's first scene and target, with made-up detector outputs: the box area is the true
    visible area plus a false box at some poses where the target is out of view."""
    key = next(iter(table21.SCENARIOS["1obj-1scene"]))
    target = table21.SCENARIOS["1obj-1scene"][key][0]
    house = house_from_key(key)
    env = ObjectSearchEnv(house, target=target, action_set="search8", backend="tabulated", observation=("depth10",))
    n, rng = len(env.lattice), np.random.default_rng(0)
    true_area = env.ctx.table.areas[:, label_of(target)].astype(np.float32)
    areas = np.where((true_area == 0) & (rng.random(n) < 0.2), rng.integers(20, 200, n), true_area).astype(np.float32)
    scene = SearchScene(name=key, house=house, targets=(target,), view_features=np.zeros((n, 4), np.float32),
                        target_features=np.zeros((1, 4), np.float32), presence=(areas > 0)[None].astype(np.float32),
                        location=np.zeros((1, n, GRID * GRID), np.float32), areas=areas[None],
                        goal_area=np.array([np.sort(true_area)[-5]], np.float32),
                        image_pixels=env.camera.width * env.camera.height)
    return scene, env


def test_shown_episode_is_the_first_solved_else_zero():
    recs = [_record([0, 1], "tv", s, episode=i) for i, s in enumerate((False, False, True, True))]
    assert table21.shown_episode(EvaluationResult(recs)) == 2
    assert table21.shown_episode(EvaluationResult(recs[:2])) == 0


def test_episode_records_rewards_are_the_training_envs_ours(scene_2_1):
    """A random walk in the batched training env with reward "ours": its rewards step by step equal
    the ones `episode_records` rebuilds from the pose ids, and so do the poses and the goal test."""
    scene, _ = scene_2_1
    env = search_env([scene], num_envs=1, reward="ours", max_steps=60, autoreset_mode="next_step")
    obs, info = env.reset(seed=4)
    policy = RandomPolicy.for_env(env, seed=1)
    path, rewards, success = [int(info["pose_id"][0])], [], False
    for _ in range(60):
        obs, r, term, trunc, info = env.step(policy(obs, info))
        path.append(int(info["pose_id"][0]))
        rewards.append(float(r[0]))
        if term[0] or trunc[0]:
            success = bool(term[0])
            break
    env.close()
    recs = table21.episode_records([scene], _record(path, scene.targets[0], success))
    assert [r.t for r in recs] == list(range(len(path))) and [r.where for r in recs] == path
    assert recs[0].reward == 0.0 and recs[0].action is None
    np.testing.assert_allclose([r.reward for r in recs[1:]], rewards, rtol=1e-6, atol=1e-9)
    assert any(r > 0 for r in rewards), "the walk should earn some reward, or the test checks nothing"
    assert recs[-1].success == success
    assert isinstance(recs[0].map, HouseMap) and recs[0].map.target == scene.targets[0]


def test_episode_records_along_a_shortest_path_reach_the_goal(scene_2_1):
    scene, env = scene_2_1
    target = scene.targets[0]
    goals, is_goal, dist = env.ctx.goals(target)
    start = int(env.ctx.start_poses(target)[0])
    path = _shortest_path(env.lattice, dist, start)
    recs = table21.episode_records([scene], _record(path, target, True))
    assert recs[-1].success and not recs[0].success
    assert [r.success for r in recs] == [bool(is_goal[p]) for p in path]
    # Phi is the target's true share of the view, from the same table the goal test reads
    share = env.ctx.table.areas[path, label_of(target)] / scene.image_pixels
    np.testing.assert_allclose([r.phi for r in recs], share, atol=1e-6)
    assert set(recs[0].map.goals) == set(int(g) for g in goals)
    # the rewards of another reward function, and none
    k = A2CConfig.k / scene.image_pixels
    rf2 = table21.episode_records([scene], _record(path, target, True), reward="RF2")
    assert [r.reward for r in rf2[1:]] == pytest.approx(reward_sequence("RF2", scene.areas[0][path], k)[1:])
    rf1 = table21.episode_records([scene], _record(path, target, True), reward="RF1")
    assert rf1[-1].reward == 10.0 and all(r.reward == pytest.approx(-0.01) for r in rf1[1:-1])
    none = table21.episode_records([scene], _record(path, target, True), reward=None)
    assert all(r.reward is None for r in none[1:]) and "r=" not in none[-1].caption()  # no reward shown


def test_episode_records_max_steps_cuts_path_and_rewards(scene_2_1):
    scene, env = scene_2_1
    target = scene.targets[0]
    path = _shortest_path(env.lattice, env.ctx.goals(target)[2], int(env.ctx.start_poses(target)[3]))
    assert len(path) > 4
    full = table21.episode_records([scene], _record(path, target, True))
    cut = table21.episode_records([scene], _record(path, target, True), max_steps=3)
    assert len(cut) == 4 and [r.where for r in cut] == path[:4]
    assert [r.reward for r in cut] == [r.reward for r in full[:4]]
    assert len(table21.episode_records([scene], _record(path, target, True), max_steps=0)) == 1
    assert len(table21.episode_records([scene], _record(path, target, True), max_steps=10_000)) == len(path)


def test_episode_records_refuses_a_record_of_another_scene(scene_2_1):
    scene, _ = scene_2_1
    with pytest.raises(ValueError, match="scene index"):
        table21.episode_records([scene], _record([0, 1], scene.targets[0], False, house=1))
    other = next(c for c in ("sofa", "bed", "fridge", "armchair", "tv") if c != scene.targets[0])
    with pytest.raises(ValueError, match="not a target"):
        table21.episode_records([scene], _record([0, 1], other, False))
    with pytest.raises(ValueError, match="max_steps"):
        table21.episode_records([scene], _record([0, 1], scene.targets[0], False), max_steps=-1)


# ---------------------------------------------------------------- chapter 3 (Figure 3.3)
@pytest.fixture(scope="module")
def tv_path():
    ctx = exp_hiem.search_task(exp_hiem.HOUSE_3_1).context
    _, _, dist = ctx.goals("tv")
    starts = ctx.start_poses("tv")
    start = int(starts[np.argmax(dist[starts])])  # a far start: a long path
    return ctx, _shortest_path(ctx.lattice, dist, start)


def test_hiem_episode_records_carry_the_option_of_each_action(tv_path):
    ctx, path = tv_path
    n = len(path) - 1
    options = ["approach sofa (proxy)" if t < n // 2 else "approach tv (extrinsic)" for t in range(n)]
    recs = exp_hiem.episode_records(path, options, "tv")
    assert len(recs) == len(path) and [r.where for r in recs] == path
    # record t >= 1 carries the option that chose action t (the one that led there); the start the first
    assert recs[0].option == options[0] and [r.option for r in recs[1:]] == options
    assert "option: approach sofa (proxy)" in recs[1].detail()
    # the env's extrinsic reward: 1 at the goal pose that ends the episode, 0 before it
    _, is_goal, _ = ctx.goals("tv")
    assert [r.success for r in recs] == [bool(is_goal[p]) for p in path] and recs[-1].success
    assert [r.reward for r in recs] == [0.0] * n + [1.0]
    assert recs[0].phi == pytest.approx(ctx.table.areas[path[0], label_of("tv")] / (ctx.camera.width * ctx.camera.height))
    assert recs[-1].phi > 0


def test_hiem_episode_records_flat_policy_and_max_steps(tv_path):
    _, path = tv_path
    flat = exp_hiem.episode_records(path, None, "tv")
    assert all(r.option is None for r in flat) and flat[0].detail() == ""
    options = [f"option {t}" for t in range(len(path) - 1)]
    cut = exp_hiem.episode_records(path, options, "tv", max_steps=2)
    assert [r.where for r in cut] == path[:3] and [r.option for r in cut] == ["option 0", "option 0", "option 1"]
    assert [r.reward for r in cut] == [0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="one label per action"):
        exp_hiem.episode_records(path, options[:-1], "tv")
    with pytest.raises(ValueError, match="empty path"):
        exp_hiem.episode_records([], None, "tv")
