"""Chapter 2's reward functions: the array step functions by hand, on given area sequences, and
inside the single env and the vector env (one implementation serves both)."""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import vgpl_edu.rewards as rewards_module
from vgpl_edu.agents.baselines import OraclePolicy
from vgpl_edu.rewards import (RF1, RF2, DetectorAreaTable, GroundTruthArea, GroundTruthBoxArea, IncrementalAreaReward,
                              SparseGoalReward, goal_area_threshold, incremental_area_reward, make_reward,
                              reward_sequence, rf1_reward, rf2_reward)


# ---------------------------------------------------------------- the step functions, on arrays
def test_step_functions_on_arrays_by_hand():
    # three episodes: a new record, a tie with the record, a smaller box
    reward, record = incremental_area_reward(np.array([5.0, 3.0, 1.0]), np.array([4.0, 3.0, 2.0]), k=2.0)
    assert reward.tolist() == [10.0, 0.0, 0.0] and record.tolist() == [5.0, 3.0, 2.0]
    assert rf2_reward(np.array([0.0, 5.0, 3.0]), k=0.5).tolist() == [0.0, 2.5, 1.5]
    assert rf1_reward(np.array([False, True])).tolist() == [-0.01, 10.0]
    r, rec = incremental_area_reward(7.0, 6.0, 1.0)  # single numbers work too (the single env)
    assert float(r) == 7.0 and float(rec) == 7.0


# ---------------------------------------------------------------- on given sequences
def test_incremental_reward_by_hand():
    # a_t:      0  5  3  5  8  none   nan  10   (a record is beaten only by a strictly larger box)
    # record:   0  5  5  5  8  8      8    10
    areas = [0, 5, 3, 5, 8, None, math.nan, 10]
    assert reward_sequence("ours", areas, k=2.0) == [0, 10, 0, 0, 16, 0, 0, 20]


def test_incremental_reward_first_steps_and_empty():
    assert reward_sequence("ours", [0, 0, 1]) == [0, 0, 1]  # a first area of 0 earns nothing
    assert reward_sequence("ours", [4, 2, 4]) == [4, 0, 0]  # the first positive box earns k a_0
    assert reward_sequence("ours", []) == []
    assert reward_sequence("ours", [None, None]) == [0, 0]  # no detection at all reads as area 0
    assert reward_sequence("ours", [3, 7], k=0.0) == [0, 0]


def test_incremental_return_is_the_discounted_sum_over_records():
    """Sec. 2.3.2: the return is gamma^i1 k a_i1 + ... + gamma^it k a_it over a_i1 < ... < a_it."""
    areas, k, gamma = [2, 1, 3, 3, 0, 6, 5], 0.5, 0.9
    records = [(0, 2), (2, 3), (5, 6)]  # (i, a_i) where the record grows, by hand
    ret = sum(gamma ** t * r for t, r in enumerate(reward_sequence("ours", areas, k)))
    assert ret == pytest.approx(sum(gamma ** i * k * a for i, a in records))


def test_rf1_and_rf2_by_hand():
    assert reward_sequence("RF2", [0, 5, 3, None], k=0.5) == [0, 2.5, 1.5, 0]  # k a_t at every step
    assert reward_sequence("RF1", at_goal=[False, False, True]) == [-0.01, -0.01, 10.0]
    with pytest.raises(ValueError, match="at_goal"):
        reward_sequence("RF1", [1, 2])
    with pytest.raises(ValueError, match="reward must be"):
        reward_sequence("RF3", [1, 2])


@pytest.mark.parametrize("name", ["ours", "RF2"])
def test_bad_areas_and_k(name):
    with pytest.raises(ValueError, match=r"areas\[2\]"):
        reward_sequence(name, [1, 2, -3])
    with pytest.raises(ValueError, match=r"\bk\b"):
        reward_sequence(name, [1, 2], k=-1.0)
    with pytest.raises(ValueError, match=r"areas\[0\]"):
        reward_sequence(name, [math.inf])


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
    ours = reward_sequence("ours", areas)[1:]
    assert sum(r > 0 for r in ours) >= 2  # the record grows more than once
    assert any(a > 0 and r == 0 for a, r in zip(areas[1:], ours))  # a seen box that earns nothing


def run_vector(house, hook, actions, seed=0):
    """The rewards a hook gives in the vector env (2 envs, env 0 replaying `actions`)."""
    env = gym.make_vec("vgpl/ObjectSearch-v0", num_envs=2, house=house, target="toilet", backend="tabulated",
                       observation=("depth10",), max_steps=200, reward_fn=hook)
    env.reset(seed=[seed, seed + 1])
    out = [float(env.step(np.array([a, 0]))[1][0]) for a in actions]
    env.close()
    return out


def test_hooks_in_an_episode(episode, single_house):
    areas, actions, infos = episode["areas"], episode["actions"], episode["infos"]
    k = 1 / (64 * 48)
    for hook, expected in ((IncrementalAreaReward(k), reward_sequence("ours", areas, k)[1:]),  # a_0: the reset view
                           (RF2(k), [k * a for a in areas[1:]]),
                           (RF1(), reward_sequence("RF1", at_goal=[i["is_success"] for i in infos[1:]]))):
        assert run_hook(single_house, hook, actions) == pytest.approx(expected), type(hook).__name__
        assert run_vector(single_house, hook, actions) == pytest.approx(expected), type(hook).__name__
    rf1 = run_hook(single_house, RF1(), actions)
    assert rf1[-1] == 10.0 and set(rf1[:-1]) == {-0.01}


def test_an_edit_to_the_step_function_changes_both_envs(episode, single_house, monkeypatch):
    """The envs call `vgpl_edu.rewards.incremental_area_reward` itself: a student's edit of the
    function notebook 01 shows changes what the policies train on."""
    actions = episode["actions"]
    before = run_hook(single_house, IncrementalAreaReward(1.0), actions)
    original = rewards_module.incremental_area_reward
    monkeypatch.setattr(rewards_module, "incremental_area_reward",
                        lambda area, record, k=1.0: (lambda r: (3.0 * r[0], r[1]))(original(area, record, k)))
    assert run_hook(single_house, IncrementalAreaReward(1.0), actions) == pytest.approx([3 * r for r in before])
    assert run_vector(single_house, IncrementalAreaReward(1.0), actions) == pytest.approx([3 * r for r in before])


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
    ctx = env.unwrapped.ctx
    n_poses = len(env.unwrapped.lattice)
    env.close()
    fake = (np.arange(n_poses) % 7).astype(float) * 10.0  # a "detector" that sees pose_id % 7 * 10 px
    pose_ids = [i["pose_id"] for i in episode["infos"]]
    for table in (DetectorAreaTable({"toilet": fake}), DetectorAreaTable({(single_house.name, "toilet"): fake})):
        rewards = run_hook(single_house, IncrementalAreaReward(1.0, area_source=table), episode["actions"])
        assert rewards == pytest.approx(reward_sequence("ours", fake[pose_ids])[1:])
        rewards = run_vector(single_house, RF2(2.0, area_source=table), episode["actions"])
        assert rewards == pytest.approx(list(2.0 * fake[pose_ids[1:]]))
    last = episode["infos"][-1]
    assert GroundTruthArea().per_pose(ctx, "toilet")[last["pose_id"]] == episode["areas"][-1]
    box = GroundTruthBoxArea().per_pose(ctx, "toilet")[last["pose_id"]]
    assert box == last["target_box"][2] * last["target_box"][3] >= last["target_area"]
    with pytest.raises(ValueError, match="poses"):
        DetectorAreaTable({"toilet": fake[:-1]}).per_pose(ctx, "toilet")
    with pytest.raises(ValueError, match="no entry for target 'toilet'"):
        DetectorAreaTable({"tv": fake}).per_pose(ctx, "toilet")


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


def test_rf1_from_the_detector(single_house):
    """RF1 with a goal size (the "RF1-detector" ablation) reads the area source, not the env's
    success flag; "RF1" itself is the env's goal test."""
    env = gym.make("vgpl/ObjectSearch-v0", house=single_house, target="toilet", backend="tabulated",
                   observation=("depth10",))
    ctx = env.unwrapped.ctx
    env.close()
    areas = np.array([0.0, 49.9, 50.0, 80.0] * (len(ctx.lattice) // 4 + 1))[:len(ctx.lattice)]
    hook = RF1(goal_area=50.0, area_source=DetectorAreaTable({"toilet": areas}))
    x = {k: v[:4] for k, v in hook.inputs(ctx, "toilet").items()}
    reward, _ = hook(x, np.array([True, True, False, False]), None)  # the simulator's flag is ignored
    assert reward.tolist() == [-0.01, -0.01, 10.0, 10.0]
    per_target = RF1(goal_area={"toilet": 60.0}, area_source=DetectorAreaTable({"toilet": areas}))
    assert per_target.inputs(ctx, "toilet")["at_goal"][:4].tolist() == [False, False, False, True]
    true_goal = make_reward("RF1")  # the dissertation's RF1: the env's goal test
    assert true_goal.inputs(ctx, "toilet") == {}
    assert true_goal({}, np.array([True, False]), None)[0].tolist() == [10.0, -0.01]
    detector = make_reward("RF1-detector", goal_area=50.0, area_source=DetectorAreaTable({"toilet": areas}))
    assert detector.inputs(ctx, "toilet")["at_goal"][:4].tolist() == [False, False, True, True]
    with pytest.raises(ValueError, match="goal_area"):
        RF1(goal_area=0.0)
    with pytest.raises(ValueError, match="needs goal_area"):
        make_reward("RF1-detector")


def test_bad_hook_input():
    with pytest.raises(ValueError, match="k must be"):
        RF2(k=-1.0)
    with pytest.raises(ValueError, match="k must be"):
        IncrementalAreaReward(k=float("nan"))
    with pytest.raises(ValueError, match="reward name"):
        make_reward("RF3")
    assert isinstance(make_reward("ours", k=2.0), IncrementalAreaReward) and make_reward("ours", k=2.0).k == 2.0
    assert isinstance(make_reward("RF2"), RF2) and isinstance(SparseGoalReward()({}, np.array([True]), None)[0],
                                                              np.ndarray)
    with pytest.raises(ValueError, match=r"areas\['tv'\]"):
        DetectorAreaTable({"tv": np.array([1.0, -2.0])})
    with pytest.raises(ValueError, match=r"areas\['tv'\]"):
        DetectorAreaTable({"tv": np.zeros((2, 2))})
    with pytest.raises(ValueError, match="Reward"):
        gym.make_vec("vgpl/ObjectSearch-v0", num_envs=2, house=0, reward_fn=lambda env, info: 1.0)
