"""The precedence graph's edge rule (section 6.2) on hand-written quad sequences."""
import matplotlib

matplotlib.use("Agg")
import networkx as nx  # noqa: E402
import pytest  # noqa: E402

from vgpl_edu.graphs.precedence import (build_precedence_graph, demo_edges, edge_precision_recall,  # noqa: E402
                                        graph_from_record, graph_record, layers)
from vgpl_edu.plotting import plot_precedence_graph  # noqa: E402

SALAD_A = [
    ("cucumber", "whole", "cut", "chopped"),
    ("tomato", "whole", "cut", "chopped"),
    ("cucumber", "chopped", "place", "in bowl"),
    ("tomato", "chopped", "place", "in bowl"),
    ("dressing", "in bottle", "add", "in bowl"),
    ("cucumber", "in bowl", "mix", "mixed"),
]
SALAD_B = [  # another valid order: tomato first, dressing before the cucumber goes in
    ("tomato", "whole", "cut", "chopped"),
    ("tomato", "chopped", "place", "in bowl"),
    ("dressing", "in bottle", "add", "in bowl"),
    ("cucumber", "whole", "cut", "chopped"),
    ("cucumber", "chopped", "place", "in bowl"),
    ("cucumber", "in bowl", "mix", "mixed"),
]


def test_edge_rule_on_one_demonstration():
    assert demo_edges(SALAD_A) == [
        ("cut cucumber", "place cucumber"),
        ("cut tomato", "place tomato"),
        ("place cucumber", "mix cucumber"),
    ]  # initial-state preconditions (whole, in bottle) get no edge


def test_most_recent_producer_wins():
    demo = [("cup", "on table", "stack", "on box"), ("cup", "on box", "lift", "on table"),
            ("cup", "on table", "stack", "on box"), ("cup", "on box", "push", "pushed")]
    # lift follows the stack; the second stack's precondition "on table" was last produced by lift;
    # the push's "on box" by the second stack. (A repeated action is one node, so this demo alone
    # already makes a cycle stack <-> lift: the model's limit for repeated actions.)
    assert demo_edges(demo) == [("stack cup", "lift cup"), ("lift cup", "stack cup"), ("stack cup", "push cup")]
    with pytest.raises(ValueError, match="cycle"):
        build_precedence_graph([demo])


def test_merging_counts_and_layers():
    g = build_precedence_graph([SALAD_A, SALAD_B])
    assert set(g.edges) == {("cut cucumber", "place cucumber"), ("cut tomato", "place tomato"),
                            ("place cucumber", "mix cucumber")}
    assert g.edges["cut tomato", "place tomato"]["count"] == 2 and g.nodes["add dressing"]["count"] == 2
    assert nx.is_directed_acyclic_graph(g)
    assert layers(g)[0] == ["add dressing", "cut cucumber", "cut tomato"]


def test_cycle_is_a_clear_error():
    a = [("box", "closed", "open", "open"), ("box", "open", "fill", "full")]
    b = [("box", "closed", "fill", "full"), ("box", "full", "open", "open")]  # the other order
    with pytest.raises(ValueError, match="cycle .*open box.*fill box|cycle .*fill box.*open box"):
        build_precedence_graph([a, b])


@pytest.mark.parametrize("bad, match", [
    ([[("cucumber", "whole", "cut")]], "4 non-empty strings"),
    ([[("cucumber", "", "cut", "chopped")]], "demo 0, step 0"),
    ([], "demos is empty"),
])
def test_bad_input(bad, match):
    with pytest.raises(ValueError, match=match):
        build_precedence_graph(bad)


def test_precision_recall_and_drawing():
    truth = build_precedence_graph([SALAD_A])
    perceived = nx.DiGraph([("cut cucumber", "place cucumber"), ("cut tomato", "mix cucumber")])
    assert edge_precision_recall(perceived, truth) == (0.5, pytest.approx(1 / 3))
    assert edge_precision_recall(truth, truth) == (1.0, 1.0)
    fig, ax = plot_precedence_graph(build_precedence_graph([SALAD_A, SALAD_B]))
    assert len(ax.patches) == 3  # the reduced graph's arrows


def test_nodes_carry_their_quad_and_mean_rank_and_min_count_drops_rare_ones():
    a = [("tomato", "whole", "cut", "chopped"), ("tomato", "chopped", "place", "in bowl")]
    noisy = [("tomato", "whole", "cut", "chopped"), ("tomato", "chopped", "peel", "peeled"),  # a misperceived action
             ("tomato", "chopped", "place", "in bowl")]
    graph = build_precedence_graph([a, a, noisy])
    assert graph.nodes["cut tomato"]["quad"] == ("tomato", "whole", "cut", "chopped")
    assert graph.nodes["cut tomato"]["mean_rank"] == 0.0
    assert graph.nodes["place tomato"]["mean_rank"] == 1.0
    assert graph.has_node("peel tomato")
    clean = build_precedence_graph([a, a, noisy], min_count=2)
    assert set(clean.nodes) == {"cut tomato", "place tomato"}
    assert set(clean.edges) == {("cut tomato", "place tomato")}
    with pytest.raises(ValueError, match="min_count must be at least 1"):
        build_precedence_graph([a], min_count=0)


def test_break_cycles_drops_the_least_seen_edge():
    good = [("cucumber", "whole", "cut", "chopped"), ("cucumber", "chopped", "place", "in bowl")]
    # a misperceived demonstration: "place" read with state "whole" after, then "cut" again
    bad = [("cucumber", "chopped", "place", "whole"), ("cucumber", "whole", "cut", "chopped")]
    with pytest.raises(ValueError, match="cycle"):
        build_precedence_graph([good, good, bad])
    graph = build_precedence_graph([good, good, bad], break_cycles=True)
    assert set(graph.edges) == {("cut cucumber", "place cucumber")}
    assert graph.graph["dropped"] == [("place cucumber", "cut cucumber")]


def test_a_graph_record_gives_the_same_graph_back():
    """What a shipped demo-graph model stores: nodes with their quad, count and mean rank, the
    edges with their counts, the dropped edges; plain lists, read back into the same graph."""
    good = [("cucumber", "whole", "cut", "chopped"), ("cucumber", "chopped", "place", "in bowl")]
    bad = [("cucumber", "chopped", "place", "whole"), ("cucumber", "whole", "cut", "chopped")]
    graph = build_precedence_graph([SALAD_A, SALAD_B, good, good, bad], break_cycles=True)
    record = graph_record(graph)
    assert record["dropped"] == [["place cucumber", "cut cucumber"]]
    assert all(isinstance(x, (str, int, float, list)) for n in record["nodes"] for x in n)
    back = graph_from_record(record)
    assert list(back.nodes(data=True)) == list(graph.nodes(data=True))  # quads as tuples again
    assert list(back.edges(data=True)) == list(graph.edges(data=True))
    assert back.graph["dropped"] == graph.graph["dropped"]
    with pytest.raises(ValueError, match="not a precedence-graph record"):
        graph_from_record({"nodes": []})
    with pytest.raises(ValueError, match="names a node the record does not hold"):
        graph_from_record({"nodes": record["nodes"][:1], "edges": record["edges"]})
    cyclic = {"nodes": record["nodes"], "edges": record["edges"] + [[v, u, 1] for u, v, _ in record["edges"][:1]]}
    with pytest.raises(ValueError, match="form a cycle"):
        graph_from_record(cyclic)
    with pytest.raises(ValueError, match="without count / quad / mean_rank"):
        graph_record(nx.DiGraph([("a", "b")]))
