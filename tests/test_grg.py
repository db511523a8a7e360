"""Goals Relational Graph (Section 5.3.2): Eq. 5.1 on given counts, max-product plans against
brute force, checkpoints, bad input and Figure 5.3."""
from __future__ import annotations

import io
import json

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import networkx as nx  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.patches import FancyArrowPatch  # noqa: E402

from vgpl_edu.graphs import GoalsRelationalGraph  # noqa: E402
from vgpl_edu.exercises.grg import brute_force_plan  # noqa: E402  (independent of the Dijkstra planner)
from vgpl_edu.plotting import plot_grg  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def random_grg(n: int, seed: int, max_low_steps: int = 3, zero_frac: float = 0.3) -> GoalsRelationalGraph:
    """A graph whose weights are random: random integer counts, some edges never seen (w = 0)."""
    rng = np.random.default_rng(seed)
    grg = GoalsRelationalGraph(n, max_low_steps, gamma=0.8)
    counts = rng.integers(0, 6, size=(n, n, max_low_steps + 1))
    counts[rng.random((n, n)) < zero_frac, :max_low_steps] = 0  # only "not seen": w_ij = 0
    state = grg.state_dict()
    state["counts"] = counts.tolist()
    grg.load_state_dict(state)
    return grg


# ---- Eq. 5.1 ---------------------------------------------------------------------------------
def test_counts_posterior_and_weight_by_hand():
    grg = GoalsRelationalGraph(3, 3, gamma=0.9)
    grg.record(0, {1: 1})            # goal 1 seen at step 1, goal 2 not seen
    grg.record(0, {1: 3, 2: 2})
    grg.record(0, {2: 2, 0: 1})      # the sub-goal itself is ignored
    grg.record(1, {})
    np.testing.assert_array_equal(grg.counts[0, 1], [1, 0, 1, 1])
    np.testing.assert_array_equal(grg.counts[0, 2], [0, 2, 0, 1])
    np.testing.assert_array_equal(grg.counts[0, 0], [0, 0, 0, 0])
    np.testing.assert_array_equal(grg.counts[1, 0], [0, 0, 0, 1])
    np.testing.assert_array_equal(grg.counts[1, 2], [0, 0, 0, 1])
    np.testing.assert_array_equal(grg.counts[2], 0)
    # alpha = (0, 0, 0, 1): alpha + c_01 = (1, 0, 1, 2), sum 4; x = (1, 0.9, 0.81, 0)
    np.testing.assert_allclose(grg.posterior(0, 1), [0.25, 0.0, 0.25, 0.5])
    assert grg.weight(0, 1) == pytest.approx(0.25 * 1 + 0.25 * 0.81)          # 0.4525
    # alpha + c_02 = (0, 2, 0, 2), sum 4
    np.testing.assert_allclose(grg.posterior(0, 2), [0.0, 0.5, 0.0, 0.5])
    assert grg.weight(0, 2) == pytest.approx(0.45)
    # alpha + c_10 = (0, 0, 0, 2): never seen
    assert grg.weight(1, 0) == 0.0
    np.testing.assert_array_equal(grg.runs, [3, 1, 0])


def test_custom_prior_by_hand():
    grg = GoalsRelationalGraph(2, 2, gamma=0.5, prior=[1.0, 1.0, 2.0])
    assert grg.weight(0, 1) == pytest.approx((1 * 1 + 1 * 0.5) / 4)
    grg.record(0, {1: 2})
    grg.record(0, {1: 2})
    # alpha + c = (1, 3, 2), sum 6
    np.testing.assert_allclose(grg.posterior(0, 1), [1 / 6, 3 / 6, 2 / 6])
    assert grg.weight(0, 1) == pytest.approx(1 / 6 + 0.5 * 3 / 6)


def test_default_prior_before_any_record():
    grg = GoalsRelationalGraph(4, 5)
    np.testing.assert_array_equal(grg.weights(), np.eye(4))
    assert grg.weight(2, 2) == 1.0
    np.testing.assert_array_equal(grg.posterior(2, 2), [1, 0, 0, 0, 0, 0])
    assert grg.strongest_edges() == {}
    assert grg.plan(0, 3) == ([0, 3], 0.0)


def test_never_seen_and_always_seen_at_step_one():
    grg = GoalsRelationalGraph(3, 4, gamma=0.9)
    for n in range(1, 51):
        grg.record(0, {1: 1})
        # alpha + c_01 = (n, 0, 0, 0, 1): w = n / (n + 1)
        assert grg.weight(0, 1) == pytest.approx(n / (n + 1))
        assert grg.weight(0, 2) == 0.0
    assert grg.weight(0, 1) > 0.98
    assert grg.strongest_edges() == {0: 1}


def test_vectorised_weights_match_weight():
    grg = random_grg(6, seed=0, max_low_steps=4)
    w = grg.weights()
    expected = np.array([[grg.weight(i, j) for j in range(6)] for i in range(6)])
    np.testing.assert_allclose(w, expected, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(np.diag(w), 1.0)
    assert np.all((w >= 0) & (w <= 1))
    w[0, 1] = 123.0  # a copy: the graph is untouched
    assert grg.weight(0, 1) != 123.0


def test_counts_view_is_read_only():
    grg = GoalsRelationalGraph(2, 2)
    with pytest.raises(ValueError):
        grg.counts[0, 1, 0] = 5


# ---- planning ----------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(8))
def test_plan_against_brute_force(seed):
    n = 5 + seed % 2
    grg = random_grg(n, seed)
    w = grg.weights()
    rel = grg.relations()
    for i in range(n):
        for j in range(n):
            path, value = grg.plan(i, j)
            assert path[0] == i and path[-1] == j
            assert len(set(path)) == len(path)
            assert np.isclose(value, brute_force_plan(w, i, j), rtol=1e-12, atol=1e-15)
            assert np.isclose(value, np.prod([w[a, b] for a, b in zip(path, path[1:])]), rtol=1e-12)
            assert np.isclose(rel[i, j], value, rtol=1e-12, atol=1e-15)


def test_plan_finds_the_chain_and_breaks_ties():
    # a chain 0 -> 1 -> 2 -> 3 seen at step 1 (strong), direct 0 -> 3 weak
    grg = GoalsRelationalGraph(4, 2, gamma=0.5)
    for _ in range(9):
        for i in range(3):
            grg.record(i, {i + 1: 1})
    grg.record(0, {3: 2})  # w_03 = 0.5 * 1/11, w_01 = 9/11 (one run of 10 missed goal 1)
    path, value = grg.plan(0, 3)
    assert path == [0, 1, 2, 3]
    assert value == pytest.approx((9 / 11) * 0.9 * 0.9)
    assert grg.strongest_edges() == {0: 1, 1: 2, 2: 3}
    assert grg.plan(2, 2) == ([2], 1.0)
    assert grg.plan(3, 0) == ([3, 0], 0.0)  # no path with a positive product
    # exact ties: with gamma = 1 and prior only on event 1 every weight is 1
    flat = GoalsRelationalGraph(4, 2, gamma=1.0, prior=[1, 0, 0])
    assert flat.plan(3, 1) == ([3, 1], 1.0)   # fewer hops wins
    flat.load_state_dict({**flat.state_dict(), "prior": [0, 0, 1]})
    state = flat.state_dict()
    counts = np.array(state["counts"])
    counts[0, 1, 0] = counts[1, 3, 0] = counts[0, 2, 0] = counts[2, 3, 0] = 1   # two 2-hop paths, w = 1/2
    flat.load_state_dict({**state, "counts": counts.tolist()})
    assert flat.plan(0, 3) == ([0, 1, 3], 0.25)   # lower ids win between equal-length paths


def test_relations_cache_invalidated_on_record():
    grg = GoalsRelationalGraph(3, 2)
    assert grg.relations()[0, 2] == 0.0
    grg.record(0, {1: 1})
    grg.record(1, {2: 1})
    rel = grg.relations()
    assert rel[0, 2] == pytest.approx(0.5 * 0.5)
    assert grg.plan(0, 2) == ([0, 1, 2], pytest.approx(0.25))
    np.testing.assert_array_equal(np.diag(rel), 1.0)


def test_to_networkx():
    grg = random_grg(5, seed=3)
    w = grg.weights()
    g = grg.to_networkx(threshold=0.1)
    assert isinstance(g, nx.DiGraph) and sorted(g.nodes) == list(range(5))
    expected = {(i, j) for i in range(5) for j in range(5) if i != j and w[i, j] > 0.1}
    assert set(g.edges) == expected
    for i, j, d in g.edges(data=True):
        assert d["weight"] == pytest.approx(w[i, j])


# ---- checkpoints, repr -----------------------------------------------------------------------
def test_state_dict_round_trip():
    grg = random_grg(5, seed=1)
    state = grg.state_dict()
    back = GoalsRelationalGraph.from_state_dict(json.loads(json.dumps(state)))
    np.testing.assert_array_equal(back.counts, grg.counts)
    np.testing.assert_allclose(back.weights(), grg.weights())
    np.testing.assert_allclose(back.relations(), grg.relations())
    assert back.gamma == grg.gamma and back.prior.tolist() == grg.prior.tolist()
    fresh = GoalsRelationalGraph(5, 3)
    fresh.load_state_dict(state)
    np.testing.assert_allclose(fresh.weights(), grg.weights())


def test_state_dict_survives_torch_weights_only():
    torch = pytest.importorskip("torch")
    grg = random_grg(4, seed=2)
    buf = io.BytesIO()
    torch.save({"grg": grg.state_dict()}, buf)
    buf.seek(0)
    back = GoalsRelationalGraph.from_state_dict(torch.load(buf, weights_only=True)["grg"])
    np.testing.assert_array_equal(back.counts, grg.counts)


def test_load_state_dict_mismatch():
    grg = GoalsRelationalGraph(3, 2)
    with pytest.raises(ValueError, match="num_goals"):
        grg.load_state_dict(GoalsRelationalGraph(4, 2).state_dict())
    with pytest.raises(ValueError, match="max_low_steps"):
        grg.load_state_dict(GoalsRelationalGraph(3, 5).state_dict())
    with pytest.raises(ValueError, match="missing"):
        grg.load_state_dict({"counts": []})
    bad = grg.state_dict()
    bad["counts"] = (-np.ones((3, 3, 3), dtype=int)).tolist()
    with pytest.raises(ValueError, match="counts"):
        grg.load_state_dict(bad)


def test_repr():
    grg = GoalsRelationalGraph(17, 10)
    grg.record(16, {3: 2})
    assert repr(grg) == "GoalsRelationalGraph(num_goals=17, max_low_steps=10, gamma=0.99, runs=1)"


# ---- bad input -------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, name", [
    ({"num_goals": 0, "max_low_steps": 3}, "num_goals"),
    ({"num_goals": 2.5, "max_low_steps": 3}, "num_goals"),
    ({"num_goals": 3, "max_low_steps": 0}, "max_low_steps"),
    ({"num_goals": 3, "max_low_steps": 3, "gamma": 0.0}, "gamma"),
    ({"num_goals": 3, "max_low_steps": 3, "gamma": 1.5}, "gamma"),
    ({"num_goals": 3, "max_low_steps": 3, "prior": [0, 0, 1]}, "prior"),
    ({"num_goals": 3, "max_low_steps": 3, "prior": [0, 0, -1, 2]}, "prior"),
    ({"num_goals": 3, "max_low_steps": 3, "prior": [0, 0, 0, 0]}, "prior"),
])
def test_bad_constructor_arguments(kwargs, name):
    with pytest.raises(ValueError, match=name):
        GoalsRelationalGraph(**kwargs)


@pytest.mark.parametrize("subgoal, first_seen, name", [
    (3, {}, "subgoal"),
    (-1, {}, "subgoal"),
    (0.0, {}, "subgoal"),
    (0, {5: 1}, "goal id"),
    (0, {1: 0}, "step"),
    (0, {1: 4}, "step"),
    (0, {1: 1.5}, "step"),
])
def test_bad_record(subgoal, first_seen, name):
    grg = GoalsRelationalGraph(3, 3)
    with pytest.raises(ValueError, match=name):
        grg.record(subgoal, first_seen)
    np.testing.assert_array_equal(grg.counts, 0)  # nothing half recorded


def test_bad_query_ids():
    grg = GoalsRelationalGraph(3, 3)
    for call in (grg.weight, grg.posterior, grg.plan):
        with pytest.raises(ValueError, match="j must be in 0..2"):
            call(0, 3)


def test_record_accepts_numpy_ints():
    grg = GoalsRelationalGraph(3, 3)
    grg.record(np.int64(1), {np.int64(2): np.int32(2)})
    assert grg.counts[1, 2, 1] == 1


@pytest.mark.parametrize("seed", range(3))
def test_record_many_counts_as_record_one_by_one(seed):
    """The batched update (the options that ended in one step of N envs) is record() per run."""
    rng = np.random.default_rng(seed)
    one, many = GoalsRelationalGraph(6, 4), GoalsRelationalGraph(6, 4)
    subgoals = rng.integers(6, size=40)
    first_seen = rng.integers(1, 5, size=(40, 6)) * (rng.random((40, 6)) < 0.4)  # 0: not seen
    for sg, row in zip(subgoals, first_seen):
        one.record(int(sg), {j: int(k) for j, k in enumerate(row) if k > 0})
    many.record_many(subgoals, first_seen)
    np.testing.assert_array_equal(many.counts, one.counts)
    np.testing.assert_allclose(many.relations(), one.relations())  # the caches were invalidated
    many.record_many(np.zeros(0, np.int64), np.zeros((0, 6), np.int64))  # nothing ended: no change
    np.testing.assert_array_equal(many.counts, one.counts)


@pytest.mark.parametrize("subgoals, first_seen, name", [
    ([6], [[0] * 6], "subgoals must be in 0..5"),
    ([0], [[0, 5, 0, 0, 0, 0]], "first_seen in 0..4"),
    ([0], [[0] * 5], r"\(k, 6\) int first_seen"),
    ([0.0], [[0] * 6], "int subgoals"),
])
def test_bad_record_many(subgoals, first_seen, name):
    grg = GoalsRelationalGraph(6, 4)
    with pytest.raises(ValueError, match=name):
        grg.record_many(np.array(subgoals), np.array(first_seen))
    np.testing.assert_array_equal(grg.counts, 0)


# ---- Figure 5.3 --------------------------------------------------------------------------------
def test_plot_grg_draws_top_k_edges():
    grg = random_grg(6, seed=4, zero_frac=0.5)
    w = grg.weights()
    threshold, top_k = 0.05, 2
    expected = sum(min(top_k, int(np.sum((w[i] > threshold) & (np.arange(6) != i)))) for i in range(6))
    assert expected > 0
    fig, ax = plot_grg(grg, threshold=threshold, top_k=top_k, random_node=5, edge_labels=True)
    assert isinstance(fig, matplotlib.figure.Figure)
    assert sum(isinstance(p, FancyArrowPatch) for p in ax.patches) == expected
    fig.canvas.draw()


def test_plot_grg_empty_graph_and_labels():
    grg = GoalsRelationalGraph(4, 3)
    fig, ax = plt.subplots()
    fig2, ax2 = plot_grg(grg, ax=ax, labels=["a", "b", "c", "d"])
    assert fig2 is fig and ax2 is ax
    assert not [p for p in ax.patches if isinstance(p, FancyArrowPatch)]
    assert {t.get_text() for t in ax.texts} >= {"a", "b", "c", "d"}
