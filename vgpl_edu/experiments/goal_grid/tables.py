"""Tables 5.1, 5.3 and 5.4: every method tested on the fixed tasks (`test_tasks`), its rows over the
training seeds (means with 95% t intervals over the seeds, `utils.stats`), and the dissertation's
claims judged on the rows' per-seed values (`utils.stats.compare`; `base.claim`, stable ids such as
"table5.3/sr_above/HRL-GRG/H-DQN"). Table 5.3's comparisons with a learned baseline (DQN, H-DQN) hold
only where that baseline's SR is above Random's (`utils.stats.against_learned`); Tables 5.1 and 5.4
have no Random row, so their comparisons are not gated."""
from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from ...agents import dqn, hrl_grg
from ...agents.baselines import OraclePolicy, RandomPolicy
from ...agents.dqn import DQNPolicy
from ...agents.hrl_grg import evaluate_hierarchical
from ...evaluation import EpisodeRecord, EvaluationResult, evaluate
from ...graphs.grg import GoalsRelationalGraph
from ...utils import TorchThreads
from ...utils.stats import (DOES_NOT_HOLD, HOLDS, NOT_SEPARATED, Comparison, against_learned, compare, defined,
                            seed_fields)
from ...utils.training import training_fields
from ...world.gridworld import NUM_GOALS
from ..base import Table, claim
from .models import cache_key, flat_dqn, hierarchical, model_entry, model_keys, train_missing, training_seconds
from .tasks import CHAPTER, METHOD_KEYS, METHOD_NAMES, METRICS, OPTION_KEYS, SPLITS, TEST_EPSILON, GridScale, test_tasks


# ---------------------------------------------------------------- evaluation
def evaluate_method(method: str, budget: str, tasks: list[dict], seed: int) -> EvaluationResult:
    """One method's model of training seed `seed` on fixed tasks (its test draws seeded with the
    same number; epsilon 0.1 for the learned methods), all tasks at once: Oracle, Random and the
    flat DQNs act on a vector env of one env per task (`vgpl_edu.evaluation.evaluate`), the
    hierarchical methods run their two-level loop."""
    key = METHOD_KEYS.get(method)
    if method in ("Oracle", "Random") or key in dqn.VARIANTS:
        env = gym.make_vec("vgpl/GoalGrid-v0", num_envs=len(tasks), maps="test")
        if method == "Oracle":
            policy = OraclePolicy(env, seed=seed)
        elif method == "Random":
            policy = RandomPolicy.for_env(env, seed=seed)
        else:
            policy = DQNPolicy(flat_dqn(key, budget, seed), key, epsilon=TEST_EPSILON, seed=seed)
        return evaluate(policy, env, episodes=len(tasks), seed=seed, tasks=tasks, method=method, progress=False)
    if key is None:
        raise ValueError(f"method must be one of Oracle, Random, {', '.join(METHOD_NAMES.values())}; got {method!r}")
    run = evaluate_hierarchical(hierarchical(key, budget, seed), tasks, seed, epsilon=TEST_EPSILON, records=True)
    records = [EpisodeRecord(episode=i, seed=seed + i, target=f"g{t['goal']}", success=bool(run.success[i]),
                             steps=int(run.steps[i]), min_steps=int(run.min_steps[i]),
                             total_reward=float(run.returns[i]),
                             discounted_reward=0.99 ** int(run.steps[i]) if run.success[i] else 0.0)
               for i, t in enumerate(tasks)]
    result = EvaluationResult(records, method=method)
    result.options = option_outcomes(run.traces)  # why the options ended (the rows' "subgoal_reached", ...)
    return result


def option_outcomes(traces: list[dict]) -> dict[str, float]:
    """Why the options of recorded hierarchical test episodes ended: `subgoal_reached`, the share
    of options heading for a goal (not the random sub-goal) that reached it within N_max^l low-level
    steps; `ended_by_cap`, the share of all options that ran out of those steps; `ended_early`, the
    share that ended because a goal on the plan came into view (termination)."""
    options = [o for t in traces for o in t["options"] if "ended" in o]
    towards = [o for o in options if o["subgoal"] != hrl_grg.RANDOM]
    share = lambda xs, cond: round(float(np.mean([cond(o) for o in xs])), 4) if xs else None  # noqa: E731
    return {"subgoal_reached": share(towards, lambda o: o["ended"] in ("sub-goal reached", "goal reached")),
            "ended_by_cap": share(options, lambda o: o["ended"].endswith("low-level steps")),
            "ended_early": share(options, lambda o: o["ended"] == "a goal on its plan appeared")}


def failed_min_steps(result: EvaluationResult) -> float | None:
    """Mean shortest-path steps of the tasks a method failed (MS is the successful ones')."""
    failed = [r.min_steps for r in result.records if not r.success]
    return round(float(np.mean(failed)), 2) if failed else None


@TorchThreads(1)  # small networks: one thread is the fastest on a few cores
def seed_results(method: str, budget: str, seed: int) -> dict[str, dict]:
    """One test job: a method's model of training seed `seed` on every split's fixed tasks:
    {split: SR, SPL, AS, MS, `MS_failed` (`failed_min_steps`) and, for a hierarchical method,
    `option_outcomes`}."""
    n, out = GridScale.at(budget).tasks, {}
    for split in SPLITS:
        r = evaluate_method(method, budget, test_tasks(split, n), seed)
        out[split] = r.summary() | {"MS_failed": failed_min_steps(r)} | getattr(r, "options", {})
    return out


def method_rows(method: str, seeds: Sequence[int], per_seed: Mapping[int, dict[str, dict]]) -> list[dict]:
    """A method's rows (one per split) from its `seed_results` per training seed: each metric's mean
    over the seeds, its 95% t interval over them (`SR_ci`, ...; SR's spread floored at the binomial
    one of its `episodes` test tasks, `utils.stats.interval`) and the per-seed values (`SR_seeds`,
    ...), `n_seeds` and `episodes` (test tasks per seed and split). AS and MS are undefined for a
    seed without a success; their mean and interval use the seeds that have one (`AS_seeds` keeps
    None for the others). Also the means over the seeds of `MS_failed` and, for the hierarchical
    methods, of `option_outcomes`."""
    rows = []
    for split in SPLITS:
        per = [per_seed[seed][split] for seed in seeds]
        row = {"method": method, "split": split}
        episodes = min(int(p["episodes"]) for p in per) if all("episodes" in p for p in per) else None
        for k in METRICS:
            row |= seed_fields(k, [float(p[k]) for p in per], trials=episodes if k == "SR" else None)
        row["n_seeds"] = len(seeds)
        if episodes is not None:
            row["episodes"] = episodes
        for k in ("MS_failed", *OPTION_KEYS):  # what the failures were, where the options fell short (means)
            values = [p.get(k) for p in per]
            if any(v is not None for v in values):
                row[k] = round(float(np.mean([v for v in values if v is not None])), 4)
        rows.append(row)
    return rows


def evaluate_methods(methods: list[str], budget: str, seeds: tuple[int, ...] | None = None) -> list[dict]:
    """The rows (method, split) of `methods` (`method_rows`), tested here, in this process; `seeds`
    None: the budget's training seeds."""
    seeds = tuple(seeds) if seeds else GridScale.at(budget).train_seeds
    return [r for m in methods for r in method_rows(m, seeds, {s: seed_results(m, budget, s) for s in seeds})]


def chain_fraction(grg: GoalsRelationalGraph) -> float:
    """Share of goals whose strongest outgoing GRG edge points to a neighbour in its own chain."""
    strongest = grg.strongest_edges()
    hits = []
    for i in range(NUM_GOALS):
        if i in strongest:
            chain = range(0, 8) if i < 8 else range(8, 16)
            hits.append(strongest[i] in {i - 1, i + 1} and strongest[i] in chain)
    return float(np.mean(hits)) if hits else 0.0


CHANCE_CHAIN_FRACTION = (12 * 2 / 16 + 4 * 1 / 16) / 16  # strongest edges drawn at random: about 0.11


# ---------------------------------------------------------------- claims
def above(a, b, trials: int | None = None) -> str:
    """Does "a above b" hold for two lists of per-seed values (two methods: unpaired)? The verdict of
    `utils.stats.compare` (Welch's t interval of the difference of the means; `trials`: the values are
    success rates over that many test tasks): "holds", "not separated at this budget" or "does not hold"."""
    return compare(a, b, trials=trials).verdict


def _row(rows: list[dict], method: str, split: str) -> dict | None:
    return next((r for r in rows if r["method"] == method and r["split"] == split), None)


def _sr(rows: list[dict], method: str, split: str) -> list[float]:
    """A row's per-seed SR, the defined ones (`SR_seeds`; files written before the training seeds: `SR_per_seed`)."""
    r = _row(rows, method, split)
    if r is None:
        raise ValueError(f"no row for {method!r} on split {split!r}")
    return defined(r["SR_seeds"] if "SR_seeds" in r else r["SR_per_seed"])


def _trials(rows: list[dict], split: str, episodes: int | None, *methods: str) -> int | None:
    """The test tasks behind each seed's SR of `methods` on `split`: the rows' `episodes` (the fewest),
    else `episodes` (the result's budget's tasks per split; rows written before they carried it)."""
    found = [r["episodes"] for m in methods if (r := _row(rows, m, split)) is not None and r.get("episodes")]
    return min(found) if found else episodes


def sr_comparison(rows: list[dict], method: str, other: str, split: str = "unseen",
                  episodes: int | None = None) -> Comparison:
    """`method`'s SR against `other`'s on `split` (`compare`, unpaired: two methods' trainings). Where
    `other` is a learned baseline and the rows hold a Random row, gated by `against_learned`: where
    `other`'s SR is not above Random's, the verdict is "baseline did not learn"."""
    trials = _trials(rows, split, episodes, method, other, "Random")
    comparison = compare(_sr(rows, method, split), _sr(rows, other, split), trials=trials)
    if other not in ("Random", "Oracle") and _row(rows, "Random", split) is not None:
        learned = compare(_sr(rows, other, split), _sr(rows, "Random", split), trials=trials)
        comparison = against_learned(comparison, learned)
    return comparison


def _sr_above(table: str, rows: list[dict], method: str, other: str, episodes: int | None) -> dict:
    """The claim "`method` above `other` on unseen goals (SR)" of a table (`sr_comparison`)."""
    c = sr_comparison(rows, method, other, "unseen", episodes)
    return claim(f"{table}/sr_above/{method}/{other}", table, f"{method} above {other} on unseen goals (SR)",
                 c.verdict, **c.fields())


def table_5_1_claims(rows: list[dict], episodes: int | None = None) -> list[dict]:
    """Table 5.1: the goal-agnostic DQN generalizes to unseen goals better than DQN_ONEHOT and DQN_FULL
    (the table has no Random row: the comparisons are not gated). `episodes`: test tasks per seed and
    split where the rows do not say."""
    return [_sr_above("table5.1", rows, "DQN", other, episodes) for other in ("DQN_ONEHOT", "DQN_FULL")]


def table_5_3_claims(rows: list[dict], episodes: int | None = None) -> list[dict]:
    """Table 5.3: HRL-GRG above H-DQN and DQN on unseen goals (each gated on that baseline's SR above
    Random's, `sr_comparison`); its GRG finds the goal chains: the per-seed chain fractions
    (`grg_chain_fraction_seeds`) above one half (`compare`, paired with the constant: Student's t of
    the seeds' fractions minus one half; they are read from the trained GRGs, no test tasks behind them)."""
    out = [_sr_above("table5.3", rows, "HRL-GRG", other, episodes) for other in ("H-DQN", "DQN")]
    row = next((r for r in rows if r["method"] == "HRL-GRG" and r.get("grg_chain_fraction") is not None), None)
    if row is not None:
        frac = row["grg_chain_fraction"]
        fracs = defined(row.get("grg_chain_fraction_seeds") or [frac])
        c = compare(fracs, [0.5] * len(fracs), paired=True)
        text = f"the GRG finds the goal chains (chain fraction {frac:.2f}; chance {CHANCE_CHAIN_FRACTION:.2f})"
        out.append(claim("table5.3/grg_chains/HRL-GRG", "table5.3", text, c.verdict, chain_fraction=frac,
                         **c.fields()))
    return out


def table_5_4_claims(rows: list[dict], episodes: int | None = None) -> list[dict]:
    """Table 5.4: -relation is the most harmful ablation (-termination's and -high-level's SR each above
    -relation's), and each role of the GRG and of the high level helps (HRL-GRG above each ablation) on
    unseen goals. The table has no Random row: the comparisons are not gated."""
    trials = _trials(rows, "unseen", episodes, "-relation", "-termination", "-high-level")
    found = {other: compare(_sr(rows, other, "unseen"), _sr(rows, "-relation", "unseen"), trials=trials)
             for other in ("-termination", "-high-level")}
    verdicts = [c.verdict for c in found.values()]
    word = HOLDS if all(v == HOLDS for v in verdicts) else DOES_NOT_HOLD if DOES_NOT_HOLD in verdicts else NOT_SEPARATED
    closest = min(found, key=lambda k: found[k].effect)  # the runner-up: the effect the claim rests on
    return [claim("table5.4/most_harmful/-relation", "table5.4",
                  "-relation is the most harmful ablation on unseen goals (SR)", word, **found[closest].fields(),
                  closest=closest, comparisons={k: c.as_dict() for k, c in found.items()}),
            *(_sr_above("table5.4", rows, "HRL-GRG", other, episodes) for other in ("-relation", "-termination",
                                                                                     "-high-level"))]


# ---------------------------------------------------------------- the tables
@dataclass(frozen=True)
class GridTable(Table):
    """One of the chapter's tables: its methods, the dissertation's rows and its claims. Its test
    jobs are (method, budget, training seed), each on every split (`seed_results`)."""

    CHAPTER = CHAPTER

    methods: tuple[str, ...]
    judge: Callable[[list[dict], int | None], list[dict]]
    """the table's claims from its rows and the test tasks per seed and split (`table_5_1_claims`, ...)"""

    def default_seeds(self, budget: str) -> Sequence[int]:
        return GridScale.at(budget).train_seeds

    def train(self, budget: str, seeds: Sequence[int], options=None) -> int:
        return train_missing(self.methods, budget, seeds, options)

    def model_entries(self, budget: str, seeds: Sequence[int]) -> Iterable:
        return (model_entry(key, budget, seed) for seed in seeds for key in model_keys(self.methods))

    def test_jobs(self, budget: str, seeds: Sequence[int]) -> list[tuple]:
        return [(method, budget, seed) for method in self.methods for seed in seeds]

    test_job = staticmethod(seed_results)

    def rows(self, budget: str, seeds: Sequence[int], results: dict[tuple, dict]) -> tuple[list[dict], dict]:
        """`method_rows` per method, with each row's mean training time per model and, for HRL-GRG,
        the share of its GRG's strongest edges that find the chains (`chain_fraction`) per seed."""
        rows = [r for m in self.methods for r in method_rows(m, seeds, {s: results[m, budget, s] for s in seeds})]
        for r in rows:  # training happened in this run or an earlier one; the cache says how long
            times = [training_seconds(r["method"], budget, seed) for seed in seeds]
            r["train_seconds"] = None if None in times else round(float(np.mean(times)), 1)  # per model
            if r["method"] in METHOD_KEYS:  # did it learn: its training success over the first and last tenth
                r |= training_fields([model_entry(METHOD_KEYS[r["method"]], budget, seed).extra for seed in seeds])
        if "HRL-GRG" in self.methods:  # the GRG of each seed's HRL-GRG, the share that finds the chains
            fracs = [round(chain_fraction(hierarchical("hrl-grg", budget, seed).grg), 4) for seed in seeds]
            for r in rows:
                if r["method"] == "HRL-GRG":
                    r["grg_chain_fraction"], r["grg_chain_fraction_seeds"] = round(float(np.mean(fracs)), 4), fracs
        return rows, {}

    def claims(self, result: Mapping) -> list[dict]:
        """The table's claims (`judge`) on a result's rows; each seed's SR is over the rows' `episodes`
        test tasks (a result written before the rows carried it: its budget's tasks per split)."""
        budget = (result.get("provenance") or {}).get("budget")
        episodes = GridScale.at(budget).tasks if budget in GridScale.BUDGETS else None
        return self.judge(result["rows"], episodes)

    def paper_trainings(self) -> Iterable[tuple[str, float]]:
        """Every model of the table at each `full` training seed, the seeds' low levels included
        (Tables 5.1, 5.3 and 5.4 share them), with the ratio of its `full` episodes to its `paper` ones."""
        paper, full = GridScale.at("paper"), GridScale.at("full")
        ratio = {"low_level": full.low_episodes / paper.low_episodes, "flat": full.flat_episodes / paper.flat_episodes,
                 "hier": full.hier_episodes / paper.hier_episodes}
        for seed in full.train_seeds:
            for key in model_keys(self.methods):
                kind = "low_level" if key == "low_level" else "flat" if key in dqn.VARIANTS else "hier"
                yield cache_key(key, "paper", seed)[0], ratio[kind]

    def full_estimate(self, result: dict | None = None) -> dict:
        """The base's estimate, with the basis `reproduce --estimate` prints (training time grows about
        linearly with the episodes at a fixed episode cap)."""
        paper, full = GridScale.at("paper"), GridScale.at("full")
        basis = f"paper training times x episodes ratio ({full.hier_episodes:,} / {paper.hier_episodes:,} per model)"
        return super().full_estimate(result) | {"basis": basis}


def _diss(method, values):
    """Dissertation rows from (SR, SPL, AS, MS) per split."""
    return [{"method": method, "split": split, **dict(zip(("SR", "SPL", "AS", "MS"), v))}
            for split, v in zip(SPLITS, values)]


TABLE_5_1 = GridTable(
    NAME="table5.1", DESCRIPTION="DQN vs DQN_ONEHOT vs DQN_FULL on unseen grid maps (SR, SPL)",
    methods=("DQN", "DQN_ONEHOT", "DQN_FULL"), judge=table_5_1_claims,
    DISSERTATION=tuple(_diss("DQN", [(0.20, 0.13, None, None), (0.20, 0.15, None, None), (0.32, 0.23, None, None)])
                       + _diss("DQN_ONEHOT", [(0.03, 0.00, None, None), (0.05, 0.02, None, None), (0.03, 0.01, None, None)])
                       + _diss("DQN_FULL", [(0.01, 0.00, None, None), (0.05, 0.03, None, None), (0.05, 0.03, None, None)])))

TABLE_5_3 = GridTable(
    NAME="table5.3", DESCRIPTION="Oracle, Random, DQN, H-DQN, HRL-GRG on unseen grid maps (SR, SPL, AS / MS)",
    methods=("Oracle", "Random", "DQN", "H-DQN", "HRL-GRG"), judge=table_5_3_claims,
    DISSERTATION=tuple(
        _diss("Oracle", [(1.00, 1.00, 11.81, 11.81), (1.00, 1.00, 11.28, 11.28), (1.00, 1.00, 10.38, 10.38)])
        + _diss("Random", [(0.16, 0.03, 42.15, 5.47), (0.15, 0.04, 42.38, 4.81), (0.18, 0.05, 36.62, 4.69)])
        + _diss("DQN", [(0.20, 0.13, 20.28, 5.47), (0.20, 0.15, 11.90, 4.10), (0.32, 0.23, 16.23, 5.71)])
        + _diss("H-DQN", [(0.43, 0.28, 20.25, 7.95), (0.19, 0.08, 26.09, 6.38), (0.45, 0.26, 20.84, 7.16)])
        + _diss("HRL-GRG", [(0.57, 0.33, 28.71, 9.03), (0.70, 0.45, 24.19, 8.73), (0.74, 0.46, 24.02, 8.65)])))

TABLE_5_4 = GridTable(
    NAME="table5.4", DESCRIPTION="HRL-GRG ablations on unseen grid maps (SR, SPL, AS / MS)",
    methods=("HRL-GRG", "-relation", "-termination", "-high-level"), judge=table_5_4_claims,
    DISSERTATION=tuple(
        _diss("HRL-GRG", [(0.57, 0.33, 28.71, 9.03), (0.70, 0.45, 24.19, 8.73), (0.74, 0.46, 24.02, 8.65)])
        + _diss("-relation", [(0.26, 0.10, 33.20, 6.16), (0.35, 0.14, 31.93, 6.84), (0.40, 0.18, 29.39, 6.14)])
        + _diss("-termination", [(0.55, 0.27, 31.36, 8.81), (0.58, 0.32, 27.91, 8.11), (0.64, 0.37, 25.56, 7.88)])
        + _diss("-high-level", [(0.56, 0.31, 29.97, 9.03), (0.65, 0.42, 23.63, 8.65), (0.66, 0.41, 22.86, 7.86)])))

TABLES = {t.NAME: t for t in (TABLE_5_1, TABLE_5_3, TABLE_5_4)}


def claims(results: Mapping[str, Mapping]) -> list[dict]:
    """The chapter's claims on several of its tables' results ({table name: its result JSON}), in
    the order of `TABLES` (`GridTable.claims`; print them with `base.format_claims`)."""
    return [c for name, table in TABLES.items() if name in results for c in table.claims(results[name])]
