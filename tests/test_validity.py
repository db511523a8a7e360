"""Validity by behaviour (docs/ARCHITECTURE.md, Validity): every family's probe is fast and gives
the fingerprint its shipped models were stamped with; a comment anywhere keeps every shipped model
valid; a change to what one family computes moves that family's fingerprint and no other's; a
model that several trainings need is trained once, before them."""

from __future__ import annotations

import functools
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from vgpl_edu.experiments import families
from vgpl_edu.utils import validity

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = validity.committed_records()
FAMILIES = families.all_families()


def test_every_family_has_a_committed_fingerprint_and_every_shipped_model_a_family():
    assert sorted(COMMITTED) == sorted(f.id for f in FAMILIES)
    assert len({f.id for f in FAMILIES}) == len(FAMILIES) == 46
    used = {family.id for _, _, family in families.shipped_models()}
    assert used == set(COMMITTED)  # every family trained a shipped model, and none is without its probe


SAMPLE = ("rfv/ours-low", "hiem/HIEM-predicted", "approach/segdepth", "approach/e", "goalgrid/hrl-grg", "grg/HRL-GRG",
          "vln/hierarchical", "demo/salad")
"""one family per chapter, each the one whose probe trains the most upstream models (and chapter 4's network,
which the `-predicted` families name upstream)"""


PROBES = [f if f.id in SAMPLE else pytest.param(f, marks=pytest.mark.paper) for f in FAMILIES]
"""a chapter's sample family runs in the default suite, the other 38 with `-m paper` (about a minute)"""


def test_every_shipped_model_of_a_downstream_family_records_its_upstream_fingerprints():
    """A family whose probe sees a stand-in for an upstream model's outputs (`Family.upstream`: the
    `-predicted` families of chapters 3 and 4 name chapter 4's network) keys its models on the upstream
    family's fingerprint too: every such shipped manifest holds it, as the committed record has it."""
    downstream = {f.id: f for f in FAMILIES if f.upstream}
    assert {u.id for f in downstream.values() for u in f.upstream} == {"approach/segdepth"}
    assert len(downstream) == 8  # chapter 3's 4 -predicted families and chapter 4's 4 methods on predicted images
    seen = 0
    for _, meta, family in families.shipped_models():
        if family.id in downstream:
            seen += 1
            upstream = meta["probe"]["upstream"]
            for up in family.upstream:
                assert validity.same_fingerprint(upstream[up.id], COMMITTED[up.id]["values"]), (meta["name"], up.id)
    assert seen >= 40


def test_the_committed_tolerance_measurement_keeps_every_family_within_rtol():
    """`data/models/probe_tolerance.json` (`validity --tolerance`): under both stand-ins for another CPU
    (ATen's generic kernels, float64 accumulation) every family's probe moves by less than `RTOL`, so
    a shipped model stays valid on a user's laptop; none is chaotic."""
    import json

    report = json.loads(families.TOLERANCE_FILE.read_text(encoding="utf-8"))
    assert sorted(report["families"]) == sorted(COMMITTED)
    for fid, row in report["families"].items():
        for setting in ("generic CPU kernels", "float64 accumulation"):
            assert isinstance(row[setting], float) and row[setting] < validity.RTOL, (fid, setting, row[setting])


def _toy_up() -> tuple[dict, dict]:
    return {}, {"up": 1.0}


def _toy_down() -> tuple[dict, dict]:
    return {}, {"down": 2.0}


def test_a_downstream_model_is_stale_when_the_upstream_family_it_stands_on_moves(monkeypatch):
    """`family_stamp` keeps the upstream families' fingerprints beside the family's own; `check` keeps
    the model while both agree and names the upstream family when it has moved or is missing."""
    up = validity.Family("toy/up", _toy_up)
    down = validity.Family("toy/down", _toy_down, (up,))
    now = {"toy/up": [1.0, 2.0], "toy/down": [3.0]}
    monkeypatch.setattr(validity, "current_record", lambda f: {"family": f.id, "values": list(now[f.id])})
    stamp = validity.family_stamp(down)
    assert stamp == {"family": "toy/down", "values": [3.0], "upstream": {"toy/up": [1.0, 2.0]}}
    assert "upstream" not in validity.family_stamp(up)
    assert validity.check(stamp, down) == (True, "")
    now["toy/up"] = [1.0, 2.0 * (1 + validity.RTOL / 2)]  # within the tolerance (another CPU)
    assert validity.check(stamp, down) == (True, "")
    now["toy/up"] = [1.0, 2.1]
    ok, why = validity.check(stamp, down)
    assert not ok and why.startswith("the 'toy/up' model it stands on: family 'toy/up' computes something else now")
    assert validity.check({"family": "toy/down", "values": [3.0]}, down) == (
        False, "its manifest holds no fingerprint of the 'toy/up' model it stands on")
    with pytest.raises(ValueError, match="upstream must be a tuple of Family"):
        validity.Family("toy/bad", _toy_down, ("toy/up",))


def test_an_edit_of_what_the_network_predicts_moves_its_family_the_upstream_of_the_predicted_ones(monkeypatch):
    """The downstream probes see a stand-in, so an edit of `predict_views`' path (its depth, its label
    map) must move the network's own fingerprint, which their models are keyed on (`upstream`)."""
    import numpy as np

    from vgpl_edu.vision import segdepth

    family = families.by_id("approach/segdepth")
    predict, to_label = segdepth.predict, segdepth.class_to_label
    monkeypatch.setattr(segdepth, "predict", lambda net, rgb, batch=256: (lambda c, d: (c, d * 1.01))(*predict(net, rgb)))
    assert validity.fingerprint_distance(validity.run_probe(family)["values"], COMMITTED[family.id]["values"]) > 5 * validity.RTOL
    monkeypatch.setattr(segdepth, "predict", predict)
    monkeypatch.setattr(segdepth, "class_to_label", lambda c: to_label(np.where(np.asarray(c) == 2, 3, c)))
    assert validity.fingerprint_distance(validity.run_probe(family)["values"], COMMITTED[family.id]["values"]) > 10 * validity.RTOL


def test_the_stand_in_for_predicted_images_is_fixed_and_shaped_as_the_networks():
    """The downstream probes' `probe_predictions`: `predict_views`' shapes and types, the same twice,
    near the camera's images but not them (so the predicted-image code paths see other images)."""
    import numpy as np

    from vgpl_edu.experiments import approach

    ctx = approach.probe_context()
    labels, depth = approach.probe_predictions(ctx)
    again = approach.probe_predictions(ctx)
    truth, true_depth = ctx.image_table("semantic"), ctx.image_table("depth")
    assert labels.dtype == np.uint8 and depth.dtype == np.float32 and labels.shape == depth.shape == truth.shape
    assert np.array_equal(labels, again[0]) and np.array_equal(depth, again[1])
    assert 0.8 < (labels == np.roll(truth, 1, axis=2)).mean() < 0.95  # a tenth dropped (some were background)
    assert np.allclose(depth, np.clip(true_depth, 0, 10.0), rtol=0.3) and not np.array_equal(depth, true_depth)


@pytest.mark.parametrize("family", PROBES, ids=[f.id for f in FAMILIES])
def test_each_probe_is_fast_and_gives_its_committed_fingerprint(family):
    """The code computes what trained the shipped models (within the tolerance: another CPU
    differs in the last bits), and a probe takes at most 10 s."""
    record = validity.run_probe(family)
    assert record["seconds"] <= 10, f"{family.id}: the probe took {record['seconds']} s"
    dist = validity.fingerprint_distance(record["values"], COMMITTED[family.id]["values"])
    assert dist <= validity.RTOL, f"{family.id} computes something else than its shipped models' code ({dist:.3g})"


def _wider_gamma(original, reward, done, gamma, *args, **kwargs):
    return original(reward, done, gamma * 0.9, *args, **kwargs)


def test_a_changed_constant_in_one_update_moves_that_family_only(monkeypatch):
    """Eq. 3.2's discount, edited in `hiem.extrinsic_target`: HIEM's fingerprint moves far past the
    tolerance; families that never call it (HIEM's proxy and flat DQN in chapter 3, the grid world,
    chapter 4, 5.4.2 and 6.1) keep theirs exactly."""
    from vgpl_edu.agents import hiem

    others = ("hiem/proxy", "hiem/DQN", "goalgrid/hrl-grg", "grg/low", "approach/e", "vln/follower")
    # the others' fingerprints on this machine before the edit: a record made on another CPU differs in its
    # last digits (within the tolerance; `probe_tolerance.json`), so "exactly" is judged here, on one machine
    before = {other: validity.run_probe(families.by_id(other))["values"] for other in others}
    monkeypatch.setattr(hiem, "extrinsic_target", functools.partial(_wider_gamma, hiem.extrinsic_target))
    moved = validity.run_probe(families.by_id("hiem/HIEM"))["values"]
    assert validity.fingerprint_distance(moved, COMMITTED["hiem/HIEM"]["values"]) > 100 * validity.RTOL
    for other in others:
        assert validity.run_probe(families.by_id(other))["values"] == before[other], other


def _copy_package(tmp_path: Path) -> Path:
    """The package in tmp_path/vgpl_edu with the checkout's data (a link), for editing its source."""
    shutil.copytree(ROOT / "vgpl_edu", tmp_path / "vgpl_edu", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy2(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")  # a checkout's layout (`vgpl_edu.paths`)
    (tmp_path / "data").mkdir()
    for part in (ROOT / "data").iterdir():
        if part.name != "checkpoints":  # a cache of its own: what the run writes shows there
            (tmp_path / "data" / part.name).symlink_to(part)
    return tmp_path


def _validity(where: Path, env: dict | None = None) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(where), "VGPL_QUIET": "1", **(env or {})}
    return subprocess.run([sys.executable, "-m", "vgpl_edu", "validity"], cwd=where, env=env,
                          capture_output=True, text=True, timeout=900)


def test_a_comment_added_to_every_module_keeps_every_shipped_model_valid(tmp_path):
    """A comment line and a changed docstring in every module of the package: `validity` finds
    every shipped model valid from the parsed source alone (no probe runs, seconds)."""
    where = _copy_package(tmp_path)
    for path in sorted((where / "vgpl_edu").rglob("*.py")):
        text = path.read_text()
        text = text.replace('"""', '"""An edited docstring. ', 1) if text.startswith('"""') else text
        path.write_text(text + "\n# a comment a learner added\n")
    run = _validity(where)
    assert run.returncode == 0, run.stdout + run.stderr
    assert " 0 stale" in run.stdout and " stale  (" not in run.stdout
    assert not (where / "data" / "checkpoints" / "probes").exists()  # no probe ran


@pytest.mark.paper
def test_on_another_cpu_every_shipped_model_stays_valid(tmp_path):
    """A stand-in for a learner's laptop: ATen's generic CPU kernels, and a statement added to a module
    every trainer imports (so every family's probe runs, about a minute): `validity` still finds every
    shipped model valid (no probe is chaotic: docs/ARCHITECTURE.md, Validity)."""
    where = _copy_package(tmp_path)
    with open(where / "vgpl_edu" / "utils" / "threads.py", "a") as f:
        f.write("\n_A_STATEMENT_THAT_COMPUTES_NOTHING = 0\n")
    run = _validity(where, {"ATEN_CPU_CAPABILITY": "default", "ONEDNN_MAX_CPU_ISA": "SSE41",
                            "MKL_ENABLE_INSTRUCTIONS": "SSE4_2"})
    assert run.returncode == 0, run.stdout + run.stderr
    assert len(list((where / "data" / "checkpoints" / "probes").glob("*.json"))) == len(FAMILIES)  # every probe ran


@pytest.mark.paper
def test_an_edit_of_an_update_in_the_source_stales_that_family_only(tmp_path):
    """The learner's experience: edit the discount in `extrinsic_target`'s source (Eq. 3.2, in
    agents.common: HIEM and Option-Critic compute it); `validity` runs the probes whose source
    changed and reports chapter 3's families stale, every other family valid (minutes: most
    families import agents.common and re-probe)."""
    where = _copy_package(tmp_path)
    path = where / "vgpl_edu" / "agents" / "common.py"
    text = path.read_text()
    start = text.index("def extrinsic_target(")
    body = text[start:text.index("\ndef ", start + 1)]
    assert "gamma" in body
    path.write_text(text.replace(body, body.replace("gamma *", "0.9 * gamma *", 1)))
    run = _validity(where)
    stale = {line.split()[0] for line in run.stdout.splitlines() if " 0 stale" not in line and "stale" in line}
    assert run.returncode == 1 and stale and all(s.startswith("hiem/") for s in stale), run.stdout


def test_the_segmentation_network_trains_once_before_chapter_3s_workers(tmp_path, monkeypatch):
    """`hiem.train_missing` with `-predicted` methods: chapter 4's network is looked up (trained if
    missing) here, before any job goes to the workers, not by each of them."""
    from vgpl_edu.experiments import approach, hiem

    calls: list[str] = []
    monkeypatch.setattr(hiem.CHAPTER, "checkpoints", tmp_path / "checkpoints")
    monkeypatch.setattr(hiem.CHAPTER, "shipped", tmp_path / "models")
    monkeypatch.setattr(approach, "segdepth_entry", lambda budget: calls.append(f"segdepth {budget}"))
    monkeypatch.setattr(hiem.CHAPTER, "run_jobs",
                        lambda fn, jobs, desc, options=None: calls.append(f"{desc}: {len(jobs)}"))
    hiem.train_missing(["HIEM-predicted", "DQN"], [hiem.HOUSE_3_1], "smoke", (1,))
    assert calls == ["segdepth smoke", "proxy pre-trainings: 1", "trainings: 2"]
    calls.clear()
    hiem.train_missing(["HIEM", "DQN"], [hiem.HOUSE_3_1], "smoke", (1,))  # no predicted images: not needed
    assert calls == ["proxy pre-trainings: 1", "trainings: 2"]


def _toy_probe(key: str) -> tuple[dict, dict]:
    return {}, {"key": len(key)}


def test_a_chapters_families_are_one_per_key_and_reject_an_unknown_one():
    fams = validity.ChapterFamilies("toy", ("a", "bb"), _toy_probe)
    assert [f.id for f in fams.all()] == ["toy/a", "toy/bb"] and fams("bb").run() == ({}, {"key": 2})
    with pytest.raises(ValueError, match="unknown toy model 'c'; known: a, bb"):
        fams("c")
