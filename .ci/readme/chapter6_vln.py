"""Print README's chapter 6.1 part (Table 6.1, its claims and the discussion) from data/results/table6.1.json and
the shipped `paper` manifests of data/models/vln/paper/ (a maintainer's tool: the README quotes no number by hand,
and every sentence that states a result is printed from the claims, as `TABLE_6_1.claims` judges the rows now).

usage: python .ci/readme/chapter6_vln.py . [SECONDS]
SECONDS: the wall time of `reproduce table6.1 --budget paper --ship`, if it was measured; SECONDS+SECONDS for a table
trained across runs (the README's: 2820+1977, seeds 1, 5, 13 then 45, 99).
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(sys.argv[1]).resolve()))
from vgpl_edu.experiments.reports.chapter6_vln import readme_section  # noqa: E402

print(readme_section(Path(sys.argv[1]) / "data", *sys.argv[2:]))
