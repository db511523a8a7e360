"""Print README's chapter 3 results (Tables 3.1 and 3.2, the `-predicted` rows and what the verdicts say) from
data/results/table3.1.json and table3.2.json and the shipped `paper` manifests (a maintainer's tool: the README
quotes no number, verdict or comparison by hand).

usage: python .ci/readme/chapter3.py . [COMMAND_SECONDS [COMMAND_SECONDS_3_2]]
COMMAND_SECONDS: the wall time of the training `reproduce table3.1 --budget paper --ship`, if it was measured;
COMMAND_SECONDS_3_2: that of `reproduce table3.2 --budget paper --ship`.
Every sentence that states a result is printed from the claims (`TABLE_3_1.claims`, `TABLE_3_2.claims`, recomputed
from the rows) or from a named field of a JSON; a reason nothing measured is printed as a hypothesis.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(sys.argv[1]).resolve()))
from vgpl_edu.experiments.reports.chapter3 import readme_section  # noqa: E402

print(readme_section(Path(sys.argv[1]) / "data", *sys.argv[2:]))
