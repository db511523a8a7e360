"""The model cache: a hit reuses, a config change or a change of what the trainer computes
retrains (a comment does not), bad files fail loudly."""

from __future__ import annotations

import functools
import importlib
import json
import os
import sys
import time
from dataclasses import dataclass

import numpy as np
import pytest
import torch
from torch import nn

import vgpl_edu.budget
import vgpl_edu.utils.checkpoint as checkpoint
import vgpl_edu.utils.io
from vgpl_edu.utils import validity
from vgpl_edu.utils.checkpoint import CacheEntry, ModelCache
from vgpl_edu.utils.checkpoint_files import load_checkpoint, read_checkpoint_config, save_checkpoint
from vgpl_edu.utils.validity import Family


def _fixed_probe() -> tuple[dict, dict]:
    torch.manual_seed(0)
    return {"net": nn.Linear(3, 2)}, {"returns": [0.0, 1.0]}


CODE = Family("test/fixed", _fixed_probe)  # a trainer family whose probe gives the same fingerprint every time


@pytest.fixture(autouse=True)
def _probe_caches(tmp_path, monkeypatch):
    """The probes' caches of these tests in tmp_path, not in data/."""
    monkeypatch.setattr(validity, "LOCAL_PROBES", tmp_path.parent / f"{tmp_path.name}-probes")
    monkeypatch.setattr(validity, "COMMITTED_PROBES", tmp_path.parent / f"{tmp_path.name}-probes.json")
    validity.clear_memo()
    yield
    validity.clear_memo()


@dataclass
class Cfg:
    hidden: int = 2
    sizes: tuple[int, int] = (3, 4)  # stored as a JSON list: must still hit after a reload
    seed: int = 0


class Trainer:
    """A train() that counts its calls and returns a seeded Linear(3, hidden)."""

    def __init__(self, cfg: Cfg = Cfg(), extra: dict | None = None, sleep: float = 0.0) -> None:
        self.cfg, self.extra, self.sleep, self.calls = cfg, extra, sleep, 0

    def __call__(self) -> tuple[dict, dict]:
        self.calls += 1
        time.sleep(self.sleep)
        torch.manual_seed(self.cfg.seed + 100 * self.calls)  # a retrain gives different weights
        return {"net": nn.Linear(3, self.cfg.hidden)}, dict(self.extra or {"returns": [0.0, 1.0]})


def same(a: dict, b: dict) -> bool:
    return sorted(a) == sorted(b) and all(torch.equal(a[k], b[k]) for k in a)


def test_hit_returns_the_same_weights_without_training(tmp_path):
    cfg, train = Cfg(), Trainer()
    first = ModelCache(tmp_path).get_or_train("m", cfg, CODE, train, seed=0)
    assert first.trained and train.calls == 1
    assert first.path == tmp_path / "m.pt" and (tmp_path / "m.json").exists()
    again = ModelCache(tmp_path).get_or_train("m", Cfg(), CODE, train, seed=0)  # a new process, same key
    assert not again.trained and train.calls == 1
    assert same(again.state["net"], first.state["net"])
    net = again.load_into(nn.Linear(3, 2))
    assert not net.training and torch.equal(net.weight, first.state["net"]["weight"])
    assert ModelCache(tmp_path).lookup("m", cfg, CODE).meta == first.meta
    assert ModelCache(tmp_path).lookup("other", cfg, CODE) is None


def test_config_change_retrains(tmp_path):
    cache, train = ModelCache(tmp_path), Trainer()
    a = cache.get_or_train("m", Cfg(), CODE, train)
    b = cache.get_or_train("m", Cfg(sizes=(3, 5)), CODE, train)
    assert b.trained and train.calls == 2
    assert not same(a.state["net"], b.state["net"])
    assert cache.lookup("m", Cfg(), CODE) is None  # the old entry is replaced
    assert cache.key(Cfg(sizes=(3, 5)), CODE)["config"] == {"hidden": 2, "sizes": [3, 5], "seed": 0}
    assert cache.key({"sizes": (1, 2), "lr": np.float64(0.5)}, CODE)["config"] == {"sizes": [1, 2], "lr": 0.5}
    with pytest.raises(ValueError, match="config must be JSON-serialisable"):
        cache.key({"f": object()}, CODE)


TRAINER = '''"""A trainer of the tests' own package (a probe records its module)."""
import torch
from torch import nn

LR = 0.1


def train():
    torch.manual_seed(0)
    net = nn.Linear(3, 2)
    opt = torch.optim.SGD(net.parameters(), lr=LR)
    for _ in range(3):  # the update
        loss = (net(torch.ones(4, 3)) - 1.0).pow(2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    return {"net": net}, {"loss": loss.item()}
'''


def _tmp_probe() -> tuple[dict, dict]:
    return importlib.import_module("vgpl_tmp.trainer").train()


@pytest.fixture
def tmp_trainer(tmp_path, monkeypatch):
    """A package vgpl_tmp with a trainer module whose source a test edits; its family."""
    root = tmp_path / "src" / "vgpl_tmp"
    root.mkdir(parents=True)
    (root / "__init__.py").write_text("")
    (root / "trainer.py").write_text(TRAINER)
    monkeypatch.syspath_prepend(str(root.parent))
    monkeypatch.setattr(validity, "TRACKED", [*validity.TRACKED, root])
    validity.clear_memo()

    def edit(old: str, new: str) -> None:
        path = root / "trainer.py"
        path.write_text(path.read_text().replace(old, new))
        sys.modules.pop("vgpl_tmp.trainer", None)
        importlib.invalidate_caches()
        validity.clear_memo()

    yield Family("test/tmp", _tmp_probe), edit
    sys.modules.pop("vgpl_tmp.trainer", None)
    sys.modules.pop("vgpl_tmp", None)


def test_a_comment_or_docstring_keeps_the_model_an_edit_of_the_update_retrains(tmp_path, tmp_trainer):
    family, edit = tmp_trainer
    cache, train = ModelCache(tmp_path / "cache"), Trainer()
    entry = cache.get_or_train("m", Cfg(), family, train)
    assert entry.meta["family"] == "test/tmp" and entry.meta["probe"]["values"] == validity.fingerprint(*_tmp_probe())
    assert "vgpl_tmp.trainer" in validity._local_records("test/tmp")[-1]["modules"]
    probed = validity._local_records("test/tmp")[-1]["source_hash"]
    edit("# the update", "# the update, three steps of SGD")  # a comment
    edit("A trainer of the tests' own package", "A trainer")  # a docstring
    assert not cache.get_or_train("m", Cfg(), family, train).trained and train.calls == 1
    assert validity._local_records("test/tmp")[-1]["source_hash"] == probed  # the same parsed source: no probe ran
    edit("loss = (net", "err = (net")
    edit("loss.backward()", "err.backward()")  # a rename: the probe runs, and gives the same fingerprint
    edit('{"loss": loss.item()}', '{"loss": err.item()}')
    assert not cache.get_or_train("m", Cfg(), family, train).trained and train.calls == 1
    assert validity._local_records("test/tmp")[-1]["source_hash"] != probed  # the probe ran
    edit("LR = 0.1", "LR = 0.2")  # what the trainer computes
    ok, why = validity.check(entry.meta["probe"], family)
    assert not ok and "test/tmp" in why and "vgpl_tmp.trainer" in why
    assert cache.get_or_train("m", Cfg(), family, train).trained and train.calls == 2
    assert validity.check(entry.meta["probe"], Family("test/other", _tmp_probe))[1].startswith("it was trained by family")


def test_stale_models_are_reported_once_per_family(tmp_path, tmp_trainer, capsys):
    family, edit = tmp_trainer
    cache, train = ModelCache(tmp_path / "cache"), Trainer(sleep=0.01)
    for name in ("a", "b"):
        cache.get_or_train(name, Cfg(), family, train)
    edit("LR = 0.1", "LR = 0.3")
    assert cache.lookup("a", Cfg(), family) is None and cache.lookup("b", Cfg(), family) is None
    lines = checkpoint.report_stale()
    assert len(lines) == 1 and lines[0].startswith("retraining 2 models of family 'test/tmp' computes something else")
    assert checkpoint.report_stale() == []  # reported once


def test_source_hash_ignores_comments_and_docstrings_not_code(tmp_path, tmp_trainer):
    _, edit = tmp_trainer
    before = validity.source_hash(["vgpl_tmp.trainer"])
    assert len(before) == 16 and before == validity.source_hash({"vgpl_tmp.trainer": validity.module_hash("vgpl_tmp.trainer")})
    edit("LR = 0.1\n", "LR = 0.1  # the step size\n\n\n")
    assert validity.source_hash(["vgpl_tmp.trainer"]) == before
    edit("LR = 0.1", "LR = 0.10001")
    assert validity.source_hash(["vgpl_tmp.trainer"]) != before
    assert validity.source_hash(["vgpl_tmp.gone"]) is None and validity.module_hash("vgpl_tmp.gone") is None


def test_fingerprints_compare_within_the_tolerance():
    a = validity.fingerprint({"net": nn.Linear(3, 2)}, {"returns": [1, 2.5, True]})
    assert len(a) == 2 * (2 + validity.PROJECTIONS)
    assert validity.same_fingerprint(a, [v * (1 + validity.RTOL / 2) for v in a])
    assert not validity.same_fingerprint(a, [v * (1 + 3 * validity.RTOL) for v in a])
    assert not validity.same_fingerprint(a, a[:-1])  # another shape
    with pytest.raises(ValueError, match="chapter/variant"):
        Family("nochapter", _fixed_probe)
    with pytest.raises(ValueError, match="family must be a vgpl_edu.utils.validity.Family"):
        ModelCache(".").key({}, ["vgpl_edu.budget"])


@pytest.mark.parametrize("damage", ["truncate", "garbage"])
def test_corrupt_pt_is_retrained_and_load_names_the_path(tmp_path, damage, capsys):
    cache, train = ModelCache(tmp_path), Trainer()
    entry = cache.get_or_train("m", Cfg(), CODE, train)
    data = entry.path.read_bytes()
    entry.path.write_bytes(data[: len(data) // 2] if damage == "truncate" else b"not a torch file")
    assert cache.lookup("m", Cfg(), CODE) is None  # its sha256 no longer matches: a miss, said in one line
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(entry.path) in err[0] and "sha256" in err[0]
    assert cache.get_or_train("m", Cfg(), CODE, train).trained and train.calls == 2
    entry.path.write_bytes(b"not a torch file")
    with pytest.raises(ValueError, match="delete it"):
        load_checkpoint(entry.path)


def test_corrupt_json_names_the_path(tmp_path):
    cache = ModelCache(tmp_path)
    cache.get_or_train("m", Cfg(), CODE, Trainer())
    (tmp_path / "m.json").write_text('{"config": ')
    with pytest.raises(ValueError, match=f"{tmp_path / 'm.json'} is not valid JSON"):
        cache.lookup("m", Cfg(), CODE)


def test_missing_half_is_a_miss(tmp_path):
    cache, train = ModelCache(tmp_path), Trainer()
    cache.get_or_train("m", Cfg(), CODE, train)
    (tmp_path / "m.json").unlink()  # a .pt without its meta: not trusted
    assert cache.lookup("m", Cfg(), CODE) is None
    assert cache.get_or_train("m", Cfg(), CODE, train).trained and train.calls == 2
    (tmp_path / "m.pt").unlink()  # a meta without its .pt
    assert cache.lookup("m", Cfg(), CODE) is None and cache.train_seconds("nothing") is None


def test_interrupted_save_leaves_nothing(tmp_path, monkeypatch):
    def broken_save(obj, f, *args, **kwargs):  # f: a path or a buffer
        if hasattr(f, "write"):
            f.write(b"half a checkpoint")
        else:
            with open(f, "wb") as out:
                out.write(b"half a checkpoint")
        raise KeyboardInterrupt

    monkeypatch.setattr(torch, "save", broken_save)
    cache, train = ModelCache(tmp_path / "cache"), Trainer()
    with pytest.raises(KeyboardInterrupt):
        cache.get_or_train("m", Cfg(), CODE, train)
    assert train.calls == 1 and os.listdir(tmp_path / "cache") == []
    with pytest.raises(KeyboardInterrupt):
        save_checkpoint(tmp_path / "cache" / "c.pt", {"net": nn.Linear(3, 2)}, Cfg())
    assert os.listdir(tmp_path / "cache") == []


def test_failed_training_writes_nothing(tmp_path):
    def bad_extra() -> tuple[dict, dict]:
        return {"net": nn.Linear(3, 2)}, {"fine": [1, 2], "bad": object()}

    cache = ModelCache(tmp_path)
    with pytest.raises(ValueError, match=r"extra\['bad'\]: a object cannot be read back with weights_only"):
        cache.get_or_train("m", Cfg(), CODE, bad_extra)
    with pytest.raises(ValueError, match="must return \\(nets, extra\\)"):
        cache.get_or_train("m", Cfg(), CODE, lambda: {"net": nn.Linear(3, 2)})
    with pytest.raises(ValueError, match="names must be strings other than 'extra'"):
        cache.get_or_train("m", Cfg(), CODE, lambda: ({"extra": nn.Linear(3, 2)}, {}))
    assert not tmp_path.exists() or os.listdir(tmp_path) == []


def test_load_into_a_wrong_network_names_the_key(tmp_path):
    entry = ModelCache(tmp_path).get_or_train("m", Cfg(), CODE, Trainer())
    with pytest.raises(ValueError, match=r"(?s)m\.pt: network 'net' does not fit Linear.*size mismatch for weight"):
        entry.load_into(nn.Linear(3, 5))
    with pytest.raises(ValueError, match=r"m\.pt has no network 'high'; it holds \['net'\]"):
        entry.load_into(nn.Linear(3, 2), key="high")
    with pytest.raises(ValueError, match="Unexpected key"):
        entry.load_into(nn.Sequential(nn.Linear(3, 2)))


def test_meta_records_seed_time_and_commit(tmp_path, monkeypatch):
    monkeypatch.setattr(checkpoint, "source_state", lambda: ("abc123", True))
    cache = ModelCache(tmp_path)
    entry = cache.get_or_train("m", Cfg(seed=3), CODE, Trainer(sleep=0.05), seed=3)
    meta = entry.meta
    assert set(meta) == {"name", "config", "family", "probe", "seed", "train_seconds", "commit",
                         "dirty", "version", "torch", "cpu", "date", "sha256", "bytes"}
    assert meta["name"] == "m" and meta["seed"] == 3 and meta["config"]["seed"] == 3
    assert meta["commit"] == "abc123" and meta["dirty"] is True
    assert meta["family"] == "test/fixed" and meta["torch"] == torch.__version__
    assert meta["probe"]["values"] == validity.fingerprint(*_fixed_probe())
    assert 0.05 <= meta["train_seconds"] < 5
    assert cache.train_seconds("m") == meta["train_seconds"]
    assert json.loads((tmp_path / "m.json").read_text()) == meta == read_checkpoint_config(entry.path)
    assert meta["version"] == vgpl_edu.__version__ and meta["date"].endswith("+00:00")


def test_extra_round_trips_through_a_weights_only_load(tmp_path):
    extra = {"returns": [0.0, 1.5, -2.0], "grg": {"counts": [[1, 2], [3, 4]], "goals": ["a", "b"]},
             "n": 3, "ok": True, "none": None, "name": "dqn", "pair": (1, 2), "t": torch.arange(3)}
    cache, train = ModelCache(tmp_path), Trainer(extra=extra)
    fresh = cache.get_or_train("m", Cfg(), CODE, train)
    loaded = cache.get_or_train("m", Cfg(), CODE, train)
    assert not loaded.trained
    for got in (fresh.extra, loaded.extra):
        assert torch.equal(got.pop("t"), torch.arange(3))
        assert got == {k: v for k, v in extra.items() if k != "t"}


def test_numpy_in_extra_is_stored_as_lists_and_numbers(tmp_path):
    extra = {"curve": np.array([1.0, 2.5]), "best": np.float32(0.5), "k": np.int64(3),
             "nested": {"counts": np.zeros((2, 2), dtype=np.int64), "hit": np.bool_(True)}}
    cache, train = ModelCache(tmp_path), Trainer(extra=extra)
    fresh = cache.get_or_train("m", Cfg(), CODE, train)
    loaded = cache.lookup("m", Cfg(), CODE)
    expected = {"curve": [1.0, 2.5], "best": 0.5, "k": 3, "nested": {"counts": [[0, 0], [0, 0]], "hit": True}}
    for got in (fresh.extra, loaded.extra):
        assert got == expected
        assert type(got["curve"]) is list and type(got["best"]) is float and type(got["k"]) is int
        assert type(got["nested"]["hit"]) is bool


def test_state_dicts_and_several_networks(tmp_path):
    high, low = nn.Linear(4, 3), nn.Linear(3, 2)
    entry = ModelCache(tmp_path).get_or_train(
        "h", Cfg(), CODE, lambda: ({"high": high, "low": low.state_dict()}, {}))
    assert isinstance(entry, CacheEntry) and sorted(entry.state) == ["high", "low"] and entry.extra == {}
    assert same(entry.state["low"], low.state_dict())
    assert torch.equal(entry.load_into(nn.Linear(4, 3), "high").bias, high.bias)


def test_bad_names(tmp_path):
    cache = ModelCache(tmp_path)
    for name in ("", "../m", "a/b", ".hidden"):
        with pytest.raises(ValueError, match="plain file name"):
            cache.lookup(name, Cfg(), CODE)


def test_save_and_load_checkpoint(tmp_path):
    path = save_checkpoint(tmp_path / "d" / "low.pt", {"net": nn.Linear(3, 2)}, Cfg(),
                           {"returns": np.array([0.0, 1.0])})
    state = load_checkpoint(path)
    assert sorted(state) == ["extra", "net"] and state["extra"] == {"returns": [0.0, 1.0]}
    assert read_checkpoint_config(path)["config"] == {"hidden": 2, "sizes": [3, 4], "seed": 0}
    assert sorted(os.listdir(path.parent)) == ["low.json", "low.pt"]
    with pytest.raises(ValueError, match="does not exist"):
        load_checkpoint(tmp_path / "missing.pt")
    with pytest.raises(ValueError, match="missing.json does not exist"):
        read_checkpoint_config(tmp_path / "missing.pt")
    torch.save([1, 2], tmp_path / "list.pt")
    with pytest.raises(ValueError, match="not a vgpl_edu checkpoint"):
        load_checkpoint(tmp_path / "list.pt")


# ---------------------------------------------------------------- shipped models
def _shipped(tmp_path, train=None):
    """A model trained into a local cache and shipped to tmp_path/"shipped"."""
    train = train or Trainer()
    entry = ModelCache(tmp_path / "cache").get_or_train("m", Cfg(), CODE, train, seed=3)
    out = checkpoint.ship(entry, tmp_path / "shipped")
    return entry, out, train


def test_ship_writes_float16_and_a_manifest(tmp_path):
    entry, out, _ = _shipped(tmp_path)
    meta = json.loads(out.with_suffix(".json").read_text())
    for field in checkpoint.MANIFEST_FIELDS:
        assert field in meta, field
    assert meta["seed"] == 3 and meta["bytes"] == out.stat().st_size and meta["dtype"] == "float16"
    assert meta["sha256"] == checkpoint.sha256_file(out) and meta["config"] == entry.meta["config"]
    raw = torch.load(out, weights_only=True)
    assert raw["net"]["weight"].dtype == torch.float16 and raw["extra"] == entry.extra
    assert checkpoint.check_shipped(out) == meta
    assert checkpoint.shipped_manifests(tmp_path / "shipped") == [out]
    assert checkpoint.ship(entry, tmp_path / "shipped") == out and checkpoint.sha256_file(out) == meta["sha256"]
    again = checkpoint.ship(entry, tmp_path / "elsewhere")  # the same model shipped anew: the same bytes
    assert again.read_bytes() == out.read_bytes()


def test_auto_prefers_a_matching_shipped_model(tmp_path, monkeypatch):
    entry, out, train = _shipped(tmp_path)
    monkeypatch.delenv(checkpoint.MODELS_ENV_VAR, raising=False)
    cache = ModelCache(tmp_path / "empty", shipped=tmp_path / "shipped")
    got = cache.get_or_train("m", Cfg(), CODE, train)
    assert got.shipped and not got.trained and train.calls == 1 and got.path == out
    weight = got.state["net"]["weight"]
    assert weight.dtype == torch.float32 and torch.equal(weight, entry.state["net"]["weight"].half().float())
    assert cache.train_seconds("m") == entry.meta["train_seconds"]
    with checkpoint.models_source("train"):  # the local cache only: trains
        assert cache.get_or_train("m", Cfg(), CODE, train).trained and train.calls == 2
    assert os.environ.get(checkpoint.MODELS_ENV_VAR) is None  # restored


def _scaled_probe(scale: float) -> tuple[dict, dict]:
    nets, record = _fixed_probe()
    with torch.no_grad():
        nets["net"].weight.mul_(scale)
    return nets, record


def test_shipped_source_never_trains(tmp_path, monkeypatch):
    monkeypatch.setattr(validity, "is_current", lambda record: False)  # no source shortcut: the probes decide
    _, out, train = _shipped(tmp_path)
    cache = ModelCache(tmp_path / "empty", shipped=tmp_path / "shipped")
    with checkpoint.models_source("shipped"):
        with pytest.raises(ValueError, match="no shipped model 'other'"):
            cache.get_or_train("other", Cfg(), CODE, train)
        with pytest.raises(ValueError, match="no shipped model 'm'"):
            cache.lookup("m", Cfg(hidden=3), CODE)  # another config
        other = Family("test/fixed", functools.partial(_scaled_probe, 2.0))  # computes something else now
        with pytest.warns(UserWarning, match="is used though family 'test/fixed' computes something else"):
            got = cache.lookup("m", Cfg(), other)
        assert got.shipped
    assert train.calls == 1
    # auto: a family that computes something else means the shipped model is stale: the local cache trains
    assert ModelCache(tmp_path / "empty", shipped=tmp_path / "shipped").get_or_train(
        "m", Cfg(), other, train).trained
    with pytest.raises(ValueError, match="models must be one of"):
        checkpoint.get_models_source("cloud")


def test_a_changed_shipped_file_fails_its_hash(tmp_path):
    _, out, train = _shipped(tmp_path)
    out.write_bytes(out.read_bytes()[:-3] + b"abc")
    with pytest.raises(ValueError, match="does not match its manifest"):
        ModelCache(tmp_path / "empty", shipped=tmp_path / "shipped").lookup("m", Cfg(), CODE)
    meta = json.loads(out.with_suffix(".json").read_text())
    del meta["sha256"]
    out.with_suffix(".json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=r"lacks \['sha256'\]"):
        checkpoint.check_shipped(out)
    with pytest.raises(ValueError, match="only models of the package's caches"):
        checkpoint.shipped_folder(tmp_path)
