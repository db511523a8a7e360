"""The tabletop world of section 6.2: a pymunk scene of objects with states, a hand, a top-down camera.

Every object is a kinematic pymunk body with a sensor shape; its *state* (whole, chopped, on big
box, in hand, ...) is symbolic and changes only when a primitive action acts on it. What a
primitive does is decided by geometry, not by the task's script: a cut works on the object under
the hand, a carried object becomes "in bowl" / "on <support>" when it is released over that
support and falls back "on table" (or keeps its state) anywhere else. The task's steps say which
(object, state, action) combinations exist; `apply` refuses the others, and counts a *precedence
violation* when a step is done before a step it truly waits for (Task.true_order()).

Coordinates are metres on a 1.2 x 0.8 m table, y = 0 on the side the demonstrator stands; the
camera looks straight down at 200 px per metre (240 x 160 RGB frames).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import pymunk

from .tasks import Task, get_task

TABLE = (1.2, 0.8)  # metres
PX_PER_M = 200
FRAME_SHAPE = (int(TABLE[1] * PX_PER_M), int(TABLE[0] * PX_PER_M), 3)  # (160, 240, 3)
BASES = {"left": (0.3, -0.2), "right": (0.9, -0.2)}  # shoulder / robot arm base, off the table's near edge
GRIP = 0.03  # the hand grasps an object from the side of its shoulder, this far from its centre
TABLE_RGB = (200, 170, 120)
SKIN_RGB = (236, 188, 150)
SLEEVE_RGB = (70, 80, 170)
ROBOT_RGB = (120, 120, 128)
_NOISE = np.random.default_rng(12345).normal(0, 1, (FRAME_SHAPE[0] * 4, *FRAME_SHAPE[1:])).astype(np.float32)
NOISE_OFFSETS = _NOISE.shape[0] - FRAME_SHAPE[0]  # a frame's noise is a window of a fixed bank: cheap, replayable


def add_noise(img: np.ndarray, noise: float, offset: int) -> np.ndarray:
    """Camera noise: `noise` x the bank's standard normal window starting at row `offset`."""
    return np.clip(img + noise * _NOISE[offset:offset + img.shape[0]], 0, 255).astype(np.uint8)


@dataclass(frozen=True)
class Look:
    """How an object is drawn: shape ("circle", "box", "ellipse", "bottle"), size (w, h) in metres,
    colour and the colour of its flesh once peeled or chopped."""

    shape: str
    size: tuple[float, float]
    rgb: tuple[int, int, int]
    flesh: tuple[int, int, int] | None = None

    @property
    def radius(self) -> float:
        return 0.5 * max(self.size)


LOOKS: dict[str, Look] = {
    "cucumber": Look("ellipse", (0.10, 0.04), (40, 110, 45), (175, 215, 120)),
    "tomato": Look("circle", (0.07, 0.07), (215, 40, 35), (240, 110, 80)),
    "lettuce": Look("circle", (0.10, 0.10), (120, 200, 80), (170, 230, 130)),
    "dressing": Look("bottle", (0.035, 0.07), (240, 210, 40)),
    "bowl": Look("circle", (0.22, 0.22), (245, 245, 240)),
    "big box": Look("box", (0.16, 0.16), (120, 75, 40)),
    "small box": Look("box", (0.10, 0.10), (165, 200, 225)),
    "cup": Look("circle", (0.07, 0.07), (40, 90, 210)),
    "ball": Look("circle", (0.04, 0.04), (250, 140, 20)),
    "tray": Look("box", (0.20, 0.13), (90, 90, 95)),
    "red cup": Look("circle", (0.07, 0.07), (200, 30, 90)),
    "lid": Look("circle", (0.045, 0.045), (30, 160, 150)),
}


def support_of(state: str) -> str | None:
    """The object a state puts its object on or in ("on cup" -> "cup", "in bowl" -> "bowl")."""
    for prefix in ("on ", "in "):
        if state.startswith(prefix) and state[len(prefix):] in LOOKS:
            return state[len(prefix):]
    return None


class Tabletop:
    """The tabletop scene of one task: objects and fixtures at a layout, and one hand.

    `hand` is "left" or "right": the side of the shoulder (demonstrator) or of the arm base
    (robot) the hand reaches from; `human` picks how the hand is drawn.
    """

    def __init__(self, task: Task | str, layout: dict, hand: str = "right", human: bool = True,
                 look_jitter: float = 0.0, seed: int = 0) -> None:
        self.task = get_task(task) if isinstance(task, str) else task
        if hand not in BASES:
            raise ValueError(f"hand must be one of {', '.join(map(repr, BASES))}; got {hand!r}")
        names = list(self.task.objects) + list(self.task.fixtures)
        missing = [n for n in names if n not in layout]
        if missing:
            raise ValueError(f"layout: no position for {', '.join(missing)}")
        self.hand_side, self.human = hand, human
        self.base = np.array(BASES[hand])
        self.space = pymunk.Space()
        self.bodies: dict[str, pymunk.Body] = {}
        for name in names:
            body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            body.position = tuple(map(float, layout[name]))
            shape = pymunk.Circle(body, LOOKS[name].radius)
            shape.sensor = True
            shape.item = name  # which object a point query found
            self.space.add(body, shape)
            self.bodies[name] = body
        self.hand_body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.hand_body.position = tuple(self.base + (0.0, 0.35))  # resting just over the near edge
        self.space.add(self.hand_body)
        self.state = dict(self.task.initial())
        self.held: str | None = None
        self.done: list[str] = []  # steps applied so far, in order
        self.violations = 0
        rng = np.random.default_rng(seed)  # per-scene colour jitter (lighting, produce)
        self.tint = {n: rng.uniform(-look_jitter, look_jitter, 3) for n in names}

    # --- geometry -------------------------------------------------------------------------
    @property
    def hand(self) -> np.ndarray:
        return np.array(self.hand_body.position)

    def position(self, name: str) -> np.ndarray:
        return np.array(self.bodies[name].position)

    def contact_point(self, name: str) -> np.ndarray:
        """Where the hand takes hold of an object: GRIP short of its centre, on the shoulder's side."""
        p = self.position(name)
        d = p - self.base
        return p - GRIP * d / (np.linalg.norm(d) + 1e-9)

    def reach_point(self) -> np.ndarray:
        """The point the hand acts on: GRIP beyond it, away from the shoulder (a held object's centre)."""
        d = self.hand - self.base
        return self.hand + GRIP * d / (np.linalg.norm(d) + 1e-9)

    def move_hand(self, target) -> None:
        """Put the hand at `target` (a held object comes along, GRIP beyond it)."""
        self.hand_body.position = tuple(map(float, target))
        if self.held is not None:
            self.bodies[self.held].position = tuple(self.reach_point())
        self.space.step(1 / 10)

    def height(self, name: str) -> int:
        """How many objects it stands on (0 on the table)."""
        support = support_of(self.state.get(name, ""))
        return 0 if support is None or support == "bowl" else 1 + self.height(support)

    def covered(self, name: str) -> bool:
        return any(support_of(s) == name for s in self.state.values())

    def item_at(self, point, radius: float = 0.04) -> str | None:
        """The top-most movable object within `radius` of a point (a pymunk point query)."""
        hits = self.space.point_query(tuple(map(float, point)), radius, pymunk.ShapeFilter())
        items = [h.shape.item for h in hits if getattr(h.shape, "item", None) in self.state]
        return max(items, key=lambda n: (self.height(n), -np.linalg.norm(self.position(n) - point)), default=None)

    def _slot_in_bowl(self, name: str) -> tuple[float, float]:
        objects = [o for o in self.task.objects if o != "dressing"]
        if name not in objects:
            return tuple(self.position("bowl"))
        a = 2 * math.pi * objects.index(name) / max(len(objects), 1)
        return tuple(self.position("bowl") + 0.05 * np.array([math.cos(a), math.sin(a)]))

    # --- what a primitive does --------------------------------------------------------------
    def step_for(self, action: str, name: str | None):
        """The task's step doing `action` on `name` in its current state, or None."""
        return next((s for s in self.task.steps
                     if s.object == name and s.action == action and s.before == self.state.get(name)), None)

    def grasp(self, name: str | None, action: str) -> bool:
        """Take hold of an object for `action` (refused with a full hand, with something on top of
        it, or when the action does not apply to it in its state: the hand lets it be)."""
        if name is None or self.held is not None or self.covered(name) or self.step_for(action, name) is None:
            return False
        self.held = name
        return True

    def release(self, action: str) -> str | None:
        """Let go of the held object where the hand is; returns the resulting state's step or None."""
        name, self.held = self.held, None
        if name is None:
            return None
        point = self.position(name)
        supports = {support_of(s.after) for s in self.task.steps} - {None, name}
        free = [o for o in supports if o == "bowl" or not self.covered(o)]
        near = sorted((float(np.linalg.norm(self.position(o) - point)), o) for o in free)
        landed = next((o for d, o in near if d < LOOKS[o].radius), None)
        if landed is not None:
            target = f"in {landed}" if landed == "bowl" else f"on {landed}"
            if landed != "bowl":
                self.bodies[name].position = self.bodies[landed].position
        else:
            target = "on table" if self.state[name] == "in hand" else self.state[name]
        return self.apply(action, name, after=target)

    def apply(self, action: str, name: str | None, after: str | None = None) -> str | None:
        """Do `action` on object `name`; returns the step done, or None where the world refuses.

        The step must exist in the task with this object, action and the object's current state;
        `after` (where a carried object landed) must be that step's consequence, else the object
        just takes that state (a cup dropped on the table is "on table"). Doing a step before one
        it truly waits for counts a precedence violation.
        """
        if name is None:
            return None
        step = self.step_for(action, name)
        if step is None or (after is not None and after != step.after):
            if after == "on table":  # a carried object let go away from any support
                self.state[name] = after
            return None
        if any(w not in self.done for w in step.waits_for):
            self.violations += 1
        self.state[name] = step.after
        self.done.append(step.name)
        if step.after == "in bowl":
            self.bodies[name].position = self._slot_in_bowl(name)
        return step.name

    def is_goal(self) -> bool:
        return self.state == self.task.goal()

    # --- the camera ---------------------------------------------------------------------------
    def render(self, noise: float = 0.0, rng: np.random.Generator | None = None) -> np.ndarray:
        """The top-down RGB frame (uint8, 160 x 240 x 3); `noise` adds Gaussian pixel noise."""
        img = np.empty(FRAME_SHAPE, np.uint8)
        img[:] = TABLE_RGB
        order = sorted(self.bodies, key=lambda n: (n in self.state, n == self.held, self.height(n) if n in self.state else -1))
        for name in order:
            if name == "dressing" and self.state.get(name) in ("in bowl", "mixed"):
                self._draw_dressing(img, self.state[name])
                continue
            self._draw_item(img, name)
        self._draw_hand(img)
        if noise > 0:
            rng = rng if rng is not None else np.random.default_rng()
            img = add_noise(img, noise, int(rng.integers(NOISE_OFFSETS)))
        return img

    def _px(self, p) -> tuple[int, int]:
        return int(round(p[0] * PX_PER_M)), int(round((TABLE[1] - p[1]) * PX_PER_M))

    def _colour(self, name: str, rgb) -> tuple[int, int, int]:
        return tuple(int(v) for v in np.clip(np.array(rgb) + self.tint[name], 0, 255))

    def _draw_item(self, img: np.ndarray, name: str) -> None:
        look, state = LOOKS[name], self.state.get(name, "")
        p = self.position(name)
        scale = 1.25 if name == self.held else 1.0
        if name == self.held:  # lifted: drawn larger, over its shadow
            cv2.circle(img, self._px(p + (0.025, -0.025)), int(look.radius * PX_PER_M), (80, 60, 45), -1, cv2.LINE_AA)
        c, w, h = self._px(p), int(look.size[0] * PX_PER_M * scale / 2), int(look.size[1] * PX_PER_M * scale / 2)
        rgb = self._colour(name, look.rgb)
        if state in ("chopped", "in bowl", "mixed") and look.flesh is not None:  # pieces
            flesh = self._colour(name, look.flesh)
            for k in range(5):
                a = 2.4 * k
                q = p + (0.6 + 0.1 * k) * look.radius * np.array([math.cos(a), math.sin(a)]) * (0.6 if state != "chopped" else 1.0)
                cv2.circle(img, self._px(q), 4, flesh, -1, cv2.LINE_AA)
                cv2.circle(img, self._px(q), 4, rgb, 1, cv2.LINE_AA)
            return
        if state == "peeled":
            rgb = self._colour(name, look.flesh)
        if look.shape == "circle":
            cv2.circle(img, c, w, rgb, -1, cv2.LINE_AA)
            if name == "bowl":
                cv2.circle(img, c, w, (150, 150, 150), 2, cv2.LINE_AA)
            elif name in ("cup", "red cup"):
                cv2.circle(img, c, max(w - 5, 1), tuple(int(v * 0.6) for v in rgb), -1, cv2.LINE_AA)
        elif look.shape == "ellipse":
            cv2.ellipse(img, c, (w, h), 0, 0, 360, rgb, -1, cv2.LINE_AA)
            if state == "peeled":
                cv2.ellipse(img, c, (w, h), 0, 0, 360, self._colour(name, look.rgb), 2, cv2.LINE_AA)
        elif look.shape == "box":
            cv2.rectangle(img, (c[0] - w, c[1] - h), (c[0] + w, c[1] + h), rgb, -1)
            cv2.rectangle(img, (c[0] - w, c[1] - h), (c[0] + w, c[1] + h), tuple(int(v * 0.7) for v in rgb), 2)
        elif look.shape == "bottle":
            cv2.rectangle(img, (c[0] - w, c[1] - h), (c[0] + w, c[1] + h), rgb, -1)
            cv2.rectangle(img, (c[0] - w // 2, c[1] - h - 5), (c[0] + w // 2, c[1] - h), (60, 60, 60), -1)

    def _draw_dressing(self, img: np.ndarray, state: str) -> None:
        c = self._px(self.position("bowl"))
        rgb = self._colour("dressing", LOOKS["dressing"].rgb)
        if state == "in bowl":
            cv2.circle(img, c, 9, rgb, -1, cv2.LINE_AA)
        else:  # mixed: a swirl over the whole bowl
            for r in (6, 12, 18):
                cv2.ellipse(img, c, (r, r), 30 * r, 0, 270, rgb, 2, cv2.LINE_AA)

    def _draw_hand(self, img: np.ndarray) -> None:
        base, hand = self._px(self.base), self._px(self.hand)
        if self.human:
            cv2.line(img, base, hand, SLEEVE_RGB, 8, cv2.LINE_AA)
            cv2.circle(img, hand, 6, SKIN_RGB, -1, cv2.LINE_AA)
        else:
            cv2.line(img, base, hand, ROBOT_RGB, 6, cv2.LINE_AA)
            cv2.rectangle(img, (hand[0] - 5, hand[1] - 5), (hand[0] + 5, hand[1] + 5), (60, 60, 66), 2)


def random_layout(task: Task | str, rng: np.random.Generator, gap: float = 0.02) -> dict[str, tuple[float, float]]:
    """Start positions (x, y) for every object and fixture of a task, none overlapping."""
    task = get_task(task) if isinstance(task, str) else task
    names = list(task.fixtures) + list(task.objects)
    radius = np.array([LOOKS[n].radius for n in names])
    for _ in range(2000):
        lo, hi = radius[:, None] + 0.02, np.array(TABLE) - radius[:, None] - 0.02
        xy = rng.uniform(lo, hi)
        d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
        need = radius[:, None] + radius[None] + gap
        np.fill_diagonal(d, np.inf)
        if (d >= need).all():
            return {n: (round(float(x), 3), round(float(y), 3)) for n, (x, y) in zip(names, xy)}
    raise RuntimeError(f"could not place the objects of task {task.name!r} on the table")  # pragma: no cover
