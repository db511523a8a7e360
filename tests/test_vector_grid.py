"""GoalGridVectorEnv: N goal-grid episodes as array operations, step by step the same as N single
envs in gymnasium's SyncVectorEnv (observations, rewards, terminations, truncations, infos,
autoresets), per-env reset options, the env checker's rules, clear errors."""
from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.utils.passive_env_checker import data_shares_objects
from gymnasium.vector import AutoresetMode

import vgpl_edu  # noqa: F401 - registers the envs
from vgpl_edu.envs.goal_grid import GoalGridEnv
from vgpl_edu.envs.vector.grid import INFO_KEYS, GoalGridVectorEnv
from vgpl_edu.world.gridworld import load_maps

VECTOR_ENTRY = "vgpl_edu.envs.vector.grid:GoalGridVectorEnv"
IDS = sorted(k for k, spec in gym.registry.items() if spec.vector_entry_point == VECTOR_ENTRY)
N = 8


def test_the_grid_ids_are_registered_with_this_vector_env():
    assert IDS == ["vgpl/GoalGrid-v0"]


def make_pair(env_id: str, mode: AutoresetMode, **kwargs):
    ref = gym.make_vec(env_id, num_envs=N, vectorization_mode="sync", vector_kwargs={"autoreset_mode": mode}, **kwargs)
    vec = gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point", autoreset_mode=mode, **kwargs)
    return ref, vec


def assert_same(a, b, where: str) -> None:
    """Exactly equal, dtypes and shapes included (object arrays element by element)."""
    assert data_equivalence(a, b, exact=True), where


@pytest.mark.parametrize("env_id", IDS)
def test_make_vec_returns_the_vector_env(env_id):
    vec = gym.make_vec(env_id, num_envs=3, maps="test")
    assert isinstance(vec.unwrapped, GoalGridVectorEnv) and vec.num_envs == 3
    assert vec.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert vec.single_observation_space == GoalGridEnv().observation_space
    assert vec.observation_space["window"].shape == (3, 18, 7, 7) and vec.action_space.shape == (3,)
    same = gym.make_vec(env_id, num_envs=2, autoreset_mode="same_step")
    assert same.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_steps_match_sync_vector_env(env_id, mode):
    """A few hundred random steps with autoresets (short episodes: terminations near the goal,
    truncations after 12 steps), reset options with the curriculum, a masked reset with seeds."""
    ref, vec = make_pair(env_id, mode, max_steps=12, curriculum_episodes=50)
    assert_same(ref.reset(seed=7, options={"curriculum": 0}), vec.reset(seed=7, options={"curriculum": 0}), "reset")
    rng = np.random.default_rng(0)
    ended = {"terminated": 0, "truncated": 0}
    for t in range(300):
        actions = rng.integers(4, size=N)
        a, b = ref.step(actions), vec.step(actions)
        for name, x, y in zip(("obs", "reward", "terminated", "truncated", "info"), a, b):
            assert_same(x, y, f"step {t}: {name}")
        ended["terminated"] += int(a[2].sum())
        ended["truncated"] += int(a[3].sum())
        if t % 10 == 9:  # reset half of the envs near their goals (once with their own seeds)
            mask = np.arange(N) % 2 == (t // 10) % 2
            options = {"reset_mask": mask, "curriculum": 0}
            seeds = [100 + i for i in range(N)] if t == 149 else None
            assert_same(ref.reset(seed=seeds, options=dict(options)), vec.reset(seed=seeds, options=dict(options)),
                        f"masked reset at step {t}")
    assert ended["terminated"] > 10 and ended["truncated"] > 10
    assert [r.bit_generator.state for r in ref.np_random] == [r.bit_generator.state for r in vec.np_random]


@pytest.mark.parametrize("env_id", IDS)
def test_same_step_gives_the_final_observation_and_info(env_id):
    _, vec = make_pair(env_id, AutoresetMode.SAME_STEP, max_steps=3)
    vec.reset(seed=0)
    *_, info = vec.step(np.zeros(N, int))
    *_, info = vec.step(np.zeros(N, int))
    obs, _, term, trunc, info = vec.step(np.zeros(N, int))
    done = term | trunc
    assert done.all() and info["_final_obs"].all() and info["final_info"]["steps"].tolist() == [3] * N
    assert (info["steps"] == 0).all()  # the new episodes' infos
    for i in range(N):
        assert set(info["final_obs"][i]) == {"window", "goal"} and info["final_obs"][i]["window"].shape == (18, 7, 7)


def single_env_episode_starts(options_per_env, seeds, **kwargs):
    out = []
    for opts, seed in zip(options_per_env, seeds):
        env = gym.make("vgpl/GoalGrid-v0", **kwargs)
        out.append(env.reset(seed=seed, options=opts))
    return out


def test_per_env_reset_options_match_single_envs():
    maps = load_maps()
    tasks = [{"map": 100 + i, "goal": i, "start": tuple(int(v) for v in maps[100 + i].free_cells()[-1])}
             for i in range(N)]
    tasks[3] = {"map": 103, "curriculum": 5}  # a per-env curriculum index instead of a start
    vec = GoalGridVectorEnv(N, maps="test")
    options = {"map": [t["map"] for t in tasks], "goal": [t.get("goal") for t in tasks],
               "start": [t.get("start") for t in tasks], "curriculum": [t.get("curriculum") for t in tasks]}
    obs, info = vec.reset(seed=3, options=options)
    singles = single_env_episode_starts(tasks, [3 + i for i in range(N)], maps="test")
    for i, (o, inf) in enumerate(singles):
        assert np.array_equal(obs["window"][i], o["window"]) and np.array_equal(obs["goal"][i], o["goal"])
        assert {k: info[k][i] for k in INFO_KEYS} == inf
    assert info["map"].tolist() == [t["map"] for t in tasks] and info["pose"][0] == tasks[0]["start"]
    # one value for every env; a near-goal start (the low level's pre-training task)
    obs, info = vec.reset(seed=0, options={"goal": 2, "near_goal": 2})
    assert (info["goal"] == 2).all() and (info["min_steps"] <= 4).all() and obs["window"][:, 1].sum() == N


def test_near_goal_starts_see_the_goal():
    env = gym.make("vgpl/GoalGrid-v0")
    for seed in range(40):
        obs, info = env.reset(seed=seed, options={"near_goal": 3})
        assert 1 <= info["min_steps"] <= 6 and obs["window"][1].sum() == 1  # the goal in view


def test_disabled_autoreset_leaves_resets_to_the_caller():
    vec = GoalGridVectorEnv(4, max_steps=2, autoreset_mode="disabled")
    vec.reset(seed=0)
    vec.step(np.zeros(4, int))
    _, _, term, trunc, _ = vec.step(np.zeros(4, int))
    assert (term | trunc).all()
    with pytest.raises(RuntimeError, match=r"have ended .* reset them"):
        vec.step(np.zeros(4, int))
    mask = np.array([True, True, False, False])
    _, info = vec.reset(options={"reset_mask": mask, "curriculum": [0, 1, None, None]})
    assert info["_steps"].tolist() == mask.tolist() and info["pose"][2] is None
    with pytest.raises(RuntimeError, match=r"envs \[2, 3\] have ended"):
        vec.step(np.zeros(4, int))
    vec.reset(options={"reset_mask": ~mask})
    vec.step(np.zeros(4, int))


def test_optimal_actions_walk_the_shortest_path():
    vec = GoalGridVectorEnv(16, maps="test")
    _, info = vec.reset(seed=1)
    start = info["min_steps"].copy()
    rng = np.random.default_rng(0)
    first = start >= 1  # still in the first episode (the next step autoresets an ended one)
    for t in range(int(start.max())):
        best = vec.optimal_actions()
        assert best.shape == (16, 4) and (best.any(1) == (info["min_steps"] > 0)).all()
        actions = np.array([rng.choice(np.flatnonzero(b)) if b.any() else 0 for b in best])
        _, _, term, _, info = vec.step(actions)
        assert (term[first] == (start == t + 1)[first]).all()  # each episode ends after exactly its minimal steps
        first &= ~term
    assert not first.any()


# ---------------------------------------------------------------------------- env checker rules
@pytest.mark.parametrize("env_id", IDS)
def test_vector_env_checks(env_id):
    """The env checker's rules as they apply to a vector env: observations in the space and of
    its dtypes, the same seed the same rollout, no data shared between calls, renders."""
    vec = gym.make_vec(env_id, num_envs=4, render_mode="rgb_array")
    calls = [vec.reset(seed=5)]
    vec.action_space.seed(5)
    actions = [vec.action_space.sample() for _ in range(30)]
    rollout = []
    for a in actions:
        obs, reward, term, trunc, info = out = vec.step(a)
        assert vec.observation_space.contains(obs) and obs["window"].dtype == np.float32
        assert reward.dtype == np.float64 and term.dtype == bool and trunc.dtype == bool
        rollout.append(out)
        calls.append((obs, info))
    for (o1, i1), (o2, i2) in zip(calls, calls[1:]):
        assert not data_shares_objects(o1, o2) and not data_shares_objects(i1, i2)
    again = gym.make_vec(env_id, num_envs=4)
    assert_same(again.reset(seed=5), calls[0], "seeded reset")
    for t, a in enumerate(actions):
        assert_same(again.step(a), rollout[t], f"step {t}")
    frames = vec.render()
    assert isinstance(frames, tuple) and len(frames) == 4
    assert all(f.dtype == np.uint8 and f.shape == (16 * 24, 16 * 24, 3) for f in frames)
    assert again.render() is None
    vec.close()


# ---------------------------------------------------------------------------- bad input
def _stepped(actions):
    vec = GoalGridVectorEnv(3)
    vec.reset(seed=0)
    return vec.step(actions)


BAD_INPUT = {
    "num_envs 0": (lambda: GoalGridVectorEnv(0), r"num_envs must be a positive int; got 0"),
    "unknown maps": (lambda: GoalGridVectorEnv(2, maps="val"), r"maps must be one of 'train', 'test'"),
    "bad max_steps": (lambda: GoalGridVectorEnv(2, max_steps=0), r"max_steps must be a positive int; got 0"),
    "bad render_mode": (lambda: GoalGridVectorEnv(2, render_mode="human"), r"render_mode must be None or 'rgb_array'"),
    "bad autoreset_mode": (lambda: GoalGridVectorEnv(2, autoreset_mode="later"), r"autoreset_mode must be one of"),
    "wrong number of actions": (lambda: _stepped([0, 1]), r"actions must be 3 ints in \[0, 4\)"),
    "action out of range": (lambda: _stepped([0, 1, 4]), r"actions must be 3 ints in \[0, 4\) \(up, down, left, right\)"),
    "action names": (lambda: _stepped(["up", "up", "up"]), r"actions must be 3 ints"),
    "unknown option": (lambda: GoalGridVectorEnv(2).reset(options={"house": 0}),
                       r"options: unknown key 'house'; allowed: map, goal, target, start, curriculum, near_goal, "
                       r"reset_mask"),
    "per-env list of the wrong length": (lambda: GoalGridVectorEnv(2).reset(options={"map": [1, 2, 3]}),
                                         r"options\['map'\]: a sequence gives one value per env \(2\); got 3"),
    "bad per-env map": (lambda: GoalGridVectorEnv(2).reset(options={"map": [1, 100]}),
                        r"options\['map'\] must be one of 0, 1, .*; got 100"),
    "start and curriculum": (lambda: GoalGridVectorEnv(2).reset(options={"start": (0, 0), "curriculum": 1}),
                             r"options 'start' and 'curriculum' exclude each other"),
    "bad near_goal": (lambda: GoalGridVectorEnv(2).reset(options={"near_goal": 0}),
                      r"options\['near_goal'\] must be a radius, an int >= 1; got 0"),
    "reset_mask a list": (lambda: GoalGridVectorEnv(2).reset(options={"reset_mask": [True, False]}),
                          r"options\['reset_mask'\] must be a numpy bool array of shape \(2,\)"),
    "reset_mask all False": (lambda: GoalGridVectorEnv(2).reset(options={"reset_mask": np.zeros(2, bool)}),
                             r"with at least one True"),
    "seed list of the wrong length": (lambda: GoalGridVectorEnv(2).reset(seed=[1, 2, 3]),
                                      r"seed: a list gives one seed per env \(2\); got 3"),
}


@pytest.mark.parametrize("case", list(BAD_INPUT))
def test_bad_input_raises_a_clear_value_error(case):
    call, message = BAD_INPUT[case]
    with pytest.raises(ValueError, match=message):
        call()


def test_step_before_reset():
    with pytest.raises(RuntimeError, match=re.escape("call reset() before step()")):
        GoalGridVectorEnv(2).step(np.zeros(2, int))
