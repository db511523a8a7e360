"""A scripted demonstrator: performs a task in any order its true partial order allows.

Each demonstration draws a random linear extension of the task's partial order (a random
ready step at a time), a handedness (left or right: the demonstrator reaches with that hand,
which a replay of the demonstration copies and a graph-driven policy does not need), and a
tabletop layout (where each object starts). Ground-truth quads are kept with the demonstration.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .tasks import Task, get_task

TABLE = (1.2, 0.8)  # metres, the tabletop
HANDS = ("left", "right")


@dataclass(frozen=True)
class Demonstration:
    """One demonstration: the order of steps, its quads, the hand and the objects' start positions."""

    task: str
    order: tuple[str, ...]
    quads: tuple[tuple[str, str, str, str], ...]
    hand: str
    layout: dict
    seed: int


def sample_order(task: Task, rng: np.random.Generator) -> list[str]:
    """A random order the task allows: repeatedly do a random step whose waits are done."""
    done: list[str] = []
    waits = {s.name: set(s.waits_for) for s in task.steps}
    in_hand: str | None = None
    while len(done) < len(task.steps):
        ready = [n for n, w in waits.items() if n not in done and w <= set(done)]
        if in_hand is not None:  # one hand: the held object's next step comes first
            ready = [n for n in ready if task.step(n).object == in_hand]
        if not ready:
            raise RuntimeError(f"task {task.name!r}: no step can follow {done} (its waits deadlock)")
        name = ready[int(rng.integers(len(ready)))]
        step = task.step(name)
        in_hand = step.object if task.one_in_hand and step.after == "in hand" else None
        done.append(name)
    return done


def random_layout(task: Task, rng: np.random.Generator, min_gap: float = 0.18) -> dict[str, tuple[float, float]]:
    """Start positions (x, y) on the table for every object, at least `min_gap` apart."""
    objects = sorted({s.object for s in task.steps})
    for _ in range(1000):
        xy = rng.uniform((0.1, 0.1), (TABLE[0] - 0.1, TABLE[1] - 0.1), size=(len(objects), 2))
        d = np.linalg.norm(xy[:, None] - xy[None], axis=-1) + np.eye(len(objects))
        if d.min() >= min_gap:
            return {o: (round(float(x), 3), round(float(y), 3)) for o, (x, y) in zip(objects, xy)}
    raise RuntimeError("could not place the objects on the table")  # pragma: no cover


def demonstrate(task: Task | str, seed: int, hand: str | None = None, layout: dict | None = None) -> Demonstration:
    """One scripted demonstration of `task` (a random allowed order, hand and layout per seed)."""
    task = get_task(task) if isinstance(task, str) else task
    rng = np.random.default_rng(seed)
    order = sample_order(task, rng)
    hand = hand if hand is not None else HANDS[int(rng.integers(2))]
    if hand not in HANDS:
        raise ValueError(f"hand must be one of {', '.join(map(repr, HANDS))}; got {hand!r}")
    layout = dict(layout) if layout is not None else random_layout(task, rng)
    missing = {s.object for s in task.steps} - set(layout)
    if missing:
        raise ValueError(f"layout: no position for {', '.join(sorted(missing))}")
    return Demonstration(task.name, tuple(order), tuple(task.step(n).quad for n in order), hand, layout, seed)
