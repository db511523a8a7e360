"""One module per dissertation table; `python -m vgpl_edu reproduce <table>` runs one.

Each experiment module defines `NAME`, `DESCRIPTION`, `DISSERTATION` (the dissertation's rows)
and `run(budget) -> list[dict]` (our rows). `reproduce()` times it, writes
`data/results/<name>.json` with provenance, and returns our table beside the dissertation's.
Later chapters add their tables to `EXPERIMENTS`.
"""
from __future__ import annotations

import importlib
import time
from pathlib import Path

from ..budget import get_budget
from ..evaluation import SummaryTable
from ..utils.io import atomic_write_json, provenance

EXPERIMENTS: dict[str, str] = {
    "table3.1-baselines": "vgpl_edu.experiments.world_tour",
}

RESULTS_DIR = Path(__file__).resolve().parents[2] / "data" / "results"


def load(name: str):
    """The experiment module of a table name; a clear ValueError for an unknown one."""
    if name not in EXPERIMENTS:
        raise ValueError(f"unknown table {name!r}; available: {', '.join(sorted(EXPERIMENTS))}")
    return importlib.import_module(EXPERIMENTS[name])


def reproduce(name: str, budget: str | None = None, out_dir: str | Path | None = None) -> dict:
    """Run one table at a budget, write its JSON (atomically) and return it."""
    module = load(name)
    budget = get_budget(budget)
    start = time.perf_counter()
    rows, seeds = module.run(budget)
    wall = time.perf_counter() - start
    result = {"table": name, "description": module.DESCRIPTION, "rows": rows,
              "dissertation": module.DISSERTATION, "provenance": provenance(budget, seeds, round(wall, 2))}
    path = Path(out_dir or RESULTS_DIR) / f"{name}.json"
    atomic_write_json(path, result)
    result["path"] = str(path)
    return result


def side_by_side(result: dict, columns: tuple[str, ...]) -> SummaryTable:
    """Our rows and the dissertation's in one table ("ours" / "dissertation" per metric)."""
    theirs = {r["method"]: r for r in result["dissertation"]}
    rows = []
    for r in result["rows"]:
        row = {"method": r["method"]}
        for c in columns:
            row[c] = r.get(c)
            row[f"{c} (diss.)"] = theirs.get(r["method"], {}).get(c, float("nan"))
        rows.append(row)
    cols = ["method"] + [x for c in columns for x in (c, f"{c} (diss.)")]
    return SummaryTable(rows, columns=cols)
