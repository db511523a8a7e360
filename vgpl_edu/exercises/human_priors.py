"""Exercises of notebook 05 (human-provided priors, section 6.2): the edge rule and the ready nodes.

A checker never raises on a wrong answer: it prints the first case that fails (inputs,
expected, got) and returns False; it prints "correct" and returns True when every case
matches the library. Where the wrong answer is a common mistake (the rule with one part left
out or changed: `EDGE_MISTAKES`, `READY_MISTAKES`), the message names that part. A function
that still raises NotImplementedError gets a hint. Only a `student_fn` that is not callable is
an error (TypeError).
"""
from __future__ import annotations

from collections.abc import Callable

import networkx as nx
import numpy as np

from ..agents.graph_policy import GraphPolicy
from ..demos import SALAD, STACKING, demonstrate
from ..graphs.precedence import build_precedence_graph, demo_edges
from .world_tour import _call, _diagnosis, _require_callable

Quad = tuple[str, str, str, str]


def _show_demo(demo: list[Quad]) -> str:
    return "".join(f"\n    {k}: {q}" for k, q in enumerate(demo)) or " (empty)"


# ---------------------------------------------------------------------------- the edge rule
def _perceived(demo: list[Quad], rng: np.random.Generator, task) -> list[Quad]:
    """A demonstration as a poor perception module might report it: some states swapped for
    another state of the same task, some steps dropped."""
    states = sorted({s for step in task.steps for s in (step.before, step.after)})
    out = []
    for obj, before, action, after in demo:
        if rng.random() < 0.1:
            continue
        if rng.random() < 0.2:
            before = states[int(rng.integers(len(states)))]
        if rng.random() < 0.2:
            after = states[int(rng.integers(len(states)))]
        out.append((obj, before, action, after))
    return out


def _edge_cases() -> list[tuple[str, list[Quad]]]:
    """(name, one demonstration's quads)."""
    cases = [
        ("an empty demonstration", []),
        ("one action from an initial state: no edge", [("tomato", "whole", "cut", "chopped")]),
        ("a chain on one object", [("cucumber", "whole", "peel", "peeled"), ("cucumber", "peeled", "cut", "chopped"),
                                   ("cucumber", "chopped", "place", "in bowl")]),
        ("initial states (whole, in bottle) get no incoming edge",
         [("cucumber", "whole", "cut", "chopped"), ("dressing", "in bottle", "add", "in bowl"),
          ("dressing", "in bowl", "mix", "mixed")]),
        ("the precondition was produced two steps back (another object in between)",
         [("cucumber", "whole", "peel", "peeled"), ("tomato", "whole", "cut", "chopped"),
          ("cucumber", "peeled", "cut", "chopped")]),
        ("the same state name on another object is not this object's precondition",
         [("cucumber", "whole", "cut", "chopped"), ("tomato", "chopped", "place", "in bowl")]),
        ("not simply the previous action on the same object: its precondition is an initial state",
         [("box", "closed", "paint", "painted"), ("box", "closed", "open", "open")]),
        ("a precondition that matches an earlier action's state *before*, not its consequence",
         [("cup", "on table", "pick", "in hand"), ("cup", "on table", "push", "pushed")]),
        ("repeated objects: the most recent producer of (o, s) wins",
         [("cup", "on table", "stack", "on box"), ("cup", "on box", "lift", "on table"),
          ("cup", "on table", "stack", "on box"), ("cup", "on box", "push", "pushed")]),
        ("two producers of the same consequence: the later one is the cause",
         [("tomato", "whole", "cut", "chopped"), ("tomato", "chopped", "place", "in bowl"),
          ("tomato", "in bowl", "take out", "chopped"), ("tomato", "chopped", "mash", "mashed")]),
        ("an action that follows its own node (cut, cut again) makes no self-loop",
         [("lettuce", "whole", "cut", "halved"), ("lettuce", "halved", "cut", "chopped"),
          ("lettuce", "chopped", "place", "in bowl")]),
        ("two objects interleaved", [("small box", "on table", "pick", "in hand"), ("red cup", "on table", "pick", "in hand"),
                                     ("small box", "in hand", "put on top", "on big box"),
                                     ("red cup", "in hand", "put on top", "on tray")]),
    ]
    for task in (SALAD, STACKING):
        for seed in range(4):
            cases.append((f"demonstrate({task.name!r}, seed={seed})", list(demonstrate(task, seed).quads)))
    rng = np.random.default_rng(62)
    for task in (SALAD, STACKING):
        for seed in range(4, 7):
            cases.append((f"demonstrate({task.name!r}, seed={seed}) with perception errors",
                          _perceived(list(demonstrate(task, seed).quads), rng, task)))
    return cases


def _edges_matching(demo: list[Quad], key, pick_latest: bool = True, window: int | None = None,
                    self_loops: bool = False) -> list[tuple[str, str]]:
    """The edge rule with its parts as arguments, to compute the common mistakes: an action's cause is an
    earlier action (the latest, else the first; only the last `window` ones where given) whose
    key(quad, "after") equals this action's key(quad, "before")."""
    out = []
    for i, q in enumerate(demo):
        node = f"{q[2]} {q[0]}"
        earlier = list(enumerate(demo[:i]))[-window:] if window else list(enumerate(demo[:i]))
        causes = [f"{p[2]} {p[0]}" for _, p in earlier if key(p, "after") == key(q, "before")]
        if causes:
            cause = causes[-1] if pick_latest else causes[0]
            if self_loops or cause != node:
                out.append((cause, node))
    return out


def _object_state(q: Quad, when: str) -> tuple[str, str]:
    return (q[0], q[1] if when == "before" else q[3])


EDGE_MISTAKES: dict[str, Callable[[list[Quad]], list[tuple[str, str]]]] = {
    "the object is left out of the match: your rule links an action to an earlier one whose consequence has "
    "the same state name on ANOTHER object (a cross-object edge); the precondition is the pair (o_i, s_i), "
    "object and state": lambda d: _edges_matching(d, lambda q, when: q[1] if when == "before" else q[3]),
    "only the action just before is looked at: a precondition produced further back, with another object's "
    "action in between, gets no edge; look back to the most recent action whose consequence is (o_i, s_i)":
        lambda d: _edges_matching(d, _object_state, window=1),
    "the previous action on the same object is taken, whatever it produced: the edge needs its consequence "
    "(o_k, s'_k) to be this action's precondition (o_i, s_i)":
        lambda d: _edges_matching(d, lambda q, when: q[0]),
    "the precondition is matched against an earlier action's state BEFORE (o_k, s_k); it must match its "
    "consequence (o_k, s'_k)": lambda d: _edges_matching(d, lambda q, when: (q[0], q[1])),
    "the first producer is kept: where two earlier actions produced (o_i, s_i), the edge comes from the most "
    "recent one": lambda d: _edges_matching(d, _object_state, pick_latest=False),
    "edges from a node to itself are kept (cut, then cut again): the rule makes no self-loop":
        lambda d: _edges_matching(d, _object_state, self_loops=True),
    "the edges point backwards: an edge goes from the earlier action (the cause) to the later one":
        lambda d: [(v, u) for u, v in demo_edges(d)],
}
"""what is wrong -> the edge rule with that mistake (the message `check_edge_rule` prints where a wrong
answer equals one of them on every case)"""


def _as_edges(got) -> set[tuple[str, str]] | None:
    try:
        edges = {(u, v) for u, v in got}
    except (TypeError, ValueError):
        return None
    return edges if all(isinstance(u, str) and isinstance(v, str) for u, v in edges) else None


def check_edge_rule(student_fn: Callable) -> bool:
    """Check `student_fn(demo) -> list of (u, v)` against `vgpl_edu.graphs.precedence.demo_edges`.

    `demo` is one demonstration: a list of quads (object, state_before, action, state_after).
    A node is "<action> <object>". For every action, the edge comes from the most recent
    earlier action of the demonstration whose consequence (object, state_after) is this action's
    precondition (object, state_before); none where no earlier action produced it (an initial
    state), and none from a node to itself. The edges may come in any order; a repeated edge
    counts once (the graph merges them).
    """
    _require_callable(student_fn, "check_edge_rule")
    cases = _edge_cases()
    for name, demo in cases:
        ok, got = _call(student_fn, ([tuple(q) for q in demo],), {}, repr(name))
        if not ok:
            return False
        expected = demo_edges(demo)
        edges = _as_edges(got)
        if edges is None:
            print(f"wrong on case {name!r}: expected a list of (u, v) pairs of node names, got {got!r}")
            return False
        if edges != set(expected):
            missing = [e for e in dict.fromkeys(expected) if e not in edges]
            extra = sorted(edges - set(expected))
            why = _diagnosis(student_fn, [([tuple(q) for q in d],) for _, d in cases], EDGE_MISTAKES,
                             lambda got, wrong: _as_edges(got) == set(wrong),
                             copy=lambda args: ([tuple(q) for q in args[0]],))
            print(f"wrong on case {name!r}:\n  demo ={_show_demo(demo)}\n  expected {list(dict.fromkeys(expected))}"
                  f"\n  got      {sorted(edges)}\n  missing {missing}, extra {extra}{why}")
            return False
    print(f"correct: your edge rule matches demo_edges on all {len(cases)} demonstrations")
    return True


# ---------------------------------------------------------------------------- ready nodes
def _graph(quads: list[Quad], edges: list[tuple[str, str]]) -> nx.DiGraph:
    """A hand-made precedence graph: one node per quad (with its `quad`), the given edges."""
    g = nx.DiGraph()
    for q in quads:
        g.add_node(f"{q[2]} {q[0]}", quad=tuple(q))
    g.add_edges_from(edges)
    return g


def _ready_cases() -> list[tuple[str, nx.DiGraph, dict[str, str], set[str]]]:
    """(name, graph, states, done)."""
    salad = build_precedence_graph([demonstrate(SALAD, s).quads for s in range(10)])
    stacking = build_precedence_graph([demonstrate(STACKING, s).quads for s in range(10)])
    init, goal = SALAD.initial(), SALAD.goal()
    tiny = _graph([("tomato", "whole", "cut", "chopped"), ("tomato", "chopped", "place", "in bowl"),
                   ("dressing", "in bottle", "add", "in bowl")], [("cut tomato", "place tomato")])
    wait = _graph([("tomato", "whole", "cut", "chopped"), ("tomato", "chopped", "place", "in bowl"),
                   ("cucumber", "whole", "cut", "chopped"), ("cucumber", "chopped", "place", "in bowl"),
                   ("dressing", "in bottle", "add", "in bowl"), ("dressing", "in bowl", "mix", "mixed")],
                  [("cut tomato", "place tomato"), ("cut cucumber", "place cucumber"), ("add dressing", "mix dressing"),
                   ("place tomato", "add dressing"), ("place cucumber", "add dressing")])  # cross-object waits by hand
    cases = [
        ("the salad at the start: every node from an initial state", salad, dict(init), set()),
        ("the salad done: nothing is ready", salad, dict(goal), {s.name for s in SALAD.steps}),
        ("a small graph at the start", tiny, {"tomato": "whole", "dressing": "in bottle"}, set()),
        ("the precondition holds but the predecessor is not done (a perception error says 'chopped')",
         tiny, {"tomato": "chopped", "dressing": "in bottle"}, set()),
        ("the predecessor is done and the precondition holds", tiny, {"tomato": "chopped", "dressing": "in bottle"},
         {"cut tomato"}),
        ("the predecessor is done but the object is perceived in another state", tiny,
         {"tomato": "whole", "dressing": "in bottle"}, {"cut tomato"}),
        ("a done node is not ready again, even where its precondition still seems to hold", tiny,
         {"tomato": "whole", "dressing": "in bottle"}, {"cut tomato", "add dressing"}),
        ("an object missing from the perceived states is not ready", tiny, {"tomato": "whole"}, set()),
        ("a node with two predecessors (cross-object waits added by hand): one is not done", wait,
         {"tomato": "in bowl", "cucumber": "chopped", "dressing": "in bottle"},
         {"cut tomato", "place tomato", "cut cucumber"}),
        ("a node with two predecessors (cross-object waits added by hand): both done", wait,
         {"tomato": "in bowl", "cucumber": "in bowl", "dressing": "in bottle"},
         {"cut tomato", "place tomato", "cut cucumber", "place cucumber"}),
        ("stacking at the start", stacking, dict(STACKING.initial()), set()),
    ]
    for task, graph in ((SALAD, salad), (STACKING, stacking)):  # along a demonstration: the true states
        demo = demonstrate(task, 50)
        states, done = dict(task.initial()), set()
        for k, name in enumerate(demo.order):
            if k % 3 == 1:
                cases.append((f"{task.name}, demonstrate seed 50 after {k} steps", graph, dict(states), set(done)))
            step = task.step(name)
            states[step.object] = step.after
            done.add(name)
    rng = np.random.default_rng(65)
    for i in range(10):  # random perceived states and random done sets
        task, graph = ((SALAD, salad), (STACKING, stacking))[i % 2]
        options = {o: sorted({s for st in task.steps if st.object == o for s in (st.before, st.after)})
                   for o in task.objects}
        states = {o: v[int(rng.integers(len(v)))] for o, v in options.items()}
        done = {v for v in graph if rng.random() < 0.4}
        cases.append((f"{task.name}, random states and done set {i + 1}", graph, states, done))
    return cases


def _ready_variant(graph: nx.DiGraph, states: dict[str, str], done: set[str], skip_done: bool = True,
                   check_state: int | None = 1, predecessors=all) -> set[str]:
    """The ready rule with its parts as arguments, to compute the common mistakes: not done (`skip_done`),
    the object perceived in quad[check_state] (None: not checked), `predecessors` (all, any or None) done."""
    out = set()
    for v in graph:
        quad, preds = graph.nodes[v]["quad"], list(graph.predecessors(v))
        if skip_done and v in done:
            continue
        if check_state is not None and states.get(quad[0]) != quad[check_state]:
            continue
        if predecessors is not None and preds and not predecessors(u in done for u in preds):
            continue
        out.add(v)
    return out


READY_MISTAKES: dict[str, Callable[[nx.DiGraph, dict, set], set[str]]] = {
    "`done` is ignored for the node itself: a node already done is returned as ready again (its precondition "
    "may still seem to hold); leave out every node in `done`": lambda g, s, d: _ready_variant(g, s, d, skip_done=False),
    "the predecessors are not checked against `done`: a node is ready only once every predecessor "
    "(graph.predecessors(v)) is in `done`": lambda g, s, d: _ready_variant(g, s, d, predecessors=None),
    "one done predecessor is taken as enough: EVERY predecessor must be done (all, not any)":
        lambda g, s, d: _ready_variant(g, s, d, predecessors=any),
    "the perceived states are not checked: the node's object must be perceived in its precondition state "
    "s = quad[1]": lambda g, s, d: _ready_variant(g, s, d, check_state=None),
    "the consequence s' = quad[3] is checked instead of the precondition s = quad[1]":
        lambda g, s, d: _ready_variant(g, s, d, check_state=3),
}
"""what is wrong -> the ready rule with that mistake (the message `check_ready_nodes` prints where a
wrong answer equals one of them on every case)"""


def _set_of(got) -> set | None:
    try:
        return set(got)
    except TypeError:
        return None


def _show_graph(graph: nx.DiGraph) -> str:
    nodes = "".join(f"\n    {v}: quad {graph.nodes[v]['quad']}, predecessors {sorted(graph.predecessors(v))}" for v in graph)
    return nodes


def check_ready_nodes(student_fn: Callable) -> bool:
    """Check `student_fn(graph, states, done) -> set of nodes` against `GraphPolicy.ready` (held=None).

    `graph`: a precedence graph (networkx.DiGraph) whose nodes carry `graph.nodes[v]["quad"]`
    = (object, state_before, action, state_after); `states`: {object: perceived state};
    `done`: the set of nodes done so far. A node is ready when it is not done, its object is
    perceived in the node's precondition state (quad[1]) and every predecessor is done.
    Return the ready nodes (any iterable of node names; order does not matter).
    """
    _require_callable(student_fn, "check_ready_nodes")
    cases = _ready_cases()
    for name, graph, states, done in cases:
        ok, got = _call(student_fn, (graph.copy(), dict(states), set(done)), {}, repr(name))
        if not ok:
            return False
        expected = set(GraphPolicy(graph).ready(states, done, held=None))
        try:
            nodes = set(got)
        except TypeError:
            print(f"wrong on case {name!r}: expected a set of node names, got {got!r}")
            return False
        if nodes != expected:
            shown = _show_graph(graph) if len(graph) <= 6 else f" ({len(graph)} nodes)"
            why = _diagnosis(student_fn, [(g, st, d) for _, g, st, d in cases], READY_MISTAKES,
                             lambda got, wrong: _set_of(got) == wrong,
                             copy=lambda args: (args[0].copy(), dict(args[1]), set(args[2])))
            print(f"wrong on case {name!r}:\n  graph:{shown}\n  states = {states}\n  done = {sorted(done)}"
                  f"\n  expected {sorted(expected)}\n  got      {sorted(map(str, nodes))}"
                  f"\n  missing {sorted(expected - nodes)}, extra {sorted(map(str, nodes - expected))}{why}")
            return False
    print(f"correct: your ready nodes match GraphPolicy.ready on all {len(cases)} cases")
    return True
