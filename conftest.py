"""A pytest plugin for the whole checkout: nbval's executed notebooks, kept for the site test.

The suite executes every notebook at its budget with nbval (pyproject.toml: ``testpaths`` holds
``notebooks``). While a test marked ``after_notebooks`` is collected, this plugin keeps each cell's
outputs of that run (``IPyNbCell.test_outputs``) per notebook and cell, starts the notebooks' kernels
with matplotlib's inline backend (``MPLBACKEND=Agg``, which the README's commands and ``.ci/run`` set,
would leave every figure out of the outputs) and moves those tests to the end of the run, so that
``tests/test_site.py`` builds the course site from them instead of executing the notebooks again.

``tests/conftest.py`` (the budget, the shared fixtures) is the tests' own; this one is at the root
because it serves ``notebooks/`` too.
"""
from __future__ import annotations

import copy
import os
from pathlib import Path

import pytest

# notebook path -> {"nb": the notebook as nbval read it, "cells": {cell number: (outcome, outputs)}}
OUTPUTS = pytest.StashKey[dict]()
READER = pytest.StashKey[bool]()  # a test that reads the outputs is collected: keep them, with figures
INLINE_BACKEND = "module://matplotlib_inline.backend_inline"  # vgpl_edu.site.INLINE_BACKEND


def _nbval_cell_class():
    try:
        from nbval.plugin import IPyNbCell
    except ImportError:  # nbval is the test extra's; without it nothing is captured
        return None
    return IPyNbCell


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "after_notebooks: runs after every notebook (it reads their nbval outputs; "
                                       "the root conftest.py moves it to the end)")
    config.stash[OUTPUTS] = {}
    config.stash[READER] = False


@pytest.hookimpl(trylast=True)  # after -m / -k have deselected: `items` is what runs
def pytest_collection_modifyitems(session: pytest.Session, config: pytest.Config, items: list[pytest.Item]) -> None:
    last = [item for item in items if item.get_closest_marker("after_notebooks")]
    if last:
        items[:] = [item for item in items if not item.get_closest_marker("after_notebooks")] + last
        config.stash[READER] = True


@pytest.hookimpl(wrapper=True)
def pytest_runtest_setup(item: pytest.Item):
    """A notebook's kernel starts in its first cell's setup: with the inline backend, while a test
    that reads the figures is collected (only the kernel's environment changes)."""
    cell_class = _nbval_cell_class()
    if cell_class is None or not isinstance(item, cell_class) or not item.config.stash[READER] \
            or item.parent.kernel is not None:
        return (yield)
    before = os.environ.get("MPLBACKEND")
    os.environ["MPLBACKEND"] = INLINE_BACKEND
    try:
        return (yield)
    finally:
        if before is None:
            os.environ.pop("MPLBACKEND", None)
        else:
            os.environ["MPLBACKEND"] = before


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):
    report = yield
    cell_class = _nbval_cell_class()
    if call.when == "call" and cell_class is not None and isinstance(item, cell_class) and item.config.stash[READER]:
        notebook = item.config.stash[OUTPUTS].setdefault(str(item.parent.path), {"nb": item.parent.nb, "cells": {}})
        notebook["cells"][item.cell_num] = (report.outcome, copy.deepcopy(item.test_outputs or []))
    return report


def executed_notebooks(config: pytest.Config) -> dict[str, object]:
    """The notebooks whose code cells all passed under nbval in this run, as executed notebooks
    (nbformat nodes with the run's outputs and execution counts), by file name."""
    import nbformat

    out = {}
    for path, record in config.stash[OUTPUTS].items():
        nb = copy.deepcopy(record["nb"])
        code = [c for c in nb.cells if c.cell_type == "code"]
        if len(record["cells"]) != len(code) or any(o != "passed" for o, _ in record["cells"].values()):
            continue
        for num, cell in enumerate(code):
            cell.execution_count = num + 1
            cell.outputs = [_as_output(o, num + 1) for o in record["cells"][num][1]]
        nb.metadata.setdefault("language_info", {"name": "python"})
        nbformat.validate(nb)
        out[Path(path).name] = nb
    return out


def _as_output(out, count: int):
    """One of nbval's outputs (the iopub message's type and content) as a notebook output."""
    import nbformat

    kind = out["output_type"]
    if kind == "stream":
        return nbformat.v4.new_output("stream", name=out["name"], text=out["text"])
    if kind in ("display_data", "execute_result"):
        extra = {"execution_count": out.get("execution_count", count)} if kind == "execute_result" else {}
        return nbformat.v4.new_output(kind, data=out["data"], metadata=out.get("metadata", {}), **extra)
    return nbformat.v4.new_output("error", ename=out.get("ename", ""), evalue=out.get("evalue", ""),
                                  traceback=out.get("traceback", []))


@pytest.fixture
def nbval_executed(request: pytest.FixtureRequest) -> dict[str, object]:
    """The notebooks nbval executed whole in this run (see ``executed_notebooks``), by file name."""
    return executed_notebooks(request.config)
