"""Print README's chapter 5.4.2 part (Tables 5.5, 5.6 and Figure 5.6, where committed) from data/results/ and
the shipped `paper` manifests and models of data/models/grg_search/paper/ (a maintainer's tool: the README quotes
no number by hand, and every sentence that states a result is chosen by the verdicts and numbers of the JSON).

usage: python .ci/readme/chapter5_search.py . [table5.5=SECONDS] [table5.6=SECONDS]
SECONDS: the wall time of the training `reproduce <table> --budget paper --ship`, if it was measured; SECONDS+SECONDS
for a table trained across runs (the cache keeps the models a cut-short run finished).
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(sys.argv[1]).resolve()))
from vgpl_edu.experiments.reports.chapter5_search import readme_section  # noqa: E402

print(readme_section(Path(sys.argv[1]) / "data", *sys.argv[2:]))
