"""A scripted demonstrator: performs a task in any order its true partial order allows.

Each demonstration draws a random linear extension of the task's partial order (a random
ready step at a time), a handedness (left or right: the demonstrator reaches with that hand,
which a replay of the demonstration copies and a graph-driven policy does not need), and a
tabletop layout (where each object starts). Ground-truth quads are kept with the demonstration.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .primitives import CARRY, NO_ACTION, Style, destination, perform, rest
from .tabletop import NOISE_OFFSETS, Tabletop, add_noise, random_layout
from .tasks import Task, get_task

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


def demonstrate(task: Task | str, seed: int, hand: str | None = None, layout: dict | None = None) -> Demonstration:
    """One scripted demonstration of `task` (a random allowed order, hand and layout per seed)."""
    task = get_task(task) if isinstance(task, str) else task
    rng = np.random.default_rng(seed)
    order = sample_order(task, rng)
    hand = hand if hand is not None else HANDS[int(rng.integers(2))]
    if hand not in HANDS:
        raise ValueError(f"hand must be one of {', '.join(map(repr, HANDS))}; got {hand!r}")
    layout = dict(layout) if layout is not None else random_layout(task, rng)
    missing = set(task.objects + task.fixtures) - set(layout)
    if missing:
        raise ValueError(f"layout: no position for {', '.join(sorted(missing))}")
    return Demonstration(task.name, tuple(order), tuple(task.step(n).quad for n in order), hand, layout, seed)


@dataclass
class Video:
    """A rendered demonstration: frames, per-frame action labels, and the ground truth kept beside it.

    `segments[k] = (first, last)` frames of step k (inclusive); `hand_track` is the hand's true
    position per frame; `script[k] = (action, contact, dest)` is what a replay copies: the points
    step k aimed at, relative to the demonstrator's shoulder (dest None for in-place actions).
    """

    demo: Demonstration
    clean: np.ndarray  # (T, 160, 240, 3) uint8, the frames before camera noise
    noise: float  # camera noise level (grey levels)
    noise_offsets: np.ndarray  # (T,) where each frame's noise starts in the fixed bank
    labels: list[str]  # (T,) the primitive acting in each frame, or "none"
    segments: list[tuple[int, int]]
    hand_track: np.ndarray  # (T, 2) metres
    states: list[dict[str, str]]  # (T,) every object's true state in each frame
    positions: np.ndarray  # (T, n_objects, 2) every object's true position (task.objects order)
    script: list[tuple[str, tuple[float, float], tuple[float, float] | None]]

    @cached_property
    def frames(self) -> np.ndarray:
        """(T, 160, 240, 3) uint8: what the camera recorded (clean frames plus their noise)."""
        return np.stack([add_noise(f, self.noise, int(k)) for f, k in zip(self.clean, self.noise_offsets)])

    @property
    def quads(self) -> tuple[tuple[str, str, str, str], ...]:
        return self.demo.quads


def human_style(rng: np.random.Generator) -> Style:
    """A demonstrator's pace and wobble, drawn per demonstration."""
    return Style(speed=float(rng.uniform(0.03, 0.045)), jitter=0.002, act_frames=(7, 13), pause=(1, 4))


def record(demo: Demonstration, noise: float = 4.0, look_jitter: float = 12.0) -> Video:
    """Perform a demonstration in the tabletop world and render every frame.

    `noise`: Gaussian pixel noise (grey levels); `look_jitter`: per-object colour shift per video.
    Deterministic in `demo.seed`.
    """
    task = get_task(demo.task)
    rng = np.random.default_rng([demo.seed, 1])
    world = Tabletop(task, demo.layout, hand=demo.hand, human=True, look_jitter=look_jitter, seed=demo.seed)
    style = human_style(rng)
    frames, offsets, labels, track, states, positions, segments, script = [], [], [], [], [], [], [], []

    def snap(label: str) -> None:
        frames.append(world.render())
        offsets.append(int(rng.integers(NOISE_OFFSETS)))
        labels.append(label)
        track.append(world.hand)
        states.append(dict(world.state))
        positions.append([world.position(o) for o in task.objects])

    snap(NO_ACTION)
    for name in demo.order:
        step = task.step(name)
        contact = world.hand if world.held == step.object else \
            world.contact_point(step.object) + rng.normal(0, 0.004, 2)
        dest = destination(world, step.after) + rng.normal(0, 0.004, 2) if step.action in CARRY else None
        first = None
        for label in perform(world, step.action, contact, dest, style, rng):
            if label != NO_ACTION and first is None:
                first = len(frames)
            snap(label)
        if world.done[-1:] != [name]:
            raise RuntimeError(f"demonstration {demo.task!r} seed {demo.seed}: step {name!r} did not happen")
        segments.append((first, len(frames) - 1))
        script.append((step.action, tuple(contact - world.base), None if dest is None else tuple(dest - world.base)))
    for label in rest(world, style, rng):
        snap(label)
    if not world.is_goal():
        raise RuntimeError(f"demonstration {demo.task!r} seed {demo.seed} did not reach the goal")
    return Video(demo, np.stack(frames), noise, np.array(offsets), labels, segments, np.array(track), states, np.array(positions), script)


def write_mp4(frames: np.ndarray, path, fps: int = 10):
    """Write RGB frames (T, H, W, 3) as an .mp4 for viewing (opencv's mp4v codec); returns the path."""
    import cv2

    h, w = frames.shape[1:3]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
    if not writer.isOpened():
        raise RuntimeError(f"opencv cannot write an mp4 to {path}")
    for frame in frames:
        writer.write(np.ascontiguousarray(frame[:, :, ::-1]))
    writer.release()
    return path
