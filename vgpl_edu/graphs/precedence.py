"""The demonstration precedence graph of section 6.2.

A demonstration is a sequence of object-centric actions (o, s, a, s'): action a on object o
takes it from state s (the precondition) to state s' (the consequence). A node of the graph is
an action on an object, named "<action> <object>" (e.g. "cut cucumber"). For every action of a
demonstration there is an edge from the most recent earlier action of the same demonstration
whose consequence (o, s') is this action's precondition (o, s); an action whose precondition is
an initial state (no earlier action produced it) gets no incoming edge. The edges of several
demonstrations are merged, and the result must be a DAG: it is the high-level environment
dynamic that a hierarchical policy follows (Figure 6.4).

The model looks at one object per action, so an action that needs two objects ("put tomato in
bowl" needs the bowl ready) only links to the history of its own object; and a node is an
(action, object) pair, so a task that repeats an action on the same object (stack, lift, stack)
makes a cycle, reported as an error.
"""
from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence

import networkx as nx

Quad = tuple[str, str, str, str]  # (object, state_before, action, state_after)


def node_name(quad: Sequence[str]) -> str:
    """The node of an action on an object: "<action> <object>"."""
    return f"{quad[2]} {quad[0]}"


def _check_quad(quad, demo: int, step: int) -> Quad:
    if not isinstance(quad, (tuple, list)) or len(quad) != 4 or not all(isinstance(v, str) and v for v in quad):
        raise ValueError(f"demo {demo}, step {step}: a quad must be 4 non-empty strings "
                         f"(object, state_before, action, state_after); got {quad!r}")
    return tuple(quad)  # type: ignore[return-value]


def demo_edges(demo: Iterable[Sequence[str]], index: int = 0) -> list[tuple[str, str]]:
    """The edges one demonstration contributes (in order of the later action)."""
    produced: dict[tuple[str, str], str] = {}  # (object, state) -> node of the latest action producing it
    edges = []
    for step, raw in enumerate(demo):
        obj, before, action, after = _check_quad(raw, index, step)
        node = node_name((obj, before, action, after))
        cause = produced.get((obj, before))
        if cause is not None and cause != node:
            edges.append((cause, node))
        produced[(obj, after)] = node
    return edges


def build_precedence_graph(demos: Iterable[Iterable[Sequence[str]]], min_count: int = 1,
                           break_cycles: bool = False) -> nx.DiGraph:
    """Merge the precedence edges of every demonstration into one DAG.

    Node attributes: `count` (in how many demonstrations the action occurs), `quad` (its most
    frequent (o, s, a, s'): the precondition and consequence a policy checks) and `mean_rank`
    (its mean relative position in the demonstrations, 0 first .. 1 last); edge attribute
    `count` (how many demonstrations show the edge). `min_count` drops nodes and edges seen in
    fewer demonstrations (perception noise) before the check. A cycle raises a ValueError
    naming it; with `break_cycles` (for perceived quads) the least-seen edge of each cycle is
    dropped instead, and the dropped edges are listed in `graph.graph["dropped"]`.
    """
    if min_count < 1:
        raise ValueError(f"min_count must be at least 1; got {min_count}")
    graph = nx.DiGraph()
    quads: dict[str, Counter] = {}
    ranks: dict[str, list[float]] = {}
    n = 0
    for index, demo in enumerate(demos):
        demo = [_check_quad(q, index, s) for s, q in enumerate(demo)]
        n += 1
        for step, quad in enumerate(demo):
            node = node_name(quad)
            quads.setdefault(node, Counter())[quad] += 1
            ranks.setdefault(node, []).append(step / max(len(demo) - 1, 1))
        for node in dict.fromkeys(node_name(q) for q in demo):  # in order: same graph, same node order
            graph.add_node(node, count=graph.nodes[node]["count"] + 1 if node in graph else 1)
        for u, v in dict.fromkeys(demo_edges(demo, index)):
            graph.add_edge(u, v, count=graph.edges[u, v]["count"] + 1 if graph.has_edge(u, v) else 1)
    if n == 0:
        raise ValueError("demos is empty: give at least one demonstration (a sequence of quads)")
    for node in graph:
        graph.nodes[node]["quad"] = quads[node].most_common(1)[0][0]
        graph.nodes[node]["mean_rank"] = sum(ranks[node]) / len(ranks[node])
    graph.remove_edges_from([(u, v) for u, v, c in graph.edges(data="count") if c < min_count])
    graph.remove_nodes_from([v for v, c in graph.nodes(data="count") if c < min_count])
    graph.graph["dropped"] = []
    while True:
        try:
            cycle = nx.find_cycle(graph)
        except nx.NetworkXNoCycle:
            return graph
        if not break_cycles:
            names = " -> ".join([u for u, _ in cycle] + [cycle[0][0]])
            raise ValueError(f"the demonstrations do not give a precedence order: cycle {names}")
        weakest = min(cycle, key=lambda e: (graph.edges[e]["count"], e))
        graph.remove_edge(*weakest)
        graph.graph["dropped"].append(weakest)


def edge_precision_recall(predicted: nx.DiGraph, truth: nx.DiGraph) -> tuple[float, float]:
    """Edge precision and recall of a graph (e.g. from perceived quads) against another (ground truth)."""
    p, t = set(predicted.edges), set(truth.edges)
    precision = len(p & t) / len(p) if p else (1.0 if not t else 0.0)
    recall = len(p & t) / len(t) if t else 1.0
    return precision, recall


def layers(graph: nx.DiGraph) -> list[list[str]]:
    """Topological generations (the layered layout of Figure 6.4), each sorted by name."""
    return [sorted(g) for g in nx.topological_generations(graph)]


def graph_record(graph: nx.DiGraph) -> dict:
    """A precedence graph as plain lists (to store beside a trained model, in JSON or a checkpoint):
    {"nodes": [[name, count, quad, mean_rank], ...], "edges": [[u, v, count], ...], "dropped": [[u, v], ...]},
    in the graph's own node and edge order. `graph_from_record` gives the same graph back."""
    missing = [v for v in graph if not {"count", "quad", "mean_rank"} <= set(graph.nodes[v])]
    if missing:
        raise ValueError(f"graph nodes without count / quad / mean_rank (build it with build_precedence_graph): {missing}")
    return {"nodes": [[v, int(d["count"]), list(d["quad"]), float(d["mean_rank"])] for v, d in graph.nodes(data=True)],
            "edges": [[u, v, int(c)] for u, v, c in graph.edges(data="count")],
            "dropped": [list(e) for e in graph.graph.get("dropped", [])]}


def graph_from_record(record: dict) -> nx.DiGraph:
    """The precedence graph a `graph_record` holds (quads as tuples again); a ValueError names a
    record that is not one, or whose edges form a cycle."""
    if not isinstance(record, dict) or not {"nodes", "edges"} <= set(record):
        raise ValueError(f"not a precedence-graph record (a dict with 'nodes' and 'edges'): {type(record).__name__}")
    graph = nx.DiGraph()
    for name, count, quad, mean_rank in record["nodes"]:
        graph.add_node(name, count=int(count), quad=_check_quad(quad, 0, len(graph)), mean_rank=float(mean_rank))
    for u, v, count in record["edges"]:
        if u not in graph or v not in graph:
            raise ValueError(f"graph record: edge {u} -> {v} names a node the record does not hold")
        graph.add_edge(u, v, count=int(count))
    if not nx.is_directed_acyclic_graph(graph):
        raise ValueError("graph record: its edges form a cycle; a precedence graph is a DAG")
    graph.graph["dropped"] = [tuple(e) for e in record.get("dropped", [])]
    return graph
