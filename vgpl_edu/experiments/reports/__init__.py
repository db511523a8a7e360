"""Words from verdicts: the sentences a notebook or the README states about a result, printed from the
claims of the result they describe (never typed by hand).

Two kinds of text, for two runs:

- **the result on screen** (a notebook's "What matches" cell, at whatever budget it shows):
  `what_matches` here, from the claims of that result, naming its budget and seeds;
- **the committed `paper` run** (the README's results sections and each notebook's labelled `paper`
  section): one module per chapter (`chapter2`, `chapter3`, `chapter4`, `chapter5_grid`,
  `chapter5_search`, `chapter6_demo`, `chapter6_vln`, `chapter7`), whose `readme_section(data)` prints
  the chapter's text from the committed `paper` JSONs and the shipped models' manifests. Every
  sentence there that states a result is chosen by a verdict or printed from a named JSON field; a
  reason nothing in the repository measured is printed as a hypothesis, with the run that would test it.
  `.ci/readme/update.py` writes them into the README's generated blocks, `tests/test_readme.py` checks
  the blocks, and `paper_section` gives a notebook the same text.
"""
from __future__ import annotations

import importlib
import re
from pathlib import Path
from typing import Iterable, Mapping

from ... import paths
from ...utils.stats import BASELINE_DID_NOT_LEARN, DOES_NOT_HOLD, HOLDS, NOT_SEPARATED, interval_text

__all__ = ["effect_text", "claim_line", "what_matches", "budget_note", "tally", "paper_section", "CHAPTERS", "VERDICT_WORDS",
           "DEFINES_VERDICTS"]

DATA = paths.DATA_DIR
"""the data folder the committed JSONs (results/) and shipped manifests (models/) are read from (`vgpl_edu.paths`)"""
REPO = DATA.parent
"""the folder holding it (a checkout: the repository), which paths are shown relative to"""
CHAPTERS = ("chapter2", "chapter3", "chapter4", "chapter5_grid", "chapter5_search", "chapter6_demo",
            "chapter6_vln", "chapter7")
"""the modules that print a chapter's `paper` text (each one README block)"""
VERDICT_WORDS = re.compile(r"\b(does not hold|not separated|baseline did not learn)\b|\*\*holds\*\*|[:|]\s*holds\b")
"""a verdict typed as text: its words, or "holds" in bold or after a colon or a table's bar (not the verb of
"the goal test holds"); `tests/test_readme.py` and `tests/test_notebook_words.py` look for it outside the
generated text"""
DEFINES_VERDICTS = "<!-- defines the verdict words -->"
"""the first line of a notebook's markdown cell that says what the verdict words mean (no result stated)"""


def paper_section(chapter: str, start: str | None = None, data: Path | str | None = None) -> str:
    """The text of a chapter's committed `paper` run (its module's `readme_section`, the README's block,
    printed now from the JSONs): from its first line that starts with `start` where given (e.g. "What
    the verdicts say"), to the end. A notebook's `paper` section prints it (`IPython.display.Markdown`)."""
    if chapter not in CHAPTERS:
        raise ValueError(f"unknown chapter {chapter!r}; one of {', '.join(CHAPTERS)}")
    text = importlib.import_module(f"{__name__}.{chapter}").readme_section(Path(data) if data else DATA)
    if start is None:
        return text
    lines = text.splitlines()
    at = next((i for i, line in enumerate(lines) if line.startswith(start)), None)
    if at is None:
        raise ValueError(f"{chapter}'s text has no line starting with {start!r}")
    return "\n".join(lines[at:])


def effect_text(claim: Mapping, fmt: str = "{:+.3f}") -> str:
    """A claim's effect with its 95% interval, e.g. "+0.120 [+0.050, +0.190]" ("" where it has none)."""
    if claim.get("effect") is None:
        return ""
    return interval_text(claim["effect"], claim.get("effect_ci"), fmt)


def claim_line(claim: Mapping, fmt: str = "{:+.3f}") -> str:
    """One claim as a bullet: "- [<task>, <scenario>: ]<claim>: **<verdict>** (effect <effect>)", led by
    the task and scenario where the claim is made in one of several; where its baseline did not learn,
    what the gate measured (the baseline's score against Random's) is added."""
    where = ", ".join(str(claim[k]) for k in ("task", "scenario") if claim.get(k))
    text = f"- {where + ': ' if where else ''}{claim['claim']}: **{claim['verdict']}**"
    extra = []
    e = effect_text(claim, fmt)
    if e:
        extra.append(f"effect {e}")
    if claim["verdict"] == BASELINE_DID_NOT_LEARN and claim.get("baseline_vs_random"):
        extra.append(f"the baseline against Random: {claim['baseline_vs_random']}")
    return text + (f" ({'; '.join(extra)})" if extra else "")


def tally(claims: Iterable[Mapping]) -> dict[str, int]:
    """How many claims got each verdict (every verdict listed, zeros included)."""
    claims = list(claims)
    return {v: sum(c["verdict"] == v for c in claims) for v in (HOLDS, NOT_SEPARATED, DOES_NOT_HOLD,
                                                                 BASELINE_DID_NOT_LEARN)}


def budget_note(result: Mapping) -> str:
    """Which run a text describes: its budget and training seeds, and what two seeds can show."""
    prov = result.get("provenance", {})
    seeds = prov.get("seeds") or []
    budget = prov.get("budget", "?")
    note = f"at the `{budget}` budget, training seeds {', '.join(map(str, seeds)) or '-'}"
    if 0 < len(seeds) < 3:
        note += f" ({len(seeds)} seed{'s' if len(seeds) != 1 else ''}: a row shows its seeds' range, not an interval)"
    return note


def what_matches(claims: Iterable[Mapping], result: Mapping, heading: str = "What matches") -> str:
    """The "What matches" text of the result on screen: a line naming its budget, the tally of
    verdicts, then one bullet per claim (`claim_line`)."""
    claims = list(claims)
    counts = ", ".join(f"{n} {v}" for v, n in tally(claims).items() if n)
    lines = [f"{heading} ({budget_note(result)}): {counts or 'no claims'}."]
    return "\n".join(lines + [claim_line(c) for c in claims])
