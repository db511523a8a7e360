"""Print README's chapter 7 part from data/results/tradeoff.json (a maintainer's tool: the README
quotes no number by hand).

usage: python .ci/readme/chapter7.py .
"""
import json
import sys
from pathlib import Path

repo = Path(sys.argv[1])
sys.path.insert(0, str(repo))
from vgpl_edu.utils.stats import interval_text  # noqa: E402

d = json.loads((repo / "data/results/tradeoff.json").read_text())
c, gap, prov = d["correlation"], d["gap_correlation"], d["provenance"]
chapters = sorted({r["chapter"] for r in d["rows"]})
tables = sorted({s["table"] for s in d["sources"]})
out = [
    "`python -m vgpl_edu reproduce tradeoff --budget paper --models shipped` (notebook 06) trains nothing: it reads the "
    f"committed `paper` tables ({', '.join(tables)}), each tested from the shipped models, and sets the "
    f"{c['agents']} trained agents of chapters {', '.join(chapters)} that have a trained and an unseen condition on "
    "two axes: SPL on the trained condition (chapter 4 records no SPL; its success within 1x the minimal steps, a "
    "lower bound on SPL, stands in) against SR on the unseen one (new objects or houses, unseen goals, rooms or "
    f"houses), each with its 95% interval over the training seeds (commit {str(prov['commit'])[:7]}).",
    "",
    "| over | agents | Spearman's rho [95%] | a trade-off |",
    "|---|---|---|---|",
    f"| all | {c['agents']} | {interval_text(c['rho'], c['rho_ci'])} | {c['verdict']} |",
]
for ch, v in d["by_chapter"].items():
    out.append(f"| chapter {ch} | {v['agents']} | {interval_text(v['rho'], v['rho_ci'])} | {v['verdict']} |")
out.append(f"| all, against the drop in SR from trained to unseen | {gap['agents']} | "
           f"{interval_text(gap['rho'], gap['rho_ci'])} | {gap['verdict']} |")
kept_out = [x.split(":")[0] for x in d["left_out"] if not x.startswith("every table")]
out += ["", "Left out, each with the reason the run prints: " + "; ".join(kept_out) + ", and the rows of methods that "
        "learn nothing."]
if d["skipped"]:
    out.append("Skipped: " + "; ".join(d["skipped"]) + ".")
print("\n".join(out))
