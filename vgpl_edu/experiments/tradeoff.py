"""Chapter 7: optimality against generalizability, over the trained agents of chapters 4-6.

> Moreover, while the optimality relies heavily on the knowledge of the environments, the
> generalizability requires the policy to be environment-independent. (Conclusion)

`python -m vgpl_edu reproduce tradeoff [--budget B]` trains and tests nothing: it reads the committed
results of budget B (`committed_path`; `smoke` reads the `paper` ones, as `shown_result` does), each
tested from the shipped models, and puts every trained agent with a trained and an unseen condition on
two axes:

- optimality: SPL on the trained condition. Chapter 4 records no SPL; its success within 1x the
  minimal steps (the share of episodes solved on a shortest path, a lower bound on SPL) stands in;
- generalizability: SR on the unseen condition (new objects, houses, goals, rooms).

`SOURCES` says, per table, which rows hold an agent's trained and unseen cells and which metric each
gives; a source whose JSON is missing (table6.1 until it is run) is skipped with a note. `LEFT_OUT`
says why the other tables are not on the axes. An agent's two values come from the same training
seeds' models: its intervals are the 95% t intervals over the seeds of `stats.seed_fields` (a
success rate's floored at the binomial spread of its test episodes), and its `gap` (trained SR minus
unseen SR) is taken seed by seed.

**Only agents that learned.** A method that learns nothing (the reference rows: Oracle, Random, the
random walk, ...) is never a candidate, and a trained agent is kept only where its SR on the trained
condition is above Random's in the same cell of the same fixed tests (`learned`: `stats.compare` over
the seeds, the cell's test episodes as `trials`; Random without seeds, e.g. Table 6.1's one random
walk run: the agent's interval against its value). Every candidate's verdict, effect and reason, kept
or dropped, is the result's `gate`: a method that trains at Random's success (Table 5.6's DQN, Table
5.5's SCENE PRIORS) has no optimality to trade against anything.

The rank correlation is Spearman's rho across agents (`spearman`, average ranks for ties). Its 95%
interval resamples the agents and, within each drawn agent, its training seeds (a seed's two values
together), so it carries both which agents there are and how each training came out. "A trade-off"
holds where the interval lies below 0, and does not hold where it lies above 0 (the more optimal
agents also generalize better).
"""
from __future__ import annotations

import functools
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from ..utils.stats import (DOES_NOT_HOLD, HOLDS, NOT_SEPARATED, against_reference, compare, defined, interval_text,
                           seed_fields)
from .base import claim

NOT_TRAINED = ("Oracle", "Random", "random walk", "shortest path", "a", "replay")  # reference rows: they learn nothing
RATES = ("SR", "SR_trained", "SR_new", "trained_1x", "new_1x")  # success rates (shares of the test episodes)


def _ch4_trials(setting: str, result: dict, row: dict, condition: str) -> int:
    """Chapter 4's test episodes of a condition: its fixed starts per (house, target) times its targets."""
    cells = result["settings"][setting]["trained" if condition == "trained" else "new"]
    return result["scale"]["tests"] * sum(len(targets) for _, targets in cells)


def _grid_trials(result: dict, row: dict, condition: str) -> int:
    """Chapter 5.4.1's test tasks per split at the result's budget (`GridScale.tasks`)."""
    from .goal_grid.tasks import GridScale

    return GridScale.at(result["provenance"]["budget"]).tasks


def _row_trials(result: dict, row: dict, condition: str) -> int | None:
    """The test episodes a row records (`episodes`: chapters 5.4.2 and 6.1)."""
    return row.get("episodes")


@dataclass(frozen=True)
class Source:
    """Where one table keeps its agents' trained and unseen cells (a key's value may be a tuple of
    alternatives)."""

    table: str
    chapter: str
    setting: str  # the agents' setting in a word (the plot's labels)
    conditions: tuple[str, str]  # the trained and the unseen condition, in words
    keys: dict  # row keys every agent's rows share, e.g. {"setting": "s1"}
    trained: dict  # more keys of the trained cell's row ({}: the same row as the unseen cell)
    unseen: dict
    optimality: str  # column of the trained row
    generalizability: str  # column of the unseen row
    success: str  # the trained row's SR column (for the gap and the gate)
    methods: tuple[str, ...] | None = None  # None: every method with both cells, less NOT_TRAINED
    random: str = "Random"  # the method an agent must beat on the trained condition to be kept (`learned`)
    random_table: str | None = None  # the table whose rows hold it, on the same fixed tests (None: this one)
    trials: Callable[[dict, dict, str], int | None] = _row_trials
    """(result, row, "trained" | "unseen") -> the test episodes behind one seed's value of that row"""


_CH4 = dict(trained={}, unseen={}, optimality="trained_1x", generalizability="SR_new", success="SR_trained",
            random="a")  # a) random, with Table 4.1's tests (Table 4.3 re-runs them with the target blocked)
_GRID = dict(keys={}, trained={"split": "seen"}, unseen={"split": "unseen"}, optimality="SPL",
             generalizability="SR", success="SR", random_table="table5.3", trials=_grid_trials)
_SEARCH = dict(optimality="SPL", generalizability="SR", success="SR")
SOURCES: tuple[Source, ...] = (
    Source("table4.1", "4", "s1", ("trained objects", "new objects"), {"setting": "s1"},
           methods=("b-gt", "c", "d", "b-pred", "e"), trials=functools.partial(_ch4_trials, "s1"), **_CH4),
    Source("table4.1", "4", "s2", ("trained houses", "new houses"), {"setting": "s2"},
           methods=("b-gt", "c", "d", "b-pred", "e"), trials=functools.partial(_ch4_trials, "s2"), **_CH4),
    Source("table4.3", "4", "s1", ("trained objects", "new objects"), {"setting": "s1"},
           methods=("b-pred-blocked",), random_table="table4.1", trials=functools.partial(_ch4_trials, "s1"), **_CH4),
    Source("table4.3", "4", "s2", ("trained houses", "new houses"), {"setting": "s2"},
           methods=("b-pred-blocked",), random_table="table4.1", trials=functools.partial(_ch4_trials, "s2"), **_CH4),
    Source("table5.3", "5.4.1", "grid", ("seen goals", "unseen goals"), methods=("DQN", "H-DQN", "HRL-GRG"), **_GRID),
    Source("table5.1", "5.4.1", "grid", ("seen goals", "unseen goals"), methods=("DQN_ONEHOT", "DQN_FULL"), **_GRID),
    Source("table5.4", "5.4.1", "grid", ("seen goals", "unseen goals"),
           methods=("-relation", "-termination", "-high-level"), **_GRID),
    Source("table5.5", "5.4.2", "rooms", ("seen rooms, seen goals", "unseen rooms, unseen goals"),
           {"setting": "rooms"}, {"scenario": "seen rooms", "split": "seen goals"},
           {"scenario": "unseen rooms", "split": "unseen goals"}, methods=("SCENE PRIORS", "HRL-GRG"), **_SEARCH),
    Source("table5.6", "5.4.2", "house", ("seen goals", "unseen goals"), {"setting": "house"},
           {"split": "seen goals"}, {"split": "unseen goals"}, methods=("DQN", "A2C", "HRL", "HRL-GRG"), **_SEARCH),
    Source("table5.6", "5.4.2", "houses", ("seen houses", "unseen houses"), {"setting": "houses"},
           {"split": "seen houses"}, {"split": "unseen houses"}, methods=("DQN", "A2C", "HRL", "HRL-GRG"), **_SEARCH),
    Source("table6.1", "6.1", "VLN", ("val seen", "val unseen"), {}, {"split": ("val-seen", "val seen", "val_seen")},
           {"split": ("val-unseen", "val unseen", "val_unseen")}, random="random walk", **_SEARCH),
)
LEFT_OUT: tuple[tuple[str, str], ...] = (  # (table, why it is not on the axes)
    ("table2.1", "AL (steps of the successful episodes) and SR only, without the minimal steps: no SPL, so its "
                 "shifted-camera condition has no optimality to set against it"),
    ("table3.1, table3.2", "every agent is tested in the house it was trained in (3.2 trains anew in each "
                           "house): no unseen condition"),
    ("table4.2, fig4.6", "the rows of table4.1 again (the same models)"),
    ("table4.4", "method e) of table4.1 (the same models) under a camera shift, with success within 5x only"),
    ("demo-graph", "SR, goals reached and precedence violations: no path length against a minimal one, so no "
                   "measure of optimality"),
    ("every table", f"the rows of methods that learn nothing ({', '.join(NOT_TRAINED)}), and every agent whose SR "
                    "on its trained condition is not above Random's by `stats.compare` (the result's `gate` says "
                    "which, with the verdict)"),
)


def average_ranks(values) -> np.ndarray:
    """Ranks 1..n along the last axis, ties sharing their average rank: the number of smaller values
    plus (the number of equal ones + 1) / 2."""
    v = np.asarray(values, dtype=float)
    smaller = (v[..., None, :] < v[..., :, None]).sum(-1)
    equal = (v[..., None, :] == v[..., :, None]).sum(-1)
    return smaller + (equal + 1) / 2


def spearman(x, y) -> np.ndarray | float:
    """Spearman's rho along the last axis: Pearson's correlation of the average ranks (NaN where a
    side has no spread)."""
    rx, ry = average_ranks(x), average_ranks(y)
    rx, ry = rx - rx.mean(-1, keepdims=True), ry - ry.mean(-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = (rx * ry).sum(-1) / np.sqrt((rx ** 2).sum(-1) * (ry ** 2).sum(-1))
    return float(rho) if np.ndim(rho) == 0 else rho


def rank_correlation(rows: list[dict], y: str = "generalizability", sign: int = -1, resamples: int = 10_000,
                     seed: int = 0) -> dict:
    """rho(optimality, `y`) over the agents `rows`, its 95% interval (agents, then each agent's seeds,
    resampled) and whether a trade-off holds: rho's interval below 0 (`sign` -1) or above it (+1, for
    `y` = "gap", where a trade-off means the more optimal agents lose more on the unseen condition)."""
    pairs = [[(a, b) for a, b in zip(r["optimality_seeds"], r[f"{y}_seeds"]) if a is not None and b is not None]
             for r in rows]
    rows, pairs = [r for r, p in zip(rows, pairs) if p], [p for p in pairs if p]  # agents with a defined seed
    out = {"agents": len(rows), "y": y, "rho": None, "rho_ci": None, "verdict": None}
    if len(rows) < 3:
        return out | {"note": f"{len(rows)} agents: too few for a rank correlation"}
    rng = np.random.default_rng(seed)
    bx, by = np.empty((resamples, len(rows))), np.empty((resamples, len(rows)))
    for a, p in enumerate(pairs):  # each agent's mean over a resample of its seeds, pairs kept together
        xy = np.asarray(p)[rng.integers(len(p), size=(resamples, len(p)))]
        bx[:, a], by[:, a] = xy[..., 0].mean(1), xy[..., 1].mean(1)
    pick = rng.integers(len(rows), size=(resamples, len(rows)))  # a resample of the agents
    rhos = spearman(np.take_along_axis(bx, pick, 1), np.take_along_axis(by, pick, 1))
    low, high = np.nanquantile(rhos, [0.025, 0.975])
    rho = spearman([r["optimality"] for r in rows], [r[y] for r in rows])
    side = sign * np.array([low, high])
    word = HOLDS if side.min() > 0 else DOES_NOT_HOLD if side.max() < 0 else NOT_SEPARATED
    return out | {"rho": round(rho, 4), "rho_ci": [round(float(low), 4), round(float(high), 4)], "verdict": word}


def _match(row: dict, keys: dict) -> bool:
    return all(row.get(k) in (v if isinstance(v, tuple) else (v,)) for k, v in keys.items())


def _condition(source: Source, condition: str) -> str:
    return source.conditions[0 if condition == "trained" else 1]


def learned(source: Source, method: str, trained_row: dict, random_result: dict | None, trials: int | None) -> dict:
    """The gate of one agent: is its SR on the trained condition (`source.success`) above Random's
    (`source.random`) in the same cell of `random_result` (this table's result, or `source.random_table`'s,
    on the same fixed tests)? `compare` of the per-seed values, unpaired (two methods), `trials` the
    cell's test episodes; a Random row without seeds (one run: Table 6.1's random walk) is a reference
    value (`stats.against_reference`). Returns the record the result's `gate` keeps: "kept" (the verdict
    is "holds"), the reason, the verdict, effect and effect_ci."""
    where = source.random_table or source.table
    record = {"agent": f"{method} [{source.setting}]", "table": source.table, "setting": source.setting,
              "method": method, "metric": source.success, "condition": source.conditions[0],
              "random": f"{source.random} ({where})", "trials": trials}
    random_row = None if random_result is None else next(
        (r for r in random_result["rows"]
         if r.get("method") == source.random and _match(r, source.keys | source.trained)), None)
    if random_row is None:
        return record | {"kept": False, "verdict": None, "effect": None, "effect_ci": None,
                         "reason": f"no {source.random} row in {where} ({source.conditions[0]}) to be above: "
                                   "not shown to learn"}
    ours = trained_row[f"{source.success}_seeds"]
    if random_row.get(f"{source.success}_seeds") is not None:
        c = compare(defined(ours), defined(random_row[f"{source.success}_seeds"]), trials=trials)
    else:
        c = against_reference(ours, random_row[source.success], trials=trials)
    fields = c.as_dict()
    effect = ("" if fields["effect"] is None else
              f" (effect {interval_text(fields['effect'], fields['effect_ci'], '{:+.3f}')})")
    said = f"{source.success} on {source.conditions[0]} above {source.random}'s {random_row[source.success]:.3f}"
    kept = c.verdict == HOLDS
    return record | {"kept": kept, "random_value": random_row[source.success], **fields,
                     "reason": f"{said}: {c.verdict}{effect}" + ("" if kept else ": not shown to learn, left out")}


def _random_result(source: Source, result: dict) -> dict | None:
    """The result that holds the source's Random row: its own, or the committed `random_table` at its budget."""
    if source.random_table is None or source.random_table == source.table:
        return result
    from . import committed_path

    path = committed_path(source.random_table, result["provenance"]["budget"])
    return json.loads(path.read_text()) if path.exists() else None


def agent_rows(source: Source, result: dict, random_result: dict | None = None,
               gate: bool = True) -> tuple[list[dict], list[str], list[dict]]:
    """The agents of one source in a committed result: one row each, notes on agents left out for
    missing cells, and the gate's records (`learned`; the result holding Random's row: `random_result`,
    else `_random_result`). With `gate` (the default), only the agents the gate keeps are rows."""
    rows, notes, records = [], [], []
    if gate and random_result is None:
        random_result = _random_result(source, result)
    trained = [r for r in result["rows"] if _match(r, source.keys | source.trained)]
    unseen = [r for r in result["rows"] if _match(r, source.keys | source.unseen)]
    methods = source.methods or [m for m in dict.fromkeys(r.get("method") for r in trained) if m not in NOT_TRAINED]
    for m in methods:
        t = next((r for r in trained if r.get("method") == m), {})
        u = next((r for r in unseen if r.get("method") == m), {})
        xs, ys = t.get(f"{source.optimality}_seeds"), u.get(f"{source.generalizability}_seeds")
        sr = t.get(f"{source.success}_seeds")
        if xs is None or ys is None or sr is None:
            notes.append(f"{source.table} {source.setting} {m}: no trained and unseen cells with per-seed values")
            continue
        if not len(xs) == len(ys) == len(sr):
            notes.append(f"{source.table} {source.setting} {m}: the two cells have different seeds")
            continue
        n_trained, n_unseen = source.trials(result, t, "trained"), source.trials(result, u, "unseen")
        if gate:
            records.append(learned(source, m, t, random_result, n_trained))
            if not records[-1]["kept"]:
                continue
        gap = [None if a is None or b is None else a - b for a, b in zip(sr, ys)]
        rows.append({"chapter": source.chapter, "table": source.table, "setting": source.setting, "method": m,
                     "agent": f"{m} [{source.setting}]", "trained": source.conditions[0],
                     "unseen": source.conditions[1],
                     "optimality_metric": source.optimality, "generalizability_metric": source.generalizability,
                     "n_seeds": len(xs), "trials": {"trained": n_trained, "unseen": n_unseen}}
                    | seed_fields("optimality", xs, trials=n_trained if source.optimality in RATES else None)
                    | seed_fields("generalizability", ys,
                                  trials=n_unseen if source.generalizability in RATES else None)
                    | seed_fields("gap", gap))
    return rows, notes, records


class TradeOff:
    """Optimality (trained condition) against generalizability (unseen condition), every agent."""

    NAME = "tradeoff"
    DESCRIPTION = ("Chapter 7: SPL on the trained condition against SR on the unseen one, every trained agent "
                   "of chapters 4-6, with Spearman's rho")
    DISSERTATION: tuple = ()  # the conclusion asks the question; it reports no numbers

    def run(self, budget: str, options=None) -> tuple[list[dict], list[int], dict]:
        from . import committed_path

        read = "paper" if budget == "smoke" else budget  # smoke trains nothing: the committed paper results
        rows, sources, skipped, seeds, gate = [], [], [], set(), []
        missing = [s.table for s in SOURCES if not committed_path(s.table, read).exists()]
        if len(missing) == len(SOURCES):
            raise ValueError(f"tradeoff reads the committed tables of budget {read!r}, and there are none under "
                             f"{committed_path(SOURCES[0].table, read).parent} ({', '.join(sorted(set(missing)))}); "
                             "run them first (`reproduce <table> --budget ...`) or use --budget paper")
        for s in SOURCES:
            path = committed_path(s.table, read)
            if not path.exists():
                skipped.append(f"{s.table} ({s.setting}): no committed result at budget {read} "
                               f"({path.parent.name}/{path.name}): skipped")
                continue
            result = json.loads(path.read_text())
            mine, notes, records = agent_rows(s, result)
            gate += records
            p = result["provenance"]
            if not mine and not records:
                notes.append(f"{s.table} ({s.setting}): no agent with both cells {s.trained or s.keys} / {s.unseen}")
            elif not mine:
                notes.append(f"{s.table} ({s.setting}): every agent left out by the gate (not above {s.random}'s SR)")
            if p.get("models") != "shipped":
                notes.append(f"{s.table}: tested from models {p.get('models')!r}, not the shipped ones")
            rows += mine
            skipped += notes
            seeds |= set(p["seeds"])
            sources.append({"table": s.table, "setting": s.setting, "agents": len(mine),
                            "dropped": sum(not r["kept"] for r in records), "budget": p["budget"],
                            "seeds": p["seeds"], "models": p.get("models"), "commit": p.get("commit")})
        chapters = sorted({r["chapter"] for r in rows})
        extra = {"read_budget": read, "correlation": rank_correlation(rows),
                 "by_chapter": {c: rank_correlation([r for r in rows if r["chapter"] == c]) for c in chapters},
                 "gap_correlation": rank_correlation(rows, "gap", sign=+1), "sources": sources, "skipped": skipped,
                 "gate": gate,
                 "left_out": [f"{t}: {why}" for t, why in LEFT_OUT]}
        return rows, sorted(seeds), extra

    def claims(self, result: Mapping) -> list[dict]:
        """The result's verdicts as claims (`reports.what_matches` prints them): a trade-off over all kept
        agents (Spearman's rho of optimality and generalizability below 0), within each chapter that has
        enough agents for a rho, and the more optimal agents losing more (rho of optimality and the gap
        above 0); each names its agents and rho with its 95% interval."""
        def as_claim(c: Mapping, cid: str, what: str) -> dict:
            return claim(f"tradeoff/{cid}", "tradeoff", f"{what} ({c['agents']} agents, rho "
                         f"{interval_text(c['rho'], c['rho_ci'])})", c["verdict"])
        out = [as_claim(result["correlation"], "all", "a trade-off across all agents (rho of optimality and "
                                                     "generalizability below 0)")]
        out += [as_claim(c, f"chapter/{ch}", f"a trade-off within chapter {ch}")
                for ch, c in result["by_chapter"].items() if c["verdict"]]
        out.append(as_claim(result["gap_correlation"], "gap", "the more optimal agents lose more from trained to "
                                                              "unseen SR (rho of optimality and the gap above 0)"))
        return out

    def format(self, result: dict, correlations: bool = True) -> str:
        """The printed table: one row per agent, then (with `correlations`) rho over all agents, within each
        chapter and against the gap, each with its verdict, then the agents the gate dropped and the sources
        skipped or left out."""
        from ..evaluation import SummaryTable

        def cell(r: dict, k: str) -> str:
            return f"{r[k + '_metric']} {interval_text(r[k], r[k + '_ci'], seeds=r[k + '_seeds'])}"
        table = SummaryTable([{"agent": r["agent"], "chapter": r["chapter"],
                               "trained -> unseen": f"{r['trained']} -> {r['unseen']}",
                               "optimality": cell(r, "optimality"), "generalizability": cell(r, "generalizability"),
                               "gap (SR)": interval_text(r["gap"], r["gap_ci"], seeds=r["gap_seeds"])}
                              for r in result["rows"]])
        lines = [f"budget {result['provenance']['budget']} (the committed {result['read_budget']} results): "
                 f"{len(result['rows'])} agents", str(table)]
        if correlations:
            lines += ["", correlation_text(result["correlation"])]
            lines += [f"  chapter {c}: {correlation_text(v)}" for c, v in result["by_chapter"].items()]
            lines.append(correlation_text(result["gap_correlation"]))
        dropped = [g for g in result.get("gate", []) if not g["kept"]]
        lines += ["", f"dropped by the gate (SR on the trained condition not above Random's, compare over the seeds): "
                      f"{len(dropped)} of {len(result.get('gate', []))} agents"]
        lines += [f"  {g['agent']} ({g['table']}): {g['reason']}" for g in dropped]
        lines += ["", "skipped:"] + [f"  {n}" for n in result["skipped"] or ["nothing"]]
        lines += ["left out:"] + [f"  {n}" for n in result["left_out"]]
        return "\n".join(lines)


def correlation_text(c: dict) -> str:
    """One line: rho, its interval, the number of agents and the trade-off verdict."""
    what = "optimality vs " + ("generalizability" if c["y"] == "generalizability" else "gap (trained - unseen SR)")
    if c["rho"] is None:
        return f"Spearman's rho ({what}): {c.get('note')}"
    return (f"Spearman's rho ({what}) over {c['agents']} agents: {interval_text(c['rho'], c['rho_ci'])}; "
            f"a trade-off: {c['verdict']}")


TRADEOFF = TradeOff()
