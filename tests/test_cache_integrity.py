"""Integrity of what the package keeps (issue 31): the local cache records each file's sha256 and
checks it on load (a mismatch retrains, with one line saying so); a shipped model that fails its
manifest names how to restore it."""
from __future__ import annotations

import json

import pytest
import torch
from torch import nn

from vgpl_edu import paths
from vgpl_edu.experiments.base import Chapter
from vgpl_edu.utils import checkpoint, validity
from vgpl_edu.utils.checkpoint import ModelCache
from vgpl_edu.utils.checkpoint_files import sha256_file
from vgpl_edu.utils.validity import Family


def _probe():
    torch.manual_seed(0)
    return {"net": nn.Linear(3, 2)}, {"returns": [0.0, 1.0]}


FAMILY = Family("test/integrity", _probe)


@pytest.fixture(autouse=True)
def _probe_caches(tmp_path, monkeypatch):
    monkeypatch.setattr(validity, "LOCAL_PROBES", tmp_path / "probes")
    monkeypatch.setattr(validity, "COMMITTED_PROBES", tmp_path / "probes.json")
    validity.clear_memo()
    yield
    validity.clear_memo()


def _train(calls: list):
    def train():
        calls.append(1)
        torch.manual_seed(len(calls))
        return {"net": nn.Linear(64, 64)}, {"returns": [0.0, 1.0]}
    return train


def test_the_cache_records_each_files_sha256(tmp_path):
    entry = ModelCache(tmp_path).get_or_train("m", {"a": 1}, FAMILY, _train([]))
    meta = json.loads(entry.path.with_suffix(".json").read_text())
    assert meta["sha256"] == sha256_file(entry.path) and meta["bytes"] == entry.path.stat().st_size


def test_flipped_bytes_in_a_cached_model_retrain_it_with_one_line(tmp_path, capsys):
    """The issue's case: 256 flipped bytes in a cached .pt used to load (and change a table's SR)."""
    cache, calls = ModelCache(tmp_path), []
    entry = cache.get_or_train("m", {"a": 1}, FAMILY, _train(calls))
    data = bytearray(entry.path.read_bytes())
    start = len(data) // 2
    data[start:start + 256] = bytes(b ^ 0xFF for b in data[start:start + 256])
    entry.path.write_bytes(bytes(data))
    assert cache.lookup("m", {"a": 1}, FAMILY) is None
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "does not match the sha256" in lines[0] and str(entry.path) in lines[0]
    again = cache.get_or_train("m", {"a": 1}, FAMILY, _train(calls))
    assert again.trained and len(calls) == 2
    assert cache.lookup("m", {"a": 1}, FAMILY) is not None  # the retrained file is intact


def test_a_cache_entry_without_a_recorded_sha256_retrains(tmp_path, capsys):
    cache, calls = ModelCache(tmp_path), []
    entry = cache.get_or_train("m", {"a": 1}, FAMILY, _train(calls))
    meta_path = entry.path.with_suffix(".json")
    meta = json.loads(meta_path.read_text())
    del meta["sha256"]
    meta_path.write_text(json.dumps(meta))
    assert cache.lookup("m", {"a": 1}, FAMILY) is None
    assert "no recorded sha256" in capsys.readouterr().err


@pytest.mark.parametrize("kind", ["json", "arrays"])
def test_a_kept_result_that_changed_is_computed_again(tmp_path, kind, capsys):
    chapter = Chapter("test")
    chapter.checkpoints = tmp_path
    calls = []

    def compute():
        calls.append(1)
        return {"sr": 0.25} if kind == "json" else (torch.arange(4).numpy(),)

    keep = chapter.cached_json if kind == "json" else chapter.cached_arrays
    first = keep("f", "k", {"x": 1}, compute)
    assert keep("f", "k", {"x": 1}, compute) is not None and len(calls) == 1  # kept, intact
    path = next(p for p in (tmp_path / "f").iterdir() if not p.name.endswith(".sha256"))
    data = bytearray(path.read_bytes())
    data[-5] ^= 0x01
    path.write_bytes(bytes(data))
    again = keep("f", "k", {"x": 1}, compute)
    assert len(calls) == 2 and "does not match its recorded sha256" in capsys.readouterr().err
    assert json.dumps(again, default=str) == json.dumps(first, default=str)


def test_a_shipped_model_that_fails_its_manifest_says_how_to_restore_it(tmp_path):
    in_repo = paths.MODELS_DIR / "goalgrid" / "lesson" / "dqn.pt"
    assert f"git checkout -- data/models/goalgrid/lesson/dqn.pt" in paths.restore_hint(in_repo)
    assert "reinstall the models wheel" in paths.restore_hint(tmp_path / "x.pt")
    shipped = sorted(paths.MODELS_DIR.glob("goalgrid/lesson/*.pt"))[0]
    meta = json.loads(shipped.with_suffix(".json").read_text())
    with pytest.raises(ValueError, match=r"git checkout -- data/models/goalgrid/lesson/"):
        checkpoint.check_shipped(shipped, meta | {"sha256": "0" * 64})


def test_a_shipped_manifest_that_cannot_be_read_is_restored_not_deleted(tmp_path):
    shipped = tmp_path / "shipped"
    shipped.mkdir()
    (shipped / "m.json").write_text('{"config": ')
    with pytest.raises(ValueError) as err:
        ModelCache(tmp_path / "cache", shipped=shipped).lookup("m", {"a": 1}, FAMILY)
    assert "shipped manifest" in str(err.value) and "reinstall the models wheel" in str(err.value)
    assert "delete it" not in str(err.value)
