"""Chapter 2's reward functions: on given area sequences (hand-computed) and as env hooks."""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import vgpl_edu.envs  # noqa: F401 - registers the envs
from vgpl_edu.agents.baselines import OraclePolicy
from vgpl_edu.rewards import (RF1, RF2, DetectorAreaTable, IncrementalAreaReward, goal_area_threshold,
                              ground_truth_area, ground_truth_box_area, incremental_area_reward, make_reward,
                              rf1_reward, rf2_reward)


# ---------------------------------------------------------------- on given sequences
def test_incremental_reward_by_hand():
    # a_t:      0  5  3  5  8  none   nan  10   (a record is beaten only by a strictly larger box)
    # record:   0  5  5  5  8  8      8    10
    areas = [0, 5, 3, 5, 8, None, math.nan, 10]
    assert incremental_area_reward(areas, k=2.0) == [0, 10, 0, 0, 16, 0, 0, 20]


def test_incremental_reward_first_steps_and_empty():
    assert incremental_area_reward([0, 0, 1]) == [0, 0, 1]  # a first area of 0 earns nothing
    assert incremental_area_reward([4, 2, 4]) == [4, 0, 0]  # the first positive box earns k a_0
    assert incremental_area_reward([]) == []
    assert incremental_area_reward([None, None]) == [0, 0]  # no detection at all reads as area 0
    assert incremental_area_reward([3, 7], k=0.0) == [0, 0]


def test_incremental_return_is_the_discounted_sum_over_records():
    """Sec. 2.3.2: the return is gamma^i1 k a_i1 + ... + gamma^it k a_it over a_i1 < ... < a_it."""
    areas, k, gamma = [2, 1, 3, 3, 0, 6, 5], 0.5, 0.9
    records = [(0, 2), (2, 3), (5, 6)]  # (i, a_i) where the record grows, by hand
    ret = sum(gamma ** t * r for t, r in enumerate(incremental_area_reward(areas, k)))
    assert ret == pytest.approx(sum(gamma ** i * k * a for i, a in records))


def test_rf1_and_rf2_by_hand():
    assert rf2_reward([0, 5, 3, None], k=0.5) == [0, 2.5, 1.5, 0]  # k a_t at every step, smaller or not
    assert rf1_reward([False, False, True]) == [-0.01, -0.01, 10.0]


@pytest.mark.parametrize("fn", [incremental_area_reward, rf2_reward])
def test_bad_areas_and_k(fn):
    with pytest.raises(ValueError, match=r"areas\[2\]"):
        fn([1, 2, -3])
    with pytest.raises(ValueError, match=r"\bk\b"):
        fn([1, 2], k=-1.0)
    with pytest.raises(ValueError, match=r"areas\[0\]"):
        fn([math.inf])


# ---------------------------------------------------------------- as env hooks
@pytest.fixture(scope="module")
def episode(single_house):
    """One episode on the one-room house: 25 random actions, then the oracle to a goal pose."""
    env = gym.make("vgpl/ObjectSearch-v0", house=single_house, target="toilet", backend="tabulated",
                   observation=("depth10",), max_steps=200)
    obs, info = env.reset(seed=0)
    infos = [info]
    rng, oracle = np.random.default_rng(0), OraclePolicy(env, seed=0)
    actions = []
    while not infos[-1]["is_success"]:
        a = int(rng.integers(env.action_space.n)) if len(actions) < 25 else oracle(obs, infos[-1])
        obs, _, term, trunc, info = env.step(a)
        actions.append(a)
        infos.append(info)
        assert not trunc
    env.close()
    return {"actions": actions, "infos": infos, "areas": [i["target_area"] for i in infos]}


def run_hook(house, hook, actions, seed=0):
    """The rewards a hook gives along a fixed action sequence."""
    env = gym.make("vgpl/ObjectSearch-v0", house=house, target="toilet", backend="tabulated",
                   observation=("depth10",), max_steps=200, reward_fn=hook)
    env.reset(seed=seed)
    rewards = [env.step(a)[1] for a in actions]
    env.close()
    return rewards


def test_the_episode_is_a_fair_test(episode):
    areas = episode["areas"]
    ours = incremental_area_reward(areas)[1:]
    assert sum(r > 0 for r in ours) >= 2  # the record grows more than once
    assert any(a > 0 and r == 0 for a, r in zip(areas[1:], ours))  # a seen box that earns nothing


def test_hooks_in_an_episode(episode, single_house):
    areas, actions, infos = episode["areas"], episode["actions"], episode["infos"]
    k = 1 / (64 * 48)
    ours = run_hook(single_house, IncrementalAreaReward(k), actions)
    assert ours == pytest.approx(incremental_area_reward(areas, k)[1:])  # a_0 is the reset view
    rf2 = run_hook(single_house, RF2(k), actions)
    assert rf2 == pytest.approx([k * a for a in areas[1:]])
    rf1 = run_hook(single_house, RF1(), actions)
    assert rf1 == pytest.approx(rf1_reward([i["is_success"] for i in infos[1:]]))
    assert rf1[-1] == 10.0 and set(rf1[:-1]) == {-0.01}


def test_hooks_reset_between_episodes(episode, single_house):
    """Replaying the same episode after a reset gives the same rewards (the record is cleared)."""
    hook = IncrementalAreaReward(1.0)
    first = run_hook(single_house, hook, episode["actions"])
    second = run_hook(single_house, hook, episode["actions"])
    assert first == second and sum(first) > 0


def test_detector_area_table_drives_the_reward(episode, single_house):
    """The area comes from the table (here a made-up detector), not from the ground truth."""
    env = gym.make("vgpl/ObjectSearch-v0", house=single_house, target="toilet", backend="tabulated",
                   observation=("depth10",))
    n_poses = len(env.unwrapped.lattice)
    env.close()
    fake = (np.arange(n_poses) % 7).astype(float) * 10.0  # a "detector" that sees pose_id % 7 * 10 px
    table = DetectorAreaTable({"toilet": fake})
    pose_ids = [i["pose_id"] for i in episode["infos"]]
    rewards = run_hook(single_house, IncrementalAreaReward(1.0, area_source=table), episode["actions"])
    assert rewards == pytest.approx(incremental_area_reward(fake[pose_ids])[1:])
    rewards = run_hook(single_house, RF2(2.0, area_source=table), episode["actions"])
    assert rewards == pytest.approx(list(2.0 * fake[pose_ids[1:]]))
    assert table(None, episode["infos"][-1]) == fake[pose_ids[-1]]
    last = episode["infos"][-1]
    assert ground_truth_area(None, last) == episode["areas"][-1]
    assert ground_truth_box_area(None, last) == last["target_box"][2] * last["target_box"][3] >= last["target_area"]


def test_one_hook_serves_two_envs(single_house):
    """Two envs stepped in turn with one shared hook: each gets the rewards of its own episode."""
    shared = IncrementalAreaReward(1.0)
    envs = [gym.make("vgpl/ObjectSearch-v0", house=single_house, target="toilet", backend="tabulated",
                     observation=("depth10",), max_steps=200, reward_fn=shared) for _ in range(2)]
    rng = np.random.default_rng(0)
    actions = [rng.integers(6, size=30).tolist() for _ in envs]
    for env, seed in zip(envs, (1, 2)):
        env.reset(seed=seed)
    got = [[], []]
    for t in range(30):
        for i, env in enumerate(envs):
            got[i].append(env.step(actions[i][t])[1])
    for env in envs:
        env.close()
    for i, seed in enumerate((1, 2)):
        assert got[i] == run_hook(single_house, IncrementalAreaReward(1.0), actions[i], seed=seed)
    assert sum(got[0]) > 0 or sum(got[1]) > 0


def test_goal_area_threshold_by_hand():
    # the 5th largest of the positive box areas (Sec. 2.3.2); zeros (not in view) do not count
    assert goal_area_threshold([0, 9, 3, 0, 7, 12, 5, 1, 8]) == 5
    assert goal_area_threshold(np.array([4.0, 0.0, 2.0]), k=5) == 2  # fewer than k boxes: the smallest
    assert goal_area_threshold([4, 6, 6, 1], k=2) == 6  # ties count as separate boxes
    with pytest.raises(ValueError, match="no goal size"):
        goal_area_threshold([0, 0, 0])
    with pytest.raises(ValueError, match="k must be"):
        goal_area_threshold([1, 2], k=0)
    with pytest.raises(ValueError, match="box_areas"):
        goal_area_threshold([1, -2])


def test_rf1_from_the_detector():
    """RF1 with a goal size reads the area source, not the env's success flag."""
    areas = {"a": 0.0}
    hook = RF1(goal_area=50.0, area_source=lambda env, info: areas["a"])
    for a, success, expect in ((0.0, True, -0.01), (49.9, True, -0.01), (50.0, False, 10.0), (80.0, False, 10.0)):
        areas["a"] = a
        assert hook(None, {"is_success": success}) == expect  # the simulator's flag is ignored
    assert RF1()(None, {"is_success": True}) == 10.0 and RF1()(None, {"is_success": False}) == -0.01
    table = DetectorAreaTable({"tv": np.array([0.0, 60.0, 40.0])})
    detected = make_reward("RF1", area_source=table, goal_area=50.0)
    assert [detected(None, {"target": "tv", "pose_id": p}) for p in range(3)] == [-0.01, 10.0, -0.01]
    with pytest.raises(ValueError, match="goal_area"):
        RF1(goal_area=0.0)


def test_bad_hook_input():
    with pytest.raises(ValueError, match="k must be"):
        RF2(k=-1.0)
    with pytest.raises(ValueError, match="k must be"):
        IncrementalAreaReward(k=float("nan"))
    with pytest.raises(ValueError, match="reward name"):
        make_reward("RF3")
    assert isinstance(make_reward("ours", k=2.0), IncrementalAreaReward) and make_reward("ours", k=2.0).k == 2.0
    assert isinstance(make_reward("RF1"), RF1) and isinstance(make_reward("RF2"), RF2)
    with pytest.raises(ValueError, match="area_source"):
        IncrementalAreaReward(area_source=lambda env, info: -1.0)(None, {})
    with pytest.raises(ValueError, match=r"areas\['tv'\]"):
        DetectorAreaTable({"tv": np.array([1.0, -2.0])})
    with pytest.raises(ValueError, match=r"areas\['tv'\]"):
        DetectorAreaTable({"tv": np.zeros((2, 2))})
    table = DetectorAreaTable({"tv": np.array([0.0, 3.0])})
    with pytest.raises(ValueError, match="target 'sofa'"):
        table.area("sofa", 0)
    with pytest.raises(ValueError, match="pose_id"):
        table.area("tv", 2)
