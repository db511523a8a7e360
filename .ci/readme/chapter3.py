"""Print README's Table 3.1 part of the chapter 3 section from data/results/table3.1.json and the shipped
`paper` manifests (a maintainer's tool: the README quotes no number by hand).

usage: python .ci/readme/chapter3.py . [COMMAND_SECONDS]
COMMAND_SECONDS: the wall time of the training `reproduce table3.1 --budget paper --ship`, if it was measured.
Lines in <<...>> are notes for the prose around the printed text.
"""
import glob
import inspect
import json
import sys
from pathlib import Path

repo = Path(sys.argv[1])
command_s = float(sys.argv[2]) if len(sys.argv) > 2 else None
sys.path.insert(0, str(repo))
from vgpl_edu.experiments.hiem import INTRINSIC, METHODS_PREDICTED, NO_INTRINSIC, TABLE_3_1, split  # noqa: E402
from vgpl_edu.envs.object_search import ObjectSearchEnv  # noqa: E402
from vgpl_edu.utils.stats import interval_text  # noqa: E402

CAP = inspect.signature(ObjectSearchEnv).parameters["max_steps"].default  # chapter 3's episode cap

d = json.loads((repo / "data/results/table3.1.json").read_text())
rows = {r["method"]: r for r in d["rows"]}
theirs = {r["method"]: r for r in d["dissertation"]}
prov = d["provenance"]
seeds = ", ".join(str(s) for s in prov["seeds"])
models = [json.loads(Path(p).read_text()) for p in sorted(glob.glob(str(repo / "data/models/hiem/paper/house2-*.json")))]
proxies = [m for m in models if "-proxy-" in m["name"] and "HIEM-proxy" not in m["name"]]
commits = sorted({m["commit"][:7] for m in models})
dirty = any(m["dirty"] for m in models)
train_s = sum(m["train_seconds"] for m in models)
cfg = json.loads((repo / "data/models/hiem/paper/house2-HIEM-seed1.json").read_text())["config"]
predicted = [m for m in METHODS_PREDICTED if m in rows]

out = []
w = out.append
w(f"`python -m vgpl_edu reproduce table3.1 --budget paper --ship` (trained at commit {', '.join(commits)}, "
  f"{'a dirty tree' if dirty else 'clean tree'}) pre-trains a proxy per training seed "
  f"({cfg['proxy']['train']['steps']:,} atomic steps on the approach sub-task), trains A2C, DQN, Option-Critic, "
  f"H-DQN and HIEM with its three ablations ({cfg['train']['steps']:,} steps each) once per training seed {seeds} "
  f"in one generated living room with 6 targets, "
  + ("and the same for DQN, H-DQN and HIEM on chapter 4's network's images (each with its own proxy pre-trained "
     "on them), " if predicted else "")
  + f"then tests every (method, seed) on the same "
  f"{d['tests_per_house']} (target, start) pairs with a {CAP}-step cap. The {len(models)} models "
  f"({len(proxies)} of them proxies) took {train_s:,.0f} s of training, two at a time on the 2-core machine (each "
  f"model's time is in its manifest)"
  + (f"; the command took {command_s / 60:.0f} minutes" if command_s else "")
  + f". The table below was tested {'from the shipped files' if prov.get('models') == 'shipped' else 'in the same run'}"
  f" in {prov['wall_time_s']:.0f} s. Means over the seeds with 95% bootstrap intervals (full rows, AS and MS "
  f"included, in `data/results/table3.1.json` and notebook 02):\n")
w("| method | SR ours | SPL ours | AR ours | SR / SPL / AR dissertation |")
w("|---|---|---|---|---|")
for m, r in rows.items():
    if m in METHODS_PREDICTED:
        continue
    t = theirs[m]
    w(f"| {m} | " + " | ".join(interval_text(r[k], r[k + "_ci"]) for k in ("SR", "SPL", "AR"))
      + f" | {t['SR']:.2f} / {t['SPL']:.2f} / {t['AR']:.2f} |")
w("\nJudged on the intervals (`experiments.hiem.TABLE_3_1.claims`):\n")
found = TABLE_3_1.claims(d)
intrinsic = [c for c in found if c["id"].startswith("table3.1/intrinsic_helps/")]
for c in found:
    if c in intrinsic or c["id"].split("/")[1] in ("predicted_costs", "predicted_spl_above"):
        continue
    w(f"- {c['claim']}: **{c['verdict']}**")
verdicts = sorted({c["verdict"] for c in intrinsic})
pairs = f"SR of each of {', '.join(INTRINSIC[:-1])} and {INTRINSIC[-1]} above each of {', '.join(NO_INTRINSIC[:-1])} " \
        f"and {NO_INTRINSIC[-1]} ({len(intrinsic)} pairs)"
if len(verdicts) == 1:
    w(f"- intrinsic rewards help, {pairs}: **{verdicts[0]}** in every pair")
else:
    w(f"- intrinsic rewards help, {pairs}: " + "; ".join(
        f"**{v}** in {sum(c['verdict'] == v for c in intrinsic)}" for v in verdicts))
    for c in intrinsic:
        if c["verdict"] != "holds":
            w(f"  - {c['claim'].split(': ', 1)[1]}: **{c['verdict']}**")
if predicted:
    w(f"\nThe `-predicted` rows: the same agents on chapter 4's shipped `paper` network's segmentation and depth "
      f"instead of the camera's ground truth, the same seeds and test pairs. SR, SPL and AR, camera against network "
      f"(the dissertation's agents always saw its network's predictions, so its one row stands for both):\n")
    w("| agent | SR camera | SR network | SPL camera | SPL network | AR camera | AR network |")
    w("|---|---|---|---|---|---|---|")
    for m in predicted:
        gt, pr = rows[split(m)[0]], rows[m]
        w(f"| {split(m)[0]} | " + " | ".join(interval_text(r[k], r[k + "_ci"]) for k in ("SR", "SPL", "AR")
                                            for r in (gt, pr)) + " |")
    w("")
    for c in found:
        if c["id"].split("/")[1] in ("predicted_costs", "predicted_spl_above"):
            w(f"- {c['claim']}: **{c['verdict']}**")
    gaps = [(split(m)[0], rows[split(m)[0]]["SPL"] - rows[m]["SPL"]) for m in predicted]
    w("\nOn the network's images each agent's mean SPL is " + ", ".join(
        f"{abs(g):.3f} {'lower' if g > 0 else 'higher'} ({a})" for a, g in gaps) + " than on the camera's.")
print("\n".join(out))
