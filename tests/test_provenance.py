"""Provenance that resolves: every commit a shipped manifest, a probe record or a results JSON
names is in main's history (docs/ARCHITECTURE.md, Validity)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from vgpl_edu.utils import validity
from vgpl_edu.utils.checkpoint import SHIPPED_DIR, shipped_manifests

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "data" / "results"


def _git(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True)


def _full_history() -> bool:
    probe = _git("rev-parse", "--is-shallow-repository")
    return probe.returncode == 0 and probe.stdout.strip() == "false"


pytestmark = pytest.mark.skipif(not _full_history(), reason="needs a git checkout with its whole history")


def _named_commits() -> dict[str, set[str]]:
    """commit -> the files that name it."""
    out: dict[str, set[str]] = {}

    def add(commit, where: Path) -> None:
        out.setdefault(str(commit), set()).add(str(where.relative_to(ROOT)))

    for pt in shipped_manifests():
        meta = json.loads(pt.with_suffix(".json").read_text())
        add(meta.get("commit"), pt.with_suffix(".json"))
        if meta.get("probe"):
            add(meta["probe"].get("commit"), pt.with_suffix(".json"))
    for record in validity.committed_records().values():
        add(record.get("commit"), validity.COMMITTED_PROBES)
    for path in sorted(RESULTS.rglob("*.json")):
        prov = json.loads(path.read_text()).get("provenance", {})
        add(prov.get("commit"), path)
    return out


def test_every_named_commit_is_in_mains_history():
    commits = _named_commits()
    assert commits, "no manifest or result names a commit"
    missing = {c: sorted(files)[:3] for c, files in commits.items()
               if _git("merge-base", "--is-ancestor", c, "HEAD").returncode != 0}
    assert not missing, f"commits not reachable from HEAD (first files naming them): {missing}"


def test_every_shipped_manifest_has_a_family_and_a_fingerprint():
    for pt in shipped_manifests(SHIPPED_DIR):
        meta = json.loads(pt.with_suffix(".json").read_text())
        assert meta["family"] == meta["probe"]["family"] and len(meta["probe"]["values"]) >= 2 + validity.PROJECTIONS
        assert len(meta["probe"]["source_hash"]) == 16 and meta["probe"]["commit"]
    for family, record in validity.committed_records().items():  # the modules each probe runs, with their hashes
        assert record["family"] == family and record["modules"] and all(len(h) == 16 for h in record["modules"].values())
