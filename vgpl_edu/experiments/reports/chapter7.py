"""Print README's chapter 7 part from data/results/tradeoff.json (a maintainer's tool: the README quotes no number by
hand, and every sentence that states a result, the agents the gate left out included, is printed from the JSON's
verdicts and its `gate`).

Its printer: python .ci/readme/chapter7.py .
"""
from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

from .. import committed_path, tradeoff as T
from ...utils.stats import DOES_NOT_HOLD, HOLDS, interval_text


HEADLINES = (
    ("tradeoff/all",
     "it is critical to achieving a balance between them and we should benefit a lot from developing the relations "
     "between them like the one built for the speed-accuracy trade-off."),
    ("tradeoff/gap",
     "while the optimality relies heavily on the knowledge of the environments, the generalizability requires the "
     "policy to be environment-independent."),
    ("tradeoff/chapter/4",
     "2) the relations between the optimality and the generalizability of a policy."),
)
"""Chapter 7's headline claims (the conclusion's open questions, as `experiments.tradeoff` tests them): (claim id,
the dissertation's words), for a notebook's claims table (`reports.claims_table`): a trade-off across all agents,
the more optimal agents losing more on the unseen condition, and within chapter 4, the chapter with most agents."""

def readme_section(data: Path | str, *args: str) -> str:
    """The README's generated block of `.ci/readme/chapter7.py`, printed from the committed JSONs under `data`
    (a data folder: the repository's data/, `vgpl_edu.paths.DATA_DIR`; args: what the block's command passes
    after the repository)."""
    data = Path(data)
    argv = ["", str(data.parent), *args]  # the printer's command line

    d = json.loads((data / "results/tradeoff.json").read_text())
    c, gap, prov, gate = d["correlation"], d["gap_correlation"], d["provenance"], d["gate"]
    chapters = sorted({r["chapter"] for r in d["rows"]})
    candidates = sorted({s.chapter for s in T.SOURCES if any(g["table"] == s.table for g in gate)})
    tables = sorted({s["table"] for s in d["sources"]})
    not_shipped = sorted({s["table"] for s in d["sources"] if s["models"] != "shipped"})
    kept, dropped = [g for g in gate if g["kept"]], [g for g in gate if not g["kept"]]
    seeds = {}  # training seeds -> tables
    for s in d["sources"]:
        seeds.setdefault(len(s["seeds"]), set()).add(s["table"])


    def rho(v: dict) -> str:
        return interval_text(v["rho"], v["rho_ci"]) if v["rho"] is not None else "-"


    def verdict(v: dict) -> str:
        return v["verdict"] or f"{v['agents']} agent{'s' if v['agents'] != 1 else ''}: too few for a rank correlation"


    def listing(words) -> str:
        words = list(words)
        return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]


    out = [
        "`python -m vgpl_edu reproduce tradeoff --budget paper --models shipped` (notebook 06) trains nothing: it reads the "
        f"committed `paper` tables ({', '.join(tables)}), each tested from "
        + ("the shipped models" if not not_shipped else f"the shipped models except {', '.join(not_shipped)}")
        + f", and takes the {len(gate)} trained agents of chapters {', '.join(candidates)} that have a trained and an "
        "unseen condition. An agent is kept only where its SR on the trained condition is above Random's in the same "
        "cell (`stats.compare` over the seeds, the cell's test episodes as trials; the result's `gate`): "
        f"{len(kept)} of the {len(gate)} are, of chapters {', '.join(chapters)}. Each kept agent is set on two axes: SPL "
        "on the trained condition (chapter 4 records no SPL; its success within 1x the minimal steps, a lower bound on "
        "SPL, stands in) against SR on the unseen one (new objects or houses, unseen goals, rooms or houses), each with its "
        "95% t interval over the training seeds ("
        + "; ".join(f"{n} seeds: {', '.join(sorted(ts))}" for n, ts in sorted(seeds.items()))
        + "). Spearman's rho's 95% interval resamples the agents and, within each, its training seeds (a bootstrap; "
        f"commit {str(prov['commit'])[:7]}).",
        "",
        "| over | agents | Spearman's rho [95%] | a trade-off |",
        "|---|---|---|---|",
        f"| all | {c['agents']} | {rho(c)} | {verdict(c)} |",
    ]
    for ch, v in d["by_chapter"].items():
        out.append(f"| chapter {ch} | {v['agents']} | {rho(v)} | {verdict(v)} |")
    out.append(f"| all, against the drop in SR from trained to unseen | {gap['agents']} | {rho(gap)} | "
               f"{verdict(gap)} |")

    tables_out = [x.split(":")[0] for x in d["left_out"] if not x.startswith("every table")]
    counts = Counter(g["verdict"] for g in dropped)
    out += ["", "Left out, each with the reason the run prints (`left_out`): " + "; ".join(tables_out)
            + f"; the rows of methods that learn nothing ({', '.join(T.NOT_TRAINED)}); and, by the gate, {len(dropped)} "
            f"of the {len(gate)} trained agents, whose SR on the trained condition is not shown above Random's ("
            + ", ".join(f"{v}: {n}" for v, n in counts.most_common()) + "):", ""]
    for g in dropped:
        effect = "" if g["effect"] is None else f" (effect {interval_text(g['effect'], g['effect_ci'], '{:+.3f}')})"
        random, where = g["random"].rsplit(" (", 1)  # "Random (table5.3)"
        against = "" if g.get("random_value") is None else f" {g['random_value']:.3f}"
        out.append(f"- {g['agent']}, {g['table']}: {g['metric']} on {g['condition']} above {random}'s{against} "
                   f"({where}: **{g['verdict']}**{effect}")
    if d["skipped"]:
        out += ["", "Skipped: " + "; ".join(d["skipped"]) + "."]


    # -- the discussion, from the verdicts
    def order(v: dict, what: str) -> str:
        if v["verdict"] is None:
            return f"{what}: {v.get('note')}"
        if v["verdict"] == HOLDS:
            return (f"{what} a trade-off **{v['verdict']}** (rho {rho(v)}, its interval below 0): the agents "
                    "that take shorter paths where they were trained succeed less often where they were not")
        if v["verdict"] == DOES_NOT_HOLD:
            return (f"{what} a trade-off **{v['verdict']}** (rho {rho(v)}, its interval above 0): the agents "
                    "that take shorter paths where they were trained also succeed more often where they were not")
        return f"{what} a trade-off: **{v['verdict']}** (rho {rho(v)}: its interval includes 0)"


    groups, few = {}, []
    for ch, v in d["by_chapter"].items():
        if v["verdict"] is None:  # too few agents for a rank correlation (the result's note)
            few.append(f"chapter {ch} keeps {v['agents']} agent{'s' if v['agents'] != 1 else ''}, too few for a rank "
                       "correlation")
        else:
            groups.setdefault(v["verdict"], []).append(f"{ch} ({v['agents']} agents)")
    para = ["The conclusion asks how a policy's optimality relates to its generalizability, \"like the one built for the "
            "speed-accuracy trade-off\".", order(c, f"Across the {c['agents']} kept agents") + ".",
            "Within chapters, a trade-off: " + "; ".join(f"**{w}** for chapter{'s' if len(g) > 1 else ''} {listing(g)}"
                                                         for w, g in groups.items())
            + "".join(f"; {x}" for x in few) + "."]
    if gap["verdict"] is None:
        para.append(f"Optimality against the loss in SR from the trained to the unseen condition: {gap.get('note')}.")
    else:  # a trade-off here: rho above 0 (the more optimal agents lose more on the unseen condition)
        para.append(f"Optimality against the loss in SR from the trained to the unseen condition (a trade-off would be rho "
                    f"above 0, the more optimal agents losing more): **{gap['verdict']}** (rho {rho(gap)}).")
    # the same correlation without the gate, from the same committed tables (`tradeoff.agent_rows(..., gate=False)`)
    ungated = []
    for s in T.SOURCES:
        path = committed_path(s.table, d["read_budget"])
        if path.exists():
            ungated += T.agent_rows(s, json.loads(path.read_text()), gate=False)[0]
    u = T.rank_correlation(ungated)
    if u["agents"] != c["agents"]:
        para.append(order(u, f"Without the gate (every trained agent, `tradeoff.agent_rows(..., gate=False)` on the same "
                             f"committed tables, computed by this printer), across the {u['agents']} agents") + ".")
    out += ["", " ".join(para), "",
            "Notebook 06 draws the figure, chapter by chapter, and discusses what would change the picture: optimality on "
            "the unseen condition too, one agent over its training instead of many at its end, a harder unseen condition "
            "or an agent given the map, and other definitions of the optimum."]
    return "\n".join(out)
