"""Chapter 4's experiments at smoke: the tables' rows, the fixed test list, the claims' logic."""
import json

import pytest

from vgpl_edu.experiments import RunOptions, approach as A, reproduce
from vgpl_edu.experiments.base import find_claim
from vgpl_edu.utils import stats
from vgpl_edu.world.catalog import CATEGORY_NAMES


@pytest.fixture(scope="module")
def one_process():
    return RunOptions(workers=1)  # one process: its caches (houses, predicted images) serve every table


def test_settings_are_disjoint_where_they_should_be():
    s1_trained, s1_new = A.setting_tasks("s1", "trained", "paper"), A.setting_tasks("s1", "new", "paper")
    assert len(s1_trained[0][1]) == 6 and len(s1_new[0][1]) == 5
    assert not set(s1_trained[0][1]) & set(s1_new[0][1])  # new objects are new
    s2_trained, s2_new = A.setting_tasks("s2", "trained", "paper"), A.setting_tasks("s2", "new", "paper")
    assert [h for h, _ in s2_trained] == list(A.S2_TRAIN) and [h for h, _ in s2_new] == list(A.S2_NEW)
    assert all(len(t) == 6 for _, t in s2_trained + s2_new)
    seg_houses = set(A.SEG_TRAIN_HOUSES) | set(A.SEG_HELD_OUT)
    assert not seg_houses & {A.S1_HOUSE, *A.S2_TRAIN, *A.S2_NEW}  # the network never saw a policy house
    with pytest.raises(ValueError, match="setting"):
        A.setting_tasks("s3", "trained")
    tasks = {st: {c: A.setting_tasks(st, c, "paper") for c in A.CONDITIONS} for st in A.SETTINGS}
    assert A.test_episodes(tasks, 100) == {("s1", "trained"): 600, ("s1", "new"): 500, ("s2", "trained"): 2400,
                                           ("s2", "new"): 2400}  # the test episodes behind each seed's success rate


def test_test_list_is_fixed():
    tasks = A.setting_tasks("s1", "new", "smoke")
    first, again = A.test_tasks(tasks, 5), A.test_tasks(tasks, 5)
    assert first == again and len(first) == 5 * len(tasks[0][1])
    ctx = A.house_context(A.S1_HOUSE)
    assert all(ctx.table.areas[t["start"], CATEGORY_NAMES.index(t["target"]) + 3] > 0 for t in first)


def test_growth_and_claims_logic():
    assert A.growth([1.0, 2, 2, 2, 2, 2, 2, 2, 3.0]) == pytest.approx(2.0)
    episodes = {(st, c): 600 for st in A.SETTINGS for c in A.CONDITIONS}

    def row(method, setting, drops, trained):
        return {"method": method, "setting": setting, **{f"drop_{k}x_seeds": drops for k in A.KS},
                **{f"trained_{k}x_seeds": trained for k in A.KS}}

    rows = [row("d", "s1", [0.0, 0.05, 0.1], [0.50, 0.55, 0.60]),
            row("b-gt", "s1", [0.3, 0.4, 0.5], [0.80, 0.85, 0.90])]
    found = A.drop_claims(rows, episodes)
    assert len({c["id"] for c in found}) == len(found) == 2 * len(A.KS)  # d vs b-gt only: each k, two kinds
    drops = find_claim(found, "table4.1/drops_less/d/b-gt/s1/1x")
    assert drops["verdict"] == "holds" and drops["effect"] == pytest.approx(-0.35) and drops["effect_ci"][1] < 0
    assert find_claim(found, "table4.1/trained_above/b-gt/d/s1/1x")["verdict"] == "holds"
    assert find_claim(found, "table4.1/trained_above/b-gt/d/s1/1x")["table"] == "table4.1"
    with pytest.raises(KeyError, match="no claim"):  # e) and b-pred have no rows: no claim on them
        find_claim(found, "table4.1/drops_less/e/b-pred/s1/1x")
    # the baseline gate: a) random as good on trained objects as b-gt (and above d): neither learned, nothing is beaten
    gated = A.drop_claims(rows + [row("a", "s1", [0.0, 0.0, 0.01], [0.80, 0.86, 0.90])], episodes)
    assert {c["verdict"] for c in gated} == {"baseline did not learn"}
    assert [c["effect"] for c in gated] == [c["effect"] for c in found]  # the effect stays what it is
    # a) random far below both: the gate lets the comparisons through as they are
    assert A.drop_claims(rows + [row("a", "s1", [0.0, 0.0, 0.0], [0.01, 0.02, 0.01])], episodes) == found
    one_seed = A.drop_claims([row("d", "s1", [0.0], [0.5]), row("b-gt", "s1", [0.4], [0.9])], episodes)
    assert {c["verdict"] for c in one_seed} == {"not separated at this budget"}  # one seed: no interval, no verdict
    assert all(c["effect_ci"] is None for c in one_seed)  # undefined, kept as null (a claim equals itself recomputed)

    blocked = [{"method": A.BLOCKED, "setting": "s2", "drop_5x_seeds": [0.2, 0.25, 0.3]}]
    e_rows = [{"method": "e", "setting": "s2", "drop_5x_seeds": [0.0, 0.1, 0.25]}]
    assert [(c["id"], c["verdict"]) for c in A.blocked_claims(blocked, e_rows)] == [
        ("table4.3/drops_more/b-pred-blocked/e/s2/5x", "not separated at this budget")]
    assert A.TABLE_4_3.claims({"rows": blocked, "e_rows": e_rows}) == A.blocked_claims(blocked, e_rows)
    assert A.TABLE_4_3.claims({"rows": blocked}, e_rows=e_rows) == A.blocked_claims(blocked, e_rows)
    with pytest.raises(ValueError, match="e_rows"):
        A.TABLE_4_3.claims({"rows": blocked})

    # Table 4.4: the same models tested twice, so paired by seed: a shift that costs each seed 0.15 holds, though
    # the seeds' spread (0.2) leaves the unpaired intervals overlapping
    shifted = [{"method": "e", "setting": "s1", "domain": d, "within_5x_new_seeds": new, "within_5x_trained_seeds": tr}
               for d, new, tr in (("rendered", [0.5, 0.7, 0.9], [0.80, 0.85, 0.90]),
                                  ("shifted", [0.35, 0.55, 0.75], [0.55, 0.75, 0.95]),
                                  ("shifted+0.3m", [0.7, 0.86, 0.95], [0.80, 0.85, 0.90]))]
    result = {"rows": shifted, "scale": {"tests": 100},
              "settings": {"s1": {"trained": [[0, ["t"] * 6]], "new": [[0, ["n"] * 5]]}}}
    assert A.result_episodes(result) == {("s1", "trained"): 600, ("s1", "new"): 500}
    found = A.TABLE_4_4.claims(result)
    costs = find_claim(found, "table4.4/shift_costs/e/s1/shifted/5x")
    assert costs["verdict"] == "holds" and costs["effect"] == pytest.approx(0.15)
    assert stats.compare([0.5, 0.7, 0.9], [0.35, 0.55, 0.75], trials=500).verdict == "not separated at this budget"
    assert find_claim(found, "table4.4/new_below_trained/e/s1/shifted/5x")["verdict"] == "holds"
    assert find_claim(found, "table4.4/new_below_trained/e/s1/shifted+0.3m/5x")["verdict"] == "not separated at this budget"
    assert find_claim(found, "table4.4/shift_costs/e/s1/shifted+0.3m/5x")["verdict"] == "not separated at this budget"
    assert len(found) == 4  # s2 has no rows: no claim
    with pytest.raises(ValueError, match="test lists"):  # a success rate's test episodes come from the result
        A.TABLE_4_4.claims({"rows": shifted})

    curve = [1.0, 1, 1, 1, 1, 1, 1, 1]  # Figure 4.8: paired by house, growth (f(9) - f(1)) / f(1)
    houses = {f"house{h}": {"depth": curve + [3.0 + h / 10], "pixel": curve + [1.5 + h / 10]} for h in range(3)}
    fig = A.distance_claim({"houses": houses})
    assert fig["verdict"] == "holds" and fig["effect"] == pytest.approx(1.5)
    assert fig["depth_growth"] == pytest.approx(2.1)


def test_the_views_cache_computes_once_per_key(tmp_path, monkeypatch):
    """A house's predicted views / pixel features are kept on disk under their key's digest: read back
    exactly (dtypes too), computed again for another key, never half written."""
    import numpy as np

    monkeypatch.setattr(A.CHAPTER, "checkpoints", tmp_path)
    calls = []

    def compute():
        calls.append(1)
        return np.arange(6, dtype=np.uint8).reshape(2, 3), np.linspace(0, 1, 4, dtype=np.float32)

    key = {"segdepth": {"net": 1}, "house": 7, "domain": "rendered", "step": 0.2}
    first, again = A.cached_views("predicted", key, compute), A.cached_views("predicted", key, compute)
    assert len(calls) == 1 and all(a.dtype == b.dtype and np.array_equal(a, b) for a, b in zip(first, again))
    A.cached_views("predicted", {**key, "segdepth": {"net": 2}}, compute)
    assert len(calls) == 2 and len(list((tmp_path / "views").glob("predicted-house7-rendered-*.npz"))) == 2
    assert not list((tmp_path / "views").glob(".*"))  # no temporary file left


@pytest.mark.slow
def test_tables_at_smoke(tmp_path, one_process):
    r41 = reproduce("table4.1", "smoke", out_dir=tmp_path, options=one_process)
    rows = {(r["method"], r["setting"]): r for r in r41["rows"]}
    assert set(rows) == {(m, st) for m in A.METHODS for st in A.SETTINGS}
    row = rows[("e", "s2")]
    for k in A.KS:
        assert row[f"drop_{k}x"] == pytest.approx(row[f"trained_{k}x"] - row[f"new_{k}x"], abs=1e-3)
        assert 0 <= row[f"trained_{k}x"] <= 1 and len(row[f"drop_{k}x_seeds"]) == 1
    assert r41["segdepth"]["held_out"]["mIoU"] > 0 and r41["claims"] == A.TABLE_4_1.claims(r41)
    assert all({"effect", "effect_ci"} <= set(c) and c["verdict"] in stats.VERDICTS for c in r41["claims"])
    assert row["trained_5x_ci"] is None and "(1 seed)" in A.format_result(r41)  # one seed: no interval
    assert len({c["id"] for c in r41["claims"]}) == len(r41["claims"]) == 6 * len(A.KS) * len(A.SETTINGS)
    assert (tmp_path / "table4.1.json").exists()
    r42 = reproduce("table4.2", "smoke", out_dir=tmp_path, options=one_process)  # the same tests, from their cache
    assert {"steps_trained", "steps_new", "minimal_trained"} <= set(r42["rows"][0])
    r43 = reproduce("table4.3", "smoke", out_dir=tmp_path, options=one_process)
    assert [r["method"] for r in r43["rows"]] == [A.BLOCKED] * 2
    assert [c["id"] for c in r43["claims"]] == [f"table4.3/drops_more/{A.BLOCKED}/e/{st}/5x" for st in A.SETTINGS]
    assert [r["method"] for r in r43["e_rows"]] == ["e"] * 2 and r43["claims"] == A.TABLE_4_3.claims(r43)
    e41 = [r for r in r41["rows"] if r["method"] == "e"]  # e)'s rows: the same tests as Table 4.1's
    assert json.dumps(r43["e_rows"]) == json.dumps(e41)  # as text: a NaN (no success to average) is not equal to itself
    assert A.TABLE_4_3.claims(r43, e_rows=e41) == r43["claims"]
    assert "still drops more" in A.format_result(r43)
    assert "still drops more" in A.format_result({k: v for k, v in r43.items() if k != "e_rows"})  # an older JSON
    r48 = reproduce("fig4.8", "smoke", out_dir=tmp_path, options=one_process)
    house = next(iter(r48["houses"].values()))
    assert house["distance_steps"][:3] == [1, 2, 3] and len(house["depth"]) == len(house["pixel"]) == 20
    assert r48["claim"]["verdict"] in ("holds", "not separated at this budget", "does not hold")
    assert find_claim(A.FIG_4_8.claims(r48), "fig4.8/grows_more/depth/pixel") == r48["claim"]
    assert r48["rows"][0]["depth_growth"] == r48["claim"]["depth_growth"]
    assert "depth" in A.format_result(r48)


@pytest.mark.slow
def test_table_4_4_at_smoke(tmp_path, one_process):
    r = reproduce("table4.4", "smoke", out_dir=tmp_path, options=one_process)
    assert {(x["setting"], x["domain"]) for x in r["rows"]} == {(st, d) for st in A.SETTINGS for d in A.DOMAINS}
    assert "SR_new" in r["rows"][0] and "shifted" in A.format_result(r)
    assert len(A.TABLE_4_4.claims(r)) == 2 * len(A.SETTINGS) * (len(A.DOMAINS) - 1) and "costs e)" in A.format_result(r)
    assert "claims" not in r  # Table 4.4's claims are computed from its rows, not kept
