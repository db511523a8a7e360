"""The scripted demonstrator only produces orders the task allows; the graph recovers them."""
import numpy as np
import pytest

from vgpl_edu.demos import SALAD, STACKING, TASKS, Step, Task, demonstrate, sample_order
from vgpl_edu.graphs.precedence import build_precedence_graph, edge_precision_recall


@pytest.mark.parametrize("task", list(TASKS.values()), ids=list(TASKS))
def test_demonstrator_orders_are_allowed_and_varied(task):
    orders = [demonstrate(task, seed).order for seed in range(200)]
    assert all(task.allows(list(o)) for o in orders)
    assert len(set(orders)) > 5  # many valid orders, not one script
    hands = {demonstrate(task, seed).hand for seed in range(20)}
    assert hands == {"left", "right"}


def test_allows_rejects_bad_orders():
    good = sample_order(SALAD, np.random.default_rng(0))
    assert SALAD.allows(good)
    assert not SALAD.allows(list(reversed(good)))
    assert not SALAD.allows(good[:-1])
    bad = ["pick small box", "put on top small box", "pick cup", "pick ball", "put on top cup", "put on top ball"]
    assert not STACKING.allows(bad)  # two objects in one hand


def test_graph_from_demonstrations_is_the_true_order_minus_cross_object_waits():
    demos = [demonstrate(SALAD, seed).quads for seed in range(30)]
    graph = build_precedence_graph(demos)
    truth = SALAD.true_order()
    visible = set(truth.edges) - SALAD.cross_object()
    assert set(graph.edges) == visible
    precision, recall = edge_precision_recall(graph, truth)
    assert precision == 1.0 and recall == pytest.approx(len(visible) / truth.number_of_edges())


def test_demonstration_is_deterministic_and_checks_input():
    assert demonstrate("salad", 3) == demonstrate("salad", 3)
    with pytest.raises(ValueError, match="hand must be one of"):
        demonstrate("salad", 0, hand="both")
    with pytest.raises(ValueError, match="unknown task"):
        demonstrate("soup", 0)
    with pytest.raises(ValueError, match="no position for"):
        demonstrate("salad", 0, layout={"cucumber": (0.1, 0.1)})
    with pytest.raises(ValueError, match="waits for unknown step"):
        Task("t", (Step("a", "x", "do", "y", ("do b",)),))
