"""The README's results are printed, not typed (issue 30, "words from verdicts"): every generated block
(`.ci/readme/update.py`) equals what its printer prints from the committed JSONs now, and no verdict word
stands outside the generated blocks (but in the section that defines the words)."""
from __future__ import annotations

import importlib
import importlib.util
import shlex
from pathlib import Path

import pytest

from vgpl_edu.experiments.reports import VERDICT_WORDS

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("readme_update", ROOT / ".ci" / "readme" / "update.py")
update = importlib.util.module_from_spec(spec)
spec.loader.exec_module(update)

TEXT = (ROOT / "README.md").read_text(encoding="utf-8")
BLOCKS = update.blocks(TEXT)
DEFINITIONS = "## Intervals and verdicts"  # the section that says what the words mean


def test_the_readme_has_a_generated_block_per_results_section():
    commands = [m["cmd"].split()[0] for m in BLOCKS]
    assert len(commands) >= 8 and len(set(commands)) == len(commands), commands


def printed_here(command: str) -> str:
    """What a block's printer prints, computed in this process: `.ci/readme/<chapter>.py ARGS` prints
    `reports.<chapter>.readme_section(repo / "data", *ARGS)` (one interpreter instead of eight)."""
    script, *args = shlex.split(command)
    module = importlib.import_module(f"vgpl_edu.experiments.reports.{Path(script).stem}")
    return module.readme_section(ROOT / "data", *args) + "\n"


@pytest.mark.parametrize("block", BLOCKS, ids=[m["cmd"].split()[0].rsplit("/", 1)[-1] for m in BLOCKS])
def test_each_generated_block_is_what_its_printer_prints_now(block):
    assert block["body"] == printed_here(block["cmd"]), (
        f"README.md's block of {block['cmd']} is stale: run `python .ci/readme/update.py`")


def test_a_printer_script_prints_its_module():
    block = next(m for m in BLOCKS if "chapter7.py" in m["cmd"])
    assert update.printed(block["cmd"]) == printed_here(block["cmd"])


def test_no_verdict_word_outside_the_generated_blocks():
    free = update.BLOCK.sub("", TEXT)
    start = free.index(DEFINITIONS)
    end = free.index("\n## ", start + 1)
    outside = free[:start] + free[end:]
    typed = [line for line in outside.splitlines() if VERDICT_WORDS.search(line)]
    assert not typed, "verdict words typed by hand in README.md:\n" + "\n".join(typed)
