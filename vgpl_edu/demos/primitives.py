"""The low level: one controller per primitive action, working for any object.

A controller moves the hand to a contact point, acts there with the primitive's own motion
(peel: slow strokes, cut: fast chops, mix: circles, pick: a lift, place / add / put on top: carry
to a destination and let go) and leaves the outcome to the tabletop's geometry. It is a
generator: it yields one frame label per simulation tick ("none" while approaching, the action's
name while acting), so a caller can render and record every frame. The demonstrator's hand and
the robot's gripper use the same controllers; only where they aim differs: the demonstrator
sees the table as it is, the robot where its camera puts the objects (`contact_point` and
`destination` take the position an object is seen at).
"""
from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import numpy as np

from .tabletop import GRIP, Tabletop, support_of

NO_ACTION = "none"  # the frame label while the hand only moves
IN_PLACE = ("peel", "cut", "mix")  # act where the object is
CARRY = ("place", "add", "put on top")  # take the object to a destination and let go
PRIMITIVES = IN_PLACE + CARRY + ("pick",)
HOLD = 3  # still frames at the start and the end of every primitive (the states before / after)


@dataclass(frozen=True)
class Style:
    """How a hand moves."""

    speed: float = 0.035  # metres per frame while moving
    jitter: float = 0.0  # standard deviation (m) of the hand's wobble per frame
    act_frames: tuple[int, int] = (8, 12)  # frames of an in-place action, drawn in [lo, hi)
    pause: tuple[int, int] = (1, 2)  # idle frames before each primitive, drawn in [lo, hi)


ROBOT = Style()  # a steady gripper: no wobble, fixed pace


def approach(world: Tabletop, target, style: Style, rng: np.random.Generator, label: str = NO_ACTION) -> Iterator[str]:
    """Move the hand in a straight line to `target` at `style.speed`, one frame per step."""
    target = np.asarray(target, float)
    while True:
        d = target - world.hand
        n = float(np.linalg.norm(d))
        if n <= style.speed:
            world.move_hand(target)
            yield label
            return
        world.move_hand(world.hand + d / n * style.speed + rng.normal(0, style.jitter, 2))
        yield label


def contact_point(world: Tabletop, xy) -> np.ndarray:
    """Where the hand takes hold of an object seen at table point `xy`: GRIP short of it, on the
    side of the arm's base (`Tabletop.contact_point`, at a position the caller perceived)."""
    xy = np.asarray(xy, float)
    d = xy - world.base
    return xy - GRIP * d / (np.linalg.norm(d) + 1e-9)


def destination(world: Tabletop, after: str, positions: Mapping[str, object] | None = None) -> np.ndarray:
    """Where to hold the hand so a carried object lands in state `after` ("in bowl", "on cup"):
    the contact point of its support, seen at `positions[support]` (default: where it truly is)."""
    support = support_of(after)
    if support is None:
        raise ValueError(f"state {after!r} names no place to carry an object to")
    if positions is None:
        return contact_point(world, world.position(support))
    if support not in positions:
        raise ValueError(f"no position for {support!r}, where state {after!r} puts an object")
    return contact_point(world, positions[support])


def perform(world: Tabletop, action: str, contact, dest=None, style: Style = ROBOT,
            rng: np.random.Generator | None = None) -> Iterator[str]:
    """Do primitive `action` at point `contact` (carry actions: take it to `dest`); yields frame labels.

    What is acted on is whatever the hand reaches at `contact` (a pymunk point query); the
    tabletop decides the outcome. Every primitive starts and ends with HOLD still frames, so the
    state before shows in its first frames and the state after in its last.
    """
    if action not in PRIMITIVES:
        raise ValueError(f"unknown primitive {action!r}; allowed: {', '.join(PRIMITIVES)}")
    if action in CARRY and dest is None:
        raise ValueError(f"primitive {action!r} carries an object: give dest")
    rng = rng if rng is not None else np.random.default_rng(0)
    for _ in range(int(rng.integers(*style.pause))):
        world.move_hand(world.hand)
        yield NO_ACTION
    if world.held is None:
        yield from approach(world, contact, style, rng)
    yield from hold(world, action)  # settle: the state before, seen with the hand still
    n = int(rng.integers(*style.act_frames))
    if action in IN_PLACE:
        target = world.item_at(world.reach_point())
        centre = world.hand
        for i in range(n):
            phase = 2 * math.pi * i / (6 if action != "cut" else 2)
            wobble = {"peel": (0.03 * math.sin(phase), 0.0), "cut": (0.0, 0.012 * math.cos(phase)),
                      "mix": (0.03 * math.cos(phase), 0.03 * math.sin(phase))}[action]
            world.move_hand(centre + wobble)
            yield action
        world.move_hand(centre)
        world.apply(action, target)
    elif action == "pick":
        world.grasp(world.item_at(world.reach_point()), action)
        lift = world.base - world.hand
        lift = 0.01 * lift / (np.linalg.norm(lift) + 1e-9)
        for _ in range(4):
            world.move_hand(world.hand + lift)
            yield action
        world.apply("pick", world.held)
    else:  # carry
        if world.held is None:
            world.grasp(world.item_at(world.reach_point()), action)
        yield from approach(world, dest, style, rng, label=action)
        if action == "add":  # pour
            centre = world.hand
            for i in range(6):
                world.move_hand(centre + (0.01 * (-1) ** i, 0.0))
                yield action
            world.move_hand(centre)
        world.release(action)
    yield from hold(world, action)  # the state after, seen with the hand still


def hold(world: Tabletop, label: str, frames: int = HOLD) -> Iterator[str]:
    """Keep the hand still for a few frames."""
    for _ in range(frames):
        world.move_hand(world.hand)
        yield label


def rest(world: Tabletop, style: Style, rng: np.random.Generator) -> Iterator[str]:
    """Take the hand back to its resting place by the near edge."""
    yield from approach(world, world.base + (0.0, 0.35), style, rng)
