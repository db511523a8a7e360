"""The shipped models (data/models/): every file matches its manifest and loads; re-testing
from shipped models gives exactly the rows the shipping run wrote."""

from __future__ import annotations

import json

import pytest
import torch

import vgpl_edu.utils.checkpoint as checkpoint
from vgpl_edu.experiments import RunOptions, goal_grid, reproduce
from vgpl_edu.utils.checkpoint import SHIPPED_DIR, check_shipped, shipped_manifests

SHIPPED = shipped_manifests()


def test_the_shipped_models_stay_within_the_size_limits():
    sizes = [p.stat().st_size for p in SHIPPED]
    assert all(s <= checkpoint.MAX_SHIPPED_BYTES for s in sizes)
    # every table's models, lesson and paper: 192 MiB in all (raised from 40 for chapter 3's 3 x ~45 small models,
    # then to 128 for chapter 4's paper policies: Figure 4.3's 1600 -> 512 layer makes each 1.7 MB at float16,
    # and only the paper models of chapter 4 are shipped, the notebook's lesson runs use them too; then to 192
    # for chapter 5.4.2: a room's low level reads 30 x 30 x 2 x 8 inputs, 3.7 MB each at float16; then to 256 for
    # issue 33's five training seeds in every table and the baselines' sweep runs shipped with their tables: 197 MiB
    # with Table 5.5's and 6.1's, Table 5.6's and chapters 3's and 4's still to come)
    assert sum(p.stat().st_size for p in SHIPPED_DIR.rglob("*") if p.is_file()) <= 256 * 2**20


@pytest.mark.parametrize("path", SHIPPED, ids=[str(p.relative_to(SHIPPED_DIR)) for p in SHIPPED])
def test_every_shipped_model_matches_its_manifest_and_loads(path):
    meta = check_shipped(path)  # fields, bytes and sha256
    assert meta["name"] == path.stem and meta["dirty"] is False and meta["commit"] not in (None, "unknown")
    assert meta["train_seconds"] > 0 and meta["dtype"] == "float16"
    obj = torch.load(path, weights_only=True)
    nets = {k: v for k, v in obj.items() if k != checkpoint.EXTRA}
    for state in nets.values():
        assert all(t.dtype != torch.float32 for t in state.values() if isinstance(t, torch.Tensor))


def test_reproduce_ship_then_shipped_gives_the_same_rows(tmp_path, monkeypatch):
    """table5.1 at smoke: train, ship (float16), re-test; then re-test from the shipped files
    alone, in an empty cache: the same JSON rows, and nothing trained the second time."""
    monkeypatch.setattr(checkpoint, "CHECKPOINTS_DIR", tmp_path / "checkpoints")
    monkeypatch.setattr(checkpoint, "SHIPPED_DIR", tmp_path / "models")
    first = reproduce("table5.1", "smoke", tmp_path / "a", RunOptions(workers=1), ship=True)
    shipped = sorted(p.name for p in (tmp_path / "models" / "goalgrid" / "smoke").glob("*.pt"))
    assert shipped == ["dqn-seed1.pt", "dqn_full-seed1.pt", "dqn_onehot-seed1.pt", "low_level-seed1.pt"]
    assert first["provenance"]["models"] == "shipped"
    monkeypatch.setattr(goal_grid.CHAPTER, "checkpoints", tmp_path / "empty")
    again = reproduce("table5.1", "smoke", tmp_path / "b", RunOptions(workers=1, models="shipped"))
    assert again["rows"] == first["rows"] and not (tmp_path / "empty").exists()
    assert json.loads((tmp_path / "b" / "table5.1.json").read_text())["rows"] == first["rows"]
    with pytest.raises(ValueError, match="ship: the models must come from training"):
        reproduce("table5.1", "smoke", tmp_path / "c", RunOptions(workers=1, models="shipped"), ship=True)


def _paper_results():
    from vgpl_edu.experiments import RESULTS_DIR

    return sorted(RESULTS_DIR.glob("*.json"))


@pytest.mark.paper
@pytest.mark.parametrize("path", _paper_results(), ids=lambda p: p.stem)
def test_the_committed_tables_are_what_the_shipped_models_give(path, tmp_path):
    """`reproduce <table> --budget paper --models shipped` writes exactly the committed rows, for every
    committed paper table (minutes each, chapter 4's and 5.4.2's longest; run with `-m paper`)."""
    committed = json.loads(path.read_text())
    assert committed["provenance"]["budget"] == "paper" and not committed["provenance"]["dirty"]
    again = reproduce(committed["table"], "paper", tmp_path, RunOptions(models="shipped"))
    assert again["rows"] == committed["rows"]
    assert again.get("ablation") == committed.get("ablation")


def _lesson_results():
    from vgpl_edu.experiments import committed_path

    return sorted(committed_path("x", "lesson").parent.glob("*.json"))


@pytest.mark.paper
@pytest.mark.parametrize("path", _lesson_results(), ids=lambda p: p.stem)
def test_the_committed_lesson_results_are_what_the_shipped_lesson_models_give(path, tmp_path):
    """The `lesson` results notebooks 01 and 05 show by default (data/results/lesson/) are what a re-test
    from the shipped `lesson` models writes (minutes each; run with `-m paper`)."""
    committed = json.loads(path.read_text())
    assert committed["provenance"]["budget"] == "lesson" and committed["provenance"]["models"] == "shipped"
    assert not committed["provenance"]["dirty"]
    again = reproduce(committed["table"], "lesson", tmp_path, RunOptions(models="shipped"))
    assert again["rows"] == committed["rows"] and again.get("ablation") == committed.get("ablation")
