"""Every notebook's text is clean for a reader: no control characters (a `\\frac` typed in a Python
string once became a form feed and "rac"), and every `$...$` / `$$...$$` of a markdown cell parses as
mathematics (issue 32, item 5).

The parser is matplotlib's mathtext, which knows less than MathJax (the notebooks' and the course
site's renderer). `mathjax_to_mathtext` rewrites the few forms MathJax accepts and mathtext lacks —
a macro name (`\\le`, `\\ge`, `\\tfrac`, `\\textstyle`, `\\operatorname*`), an unbraced one-token argument
(`\\mathbf c`, `\\boldsymbol\\alpha`, `\\frac1N`), a control symbol before a letter (`\\#steps`, which
mathtext reads as one macro name), a display equation over several lines — and nothing
else, so an unknown macro, an unbalanced brace or a lost backslash still fails."""
from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from matplotlib.mathtext import MathTextParser

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))
MATH = re.compile(r"\$\$(.+?)\$\$|(?<![\\$])\$(?!\$)(.+?)(?<![\\$])\$", re.S)
CODE = re.compile(r"```.*?```|`[^`\n]*`", re.S)  # code spans and fences hold no mathematics
ALIASES = {r"\le": r"\leq", r"\ge": r"\geq", r"\tfrac": r"\frac", r"\dfrac": r"\frac", r"\textstyle": "",
           r"\displaystyle": "", r"\operatorname*": r"\operatorname"}
FONTS = re.compile(r"\\(mathbf|mathbb|mathcal|mathrm|mathit|boldsymbol)\s*(\\[A-Za-z]+|[A-Za-z0-9])")
FRAC = re.compile(r"\\frac\s*([A-Za-z0-9])\s*([A-Za-z0-9])")


def mathjax_to_mathtext(expr: str) -> str:
    """The forms MathJax accepts and mathtext lacks, rewritten (the module docstring lists them)."""
    expr = " ".join(expr.split("\n"))
    for macro, alias in ALIASES.items():
        expr = re.sub(re.escape(macro) + (r"(?![A-Za-z])" if macro[-1].isalpha() else ""), lambda _: alias, expr)
    expr = re.sub(r"\\#(?=[A-Za-z])", r"\\# ", expr)
    expr = FONTS.sub(r"\\\1{\2}", expr)
    return FRAC.sub(r"\\frac{\1}{\2}", expr)


def markdown_math(source: str) -> list[str]:
    """The expressions between `$` or `$$` of a markdown cell (code spans left out)."""
    return [m.group(1) or m.group(2) for m in MATH.finditer(CODE.sub("", source))]


def cells(path: Path):
    return json.loads(path.read_text(encoding="utf-8"))["cells"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_no_control_characters(path):
    bad = [(i, hex(ord(ch))) for i, c in enumerate(cells(path)) for ch in "".join(c["source"])
           if ord(ch) < 32 and ch != "\n"]
    assert not bad, f"{path.name}: control characters (cell, char): {bad}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_every_formula_parses(path):
    parser = MathTextParser("path")
    failed = []
    for i, c in enumerate(cells(path)):
        if c["cell_type"] != "markdown":
            continue
        for expr in markdown_math("".join(c["source"])):
            try:
                parser.parse(f"${mathjax_to_mathtext(expr).strip()}$")
            except Exception as e:  # mathtext raises pyparsing's exceptions and ValueError
                failed.append(f"cell {i}: ${expr.strip()[:70]}$: {str(e).splitlines()[-1][:90]}")
    assert not failed, f"{path.name}:\n" + "\n".join(failed)


@pytest.mark.parametrize("broken", [r"\x0crac{1}{N}", "\frac{1}{N}", r"\frac{1}{N", r"\unknownmacro x", r"\mathbf{c"])
def test_the_check_fails_on_broken_formulas(broken):
    parser = MathTextParser("path")
    with pytest.raises(Exception):
        parser.parse(f"${mathjax_to_mathtext(broken)}$")


def test_aliases_keep_valid_mathjax():
    parser = MathTextParser("path")
    for expr in [r"p_i \ge 0.5", r"\frac1N \sum_i \mathbf 1_i", r"\boldsymbol\alpha_{ij} + \mathbf c_{ij}",
                 r"\tfrac{1}{2}", "a +\nb", r"\mathbb C(\tau)", r"\operatorname*{argmax}_x",
                 r"\gamma^{\#steps_i}"]:
        parser.parse(f"${mathjax_to_mathtext(expr)}$")
    assert markdown_math("cost `$x$` and $a$ and $$b$$") == ["a", "b"]


def test_the_control_check_finds_a_tab_and_a_form_feed(tmp_path):
    path = tmp_path / "nb.ipynb"
    path.write_text(json.dumps({"cells": [{"cell_type": "markdown", "source": ["$k\times$ and $\frac{1}{N}$"]}]}))
    with pytest.raises(AssertionError, match=r"\(0, '0x9'\), \(0, '0xc'\)"):
        test_no_control_characters(path)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_only_checked_cells_keep_their_outputs(path):
    """The notebooks are committed without outputs, except the cells marked `# NBVAL_CHECK_OUTPUT`, whose stored
    outputs nbval compares (a cell whose mark was taken away keeps none)."""
    kept = [i for i, c in enumerate(cells(path)) if c["cell_type"] == "code" and c.get("outputs")
            and not "".join(c["source"]).startswith("# NBVAL_CHECK_OUTPUT")]
    assert not kept, f"{path.name}: cells {kept} keep outputs without # NBVAL_CHECK_OUTPUT"
