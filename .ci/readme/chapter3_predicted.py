"""Print README's paragraph on Table 3.1's -predicted rows from data/results/lesson/table3.1.json
and the lesson manifests (a maintainer's tool). usage: python .ci/readme/chapter3_predicted.py ."""
import glob
import json
import subprocess
import sys
from pathlib import Path

repo = Path(sys.argv[1])
sys.path.insert(0, str(repo))
from vgpl_edu.experiments.hiem import METHODS_PREDICTED, claims, split  # noqa: E402
from vgpl_edu.utils.stats import interval_text  # noqa: E402

d = json.loads((repo / "data/results/lesson/table3.1.json").read_text())
paper = json.loads((repo / "data/results/table3.1.json").read_text())
rows = {r["method"]: r for r in d["rows"]}
prov = d["provenance"]
seeds = ", ".join(str(s) for s in prov["seeds"])
lesson = [json.loads(Path(p).read_text()) for p in sorted(glob.glob(str(repo / "data/models/hiem/lesson/*.json")))]
truth = [m for m in lesson if "predicted" not in m["name"]]
# a ground-truth lesson model is byte-identical to the one of the paper models' commit when its sha256 is the same
BEFORE = "c11d9f4"  # main before the predicted images (its lesson models were trained by the older code)
old = {}
for m in truth:
    try:
        meta = json.loads(subprocess.check_output(
            ["git", "-C", str(repo), "show", f"{BEFORE}:data/models/hiem/lesson/{m['name']}.json"],
            stderr=subprocess.DEVNULL))
        old[m["name"]] = meta["sha256"] == m["sha256"]
    except subprocess.CalledProcessError:
        pass
out = []
w = out.append
w(f"Table 3.1's `-predicted` rows, the same agents on chapter 4's network's images (each with its own proxy "
  f"pre-trained on them), have run at `lesson` so far: `reproduce table3.1 --budget lesson --ship` at commit "
  f"{prov['commit'][:7]} (clean tree), training seeds {seeds}, the shipped `paper` network, the same 100 fixed test "
  f"pairs (`data/results/lesson/table3.1.json`). SR and SPL, camera against network:\n")
w("| agent | SR camera | SR network | SPL camera | SPL network |")
w("|---|---|---|---|---|")
for m in METHODS_PREDICTED:
    gt, pr = rows[split(m)[0]], rows[m]
    w(f"| {split(m)[0]} | " + " | ".join(interval_text(r[k], r[k + "_ci"]) for k in ("SR", "SPL") for r in (gt, pr))
      + " |")
w("")
for c in claims({"table3.1": d}):
    if "predicted" in c["claim"]:
        w(f"- {c['claim']}: **{c['verdict']}**")
w(f"\n<<PROSE: {sum(old.values())} of {len(old)} ground-truth lesson models byte-identical to commit "
  f"{BEFORE}'s>>")
print("\n".join(out))
