"""Chapter 3's episodes for the notebook: Figure 3.3's runs of several methods from one start, one run as
`vgpl_edu.playback` records (for `plotting.animate_episode`), and the training curves."""
from __future__ import annotations

from collections.abc import Sequence

from ...agents import hiem
from ...agents.hiem import HIEMPolicy
from ...evaluation import evaluate
from ...playback import StepRecord, house_records
from .models import model_entry, test_policy
from .tasks import HOUSE_3_1, LEARNED, TEST_SEED, SearchScale, search_task


def figure_3_3(budget: str, seed: int, methods=("DQN", "H-DQN", "HIEM-low", "HIEM"), target: str = "tv") -> dict:
    """Figure 3.3's episodes: each method's model of training seed `seed` from one start. The start
    is a qualitative sample, as the dissertation's: the first test task of Table 3.1 whose target is
    `target` and on which the last method (HIEM) succeeds, else the first with that target. Returns
    {"task", "runs": {method: (path, option labels or None)}, "records": {method: EpisodeRecord}}."""
    task = search_task(HOUSE_3_1)
    tests = task.test_tasks(SearchScale.at(budget).tests, TEST_SEED)
    candidates = [t for t in tests if t["target"] == target] or tests[:1]
    env = task.env(len(candidates))
    tried = evaluate(test_policy(methods[-1], HOUSE_3_1, budget, seed, env), env, episodes=len(candidates), seed=seed,
                     tasks=candidates, progress=False).records
    env.close()
    chosen = next((t for t, r in zip(candidates, tried) if r.success), candidates[0])
    runs, records = {}, {}
    for m in methods:
        env = task.env(1)
        policy = test_policy(m, HOUSE_3_1, budget, seed, env)
        record = evaluate(policy, env, episodes=1, seed=seed, tasks=[chosen], method=m, progress=False).records[0]
        options = None
        if isinstance(policy, HIEMPolicy):
            line = policy.timeline(0, record.steps)
            options = [f"{'random' if sg == hiem.RANDOM else 'approach ' + sg} ({who})"
                       for sg, who in zip(line["subgoals"], line["actors"])]
        runs[m], records[m] = (record.path, options), record
        env.close()
    return {"task": chosen, "runs": runs, "records": records}


def episode_records(path: Sequence[int], options: Sequence[str] | None, target: str, house_seed: int = HOUSE_3_1,
                    max_steps: int | None = None) -> list[StepRecord]:
    """One run of `figure_3_3` (its pose ids, start included, and the option label of each action,
    or None for a flat policy) as `vgpl_edu.playback` records, for `plotting.animate_episode`.

    The map shows the house with the target outlined and its goal poses; the views are the camera's;
    Phi is the target's share of the view; the reward is the env's extrinsic one (1 at a goal pose,
    `rewards.SparseGoalReward`) and the goal test the env's. Record t >= 1 carries the option that
    chose action t, the one that led to it (e.g. "approach sofa (proxy)": the sub-goal and who acted
    for it); the start the first option (proposed there), as the other chapters' playbacks show it. max_steps keeps the first max_steps actions.
    """
    path = [int(p) for p in path]
    if not path:
        raise ValueError("path: an empty path; give at least the start")
    if options is not None and len(options) != len(path) - 1:
        raise ValueError(f"options: one label per action ({len(path) - 1}); got {len(options)}")
    if max_steps is not None and max_steps < 0:
        raise ValueError(f"max_steps must be >= 0 or None; got {max_steps!r}")
    task = search_task(house_seed)
    ctx = task.context
    goals, is_goal, _ = ctx.goals(target)
    opts = None if options is None else [options[0] if options else None, *options]  # the start: the first option
    rewards = [1.0 if is_goal[p] else 0.0 for p in path[1:]]
    return house_records(task.house, ctx.lattice, path, target, goals=goals, is_goal=is_goal, camera=ctx.camera,
                         options=opts, rewards=rewards, max_steps=max_steps)


def learning_curves(budget: str, seed: int, methods=LEARNED, house_seed: int = HOUSE_3_1) -> dict[str, list]:
    """Each method's training curve of seed `seed` (from its model's training record): rows of
    (atomic step, success rate of the last 100 training episodes[, HIEM's alpha])."""
    return {m: model_entry(m, house_seed, budget, seed).extra["curve"] for m in ("proxy", *methods)}
