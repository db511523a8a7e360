"""Print README's Budgets part (each table's training seeds at `paper`, the estimated cost at `full`) from the committed
JSONs and the shipped `paper` models (a maintainer's tool: the README types no result by hand).

usage: python .ci/readme/budgets.py .
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(sys.argv[1]).resolve()))
from vgpl_edu.experiments.reports.budgets import readme_section  # noqa: E402

print(readme_section(Path(sys.argv[1]) / "data"))
