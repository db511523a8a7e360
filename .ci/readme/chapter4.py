"""Print README's chapter 4 section from the results JSON and the shipped manifests.

usage: python .ci/readme/chapter4.py . [CHAIN_LOG]  (a maintainer's tool: the README quotes no number by hand)
CHAIN_LOG lines: '=== NAME start HH:MM:SS EPOCH' / '=== NAME end HH:MM:SS EPOCH rc=0'.
"""
import glob
import json
import sys
from pathlib import Path

repo = Path(sys.argv[1])
sys.path.insert(0, str(repo))
from vgpl_edu.experiments import approach as A  # noqa: E402
from vgpl_edu.experiments.base import find_claim  # noqa: E402
R = repo / "data" / "results"
M = repo / "data" / "models" / "approach" / "paper"


def load(t):
    return json.loads((R / f"{t}.json").read_text())


def pct(x):
    return f"{100 * x:.1f}"


def cell(row, f, theirs=None):
    lo, hi = row[f + "_ci"]
    s = f"{pct(row[f])} [{pct(lo)}, {pct(hi)}]"
    if theirs is not None:
        s += f" ({pct(theirs)})"
    return s


def diss(result, method, setting, field):
    for d in result["dissertation"]:
        if d["method"] == method and d["setting"] == setting and field in d:
            return d[field]
    return None


t41, t42, t43, t44, f48 = (load(t) for t in ("table4.1", "table4.2", "table4.3", "table4.4", "fig4.8"))
seg = json.loads((M / "segdepth.json").read_text())
pol = [json.loads(Path(p).read_text()) for p in sorted(glob.glob(str(M / "s*-seed*.json")))]
pol_s = sum(m["train_seconds"] for m in pol)
commits = sorted({m["commit"][:7] for m in pol})
seeds = ", ".join(str(s) for s in t41["provenance"]["seeds"])
held = t41["segdepth"]["held_out"]
blocked = [m for m in pol if "blocked" in m["name"]]

out = []
w = out.append
w("## Chapter 4 at the `paper` budget\n")
w(f"`python -m vgpl_edu reproduce table4.1 --budget paper --ship` (trained at commit "
  f"{t41['provenance']['commit'][:7]}, clean tree) trains the segmentation + depth network on "
  f"{t41['segdepth']['train_views']:,} views of {t41['scale']['seg_train_houses']} generated houses "
  f"({seg['train_seconds']:.0f} s), then methods b) to e) once per training seed {seeds} "
  f"in both settings, and tests all of them on the same fixed starts ({t41['scale']['tests']} per (house, target), "
  f"{t41['scale']['test_cap']}-step cap); `reproduce table4.3 --budget paper --ship` (commit "
  f"{t43['provenance']['commit'][:7]}) adds the {len(blocked)} policies of b) with its target channel blocked. "
  f"The {len(pol)} policies shipped took {pol_s:,.0f} s of training in all, two at a time. On the "
  f"{len(held['houses'])} held-out houses the network reaches mean IoU {held['mIoU']:.3f} (dissertation 0.436) "
  f"and depth RMSE {held['rmse_m']:.2f} m ({held['rmse_normalised']:.4f} of the 10 m range).\n")
w("Table 4.1, the drop in success from trained to new objects (s1) and houses (s2), in %, means over the "
  "seeds with 95% intervals (dissertation in brackets):\n")
w("| method | 1x s1 | 1x s2 | 3x s1 | 3x s2 | 5x s1 | 5x s2 |")
w("|---|---|---|---|---|---|---|")
rows = {(r["method"], r["setting"]): r for r in t41["rows"]}
for m in ("a", "b-gt", "c", "d", "b-pred", "e"):
    cells = [cell(rows[m, s], f"drop_{k}", diss(t41, m, s, f"drop_{k}")) for k in ("1x", "3x", "5x")
             for s in ("s1", "s2")]
    w(f"| {rows[m, 's1']['name']} | " + " | ".join(cells) + " |")
w("\nSuccess within 5x the minimal steps, trained / new (Figure 4.6's right-most bars), in %:\n")
w("| method | s1 trained | s1 new | s2 trained | s2 new |")
w("|---|---|---|---|---|")
for m in ("a", "b-gt", "c", "d", "b-pred", "e"):
    cells = [cell(rows[m, s], f"{c}_5x") for s in ("s1", "s2") for c in ("trained", "new")]
    w(f"| {rows[m, 's1']['name']} | " + " | ".join(cells) + " |")
w("\nJudged on the intervals (`experiments.approach.TABLE_4_1.claims`):\n")
for c in A.TABLE_4_1.claims(t41):
    w(f"- {c['claim']}: **{c['verdict']}**")
w(f"\nTable 4.3, method b) on predicted inputs with its target channel blocked, within 5x, in % (training "
  f"seeds {seeds}; dissertation in brackets):\n")
w("| setting | trained | new | drop |")
w("|---|---|---|---|")
for r in t43["rows"]:
    if r["method"] != "b-pred-blocked":
        continue
    cells = [cell(r, f"{c}_5x", diss(t43, r["method"], r["setting"], f"{c}_5x")) for c in ("trained", "new", "drop")]
    w(f"| {r['setting']} | " + " | ".join(cells) + " |")
w("")
for c in A.TABLE_4_3.claims(t43, e_rows=[r for r in t41["rows"] if r["method"] == "e"]):
    w(f"- {c['claim']}: **{c['verdict']}**")
w("\nTable 4.4's stand-in, method e)'s policies tested without retraining through another camera (palette, "
  "stripe texture, sensor noise) and with 0.3 m moves: success within the 1000-step cap and within 5x the "
  "minimal steps, in % (the dissertation's AVD SR in brackets):\n")
w("| setting | camera | SR trained | SR new | 5x trained | 5x new |")
w("|---|---|---|---|---|---|")
for r in t44["rows"]:
    cells = [cell(r, "SR_trained", diss(t44, "e", r["setting"], "SR_trained")),
             cell(r, "SR_new", diss(t44, "e", r["setting"], "SR_new")),
             cell(r, "within_5x_trained"), cell(r, "within_5x_new")]
    w(f"| {r['setting']} | {r['domain']} | " + " | ".join(cells) + " |")
w("")
for c in A.TABLE_4_4.claims(t44):
    w(f"- {c['claim']}: **{c['verdict']}**")
c = find_claim(A.FIG_4_8.claims(f48), "fig4.8/grows_more/depth/pixel")
w(f"\nFigure 4.8: {c['claim']}: **{c['verdict']}** (relative growth 1 -> 9 steps: depth {c['depth_growth']:+.2f}, "
  f"pixel {c['pixel_growth']:+.2f}, means over {len(f48['houses'])} houses).\n")
e = {r["setting"]: r for r in t42["rows"] if r["method"] == "e"}
srs = [e[s][f"SR_{c}"] for s in ("s1", "s2") for c in ("trained", "new")]
w(f"<<PROSE why: e) solves {100 * min(srs):.0f}-{100 * max(srs):.0f}%; minimal steps of its successes "
  f"s1 {e['s1']['minimal_trained']:.2f} / {e['s1']['minimal_new']:.2f}, s2 {e['s2']['minimal_trained']:.2f} / "
  f"{e['s2']['minimal_new']:.2f}>>\n")
if len(sys.argv) > 2:
    walls, start = {}, {}
    for line in Path(sys.argv[2]).read_text().splitlines():
        p = line.split()
        if p[0] == "===" and p[2] == "start":
            start[p[1]] = int(p[4])
        elif p[0] == "===" and p[2] == "end":
            walls[p[1]] = int(p[4]) - start[p[1]]
    total = seg["train_seconds"] + sum(walls.values())
    w(f"<<TIME: network {seg['train_seconds']:.0f} s; command walls "
      + ", ".join(f"{k} {v:,} s" for k, v in walls.items())
      + f"; total {total:,.0f} s = {total / 60:.1f} min>>")
print("\n".join(out))
