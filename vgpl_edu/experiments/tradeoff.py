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
seeds' models: its intervals are the seed bootstrap of `stats.seed_fields`, and its `gap` (trained SR
minus unseen SR) is taken seed by seed.

The rank correlation is Spearman's rho across agents (`spearman`, average ranks for ties). Its 95%
interval resamples the agents and, within each drawn agent, its training seeds (a seed's two values
together), so it carries both which agents there are and how each training came out. "A trade-off"
holds where the interval lies below 0, and does not hold where it lies above 0 (the more optimal
agents also generalize better).
"""
from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from ..utils.stats import DOES_NOT_HOLD, HOLDS, NOT_SEPARATED, interval_text, seed_fields

NOT_TRAINED = ("Oracle", "Random", "random walk", "shortest path", "a", "replay")  # rows of methods that learn nothing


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
    success: str  # the trained row's SR column (for the gap)
    methods: tuple[str, ...] | None = None  # None: every method with both cells, less NOT_TRAINED


_CH4 = dict(trained={}, unseen={}, optimality="trained_1x", generalizability="SR_new", success="SR_trained")
_GRID = dict(keys={}, trained={"split": "seen"}, unseen={"split": "unseen"}, optimality="SPL",
             generalizability="SR", success="SR")
_SEARCH = dict(optimality="SPL", generalizability="SR", success="SR")
SOURCES: tuple[Source, ...] = (
    Source("table4.1", "4", "s1", ("trained objects", "new objects"), {"setting": "s1"},
           methods=("b-gt", "c", "d", "b-pred", "e"), **_CH4),
    Source("table4.1", "4", "s2", ("trained houses", "new houses"), {"setting": "s2"},
           methods=("b-gt", "c", "d", "b-pred", "e"), **_CH4),
    Source("table4.3", "4", "s1", ("trained objects", "new objects"), {"setting": "s1"},
           methods=("b-pred-blocked",), **_CH4),
    Source("table4.3", "4", "s2", ("trained houses", "new houses"), {"setting": "s2"},
           methods=("b-pred-blocked",), **_CH4),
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
           {"split": ("val-unseen", "val unseen", "val_unseen")}, **_SEARCH),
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
    ("every table", f"the rows of methods that learn nothing ({', '.join(NOT_TRAINED)})"),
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


def agent_rows(source: Source, result: dict) -> tuple[list[dict], list[str]]:
    """The agents of one source in a committed result: one row each, and notes on agents left out."""
    rows, notes = [], []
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
        gap = [None if a is None or b is None else a - b for a, b in zip(sr, ys)]
        rows.append({"chapter": source.chapter, "table": source.table, "setting": source.setting, "method": m,
                     "agent": f"{m} [{source.setting}]", "trained": source.conditions[0],
                     "unseen": source.conditions[1],
                     "optimality_metric": source.optimality, "generalizability_metric": source.generalizability,
                     "n_seeds": len(xs)}
                    | seed_fields("optimality", xs) | seed_fields("generalizability", ys) | seed_fields("gap", gap))
    return rows, notes


class TradeOff:
    """Optimality (trained condition) against generalizability (unseen condition), every agent."""

    NAME = "tradeoff"
    DESCRIPTION = ("Chapter 7: SPL on the trained condition against SR on the unseen one, every trained agent "
                   "of chapters 4-6, with Spearman's rho")
    DISSERTATION: tuple = ()  # the conclusion asks the question; it reports no numbers

    def run(self, budget: str, options=None) -> tuple[list[dict], list[int], dict]:
        from . import committed_path

        read = "paper" if budget == "smoke" else budget  # smoke trains nothing: the committed paper results
        rows, sources, skipped, seeds = [], [], [], set()
        for s in SOURCES:
            path = committed_path(s.table, read)
            if not path.exists():
                skipped.append(f"{s.table} ({s.setting}): no committed result at budget {read} "
                               f"({path.parent.name}/{path.name}): skipped")
                continue
            result = json.loads(path.read_text())
            mine, notes = agent_rows(s, result)
            p = result["provenance"]
            if not mine:
                notes.append(f"{s.table} ({s.setting}): no agent with both cells {s.trained or s.keys} / {s.unseen}")
            if p.get("models") != "shipped":
                notes.append(f"{s.table}: tested from models {p.get('models')!r}, not the shipped ones")
            rows += mine
            skipped += notes
            seeds |= set(p["seeds"])
            sources.append({"table": s.table, "setting": s.setting, "agents": len(mine), "budget": p["budget"],
                            "seeds": p["seeds"], "models": p.get("models"), "commit": p.get("commit")})
        chapters = sorted({r["chapter"] for r in rows})
        extra = {"read_budget": read, "correlation": rank_correlation(rows),
                 "by_chapter": {c: rank_correlation([r for r in rows if r["chapter"] == c]) for c in chapters},
                 "gap_correlation": rank_correlation(rows, "gap", sign=+1), "sources": sources, "skipped": skipped,
                 "left_out": [f"{t}: {why}" for t, why in LEFT_OUT]}
        return rows, sorted(seeds), extra

    def format(self, result: dict) -> str:
        from ..evaluation import SummaryTable

        cell = lambda r, k: f"{r[k + '_metric']} {interval_text(r[k], r[k + '_ci'])}"  # noqa: E731
        table = SummaryTable([{"agent": r["agent"], "chapter": r["chapter"],
                               "trained -> unseen": f"{r['trained']} -> {r['unseen']}",
                               "optimality": cell(r, "optimality"), "generalizability": cell(r, "generalizability"),
                               "gap (SR)": interval_text(r["gap"], r["gap_ci"])} for r in result["rows"]])
        lines = [f"budget {result['provenance']['budget']} (the committed {result['read_budget']} results): "
                 f"{len(result['rows'])} agents", str(table), "", correlation_text(result["correlation"])]
        lines += [f"  chapter {c}: {correlation_text(v)}" for c, v in result["by_chapter"].items()]
        lines.append(correlation_text(result["gap_correlation"]))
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
