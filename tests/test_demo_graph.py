"""Section 6.2's experiment (`reproduce demo-graph`) at smoke: one model (perception modules and
graphs) per (task, training seed), shipped and re-tested from the shipped files alone."""
from __future__ import annotations

import json

import pytest

import vgpl_edu.utils.checkpoint as checkpoint
from vgpl_edu.experiments import RunOptions, reproduce
from vgpl_edu.experiments import demo_graph as exp
from vgpl_edu.experiments.base import find_claim
from vgpl_edu.utils.stats import DOES_NOT_HOLD, HOLDS, NOT_SEPARATED


def test_training_seeds_render_their_own_demonstrations():
    a, b = exp.train_demo_seeds(1, 100), exp.train_demo_seeds(5, 100)
    held = range(exp.HELD_OUT_SEED, exp.HELD_OUT_SEED + 20)
    assert not set(a) & set(b) and not (set(a) | set(b)) & set(held)
    assert exp.model_config("salad", "paper", 1) != exp.model_config("salad", "paper", 5)
    assert exp.DemoGraphScale.at("paper").train_seeds == (1, 5, 13, 45, 99)
    with pytest.raises(ValueError, match="at most"):
        exp.train_demo_seeds(0, exp.TRAIN_DEMO_STRIDE)
    with pytest.raises(ValueError, match="unknown task 'soup'"):
        exp.trained("soup", "smoke")


def test_claims_compare_the_seeds_replay_as_a_reference_the_ablations_paired():
    def row(method, setting, sr):
        r = {"part": "policy", "task": "salad", "method": method, "scenario": setting, "episodes": 30}
        return r | ({"SR": sr} if method == "replay" else {"SR": sum(sr) / len(sr), "SR_seeds": sr})
    rows = []
    for setting in exp.SETTINGS:
        home = setting == exp.SETTINGS[0]
        rows += [row("replay", setting, 1.0 if home else 0.0), row("graph policy", setting, [0.97, 1.0, 0.97]),
                 row("graph policy, random ties", setting, [0.1, 0.07, 0.1]),
                 row("graph policy (true positions)", setting, [0.97, 1.0, 0.97])]
    found = exp.DEMO_GRAPH.claims({"rows": rows})
    get = lambda a, b, s: find_claim(found, exp.claim_id(a, b, "salad", s))  # noqa: E731
    away = get("graph policy", "replay", "new layout")
    assert away["verdict"] == HOLDS and away["effect"] == pytest.approx(0.98, abs=1e-3) and away["effect_ci"][0] > 0
    home = get("replay", "graph policy", exp.SETTINGS[0])  # 0.98 against 1.0 over 30 episodes: not separated
    assert home["verdict"] == NOT_SEPARATED and home["effect"] == pytest.approx(0.02, abs=1e-3)
    assert home["effect_ci"][0] <= 0 < home["effect_ci"][1]  # a rate's interval ends at 1.0
    assert get("graph policy", "graph policy, random ties", "other hand")["verdict"] == HOLDS
    same = get("graph policy (true positions)", "graph policy", "new layout")  # identical seeds, paired
    assert same["verdict"] == NOT_SEPARATED and same["effect"] == 0


@pytest.mark.slow
def test_demo_graph_at_smoke_ships_and_retests_from_the_shipped_models(tmp_path, monkeypatch):
    monkeypatch.setattr(checkpoint, "CHECKPOINTS_DIR", tmp_path / "checkpoints")
    monkeypatch.setattr(checkpoint, "SHIPPED_DIR", tmp_path / "models")
    result = reproduce("demo-graph", "smoke", tmp_path / "a", RunOptions(seeds=(1, 2)), ship=True)
    shipped = tmp_path / "models" / "demo_graph" / "smoke"
    assert sorted(p.name for p in shipped.glob("*.pt")) == ["salad-seed1.pt", "salad-seed2.pt",
                                                            "stacking-seed1.pt", "stacking-seed2.pt"]
    assert result["provenance"]["models"] == "shipped" and result["provenance"]["seeds"] == [1, 2]
    # from the shipped files alone, in an empty cache: the same rows, nothing trained or rendered for training
    monkeypatch.setattr(exp.CHAPTER, "checkpoints", tmp_path / "empty")
    again = reproduce("demo-graph", "smoke", tmp_path / "b", RunOptions(seeds=(1, 2), models="shipped"))
    assert again["rows"] == result["rows"] and not (tmp_path / "empty").exists()
    assert json.loads((tmp_path / "b" / "demo-graph.json").read_text())["rows"] == result["rows"]

    rows = result["rows"]
    policy = {(r["task"], r["method"], r["scenario"]): r for r in rows if r["part"] == "policy"}
    assert set(policy) == {(t, m, s) for t in exp.TASKS for m in exp.METHODS for s in exp.SETTINGS}
    for (task, method, setting), r in policy.items():
        assert r["episodes"] == exp.DemoGraphScale.at("smoke").episodes
        if method == "replay":  # learns nothing: one run per world, no seeds
            assert "n_seeds" not in r and "SR_ci" not in r
            continue
        assert r["n_seeds"] == 2 and len(r["SR_seeds"]) == 2 and r["SR_ci"][0] <= r["SR"] <= r["SR_ci"][1]
        assert r["SR"] == pytest.approx(sum(r["SR_seeds"]) / 2, abs=1e-3) and r["train_seconds"] > 0
        assert ("localisation_error" in r) == (method != "graph policy (true positions)")
    for r in rows:
        if r["part"] in ("perception", "graph"):
            assert r["n_seeds"] == 2
            key = "quads" if r["part"] == "perception" else "recall"
            assert len(r[f"{key}_seeds"]) == 2 and 0 <= r[key] <= 1
    assert {(r["task"], r["against"]) for r in rows if r["part"] == "graph"} == {
        (t, a) for t in exp.TASKS for a in ("ground-truth quads", "true order")}
    assert result["train_demo_seeds"] == {"1": [200_000, 200_005], "2": [300_000, 300_005]}

    # the shipped model holds what the policy follows: the same graph as the one tested
    model = exp.trained("salad", "smoke", 2)
    graph_row = next(r for r in rows if r["part"] == "graph" and r["task"] == "salad" and r["against"] == "true order")
    assert model.graph.number_of_edges() == graph_row["edges_seeds"][1]
    found = exp.DEMO_GRAPH.claims(result)
    assert {c["verdict"] for c in found} <= {HOLDS, NOT_SEPARATED, DOES_NOT_HOLD}
    assert len({c["id"] for c in found}) == len(found) == len(exp.TASKS) * (3 + 1 + 4 + 4)  # per task and setting
    for t in exp.TASKS:  # the section's claim: in every setting away from the demonstration, the dissertation's word
        for s in exp.AWAY:
            c = find_claim(found, exp.claim_id("graph policy", "replay", t, s))
            assert (c["task"], c["scenario"], c["table"], c["dissertation"]) == (t, s, "demo-graph", HOLDS)
            assert c["claim"] == "graph policy: higher SR than replay away from the demonstration"
    assert exp.claim_id("graph policy, random ties", "replay", "salad", "new layout, other hand") == \
        "demo-graph/sr_above/graph-policy-random-ties/replay/salad/new-layout-other-hand"
    assert all({"effect", "effect_ci"} <= set(c) for c in found)
    text = exp.DEMO_GRAPH.format(result)
    assert "Claims, from the per-seed values" in text and "replay" in text and "bootstrap" not in text
    assert "(2 seeds" in text  # two seeds print their range, not an interval
