"""Physics: a pymunk space with the house's walls and objects and a circular robot.

The robot moves in discrete actions (the dissertation's action sets): move 0.2 m forward,
backward, left or right, rotate 90 degrees, and, in the 8-action set of chapter 2, tilt the
camera up or down. A move is a swept-circle query (`Space.segment_query_first` with the robot's
radius) from the current position to the target; if it would touch anything, the robot stays
where it was (the task's transition T with "stay on collision").
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import pymunk

from .layout import ROBOT_RADIUS, House

ACTION_SETS: dict[str, tuple[str, ...]] = {
    "nav6": ("move_forward", "move_backward", "move_left", "move_right", "rotate_left", "rotate_right"),
    "search8": ("move_forward", "move_backward", "move_left", "move_right", "rotate_left", "rotate_right",
                "tilt_up", "tilt_down"),
}
# direction of each move relative to the heading, in units of 90 degrees (counter-clockwise)
_MOVE_OFFSET = {"move_forward": 0, "move_left": 1, "move_backward": 2, "move_right": 3}

_TOUCH = 1e-6  # touching an obstacle (to within a micrometre) is not a collision
_ROBOT_CATEGORY = 0b10
_OBSTACLES = pymunk.ShapeFilter(mask=pymunk.ShapeFilter.ALL_MASKS() ^ _ROBOT_CATEGORY)


def action_names(action_set: str) -> tuple[str, ...]:
    """Names of an action set's actions; a clear ValueError for an unknown set."""
    try:
        return ACTION_SETS[action_set]
    except KeyError:
        raise ValueError(f"action_set must be one of {', '.join(map(repr, ACTION_SETS))}; got {action_set!r}") from None


@dataclass(frozen=True)
class MotionConfig:
    """Sizes of the discrete actions."""

    step: float = 0.2  # metres per move
    turn_deg: float = 90.0  # degrees per rotation; 360 / turn_deg headings
    robot_radius: float = ROBOT_RADIUS  # metres
    pitch_levels_deg: tuple[float, ...] = (-30.0, 0.0, 30.0)  # camera pitches reachable by tilting

    def __post_init__(self) -> None:
        if self.step <= 0:
            raise ValueError(f"step must be positive; got {self.step}")
        n = 360.0 / self.turn_deg
        if self.turn_deg <= 0 or abs(n - round(n)) > 1e-9:
            raise ValueError(f"turn_deg must divide 360; got {self.turn_deg}")
        if 0.0 not in self.pitch_levels_deg or list(self.pitch_levels_deg) != sorted(self.pitch_levels_deg):
            raise ValueError(f"pitch_levels_deg must be increasing and contain 0; got {self.pitch_levels_deg}")

    @property
    def num_headings(self) -> int:
        return int(round(360.0 / self.turn_deg))

    @property
    def level_pitch(self) -> int:
        """Index of the level (0 degree) pitch."""
        return self.pitch_levels_deg.index(0.0)


class Pose(NamedTuple):
    """A robot pose: position (m), heading index (heading * turn_deg degrees from east), pitch index."""

    x: float
    y: float
    heading: int
    pitch: int


class RobotWorld:
    """The pymunk space of a house with a kinematic circular robot."""

    def __init__(self, house: House, motion: MotionConfig | None = None) -> None:
        self.house = house
        self.motion = motion or MotionConfig()
        self.space = pymunk.Space()
        for box, _height in house.obstacles():
            shape = pymunk.Poly(self.space.static_body, [(box.x0, box.y0), (box.x1, box.y0), (box.x1, box.y1), (box.x0, box.y1)])
            self.space.add(shape)
        # the house's outer boundary as segments, so nothing leaves the house
        w, h = house.width, house.height
        for a, b in (((0, 0), (w, 0)), ((w, 0), (w, h)), ((w, h), (0, h)), ((0, h), (0, 0))):
            self.space.add(pymunk.Segment(self.space.static_body, a, b, 0.0))
        self.robot = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.robot_shape = pymunk.Circle(self.robot, self.motion.robot_radius)
        self.robot_shape.filter = pymunk.ShapeFilter(categories=_ROBOT_CATEGORY)
        self.space.add(self.robot, self.robot_shape)
        start = house.robot_start
        self.place(Pose(start.x, start.y, start.heading % self.motion.num_headings, self.motion.level_pitch))

    def place(self, pose: Pose) -> None:
        """Put the robot at a pose (no collision check)."""
        self.pose = pose
        self.robot.position = (pose.x, pose.y)
        self.robot.angle = math.radians(pose.heading * self.motion.turn_deg)

    def is_free(self, x: float, y: float) -> bool:
        """True if the robot fits at (x, y) without touching an obstacle."""
        return self.space.segment_query_first((x, y), (x, y), self.motion.robot_radius - _TOUCH, _OBSTACLES) is None

    def can_move(self, x: float, y: float, dx: float, dy: float) -> bool:
        """True if the robot's circle can sweep from (x, y) to (x + dx, y + dy).

        The sweep is queried both ways, so that a move and its reverse are allowed alike (a
        circle that just touches an obstacle at one end would otherwise block one direction).
        """
        r, a, b = self.motion.robot_radius - _TOUCH, (x, y), (x + dx, y + dy)
        return (self.space.segment_query_first(a, b, r, _OBSTACLES) is None
                and self.space.segment_query_first(b, a, r, _OBSTACLES) is None)

    def transition(self, pose: Pose, action: str) -> tuple[Pose, bool]:
        """The pose after `action` from `pose`, and whether the action was blocked.

        Positions are rounded to micrometres so that the lattice's poses are exact keys.
        """
        m = self.motion
        if action in _MOVE_OFFSET:
            angle = math.radians((pose.heading + _MOVE_OFFSET[action] * 90.0 / m.turn_deg) * m.turn_deg)
            dx, dy = m.step * math.cos(angle), m.step * math.sin(angle)
            if not self.can_move(pose.x, pose.y, dx, dy):
                return pose, True
            return Pose(round(pose.x + dx, 6), round(pose.y + dy, 6), pose.heading, pose.pitch), False
        if action == "rotate_left":
            return pose._replace(heading=(pose.heading + 1) % m.num_headings), False
        if action == "rotate_right":
            return pose._replace(heading=(pose.heading - 1) % m.num_headings), False
        if action == "tilt_up":
            top = len(m.pitch_levels_deg) - 1
            return (pose, True) if pose.pitch >= top else (pose._replace(pitch=pose.pitch + 1), False)
        if action == "tilt_down":
            return (pose, True) if pose.pitch <= 0 else (pose._replace(pitch=pose.pitch - 1), False)
        raise ValueError(f"unknown action {action!r}; allowed: {', '.join(ACTION_SETS['search8'])}")

    def step(self, action: str) -> bool:
        """Apply an action to the robot in the space; returns True if it was blocked."""
        pose, blocked = self.transition(self.pose, action)
        self.place(pose)
        return blocked

    def heading_rad(self, pose: Pose) -> float:
        return math.radians(pose.heading * self.motion.turn_deg)

    def pitch_rad(self, pose: Pose) -> float:
        return math.radians(self.motion.pitch_levels_deg[pose.pitch])
