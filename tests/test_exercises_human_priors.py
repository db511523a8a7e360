"""The checkers of notebook 05: they accept right answers, reject wrong ones without raising."""
from __future__ import annotations

import pytest

from vgpl_edu.exercises.human_priors import _edge_cases, _ready_cases, check_edge_rule, check_ready_nodes
from vgpl_edu.graphs.precedence import demo_edges


# ---------------------------------------------------------------------------- the edge rule
def edges(demo):
    produced, out = {}, []
    for obj, before, action, after in demo:
        node = f"{action} {obj}"
        cause = produced.get((obj, before))
        if cause is not None and cause != node:
            out.append((cause, node))
        produced[(obj, after)] = node
    return out


def edges_scan_back(demo):  # a second correct solution: search backwards for the latest producer
    out = set()
    for i, (obj, before, action, _) in enumerate(demo):
        for o, _, a, s2 in reversed(demo[:i]):
            if (o, s2) == (obj, before):
                if f"{a} {o}" != f"{action} {obj}":
                    out.add((f"{a} {o}", f"{action} {obj}"))
                break
    return sorted(out, reverse=True)  # any order, as a sorted list


def edges_previous_on_object(demo):  # wrong: the previous action on the same object, whatever its state
    last, out = {}, []
    for obj, _, action, _ in demo:
        node = f"{action} {obj}"
        if obj in last and last[obj] != node:
            out.append((last[obj], node))
        last[obj] = node
    return out


def edges_state_only(demo):  # wrong: matches the state name and forgets the object
    produced, out = {}, []
    for obj, before, action, after in demo:
        node = f"{action} {obj}"
        if before in produced and produced[before] != node:
            out.append((produced[before], node))
        produced[after] = node
    return out


def edges_first_producer(demo):  # wrong: the earliest producer instead of the most recent one
    produced, out = {}, []
    for obj, before, action, after in demo:
        node = f"{action} {obj}"
        cause = produced.get((obj, before))
        if cause is not None and cause != node:
            out.append((cause, node))
        produced.setdefault((obj, after), node)
    return out


def edges_self_loops(demo):  # wrong: keeps the edge from a node to itself
    produced, out = {}, []
    for obj, before, action, after in demo:
        node = f"{action} {obj}"
        if (obj, before) in produced:
            out.append((produced[(obj, before)], node))
        produced[(obj, after)] = node
    return out


def edges_reversed(demo):  # wrong: edges point backwards
    return [(v, u) for u, v in edges(demo)]


def edges_not_pairs(demo):  # wrong type: node names instead of pairs
    return [v for _, v in edges(demo)]


def edges_raises(demo):
    return demo[0][0] + 1  # TypeError on every demo


def not_implemented(*args):
    raise NotImplementedError


def test_reference_is_the_rule_by_hand():
    demo = [("cucumber", "whole", "peel", "peeled"), ("tomato", "whole", "cut", "chopped"),
            ("cucumber", "peeled", "cut", "chopped"), ("tomato", "chopped", "place", "in bowl")]
    assert demo_edges(demo) == [("peel cucumber", "cut cucumber"), ("cut tomato", "place tomato")]
    kinds = {name for name, _ in _edge_cases()}
    assert any("two steps back" in k for k in kinds) and any("initial" in k for k in kinds)
    assert any("repeated objects" in k for k in kinds) and any("demonstrate(" in k for k in kinds)


@pytest.mark.parametrize("fn", [edges, edges_scan_back])
def test_check_edge_rule_accepts_correct(fn, capsys):
    assert check_edge_rule(fn) is True
    assert "correct" in capsys.readouterr().out


@pytest.mark.parametrize("fn", [edges_previous_on_object, edges_state_only, edges_first_producer, edges_self_loops,
                                edges_reversed, edges_not_pairs, edges_raises])
def test_check_edge_rule_rejects_wrong(fn, capsys):
    assert check_edge_rule(fn) is False
    out = capsys.readouterr().out
    assert "wrong on case" in out and "correct:" not in out


def edges_previous_only(demo):  # wrong: looks only at the action just before (misses "another object in between")
    out = []
    for (o, _, a, s2), (obj, before, action, _) in zip(demo, demo[1:]):
        if (o, s2) == (obj, before) and f"{a} {o}" != f"{action} {obj}":
            out.append((f"{a} {o}", f"{action} {obj}"))
    return out


def edges_state_before(demo):  # wrong: matches the precondition against an earlier action's state before
    produced, out = {}, []
    for obj, before, action, after in demo:
        node = f"{action} {obj}"
        cause = produced.get((obj, before))
        if cause is not None and cause != node:
            out.append((cause, node))
        produced[(obj, before)] = node
    return out


@pytest.mark.parametrize("fn, part", [
    (edges_state_only, "the object is left out of the match"),
    (edges_previous_only, "only the action just before is looked at"),
    (edges_previous_on_object, "the previous action on the same object is taken, whatever it produced"),
    (edges_state_before, "the precondition is matched against an earlier action's state BEFORE"),
    (edges_first_producer, "the first producer is kept"),
    (edges_self_loops, "edges from a node to itself are kept"),
    (edges_reversed, "the edges point backwards"),
])
def test_check_edge_rule_names_the_wrong_part(fn, part, capsys):
    assert check_edge_rule(fn) is False
    out = capsys.readouterr().out
    assert f"what is wrong: {part}" in out, out
    assert out.count("what is wrong") == 1


def test_an_unrecognised_mistake_shows_the_case_without_a_guess(capsys):
    def edges_drops_the_last(demo):
        return edges(demo)[:-1]

    assert check_edge_rule(edges_drops_the_last) is False
    out = capsys.readouterr().out
    assert "wrong on case" in out and "what is wrong" not in out


# ---------------------------------------------------------------------------- ready nodes
def ready(graph, states, done):
    return {v for v in graph if v not in done and states.get(graph.nodes[v]["quad"][0]) == graph.nodes[v]["quad"][1]
            and all(u in done for u in graph.predecessors(v))}


def ready_list(graph, states, done):  # a list in graph order is fine too
    return [v for v in graph if v in ready(graph, states, done)]


def ready_ignores_predecessors(graph, states, done):  # wrong: the precondition alone
    return {v for v in graph if v not in done and states.get(graph.nodes[v]["quad"][0]) == graph.nodes[v]["quad"][1]}


def ready_ignores_states(graph, states, done):  # wrong: the graph alone
    return {v for v in graph if v not in done and all(u in done for u in graph.predecessors(v))}


def ready_includes_done(graph, states, done):  # wrong: forgets to drop the done nodes
    return {v for v in graph if states.get(graph.nodes[v]["quad"][0]) == graph.nodes[v]["quad"][1]
            and all(u in done for u in graph.predecessors(v))}


def ready_any_predecessor(graph, states, done):  # wrong: one done predecessor is enough
    preds = lambda v: list(graph.predecessors(v))  # noqa: E731
    return {v for v in graph if v not in done and states.get(graph.nodes[v]["quad"][0]) == graph.nodes[v]["quad"][1]
            and (not preds(v) or any(u in done for u in preds(v)))}


def ready_consequence(graph, states, done):  # wrong: checks the consequence instead of the precondition
    return {v for v in graph if v not in done and states.get(graph.nodes[v]["quad"][0]) == graph.nodes[v]["quad"][3]
            and all(u in done for u in graph.predecessors(v))}


def ready_missing_object_raises(graph, states, done):  # wrong: states[obj] raises KeyError on a missing object
    return {v for v in graph if v not in done and states[graph.nodes[v]["quad"][0]] == graph.nodes[v]["quad"][1]
            and all(u in done for u in graph.predecessors(v))}


def ready_not_iterable(graph, states, done):
    return len(ready(graph, states, done))


def test_ready_cases_cover_the_rule():
    names = [name for name, *_ in _ready_cases()]
    assert any("two predecessors" in n for n in names) and any("missing" in n for n in names)
    assert any("random" in n for n in names) and any("done node" in n for n in names)


@pytest.mark.parametrize("fn", [ready, ready_list])
def test_check_ready_nodes_accepts_correct(fn, capsys):
    assert check_ready_nodes(fn) is True
    assert "correct" in capsys.readouterr().out


@pytest.mark.parametrize("fn", [ready_ignores_predecessors, ready_ignores_states, ready_includes_done,
                                ready_any_predecessor, ready_consequence, ready_missing_object_raises,
                                ready_not_iterable])
def test_check_ready_nodes_rejects_wrong(fn, capsys):
    assert check_ready_nodes(fn) is False
    out = capsys.readouterr().out
    assert "wrong on case" in out and "correct:" not in out


@pytest.mark.parametrize("fn, part", [
    (ready_includes_done, "`done` is ignored for the node itself"),
    (ready_ignores_predecessors, "the predecessors are not checked against `done`"),
    (ready_any_predecessor, "one done predecessor is taken as enough"),
    (ready_ignores_states, "the perceived states are not checked"),
    (ready_consequence, "the consequence s' = quad[3] is checked instead of the precondition"),
])
def test_check_ready_nodes_names_the_wrong_part(fn, part, capsys):
    assert check_ready_nodes(fn) is False
    out = capsys.readouterr().out
    assert f"what is wrong: {part}" in out, out


def test_a_wrong_answer_that_raises_gets_no_guess(capsys):
    assert check_ready_nodes(ready_missing_object_raises) is False
    out = capsys.readouterr().out
    assert "raised KeyError" in out and "what is wrong" not in out


# ---------------------------------------------------------------------------- both
@pytest.mark.parametrize("check", [check_edge_rule, check_ready_nodes])
def test_not_implemented_gets_a_hint(check, capsys):
    assert check(not_implemented) is False
    assert "not implemented yet" in capsys.readouterr().out


@pytest.mark.parametrize("check", [check_edge_rule, check_ready_nodes])
def test_not_callable_is_a_type_error(check):
    with pytest.raises(TypeError, match="expects a function"):
        check("my answer")


def test_checkers_do_not_mutate_what_they_compare(capsys):
    def vandal_edges(demo):
        result = edges(demo)
        demo.clear()
        return result

    def vandal_ready(graph, states, done):
        result = ready(graph, states, done)
        graph.clear()
        states.clear()
        done.clear()
        return result

    assert check_edge_rule(vandal_edges) is True
    assert check_ready_nodes(vandal_ready) is True
