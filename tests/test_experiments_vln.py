"""Table 6.1 (`vgpl_edu.experiments.vln`): the baselines, the follower learning to follow in a small
house, and the table at `smoke` with a --ship round trip from the shipped files alone."""
import numpy as np
import pytest

from vgpl_edu.agents import vln as agent_module
from vgpl_edu.envs import vln as world, vln_data
from vgpl_edu.experiments import RunOptions, reproduce
from vgpl_edu.experiments import vln as V
from vgpl_edu.experiments.base import find_claim
from vgpl_edu.utils.stats import BASELINE_DID_NOT_LEARN, DOES_NOT_HOLD, HOLDS, NOT_SEPARATED, against_reference
from conftest import model_sandbox


@pytest.fixture
def sandbox(tmp_path, monkeypatch):
    return model_sandbox(tmp_path, monkeypatch, V)


def test_the_baselines_bound_the_table():
    batch = V.test_batch("val_unseen", "smoke")
    best = agent_module.summarize(V.run_baseline("shortest path", batch, 5))
    assert best == {"SR": 1.0, "SPL": 1.0, "NE": 0.0, "OSR": 1.0}
    walk = V.run_baseline("random walk", batch, 5, seed=3)
    assert all(m["steps"] == 5 for m in walk)  # hops moves, then STOP
    assert agent_module.summarize(walk)["SR"] < 0.5
    assert V.run_baseline("random walk", batch, 5, seed=3) == walk  # seeded
    with pytest.raises(ValueError, match="shortest path"):
        V.run_baseline("oracle", batch, 5)


# The follower learning to follow instructions (held-out routes of one house) is tests/test_watch_it_learn.py's
# notebook 05 case.


def test_table_6_1_at_smoke_ships_and_retests_from_the_shipped_models(sandbox):
    result = reproduce("table6.1", "smoke", sandbox / "a", RunOptions(workers=1), ship=True)
    keys = {(r["method"], r["split"]) for r in result["rows"]}
    assert keys == {(m, s) for m in V.METHODS for s in V.SPLITS}
    for r in result["rows"]:
        assert 0 <= r["SPL"] <= r["SR"] <= r["OSR"] <= 1 and r["NE"] >= 0
        assert ("SR_ci" in r) == (r["method"] in V.LEARNED)
    best = [r for r in result["rows"] if r["method"] == "shortest path"]
    assert all(r["SR"] == 1.0 and r["NE"] == 0.0 for r in best)
    claims = V.TABLE_6_1.claims(result)  # judged on the rows; the JSON keeps those of its run
    assert claims == result["claims"] and len({c["id"] for c in claims}) == len(claims) == 2 + 2 * len(V.LEARNED)
    assert all({"verdict", "effect", "effect_ci"} <= set(c) for c in claims)
    for c in claims:  # one seed: no interval, so nothing is separated and no baseline is shown to learn
        assert c["effect_ci"] is None and c["verdict"] in (NOT_SEPARATED, BASELINE_DID_NOT_LEARN), c
    assert find_claim(claims, "table6.1/drops_less/hierarchical/follower")["verdict"] == BASELINE_DID_NOT_LEARN
    assert all(r["SR_ci"] is None for r in result["rows"] if r["method"] in V.LEARNED)  # smoke: one seed
    drop = find_claim(claims, "table6.1/drops_less/hierarchical/follower")
    assert drop["claim"] == "the hierarchical model's SR drops less from seen to unseen houses than the follower's"
    floor = next(r["SR"] for r in result["rows"] if r["method"] == "random walk" and r["split"] == "val unseen")
    above = find_claim(claims, "table6.1/above_random_walk/hierarchical_no_extra_data")
    assert above["random_walk_sr"] == floor and above["claim"].startswith("hierarchical, no extra data: ")
    assert len(list((sandbox / "models" / "vln" / "smoke").glob("*.pt"))) == len(V.LEARNED)
    again = reproduce("table6.1", "smoke", sandbox / "b", RunOptions(workers=1, models="shipped"))
    assert again["rows"] == result["rows"]
    text = V.TABLE_6_1.format(result)
    assert "hierarchical" in text and f"- {drop['claim']}: {drop['verdict']}" in text


def _rows(sr: dict, episodes: int = 360) -> list[dict]:
    """Table 6.1's rows from per-seed SR {(method, split): values}, the baselines at one value."""
    rows = []
    for (m, split), values in sr.items():
        if m in V.LEARNED:
            rows.append({"method": m, "split": split, "SR": float(np.mean(values)), "SR_seeds": values,
                         "episodes": episodes})
        else:
            rows.append({"method": m, "split": split, "SR": values, "episodes": episodes})
    return rows


def test_claims_compare_the_seeds_and_gate_on_the_random_walk():
    sr = {("shortest path", s): 1.0 for s in V.SPLITS} | {("random walk", s): 0.02 for s in V.SPLITS}
    sr |= {("follower", "val seen"): [0.02, 0.03, 0.01], ("follower", "val unseen"): [0.02, 0.02, 0.03],
           ("hierarchical", "val seen"): [0.50, 0.52, 0.49], ("hierarchical", "val unseen"): [0.40, 0.41, 0.39],
           ("hierarchical, no extra data", "val seen"): [0.30, 0.31, 0.29],
           ("hierarchical, no extra data", "val unseen"): [0.20, 0.22, 0.21]}
    claims = V.TABLE_6_1.claims({"rows": _rows(sr)})
    get = lambda cid: find_claim(claims, f"table6.1/{cid}")  # noqa: E731
    # the follower is at the random walk's success: beating its drop shows nothing
    assert get("drops_less/hierarchical/follower")["verdict"] == BASELINE_DID_NOT_LEARN
    assert get("above_random_walk/follower")["verdict"] == NOT_SEPARATED
    extra = get("extra_data_raises_unseen_sr/hierarchical")
    assert extra["verdict"] == HOLDS and extra["effect"] == pytest.approx(0.19, abs=1e-4)
    assert extra["effect_ci"][0] > 0
    drop = get("drops_to_unseen/hierarchical")  # paired: the same models on both splits
    assert drop["verdict"] == HOLDS and drop["effect"] == pytest.approx(0.1033, abs=1e-4)
    walk = get("above_random_walk/hierarchical")
    assert walk["verdict"] == HOLDS and walk["random_walk_sr"] == 0.02 and walk["effect"] == pytest.approx(0.38)
    # the hierarchical model drops more than a follower that learned: "does not hold", not "holds"
    sr |= {("follower", "val seen"): [0.40, 0.41, 0.42], ("follower", "val unseen"): [0.40, 0.41, 0.42]}
    assert find_claim(V.TABLE_6_1.claims({"rows": _rows(sr)}),
                      "table6.1/drops_less/hierarchical/follower")["verdict"] == DOES_NOT_HOLD


def test_against_reference_is_the_seeds_interval_against_one_value():
    c = against_reference([0.5, 0.52, 0.49], 0.02, trials=360)
    assert c.verdict == HOLDS and c.effect == pytest.approx(0.4833, abs=1e-4) and c.effect_ci[0] > 0
    assert against_reference([0.01, 0.02], 0.5, trials=360).verdict == DOES_NOT_HOLD
    assert against_reference([0.01, 0.02], 0.5, higher_is_better=False, trials=360).verdict == HOLDS
    one = against_reference([0.9, None], 0.1)
    assert one.verdict == NOT_SEPARATED and one.effect == pytest.approx(0.8)
    assert one.as_dict() == {"verdict": NOT_SEPARATED, "effect": 0.8, "effect_ci": None}


def test_the_methods_are_flags_of_one_config():
    follower, hier, ablation = (V.agent_config(m, "smoke", 5) for m in V.LEARNED)
    assert (follower.model, hier.model, ablation.model) == ("follower", "hierarchical", "hierarchical")
    assert hier.extra_low_level and not ablation.extra_low_level and hier.seed == 5
    assert V.model_name("hierarchical, no extra data", 5) == "hierarchical_no_extra_data-seed5"
    with pytest.raises(ValueError, match="method"):
        V.agent_config("speaker", "smoke", 1)
    assert set(V.data_fingerprint("smoke")) == {"train.json", "objects.json", "vocab.json"}
    assert np.isfinite(V.random_walk_hops("smoke"))


def test_plot_route_and_the_word_attention_map():
    import matplotlib

    matplotlib.use("Agg")
    from vgpl_edu.plotting import plot_route, plot_word_attention

    route = vln_data.load_dataset("smoke")["train"][0]
    graph = world.nav_graph(route.house)
    fig, ax = plot_route(graph, route, trajectory=route.path[:2], instruction=1)
    drawn = {line.get_label(): line.get_xydata() for line in ax.get_lines() if not line.get_label().startswith("_")}
    assert len(drawn[f"route ({len(route.path) - 1} steps)"]) == len(route.path)
    assert len(drawn["agent (1 steps)"]) == 2 and route.instructions[1][:20] in ax.get_title().replace("\n", " ")
    fig2, ax2 = plot_word_attention(["turn", "left", "stop"], np.full((4, 5), 0.2), steps=list("abcd"))
    assert ax2.images[0].get_array().shape == (4, 3)  # the padding columns cut
    fig.canvas.draw()
