"""Print README's chapter 7 part from data/results/tradeoff.json (a maintainer's tool: the README quotes no number by
hand, and every sentence that states a result, the agents the gate left out included, is printed from the JSON's
verdicts and its `gate`).

usage: python .ci/readme/chapter7.py .
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(sys.argv[1]).resolve()))
from vgpl_edu.experiments.reports.chapter7 import readme_section  # noqa: E402

print(readme_section(Path(sys.argv[1]) / "data", *sys.argv[2:]))
