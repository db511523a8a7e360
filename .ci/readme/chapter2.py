"""Print README's chapter 2 section (Table 2.1, its ablation and its Table 2.2 stand-in) from
data/results/table2.1.json and the shipped `paper` manifests of data/models/reward_from_vision/paper/
(a maintainer's tool: the README quotes no number, verdict or comparison by hand).

usage: python .ci/readme/chapter2.py . [TEST_SECONDS]
TEST_SECONDS: the wall time of `pytest -m paper tests/test_shipped_models.py -k "table2.1 or demo-graph"`, if measured.
Every sentence that states a result is printed from the claims (`TABLE_2_1.claims`, `sensor_claims`, recomputed
from the rows) or from a named field of the JSON; a reason nothing measured is printed as a hypothesis.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(sys.argv[1]).resolve()))
from vgpl_edu.experiments.reports.chapter2 import readme_section  # noqa: E402

print(readme_section(Path(sys.argv[1]) / "data", *sys.argv[2:]))
