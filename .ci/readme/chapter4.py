"""Print README's chapter 4 section from the results JSONs, the shipped manifests and (for the previous
run's verdicts and weights) the repository's history.

usage: python .ci/readme/chapter4.py . [CHAIN_LOG]  (a maintainer's tool: the README quotes no number by hand)
CHAIN_LOG lines: '=== NAME start HH:MM:SS EPOCH' / '=== NAME end HH:MM:SS EPOCH rc=0'.
Every sentence that states a result is printed from the JSONs' rows and claims (`TABLE.claims`, recomputed
from the rows); a reason nothing measured is printed as a hypothesis with the run that would test it.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(sys.argv[1]).resolve()))
from vgpl_edu.experiments.reports.chapter4 import readme_section  # noqa: E402

print(readme_section(Path(sys.argv[1]) / "data", *sys.argv[2:]))
