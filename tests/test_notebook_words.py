"""The notebooks' results are printed, not typed (issue 30, "words from verdicts"): no markdown cell states a
verdict (but a cell that defines the words, marked `reports.DEFINES_VERDICTS`), and every chapter notebook prints
its "What matches" from the claims of the result on screen (`reports.what_matches`) and its `paper` discussion
from the committed JSON (`reports.paper_section`)."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from vgpl_edu.experiments.reports import DEFINES_VERDICTS, VERDICT_WORDS

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))
CHAPTERS = [p for p in NOTEBOOKS if not p.name.startswith("00_")]  # 00 is the world tour: no table


def cells(path: Path, kind: str) -> list[str]:
    return ["".join(c["source"]) for c in json.loads(path.read_text(encoding="utf-8"))["cells"]
            if c["cell_type"] == kind]


def test_every_chapter_notebook_is_checked():
    assert len(CHAPTERS) == 7, [p.name for p in CHAPTERS]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_no_verdict_typed_in_markdown(path):
    typed = [line for text in cells(path, "markdown") if not text.startswith(DEFINES_VERDICTS)
             for line in text.splitlines() if VERDICT_WORDS.search(line)]
    assert not typed, f"verdict words typed by hand in {path.name}:\n" + "\n".join(typed)


@pytest.mark.parametrize("path", CHAPTERS, ids=[p.stem for p in CHAPTERS])
def test_what_matches_and_the_paper_section_are_printed(path):
    code = "\n".join(cells(path, "code"))
    assert "what_matches(" in code or "claims_table(" in code, (
        f"{path.name} prints no 'What matches' from its claims (reports.what_matches / claims_table)")
    assert "paper_section(" in code, f"{path.name} prints no `paper` discussion (reports.paper_section)"
