"""Chapter 7's trade-off table: Spearman's rho by hand, the sources' cells in the committed results,
`reproduce tradeoff` at smoke, a missing source skipped, the plot."""
from __future__ import annotations

import json
import math
import shutil

import matplotlib
import numpy as np
import pytest

from vgpl_edu import experiments
from vgpl_edu.experiments import committed_path, reproduce
from vgpl_edu.experiments import tradeoff as T
from vgpl_edu.utils.stats import DOES_NOT_HOLD, HOLDS, NOT_SEPARATED

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def smoke_result(tmp_path_factory):
    return reproduce("tradeoff", "smoke", tmp_path_factory.mktemp("tradeoff"))


def test_average_ranks_share_ties():
    assert T.average_ranks([3, 1, 2, 2]).tolist() == [4, 1, 2.5, 2.5]
    assert T.average_ranks([[5, 5, 5], [1, 3, 2]]).tolist() == [[2, 2, 2], [1, 3, 2]]


def test_spearman_by_hand():
    # ranks x (1, 2.5, 2.5, 4), y (1, 3, 2, 4): centred products 2.25 + 0 + 0 + 2.25 over sqrt(4.5 * 5)
    assert T.spearman([1, 2, 2, 3], [1, 3, 2, 4]) == pytest.approx(4.5 / math.sqrt(22.5))
    assert T.spearman([1, 2, 3, 4, 5], [10, 8, 6, 4, 2]) == pytest.approx(-1.0)
    assert T.spearman([1, 2, 3, 4], [1, 8, 27, 64]) == pytest.approx(1.0)  # ranks only: any increasing map
    assert math.isnan(T.spearman([1, 1, 1], [1, 2, 3]))  # no spread, no correlation
    batch = T.spearman([[1, 2, 2, 3], [1, 2, 3, 4]], [[1, 3, 2, 4], [4, 3, 2, 1]])
    assert batch == pytest.approx([4.5 / math.sqrt(22.5), -1.0])


def _agents(x, y, noise=0.001):
    return [{"optimality": a, "optimality_seeds": [a - noise, a, a + noise],
             "generalizability": b, "generalizability_seeds": [b + noise, b, b - noise]} for a, b in zip(x, y)]


def test_rank_correlation_verdicts():
    x = np.linspace(0.1, 0.9, 12)
    assert T.rank_correlation(_agents(x, 1 - x))["verdict"] == HOLDS  # the more optimal, the less general
    assert T.rank_correlation(_agents(x, x))["verdict"] == DOES_NOT_HOLD
    flat = T.rank_correlation(_agents(x, np.random.default_rng(0).permutation(x)))
    assert flat["verdict"] == NOT_SEPARATED and flat["rho_ci"][0] < 0 < flat["rho_ci"][1]
    two = T.rank_correlation(_agents(x[:2], x[:2]))
    assert two["rho"] is None and two["verdict"] is None and "too few" in two["note"]


def test_every_source_cell_exists_in_the_committed_results():
    for s in T.SOURCES:
        path = committed_path(s.table, "paper")
        if not path.exists():
            assert s.table == "table6.1", f"{s.table} has no committed result"  # being built elsewhere
            continue
        result = json.loads(path.read_text())
        rows, notes, gate = T.agent_rows(s, result, gate=False)  # every candidate, the gate aside
        assert rows and not notes and not gate, (s.table, s.setting, notes)  # a committed table6.1 must match too
        assert s.methods is None or [r["method"] for r in rows] == list(s.methods)
        for r in rows:
            t = [x for x in result["rows"] if T._match(x, s.keys | s.trained) and x["method"] == r["method"]]
            u = [x for x in result["rows"] if T._match(x, s.keys | s.unseen) and x["method"] == r["method"]]
            assert len(t) == len(u) == 1
            assert r["optimality_seeds"] == t[0][f"{s.optimality}_seeds"]  # paired by training seed
            assert r["generalizability_seeds"] == u[0][f"{s.generalizability}_seeds"]
            assert len(r["optimality_seeds"]) == len(result["provenance"]["seeds"])


def test_the_gate_keeps_only_agents_above_random_in_the_committed_results():
    """The gate keeps an agent only where `compare` of its trained condition's SR with Random's holds, with
    the reason; chapter 5.4.2's agents get the verdict of that chapter's own gate (`grg_search.tables.above_random`,
    the gate of its claims) on the same cell, kept or dropped alike."""
    records = []
    for s in T.SOURCES:
        path = committed_path(s.table, "paper")
        if path.exists():
            rows, _, gate = T.agent_rows(s, json.loads(path.read_text()))
            assert [r["agent"] for r in rows] == [g["agent"] for g in gate if g["kept"]]
            records += gate
    assert records and all((g["verdict"] == HOLDS) == g["kept"] for g in records)
    assert all(g["reason"] and g["effect_ci"] is not None and g["trials"] > 0 for g in records)
    by = {(g["table"], g["agent"]): g for g in records}
    from vgpl_edu.experiments.grg_search.tables import above_random
    search = [s for s in T.SOURCES if s.chapter == "5.4.2" and committed_path(s.table, "paper").exists()]
    assert search
    for s in search:
        rows = json.loads(committed_path(s.table, "paper").read_text())["rows"]
        cell = s.keys | s.trained
        in_cell = {r["method"]: r for r in rows if all(r.get(k) == v for k, v in cell.items())}
        for method in s.methods:
            g = by[s.table, f"{method} [{s.setting}]"]
            assert g["verdict"] == above_random(in_cell[method], in_cell["Random"], "SR").verdict, g
            assert g["kept"] == (g["verdict"] == HOLDS) and (g["kept"] or "not shown to learn" in g["reason"]), g
    assert any(not g["kept"] for g in records)  # the committed tables have agents the gate drops
    assert by["table4.3", "b-pred-blocked [s1]"]["random"] == "a (table4.1)"  # Random from the same tests elsewhere
    assert by["table5.1", "DQN_FULL [grid]"]["random"] == "Random (table5.3)"
    assert by["table4.1", "e [s1]"]["trials"] == 600  # 100 starts x 6 trained targets


def test_an_agent_without_a_random_row_to_beat_is_not_kept(tmp_path, monkeypatch):
    result = json.loads(committed_path("table5.1", "paper").read_text())
    monkeypatch.setattr(experiments, "RESULTS_DIR", tmp_path)  # table5.3 (the grid's Random) is not there
    source = next(s for s in T.SOURCES if s.table == "table5.1")
    rows, notes, gate = T.agent_rows(source, result)
    assert not rows and not notes and len(gate) == 2
    assert all(not g["kept"] and g["verdict"] is None and "no Random row in table5.3" in g["reason"] for g in gate)


def test_reproduce_tradeoff_at_smoke_reads_the_paper_results(smoke_result, tmp_path):
    rows = smoke_result["rows"]
    assert len(rows) >= 20 and {r["chapter"] for r in rows} >= {"4", "5.4.1", "5.4.2"}
    assert not any(r["method"] in T.NOT_TRAINED for r in rows)
    gate = smoke_result["gate"]
    assert [g["agent"] for g in gate if g["kept"]] == [r["agent"] for r in rows]
    assert len(gate) > len(rows) and all("reason" in g and "verdict" in g for g in gate)
    for r in rows:
        for k in ("optimality", "generalizability", "gap"):
            lo, hi = r[f"{k}_ci"]
            assert lo - 1e-9 <= r[k] <= hi + 1e-9
    c = smoke_result["correlation"]
    assert c["agents"] == len(rows) and -1 <= c["rho_ci"][0] <= c["rho"] <= c["rho_ci"][1] <= 1
    assert c["verdict"] in (HOLDS, NOT_SEPARATED, DOES_NOT_HOLD)
    assert smoke_result["read_budget"] == "paper" and smoke_result["provenance"]["budget"] == "smoke"
    assert all(s["budget"] == "paper" for s in smoke_result["sources"])
    text = T.TRADEOFF.format(smoke_result)
    assert "Spearman's rho" in text and "left out:" in text and "table2.1" in text
    dropped = [g for g in gate if not g["kept"]]
    assert "dropped by the gate" in text and all(f"{g['agent']} ({g['table']}): " in text for g in dropped)


def test_a_missing_source_is_skipped_with_a_note(tmp_path, monkeypatch):
    shutil.copy(committed_path("table5.3", "paper"), tmp_path / "table5.3.json")
    monkeypatch.setattr(experiments, "RESULTS_DIR", tmp_path)
    rows, _, extra = T.TRADEOFF.run("paper")
    assert [r["method"] for r in rows] == ["DQN", "H-DQN", "HRL-GRG"]
    assert any(n.startswith("table4.1 (s1): no committed result at budget paper") for n in extra["skipped"])
    assert any(n.startswith("table6.1") for n in extra["skipped"])
    assert extra["correlation"]["agents"] == 3 and extra["correlation"]["rho"] is not None


def test_table61_is_picked_up_once_it_exists(tmp_path, monkeypatch):
    cell = lambda m, split, sr, spl: {"method": m, "split": split, "SR": np.mean(sr), "SR_seeds": sr,  # noqa: E731
                                      "SPL": np.mean(spl), "SPL_seeds": spl, "episodes": 200}
    def walk(split):
        return {"method": "random walk", "split": split, "SR": 0.1, "SPL": 0.05, "episodes": 200}
    fake = {"rows": [cell("EnvDrop", "val seen", [0.6, 0.62], [0.55, 0.57]),
                     cell("EnvDrop", "val unseen", [0.5, 0.52], [0.45, 0.47]),
                     cell("Flat", "val seen", [0.1, 0.12], [0.05, 0.06]),  # trained, at the random walk's success
                     cell("Flat", "val unseen", [0.1, 0.1], [0.05, 0.05]),
                     walk("val seen"), walk("val unseen")],  # one run, no seeds: a reference value
            "provenance": {"budget": "paper", "seeds": [1, 5], "models": "shipped", "commit": "x"}}
    (tmp_path / "table6.1.json").write_text(json.dumps(fake))
    monkeypatch.setattr(experiments, "RESULTS_DIR", tmp_path)
    rows, _, extra = T.TRADEOFF.run("paper")
    assert [(r["chapter"], r["method"]) for r in rows] == [("6.1", "EnvDrop")]  # the random walk learns nothing
    assert rows[0]["optimality_seeds"] == [0.55, 0.57] and rows[0]["generalizability_seeds"] == [0.5, 0.52]
    assert rows[0]["trials"] == {"trained": 200, "unseen": 200}
    gate = {g["method"]: g for g in extra["gate"]}
    assert gate["EnvDrop"]["kept"] and gate["EnvDrop"]["verdict"] == HOLDS
    assert gate["EnvDrop"]["random"] == "random walk (table6.1)" and gate["EnvDrop"]["random_value"] == 0.1
    assert not gate["Flat"]["kept"] and gate["Flat"]["verdict"] == NOT_SEPARATED
    assert "not shown to learn" in gate["Flat"]["reason"]


def test_plot_draws_one_point_per_agent(smoke_result):
    import matplotlib.pyplot as plt

    from vgpl_edu.plotting import plot_tradeoff

    fig, ax = plot_tradeoff(smoke_result)
    points = sum(len(c.lines[0].get_xdata()) for c in ax.containers)
    assert points == len(smoke_result["rows"]) and len(ax.texts) == len(smoke_result["rows"])
    assert ax.get_xlabel().startswith("optimality") and ax.get_ylabel().startswith("generalizability")
    assert "Spearman's rho" in ax.get_title() and ax.get_legend() is not None
    fig2, ax2 = plot_tradeoff(smoke_result, chapters=["4"], labels=False)
    assert sum(len(c.lines[0].get_xdata()) for c in ax2.containers) == sum(
        r["chapter"] == "4" for r in smoke_result["rows"]) and not ax2.texts
    plt.close(fig), plt.close(fig2)
