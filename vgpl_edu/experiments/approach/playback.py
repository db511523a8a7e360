"""One test episode to watch (notebook 03): which of two methods' tests to show, and a test
episode as playback records, with the segmentation network's views at each pose if asked."""
from __future__ import annotations

from ...evaluation import EpisodeRecord
from ...playback import StepRecord, house_records
from ...world.draw import colorize_depth, colorize_semantic
from .tasks import KS, house_context, setting_tasks
from .views import predicted_views


def shown_test(method_records: list[EpisodeRecord], baseline_records: list[EpisodeRecord], k: int = max(KS)) -> int:
    """Which of the same tests to watch, two methods' records of them in the same order: the first
    where `method` succeeds within k times the minimal steps and the baseline does not; else the
    first where both do and `method` takes fewer steps; else the first where `method` succeeds
    within k x; else the first test (0). The notebook prints every test's outcome beside it, so the
    pick shows one episode, not the table's rate."""
    if len(method_records) != len(baseline_records) or not method_records:
        raise ValueError(f"give both methods' records of the same tests; got {len(method_records)} and "
                         f"{len(baseline_records)}")
    ok = [[r.success and r.steps <= k * r.min_steps for r in recs] for recs in (method_records, baseline_records)]
    rules = (lambda i: ok[0][i] and not ok[1][i],
             lambda i: ok[0][i] and ok[1][i] and method_records[i].steps < baseline_records[i].steps,
             lambda i: ok[0][i])
    for rule in rules:
        found = [i for i in range(len(method_records)) if rule(i)]
        if found:
            return found[0]
    return 0


PREDICTED_VIEWS = ("predicted semantic", "predicted depth")
"""the view names `episode_steps(..., predicted=True)` adds: the network's output at each pose"""


def episode_steps(record: EpisodeRecord, test: dict, setting: str, condition: str, budget: str,
                  max_steps: int | None = None, predicted: bool = False) -> list[StepRecord]:
    """A test episode as playback records (`vgpl_edu.playback.house_records`): its house (the
    test's house index among the condition's houses), its target with the target's goal poses and
    goal test, and the camera's images at every pose of `record.path`, the first `max_steps`
    actions. predicted: also the segmentation network's labels and depth there (`PREDICTED_VIEWS`,
    what methods d), e) and b-pred read; `views.predicted_views` of the budget's network)."""
    if record.path[:1] != [test["start"]]:
        raise ValueError(f"the record's path starts at {record.path[:1]}, the test at pose {test['start']}: "
                         "not this test's episode")
    house = setting_tasks(setting, condition, budget)[test["house"]][0]
    ctx = house_context(house)
    goal_ids, is_goal, _ = ctx.goals(test["target"])
    steps = house_records(ctx.house, ctx.lattice, record.path, test["target"], goals=goal_ids, is_goal=is_goal,
                          max_steps=max_steps)
    if predicted:
        labels, depth = predicted_views(house, budget)
        for s in steps:
            s.views[PREDICTED_VIEWS[0]] = colorize_semantic(labels[s.where])
            s.views[PREDICTED_VIEWS[1]] = colorize_depth(depth[s.where], ctx.camera.max_depth)
    return steps
