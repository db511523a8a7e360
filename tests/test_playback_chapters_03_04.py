"""The playback helpers of notebooks 03 and 04: which chapter-4 test episode is shown and its
records (`experiments.approach`), and chapter 5.4.1's recorded episodes and flat baselines as
records (`experiments.goal_grid`)."""
import math

import numpy as np
import pytest

from vgpl_edu.agents.hrl_grg import RANDOM, evaluate_hierarchical
from vgpl_edu.envs.records import EpisodeRecord
from vgpl_edu.experiments import approach as A
from vgpl_edu.experiments.approach import playback as AP
from vgpl_edu.experiments import goal_grid as G
from vgpl_edu.playback import StepRecord, goal_name


def _record(success: bool, steps: int, min_steps: int, path=None) -> EpisodeRecord:
    return EpisodeRecord(episode=0, seed=0, target="tv", success=success, steps=steps, min_steps=min_steps,
                         total_reward=0.0, discounted_reward=0.0, path=list(path or []))


# ---------------------------------------------------------------- chapter 4
def test_shown_test_prefers_where_the_method_beats_the_baseline():
    ours = [_record(False, 30, 4), _record(True, 8, 4), _record(True, 6, 4), _record(True, 10, 4)]
    base = [_record(True, 4, 4), _record(True, 12, 4), _record(True, 5, 4), _record(False, 1000, 4)]
    assert A.shown_test(ours, base) == 3  # ours within 5x, the baseline not
    assert A.shown_test(ours[:3], base[:3]) == 1  # both within 5x, ours faster
    assert A.shown_test(ours[:3], base[:3], k=1) == 0  # none of ours within 1x: the first test
    # ours succeeds within k x but slower than the baseline, which succeeds too: the third rule
    assert A.shown_test([_record(False, 30, 4), _record(True, 9, 4)], [_record(True, 4, 4), _record(True, 5, 4)]) == 1
    with pytest.raises(ValueError, match="same tests"):
        A.shown_test(ours, base[:2])
    with pytest.raises(ValueError, match="same tests"):
        A.shown_test([], [])


def test_run_tests_keeps_the_fixed_list_and_episode_steps_follow_the_path():
    """Method a) (random: no model to train) on the first start of each new object of setting 1 at
    smoke: the tests are the first of each target's block of the fixed list, and the records of an
    episode follow its pose ids, with the target's goal test."""
    tests, records = A.run_tests("a", "s1", "new", "smoke", 1, houses=1, per_target=1)
    full = A.test_tasks(A.setting_tasks("s1", "new", "smoke"), A.ApproachScale.at("smoke").tests)
    targets = A.setting_tasks("s1", "new", "smoke")[0][1]
    assert [t["target"] for t in tests] == list(targets) and all(t in full for t in tests)
    assert [t["start"] for t in tests] == [next(f["start"] for f in full if f["target"] == t) for t in targets]
    assert len(records) == len(tests) and all(r.path[0] == t["start"] for r, t in zip(records, tests))
    r, t = records[0], tests[0]
    steps = A.episode_steps(r, t, "s1", "new", "smoke")
    assert [s.where for s in steps] == r.path and len(steps) == r.steps + 1
    ctx = A.house_context(A.S1_HOUSE)
    _, is_goal, _ = ctx.goals(t["target"])
    assert [s.success for s in steps] == [bool(is_goal[p]) for p in r.path]
    assert set(steps[0].views) == {"rgb", "semantic", "depth"} and steps[0].phi is not None
    assert len(A.episode_steps(r, t, "s1", "new", "smoke", max_steps=2)) == min(3, len(r.path))
    with pytest.raises(ValueError, match="not this test's episode"):
        A.episode_steps(r, {**t, "start": r.path[0] + 1}, "s1", "new", "smoke")
    with pytest.raises(ValueError, match="per_target"):
        A.run_tests("a", "s1", "new", "smoke", 1, per_target=0)


def test_episode_steps_adds_the_networks_views(monkeypatch):
    """predicted=True adds the network's labels and depth at each pose of the path (faked here, so
    that no network is trained), coloured as the camera's."""
    from vgpl_edu.world.draw import colorize_depth, colorize_semantic

    ctx = A.house_context(A.S1_HOUSE)
    target = A.setting_tasks("s1", "new", "smoke")[0][1][0]
    start = int(ctx.start_poses(target, "visible")[0])
    path = [start, int(ctx.lattice.next_pose[start, 0]), int(ctx.lattice.next_pose[start, 4])]
    n = len(ctx.lattice)
    labels = np.zeros((n, *ctx.table.semantic.shape[1:]), np.uint8)
    labels[path[1]] = 3
    depth = np.full((n, *ctx.table.depth.shape[1:]), 2.0, np.float32)
    calls = []
    monkeypatch.setattr(AP, "predicted_views", lambda seed, budget: calls.append((seed, budget)) or (labels, depth))
    steps = A.episode_steps(_record(False, 2, 5, path), {"house": 0, "target": target, "start": start},
                            "s1", "new", "smoke", predicted=True)
    assert calls == [(A.S1_HOUSE, "smoke")]
    assert all(set(A.PREDICTED_VIEWS) <= set(s.views) for s in steps)
    assert np.array_equal(steps[1].views["predicted semantic"], colorize_semantic(labels[path[1]]))
    assert np.array_equal(steps[2].views["predicted depth"], colorize_depth(depth[path[2]], ctx.camera.max_depth))


# ---------------------------------------------------------------- chapter 5.4.1
def _trace() -> dict:
    """A hand-made trace of `evaluate_hierarchical(..., records=True)`: two options on test map 100
    towards g2, the second still running when the episode ends."""
    cells = [(14, 11), (14, 10), (14, 9), (13, 9), (12, 9)]
    return {"map": 100, "goal": 2, "start": cells[0], "min_steps": 6, "cells": cells, "subgoals": [1, 1, 2, 2],
            "options": [{"subgoal": 1, "first": 0, "last": 2, "plan": [1, 2], "plan_value": 0.5,
                         "ended": "sub-goal reached"},
                        {"subgoal": 2, "first": 2, "plan": [2], "plan_value": 1.0}],
            "success": False, "steps": 4}


def test_trace_steps_give_the_subgoal_and_plan_per_step():
    steps = G.trace_steps(_trace())
    assert [s.where for s in steps] == [r * 16 + c for r, c in _trace()["cells"]]
    assert [s.option for s in steps] == ["g1", "g1", "g1", "g2", "g2"]
    assert [s.grg_path for s in steps] == [("g1", "g2")] * 3 + [("g2",)] * 2
    assert [s.action for s in steps] == [None, "left", "left", "up", "up"]
    assert "GRG path: g1 > g2" in steps[1].detail() and set(steps[0].views) == {"window"}
    assert len(G.trace_steps(_trace(), max_steps=2)) == 3
    hdqn = _trace()
    for o in hdqn["options"]:
        o["plan_value"] = math.nan  # no GRG: H-DQN's options have no plan
    assert all(s.grg_path is None for s in G.trace_steps(hdqn))
    rand = _trace()
    rand["options"][0]["subgoal"], rand["subgoals"][:2] = RANDOM, [RANDOM] * 2
    rand["options"][0]["plan"] = [RANDOM, 2]
    assert G.trace_steps(rand)[1].option == "random" and G.trace_steps(rand)[1].grg_path == ("random", "g2")
    bad = _trace()
    bad["subgoals"] = bad["subgoals"][:-1]
    with pytest.raises(ValueError, match="one sub-goal per action"):
        G.trace_steps(bad)


def test_trace_steps_of_a_recorded_episode_match_its_subgoals():
    """A real recorded test episode (smoke HRL-GRG, trained in seconds where not cached): the record
    of step t names the sub-goal that chose its action, and the plan is that option's."""
    agent = G.hierarchical("hrl-grg", "smoke")
    run = evaluate_hierarchical(agent, G.test_tasks("unseen", 2), seed=1, records=True)
    trace = run.traces[0]
    steps = G.trace_steps(trace)
    assert len(steps) == trace["steps"] + 1 and all(isinstance(s, StepRecord) for s in steps)
    assert [s.option for s in steps[1:]] == [goal_name(g) for g in trace["subgoals"]]
    for o in trace["options"]:
        for t in range(o["first"] + 1, o.get("last", trace["steps"]) + 1):
            assert steps[t].grg_path == tuple(goal_name(v) for v in o["plan"])


def test_flat_episode_on_one_task():
    """Oracle (no model) on a test task walks a shortest path: the records end at the goal."""
    task = G.test_tasks("unseen", 1)[0]
    rec = G.flat_episode("Oracle", "smoke", task)
    assert rec.success and rec.steps == rec.min_steps
    steps = G.flat_steps(rec, task)
    assert steps[0].where == task["start"][0] * 16 + task["start"][1] and steps[-1].success
    assert steps[-1].reward == 1.0 and not any(s.success for s in steps[:-1])
    assert all(s.option is None and s.grg_path is None for s in steps)
    assert len(G.flat_steps(rec, task, max_steps=1)) == 2
    with pytest.raises(ValueError, match="not this task's episode"):
        G.flat_steps(rec, {**task, "start": (0, 0)})
    with pytest.raises(ValueError, match="flat DQN"):
        G.flat_episode("HRL-GRG", "smoke", task)
