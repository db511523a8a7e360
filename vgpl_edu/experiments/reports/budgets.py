"""Print README's Budgets part from the committed `paper` JSONs and shipped models (a maintainer's tool: the README
types no result by hand): each table's training seeds (`provenance.seeds`) and the estimated cost at `full` of the
tables that have one (`experiments.full_estimate`, from the shipped models' measured training times).

Its printer: python .ci/readme/budgets.py .
"""
from __future__ import annotations

import json
import re
from pathlib import Path

from .. import EXPERIMENTS, full_estimate


def display_name(table: str) -> str:
    """A results file's name as the README writes it: "table3.1" -> "Table 3.1", "fig4.6" -> "Figure 4.6"."""
    if table.startswith("table"):
        return "Table " + table[len("table"):]
    if table.startswith("fig"):
        return "Figure " + table[len("fig"):]
    return table


def seeds_by_table(data: Path) -> dict[tuple[int, ...], list[str]]:
    """Each committed `paper` table's training seeds: {seeds: [table, ...]}, the tables in the experiments' order.
    A table that trains nothing of its own (reading other tables' models or JSONs) is left out."""
    out: dict[tuple[int, ...], list[str]] = {}
    for table in sorted(EXPERIMENTS, key=_order):
        path = data / "results" / f"{table}.json"
        if not path.exists():
            continue
        prov = json.loads(path.read_text()).get("provenance", {})
        if prov.get("budget") == "paper" and prov.get("seeds") and table not in READS_OTHERS:
            out.setdefault(tuple(prov["seeds"]), []).append(table)
    return out


READS_OTHERS = ("tradeoff", "table3.1-baselines")
"""tables that train no learned model of their own: chapter 7 reads the other tables; Table 3.1's baselines
table runs the fixed baselines (its seeds are the episodes' draws, not training seeds)"""


def _order(table: str) -> tuple:
    """The README's order: by the dissertation's number ("table3.2" -> (3, 2)), a table before a figure of the same
    number, the unnumbered ones ("demo-graph", "tradeoff") last."""
    found = re.match(r"(table|fig)(\d+(?:\.\d+)*)", table)
    if found is None:
        return ((99,), 2, table)
    return (tuple(int(x) for x in found[2].split(".")), 0 if found[1] == "table" else 1, table)


def readme_section(data: Path | str) -> str:
    """The Budgets block: the training seeds of each committed `paper` table, then the `--estimate` table."""
    data = Path(data)
    out = []
    groups = seeds_by_table(data)
    parts = [f"{', '.join(map(str, seeds))} ({len(seeds)} seeds) in " + ", ".join(display_name(t) for t in tables)
             for seeds, tables in sorted(groups.items(), key=lambda kv: -len(kv[0]))]
    out.append("Training seeds at `paper`, from each committed JSON's `provenance.seeds`: " + "; ".join(parts) + ".\n")
    out.append("Estimated cost at `full` (`reproduce <table> --budget full --estimate`, from the shipped `paper` "
               "models' training times; time grows about linearly with the training length, so an estimate, not a "
               "measurement):\n")
    out.append("| table | trainings at `full` | core-hours at `paper` | estimated core-hours at `full` | basis |")
    out.append("|---|---|---|---|---|")
    for table in sorted(EXPERIMENTS, key=_order):
        try:
            est = full_estimate(table)
        except (ValueError, NotImplementedError):  # no estimate: it trains nothing of its own, or none written yet
            continue
        out.append(f"| {table} | {est['trainings']} | {est['paper_core_hours']} | {est['full_core_hours']:,} | "
                   f"{est['basis']} |")
    return "\n".join(out)
