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
        rows, notes = T.agent_rows(s, result)
        assert rows and not notes, (s.table, s.setting, notes)  # a committed table6.1 must match its source too
        assert s.methods is None or [r["method"] for r in rows] == list(s.methods)
        for r in rows:
            t = [x for x in result["rows"] if T._match(x, s.keys | s.trained) and x["method"] == r["method"]]
            u = [x for x in result["rows"] if T._match(x, s.keys | s.unseen) and x["method"] == r["method"]]
            assert len(t) == len(u) == 1
            assert r["optimality_seeds"] == t[0][f"{s.optimality}_seeds"]  # paired by training seed
            assert r["generalizability_seeds"] == u[0][f"{s.generalizability}_seeds"]
            assert len(r["optimality_seeds"]) == len(result["provenance"]["seeds"])


def test_reproduce_tradeoff_at_smoke_reads_the_paper_results(smoke_result, tmp_path):
    rows = smoke_result["rows"]
    assert len(rows) >= 20 and {r["chapter"] for r in rows} >= {"4", "5.4.1", "5.4.2"}
    assert not any(r["method"] in T.NOT_TRAINED for r in rows)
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
                                      "SPL": np.mean(spl), "SPL_seeds": spl}
    fake = {"rows": [cell("EnvDrop", "val seen", [0.6, 0.62], [0.55, 0.57]),
                     cell("EnvDrop", "val unseen", [0.5, 0.52], [0.45, 0.47]),
                     cell("Random", "val seen", [0.1, 0.1], [0.05, 0.05]),
                     cell("Random", "val unseen", [0.1, 0.1], [0.05, 0.05])],
            "provenance": {"budget": "paper", "seeds": [1, 5], "models": "shipped", "commit": "x"}}
    (tmp_path / "table6.1.json").write_text(json.dumps(fake))
    monkeypatch.setattr(experiments, "RESULTS_DIR", tmp_path)
    rows, _, extra = T.TRADEOFF.run("paper")
    assert [(r["chapter"], r["method"]) for r in rows] == [("6.1", "EnvDrop")]  # Random learns nothing
    assert rows[0]["optimality_seeds"] == [0.55, 0.57] and rows[0]["generalizability_seeds"] == [0.5, 0.52]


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
