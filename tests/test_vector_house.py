"""The batched house envs against gymnasium's SyncVectorEnv of single envs, step by step."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from vgpl_edu.envs.vector import ObjectApproachVectorEnv, ObjectSearchVectorEnv
from vgpl_edu.registration import registered_ids
from vgpl_edu.rewards import IncrementalAreaReward

# the house ids of gymnasium's registry (their vector entry point is this module's env)
HOUSE_IDS = tuple(i for i in registered_ids() if gym.spec(i).vector_entry_point.startswith("vgpl_edu.envs.vector.house:"))
MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)


def assert_same_step(a, b, t):
    """Observations, rewards, flags and infos of one step of two vector envs are the same."""
    (oa, *ra, ia), (ob, *rb, ib) = a, b
    assert list(oa) == list(ob), t
    for k in ob:
        assert oa[k].dtype == ob[k].dtype and np.array_equal(oa[k], ob[k]), (t, k)
    for x, y in zip(ra, rb):
        assert x.dtype == y.dtype and np.array_equal(x, y), t
    for k in ib:
        if k == "final_obs":
            for j in np.flatnonzero(ib["_final_obs"]):
                assert all(np.array_equal(ia[k][j][kk], ib[k][j][kk]) for kk in ib[k][j]), (t, k, j)
        elif k == "final_info":
            m = ib["_final_info"]
            for kk in ib[k]:
                if not kk.startswith("_"):
                    assert list(ia[k][kk][m]) == list(ib[k][kk][m]), (t, k, kk)
        else:
            assert list(ia[k]) == list(ib[k]), (t, k)
            if ib[k].dtype != object:
                assert ia[k].dtype == ib[k].dtype, (t, k)


def compare(env_id, mode, steps=150, num_envs=6, seed=3, options=None, **kwargs):
    """Step both vector envs with the same random actions; return how many episodes ended."""
    vec = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", autoreset_mode=mode,
                       **kwargs)
    ref = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="sync", vector_kwargs={"autoreset_mode": mode},
                       **kwargs)
    assert isinstance(vec, ObjectSearchVectorEnv) and isinstance(ref, gym.vector.SyncVectorEnv)
    assert vec.metadata["autoreset_mode"] == mode
    assert vec.single_observation_space == ref.single_observation_space
    assert vec.observation_space == ref.observation_space and vec.action_space == ref.action_space
    a, b = vec.reset(seed=seed, options=options), ref.reset(seed=seed, options=options)
    assert_same_step((a[0], a[1]), (b[0], b[1]), "reset")
    rng, ended = np.random.default_rng(seed), 0
    for t in range(steps):
        actions = rng.integers(vec.single_action_space.n, size=num_envs)
        a, b = vec.step(actions), ref.step(actions)
        assert_same_step(a, b, t)
        assert vec.observation_space.contains(a[0])
        ended += int((a[2] | a[3]).sum())
    vec.close()
    ref.close()
    return ended


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("env_id", HOUSE_IDS)
def test_same_as_sync_vector_env(env_id, mode, single_house):
    ended = compare(env_id, mode, house=single_house, backend="tabulated", max_steps=25,
                    observation=("semantic10", "depth10", "mask10", "semantic"))
    assert ended >= 6  # autoresets happened (episodes of 25 steps)


@pytest.mark.parametrize("mode", MODES)
def test_same_as_sync_with_reward_extras_and_options(mode, single_house):
    """A shaped reward (its per-episode record), caller-given tables, per-env reset options."""
    P = len(gym.make("vgpl/ObjectSearch-v0", house=single_house, backend="tabulated", action_set="search8").unwrapped.lattice)
    extras = {"features": np.random.default_rng(0).random((P, 4)).astype(np.float32),
              "scene": np.full(P, 3, np.int64)}
    ended = compare("vgpl/ObjectSearch-v0", mode, house=single_house, backend="tabulated", max_steps=40,
                    observation=("depth10",), action_set="search8", target_as="image", extra_observations=extras,
                    reward_fn=IncrementalAreaReward(1 / 3072), options={"target": "toilet"})
    assert ended > 0


def test_reset_options_per_env_and_mask(single_house):
    env = gym.make_vec("vgpl/ObjectSearch-v0", num_envs=3, house=single_house, backend="tabulated",
                       observation=("depth10",))
    _, info = env.reset(seed=0, options={"target": ["toilet", "trash_can", "toilet"], "start": [5, 6, 7]})
    assert info["target"].tolist() == ["toilet", "trash_can", "toilet"] and info["pose_id"].tolist() == [5, 6, 7]
    env.step(np.zeros(3, np.int64))
    _, info = env.reset(options={"start": 9, "target": "bathroom_sink", "reset_mask": np.array([False, True, False])})
    assert info["pose_id"][1] == 9 and info["target"][1] == "bathroom_sink" and info["steps"].tolist() == [1, 0, 1]
    with pytest.raises(ValueError, match="one value per env"):
        env.reset(options={"start": [1, 2]})
    with pytest.raises(ValueError, match="unknown key"):
        env.reset(options={"goal": 1})
    with pytest.raises(ValueError, match="not in this house"):
        env.reset(options={"target": "sofa"})


def test_a_mix_of_houses_and_targets(single_house, multi_house):
    """Several houses in one env: every (house, target) task drawn, each episode in its own house."""
    env = gym.make_vec("vgpl/ObjectSearch-v0", num_envs=64, house=[single_house, multi_house],
                       target=[["toilet"], ["tv", "bed"]], backend="tabulated", observation=("depth10",), max_steps=5)
    assert isinstance(env, ObjectSearchVectorEnv) and len(env.tasks) == 3
    seen = set()
    _, info = env.reset(seed=1)
    for _ in range(12):
        seen |= set(zip(info["house"].tolist(), info["target"].tolist()))
        sizes = np.array([len(t.lattice) for t in env.templates])
        assert (info["pose_id"] < sizes[info["house"]]).all()
        _, _, _, _, info = env.step(np.zeros(64, np.int64))
    assert seen == {(0, "toilet"), (1, "tv"), (1, "bed")}
    _, info = env.reset(seed=0, options={"house": 1, "target": "tv"})
    assert set(info["target"].tolist()) == {"tv"} and set(info["house"].tolist()) == {1}
    with pytest.raises(ValueError, match="one entry per house"):
        gym.make_vec("vgpl/ObjectSearch-v0", num_envs=2, house=[single_house, multi_house], target=[["toilet"]])


def test_approach_defaults(single_house):
    env = gym.make_vec("vgpl/ObjectApproach-v0", num_envs=4, house=single_house, backend="tabulated")
    assert isinstance(env, ObjectApproachVectorEnv) and env.max_steps == 1000
    _, info = env.reset(seed=0)
    assert (info["target_area"] > 0).all()  # starts where the target is in view


def test_bad_input(single_house):
    with pytest.raises(ValueError, match="tabulated"):
        gym.make_vec("vgpl/ObjectSearch-v0", num_envs=2, house=single_house, backend="live")
    with pytest.raises(ValueError, match="num_envs"):
        ObjectSearchVectorEnv(0, house=single_house)
    with pytest.raises(ValueError, match="autoreset_mode"):
        ObjectSearchVectorEnv(2, house=single_house, autoreset_mode="disabled")
    with pytest.raises(ValueError, match="does not render"):
        ObjectSearchVectorEnv(2, house=single_house, render_mode="rgb_array")
    env = ObjectSearchVectorEnv(2, house=single_house, observation=("depth10",))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2, np.int64))
    env.reset(seed=0)
    for bad in (np.zeros(3, np.int64), np.array([0, 6]), np.array([0.5, 1.0]), np.array([-1, 0])):
        with pytest.raises(ValueError, match="actions must be 2 ints"):
            env.step(bad)


def test_the_curriculum_starts_near_the_goal_then_anywhere(single_house):
    """`curriculum_episodes`: the k-th episode begun starts among the nearest (k + 10) / curriculum_episodes of its
    target's starts (section 5.4.1), then anywhere once the curriculum is over. (Without it the env draws as
    SyncVectorEnv's single envs do: the tests above.)"""
    from vgpl_edu.envs.observations import curriculum_count

    env = gym.make_vec("vgpl/ObjectSearch-v0", num_envs=4, house=single_house, backend="tabulated",
                       observation=("depth10",), max_steps=5, autoreset_mode="same_step", curriculum_episodes=100)
    ctx = env.templates[0].ctx
    _, info = env.reset(seed=1)
    for k in range(4):  # episodes 0..3: among the nearest (k + 10)% of their target's starts
        nearest = ctx.nearest_starts(str(info["target"][k]))
        assert int(info["pose_id"][k]) in nearest[:curriculum_count(len(nearest), k, 100)].tolist()
    early, late = list(info["min_steps"]), []
    rng = np.random.default_rng(0)
    while env.episodes_begun < 300:  # every episode ends within 5 steps
        _, _, terminated, truncated, info = env.step(rng.integers(6, size=4))
        new = np.flatnonzero(terminated | truncated)  # same-step autoreset: these began an episode just now
        (early if env.episodes_begun <= 12 else late if env.episodes_begun > 100 else []).extend(info["min_steps"][new])
    assert np.mean(early) < np.mean(late) - 2  # near the goal at first, then anywhere
    assert curriculum_count(10, 0, 100) == 1 and curriculum_count(10, 95, 100) == 10
    with pytest.raises(ValueError, match="curriculum_episodes"):
        gym.make_vec("vgpl/ObjectSearch-v0", num_envs=2, house=single_house, backend="tabulated",
                     observation=("depth10",), curriculum_episodes=0)
