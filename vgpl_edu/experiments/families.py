"""Every trainer family of the experiments, and what the shipped models say of them.

`python -m vgpl_edu validity` lists the families, checks every shipped model against its
family's fingerprint (running a probe only where the parsed source changed), and, for a
maintainer, measures the tolerance (`--tolerance`) and stamps the manifests (`--stamp`).
docs/ARCHITECTURE.md, "Validity", says how the pieces fit.
"""
from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

from ..utils import validity
from ..utils.checkpoint import SHIPPED_DIR, shipped_manifests
from ..utils.io import _git, atomic_write_json
from ..utils.validity import Family

MODULES = {  # shipped folder (data/models/<folder>) -> the experiment module whose trainers made them
    "reward_from_vision": "vgpl_edu.experiments.reward_from_vision",
    "hiem": "vgpl_edu.experiments.hiem",
    "approach": "vgpl_edu.experiments.approach",
    "goalgrid": "vgpl_edu.experiments.goal_grid",
    "grg_search": "vgpl_edu.experiments.grg_search",
    "vln": "vgpl_edu.experiments.vln",
    "demo_graph": "vgpl_edu.experiments.demo_graph",
}


CHAPTERS = {  # a family id's chapter -> its experiment module
    "rfv": MODULES["reward_from_vision"], "hiem": MODULES["hiem"], "approach": MODULES["approach"],
    "goalgrid": MODULES["goalgrid"], "grg": MODULES["grg_search"], "vln": MODULES["vln"], "demo": MODULES["demo_graph"],
}


def all_families() -> list[Family]:
    """Every family of every experiment module, in the order of `MODULES`."""
    return [f for name in MODULES.values() for f in importlib.import_module(name).families()]


def by_id(family_id: str) -> Family:
    """A family by its id; a ValueError lists the known ids."""
    chapter = family_id.split("/", 1)[0]
    if chapter not in CHAPTERS:
        raise ValueError(f"unknown family {family_id!r}: its chapter must be one of {', '.join(CHAPTERS)}")
    known = {f.id: f for f in importlib.import_module(CHAPTERS[chapter]).families()}
    if family_id not in known:
        raise ValueError(f"unknown family {family_id!r}; known: {', '.join(known)}")
    return known[family_id]


def shipped_models(root: Path = SHIPPED_DIR) -> Iterator[tuple[Path, dict, Family]]:
    """(.pt path, manifest, family) of every shipped model."""
    for pt in shipped_manifests(root):
        folder = pt.relative_to(root).parts[0]
        if folder not in MODULES:
            raise ValueError(f"shipped model {pt} lies in {folder!r}, which no experiment module claims "
                             f"(known: {', '.join(MODULES)})")
        meta = json.loads(pt.with_suffix(".json").read_text(encoding="utf-8"))
        yield pt, meta, importlib.import_module(MODULES[folder]).manifest_family(meta)


def check_shipped(root: Path = SHIPPED_DIR) -> dict[str, dict]:
    """family id -> {"valid": n, "stale": n, "why": reason or None}, over the shipped models."""
    out: dict[str, dict] = {}
    for _, meta, family in shipped_models(root):
        ok, why = validity.check(meta.get("probe"), family)
        row = out.setdefault(family.id, {"valid": 0, "stale": 0, "why": None})
        row["valid" if ok else "stale"] += 1
        row["why"] = row["why"] or (why or None)
    return out


def exact_check(family_ids: list[str] | None = None, out=sys.stdout) -> int:
    """A refactor's proof: re-run the probe of every family whose parsed source moved since
    `data/models/probes.json` and compare its fingerprint bit for bit with the committed one
    (a behaviour-preserving change keeps every value exactly). Prints one line per family;
    returns how many moved at all."""
    committed = validity.committed_records()
    moved = 0
    for family in ([by_id(i) for i in family_ids] if family_ids else all_families()):
        old = committed.get(family.id)
        if old is None:
            print(f"{family.id:<36} new (no committed record)", file=out)
            continue
        if validity.is_current(old):
            print(f"{family.id:<36} same source", file=out)
            continue
        now = validity.run_probe(family)
        dist = validity.fingerprint_distance(now["values"], old["values"])
        same = len(now["values"]) == len(old["values"]) and dist == 0.0
        moved += not same
        print(f"{family.id:<36} {'identical' if same else f'MOVED by {dist:.3g}'} ({now['seconds']} s)", file=out)
    return moved


def in_history(commit: str | None) -> bool:
    """Whether a commit is reachable from HEAD (False outside a git checkout)."""
    if not commit:
        return False
    return _git("merge-base", "--is-ancestor", commit, "HEAD") is not None


def stamp_shipped(root: Path = SHIPPED_DIR, reprobed: list[str] | None = None, out=sys.stdout) -> int:
    """Stamp every shipped manifest with its family and the family's fingerprint at this commit
    (the migration to validity by behaviour, where the models are the ones this code trained; and
    after a refactor, where every fingerprint is unchanged: a ValueError names any that moved), and
    write `validity.COMMITTED_PROBES`. A manifest whose commit is not in main's history is
    re-stamped with this commit, the old one kept as ``trained_commit``. The .pt files are not
    touched. Returns how many manifests changed.

    `reprobed`: families whose *probe* changed, not their trainer (a maintainer's edit of the
    probe's config, of its stand-in for an upstream model, of its upstream families): their models
    are re-stamped with the new probe's fingerprint, each only if its manifest agrees with the
    family's record in the committed `probes.json` (so it was valid at that record's commit)."""
    commit = _git("rev-parse", "HEAD")
    if commit is None or _git("status", "--porcelain", "--untracked-files=no", "vgpl_edu"):
        raise ValueError("stamp: run it in a git checkout whose vgpl_edu/ has no uncommitted changes "
                         "(the fingerprints name the commit they were verified at)")
    reprobed = set(reprobed or ())
    committed = validity.committed_records()
    models = list(shipped_models(root))
    unknown = reprobed - {f.id for _, _, f in models}
    if unknown:
        raise ValueError(f"stamp: no shipped model of {', '.join(sorted(unknown))}")
    records: dict[str, dict] = {}
    for _, meta, family in models:
        for f in (family, *family.upstream):
            if f.id not in records:
                records[f.id] = validity.current_record(f)
                print(f"{f.id}: probe {records[f.id]['seconds']} s", file=out, flush=True)
    moved = set()
    for _, meta, family in models:
        probe = meta.get("probe")
        if family.id in reprobed:
            old = committed.get(family.id)
            if not probe or old is None or not validity.same_fingerprint(probe["values"], old["values"]):
                moved.add(family.id)
        elif probe and not validity.check(probe, family)[0]:
            moved.add(family.id)
    if moved:
        raise ValueError(f"stamp: the fingerprints of {', '.join(sorted(moved))} changed: their shipped models were "
                         "trained by code that computed something else; retrain and ship them (reproduce ... --ship), "
                         "do not stamp them")
    changed = 0
    for pt, meta, family in models:
        probe, now = meta.get("probe"), validity.family_stamp(family)
        if not probe or set(probe) != set(now) or family.id in reprobed:  # else it holds: keep it as it is
            probe = now
        new = dict(meta, config=migrate_config(meta["config"]), family=family.id, probe=probe)
        if not in_history(meta.get("commit")):
            new["trained_commit"], new["commit"] = meta.get("commit"), commit
        if new != meta:
            atomic_write_json(pt.with_suffix(".json"), new)
            changed += 1
    atomic_write_json(validity.COMMITTED_PROBES, {k: records[k] for k in sorted(records)})
    return changed + restamp_results(commit)


UPSTREAM = {"detector": "rfv/detector", "trunk": "rfv/detector", "segdepth": "approach/segdepth"}
"""a config's field that holds an upstream model's cache key -> that model's family"""


def migrate_config(config):
    """A config as validity by behaviour keys it: an upstream model's cache key inside it
    (``{"config", "code_hash"}``, under a field of `UPSTREAM`) becomes ``{"config", "family"}``,
    what `ModelCache.key` gives now (the downstream probe trains the upstream one inside, so
    the upstream code is covered by the downstream fingerprint)."""
    if isinstance(config, list):
        return [migrate_config(v) for v in config]
    if not isinstance(config, dict):
        return config
    out = {}
    for key, value in config.items():
        if key in UPSTREAM and isinstance(value, dict) and set(value) == {"config", "code_hash"}:
            value = {"config": value["config"], "family": UPSTREAM[key]}
        out[key] = migrate_config(value)
    return out


def restamp_results(commit: str, root: Path | None = None) -> int:
    """Results JSONs whose provenance names a commit outside main's history (a rewritten one)
    name `commit` instead, the one at which their models' fingerprints were verified; the old
    commit is kept as ``rewritten_commit``. Returns how many changed."""
    from . import RESULTS_DIR

    changed = 0
    for path in sorted((root or RESULTS_DIR).rglob("*.json")):
        result = json.loads(path.read_text(encoding="utf-8"))
        prov = result.get("provenance")
        if not isinstance(prov, dict) or in_history(prov.get("commit")):
            continue
        prov["rewritten_commit"], prov["commit"] = prov.get("commit"), commit
        atomic_write_json(path, result)
        changed += 1
    return changed


TOLERANCE_FILE = SHIPPED_DIR / "probe_tolerance.json"
SETTINGS = {  # a stand-in for another machine -> (environment, threads, dtype)
    "2 threads": ({}, 2, None),
    "generic CPU kernels": ({"ATEN_CPU_CAPABILITY": "default", "ONEDNN_MAX_CPU_ISA": "SSE41",
                             "MKL_ENABLE_INSTRUCTIONS": "SSE4_2"}, 1, None),
    "float64 accumulation": ({}, 1, "float64"),
}


def _float64_layers() -> None:
    """Linear and convolution layers that accumulate in float64 and return float32 (a stand-in
    for a CPU whose kernels sum in another order or width)."""
    import torch.nn.functional as F

    linear, conv1d, conv2d = F.linear, F.conv1d, F.conv2d

    def wide(fn):
        def call(x, w, b=None, *args, **kwargs):
            if x.dtype != w.dtype or x.dtype.is_complex:
                return fn(x, w, b, *args, **kwargs)
            out = fn(x.double(), w.double(), None if b is None else b.double(), *args, **kwargs)
            return out.to(x.dtype)
        return call

    F.linear, F.conv1d, F.conv2d = wide(linear), wide(conv1d), wide(conv2d)


def _probe_values(family_id: str, threads: int, dtype: str | None) -> list[float]:
    family = by_id(family_id)
    if dtype == "float64":
        _float64_layers()
    return validity.run_probe(family, threads=threads)["values"]


def measure_tolerance(families: list[str] | None = None, out=sys.stdout) -> dict:
    """Each family's probe in fresh processes: as it runs (one thread) and under each of
    `SETTINGS`; the largest relative difference of the fingerprints per setting. Written to
    `TOLERANCE_FILE` (with `families` named, the rows of the others already there are kept); a
    setting the probe cannot run under is recorded with its error."""
    ids = families or [f.id for f in all_families()]
    report: dict = {"rtol": validity.RTOL, "cpu": validity.cpu_name(), "settings": list(SETTINGS), "families": {}}
    if families and TOLERANCE_FILE.exists():  # a partial run keeps the other families' rows
        report["families"] = json.loads(TOLERANCE_FILE.read_text(encoding="utf-8")).get("families", {})
    for fid in ids:
        base = _run_in_process(fid, {}, 1, None)
        row = {}
        for name, (env, threads, dtype) in SETTINGS.items():
            other = _run_in_process(fid, env, threads, dtype)
            row[name] = (validity.fingerprint_distance(base, other) if isinstance(other, list) and isinstance(base, list)
                         else {"error": other if isinstance(other, str) else base})
        report["families"][fid] = row
        print(fid, json.dumps(row), file=out, flush=True)
        atomic_write_json(TOLERANCE_FILE, report)  # after every family: an interrupted run keeps what it measured
    return report


def _run_in_process(family_id: str, env: dict, threads: int, dtype: str | None) -> list[float] | str:
    code = ("import json, sys; from vgpl_edu.experiments.families import _probe_values; "
            f"print('VALUES', json.dumps(_probe_values({family_id!r}, {threads}, {dtype!r})))")
    proc = subprocess.run([sys.executable, "-c", code], env={**os.environ, **env, "VGPL_QUIET": "1"},
                          capture_output=True, text=True, timeout=600)
    for line in proc.stdout.splitlines():
        if line.startswith("VALUES "):
            return json.loads(line[7:])
    return (proc.stderr.strip().splitlines() or ["no output"])[-1]
