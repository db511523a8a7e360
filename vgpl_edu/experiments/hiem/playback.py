"""Chapter 3's episodes for the notebook: Figure 3.3's runs of several methods from one start, one run as
`vgpl_edu.playback` records (for `plotting.animate_episode`), and the training curves; and the methods'
runs over the whole test list of Table 3.1 (`test_list_runs`), from which a showcase episode is picked
by a stated rule (`evaluation.representative_episode`) and HIEM's use of its options is measured
(`OptionUse`)."""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ...agents import hiem
from ...agents.hiem import HIEMPolicy
from ...envs.records import EpisodeRecord
from ...evaluation import evaluate
from ...playback import StepRecord, house_records
from ...utils import TorchThreads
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
        options = option_labels(policy, 0, record.steps) if isinstance(policy, HIEMPolicy) else None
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


# ---------------------------------------------------------------- the whole test list, and HIEM's options on it
def option_labels(policy: HIEMPolicy, env: int, steps: int) -> list[str]:
    """The option label of each of an env's first `steps` actions ("approach sofa (extrinsic)": the
    sub-goal and who acted for it), as `figure_3_3` and `episode_records` take them."""
    line = policy.timeline(env, steps)
    return [f"{'random' if sg == hiem.RANDOM else 'approach ' + sg} ({who})"
            for sg, who in zip(line["subgoals"], line["actors"])]


@dataclass(frozen=True)
class RunOverTests:
    """One method's model of a training seed on Table 3.1's whole test list, in one run (the run the
    table's row measures: `tables.test_method`'s env, seeds and policy): each episode's record and,
    for a HIEM variant, each action's option label and the option use (`OptionUse`)."""

    method: str
    budget: str
    seed: int
    records: list[EpisodeRecord]
    options: list[list[str]] | None
    """per episode, one label per action (None: a flat policy)"""
    option_use: "OptionUse | None"

    @property
    def success(self) -> list[bool]:
        return [r.success for r in self.records]

    @property
    def spl(self) -> list[float]:
        """each episode's SPL term, S_i l_i / max(l_i, p_i) (0 for a failure)"""
        return [float(r.success) * r.min_steps / max(r.min_steps, r.steps, 1) for r in self.records]

    def episode(self, i: int) -> tuple[list[int], list[str] | None]:
        """Episode i's (path, option labels or None), as `figure_3_3`'s runs and `episode_records` take them."""
        return self.records[i].path, None if self.options is None else self.options[i]


@TorchThreads(1)
def test_list_runs(budget: str, seed: int, methods: Sequence[str] = ("DQN", "HIEM"), house_seed: int = HOUSE_3_1,
                   tests: int | None = None) -> dict[str, RunOverTests]:
    """Each method's model of training seed `seed` at `budget` on the house's fixed test list (its first
    `tests` pairs where given, else the budget's whole list), every episode at once, as Table 3.1 tests it."""
    task = search_task(house_seed)
    pairs = task.test_tasks(SearchScale.at(budget).tests, TEST_SEED)[:tests]
    runs = {}
    for m in methods:
        env = task.env(len(pairs))
        policy = test_policy(m, house_seed, budget, seed, env)
        records = evaluate(policy, env, episodes=len(pairs), seed=seed, tasks=pairs, method=m, progress=False).records
        env.close()
        labels = use = None
        if isinstance(policy, HIEMPolicy):
            labels = [option_labels(policy, j, r.steps) for j, r in enumerate(records)]
            use = OptionUse.measure(policy, records)
        runs[m] = RunOverTests(m, budget, seed, records, labels, use)
    return runs


COLLAPSED_SHARE = 0.5
"""a hierarchy is read as collapsed where at least this share of its options last a single atomic step (a
sub-goal may take up to `HIEMConfig.max_option_steps`): the high level then re-chooses at almost every step, as a flat policy would"""


@dataclass(frozen=True)
class OptionUse:
    """How a HIEM variant's options ran over its test episodes (the counted steps of each episode):
    how many it started, how long they lasted, term(s, g, sg) where it could end them, and how many
    it ended (the others were forced to end: sub-goal reached, out of view, `max_option_steps`, or the
    episode's end cut them)."""

    episodes: int
    options: int
    """options started"""
    mean_length: float
    """atomic steps per option (an option the episode's end cut counted to there)"""
    median_length: float
    one_step_share: float
    """the share of the options that lasted one step"""
    mean_term: float | None
    """the mean of term(s, g, sg) of the held option at every step where term could end it (None: none
    such step, or a variant without a learned term)"""
    term_share: float
    """the share of the options (after each episode's first) that term ended"""
    max_option_steps: int = 25
    """the steps after which an option is ended whatever term says (`HIEMConfig.max_option_steps`)"""

    @classmethod
    def measure(cls, policy: HIEMPolicy, records: Sequence[EpisodeRecord]) -> "OptionUse":
        """From a `HIEMPolicy`'s `log` and `terms` after one batch of `evaluate` (env j: episode j)."""
        lengths, terms, by_term, later = [], [], 0, 0
        for j, r in enumerate(records):
            starts = [t for t in range(r.steps) if int(policy.log[t][2][j]) == 0]
            lengths += np.diff(starts + [r.steps]).tolist()
            held = [float(policy.terms[t][j]) for t in range(1, r.steps)]
            terms += [v for v in held if not np.isnan(v)]
            later += len(starts) - 1
            by_term += sum(not np.isnan(policy.terms[t][j]) for t in starts[1:])
        if not lengths:
            raise ValueError("no step in the records: nothing to measure")
        return cls(episodes=len(records), options=len(lengths), mean_length=float(np.mean(lengths)),
                   median_length=float(np.median(lengths)), one_step_share=float(np.mean(np.equal(lengths, 1))),
                   mean_term=float(np.mean(terms)) if terms else None,
                   term_share=by_term / later if later else 0.0, max_option_steps=policy.cfg.max_option_steps)

    @property
    def collapsed(self) -> bool:
        """Whether at least `COLLAPSED_SHARE` of the options lasted a single step."""
        return self.one_step_share >= COLLAPSED_SHARE

    def describe(self, who: str) -> str:
        """The measurement in words, and what it says about the hierarchy (chosen by `collapsed`, the rule
        stated); `who` names the model ("HIEM's `paper` model (training seed 1)")."""
        term = ("" if self.mean_term is None else
                f" Where term(s, g, sg) could end the option held, it averaged {self.mean_term:.2f}, and it ended "
                f"{self.term_share:.0%} of the options (the others were forced to end: sub-goal reached, out of view, "
                f"{self.max_option_steps} steps).")
        head = (f"Over the {self.episodes} test episodes of {who}: {self.options} options, {self.mean_length:.1f} "
                f"atomic steps each on average (median {self.median_length:g}), {self.one_step_share:.0%} of them a "
                f"single step.{term}")
        rule = (f"the rule: a hierarchy has collapsed where at least {COLLAPSED_SHARE:.0%} of its options last a single "
                f"step, of the {self.max_option_steps} a sub-goal may take")
        if self.collapsed:
            return (head + " The hierarchy has collapsed: the high level picks a sub-goal again at almost every "
                    "step, so the agent acts much like a flat policy over atomic actions, and its sub-goals are not "
                    f"the multi-step approaches of section 3.3.1 ({rule}).")
        return head + f" The options last: a sub-goal is held for several steps, as section 3.3.1 describes ({rule})."
