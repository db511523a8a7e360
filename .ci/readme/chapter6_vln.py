"""Print README's chapter 6.1 part (Table 6.1) from data/results/table6.1.json and the shipped `paper`
manifests of data/models/vln/paper/ (a maintainer's tool: the README quotes no number by hand).

usage: python .ci/readme/chapter6_vln.py . [SECONDS]
SECONDS: the wall time of `reproduce table6.1 --budget paper --ship`, if it was measured.
"""
import glob
import json
import sys
from pathlib import Path

repo = Path(sys.argv[1])
seconds = float(sys.argv[2]) if len(sys.argv) > 2 else None
sys.path.insert(0, str(repo))
from vgpl_edu.utils.stats import interval_text  # noqa: E402

d = json.loads((repo / "data/results/table6.1.json").read_text())
models = [json.loads(Path(p).read_text()) for p in sorted(glob.glob(str(repo / "data/models/vln/paper/*.json")))]
prov, train, data = d["provenance"], d["train"], d["data"]
commits = sorted({m["commit"][:7] for m in models})
dirty = any(m["dirty"] for m in models)
train_s = sum(m["train_seconds"] for m in models)
out = [f"`python -m vgpl_edu reproduce table6.1 --budget paper --ship` (trained at commit {', '.join(commits)}, "
       f"{'a dirty' if dirty else 'clean'} tree) trains the follower, the hierarchical model and the hierarchical model "
       f"without the extra low-level data once per training seed {', '.join(map(str, prov['seeds']))}: "
       f"{train['teacher_iterations']:,} batches of {train['batch']} episodes with teacher forcing, then "
       f"{train['student_iterations']:,} with student forcing, on the {data['train_houses']} training houses' routes "
       f"({data['train_routes']} per house, {data['instructions']} instructions each; `{data['folder']}/`). "
       f"The {len(models)} models took {train_s:,.0f} s of training, two at a time on the 2-core machine"
       + (f"; the command took {seconds / 60:.0f} minutes" if seconds else "") + ". Each is tested on every "
       f"(route, instruction) of val seen ({data['val_seen_routes']} new routes per training house) and val unseen "
       f"({data['unseen_houses']} houses never trained in, {data['val_unseen_routes']} routes each). The random walk "
       f"makes {d['random_walk_hops']} random moves, the training routes' mean, then stops. Means over the seeds "
       "with 95% bootstrap intervals (`data/results/table6.1.json`, notebook 05):", "",
       "| method | split | SR | SPL | NE (m) | OSR |", "|---|---|---|---|---|---|"]
for r in d["rows"]:
    cells = [interval_text(r[k], r[f"{k}_ci"]) if f"{k}_ci" in r else f"{r[k]:.2f}" for k in ("SR", "SPL", "NE", "OSR")]
    out.append(f"| {r['method']} | {r['split']} | " + " | ".join(cells) + " |")
out += ["", "The dissertation reports no numbers for section 6.1. Judged on the intervals of the per-seed "
        "differences (`experiments.vln.TABLE_6_1.claims`):", ""]
out += [f"- {c['claim']}: **{c['verdict']}**" for c in d["claims"]]
print("\n".join(out))
