"""The envs refuse what they cannot mean (issue 31): every bad argument, reset option and action
gives a named error; and the documented behaviour around them (stepping after the end raises in
the single envs, the vector envs autoreset, a pathlib.Path is a house path, numpy integer actions
are actions, goal_k counts).

Every house env here is on conftest's one-room house with the tabulated backend (its world
context is built once per goal_k and cached), so the whole file runs in seconds.
"""
from __future__ import annotations

import pathlib

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded

from vgpl_edu.envs import GoalGridEnv, HistoryStack, ObjectApproachEnv, ObjectSearchEnv, Resize10
from vgpl_edu.envs.observations import EPISODE_ENDED, EpisodeNotRunning
from vgpl_edu.envs.vector.grid import GoalGridVectorEnv
from vgpl_edu.envs.vector.house import ObjectSearchVectorEnv
from vgpl_edu.envs.vln import build_nav_graph, nav_graph
from vgpl_edu.rewards import RF1
from vgpl_edu.world.catalog import label_of

NAV6 = r"action must be an int in \[0, 6\) for action_set 'nav6' \(move_forward, .*rotate_right\); got "
GRID = r"action must be an int in \[0, 4\) \(up, down, left, right\); got "


@pytest.fixture(scope="module")
def f(single_house, tmp_path_factory):
    """Factories of the envs under test, on the one-room house."""
    class F:
        house = single_house
        missing = tmp_path_factory.mktemp("houses") / "nope.json"

        @staticmethod
        def search(**kw):
            kw.setdefault("house", single_house)
            kw.setdefault("backend", "tabulated")
            kw.setdefault("observation", ("depth10",))
            return ObjectSearchEnv(**kw)

        @staticmethod
        def approach(**kw):
            return ObjectApproachEnv(house=single_house, backend="tabulated", **kw)

        @classmethod
        def stepped(cls, **kw):
            env = cls.search(**kw)
            env.reset(seed=0)
            return env

        @staticmethod
        def grid(**kw):
            env = GoalGridEnv(**kw)
            env.reset(seed=0)
            return env

        @staticmethod
        def vec(n=2, **kw):
            return ObjectSearchVectorEnv(n, house=single_house, observation=("depth10",), **kw)

        @staticmethod
        def graph():
            return build_nav_graph(single_house)
    return F


# ---------------------------------------------------------------------------- (call, exception, message)
V = ValueError
BAD_INPUT = {
    # ObjectSearchEnv / ObjectApproachEnv: every int argument (type and range; a bool is not an int)
    "max_steps 0": (lambda f: f.search(max_steps=0), V, r"max_steps must be a positive int; got 0"),
    "max_steps -3": (lambda f: f.search(max_steps=-3), V, r"max_steps must be a positive int; got -3"),
    "max_steps True": (lambda f: f.search(max_steps=True), V, r"max_steps must be a positive int; got True \(a bool"),
    "max_steps 1.5": (lambda f: f.search(max_steps=1.5), V, r"max_steps must be a positive int; got 1.5 \(float\)"),
    "max_steps '5'": (lambda f: f.search(max_steps="5"), V, r"max_steps must be a positive int; got '5'"),
    "max_steps None": (lambda f: f.search(max_steps=None), V, r"max_steps must be a positive int; got None"),
    "goal_k 0": (lambda f: f.search(goal_k=0), V, r"goal_k must be a positive int \(the 5 of the goal rule\); got 0"),
    "goal_k True": (lambda f: f.search(goal_k=True), V, r"goal_k must be a positive int .*; got True"),
    "goal_k 2.5": (lambda f: f.search(goal_k=2.5), V, r"goal_k must be a positive int .*; got 2.5"),
    "target_instance -1": (lambda f: f.search(target_instance=-1), V, r"target_instance must be a non-negative int; got -1"),
    "target_instance True": (lambda f: f.search(target_instance=True), V, r"target_instance must be a non-negative int; got True"),
    "approach max_steps 0": (lambda f: f.approach(max_steps=0), V, r"max_steps must be a positive int; got 0"),
    "approach goal_k False": (lambda f: f.approach(goal_k=False), V, r"goal_k must be a positive int .*; got False"),
    # ... the house
    "house -1": (lambda f: f.search(house=-1), V, r"house seed must be >= 0; got -1"),
    "house True": (lambda f: f.search(house=True), V, r"house must be a House, an int seed or a path .*; got True"),
    "house 1.5": (lambda f: f.search(house=1.5), V, r"house must be a House, an int seed or a path .*; got 1.5"),
    "house not .json": (lambda f: f.search(house="house.txt"), V, r"house must be a House, .*; got 'house.txt'"),
    "house missing file": (lambda f: f.search(house=str(f.missing)), V, r"house: the layout file '.*nope.json' is missing"),
    "house missing Path": (lambda f: f.search(house=f.missing), V, r"house: the layout file '.*nope.json' is missing"),
    # ... the target
    "target 5": (lambda f: f.search(target=5), V, r"target must be a category name, a sequence of names or None; got 5"),
    "target [5]": (lambda f: f.search(target=[5]), V, r"target must be a category name \(e.g. 'tv'\); got 5"),
    "target unknown": (lambda f: f.search(target="unicorn"), V, r"unknown category 'unicorn'"),
    "target not in the house": (lambda f: f.search(target="bed"), V, r"target 'bed' is not in this house"),
    # ... the other objects
    "reward_fn 42": (lambda f: f.search(reward_fn=42), V,
                     r"reward_fn must be a reward object .* or a callable \(env, info\) -> float, got int"),
    "reward_fn a class": (lambda f: f.search(reward_fn=RF1), V, r"reward_fn must be a reward object .*, got the class RF1"),
    "camera 3": (lambda f: f.search(camera=3), V, r"camera must be a CameraConfig or None; got int"),
    "motion 'fast'": (lambda f: f.search(motion="fast"), V, r"motion must be a MotionConfig or None; got str"),
    "cache_frames 3": (lambda f: f.search(cache_frames=3), V, r"cache_frames must be a bool; got 3"),
    "observation 5": (lambda f: f.search(observation=5), V, r"observation must be a key or a tuple of keys"),
    # ObjectSearchEnv: reset options and seeds
    "option 'tagret'": (lambda f: f.search().reset(options={"tagret": "toilet"}), V,
                        r"options: unknown key 'tagret'; allowed: target, start \(did you mean 'target'\?\)"),
    "option 'goal'": (lambda f: f.search().reset(options={"goal": 1}), V, r"options: unknown key 'goal'; allowed: target, start"),
    "options a list": (lambda f: f.search().reset(options=["target"]), V, r"options must be a dict of reset options or None"),
    "option start True": (lambda f: f.search().reset(options={"start": True}), V,
                          r"options\['start'\] must be a pose id in \[0, \d+\); got True"),
    "option start 1.5": (lambda f: f.search().reset(options={"start": 1.5}), V, r"options\['start'\] must be a pose id .*; got 1.5"),
    "option start '3'": (lambda f: f.search().reset(options={"start": "3"}), V, r"options\['start'\] must be a pose id .*; got '3'"),
    "option start -1": (lambda f: f.search().reset(options={"start": -1}), V, r"options\['start'\] must be a pose id .*; got -1"),
    "option target 5": (lambda f: f.search().reset(options={"target": 5}), V,
                        r"options\['target'\] must be a category name \(e.g. 'tv'\); got 5"),
    "option target not in the house": (lambda f: f.search().reset(options={"target": "sofa"}), V,
                                       r"target 'sofa' is not in this house"),
    "seed -1": (lambda f: f.search().reset(seed=-1), V, r"seed must be a non-negative int or None; got -1"),
    "seed True": (lambda f: f.search().reset(seed=True), V, r"seed must be a non-negative int or None; got True"),
    "seed 1.5": (lambda f: f.search().reset(seed=1.5), V, r"seed must be a non-negative int or None; got 1.5"),
    # ObjectSearchEnv: actions
    "action True": (lambda f: f.stepped().step(True), V, NAV6 + r"True \(a bool, not an int\)"),
    "action np.True_": (lambda f: f.stepped().step(np.True_), V, NAV6 + r"np.True_"),
    "action 1.5": (lambda f: f.stepped().step(1.5), V, NAV6 + r"1.5 \(float\)"),
    "action 2.0": (lambda f: f.stepped().step(2.0), V, NAV6 + r"2.0 \(float\)"),
    "action -1": (lambda f: f.stepped().step(-1), V, NAV6 + r"-1"),
    "action 6 on nav6": (lambda f: f.stepped().step(6), V, NAV6 + r"6"),
    "action np.int64(6) on nav6": (lambda f: f.stepped().step(np.int64(6)), V, NAV6 + r"np.int64\(6\)"),
    "action 8 on search8": (lambda f: f.stepped(action_set="search8").step(8), V,
                            r"action must be an int in \[0, 8\) for action_set 'search8' \(.*tilt_down\); got 8"),
    "action 'a'": (lambda f: f.stepped().step("a"), V, NAV6 + r"'a'"),
    "action None": (lambda f: f.stepped().step(None), V, NAV6 + r"None"),
    "action shape (1,)": (lambda f: f.stepped().step(np.array([1])), V, NAV6 + r"array\(\[1\]\)"),
    "action 0-d bool array": (lambda f: f.stepped().step(np.array(True)), V, NAV6 + r"array\(True\)"),
    "action 0-d float array": (lambda f: f.stepped().step(np.array(1.0)), V, NAV6 + r"array\(1\.\)"),
    # ObjectSearchEnv: no episode running
    "step before reset": (lambda f: f.search().step(0), EpisodeNotRunning, r"^call reset\(\) before step\(\)$"),
    "step before reset (RuntimeError)": (lambda f: f.search().step(0), RuntimeError, r"call reset\(\) before step\(\)"),
    "step before reset (gym.make)": (lambda f: gym.make("vgpl/ObjectSearch-v0", house=f.house, backend="tabulated").step(0),
                                     ResetNeeded, r"reset"),

    # GoalGridEnv
    "grid max_steps 0": (lambda f: GoalGridEnv(max_steps=0), V, r"max_steps must be a positive int; got 0"),
    "grid max_steps True": (lambda f: GoalGridEnv(max_steps=True), V, r"max_steps must be a positive int; got True"),
    "grid max_steps 1.5": (lambda f: GoalGridEnv(max_steps=1.5), V, r"max_steps must be a positive int; got 1.5"),
    "grid curriculum_episodes 0": (lambda f: GoalGridEnv(curriculum_episodes=0), V,
                                   r"curriculum_episodes must be a positive int; got 0"),
    "grid curriculum_episodes True": (lambda f: GoalGridEnv(curriculum_episodes=True), V,
                                      r"curriculum_episodes must be a positive int; got True"),
    "grid maps [True]": (lambda f: GoalGridEnv(maps=[True]), V, r"maps must be one of .*; got \[True\]"),
    "grid goals [1.0]": (lambda f: GoalGridEnv(goals=[1.0]), V, r"goals must be a sequence of goal ids .*; got \[1.0\]"),
    "grid option 'tagret'": (lambda f: GoalGridEnv().reset(options={"tagret": "g1"}), V,
                             r"options: unknown key 'tagret'; allowed: map, goal, target, start, curriculum, near_goal "
                             r"\(did you mean 'target'\?\)"),
    "grid option 'mpa'": (lambda f: GoalGridEnv().reset(options={"mpa": 1}), V, r"unknown key 'mpa'.*did you mean 'map'"),
    "grid options a list": (lambda f: GoalGridEnv().reset(options=[("map", 1)]), V, r"options must be a dict"),
    "grid option map True": (lambda f: GoalGridEnv().reset(options={"map": True}), V, r"options\['map'\] must be one of"),
    "grid option start (True, 0)": (lambda f: GoalGridEnv().reset(options={"start": (True, 0)}), V,
                                    r"options\['start'\] must be a \(row, col\) inside the 16x16 grid"),
    "grid option curriculum True": (lambda f: GoalGridEnv().reset(options={"curriculum": True}), V,
                                    r"options\['curriculum'\] must be an episode index"),
    "grid option near_goal 1.5": (lambda f: GoalGridEnv().reset(options={"near_goal": 1.5}), V,
                                  r"options\['near_goal'\] must be a radius"),
    "grid seed -1": (lambda f: GoalGridEnv().reset(seed=-1), V, r"seed must be a non-negative int or None; got -1"),
    "grid seed True": (lambda f: GoalGridEnv().reset(seed=True), V, r"seed must be a non-negative int or None; got True"),
    "grid action True": (lambda f: f.grid().step(True), V, GRID + r"True \(a bool, not an int\)"),
    "grid action 1.5": (lambda f: f.grid().step(1.5), V, GRID + r"1.5"),
    "grid action 1.0": (lambda f: f.grid().step(1.0), V, GRID + r"1.0"),
    "grid action -1": (lambda f: f.grid().step(-1), V, GRID + r"-1"),
    "grid action 4": (lambda f: f.grid().step(4), V, GRID + r"4"),
    "grid action 'a'": (lambda f: f.grid().step("a"), V, GRID + r"'a'"),
    "grid step before reset": (lambda f: GoalGridEnv().step(0), EpisodeNotRunning, r"^call reset\(\) before step\(\)$"),

    # the house vector env
    "vec num_envs 0": (lambda f: f.vec(0), V, r"num_envs must be a positive int; got 0"),
    "vec num_envs True": (lambda f: f.vec(True), V, r"num_envs must be a positive int; got True"),
    "vec num_envs 2.0": (lambda f: f.vec(2.0), V, r"num_envs must be a positive int; got 2.0"),
    "vec max_steps True": (lambda f: f.vec(max_steps=True), V, r"max_steps must be a positive int; got True"),
    "vec goal_k 0": (lambda f: f.vec(goal_k=0), V, r"goal_k must be a positive int"),
    "vec max_episode_steps": (lambda f: f.vec(max_episode_steps=50), V,
                              r"max_episode_steps: the house vector env caps its episodes with max_steps; got 50"),
    "vec reward_fn a callable": (lambda f: f.vec(reward_fn=lambda env, info: 0.0), V,
                                 r"reward_fn of the vector env must be a vgpl_edu.rewards.Reward"),
    "vec option 'tagret'": (lambda f: f.vec().reset(options={"tagret": "toilet"}), V,
                            r"options: unknown key 'tagret'; allowed: house, target, start, reset_mask "
                            r"\(did you mean 'target'\?\)"),
    "vec options a list": (lambda f: f.vec().reset(options=["house"]), V, r"options must be a dict"),
    "vec option house True": (lambda f: f.vec().reset(options={"house": True}), V,
                              r"options\['house'\] must be a house index in \[0, 1\); got True"),
    "vec option house 1": (lambda f: f.vec().reset(options={"house": 1}), V, r"options\['house'\] must be a house index"),
    "vec option start True": (lambda f: f.vec().reset(options={"start": True}), V,
                              r"options\['start'\] must be a pose id in \[0, \d+\); got True"),
    "vec option start [0, 1.5]": (lambda f: f.vec().reset(options={"start": [0, 1.5]}), V,
                                  r"options\['start'\] must be a pose id .*; got 1.5"),
    "vec option target 5": (lambda f: f.vec().reset(options={"target": 5}), V,
                            r"options\['target'\] must be a category name \(e.g. 'tv'\); got 5"),
    "vec seed True": (lambda f: f.vec().reset(seed=True), V, r"seed must be an int >= 0, a list of 2 ints or Nones"),
    "vec seed -1": (lambda f: f.vec().reset(seed=-1), V, r"seed must be a non-negative int or None; got -1"),
    "vec seed [0, True]": (lambda f: f.vec().reset(seed=[0, True]), V, r"seed\[1\] must be a non-negative int or None; got True"),
    "vec actions bool": (lambda f: (lambda v: (v.reset(seed=0), v.step(np.array([True, False]))))(f.vec()), V,
                         r"actions must be 2 ints in \[0, 6\)"),
    "vec step before reset": (lambda f: f.vec().step(np.zeros(2, np.int64)), EpisodeNotRunning, r"call reset\(\) before step"),

    # the grid vector env
    "gvec num_envs True": (lambda f: GoalGridVectorEnv(True), V, r"num_envs must be a positive int; got True"),
    "gvec max_steps True": (lambda f: GoalGridVectorEnv(2, max_steps=True), V, r"max_steps must be a positive int; got True"),
    "gvec curriculum_episodes 0": (lambda f: GoalGridVectorEnv(2, curriculum_episodes=0), V,
                                   r"curriculum_episodes must be a positive int; got 0"),
    "gvec max_episode_steps 0": (lambda f: GoalGridVectorEnv(2, max_episode_steps=0), V,
                                 r"max_episode_steps must be a positive int or None; got 0"),
    "gvec max_episode_steps True": (lambda f: GoalGridVectorEnv(2, max_episode_steps=True), V,
                                    r"max_episode_steps must be a positive int or None; got True"),
    "gvec option 'tagret'": (lambda f: GoalGridVectorEnv(2).reset(options={"tagret": "g1"}), V,
                             r"options: unknown key 'tagret'; .*reset_mask \(did you mean 'target'\?\)"),
    "gvec option 'reset_msk'": (lambda f: GoalGridVectorEnv(2).reset(options={"reset_msk": None}), V,
                                r"unknown key 'reset_msk'.*did you mean 'reset_mask'"),
    "gvec seed True": (lambda f: GoalGridVectorEnv(2).reset(seed=True), V, r"seed must be an int >= 0, a list"),
    "gvec seed [None, -2]": (lambda f: GoalGridVectorEnv(2).reset(seed=[None, -2]), V, r"seed\[1\] must be a non-negative int"),
    "gvec actions bool": (lambda f: (lambda v: (v.reset(seed=0), v.step(np.array([True, False]))))(GoalGridVectorEnv(2)),
                          V, r"actions must be 2 ints in \[0, 4\)"),

    # wrappers
    "HistoryStack k 0": (lambda f: HistoryStack(f.search(), 0), V, r"k must be a positive int; got 0"),
    "HistoryStack k True": (lambda f: HistoryStack(f.search(), True), V, r"k must be a positive int; got True"),
    "HistoryStack k 2.0": (lambda f: HistoryStack(f.search(), 2.0), V, r"k must be a positive int; got 2.0"),
    "HistoryStack keys 5": (lambda f: HistoryStack(f.search(), 2, keys=5), V, r"keys must be a tuple of observation keys"),
    "Resize10 keys 5": (lambda f: Resize10(f.search(observation=("depth",)), keys=5), V, r"keys must be a tuple"),

    # the VLN navigation graph
    "nav_graph -1": (lambda f: nav_graph(-1), V, r"house_seed must be a non-negative int; got -1"),
    "nav_graph True": (lambda f: nav_graph(True), V, r"house_seed must be a non-negative int; got True"),
    "nav_graph 1.5": (lambda f: nav_graph(1.5), V, r"house_seed must be a non-negative int; got 1.5"),
    "build_nav_graph of a seed": (lambda f: build_nav_graph(0), V, r"house must be a House \(nav_graph takes a seed\); got int"),
    "shortest_path from True": (lambda f: f.graph().shortest_path(True, 2), V, r"a must be a viewpoint id, an int; got True"),
    "shortest_path to 1.5": (lambda f: f.graph().shortest_path(0, 1.5), V, r"b must be a viewpoint id, an int; got 1.5"),
    "shortest_path out of range": (lambda f: f.graph().shortest_path(0, 10**6), V, r"b: viewpoint 1000000 out of range"),
    "views_towards spread 6": (lambda f: f.graph().views_towards(0.0, 6), V, r"spread must be an int in \[0, 5\]"),
    "views_towards spread True": (lambda f: f.graph().views_towards(0.0, True), V, r"spread must be an int in \[0, 5\]"),
}


@pytest.mark.parametrize("case", list(BAD_INPUT))
def test_bad_input_raises_a_named_error(case, f):
    call, exception, message = BAD_INPUT[case]
    with pytest.raises(exception, match=message):
        call(f)


# ---------------------------------------------------------------------------- the documented behaviour
def _run_to_the_end(env):
    """Reset, step with the oracle until the episode ends; returns the last step's flags."""
    from vgpl_edu.agents.baselines import OraclePolicy

    policy = OraclePolicy(env, seed=0)
    obs, info = env.reset(seed=0)
    terminated = truncated = False
    while not (terminated or truncated):
        obs, _, terminated, truncated, info = env.step(policy(obs, info))
    return terminated, truncated


@pytest.mark.parametrize("how", ["terminated", "truncated"])
@pytest.mark.parametrize("kind", ["search", "approach", "grid", "search via gym.make"])
def test_single_envs_refuse_a_step_after_the_end(kind, how, f):
    cap = {"terminated": 500, "truncated": 1}[how]
    env = {"search": lambda: f.search(target="toilet", max_steps=cap),
           "approach": lambda: f.approach(target="toilet", max_steps=cap),
           "grid": lambda: GoalGridEnv(max_steps=cap),
           "search via gym.make": lambda: gym.make("vgpl/ObjectSearch-v0", house=f.house, backend="tabulated",
                                                   target="toilet", max_steps=cap)}[kind]()
    terminated, truncated = _run_to_the_end(env)
    assert (terminated, truncated) == ((True, False) if how == "terminated" else (False, True))
    for action in (0, 1):  # no second reward, no step past the cap
        with pytest.raises(EpisodeNotRunning, match=r"^episode ended \(terminated/truncated\): call reset\(\) before step\(\)$"):
            env.step(action)
    assert issubclass(EpisodeNotRunning, ResetNeeded) and issubclass(EpisodeNotRunning, RuntimeError)
    assert str(EpisodeNotRunning(EPISODE_ENDED)) == "episode ended (terminated/truncated): call reset() before step()"
    env.reset(seed=1)
    env.step(0)  # a new episode steps again


def test_a_failed_reset_leaves_no_episode_running(f):
    env = f.stepped(target="toilet")
    with pytest.raises(ValueError, match="pose id"):
        env.reset(options={"start": -1})
    with pytest.raises(EpisodeNotRunning):
        env.step(0)


@pytest.mark.parametrize("kind", ["house", "grid", "house sync", "grid sync"])
def test_vector_envs_autoreset(kind, f):
    """Vector envs step on after an episode ends: gymnasium's next-step autoreset (the step after
    the end resets that env and ignores its action)."""
    env = {"house": lambda: f.vec(3, max_steps=2),
           "grid": lambda: GoalGridVectorEnv(3, max_steps=2),
           "house sync": lambda: gym.make_vec("vgpl/ObjectSearch-v0", num_envs=3, vectorization_mode="sync",
                                              house=f.house, backend="tabulated", observation=("depth10",), max_steps=2),
           "grid sync": lambda: gym.make_vec("vgpl/GoalGrid-v0", num_envs=3, vectorization_mode="sync",
                                             max_steps=2)}[kind]()
    env.reset(seed=0)
    steps, ended = [], []
    for _ in range(6):
        *_, terminated, truncated, info = env.step(np.zeros(3, np.int64))
        steps.append(info["steps"].tolist())
        ended.append((terminated | truncated).tolist())
    assert all(any(e) for e in ended[1::3])  # every env ends by its 2nd step (max_steps=2)
    for t in range(1, 6):  # the step after an end is a reset: steps back to 0
        for i in range(3):
            if ended[t - 1][i]:
                assert steps[t][i] == 0


def test_a_path_is_a_house_path(f, tmp_path):
    path = tmp_path / "room.json"
    f.house.save(path)
    by_path = f.search(house=path, target="toilet")
    by_str = f.search(house=str(path), target="toilet")
    by_house = f.search(target="toilet")
    assert isinstance(path, pathlib.Path)
    assert by_path.house.fingerprint() == by_str.house.fingerprint() == by_house.house.fingerprint()
    a, b = by_path.reset(seed=3)[0], by_house.reset(seed=3)[0]
    assert all(np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize("action", [np.int64(2), np.int32(2), np.uint8(2), np.array(2), np.array(2, np.int16)],
                         ids=["int64", "int32", "uint8", "0-d int64 array", "0-d int16 array"])
@pytest.mark.parametrize("kind", ["search", "grid"])
def test_numpy_integer_actions_are_actions(kind, action, f):
    """np.int64 (an action space's sample()) and 0-d integer arrays step exactly as the int."""
    make = (lambda: f.search(target="toilet")) if kind == "search" else (lambda: GoalGridEnv())
    ref, env = make(), make()
    ref.reset(seed=5)
    env.reset(seed=5)
    for _ in range(3):
        o1, r1, te1, tr1, i1 = ref.step(2)
        o2, r2, te2, tr2, i2 = env.step(action)
        assert (r1, te1, tr1, i1["pose_id"], i1["steps"]) == (r2, te2, tr2, i2["pose_id"], i2["steps"])
        assert all(np.array_equal(o1[k], o2[k]) for k in o1)


def test_an_action_space_sample_is_accepted(f):
    env = f.stepped()
    env.action_space.seed(0)
    for _ in range(5):
        env.step(env.action_space.sample())


def test_goal_k_counts_the_goal_poses(f):
    """goal_k is the k of the goal rule (target area at least the k-th largest): fewer goal poses
    for a smaller k."""
    one, five = f.search(goal_k=1, target="toilet"), f.search(goal_k=5, target="toilet")
    n1, n5 = len(one.ctx.goals("toilet")[0]), len(five.ctx.goals("toilet")[0])
    assert 1 <= n1 < n5 == 5  # (goal_k=1: the poses that tie for the largest area)
    in_view = int((five.ctx.table.areas[:, label_of("toilet")] > 0).sum())  # what goal_k=0 made goals
    assert n5 < in_view
