"""The course as a site (`python -m vgpl_edu site`, vgpl_edu/site.py): built from the notebooks the suite just
executed, and checked: every chapter page, its figures and animations, every cross-reference and local link, the
API pages, the math.

The build test is in the `slow` lane (`python -m pytest -m slow`, which `.ci/run` runs after the default suite).
Where the notebooks run in the same session (`python -m pytest -m "not paper and not browser"`: every lane but the
paper and browser ones), it reads nbval's outputs of this run (the root conftest.py keeps them and runs this test
after the notebooks), so the notebooks are not executed twice; it executes only those nbval did not run whole (all
of them in the slow lane, or when this file runs alone: minutes). The other tests are quick and in the default
suite: the checker on hand-made sites, the command's one-line errors.
"""
from __future__ import annotations

import html as html_lib
import json
import re
import time
from html.parser import HTMLParser
from pathlib import Path

import nbformat
import pytest

from vgpl_edu import paths, site
from vgpl_edu.__main__ import main
from vgpl_edu.budget import get_budget

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
# a few key modules, each with an object its page must document
KEY_API = {"vgpl_edu.evaluation": "vgpl_edu.evaluation.spl",
           "vgpl_edu.agents.common": "vgpl_edu.agents.common.n_step_returns",
           "vgpl_edu.utils.learning_curves": "vgpl_edu.utils.learning_curves.LiveCurves",
           "vgpl_edu.world.lattice": "vgpl_edu.world.lattice.goal_poses",
           "vgpl_edu.site": "vgpl_edu.site.check_site"}

class _Page(HTMLParser):
    """A page's ids, its links' (text, href), its images' src and its script sources."""

    def __init__(self, text: str):
        super().__init__(convert_charrefs=True)
        self.ids, self.links, self.images, self.scripts, self._open = set(), [], [], [], []
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if attrs.get("id"):
            self.ids.add(attrs["id"])
        if tag == "a":
            self._open.append([attrs.get("href", ""), ""])
        elif tag == "img" and attrs.get("src"):
            self.images.append(attrs["src"])
        elif tag == "script" and attrs.get("src"):
            self.scripts.append(attrs["src"])

    def handle_endtag(self, tag):
        if tag == "a" and self._open:
            href, text = self._open.pop()
            self.links.append((text.strip(), href))

    def handle_data(self, data):
        for link in self._open:
            link[1] += data


def _outputs(nb, keep) -> int:
    return sum(1 for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if keep(o))


def _is_figure(out) -> bool:  # what MyST-NB shows as an <img>: a PNG with no richer form beside it
    data = out.get("data", {})
    return "image/png" in data and "text/html" not in data and site.WIDGET not in data


def _is_animation(out) -> bool:  # plotting.animation_html: matplotlib's to_jshtml
    return 'class="animation"' in str(out.get("data", {}).get("text/html", ""))


# ---------------------------------------------------------------- the site, built from this run's notebooks
@pytest.mark.slow
@pytest.mark.after_notebooks
def test_the_site_builds_from_the_executed_notebooks_and_every_page_and_link_resolves(nbval_executed, tmp_path):
    pytest.importorskip("myst_nb")  # the `site` extra (environment.txt pins it)
    names = site.chapter_names(NOTEBOOKS)
    executed = tmp_path / "executed"
    executed.mkdir()
    for name, nb in nbval_executed.items():
        if name in names:
            nbformat.write(nb, executed / name)
    missing = [n for n in names if n not in nbval_executed]
    budget = get_budget()  # the suite's: smoke unless VGPL_BUDGET says otherwise
    print(f"from nbval's outputs: {len(names) - len(missing)} notebooks; executed here at {budget}: {missing}")
    if missing:  # this file alone, or a notebook that failed under nbval
        site.execute_notebooks(missing, NOTEBOOKS, executed, budget)

    start, cpu = time.perf_counter(), time.process_time()
    result = site.build_site(budget, tmp_path / "site", executed, log=lambda line: None)  # check_site: a
    seconds = time.perf_counter() - start  # SiteError naming each page, link, image or anchor that does not resolve
    print(f"site built in {seconds:.1f} s wall, {time.process_time() - cpu:.1f} s CPU in this process; "
          f"{result.pages} pages, {result.links} local links, {result.images} images; Sphinx warnings "
          f"{result.warnings}")

    html = result.html_dir
    manifest = json.loads((html / site.MANIFEST).read_text())
    assert [f"{site.CHAPTERS}/{Path(n).stem}.html" for n in names] == manifest["pages"][:len(names)]

    index = _Page((html / "index.html").read_text())
    chapter_links = {href.split("#")[0] for _, href in index.links if href.startswith(f"{site.CHAPTERS}/")}
    assert chapter_links == {f"{site.CHAPTERS}/{Path(n).stem}.html" for n in names}
    for name in names:
        nb = nbformat.read(executed / name, as_version=4)
        page_text = (html / site.CHAPTERS / f"{Path(name).stem}.html").read_text()
        page = _Page(page_text)
        assert f"<h1>{site.notebook_title(nb)}" in html_lib.unescape(page_text), f"{name}: its title is not its page's"
        # figures: an <img> per image output, each file there (check_site); animations inline
        figures = [src for src in page.images if "_images/" in src]
        assert len(figures) >= _outputs(nb, _is_figure), f"{name}: {len(figures)} images for " \
                                                          f"{_outputs(nb, _is_figure)} figure outputs"
        assert page_text.count('class="animation"') >= _outputs(nb, _is_animation), f"{name}: an animation is missing"
        # math: rendered by MathJax where the markdown has $...$
        markdown = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
        if "$" in markdown:
            assert 'class="math' in page_text, f"{name}: no math on the page"
            assert any("mathjax" in src.lower() for src in page.scripts), f"{name}: MathJax is not loaded"
        # cross-references: every `vgpl_edu.x.y` the markdown names, if it names something, links to its API entry
        linked = {}
        for text, href in page.links:
            linked.setdefault(text, set()).add(href)
        for dotted in sorted(set(re.findall(r"`(vgpl_edu(?:\.\w+)+)(?:\(\))?`", markdown))):
            target = site.library_target(dotted)
            if target is None:
                continue
            role, canonical = target
            anchor = f"module-{canonical}" if role == "mod" else canonical
            assert any(h.endswith(f"#{anchor}") and f"{site.API}/" in h for h in linked.get(dotted, ())), \
                f"{name}: `{dotted}` does not link to its API entry (#{anchor}); links found: {linked.get(dotted)}"

    for module, obj in KEY_API.items():
        api_page = html / site.API / f"{module}.html"
        assert api_page.is_file(), f"no API page for {module}"
        ids = _Page(api_page.read_text()).ids
        assert f"module-{module}" in ids and obj in ids, f"{module}'s page lacks #{obj}"


# ---------------------------------------------------------------- the checker, on hand-made sites
def _write(root: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)
    return root


def test_check_site_passes_a_sound_site(tmp_path):
    _write(tmp_path, {
        "index.html": '<a href="chapters/a.html#part">a</a> <a href="#top" id="top">top</a> <img src="_images/x.png">'
                      ' <a href="https://example.org/">out</a> <a href="mailto:x@y">m</a>'
                      ' <img src="data:image/png;base64,AA"> <script src="https://cdn.example/mathjax.js"></script>'
                      ' <a href="chapters/">folder</a>',
        "chapters/a.html": '<section id="part"><a href="../index.html">up</a></section>',
        "chapters/index.html": "<p>folder index</p>",
        "_images/x.png": "png",
        site.MANIFEST: json.dumps({"pages": ["chapters/a.html"]}),
    })
    assert site.check_site(tmp_path) == []
    assert site.check_site(tmp_path.parent / tmp_path.name) == []


def test_check_site_finds_a_broken_link_a_missing_image_a_missing_anchor_and_a_missing_chapter(tmp_path):
    _write(tmp_path, {
        "index.html": '<a href="chapters/gone.html">a</a> <img src="_images/missing.png">'
                      ' <a href="chapters/a.html#nowhere">b</a> <a href="#here">c</a>',
        "chapters/a.html": '<p id="somewhere">a</p>',
        site.MANIFEST: json.dumps({"pages": ["chapters/a.html", "chapters/b.html"]}),
    })
    problems = site.check_site(tmp_path)
    assert len(problems) == 5, problems
    text = "\n".join(problems)
    assert "chapters/b.html: the page is missing" in text
    assert "index.html: a.href='chapters/gone.html': chapters/gone.html does not exist" in text
    assert "index.html: img.src='_images/missing.png': _images/missing.png does not exist" in text
    assert "index.html: a.href='chapters/a.html#nowhere': no anchor #nowhere in chapters/a.html" in text
    assert "index.html: a.href='#here': no anchor #here in index.html" in text
    assert site.check_site(tmp_path / "nothing") == [f"{tmp_path / 'nothing'}: no index.html (is this a built site?)"]


def test_a_widget_output_becomes_its_note_and_a_progress_bar_goes():
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("panel", outputs=[
        nbformat.v4.new_output("display_data", data={site.WIDGET: {"model_id": "a"},
                                                     "text/plain": "VBox(children=(...))"}),
        nbformat.v4.new_output("display_data", data={site.WIDGET: {"model_id": "b"},
                                                     "text/plain": "  0%|          | 0/50 [00:00<?, ?it/s]"}),
        nbformat.v4.new_output("stream", name="stdout", text="kept\n")])])
    nb.metadata["widgets"] = {"application/vnd.jupyter.widget-state+json": {}}
    assert site.static_outputs(nb) == 2
    outs = nb.cells[0].outputs
    assert [o.get("data", {}).get("text/plain", o.get("text")) for o in outs] == [site.WIDGET_NOTE, "kept\n"]
    assert "widgets" not in nb.metadata


def test_library_names_resolve_to_where_they_are_documented():
    assert site.library_target("vgpl_edu.evaluation") == ("mod", "vgpl_edu.evaluation")
    assert site.library_target("vgpl_edu.evaluation.spl") == ("obj", "vgpl_edu.evaluation.spl")
    assert site.library_target("vgpl_edu.evaluation.spl()") == ("obj", "vgpl_edu.evaluation.spl")
    assert site.library_target("vgpl_edu.plotting.plot_live_curves")[1].startswith("vgpl_edu.plotting.")
    assert site.library_target("vgpl_edu.no_such_module") is None
    assert site.library_target("vgpl_edu.evaluation.no_such_function") is None
    assert site.library_target("numpy.mean") is None


# ---------------------------------------------------------------- the command's one-line errors
def _one_line_error(capsys, argv: list[str], *needles: str) -> str:
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("error: "), err
    for needle in needles:
        assert needle in err, err
    return err


def test_site_refuses_an_unknown_budget(capsys):
    _one_line_error(capsys, ["site", "--budget", "lessons"], "budget must be one of", "'lessons'")


def test_site_refuses_an_executed_folder_without_the_notebooks(capsys, tmp_path):
    pytest.importorskip("myst_nb")  # checked first: without the extra, that is the one line
    _one_line_error(capsys, ["site", "--budget", "smoke", "--executed", str(tmp_path)],
                    f"--executed {tmp_path} lacks", "00_world_tour.ipynb")
    _one_line_error(capsys, ["site", "--budget", "smoke", "--executed", str(tmp_path / "absent")], "is not a folder")
    for name in site.chapter_names(NOTEBOOKS):  # the notebooks, but not executed
        (tmp_path / name).write_bytes((NOTEBOOKS / name).read_bytes())
    _one_line_error(capsys, ["site", "--budget", "smoke", "--executed", str(tmp_path)], "is not executed", "never ran")


def test_site_refuses_an_unwritable_or_file_out(capsys, tmp_path):
    pytest.importorskip("myst_nb")
    executed = tmp_path / "executed"
    executed.mkdir()
    for name in site.chapter_names(NOTEBOOKS):  # executed in name only: the --out check comes before any work
        nb = nbformat.read(NOTEBOOKS / name, as_version=4)
        for cell in nb.cells:
            if cell.cell_type == "code":
                cell.execution_count = 1
        nbformat.write(nb, executed / name)
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    _one_line_error(capsys, ["site", "--budget", "smoke", "--executed", str(executed), "--out", str(a_file)],
                    "is a file, not a folder")
    _one_line_error(capsys, ["site", "--budget", "smoke", "--executed", str(executed), "--out", str(a_file / "site")],
                    "is not writable")
    occupied = tmp_path / "occupied"
    _write(occupied, {"html/mine.txt": "a file of the user's"})
    _one_line_error(capsys, ["site", "--budget", "smoke", "--executed", str(executed), "--out", str(occupied)],
                    "is not empty and is not a site built here")
    assert (occupied / "html" / "mine.txt").is_file()


def test_site_outside_a_checkout_says_it_needs_one(capsys, monkeypatch):
    monkeypatch.setattr(paths, "IN_CHECKOUT", False)
    _one_line_error(capsys, ["site", "--budget", "smoke"], "notebooks of a checkout", "--executed")


def test_a_broken_site_fails_the_command_one_line_per_problem(capsys, monkeypatch):
    def broken(*args, **kwargs):
        raise site.SiteError(["index.html: a.href='x.html': x.html does not exist",
                              "chapters/a.html: img.src='../_images/y.png': _images/y.png does not exist"])

    monkeypatch.setattr(site, "build_site", broken)
    assert main(["site", "--budget", "smoke"]) == 1
    err = capsys.readouterr().err.splitlines()
    assert err == ["error: index.html: a.href='x.html': x.html does not exist",
                   "error: chapters/a.html: img.src='../_images/y.png': _images/y.png does not exist"]
