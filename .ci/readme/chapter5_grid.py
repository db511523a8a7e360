"""Print README's chapter 5 section (the goal grid world of 5.4.1: Tables 5.1, 5.3 and 5.4) from
data/results/, the shipped `paper` manifests of data/models/goalgrid/paper/ and the 1,000-episode
run of data/bench/ (a maintainer's tool: the README quotes no number by hand).

usage: python .ci/readme/chapter5_grid.py .
Every sentence that states a result is printed from the JSONs' rows and claims (`TABLE.claims`,
recomputed from the rows); a reason nothing measured is printed as a hypothesis with the run that
would test it.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(sys.argv[1]).resolve()))
from vgpl_edu.experiments.reports.chapter5_grid import readme_section  # noqa: E402

print(readme_section(Path(sys.argv[1]) / "data", *sys.argv[2:]))
