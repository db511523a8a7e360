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
           "DEFINES_VERDICTS", "claims_table", "all_claims", "about_these_results"]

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


def command_seconds(arg: str | None) -> list[float]:
    """A printer's measured wall time of a training command: "2820" -> [2820.0]; "4776+1487" -> both runs of a
    table trained across runs (the cache keeps the models a cut-short or earlier run finished); None -> []."""
    if not arg:
        return []
    try:
        return [float(x) for x in arg.split("+")]
    except ValueError:
        raise ValueError(f"a command's wall time is SECONDS or SECONDS+SECONDS, not {arg!r}") from None


def took_text(seconds: list[float]) -> str:
    """"; the command took 47 minutes", or across runs "; the command took 104 minutes in 2 runs (80 + 25 minutes:
    each run went on from the models the cache kept)"; "" when unmeasured."""
    if not seconds:
        return ""
    text = f"; the command took {sum(seconds) / 60:.0f} minutes"
    if len(seconds) > 1:
        text += (f" in {len(seconds)} runs ({' + '.join(f'{x / 60:.0f}' for x in seconds)} minutes: each run trained "
                 "only the models no earlier run had left, cached or shipped)")
    return text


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


# ---------------------------------------------------------------- a notebook's results, taught
def _result_of(claim: Mapping, results: Mapping) -> Mapping:
    """The result a claim was judged on: `results` itself (one result, with its provenance) or, from a
    {table name: result} dict, the claim's table's."""
    if "provenance" in results:
        return results
    name = claim.get("table")
    if name not in results:
        raise KeyError(f"claim {claim.get('id')!r} is of {name!r}; results has {', '.join(map(str, results))}")
    return results[name]


def claims_table(headlines: Iterable[tuple[str, str]], claims: Iterable[Mapping], results: Mapping,
                 fmt: str = "{:+.3f}") -> str:
    """A chapter's headline claims as one Markdown table: the dissertation's words, what we measured
    (the claim as we test it, with its effect and 95% interval), the verdict, and the run it was
    judged on (its budget and training seeds, `budget_note`).

    headlines: (claim id, the dissertation's words) of the three to five claims a chapter leads with,
    its module's `HEADLINES`; claims: the claims of the result(s) on screen (`TABLE.claims(result)`);
    results: that result, or {table name: result} where the claims come from several tables. A
    headline whose claim is missing is a KeyError naming the claims there are (`find_claim`); the
    full list is `all_claims`."""
    from ..base import find_claim

    claims = list(claims)
    rows = ["| The dissertation says | We measured | Verdict | Judged on |", "|---|---|---|---|"]
    for claim_id, words in headlines:
        c = find_claim(claims, claim_id)
        where = ", ".join(str(c[k]) for k in ("task", "scenario") if c.get(k))
        ours = (f"{where}: " if where else "") + c["claim"]
        e = effect_text(c, fmt)
        if e:
            ours += f" (effect {e})"
        if c["verdict"] == BASELINE_DID_NOT_LEARN and c.get("baseline_vs_random"):
            ours += f" (the baseline against Random: {c['baseline_vs_random']})"
        cells = [words, ours, f"**{c['verdict']}**", budget_note(_result_of(c, results))]
        rows.append("| " + " | ".join(cell.replace("|", "\\|").replace("\n", " ") for cell in cells) + " |")
    return "\n".join(rows)


def all_claims(claims: Iterable[Mapping], result: Mapping) -> str:
    """Every claim of the result on screen, one bullet each, behind the headline table
    (`what_matches` with the heading "All claims")."""
    return what_matches(claims, result, heading="All claims")


def about_these_results(shown: Mapping[str, tuple[Mapping | None, str]], retest: str | None = "RETEST",
                        retest_text: str | None = None) -> str:
    """A notebook's "About these results" cell: for each result on screen (name -> `shown_result`'s
    (result, line)), which run it is (the line), and its provenance (budget, training seeds, where the
    models came from, the commit and date it was written at); then how to change what is shown: the
    `retest` flag of the notebook (None: it has none; `retest_text`: what it does where that differs from
    the default sentence, e.g. a notebook that re-tests the `paper` models), `VGPL_MODELS` and `reproduce`."""
    lines = ["**About these results.**", ""]
    for name, (result, line) in shown.items():
        if result is None:
            lines.append(f"- `{name}`: {line}")
            continue
        p = result.get("provenance", {})
        seeds = ", ".join(map(str, p.get("seeds") or [])) or "-"
        commit = str(p.get("commit") or "?")[:7] + (" (dirty tree)" if p.get("dirty") else "")
        lines.append(f"- `{name}`: {line}. Budget `{p.get('budget', '?')}`, training seeds {seeds}, models "
                     f"`{p.get('models', '?')}`, written at commit {commit} on {str(p.get('date', '?'))[:10]}"
                     f" in {p.get('wall_time_s', '?')} s.")
    lines.append("")
    how = []
    if retest:
        how.append(f"`{retest} = True` in the results cell " + (retest_text or (
            "runs a table now, at the notebook's budget, from that budget's shipped models where they match this "
            "code (else it trains them)")))
    how.append("`VGPL_MODELS` chooses where a run takes its models: `auto` (shipped where they match the code, "
               "else the local cache, trained if missing), `shipped` (nothing trains) or `train` (the local cache)")
    how.append("`python -m vgpl_edu reproduce <table> --budget <budget>` writes a table's JSON from the command line, "
               "and `python -m vgpl_edu where` prints where the results and models are")
    lines += [f"- {h}." for h in how]
    return "\n".join(lines)
