"""Print README's chapter 6.2 part (the demonstration precedence graph) from data/results/demo-graph.json, the
shipped `paper` manifests and models of data/models/demo_graph/paper/ (a maintainer's tool: the README quotes no
number by hand, and every sentence that states a result is chosen by the verdicts and numbers of the JSON).

usage: python .ci/readme/chapter6_demo.py .
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(sys.argv[1]).resolve()))
from vgpl_edu.experiments.reports.chapter6_demo import readme_section  # noqa: E402

print(readme_section(Path(sys.argv[1]) / "data", *sys.argv[2:]))
