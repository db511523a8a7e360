"""Atomic result files and provenance."""

from __future__ import annotations

import json
import os

import pytest

from vgpl_edu.utils.io import atomic_write_json, atomic_write_text, provenance
from vgpl_edu.utils.seeding import seed_everything


def test_atomic_json_round_trip(tmp_path):
    path = tmp_path / "results" / "table.json"  # parent created on demand
    obj = {"SR": 0.5, "seeds": [0, 1, 2], "method": "HIEM"}
    atomic_write_json(path, obj)
    assert json.loads(path.read_text()) == obj
    atomic_write_json(path, {"SR": 1.0})  # overwrite
    assert json.loads(path.read_text()) == {"SR": 1.0}
    assert os.listdir(path.parent) == ["table.json"]  # no temp files left behind


def test_interrupted_write_keeps_old_file(tmp_path, monkeypatch):
    path = tmp_path / "notes.txt"
    atomic_write_text(path, "old")

    def broken_replace(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(KeyboardInterrupt):
        atomic_write_text(path, "new")
    assert path.read_text() == "old"
    assert os.listdir(tmp_path) == ["notes.txt"]


def test_provenance_keys():
    info = provenance("smoke", [0, 1], 1.5)
    assert set(info) == {
        "budget", "seeds", "version", "commit", "dirty", "python", "platform", "wall_time_s", "date",
    }
    assert info["budget"] == "smoke" and info["seeds"] == [0, 1] and info["wall_time_s"] == 1.5
    assert isinstance(info["dirty"], bool) and info["date"].endswith("+00:00")
    json.dumps(info)  # serialisable as it is


def test_seed_everything_repeats():
    import random

    import numpy as np
    import torch

    def draw():
        rng = seed_everything(7)
        return random.random(), np.random.rand(), torch.rand(1).item(), rng.random()

    assert draw() == draw()


def test_torch_threads_block_and_decorator():
    import subprocess
    import sys

    import torch

    from vgpl_edu.utils import TorchThreads

    before = torch.get_num_threads()
    target = 2 if before == 1 else 1
    with TorchThreads(target) as threads:
        assert torch.get_num_threads() == target
        with threads:  # re-entered: each exit restores its own entry's count
            assert torch.get_num_threads() == target
        assert torch.get_num_threads() == target
    assert torch.get_num_threads() == before

    @TorchThreads(target)
    def inside() -> int:
        return torch.get_num_threads()

    assert inside() == target and torch.get_num_threads() == before

    @TorchThreads(target)
    def fails() -> None:
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        fails()
    assert torch.get_num_threads() == before  # restored on an exception too
    with pytest.raises(ValueError, match="positive"):
        TorchThreads(0)
    # importing vgpl_edu.utils stays light: no torch
    code = "import sys, vgpl_edu.utils; assert 'torch' not in sys.modules, 'torch imported'"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_source_state_ignores_the_package_outputs(tmp_path, monkeypatch):
    import subprocess

    import vgpl_edu.utils.io as io

    repo = tmp_path / "repo"
    (repo / "data" / "results").mkdir(parents=True)
    run = lambda *a: subprocess.run(["git", *a], cwd=repo, check=True, capture_output=True)  # noqa: E731
    run("init", "-q")
    (repo / "code.py").write_text("x = 1\n")
    (repo / "data" / "results" / "t.json").write_text("{}\n")
    run("add", "-A")
    run("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "c")
    monkeypatch.setattr(io, "_REPO_DIR", repo)
    assert io.source_state()[1] is False
    (repo / "data" / "results" / "t.json").write_text('{"rows": []}\n')  # a result rewritten
    (repo / "data" / "models").mkdir()
    (repo / "data" / "models" / "m.pt").write_bytes(b"x")  # a model shipped
    assert io.source_state()[1] is False
    (repo / "code.py").write_text("x = 2\n")  # the code changed
    assert io.source_state()[1] is True
