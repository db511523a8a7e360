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


def all_families() -> list[Family]:
    """Every family of every experiment module, in the order of `MODULES`."""
    return [f for name in MODULES.values() for f in importlib.import_module(name).families()]


def by_id(family_id: str) -> Family:
    """A family by its id; a ValueError lists the known ids."""
    known = {f.id: f for f in all_families()}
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


def in_history(commit: str | None) -> bool:
    """Whether a commit is reachable from HEAD (False outside a git checkout)."""
    if not commit:
        return False
    return _git("merge-base", "--is-ancestor", commit, "HEAD") is not None


def stamp_shipped(root: Path = SHIPPED_DIR, out=sys.stdout) -> int:
    """Stamp every shipped manifest with its family and the family's fingerprint at this commit
    (the migration to validity by behaviour: the models are the ones this code trained), and
    write `validity.COMMITTED_PROBES`. A manifest whose commit is not in main's history is
    re-stamped with this commit, the old one kept as ``trained_commit``. The .pt files are not
    touched. Returns how many manifests changed."""
    commit = _git("rev-parse", "HEAD")
    if commit is None or _git("status", "--porcelain", "--untracked-files=no", "vgpl_edu"):
        raise ValueError("stamp: run it in a git checkout whose vgpl_edu/ has no uncommitted changes "
                         "(the fingerprints name the commit they were verified at)")
    records: dict[str, dict] = {}
    changed = 0
    for pt, meta, family in shipped_models(root):
        if family.id not in records:
            records[family.id] = validity.current_record(family)
            print(f"{family.id}: probe {records[family.id]['seconds']} s", file=out, flush=True)
        new = dict(meta, family=family.id, probe=validity.stamp(records[family.id]))
        if not in_history(meta.get("commit")):
            new["trained_commit"], new["commit"] = meta.get("commit"), commit
        if new != meta:
            atomic_write_json(pt.with_suffix(".json"), new)
            changed += 1
    atomic_write_json(validity.COMMITTED_PROBES, {k: records[k] for k in sorted(records)})
    return changed


TOLERANCE_FILE = SHIPPED_DIR / "probe_tolerance.json"
SETTINGS = {  # a stand-in for another machine -> (environment, threads, dtype)
    "2 threads": ({}, 2, None),
    "generic CPU kernels": ({"ATEN_CPU_CAPABILITY": "default", "ONEDNN_MAX_CPU_ISA": "SSE41",
                             "MKL_ENABLE_INSTRUCTIONS": "SSE4_2"}, 1, None),
    "float64": ({}, 1, "float64"),
}


def _probe_values(family_id: str, threads: int, dtype: str | None) -> list[float]:
    import torch

    family = by_id(family_id)
    if dtype is not None:
        torch.set_default_dtype(getattr(torch, dtype))
    return validity.run_probe(family, threads=threads)["values"]


def measure_tolerance(families: list[str] | None = None, out=sys.stdout) -> dict:
    """Each family's probe in fresh processes: as it runs (one thread) and under each of
    `SETTINGS`; the largest relative difference of the fingerprints per setting. Written to
    `TOLERANCE_FILE`; a setting the probe cannot run under (float64 where a trainer casts to
    float32) is recorded with its error."""
    ids = families or [f.id for f in all_families()]
    report: dict = {"rtol": validity.RTOL, "cpu": validity.cpu_name(), "families": {}}
    for fid in ids:
        base = _run_in_process(fid, {}, 1, None)
        row = {}
        for name, (env, threads, dtype) in SETTINGS.items():
            other = _run_in_process(fid, env, threads, dtype)
            row[name] = (validity.fingerprint_distance(base, other) if isinstance(other, list) and isinstance(base, list)
                         else {"error": other if isinstance(other, str) else base})
        report["families"][fid] = row
        print(fid, json.dumps(row), file=out, flush=True)
    atomic_write_json(TOLERANCE_FILE, report)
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
