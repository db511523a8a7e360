"""Demonstrated tasks of section 6.2: objects with states, primitives, the true partial order.

A task is a set of steps; each step is one object-centric action (object, state_before,
action, state_after) plus the steps it truly waits for (`after`). Most of those waits show in
the object's own states (peel -> cut -> place one cucumber), so the precedence graph's
single-object rule recovers them from demonstrations. The waits that involve a second object
(the dressing goes in only once the vegetables are in the bowl; a cup goes on the small box only
once that box stands on the big one) are listed in `cross_object`: the dissertation's model
cannot see them, and the notebook says so.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx


@dataclass(frozen=True)
class Step:
    """One primitive action on one object, and the steps that must come before it."""

    object: str
    before: str
    action: str
    after: str
    waits_for: tuple[str, ...] = ()  # node names "<action> <object>" that must come first

    @property
    def name(self) -> str:
        return f"{self.action} {self.object}"

    @property
    def quad(self) -> tuple[str, str, str, str]:
        return (self.object, self.before, self.action, self.after)


@dataclass(frozen=True)
class Task:
    """A demonstrated task: its steps and the true partial order over them."""

    name: str
    steps: tuple[Step, ...]
    primitives: tuple[str, ...] = field(default=())
    fixtures: tuple[str, ...] = field(default=())  # things on the table no step moves (the bowl, the big box)
    one_in_hand: bool = False  # a picked object is put down by the very next step (one hand)

    def __post_init__(self) -> None:
        names = [s.name for s in self.steps]
        if len(set(names)) != len(names):
            raise ValueError(f"task {self.name!r}: step names repeat: {names}")
        for s in self.steps:
            for w in s.waits_for:
                if w not in names:
                    raise ValueError(f"task {self.name!r}: step {s.name!r} waits for unknown step {w!r}")
        if not nx.is_directed_acyclic_graph(self.true_order()):
            raise ValueError(f"task {self.name!r}: its waits form a cycle")

    @property
    def objects(self) -> tuple[str, ...]:
        """The objects the steps act on, in order of first appearance."""
        return tuple(dict.fromkeys(s.object for s in self.steps))

    def goal(self) -> dict[str, str]:
        """The state every object ends in once the task is done."""
        return {s.object: s.after for s in self.steps}

    def initial(self) -> dict[str, str]:
        """The state every object starts in (a state no step produces)."""
        produced = {(s.object, s.after) for s in self.steps}
        return {s.object: s.before for s in self.steps if (s.object, s.before) not in produced}

    def step(self, name: str) -> Step:
        for s in self.steps:
            if s.name == name:
                return s
        raise ValueError(f"task {self.name!r} has no step {name!r}; steps: {', '.join(s.name for s in self.steps)}")

    def true_order(self) -> nx.DiGraph:
        """The true partial order: an edge w -> s for every step s waiting for w."""
        g = nx.DiGraph()
        g.add_nodes_from(s.name for s in self.steps)
        g.add_edges_from((w, s.name) for s in self.steps for w in s.waits_for)
        return g

    def cross_object(self) -> set[tuple[str, str]]:
        """True precedences between steps on different objects: invisible to the single-object rule."""
        by_name = {s.name: s for s in self.steps}
        return {(w, s.name) for s in self.steps for w in s.waits_for if by_name[w].object != s.object}

    def allows(self, order: list[str]) -> bool:
        """True if `order` (step names) does every step once and respects the partial order
        (and, with `one_in_hand`, puts a picked object down at the very next step)."""
        if sorted(order) != sorted(s.name for s in self.steps):
            return False
        position = {n: i for i, n in enumerate(order)}
        if not all(position[u] < position[v] for u, v in self.true_order().edges):
            return False
        if self.one_in_hand:
            for i, name in enumerate(order):
                step = self.step(name)
                if step.after == "in hand" and (i + 1 == len(order) or self.step(order[i + 1]).object != step.object):
                    return False
        return True


SALAD = Task(
    "salad",
    steps=(
        Step("cucumber", "whole", "peel", "peeled"),
        Step("cucumber", "peeled", "cut", "chopped", ("peel cucumber",)),
        Step("cucumber", "chopped", "place", "in bowl", ("cut cucumber",)),
        Step("tomato", "whole", "cut", "chopped"),
        Step("tomato", "chopped", "place", "in bowl", ("cut tomato",)),
        Step("lettuce", "whole", "cut", "chopped"),
        Step("lettuce", "chopped", "place", "in bowl", ("cut lettuce",)),
        Step("dressing", "in bottle", "add", "in bowl", ("place cucumber", "place tomato", "place lettuce")),
        Step("dressing", "in bowl", "mix", "mixed", ("add dressing",)),
    ),
    primitives=("peel", "cut", "place", "add", "mix"),
    fixtures=("bowl",),
)

STACKING = Task(
    "stacking",
    steps=(
        Step("small box", "on table", "pick", "in hand"),
        Step("small box", "in hand", "put on top", "on big box", ("pick small box",)),
        Step("cup", "on table", "pick", "in hand", ("put on top small box",)),
        Step("cup", "in hand", "put on top", "on small box", ("pick cup",)),
        Step("ball", "on table", "pick", "in hand", ("put on top cup",)),
        Step("ball", "in hand", "put on top", "on cup", ("pick ball",)),
        Step("red cup", "on table", "pick", "in hand"),  # a second, independent tower
        Step("red cup", "in hand", "put on top", "on tray", ("pick red cup",)),
        Step("lid", "on table", "pick", "in hand", ("put on top red cup",)),
        Step("lid", "in hand", "put on top", "on red cup", ("pick lid",)),
    ),
    primitives=("pick", "put on top"),
    fixtures=("big box", "tray"),
    one_in_hand=True,
)

TASKS = {t.name: t for t in (SALAD, STACKING)}


def get_task(name: str) -> Task:
    try:
        return TASKS[name]
    except KeyError:
        raise ValueError(f"unknown task {name!r}; allowed: {', '.join(TASKS)}") from None
