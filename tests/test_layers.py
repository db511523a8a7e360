"""The package's layers: every module imports alone, and none imports a higher layer or a cycle.

Data flows one way (docs/ARCHITECTURE.md, Layers): world -> envs -> agents -> evaluation -> experiments. The rule
is checked statically on the source (every import statement, those inside functions too) and
dynamically by importing each module by itself in a fresh interpreter.
"""
from __future__ import annotations

import ast
import functools
import os
import subprocess
import sys
import textwrap
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

PACKAGE = "vgpl_edu"
PACKAGE_DIR = Path(__file__).resolve().parents[1] / PACKAGE

# Lowest first: a module may import its own layer and lower ones (siblings of a layer may import
# each other, but no module may sit on an import cycle).
LAYERS: dict[str, int] = {
    "": 0, "registration": 0, "budget": 0, "paths": 0, "utils": 0,  # "": vgpl_edu/__init__.py
    "world": 1,
    "rewards": 2, "graphs": 2, "language": 2,
    "envs": 3,
    "vision": 4, "demos": 4, "playback": 4,
    "agents": 5,
    "evaluation": 6,
    "experiments": 7, "exercises": 7, "plotting": 7, "tour": 7, "bench": 7, "interactive": 7, "models_wheel": 7, "site": 7,
    "__main__": 7,
}

# Imports that break the rule today, module -> modules it imports from a higher layer, while
# their owners rewrite those files (it held "vgpl_edu.agents.search_tables":
# ("vgpl_edu.evaluation",) until that module was deleted). test_known_violations_are_current
# fails on an entry that no longer holds, so the list only shrinks.
KNOWN_VIOLATIONS: dict[str, tuple[str, ...]] = {}
# Import cycles today (each as its sorted modules); the same rule: empty it as they go.
KNOWN_CYCLES: tuple[tuple[str, ...], ...] = ()


# ---------------------------------------------------------------- the import graph
def all_modules() -> dict[str, Path]:
    """Dotted name -> file of every module of the package (a package by its __init__.py)."""
    out = {}
    for path in sorted(PACKAGE_DIR.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE_DIR.parent).with_suffix("").parts)
        if "__pycache__" in parts:
            continue
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def layer_of(module: str) -> int:
    parts = module.split(".")
    top = parts[1] if len(parts) > 1 else ""
    if top not in LAYERS:
        raise AssertionError(f"{module}: its top-level name {top!r} has no layer; add it to LAYERS")
    return LAYERS[top]


def _type_checking_only(tree: ast.AST) -> set[int]:
    """Ids of the nodes under ``if TYPE_CHECKING:``: imports for type hints only, which never run."""
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and (getattr(node.test, "id", None) == "TYPE_CHECKING"
                                         or getattr(node.test, "attr", None) == "TYPE_CHECKING"):
            skip |= {id(n) for stmt in node.body for n in ast.walk(stmt)}
    return skip


def imports_of(module: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The package's modules that ``module`` imports, anywhere in its source (those under
    ``if TYPE_CHECKING:`` aside: they name types for annotations and never run)."""
    is_package = path.name == "__init__.py"
    package = module if is_package else module.rpartition(".")[0]
    found = set()
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    hints_only = _type_checking_only(tree)
    for node in ast.walk(tree):
        if id(node) in hints_only:
            continue
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            # `from .x import y` imports the submodule x.y if there is one, else x
            targets = [f"{target}.{a.name}" if f"{target}.{a.name}" in modules else target for a in node.names]
        else:
            continue
        for target in targets:
            if target != PACKAGE and not target.startswith(PACKAGE + "."):
                continue
            while target not in modules and "." in target:  # `import vgpl_edu.x.attr`? take x
                target = target.rpartition(".")[0]
            if target != module:
                found.add(target)
    return found


@functools.cache
def import_graph() -> dict[str, set[str]]:
    modules = all_modules()
    return {m: imports_of(m, p, modules) for m, p in modules.items()}


def with_parent_packages(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """Each edge m -> a.b.c also as m -> a.b (Python runs a.b's __init__ first), except to m's own
    packages (a submodule never imports the package that is importing it)."""
    out = {}
    for m, targets in graph.items():
        own = {m.rsplit(".", i)[0] for i in range(1, m.count(".") + 1)}
        edges = set(targets)
        for t in targets:
            parts = t.split(".")
            edges |= {".".join(parts[:i]) for i in range(1, len(parts))} - own
        out[m] = edges - {m}
    return out


def cycles(graph: dict[str, set[str]]) -> list[tuple[str, ...]]:
    """Strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(tuple(sorted(component)))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


def violations(graph: dict[str, set[str]]) -> dict[str, tuple[str, ...]]:
    out = {}
    for m, targets in sorted(graph.items()):
        up = tuple(sorted(t for t in targets if layer_of(t) > layer_of(m)))
        if up:
            out[m] = up
    return out


# ---------------------------------------------------------------- the static rule
def test_graph_reader_on_a_known_module():
    graph = import_graph()
    assert "vgpl_edu.world.camera" in graph["vgpl_edu.vision.dataset"]  # from ..world.camera import
    assert "vgpl_edu.utils.checkpoint_files" in graph["vgpl_edu.vision.detector"]
    assert "vgpl_edu.vision.dataset" in graph["vgpl_edu.vision"]  # from .dataset import, in __init__
    assert "vgpl_edu.registration" in graph["vgpl_edu"]
    assert graph["vgpl_edu.registration"] == set()  # entry-point strings are not imports
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [("a", "b", "c")]


def test_graph_reader_on_every_import_form(tmp_path):
    src = tmp_path / "mod.py"
    src.write_text(textwrap.dedent("""
        import os
        import vgpl_edu.world.camera
        from vgpl_edu import budget
        from . import sibling
        from .. import rewards
        from ..utils.io import atomic_write_json

        def later():
            from ..evaluation import evaluate  # inside a function: still an import
            import vgpl_edu.graphs.grg as grg
    """))
    known = ["vgpl_edu", "vgpl_edu.world", "vgpl_edu.world.camera", "vgpl_edu.budget", "vgpl_edu.agents",
             "vgpl_edu.agents.sibling", "vgpl_edu.rewards", "vgpl_edu.utils", "vgpl_edu.utils.io",
             "vgpl_edu.evaluation", "vgpl_edu.graphs", "vgpl_edu.graphs.grg"]
    found = imports_of("vgpl_edu.agents.mod", src, dict.fromkeys(known, src))
    assert found == {"vgpl_edu.world.camera", "vgpl_edu.budget", "vgpl_edu.agents.sibling", "vgpl_edu.rewards",
                     "vgpl_edu.utils.io", "vgpl_edu.evaluation", "vgpl_edu.graphs.grg"}
    assert violations({"vgpl_edu.agents.mod": found}) == {"vgpl_edu.agents.mod": ("vgpl_edu.evaluation",)}


def test_every_module_has_a_layer():
    for m in import_graph():
        layer_of(m)


def test_no_module_imports_a_higher_layer():
    new = {}
    for m, up in violations(import_graph()).items():
        extra = tuple(t for t in up if t not in KNOWN_VIOLATIONS.get(m, ()))
        if extra:
            new[m] = extra
    assert not new, "imports of a higher layer (module -> imported): " + "; ".join(
        f"{m} (layer {layer_of(m)}) -> " + ", ".join(f"{t} (layer {layer_of(t)})" for t in up)
        for m, up in new.items())


def test_no_import_cycles():
    new = [c for c in cycles(with_parent_packages(import_graph())) if c not in KNOWN_CYCLES]
    assert not new, f"import cycles: {new}"


def test_known_violations_are_current():
    graph = import_graph()
    now = violations(graph)
    stale = [(m, t) for m, ts in KNOWN_VIOLATIONS.items() for t in ts if t not in now.get(m, ())]
    stale_cycles = [c for c in KNOWN_CYCLES if c not in cycles(with_parent_packages(graph))]
    assert not stale and not stale_cycles, (
        f"fixed, so remove from KNOWN_VIOLATIONS: {stale}; from KNOWN_CYCLES: {stale_cycles}")


# ---------------------------------------------------------------- the agents: methods import the shared modules
# The agents' shared modules (docs/ARCHITECTURE.md, Layers): every other module of `agents` is a method's.
SHARED_AGENTS = ("vgpl_edu.agents", "vgpl_edu.agents.baselines", "vgpl_edu.agents.common", "vgpl_edu.agents.nets",
                 "vgpl_edu.agents.options", "vgpl_edu.agents.search")
# A method split over modules by concern: part -> the method's main module, which the part may import.
METHOD_PARTS = {"vgpl_edu.agents.hiem_proxy": "vgpl_edu.agents.hiem"}
# Methods built on another method's trained policy, a composition and not a shared piece: chapter 5.4.2's
# HRL and HRL-GRG in the houses take chapter 4's approach policy (GAPLE: its config, inputs and network)
# as their low level.
COMPOSITIONS = {"vgpl_edu.agents.grg_search": ("vgpl_edu.agents.gaple",)}


def method_imports(graph: dict[str, set[str]]) -> dict[str, tuple[str, ...]]:
    """Method module -> the other method modules it imports (its own parts' main module aside)."""
    out = {}
    for m, targets in sorted(graph.items()):
        if not m.startswith("vgpl_edu.agents.") or m in SHARED_AGENTS:
            continue
        other = tuple(sorted(t for t in targets if t.startswith("vgpl_edu.agents.") and t not in SHARED_AGENTS
                             and t != METHOD_PARTS.get(m)))
        if other:
            out[m] = other
    return out


def test_a_method_module_imports_no_other_method_module():
    graph = import_graph()
    found = method_imports(graph)
    new = {m: tuple(t for t in ts if t not in COMPOSITIONS.get(m, ())) for m, ts in found.items()}
    new = {m: ts for m, ts in new.items() if ts}
    assert not new, ("a method module imports another (move the shared piece to agents.common, .nets or "
                     f".search): {new}")
    stale = [(m, t) for m, ts in COMPOSITIONS.items() for t in ts if t not in found.get(m, ())]
    assert not stale, f"no longer imported, so remove from COMPOSITIONS: {stale}"
    methods_of_shared = {m: sorted(t for t in graph[m] if t.startswith("vgpl_edu.agents.") and t not in SHARED_AGENTS)
                         for m in SHARED_AGENTS}
    assert not any(methods_of_shared.values()), f"a shared module imports a method's: {methods_of_shared}"


def test_the_method_import_rule_on_a_known_graph():
    graph = {"vgpl_edu.agents.a": {"vgpl_edu.agents.common", "vgpl_edu.agents.b"}, "vgpl_edu.agents.b": set(),
             "vgpl_edu.agents.hiem_proxy": {"vgpl_edu.agents.hiem", "vgpl_edu.agents.nets"}}
    assert method_imports(graph) == {"vgpl_edu.agents.a": ("vgpl_edu.agents.b",)}


# ---------------------------------------------------------------- each module imports alone
# One interpreter loads the third-party libraries once (torch takes seconds), then forks a
# child per module that imports that one module of the package, with nothing of the package
# loaded before it. The package's own import order is what this tests; preloading third-party
# libraries changes nothing there (a module that forgets an import still fails).
_FORK_IMPORTER = textwrap.dedent("""
    import importlib, os, sys, traceback
    package, workers, modules = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
    for lib in sorted(set(filter(None, os.environ.get("THIRD_PARTY", "").split(",")))):
        try:
            importlib.import_module(lib)
        except Exception:
            pass  # an optional library: the child's import will say if it is needed
    assert not any(m == package or m.startswith(package + ".") for m in sys.modules), "package preloaded"
    running, failed = {}, []
    while modules or running:
        while modules and len(running) < workers:
            module = modules.pop(0)
            read, write = os.pipe()
            pid = os.fork()
            if pid == 0:  # the child: import one module, report a traceback through the pipe
                os.close(read)
                try:
                    importlib.import_module(module)
                    os._exit(0)
                except BaseException:
                    os.write(write, traceback.format_exc()[-8000:].encode())
                    os._exit(1)
            os.close(write)
            running[pid] = (module, read)
        pid, status = os.wait()
        module, read = running.pop(pid)
        with os.fdopen(read, "rb") as f:
            err = f.read().decode()
        if status:
            failed.append(module)
            print(f"=== import {module} alone failed ===\\n{err}")
    print("failed:", sorted(failed))
    sys.exit(1 if failed else 0)
""")


def third_party_imports() -> set[str]:
    """Top-level names of the libraries the package imports (anywhere in its source)."""
    names = set()
    for path in all_modules().values():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return names - {PACKAGE, "__future__"} - set(sys.stdlib_module_names)


def _run(args: list[str], env_extra: dict[str, str] | None = None, cwd: Path = PACKAGE_DIR.parent,
         timeout: float = 300) -> subprocess.CompletedProcess:
    env = os.environ | {"MPLBACKEND": "Agg"} | (env_extra or {})
    return subprocess.run(args, capture_output=True, text=True, timeout=timeout, env=env, cwd=cwd)


def import_each_alone(package: str, modules: list[str], cwd: Path = PACKAGE_DIR.parent,
                      third_party: set[str] = frozenset(), workers: int = 2) -> subprocess.CompletedProcess:
    return _run([sys.executable, "-c", _FORK_IMPORTER, package, str(workers), *modules],
                {"THIRD_PARTY": ",".join(sorted(third_party))}, cwd)


needs_fork = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")


@needs_fork
def test_each_module_imports_alone():
    """Every module, each in a child forked from one interpreter (about 10-20 s on 2 cores)."""
    out = import_each_alone(PACKAGE, sorted(all_modules()), third_party=third_party_imports())
    assert out.returncode == 0, out.stdout[-6000:] + out.stderr[-3000:]


@needs_fork
def test_the_importer_catches_an_order_dependent_module(tmp_path):
    pkg = tmp_path / "fakepkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from .b import B\nA = 1\n")  # a cycle: fails whichever comes first
    (pkg / "b.py").write_text("from .a import A\nB = 2\n")
    (pkg / "c.py").write_text("C = 3\n")
    out = import_each_alone("fakepkg", ["fakepkg.a", "fakepkg.b", "fakepkg.c"], cwd=tmp_path)
    assert out.returncode == 1
    assert "failed: ['fakepkg.a', 'fakepkg.b']" in out.stdout and "partially initialized" in out.stdout


@pytest.mark.paper
def test_each_module_imports_alone_in_a_bare_interpreter():
    """The same, strictly: `python -c "import M"` per module, two at a time.

    About 3 min on 2 busy cores (the forked version above: 12-20 s), hence paper-marked.
    """
    def one(module: str) -> str | None:
        out = _run([sys.executable, "-c", f"import {module}"])
        return None if out.returncode == 0 else f"=== import {module} failed ===\n{out.stderr[-3000:]}"

    with ThreadPoolExecutor(2) as pool:
        failures = [f for f in pool.map(one, sorted(all_modules())) if f]
    assert not failures, "\n".join(failures)


def test_imports_for_type_hints_only_are_not_edges(tmp_path):
    path = tmp_path / "m.py"
    path.write_text("from typing import TYPE_CHECKING\nfrom .world import catalog\nif TYPE_CHECKING:\n"
                    "    from .envs import vln\n")
    modules = {"vgpl_edu.m": path, "vgpl_edu.world": path, "vgpl_edu.world.catalog": path,
               "vgpl_edu.envs": path, "vgpl_edu.envs.vln": path}
    assert imports_of("vgpl_edu.m", path, modules) == {"vgpl_edu.world.catalog"}
