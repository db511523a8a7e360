"""`python -m vgpl_edu site`: the course as a browsable site, built from the executed notebooks.

Four steps (README, "The course as a site"; docs/ARCHITECTURE.md):

1. **Execute** the chapter notebooks (``notebooks/*.ipynb`` of a checkout) at a budget with nbclient,
   in a kernel of this interpreter whose environment has ``VGPL_BUDGET`` set and matplotlib's inline
   backend, from ``notebooks/`` (``execute_notebooks``); or take already executed ones
   (``--executed DIR``, which the suite's site test fills from nbval's outputs).
2. **Stage** a Sphinx source folder, all of it generated (``write_source``): ``conf.py``, an index
   whose chapter list is a toctree of the notebooks (their titles and sections are the notebooks'
   own headings), the notebooks themselves, and the API reference (autosummary's pages over
   ``vgpl_edu``, one per module, ``automodule`` with its members).
3. **Build** it with Sphinx and MyST-NB in this process (``run_sphinx``): ``$...$`` and ``$$...$$``
   through MyST's dollarmath and amsmath, rendered by MathJax; figures (``image/png``) and
   animations (the ``text/html`` of ``plotting.animation_html``) inline, as executed. This module is
   also the build's Sphinx extension (``setup``): a notebook's ```vgpl_edu.x.y``` links to its API
   entry, a heading answers to JupyterLab's anchor too, and two repairs keep the API pages fast and
   their links whole.
4. **Check** the built site (``check_site``): every chapter page exists, and every local ``href`` /
   ``src`` of every page resolves, file and ``#anchor``.

The docstrings are Markdown-ish plain text, not reST: their reST warnings are written to a file and
counted, never fatal. Sphinx and MyST-NB come with the optional extra ``site``.
"""
from __future__ import annotations

import builtins
import json
import os
import re
import shutil
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

from . import paths
from .budget import get_budget

EXTRA_HINT = "install the `site` extra: pip install -e \".[site]\" (Sphinx and MyST-NB)"
MANIFEST = "vgpl_site.json"  # in the built site: what was built, read by check_site
BUILD_MARK = ".vgpl_site_build"  # in the build folder: a folder this command may empty
INLINE_BACKEND = "module://matplotlib_inline.backend_inline"  # figures as image/png outputs
BUILTINS = frozenset(dir(builtins))
CHAPTERS = "chapters"  # the notebooks' folder in the source and the site
API = "api"  # the API reference's folder


class SiteError(RuntimeError):
    """The site could not be built or is broken: ``problems`` holds one line per problem."""

    def __init__(self, problems: Sequence[str]):
        self.problems = list(problems)
        super().__init__("; ".join(self.problems))


@dataclass
class SiteResult:
    """What ``build_site`` built: the site's index, its folders, the counts and times."""

    index: Path
    html_dir: Path
    build_dir: Path
    budget: str
    chapters: list[str]
    execute_seconds: float
    build_seconds: float
    pages: int = 0
    links: int = 0
    images: int = 0
    warnings: dict[str, int] = field(default_factory=dict)
    warnings_file: Path | None = None


# ---------------------------------------------------------------- the notebooks
def notebooks_dir() -> Path:
    """The checkout's ``notebooks/``; a ValueError outside a checkout."""
    folder = paths.REPO_DIR / "notebooks"
    if not paths.IN_CHECKOUT or not folder.is_dir():
        raise ValueError("the site is built from the notebooks of a checkout (notebooks/ beside pyproject.toml), "
                         f"and {paths.REPO_DIR} is none; run it in a clone of the repository, or give --executed DIR "
                         "with executed notebooks")
    return folder


def chapter_names(folder: Path) -> list[str]:
    """The chapter notebooks of a folder, in reading order (their names sort so)."""
    return sorted(p.name for p in Path(folder).glob("*.ipynb"))


def check_executed(folder: str | Path, names: Sequence[str] | None = None) -> list[str]:
    """The notebooks of an ``--executed`` folder, checked before any work: a ValueError naming the
    missing ones (``names``: the chapters expected) or one whose code cells did not all run."""
    import nbformat

    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"--executed {folder} is not a folder; give the folder of the executed notebooks")
    found = chapter_names(folder)
    expected = list(names) if names is not None else found
    if not expected:
        raise ValueError(f"--executed {folder} holds no notebooks (*.ipynb); give the folder of the executed notebooks")
    missing = [n for n in expected if n not in found]
    if missing:
        raise ValueError(f"--executed {folder} lacks {len(missing)} of the {len(expected)} notebooks: "
                         f"{', '.join(missing)}; execute them there, or leave --executed out to execute them all")
    for name in expected:
        try:
            nb = nbformat.read(folder / name, as_version=4)
        except Exception as err:  # nbformat's errors are of many kinds: not JSON, not a notebook
            raise ValueError(f"--executed {folder / name} is not a notebook ({type(err).__name__}: "
                             f"{str(err).splitlines()[0] if str(err) else ''})") from None
        unrun = [i for i, c in enumerate(c for c in nb.cells if c.cell_type == "code") if c.execution_count is None]
        if unrun:
            more = f" and {len(unrun) - 1} more" if len(unrun) > 1 else ""
            raise ValueError(f"--executed {folder / name} is not executed: code cell {unrun[0]}{more} never ran; "
                             "execute it, or leave --executed out")
    return expected


def _kernel_manager():
    """A kernel manager whose ``python3`` kernel is this interpreter (whatever kernels are installed)."""
    import ipykernel.kernelspec
    from jupyter_client import KernelManager
    from jupyter_client.kernelspec import KernelSpecManager

    class ThisInterpreter(KernelSpecManager):
        def get_kernel_spec(self, kernel_name):
            return self.kernel_spec_class(resource_dir=ipykernel.kernelspec.RESOURCES,
                                          **ipykernel.kernelspec.get_kernel_dict())

    return KernelManager(kernel_name="python3", kernel_spec_manager=ThisInterpreter())


def kernel_env(budget: str) -> dict[str, str]:
    """The kernel's environment: this one, at ``budget``, with matplotlib's inline backend (an
    ``MPLBACKEND=Agg`` from the shell would leave the figures out)."""
    return {**os.environ, "VGPL_BUDGET": budget, "MPLBACKEND": INLINE_BACKEND}


def execute_notebooks(names: Sequence[str], source: Path, folder: Path, budget: str, *, timeout: int = 1200,
                      log: Callable[[str], None] = print) -> dict[str, float]:
    """Execute ``source/<name>`` for each name into ``folder/<name>`` at ``budget`` (nbclient, cwd
    ``source``): name -> seconds. A failing cell is a SiteError naming the notebook and the cell."""
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError

    folder.mkdir(parents=True, exist_ok=True)
    seconds = {}
    for name in names:
        nb = nbformat.read(source / name, as_version=4)
        client = NotebookClient(nb, km=_kernel_manager(), timeout=timeout, kernel_name="python3",
                                resources={"metadata": {"path": str(source)}})
        start = time.perf_counter()
        try:
            client.execute(env=kernel_env(budget), stderr=subprocess.DEVNULL)  # the kernel's own log lines
        except CellExecutionError as err:
            code = [c for c in nb.cells if c.cell_type == "code"]
            failed = next((i for i, c in enumerate(code) if any(o.get("output_type") == "error" for o in c.outputs)),
                          "?")
            raise SiteError([f"{name} failed at {budget} in code cell {failed}: {err.ename}: "
                             f"{' '.join(str(err.evalue).split())[:300]}"]) from None
        seconds[name] = time.perf_counter() - start
        nbformat.write(nb, folder / name)
        log(f"  {name}: {seconds[name]:.0f} s")
    return seconds


# ---------------------------------------------------------------- the Sphinx source
CONF = '''\
# Generated by `python -m vgpl_edu site` (vgpl_edu/site.py): rebuild rather than edit.
project = "vgpl_edu"
release = version = {version!r}
extensions = ["myst_nb", "sphinx.ext.autodoc", "sphinx.ext.autosummary", "vgpl_edu.site"]
exclude_patterns = ["**.ipynb_checkpoints"]
templates_path = ["_templates"]
root_doc = "index"

# the notebooks, as executed (never re-run here)
nb_execution_mode = "off"
nb_merge_streams = True
nb_render_markdown_format = "myst"  # a text/markdown output (a generated table) gets math and tables too
myst_enable_extensions = ["dollarmath", "amsmath"]
myst_dmath_double_inline = True
myst_heading_anchors = 3
# the notebooks' heading levels are theirs; a link to JupyterLab's anchor of a heading (`02_hiem.ipynb#The-task`),
# which MyST does not know, resolves on the page (vgpl_edu.site's JupyterAnchors), and check_site checks every link
suppress_warnings = ["myst.header", "myst.xref_missing"]

# the API reference: one page per module, its docstrings (Markdown-ish plain text, read as reST:
# their warnings are counted, not fatal)
autosummary_generate = True
# a module's own members only: a package's re-exports (its __all__) are documented where they are defined
autodoc_default_options = {{"members": True, "undoc-members": True, "show-inheritance": True,
                           "ignore-module-all": True}}
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
add_module_names = False
default_role = "py:obj"  # a docstring's `name`: a link where it names something documented

html_theme = "alabaster"
html_title = {title!r}
html_theme_options = {{"description": {description!r}, "fixed_sidebar": True, "sidebar_width": "260px",
                      "page_width": "1200px"}}
html_sidebars = {{"**": ["about.html", "navigation.html", "relations.html", "searchbox.html"]}}
html_show_sourcelink = False
html_copy_source = False
html_static_path = ["_static"]
html_css_files = ["vgpl_site.css"]  # printed output wraps (a claim is one long line); code keeps its lines
'''

CSS = "div.cell_output pre, div.output pre { white-space: pre-wrap; overflow-wrap: anywhere; }\n"

MODULE_TEMPLATE = """\
{{ fullname | escape | underline }}

.. automodule:: {{ fullname }}

{%- block modules %}
{%- if modules %}

.. rubric:: Modules

.. autosummary::
   :toctree:
   :recursive:
{% for item in modules %}
   {{ item }}
{%- endfor %}
{% endif %}
{%- endblock %}
"""


def _intro() -> str:
    """The index's opening: the README's paragraphs before its first section in a checkout, else the
    package's docstring (what the course is, in the words already written for it)."""
    readme = paths.REPO_DIR / "README.md"
    if paths.IN_CHECKOUT and readme.is_file():
        text = readme.read_text(encoding="utf-8").split("\n## ", 1)[0]
        return "\n".join(text.splitlines()[1:]).strip()  # the `# vgpl_edu` title is the page's own
    import vgpl_edu

    return (vgpl_edu.__doc__ or "").split("\n\n", 1)[-1].strip()


def notebook_title(nb) -> str:
    """A notebook's title: the first ``# `` heading of its markdown ("" if it has none)."""
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            for line in cell.source.splitlines():
                if line.startswith("# "):
                    return line[2:].strip()
    return ""


WIDGET = "application/vnd.jupyter.widget-view+json"
WIDGET_NOTE = "(an interactive ipywidgets view: it needs the notebook's running kernel, in JupyterLab)"
_PROGRESS_BAR = re.compile(r"\d+%\||\d+/\d+ \[")  # tqdm's text: "100%|####| 50/50 [00:01<00:00, ...]"


def static_outputs(nb) -> int:
    """A page has no kernel: a widget output (the panel, a progress bar) shows its text instead,
    which for the panel is a widget's repr and for a bar its first state. Bars are dropped and a
    panel says what it is; returns how many outputs changed."""
    changed = 0
    nb.metadata.pop("widgets", None)  # the widgets' state: MyST-NB would load their JavaScript for it
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        kept = []
        for out in cell.get("outputs", []):
            data = out.get("data", {})
            if WIDGET in data:
                changed += 1
                if _PROGRESS_BAR.search(str(data.get("text/plain", ""))):
                    continue
                out["data"] = {"text/plain": WIDGET_NOTE}
            kept.append(out)
        cell.outputs = kept
    return changed


def write_source(executed: Path, names: Sequence[str], source: Path, budget: str) -> list[str]:
    """The Sphinx source folder, generated whole: conf.py, the index, the notebooks (chapters/),
    the API reference's root page and template. Returns the chapters' document names."""
    import nbformat

    import vgpl_edu

    if source.exists():
        shutil.rmtree(source)
    (source / CHAPTERS).mkdir(parents=True)
    (source / "_templates" / "autosummary").mkdir(parents=True)
    docs = []
    for name in names:
        nb = nbformat.read(executed / name, as_version=4)
        if not notebook_title(nb):
            raise SiteError([f"{name} has no title: its first markdown cell should open with `# <title>`"])
        nb.metadata.setdefault("language_info", {"name": "python"})
        static_outputs(nb)
        nbformat.write(nb, source / CHAPTERS / name)
        docs.append(f"{CHAPTERS}/{Path(name).stem}")
    first_line = (vgpl_edu.__doc__ or "vgpl_edu").strip().splitlines()[0]
    title, _, description = first_line.partition(": ")
    (source / "conf.py").write_text(CONF.format(version=vgpl_edu.__version__, title=f"vgpl_edu {vgpl_edu.__version__}",
                                                description=description.rstrip(".")), encoding="utf-8")
    (source / "_templates" / "autosummary" / "module.rst").write_text(MODULE_TEMPLATE, encoding="utf-8")
    (source / "_static").mkdir()
    (source / "_static" / "vgpl_site.css").write_text(CSS, encoding="utf-8")
    chapters = "\n".join(docs)
    (source / "index.md").write_text(
        f"# {first_line}\n\n{_intro()}\n\n"
        f"The chapters below are the notebooks of `notebooks/`, executed at the `{budget}` budget "
        f"(vgpl_edu {vgpl_edu.__version__}; `python -m vgpl_edu site --budget {budget}`).\n\n"
        f"```{{toctree}}\n:caption: Chapters\n:maxdepth: 2\n\n{chapters}\n```\n\n"
        f"```{{toctree}}\n:caption: Reference\n:maxdepth: 1\n\n{API}/index\n```\n", encoding="utf-8")
    (source / API).mkdir()
    (source / API / "index.rst").write_text(
        "API reference\n=============\n\nGenerated from the package's docstrings (Sphinx autodoc and autosummary),"
        " one page per module.\n\n.. autosummary::\n   :toctree: .\n   :recursive:\n\n   vgpl_edu\n",
        encoding="utf-8")
    return docs


def run_sphinx(source: Path, html_dir: Path, doctrees: Path, warnings_file: Path, parallel: int | None = None
               ) -> dict[str, int]:
    """Build ``source`` into ``html_dir`` with Sphinx, in this process, from a fresh environment, on
    ``parallel`` processes (default 1: two gave no wall-clock gain on 2 cores, 43 s against 44 s, and cost the
    second core). Its messages go to ``warnings_file``;
    returns the warnings counted by where they come from."""
    try:
        from sphinx.application import Sphinx
        from sphinx.util.docutils import docutils_namespace, patch_docutils
    except ImportError:
        raise ImportError(f"the site needs Sphinx and MyST-NB: {EXTRA_HINT}") from None
    import io

    status, warning = io.StringIO(), io.StringIO()
    with patch_docutils(source), docutils_namespace():
        app = Sphinx(str(source), str(source), str(html_dir), str(doctrees), "html", status=status, warning=warning,
                     freshenv=True, keep_going=True, verbosity=0,
                     parallel=parallel if parallel is not None else 1)
        app.build(force_all=True)
    text = re.sub(r"\x1b\[[0-9;]*m", "", warning.getvalue())  # Sphinx colours its messages
    lines = [line for line in text.splitlines() if "WARNING" in line or "ERROR" in line]
    warnings_file.write_text(text, encoding="utf-8")
    counts = {"chapters": sum(f"{os.sep}{CHAPTERS}{os.sep}" in line for line in lines)}
    counts["api and docstrings"] = len(lines) - counts["chapters"]
    if app.statuscode:
        raise SiteError([f"Sphinx failed (status {app.statuscode}); its messages: {warnings_file}"])
    return counts


# ---------------------------------------------------------------- the Sphinx extension: names -> API links
_NAME = re.compile(r"vgpl_edu(?:\.[A-Za-z_]\w*)+")


def library_target(name: str) -> tuple[str, str] | None:
    """Where a dotted name of the package is documented: ``(role, target)`` ("mod" or "obj", the
    canonical name: a re-exported function by its defining module), or None if it names nothing."""
    import importlib

    name = name.removesuffix("()")
    if not _NAME.fullmatch(name):
        return None
    parts = name.split(".")
    for cut in range(len(parts), 0, -1):
        module_name = ".".join(parts[:cut])
        try:
            obj = importlib.import_module(module_name)
        except ImportError:
            continue
        except Exception:  # a module that fails to import is autodoc's to report
            return None
        rest = parts[cut:]
        if not rest:
            return "mod", module_name
        try:
            for attr in rest:
                obj = getattr(obj, attr)
        except AttributeError:
            return None
        if isinstance(obj, type(sys)):
            return "mod", obj.__name__
        module, qualname = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
        if isinstance(module, str) and module.startswith("vgpl_edu") and isinstance(qualname, str) \
                and "<" not in qualname:
            return "obj", f"{module}.{qualname}"
        return "obj", name  # data (a constant, a table): documented where it is assigned
    return None


def setup(app) -> dict:
    """The Sphinx extension: a ```vgpl_edu.x.y``` in a chapter (inline code) becomes a link to
    its API entry (a name that is not documented stays plain code); a chapter's headings answer to
    JupyterLab's anchors too; and two repairs of the API pages (``FastPythonNames``, ``NoDanglingProblems``)."""
    from docutils import nodes
    from sphinx import addnodes
    from sphinx.transforms import SphinxTransform
    from sphinx.transforms.post_transforms import SphinxPostTransform

    class LinkLibraryNames(SphinxTransform):
        default_priority = 400  # after the parsers' own transforms, before references resolve

        def apply(self, **kwargs) -> None:
            for node in list(self.document.findall(nodes.literal)):
                if isinstance(node.parent, (nodes.reference, addnodes.pending_xref, nodes.literal_block)):
                    continue
                found = library_target(node.astext().strip())
                if found is None:
                    continue
                role, target = found
                xref = addnodes.pending_xref("", refdomain="py", reftype=role, reftarget=target, refexplicit=True,
                                             refwarn=False, refdoc=self.env.docname)
                node.replace_self(xref)
                xref += node

    class JupyterAnchors(SphinxTransform):
        """A notebook links a heading the way JupyterLab names it, ``02_hiem.ipynb#The-task-(sections-3.3-and-3.4)``
        (the heading's text, spaces as dashes); MyST names it ``#the-task-sections-3-3-and-3-4``. A chapter's
        sections get JupyterLab's id too, so that both links resolve."""
        default_priority = 400

        def apply(self, **kwargs) -> None:
            if not self.env.docname.startswith(f"{CHAPTERS}/"):
                return
            for section in self.document.findall(nodes.section):
                title = section.next_node(nodes.title)
                anchor = "-".join(title.astext().split()) if title is not None else ""
                if anchor and anchor not in section["ids"]:
                    section["ids"].append(anchor)

    class FastPythonNames(SphinxPostTransform):
        """Sphinx's Python domain looks up a type hint it cannot place (``int``, ``np.ndarray``) by
        scanning every object it knows, once per hint: most of the build's time over this package.
        The same lookup (exact names, then any object whose name ends with ``.<hint>``) through an
        index, before Sphinx's resolver (priority 10): a hint found once is handed over by its full
        name, one found nowhere is left as the plain text it would have stayed."""
        default_priority = 5
        FALLBACK = {"class": ("data", "attr"), "attr": ("meth",), "meth": ("_prop",)}  # PythonDomain.resolve_xref

        def run(self, **kwargs) -> None:
            domain = self.env.get_domain("py")
            objects = domain.objects
            if getattr(self.env, "_vgpl_suffixes", (None,))[0] != len(objects):
                index: dict[str, list[str]] = {}
                for name in objects:
                    index.setdefault(name.rpartition(".")[2], []).append(name)
                self.env._vgpl_suffixes = (len(objects), index)
            index = self.env._vgpl_suffixes[1]
            for node in list(self.document.findall(addnodes.pending_xref)):
                if node.get("refdomain") != "py" or not node.hasattr("refspecific"):
                    continue  # Sphinx's fuzzy search is for these only (its `searchmode = 1`)
                name = node["reftarget"].removesuffix("()")
                module, klass, role = node.get("py:module"), node.get("py:class"), node.get("reftype")
                types: set[str] = set()
                for r in (role, *self.FALLBACK.get(role, ())):  # Sphinx's fallbacks, e.g. a class hint: data, attr
                    types |= set(domain.objtypes_for_role(r) or ()) if r else set(domain.object_types)
                exact = [n for n in (f"{module}.{klass}.{name}" if module and klass else None,
                                     f"{module}.{name}" if module else None, name) if n]
                if any(n in objects and objects[n].objtype in types for n in exact):
                    continue  # Sphinx finds it at once
                if name in BUILTINS:  # `int`, `type`: never a package's attribute that happens to share the name
                    node.replace_self(node.children)
                    continue
                fuzzy = [n for n in index.get(name.rpartition(".")[2], ()) if n.endswith(f".{name}")
                         and objects[n].objtype in types]
                if len(fuzzy) == 1:
                    node["reftarget"] = fuzzy[0]
                elif not fuzzy:
                    node.replace_self(node.children)

    class NoDanglingProblems(SphinxPostTransform):
        """A docstring that is not reST leaves "problematic" marks linking to the error messages,
        which Sphinx keeps out of the page: the marks become plain text, so no link dangles."""
        default_priority = 900

        def run(self, **kwargs) -> None:
            for node in list(self.document.findall(nodes.problematic)):
                node.replace_self(nodes.inline(node.rawsource, node.astext()))

    app.add_transform(LinkLibraryNames)
    app.add_transform(JupyterAnchors)
    app.add_post_transform(FastPythonNames)
    app.add_post_transform(NoDanglingProblems)
    return {"parallel_read_safe": True, "parallel_write_safe": True}


# ---------------------------------------------------------------- the checker
class _Page(HTMLParser):
    """One HTML page's ids (anchors), local links and images."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.ids: set[str] = set()
        self.links: list[tuple[str, str]] = []  # (tag.attribute, url)
        self.images: list[str] = []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        for key in ("id", "name") if tag == "a" else ("id",):  # an anchor: any element's id, an <a>'s name
            if attrs.get(key):
                self.ids.add(attrs[key])
        for key in ("href", "src"):
            url = attrs.get(key)
            if url is not None:
                self.links.append((f"{tag}.{key}", url))
                if tag == "img" and key == "src":
                    self.images.append(url)

    handle_startendtag = handle_starttag


def _external(url: str) -> bool:
    parts = urlsplit(url)
    return bool(parts.scheme and parts.scheme != "file") or url.startswith("//")


def site_root(out_dir: str | Path) -> Path:
    """The folder of the site's index: ``out_dir`` or its ``html/``."""
    out_dir = Path(out_dir)
    return out_dir / "html" if (out_dir / "html" / "index.html").is_file() else out_dir


def check_site(out_dir: str | Path) -> list[str]:
    """The problems of a built site, one line each (none: every page and link resolves): the index
    and every chapter page the manifest (``vgpl_site.json``) lists exist, and every local ``href``
    and ``src`` of every HTML page (every image among them) names an existing file and, with
    ``#anchor``, an id in it."""
    return _scan(out_dir)[0]


def _local(url: str) -> bool:
    return bool(url) and not url.startswith(("mailto:", "data:", "javascript:")) and not _external(url)


def _scan(out_dir: str | Path) -> tuple[list[str], dict[str, int]]:
    """check_site's problems, and the pages, local links and images it checked."""
    root = site_root(out_dir).resolve()
    if not (root / "index.html").is_file():
        return [f"{root}: no index.html (is this a built site?)"], {}
    manifest = root / MANIFEST
    expected = ["index.html"]
    if manifest.is_file():
        expected += json.loads(manifest.read_text(encoding="utf-8")).get("pages", [])
    problems = [f"{page}: the page is missing" for page in expected if not (root / page).is_file()]
    pages: dict[Path, _Page] = {}

    def parsed(path: Path) -> _Page:
        if path not in pages:
            pages[path] = page = _Page()
            page.feed(path.read_text(encoding="utf-8", errors="replace"))
        return pages[path]

    counts = {"pages": 0, "links": 0, "images": 0}
    for path in sorted(root.rglob("*.html")):
        page = parsed(path)
        counts["pages"] += 1
        counts["images"] += len(page.images)
        for where, url in page.links:
            if not _local(url):
                continue
            counts["links"] += 1
            parts = urlsplit(url)
            target = path if not parts.path else (path.parent / unquote(parts.path)).resolve()
            shown = f"{path.relative_to(root).as_posix()}: {where}={url!r}"
            if target.is_dir():
                target = target / "index.html"
            if not target.is_file():
                named = target.relative_to(root).as_posix() if target.is_relative_to(root) else target
                problems.append(f"{shown}: {named} does not exist")
            elif parts.fragment and target.suffix == ".html" and unquote(parts.fragment) not in parsed(target).ids:
                problems.append(f"{shown}: no anchor #{unquote(parts.fragment)} in "
                                f"{target.relative_to(root).as_posix()}")
    return problems, counts


# ---------------------------------------------------------------- the command
def _own_folder(folder: Path, mark: str, what: str) -> None:
    """``folder`` created, or checked to be one this command made (it holds ``mark``), so that a
    wrong --out never loses a file: a ValueError if it holds anything else."""
    if folder.is_dir() and any(folder.iterdir()) and not (folder / mark).exists():
        raise ValueError(f"{folder} is not empty and is not {what} built here; give --out a new or empty folder")
    folder.mkdir(parents=True, exist_ok=True)
    if not (folder / mark).exists():
        (folder / mark).write_text("{}\n", encoding="utf-8")


def _fresh(folder: Path) -> Path:
    if folder.exists():
        shutil.rmtree(folder)
    return folder


def build_site(budget: str | None = None, out: str | Path | None = None, executed: str | Path | None = None,
               log: Callable[[str], None] = print) -> SiteResult:
    """Build the course site: the notebooks executed at ``budget`` (or taken from ``executed``),
    staged, built and checked. ``out`` (default: ``paths.OUTPUT_DIR/site/<budget>``) receives
    ``html/`` (the site) and ``build/`` (the executed notebooks, the Sphinx source, its log).
    Bad input is a ValueError before any work; a broken site a SiteError, one line per problem."""
    budget = get_budget(budget)
    try:
        import myst_nb  # noqa: F401 - the check that the extra is installed, before any work
        import sphinx  # noqa: F401
    except ImportError:
        raise ImportError(f"the site needs Sphinx and MyST-NB: {EXTRA_HINT}") from None
    if executed is not None:
        names = check_executed(executed, chapter_names(notebooks_dir()) if paths.IN_CHECKOUT else None)
    else:
        names = chapter_names(notebooks_dir())
        if not names:
            raise ValueError(f"{notebooks_dir()} holds no notebooks")
    out = Path(out) if out is not None else paths.OUTPUT_DIR / "site" / budget
    paths.check_writable(out, "the site's folder", "give --out a folder you can write to")
    html_dir, build_dir = out / "html", out / "build"
    _own_folder(html_dir, MANIFEST, "a site")
    _own_folder(build_dir, BUILD_MARK, "a site's build folder")

    execute_seconds = 0.0
    if executed is None:  # (an --executed folder may be this build folder's executed/: kept)
        executed = _fresh(build_dir / "executed")
        log(f"executing {len(names)} notebooks at {budget} into {executed}")
        execute_seconds = sum(execute_notebooks(names, notebooks_dir(), executed, budget, log=log).values())
    start = time.perf_counter()
    log(f"building the site (Sphinx, MyST-NB) into {html_dir}")
    for stale in html_dir.iterdir():  # the pages of an earlier build (a renamed notebook's among them)
        if stale.is_dir():
            shutil.rmtree(stale)
        elif stale.name != MANIFEST:
            stale.unlink()
    docs = write_source(Path(executed), names, _fresh(build_dir / "source"), budget)
    warnings_file = build_dir / "sphinx-warnings.txt"
    counts = run_sphinx(build_dir / "source", html_dir, _fresh(build_dir / "doctrees"), warnings_file)
    pages = [f"{d}.html" for d in docs] + [f"{API}/index.html", f"{API}/vgpl_edu.html"]
    (html_dir / MANIFEST).write_text(json.dumps({"budget": budget, "pages": pages}, indent=1), encoding="utf-8")
    problems, totals = _scan(html_dir)
    build_seconds = time.perf_counter() - start
    if problems:
        raise SiteError(problems)
    return SiteResult(html_dir / "index.html", html_dir, build_dir, budget, docs, execute_seconds, build_seconds,
                      totals["pages"], totals["links"], totals["images"], counts, warnings_file)
