"""Validity by behaviour: a trained model stays valid while its code computes the same thing.

Every trainer belongs to a *family* (`Family`): an id such as ``"goalgrid/hrl-grg"`` and a
*probe*, a tiny deterministic training of that trainer (one thread, fixed seed, a few hundred
steps of its smallest config) run through the same functions that train the real models, the
envs and the world included. The probe's result, its networks and training record, is reduced to
a *fingerprint*: a short vector (per network: the weights' norm and three fixed random
projections; per record: the count, sum, sum of squares and a projection of its numbers).

A model's manifest keeps the fingerprint of the code that trained it, with the vgpl_edu modules
the probe ran (found by running it: `executed_modules`, not a hand-kept list) and a hash of their
source as parsed (`source_hash`: comments, docstrings and blank lines do not count). A lookup:

1. the same source hash as the manifest's: valid at once;
2. else the family's current fingerprint (`current_record`: the committed record of
   ``data/models/probes.json`` or the local cache ``data/checkpoints/probes/`` if their source
   hash is current, else the probe runs, once per source state) is compared with the manifest's
   within `RTOL` / `ATOL` (`same_fingerprint`): the same keeps the model, another makes it stale.

So a comment, a docstring, a rename or a move retrains nothing, while an edit to what a
trainer computes (an equation function, a constant of its update) changes its family's
fingerprint and retrains that family's models. Fingerprints are compared within a tolerance,
not bit for bit, because floating point differs between CPUs (`docs/ARCHITECTURE.md`, "Validity";
`python -m vgpl_edu validity --tolerance` measures it).
"""
from __future__ import annotations

import ast
import datetime
import functools
import hashlib
import importlib.util
import json
import os
import platform
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import paths
from .io import atomic_write_json, source_state

PACKAGE_DIR = paths.PACKAGE_DIR  # vgpl_edu/
TRACKED = [PACKAGE_DIR]  # the packages whose modules a probe records (a test adds a package of its own)
COMMITTED_PROBES = paths.MODELS_DIR / "probes.json"  # the fingerprints verified at a commit of main
LOCAL_PROBES = paths.CACHE_DIR / "probes"  # probe runs of this checkout's other source states
PROBE_SEED = 0
PROJECTIONS = 3  # random projections per network and record
RTOL = 1e-3
"""relative tolerance of a fingerprint's values. Measured (`experiments.families.measure_tolerance`,
data/models/probe_tolerance.json): ATen's generic CPU kernels and float64 accumulation move every one
of the 46 probes by at most 1.9e-4, an edit of an update moves them by 1e-2 to 2 (docs/ARCHITECTURE.md,
Validity, "Tolerance")"""
ATOL = 1e-6  # absolute tolerance (values that are 0 on both sides)


# ---------------------------------------------------------------- source, as parsed
def _strip_docstrings(tree: ast.AST) -> ast.AST:
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                node.body = body[1:] or [ast.Pass()]
    return tree


@functools.lru_cache(maxsize=512)
def _file_hash(path: str, mtime_ns: int, size: int) -> str:
    text = Path(path).read_text(encoding="utf-8")
    try:
        tree = _strip_docstrings(ast.parse(text))
        form = ast.dump(tree, annotate_fields=False, include_attributes=False)
    except SyntaxError:  # hash the text: a file that does not parse cannot match a recorded hash anyway
        form = text
    return hashlib.sha256(form.encode()).hexdigest()[:16]


def module_file(name: str) -> Path | None:
    """The source file of a vgpl_edu module, or None where there is none (moved or deleted)."""
    try:
        spec = importlib.util.find_spec(name)
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.origin or not Path(spec.origin).is_file():
        return None
    return Path(spec.origin)


def module_hash(name: str) -> str | None:
    """The hash of a module's source as parsed, docstrings left out (None: no such module)."""
    path = module_file(name)
    if path is None:
        return None
    st = path.stat()
    return _file_hash(str(path), st.st_mtime_ns, st.st_size)


def module_hashes(modules: Sequence[str]) -> dict[str, str | None]:
    """Module name -> the hash of its parsed source (None: the module is gone), in name order."""
    return {name: module_hash(name) for name in sorted(modules)}


def source_hash(modules: Mapping[str, str | None] | Sequence[str]) -> str | None:
    """One hash over the parsed source of `modules` (names, or names -> their hashes as recorded);
    None if one of them is gone."""
    hashes = modules if isinstance(modules, Mapping) else module_hashes(modules)
    if any(v is None for v in hashes.values()):
        return None
    h = hashlib.sha256()
    for name in sorted(hashes):
        h.update(f"{name}\0{hashes[name]}\0".encode())
    return h.hexdigest()[:16]


def changed_modules(recorded: Mapping[str, str]) -> list[str]:
    """The modules of a probe record whose parsed source differs now (or that are gone)."""
    return [m for m, h in sorted(recorded.items()) if module_hash(m) != h]


@functools.lru_cache(maxsize=None)
def _module_name(filename: str) -> str | None:
    path = Path(filename).resolve()
    for root in TRACKED:
        try:
            rel = path.relative_to(root.parent)
        except ValueError:
            continue
        if rel.parts[0] == root.name and rel.suffix == ".py":
            break
    else:
        return None
    parts = list(rel.with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(name: str) -> set[str]:
    """The modules of the tracked packages that module `name` imports anywhere in its source."""
    path = module_file(name)
    if path is None:
        return set()
    try:
        tree = ast.parse(path.read_text(encoding="utf-8"))
    except SyntaxError:
        return set()
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    roots = {root.name for root in TRACKED}
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1] + ([node.module] if node.module else []))
            targets = [base] + [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        for target in targets:
            if target.split(".")[0] in roots and module_file(target) is not None:
                out.add(target)
    return out


def import_closure(modules: Sequence[str]) -> list[str]:
    """`modules` and every tracked module they import, directly or not."""
    seen, todo = set(), list(modules)
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        todo.extend(_imports(name) - seen)
    return sorted(seen)


def executed_modules(fn: Callable[[], Any]) -> tuple[Any, list[str]]:
    """``fn()`` and the vgpl_edu modules whose code it ran (every Python call, seen by a global
    ``sys.settrace`` function that traces no lines: the cheapest hook on Python 3.11).

    An experiment module the probe runs counts too (it builds the trainer's inputs): an edit to
    it reruns the probe, which costs seconds, not a retraining. Only this module is left out."""
    codes: set = set()

    def trace(frame, event, arg):
        codes.add(frame.f_code)  # called on "call" events only; None: no line tracing in the frame

    old = sys.gettrace()
    sys.settrace(trace)
    try:
        result = fn()
    finally:
        sys.settrace(old)
    names = {_module_name(c.co_filename) for c in codes}
    return result, sorted(n for n in names if n and n != __name__)


def probed_modules(executed: Sequence[str]) -> list[str]:
    """What a probe's record covers: the modules it ran and every module they import. The
    imports count because a call the process answered from a cache (an ``lru_cache`` of a
    house's tables) runs no code of the module that computed it the first time; with them, a
    probe records the same modules in a fresh process and in a warm one."""
    return [m for m in import_closure(executed) if m != __name__]


# ---------------------------------------------------------------- fingerprints
def _projections(n: int, k: int) -> np.ndarray:
    return np.random.default_rng([PROBE_SEED, n, k]).standard_normal((PROJECTIONS, n))


def _numbers(obj: Any, out: list[float]) -> None:
    """The numbers of a training record, depth first, dict keys in sorted order (strings skipped)."""
    import torch

    if isinstance(obj, bool):
        out.append(float(obj))
    elif isinstance(obj, (int, float, np.integer, np.floating)):
        out.append(float(obj))
    elif isinstance(obj, np.ndarray):
        out.extend(np.asarray(obj, dtype=np.float64).ravel().tolist())
    elif isinstance(obj, torch.Tensor):
        out.extend(obj.detach().double().ravel().tolist())
    elif isinstance(obj, Mapping):
        for key in sorted(obj, key=str):
            _numbers(obj[key], out)
    elif isinstance(obj, (list, tuple)):
        for v in obj:
            _numbers(v, out)


def _vector_stats(v: np.ndarray, k: int) -> list[float]:
    if v.size == 0:
        return [0.0] * (2 + PROJECTIONS)
    v = np.nan_to_num(v, nan=0.0, posinf=1e30, neginf=-1e30)
    return [float(v.size), float(np.sqrt(np.dot(v, v))), *(_projections(v.size, k) @ v).tolist()]


def fingerprint(nets: Mapping[str, Any], record: Mapping | None = None) -> list[float]:
    """The fingerprint of a probe's result: per network (in name order) its size, weights' norm
    and `PROJECTIONS` fixed random projections of all its floating-point tensors; then the same
    of the training record's numbers (`_numbers`)."""
    import torch
    from torch import nn

    values: list[float] = []
    for k, name in enumerate(sorted(nets)):
        net = nets[name]
        state = net.state_dict() if isinstance(net, nn.Module) else net
        parts = [t.detach().double().ravel() for _, t in sorted(state.items())
                 if isinstance(t, torch.Tensor) and (t.is_floating_point() or t.dtype in (torch.int64, torch.int32))]
        flat = torch.cat(parts).numpy() if parts else np.zeros(0)
        values += _vector_stats(flat, k)
    numbers: list[float] = []
    _numbers(record or {}, numbers)
    values += _vector_stats(np.asarray(numbers, dtype=np.float64), len(nets))
    return [float(f"{v:.10g}") for v in values]


def fingerprint_distance(a: Sequence[float], b: Sequence[float]) -> float:
    """The largest relative difference of two fingerprints' values (inf if their lengths differ)."""
    if len(a) != len(b):
        return float("inf")
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    scale = np.maximum(np.abs(a), np.abs(b))
    diff = np.abs(a - b)
    rel = np.where(diff <= ATOL, 0.0, diff / np.maximum(scale, ATOL))
    return float(rel.max()) if rel.size else 0.0


def same_fingerprint(a: Sequence[float], b: Sequence[float], rtol: float = RTOL) -> bool:
    """Whether two fingerprints agree within `rtol` (relative) in every value."""
    return fingerprint_distance(a, b) <= rtol


# ---------------------------------------------------------------- families and their records
@dataclass(frozen=True)
class Family:
    """A trainer family: its id and its probe.

    ``run() -> (nets, record)`` trains the family's smallest config for a few hundred steps
    through the same functions as its real trainings; it must be a module-level function or a
    ``functools.partial`` of one, so that a Family pickles into worker processes."""

    id: str
    """"chapter/variant", e.g. "goalgrid/hrl-grg"; one per flag or input variant that changes the computation"""
    run: Callable[[], tuple[Mapping, Mapping]] = field(compare=False, repr=False)
    """the probe"""
    upstream: tuple[Family, ...] = field(default=(), compare=False, repr=False)
    """the families of the trained models this family's models see the outputs of where its probe does not
    train them inside: it sees a fixed stand-in for their outputs instead (a network's predicted masks,
    whose argmax would carry a last-bit difference of another CPU into a discrete choice). A model is then
    valid while its own fingerprint *and* each upstream family's still agree with its manifest's."""

    def __post_init__(self) -> None:
        if not isinstance(self.id, str) or "/" not in self.id:
            raise ValueError(f"a family id is 'chapter/variant'; got {self.id!r}")
        if not all(isinstance(u, Family) for u in self.upstream):
            raise ValueError(f"family {self.id!r}: upstream must be a tuple of Family; got {self.upstream!r}")


@dataclass(frozen=True)
class ChapterFamilies:
    """A chapter's trainer families: one per key (a method, a flag or input variant), each probed
    by ``probe(key)``. ``FAMILIES("HIEM")`` is the family "hiem/HIEM"; ``FAMILIES.all()`` every one,
    in the order of `keys` (what an experiment module's ``family`` / ``families`` return)."""

    chapter: str
    """the ids' prefix ("hiem", "grg", ...), `experiments.families.CHAPTERS`' key"""
    keys: tuple[str, ...]
    """the models that train, one family each"""
    probe: Callable[[str], tuple[Mapping, Mapping]] = field(compare=False, repr=False)
    """``probe(key) -> (nets, record)``: a module-level function, so that the families pickle"""
    upstream: Callable[[str], tuple[Family, ...]] | None = field(default=None, compare=False, repr=False)
    """``upstream(key)``: the family's `Family.upstream` (None: none has any)"""

    def __call__(self, key: str) -> Family:
        if key not in self.keys:
            raise ValueError(f"unknown {self.chapter} model {key!r}; known: {', '.join(self.keys)}")
        return Family(f"{self.chapter}/{key}", functools.partial(self.probe, key),
                      self.upstream(key) if self.upstream else ())

    def all(self) -> list[Family]:
        return [self(k) for k in self.keys]


def cpu_name() -> str:
    """The CPU's model name (provenance: bit-identical retraining holds on one kind of CPU)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def run_probe(family: Family, threads: int = 1) -> dict:
    """Run a family's probe (one torch thread, seeded; `threads` only to measure the tolerance)
    and return its record:
    ``{"family", "values", "modules", "source_hash", "seconds", "torch", "cpu", "commit", "date"}``."""
    import torch

    from .seeding import seed_everything
    from .threads import TorchThreads

    start = time.perf_counter()
    seed_everything(PROBE_SEED)
    quiet = os.environ.get("VGPL_QUIET")
    os.environ["VGPL_QUIET"] = "1"  # no progress bars inside a probe
    cap, TorchThreads.cap = TorchThreads.cap, threads  # every block of the trainer on the probe's threads
    try:
        with TorchThreads(threads):
            (nets, record), modules = executed_modules(family.run)
    finally:
        TorchThreads.cap = cap
        if quiet is None:
            os.environ.pop("VGPL_QUIET", None)
        else:
            os.environ["VGPL_QUIET"] = quiet
    values = fingerprint(nets, record)
    commit, dirty = source_state()
    hashes = module_hashes(probed_modules(modules))
    return {"family": family.id, "values": values, "modules": hashes, "source_hash": source_hash(hashes),
            "seconds": round(time.perf_counter() - start, 2), "torch": torch.__version__, "cpu": cpu_name(),
            "commit": commit, "dirty": bool(dirty),
            "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")}


def is_current(record: Mapping | None) -> bool:
    """Whether a probe record's modules still have the source it was taken with."""
    return bool(record) and isinstance(record.get("modules"), Mapping) and not changed_modules(record["modules"])


def _local_path(family_id: str) -> Path:
    return LOCAL_PROBES / (family_id.replace("/", "__").replace(" ", "_") + ".json")


def committed_records() -> dict[str, dict]:
    """``data/models/probes.json``: family id -> the probe record verified at a commit of main
    (read once per version of the file: a check of every shipped model asks for it 499 times)."""
    try:
        st = COMMITTED_PROBES.stat()
    except FileNotFoundError:
        return {}
    return _read_records(str(COMMITTED_PROBES), st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=4)
def _read_records(path: str, mtime_ns: int, size: int) -> dict[str, dict]:
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except json.JSONDecodeError as err:
        raise ValueError(f"{path} is not valid JSON ({err}); restore it with git") from None


def _local_records(family_id: str) -> list[dict]:
    path = _local_path(family_id)
    try:
        records = json.loads(path.read_text(encoding="utf-8"))
        return records if isinstance(records, list) else []
    except (FileNotFoundError, json.JSONDecodeError):
        return []


_CURRENT: dict[str, dict] = {}  # family id -> its current record, in this process


def current_record(family: Family) -> dict:
    """The family's fingerprint for this checkout's source: a committed or local record whose
    source hash is current, else the probe is run now (and kept in the local cache)."""
    known = _CURRENT.get(family.id)
    if known is not None and is_current(known):
        return known
    for record in [committed_records().get(family.id), *_local_records(family.id)]:
        if is_current(record):
            _CURRENT[family.id] = record
            return record
    record = run_probe(family)
    keep = [r for r in _local_records(family.id) if is_current(r)][-4:]  # the rest are of old source states
    try:
        atomic_write_json(_local_path(family.id), [*keep, record])
    except OSError:  # a read-only checkout: the probe reruns in the next process
        pass
    _CURRENT[family.id] = record
    return record


def stamp(record: Mapping) -> dict:
    """What a manifest keeps of a probe record (its ``"probe"`` field): the family, the
    fingerprint, the source hash and the commit it was taken at. The modules and their hashes
    stay in the record (`committed_records`, the local cache), so a refactor that keeps every
    fingerprint refreshes one file, ``data/models/probes.json``, not every manifest."""
    return {k: record[k] for k in ("family", "values", "source_hash", "commit") if k in record}


def family_stamp(family: Family) -> dict:
    """What a model of `family` trained now keeps in its manifest (its ``"probe"`` field): the
    `stamp` of the family's current record and, where the family has upstream families, their
    current fingerprints (``"upstream": {family id: values}``)."""
    out = stamp(current_record(family))
    if family.upstream:
        out["upstream"] = {u.id: current_record(u)["values"] for u in family.upstream}
    return out


def check(meta_probe: Mapping | None, family: Family) -> tuple[bool, str]:
    """Whether a model whose manifest holds ``meta_probe`` is valid for `family`'s code now, and
    why not (a short reason) where it is not: its fingerprint against the family's current one
    (`current_record`: no probe runs while the committed or a local record is current), and so
    each upstream family's (`Family.upstream`)."""
    if not meta_probe:
        return False, "its manifest holds no fingerprint (trained before validity by behaviour)"
    if meta_probe.get("family") != family.id:
        return False, f"it was trained by family {meta_probe.get('family')!r}, not {family.id!r}"
    ok, why = _check_own(meta_probe, family)
    if not ok:
        return ok, why
    recorded = meta_probe.get("upstream")
    for up in family.upstream:
        if not isinstance(recorded, Mapping) or up.id not in recorded:
            return False, f"its manifest holds no fingerprint of the {up.id!r} model it stands on"
        ok, why = _check_own({"family": up.id, "values": recorded[up.id]}, up)
        if not ok:
            return False, f"the {up.id!r} model it stands on: {why}"
    return True, ""


def _check_own(meta_probe: Mapping, family: Family) -> tuple[bool, str]:
    if isinstance(meta_probe.get("modules"), Mapping) and is_current(meta_probe):
        return True, ""
    known = [r for r in [committed_records().get(family.id), *_local_records(family.id)]
             if r and isinstance(r.get("modules"), Mapping) and same_fingerprint(r["values"], meta_probe["values"])]
    now = current_record(family)
    if same_fingerprint(now["values"], meta_probe["values"]):
        return True, ""
    dist = fingerprint_distance(now["values"], meta_probe["values"])
    changed = changed_modules(known[0]["modules"]) if known else []  # since a record of the model's fingerprint
    return False, (f"family {family.id!r} computes something else now: its probe's fingerprint moved by "
                   f"{dist:.2g} (relative; tolerance {RTOL:g})"
                   + (f" after edits to {', '.join(changed)}" if changed else ""))


def clear_memo() -> None:
    """Forget the records found in this process (tests that edit source files call it)."""
    _CURRENT.clear()
    _file_hash.cache_clear()
    _module_name.cache_clear()
    _read_records.cache_clear()
