"""Notebook 04b's playback: one test episode of a cell, run alone by HRL-GRG and by the baseline its
table sets against it, as playback records with the option and the GRG's plan of each step."""
from __future__ import annotations

from collections.abc import Sequence

from ...agents import grg_search as grg_agent
from ...agents.search import MultiSearchTask
from ...envs.records import EpisodeRecord
from ...evaluation import evaluate
from ...playback import StepRecord, house_records
from ...utils import TorchThreads
from .methods import HIERARCHICAL
from .models import CHAPTER, model_name, policy_on
from .tasks import SETTINGS, TEST_EPSILON, check_choice, fixed_tests

PLAYBACK_BASELINE = {"rooms": "SCENE PRIORS", "house": "HRL", "houses": "HRL"}
"""The method a setting's table sets against HRL-GRG, shown beside it in an animation: Table 5.5's SCENE PRIORS in
the rooms; in Table 5.6's houses HRL, the same hierarchy without the GRG."""


def playback_baseline(setting: str, budget: str, seed: int = 1) -> str:
    """The baseline an animation shows beside HRL-GRG: `PLAYBACK_BASELINE[setting]` where its `budget` model of
    training seed `seed` is shipped (data/models/grg_search/<budget>/), else Random, which needs no model (so that a
    budget without shipped models, smoke, trains nothing for the picture)."""
    check_choice("setting", setting, tuple(SETTINGS))
    method = PLAYBACK_BASELINE[setting]
    return method if CHAPTER.shipped_file(budget, model_name(method, setting, seed)).exists() else "Random"


@TorchThreads(1)
def cell_episode(method: str, setting: str, cell: tuple[str, str], budget: str, seed: int, k: int = 0
                 ) -> tuple[EpisodeRecord, list[str] | None]:
    """Episode k of a test cell's fixed list (the tasks `test_cell` runs: the same house, target and start for every
    method), run alone by a method's model of training seed `seed` and reset with the seed `test_cell` gives that
    episode (seed + k). Returns its record and, for HRL and HRL-GRG, the sub-goal of each step (`run_episodes`'
    `subgoals`: a category or "random"); None for the flat methods."""
    spec = SETTINGS[setting]["cells"][cell]
    task, tests = fixed_tests(spec, budget)
    if not 0 <= k < len(tests):
        raise ValueError(f"k must be in [0, {len(tests)}): the cell's test episodes at {budget}; got {k}")
    actor = policy_on(method, setting, spec, budget, seed)
    if method in HIERARCHICAL:
        labels: list = []
        record = grg_agent.evaluate_grg_search(actor, [tests[k]], seed=seed + k, epsilon=TEST_EPSILON,
                                               subgoals=labels)[0]
        return record, labels[0]
    env = task.env(1)
    try:
        record = evaluate(actor, env, 1, seed=seed + k, tasks=[tests[k]], progress=False).records[0]
    finally:
        env.close()
    return record, None


def option_name(subgoal: str) -> str:
    """A sub-goal as the option it runs: "approach <category>", or "random" (the random low level)."""
    return subgoal if subgoal == "random" else f"approach {subgoal}"


def grg_plans(agent: grg_agent.GRGSearchAgent, target: str, subgoals: Sequence[str]) -> list[tuple[str, ...] | None]:
    """The GRG's plan tau*(sg, g) from each step's sub-goal (a category, or "random") to the target g, as node names
    (node K is "random"): the path whose categories after sg end the option early when they appear. None where
    C(tau*) = 0 (no plan) and everywhere for a method that plans on no GRG (HRL)."""
    if not agent.cfg.uses_grg:
        return [None] * len(subgoals)
    names = [*agent.nodes.categories, "random"]
    goal, plans = agent.nodes.node(target), {}
    for s in set(subgoals):
        path, value = agent.grg.plan(names.index(s), goal)
        plans[s] = tuple(names[v] for v in path) if value > 0 else None
    return [plans[s] for s in subgoals]


def search_playback(task: MultiSearchTask, record: EpisodeRecord, subgoals: Sequence[str] | None = None,
                    agent: grg_agent.GRGSearchAgent | None = None, max_steps: int | None = None) -> list[StepRecord]:
    """One search episode of `task` (an `EpisodeRecord` of its test loop) as playback records
    (`playback.house_records`): its house and lattice, the target's goal poses and goal test, and with `subgoals`
    (one per action, `run_episodes`' list) the option of each step, named as in `plot_option_trajectory`
    (`option_name`), with `agent` also the GRG's plan of each step (`grg_plans`): at t >= 1 the option that chose
    the action into step t, at t = 0 the first option (proposed at the start), as the other chapters' playbacks
    show them. `max_steps` keeps the first max_steps actions."""
    if not 0 <= record.house < len(task.tasks):
        raise ValueError(f"the record's house {record.house!r} is not one of the task's {len(task.tasks)} houses")
    path = list(record.path)
    if subgoals is not None and len(subgoals) != len(path) - 1:
        raise ValueError(f"subgoals: {len(subgoals)} for {len(path) - 1} actions (one per action)")
    options = plans = None
    if subgoals is not None:
        subs = list(subgoals)
        subs = subs[:1] + subs  # the start shows the first option
        options = [option_name(s) for s in subs] if subs else [None]
        if agent is not None:
            plans = grg_plans(agent, record.target, subs) if subs else [None]
    house = task.tasks[record.house]
    ids, flags, _ = house.context.goals(record.target)
    return house_records(house.house, house.context.lattice, path, record.target, goals=ids, is_goal=flags,
                         options=options, grg_paths=plans,
                         max_steps=None if max_steps is None else max(int(max_steps), 0))
