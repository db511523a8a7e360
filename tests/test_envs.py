"""Environment conformance (Minigrid's test_envs.py), backends, rewards, wrappers, bad input."""
from __future__ import annotations

import json
import re
import types
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import vgpl_edu.envs
from vgpl_edu.agents.baselines import OraclePolicy
from vgpl_edu.budget import get_budget
from vgpl_edu.envs import HistoryStack, ObjectApproachEnv, ObjectSearchEnv, Resize10
from vgpl_edu.registration import registered_ids
from vgpl_edu.envs.observations import OBSERVATION_KEYS
from vgpl_edu.world import CATEGORY_NAMES, House, PlacedObject, generate_house
from vgpl_edu.world.layout import ROBOT_RADIUS

# The one-room house of conftest (seed 0) is a bathroom; tests name its objects.
ROOM_OBJECTS = ("toilet", "bathroom_sink", "trash_can")

# the house envs among gymnasium's registered vgpl/ ids (Minigrid's pattern: no hand-kept list)
ENV_IDS = tuple(i for i in registered_ids() if gym.spec(i).entry_point.startswith("vgpl_edu.envs.object_search:"))

INFO_KEYS = {"pose", "pose_id", "target", "visible", "target_area", "target_box", "phi", "min_steps",
             "is_success", "collided", "steps"}


@pytest.fixture(scope="module")
def make(single_house):
    """gym.make on the one-room house (its world context is built once and cached)."""
    def _make(env_id: str = "vgpl/ObjectSearch-v0", **kwargs):
        kwargs.setdefault("house", single_house)
        return gym.make(env_id, **kwargs)
    return _make


def assert_same_obs(a: dict, b: dict, where=""):
    assert a.keys() == b.keys(), where
    for k in a:
        assert a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k]), (where, k)


def rollout(env, seed: int, steps: int, actions=None):
    """Observations, rewards, flags and infos of a seeded rollout (resets when an episode ends)."""
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [(obs, 0.0, False, False, info)]
    for t in range(steps):
        a = env.action_space.sample() if actions is None else actions[t]
        obs, r, term, trunc, info = env.step(a)
        out.append((obs, r, term, trunc, info))
        if term or trunc:
            obs, info = env.reset()
            out.append((obs, 0.0, False, False, info))
    return out


# ---------------------------------------------------------------------------- conformance
def test_the_one_room_house(single_house):
    assert single_house.categories == ROOM_OBJECTS and "bed" not in single_house.categories


def test_registered_ids():
    assert set(ENV_IDS) == {"vgpl/ObjectSearch-v0", "vgpl/ObjectApproach-v0"} == set(vgpl_edu.envs.ENV_IDS)
    assert "vgpl/GoalGrid-v0" in registered_ids()
    for env_id in registered_ids():
        assert gym.spec(env_id).vector_entry_point is not None  # make_vec gives the batched env
    assert vgpl_edu.envs.ObjectApproachEnv is ObjectApproachEnv


def test_the_package_import_registers_every_env_and_stays_light():
    """`import vgpl_edu` alone is enough for gym.make (as with minigrid), and it loads neither
    the world (pymunk) nor torch: the entry points are strings."""
    import subprocess
    import sys

    code = ("import sys, vgpl_edu, gymnasium as gym; heavy = [m for m in ('pymunk', 'torch', 'vgpl_edu.envs') "
            "if m in sys.modules]; env = gym.make('vgpl/GoalGrid-v0'); env.reset(seed=0); print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr


def test_extra_observations(make, single_house):
    """Caller-given per-pose tables served as observation keys, per pose or per target and pose."""
    env = make(backend="tabulated", observation=("depth10",))
    P = len(env.unwrapped.lattice)
    feats = np.arange(P * 3, dtype=np.float32).reshape(P, 3)
    per_target = {t: np.full((P, 2), i, np.int64) for i, t in enumerate(ROOM_OBJECTS)}
    for backend in ("tabulated", "live"):
        env = make(backend=backend, observation=(), extra_observations={"features": feats, "which": per_target})
        obs, info = env.reset(seed=2, options={"target": "trash_can"})
        assert set(obs) == {"features", "which", "target"} and env.observation_space.contains(obs)
        assert obs["features"].tolist() == feats[info["pose_id"]].tolist() and obs["which"].tolist() == [2, 2]
        obs, *_, info = env.step(0)
        assert obs["features"].tolist() == feats[info["pose_id"]].tolist()
    with pytest.raises(ValueError, match="one row per lattice pose"):
        make(extra_observations={"features": feats[:-1]})
    with pytest.raises(ValueError, match="lacks 'toilet'"):
        make(extra_observations={"which": {"trash_can": per_target["trash_can"]}})
    with pytest.raises(ValueError, match="must be a new name"):
        make(extra_observations={"depth10": feats})
    with pytest.raises(ValueError, match="at least one"):
        make(observation=())


@pytest.mark.parametrize("backend", ["live", "tabulated"])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_check_env(env_id, backend, make):
    env = make(env_id, backend=backend)
    assert isinstance(env.unwrapped, ObjectApproachEnv if "Approach" in env_id else ObjectSearchEnv)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    env.close()


@pytest.mark.parametrize("backend", ["live", "tabulated"])
def test_check_env_all_keys_search8_target_image(backend, make):
    env = make(backend=backend, action_set="search8", observation=OBSERVATION_KEYS, target_as="image")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert set(obs) == set(OBSERVATION_KEYS) | {"target_image"}
    assert env.action_space.n == 8


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_same_rollout(env_id, make):
    runs = [rollout(make(env_id, backend="live"), seed=123, steps=50) for _ in range(2)]
    assert len(runs[0]) == len(runs[1])
    for t, (a, b) in enumerate(zip(*runs)):
        assert_same_obs(a[0], b[0], t)
        assert a[1:] == b[1:], t  # reward, terminated, truncated, info
    env = make(env_id)
    first, _ = env.reset(seed=5)
    env.step(0)
    again, _ = env.reset(seed=5)
    assert_same_obs(first, again)


@pytest.mark.parametrize("house_name, action_set, cache_frames", [
    ("single", "nav6", True), ("single", "nav6", False), ("single", "search8", True), ("multi", "nav6", True)])
def test_live_and_tabulated_agree(house_name, action_set, cache_frames, single_house, multi_house):
    house = single_house if house_name == "single" else multi_house
    target = house.categories[0]
    envs = [gym.make("vgpl/ObjectSearch-v0", house=house, target=target, action_set=action_set, backend=b,
                     observation=OBSERVATION_KEYS, cache_frames=cache_frames) for b in ("live", "tabulated")]
    n = envs[0].action_space.n
    actions = np.random.default_rng(7).integers(n, size=200).tolist()
    live, tab = (rollout(e, seed=11, steps=200, actions=actions) for e in envs)
    assert len(live) == len(tab)
    for t, (a, b) in enumerate(zip(live, tab)):
        assert_same_obs(a[0], b[0], t)
        assert a[1:] == b[1:], t
    assert len({step[4]["pose_id"] for step in live}) > 10  # the walk went somewhere


def test_two_live_envs_on_one_house_step_independently(make):
    """Two live envs on one house, stepped in turn, each follow the tabulated env's trajectory."""
    live = [make(backend="live", observation=("depth10",)) for _ in range(2)]
    tab = make(backend="tabulated", observation=("depth10",))
    infos = [e.reset(seed=1)[1] for e in (*live, tab)]
    assert infos[0] == infos[1] == infos[2]
    for a in [0, 0, 4, 0, 0, 1, 2, 5, 0, 3]:
        i0, i1, it = (e.step(a)[4] for e in (*live, tab))
        assert i0["pose_id"] == it["pose_id"] and i1["pose_id"] == it["pose_id"]


def test_sync_vector_env_of_live_envs_matches_tabulated(single_house):
    def vec(backend):
        fns = [lambda: gym.make("vgpl/ObjectSearch-v0", house=single_house, backend=backend, observation=("depth10",))
               for _ in range(3)]
        return gym.vector.SyncVectorEnv(fns)

    live, tab = vec("live"), vec("tabulated")
    _, il = live.reset(seed=[1, 2, 3])
    _, it = tab.reset(seed=[1, 2, 3])
    assert np.array_equal(il["pose_id"], it["pose_id"])
    actions = np.random.default_rng(0).integers(6, size=(20, 3))
    for a in actions:
        ol, rl, *_, il = live.step(a)
        ot, rt, *_, it = tab.step(a)
        assert np.array_equal(il["pose_id"], it["pose_id"]) and np.array_equal(ol["depth10"], ot["depth10"])


@pytest.mark.parametrize("backend", ["live", "tabulated"])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_render_modes(env_id, backend, make):
    env = make(env_id, backend=backend)
    env.reset(seed=0)
    assert env.render() is None
    env = make(env_id, backend=backend, render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(3):
        frame = env.render()
        assert isinstance(frame, np.ndarray) and frame.ndim == 3 and frame.shape[2] == 3
        assert frame.dtype == np.uint8 and frame.shape[0] > 48 and frame.shape[1] > 64
        env.step(env.action_space.sample())
    assert "rgb_array" in env.metadata["render_modes"]


# ---------------------------------------------------------------------------- physics through the env
def test_random_walk_never_enters_obstacles(multi_house):
    """10,000 random actions on the live backend (pymunk's swept-circle moves)."""
    env = gym.make("vgpl/ObjectSearch-v0", house=multi_house, backend="live", observation=("depth10",),
                   max_steps=10_000, cache_frames=True)
    obs, info = env.reset(seed=0)
    base = env.unwrapped
    rng = np.random.default_rng(0)
    xy, prev = [info["pose"][:2]], info["pose_id"]
    for a in rng.integers(6, size=10_000).tolist():
        obs, _, term, trunc, info = env.step(a)
        assert info["collided"] == (info["pose_id"] == prev)
        assert tuple(base.world.robot.position) == pytest.approx(info["pose"][:2])
        xy.append(info["pose"][:2])
        prev = info["pose_id"]
        if term or trunc:
            obs, info = env.reset()
            prev = info["pose_id"]
    xy = np.unique(np.asarray(xy), axis=0)
    boxes = np.array([[b.x0, b.y0, b.x1, b.y1] for b, _ in multi_house.obstacles()])
    dx = np.maximum.reduce([boxes[None, :, 0] - xy[:, None, 0], np.zeros((len(xy), len(boxes))),
                            xy[:, None, 0] - boxes[None, :, 2]])
    dy = np.maximum.reduce([boxes[None, :, 1] - xy[:, None, 1], np.zeros((len(xy), len(boxes))),
                            xy[:, None, 1] - boxes[None, :, 3]])
    dist = np.hypot(dx, dy)
    assert dist.min() >= ROBOT_RADIUS - 1e-6
    # the same check with Box.distance_to_point, on the positions nearest to any obstacle
    for i in np.argsort(dist.min(axis=1))[:50]:
        assert min(b.distance_to_point(*xy[i]) for b, _ in multi_house.obstacles()) >= ROBOT_RADIUS - 1e-6
    assert len(xy) > 50
    assert ((0 < xy) & (xy < [multi_house.width, multi_house.height])).all()


# ---------------------------------------------------------------------------- starts, goals, episodes
@pytest.mark.parametrize("backend", ["live", "tabulated"])
def test_approach_starts_where_the_target_is_visible(backend, make, single_house):
    env = make("vgpl/ObjectApproach-v0", backend=backend)
    assert env.unwrapped.keys == ("mask10", "depth10") and env.unwrapped.max_steps == 1000
    targets = set()
    for seed in range(25):
        obs, info = env.reset(seed=seed)
        targets.add(info["target"])
        assert info["target_area"] > 0 and info["phi"] > 0 and info["target"] in info["visible"]
        assert not info["is_success"] and info["min_steps"] > 0
        assert info["pose"][3] == 0.0  # starts with a level camera
        assert obs["mask10"].max() > 0
    assert targets == set(single_house.categories)


def test_target_list_draws_one_per_episode(make):
    env = make(target=["toilet", "trash_can"], backend="tabulated")
    drawn = {env.reset(seed=s)[1]["target"] for s in range(20)}
    assert drawn == {"toilet", "trash_can"}
    env = make(target=None, backend="tabulated")
    assert env.unwrapped.targets == env.unwrapped.ctx.searchable


def test_start_modes(make, single_house):
    env = make(start="house")
    _, info = env.reset(seed=0)
    s = single_house.robot_start
    assert info["pose_id"] == 0 and info["pose"] == (s.x, s.y, 90.0 * s.heading, 0.0)
    env = make(start="random")
    for seed in range(10):
        _, info = env.reset(seed=seed)
        assert not info["is_success"] and info["min_steps"] > 0 and info["steps"] == 0
    _, info = env.reset(seed=0, options={"start": 17, "target": "toilet"})
    assert info["pose_id"] == 17 and info["target"] == "toilet"


@pytest.mark.parametrize("backend", ["live", "tabulated"])
def test_oracle_reaches_the_goal(backend, make, single_house):
    env = make(backend=backend, max_steps=500)
    oracle = OraclePolicy(env, seed=0)
    for seed in range(4):
        obs, info = env.reset(seed=seed)
        minimal, rewards = info["min_steps"], []
        while True:
            obs, r, term, trunc, info = env.step(oracle(obs, info))
            rewards.append(r)
            if term or trunc:
                break
        assert term and not trunc and info["is_success"]
        assert rewards[-1] == 1.0 and all(x == 0.0 for x in rewards[:-1])
        assert len(rewards) == minimal == info["steps"]  # shortest path
        assert info["min_steps"] == 0 and info["target_area"] > 0


def test_truncation_at_max_steps(make):
    env = make(backend="tabulated", max_steps=5, target="toilet")
    base = env.unwrapped
    _, _, dist = base.ctx.goals("toilet")
    far = int(np.flatnonzero(dist > 10)[0])
    env.reset(seed=0, options={"start": far})
    for t in range(1, 6):
        _, r, term, trunc, info = env.step(4)  # rotate in place: no goal within reach
        assert r == 0.0 and not term and trunc == (t == 5) and info["steps"] == t


def test_custom_reward_fn_with_reset(make):
    class Shaped:
        def __init__(self):
            self.resets, self.calls = [], []

        def reset(self, env, info):
            self.resets.append((env, info))

        def __call__(self, env, info):
            self.calls.append(info)
            return -0.01 * info["steps"] + 0.5 * info["phi"]

    fn = Shaped()
    env = make(reward_fn=fn, backend="tabulated")
    _, info = env.reset(seed=3)
    assert len(fn.resets) == 1 and fn.resets[0][0] is env.unwrapped and fn.resets[0][1] == info
    for t in range(1, 6):
        _, r, term, trunc, info = env.step(1)
        assert r == pytest.approx(-0.01 * t + 0.5 * info["phi"]) and fn.calls[-1] == info
        if term:
            break
    assert len(fn.calls) == info["steps"]
    env.reset(seed=4)
    assert len(fn.resets) == 2
    plain = make(reward_fn=lambda env, info: 2.0, backend="tabulated")  # no reset method: fine
    plain.reset(seed=0)
    assert plain.step(0)[1] == 2.0


def test_info_contents(make, single_house):
    env = make(backend="tabulated", target="bathroom_sink")
    obs, info = env.reset(seed=1)
    assert set(info) == INFO_KEYS
    x, y, heading, pitch = info["pose"]
    assert heading in (0.0, 90.0, 180.0, 270.0) and pitch == 0.0
    assert info["target"] == "bathroom_sink" and info["steps"] == 0 and info["collided"] is False
    assert len(info["target_box"]) == 4 and isinstance(info["target_area"], int)
    assert info["phi"] == info["target_area"] / (64 * 48)
    assert set(info["visible"]) <= set(single_house.categories)
    onehot = obs["target"]
    assert onehot.dtype == np.float32 and onehot.sum() == 1.0 and onehot[CATEGORY_NAMES.index("bathroom_sink")] == 1.0


def test_house_from_seed_and_json_path(make, single_house, multi_house, tmp_path):
    assert make(house=0).unwrapped.house == multi_house
    path = tmp_path / "room.json"
    single_house.save(path)
    assert make(house=str(path)).unwrapped.house == single_house


def test_step_before_reset(make):
    with pytest.raises(RuntimeError, match="reset"):
        make().unwrapped.step(0)


# ---------------------------------------------------------------------------- wrappers
def test_history_stack(make):
    k = 3
    env = HistoryStack(make(observation=("semantic", "depth10"), backend="tabulated"), k)
    ref = make(observation=("semantic", "depth10"), backend="tabulated")
    obs, _ = env.reset(seed=2)
    raw, _ = ref.reset(seed=2)
    assert obs["semantic"].shape == (k, 48, 64) and obs["depth10"].shape == (k, 10, 10)
    assert obs["target"].shape == raw["target"].shape  # the goal is not stacked
    assert env.observation_space.contains(obs)
    for n in ("semantic", "depth10"):
        assert all(np.array_equal(obs[n][i], raw[n]) for i in range(k))  # the first frame repeated
    frames = [raw]
    for a in (0, 4, 0, 2):
        obs, *_ = env.step(a)
        raw, *_ = ref.step(a)
        frames.append(raw)
        assert env.observation_space.contains(obs)
        for n in ("semantic", "depth10"):
            assert np.array_equal(obs[n][-1], raw[n])  # the newest frame last
            expected = [frames[max(len(frames) - k + i, 0)][n] for i in range(k)]
            assert all(np.array_equal(obs[n][i], expected[i]) for i in range(k))


def test_resize10_equals_the_envs_own_small_observations(make):
    for backend in ("live", "tabulated"):
        big = Resize10(make(observation=("semantic", "depth", "mask"), backend=backend, target="toilet"))
        small = make(observation=("semantic10", "depth10", "mask10"), backend=backend, target="toilet")
        assert set(big.observation_space.spaces) == {"semantic10", "depth10", "mask10", "target"}
        actions = np.random.default_rng(0).integers(6, size=30).tolist()
        for (a, *_), (b, *_) in zip(rollout(big, 9, 30, actions), rollout(small, 9, 30, actions)):
            assert_same_obs(a, b)
            assert big.observation_space.contains(a)


# ---------------------------------------------------------------------------- bad input
def _layout_without(field: str, house: House) -> str:
    data = house.to_dict()
    del data[field]
    return json.dumps(data)


def _three_number_box(house: House) -> str:
    data = house.to_dict()
    data["walls"][0]["box"] = [0, 0, 1]
    return json.dumps(data)


def _non_numeric_width(house: House) -> str:
    data = house.to_dict()
    data["width"] = "wide"
    return json.dumps(data)


def _allowed(names) -> str:
    return re.escape(", ".join(names))


BAD_INPUT = {
    # env arguments
    "unknown target": (lambda f: f.make(target="not_a_thing"),
                       r"unknown category 'not_a_thing'; allowed categories: " + _allowed(CATEGORY_NAMES)),
    "target absent from the house": (lambda f: f.make(target="bed"),
                                     r"target 'bed' is not in this house; allowed: " + _allowed(ROOM_OBJECTS)),
    "empty target list": (lambda f: f.make(target=[]), r"target: an empty sequence"),
    "action 6 for nav6": (lambda f: f.stepped().step(6),
                          r"action must be an int in \[0, 6\) for action_set 'nav6' \(move_forward, move_backward, "
                          r"move_left, move_right, rotate_left, rotate_right\); got 6"),
    "action -1": (lambda f: f.stepped().step(-1), r"action must be an int in \[0, 6\) .*; got -1"),
    "action 2.5": (lambda f: f.stepped().step(2.5), r"action must be an int in \[0, 6\) .*; got 2.5"),
    "action 8 for search8": (lambda f: f.stepped(action_set="search8").step(8),
                             r"action must be an int in \[0, 8\) for action_set 'search8' \(.*tilt_up, tilt_down\)"),
    "unknown backend": (lambda f: f.make(backend="gpu"), r"backend must be one of 'live', 'tabulated'; got 'gpu'"),
    "unknown observation key": (lambda f: f.make(observation=("rgb", "lidar")),
                                r"observation: unknown key 'lidar'; allowed: " + _allowed(OBSERVATION_KEYS)),
    "unknown action_set": (lambda f: f.make(action_set="nav4"), r"action_set must be one of 'nav6', 'search8'; got 'nav4'"),
    "unknown target_as": (lambda f: f.make(target_as="text"), r"target_as must be one of 'label', 'image'; got 'text'"),
    "bad start": (lambda f: f.make(start="anywhere"),
                  r"start must be one of 'random', 'visible', 'house'; got 'anywhere'"),
    "bad start pose id": (lambda f: f.make().reset(seed=0, options={"start": 10**6}),
                          r"options\['start'\] must be a pose id in \[0, \d+\); got 1000000"),
    # (built directly: gym.make would wrap "human" rendering around the env)
    "bad render_mode": (lambda f: ObjectSearchEnv(house=f.single_house, render_mode="human"),
                        r"render_mode must be None or 'rgb_array'; got 'human'"),
    "bad max_steps": (lambda f: f.make(max_steps=0), r"max_steps must be a positive int; got 0"),
    "bad house": (lambda f: f.make(house=1.5), r"house must be a House, an int seed or a path to a layout \.json; got 1.5"),
    "bad history k": (lambda f: HistoryStack(f.make(), 0), r"k must be a positive int; got 0"),
    "bad resize key": (lambda f: Resize10(f.make(observation=("rgb",)), keys=("rgb",)), r"keys: cannot resize 'rgb'"),
    # budget
    "bad VGPL_BUDGET": (lambda f: (f.monkeypatch.setenv("VGPL_BUDGET", "huge"), get_budget()),
                        r"budget must be one of 'smoke', 'lesson', 'paper', 'full'; got 'huge' \(from VGPL_BUDGET\)"),
    # generator
    "bad preset": (lambda f: generate_house(0, preset="castle"),
                   r"preset must be one of 'multi_room', 'single_room'; got 'castle'"),
    "unknown room type": (lambda f: generate_house(0, room_types=("garage",)),
                          r"room_types: unknown room type 'garage'; allowed: living_room, kitchen, bedroom"),
    # layout JSON
    "layout not JSON": (lambda f: House.from_json("{not json"), r"^malformed layout JSON: Expecting property name"),
    "layout missing field": (lambda f: House.from_json(_layout_without("width", f.single_house)),
                             r"^malformed layout JSON: missing field 'width'"),
    "layout missing robot start": (lambda f: House.from_json(_layout_without("robot_start", f.single_house)),
                                   r"^malformed layout JSON: missing field 'robot_start'"),
    "layout non-numeric field": (lambda f: House.from_json(_non_numeric_width(f.single_house)),
                                 r"^malformed layout JSON: .*'wide'"),
    "layout not an object": (lambda f: House.from_json("[1, 2]"), r"^malformed layout JSON: expected a JSON object, got list"),
    "layout box of 3 numbers": (lambda f: House.from_json(_three_number_box(f.single_house)),
                                r"^malformed layout JSON: a box needs 4 numbers \[x0, y0, x1, y1\]"),
    # layout rules (the open room: 4 m x 4 m, walls' inner faces at 0.06 and 3.94)
    "layout unknown category": (lambda f: f.open_room([PlacedObject("unicorn", 2.0, 2.0)]),
                                r"unknown category 'unicorn'; allowed categories: "),
    "layout bad facing": (lambda f: f.open_room([PlacedObject("tv", 1.05, 2.0, 45)]),
                          r"object 0 \(tv\): facing must be one of \(0, 90, 180, 270\); got 45"),
    "layout object outside the house": (lambda f: f.open_room([PlacedObject("tv", 3.95, 2.0, 180)]),
                                        r"object 0 \(tv\) at \(3.95, 2.00\) lies outside the house"),
    "layout object overlaps a wall": (lambda f: f.open_room([PlacedObject("tv", 3.85, 2.0, 180)]),
                                      r"object 0 \(tv\) at \(3.85, 2.00\) overlaps a wall"),
    "layout objects overlap": (lambda f: f.open_room([PlacedObject("tv", 1.05, 2.0, 0), PlacedObject("toaster", 1.1, 2.0)]),
                               r"object 1 \(toaster\) at \(1.10, 2.00\) overlaps object 0 \(tv\)"),
    "layout start inside an object": (lambda f: f.open_room([PlacedObject("tv", 1.05, 2.0, 0)], start=(1.05, 2.0, 0)),
                                      r"robot start \(1.05, 2.00\) lies inside an obstacle"),
    "layout start too close to an object": (lambda f: f.open_room([PlacedObject("tv", 1.05, 2.0, 0)], start=(1.3, 2.0, 0)),
                                            r"robot start \(1.30, 2.00\) lies inside an obstacle"),
    "layout start inside a wall's radius": (lambda f: f.open_room(start=(0.2, 2.0, 0)),  # 0.14 m from the wall
                                            r"robot start \(0.20, 2.00\) lies inside an obstacle"),
    "layout start outside": (lambda f: f.open_room(start=(5.0, 2.0, 0)), r"robot start \(5.00, 2.00\) lies outside the house"),
    "layout bad start heading": (lambda f: f.open_room(start=(2.1, 2.1, 4)), r"robot_start.heading must be one of 0, 1, 2, 3; got 4"),
}


@pytest.mark.parametrize("case", list(BAD_INPUT))
def test_bad_input_raises_a_clear_value_error(case, make, single_house, open_room, monkeypatch):
    def stepped(**kwargs):
        env = make(**kwargs).unwrapped
        env.reset(seed=0)
        return env

    fixtures = types.SimpleNamespace(make=make, stepped=stepped, single_house=single_house, open_room=open_room,
                                     monkeypatch=monkeypatch)
    call, message = BAD_INPUT[case]
    with pytest.raises(ValueError, match=message):
        call(fixtures)
