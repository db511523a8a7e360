"""House layouts: rooms, walls with door gaps, objects, the robot's start; JSON and validation.

Everything solid is an axis-aligned box in the plane (metres, x to the east, y to the north),
with a height. That keeps the camera's ray casting one broadcast slab test per frame and the
layout easy to read and edit by hand (`House.to_json`).

A `House` is checked by `House.validate()`, which raises a `ValueError` naming the rule:
an unknown category, an object outside the house, an object overlapping a wall or another
object, a robot start outside the house or inside an obstacle.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .catalog import CATEGORY_NAMES, ROOM_TYPES, WALL_COLORS, category

WALL_HEIGHT = 2.5  # metres, walls reach the ceiling
ROBOT_RADIUS = 0.15  # metres
FACINGS = (0, 90, 180, 270)  # degrees, the direction an object's front looks at
_EPS = 1e-9


@dataclass(frozen=True)
class Box:
    """Axis-aligned rectangle [x0, x1] x [y0, y1] in metres."""

    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def center(self) -> tuple[float, float]:
        return (0.5 * (self.x0 + self.x1), 0.5 * (self.y0 + self.y1))

    def overlaps(self, other: "Box", margin: float = 0.0) -> bool:
        """True if the interiors intersect (touching edges is not an overlap)."""
        return (
            self.x0 < other.x1 + margin - _EPS
            and other.x0 < self.x1 + margin - _EPS
            and self.y0 < other.y1 + margin - _EPS
            and other.y0 < self.y1 + margin - _EPS
        )

    def inside(self, other: "Box") -> bool:
        """True if this box lies within `other`."""
        return (
            self.x0 >= other.x0 - _EPS
            and self.y0 >= other.y0 - _EPS
            and self.x1 <= other.x1 + _EPS
            and self.y1 <= other.y1 + _EPS
        )

    def distance_to_point(self, x: float, y: float) -> float:
        """Euclidean distance from (x, y) to the box (0 inside)."""
        dx = max(self.x0 - x, 0.0, x - self.x1)
        dy = max(self.y0 - y, 0.0, y - self.y1)
        return math.hypot(dx, dy)


@dataclass(frozen=True)
class Room:
    """A rectangular room of a given type."""

    name: str
    type: str
    box: Box


@dataclass(frozen=True)
class Wall:
    """A wall segment: a thin box, coloured by the room it faces."""

    box: Box
    room_type: str = "outer"
    height: float = WALL_HEIGHT


@dataclass(frozen=True)
class PlacedObject:
    """One object instance: category, centre, facing, and an instance id for its appearance."""

    category: str
    x: float
    y: float
    facing: int = 0
    instance: int = 0

    @property
    def box(self) -> Box:
        """Footprint box: the category's width runs along the wall it backs on."""
        w, d = category(self.category).footprint
        hx, hy = (d / 2, w / 2) if self.facing in (0, 180) else (w / 2, d / 2)
        return Box(self.x - hx, self.y - hy, self.x + hx, self.y + hy)

    @property
    def height(self) -> float:
        return category(self.category).height


@dataclass(frozen=True)
class RobotStart:
    """Robot start pose: position in metres, heading index (0 east, 1 north, 2 west, 3 south)."""

    x: float
    y: float
    heading: int = 0


@dataclass
class House:
    """A house: outer size, rooms, walls (with door gaps), objects and the robot's start."""

    width: float
    height: float
    rooms: list[Room]
    walls: list[Wall]
    objects: list[PlacedObject]
    robot_start: RobotStart
    doors: list[Box] = field(default_factory=list)
    name: str = "house"

    # ---------------------------------------------------------------- queries
    @property
    def bounds(self) -> Box:
        return Box(0.0, 0.0, self.width, self.height)

    @property
    def categories(self) -> tuple[str, ...]:
        """Categories present in the house, in catalog order."""
        present = {o.category for o in self.objects}
        return tuple(c for c in CATEGORY_NAMES if c in present)

    def obstacles(self) -> list[tuple[Box, float]]:
        """Every solid box with its height: walls first, then objects."""
        return [(w.box, w.height) for w in self.walls] + [(o.box, o.height) for o in self.objects]

    def room_at(self, x: float, y: float) -> Room | None:
        for room in self.rooms:
            b = room.box
            if b.x0 <= x <= b.x1 and b.y0 <= y <= b.y1:
                return room
        return None

    def fingerprint(self) -> str:
        """A short hash of the layout, used to key caches of lattices and tables."""
        import hashlib

        return hashlib.sha1(self.to_json().encode()).hexdigest()[:16]

    # ---------------------------------------------------------------- validation
    def validate(self, robot_radius: float = ROBOT_RADIUS) -> "House":
        """Check every layout rule; raise a ValueError naming the first one broken."""
        if not (self.width > 0 and self.height > 0):
            raise ValueError(f"house size must be positive; got width={self.width}, height={self.height}")
        bounds = self.bounds
        for room in self.rooms:
            if room.type not in ROOM_TYPES:
                raise ValueError(f"room {room.name!r}: unknown room type {room.type!r}; allowed: {', '.join(ROOM_TYPES)}")
            if not room.box.inside(bounds):
                raise ValueError(f"room {room.name!r} lies outside the house {bounds}")
        for wall in self.walls:
            if wall.room_type not in WALL_COLORS:
                raise ValueError(f"wall {wall.box}: unknown room_type {wall.room_type!r}; allowed: {', '.join(WALL_COLORS)}")
            if not wall.box.inside(bounds):
                raise ValueError(f"wall {wall.box} lies outside the house {bounds}")
        for i, obj in enumerate(self.objects):
            category(obj.category)  # unknown category -> ValueError
            if obj.facing not in FACINGS:
                raise ValueError(f"object {i} ({obj.category}): facing must be one of {FACINGS}; got {obj.facing}")
            box = obj.box
            if not box.inside(bounds):
                raise ValueError(f"object {i} ({obj.category}) at ({obj.x:.2f}, {obj.y:.2f}) lies outside the house {bounds}")
            for wall in self.walls:
                if box.overlaps(wall.box):
                    raise ValueError(f"object {i} ({obj.category}) at ({obj.x:.2f}, {obj.y:.2f}) overlaps a wall at {wall.box}")
            for j, other in enumerate(self.objects[:i]):
                if box.overlaps(other.box):
                    raise ValueError(
                        f"object {i} ({obj.category}) at ({obj.x:.2f}, {obj.y:.2f}) overlaps object {j} ({other.category})"
                    )
        start = self.robot_start
        if start.heading not in (0, 1, 2, 3):
            raise ValueError(f"robot_start.heading must be one of 0, 1, 2, 3; got {start.heading}")
        if not (robot_radius <= start.x <= self.width - robot_radius and robot_radius <= start.y <= self.height - robot_radius):
            raise ValueError(f"robot start ({start.x:.2f}, {start.y:.2f}) lies outside the house {bounds}")
        for box, _ in self.obstacles():
            if box.distance_to_point(start.x, start.y) < robot_radius - 1e-6:
                raise ValueError(f"robot start ({start.x:.2f}, {start.y:.2f}) lies inside an obstacle at {box}")
        return self

    # ---------------------------------------------------------------- JSON
    def to_dict(self) -> dict[str, Any]:
        box = lambda b: [b.x0, b.y0, b.x1, b.y1]  # noqa: E731
        return {
            "format": "vgpl_edu.house/1",
            "name": self.name,
            "width": self.width,
            "height": self.height,
            "rooms": [{"name": r.name, "type": r.type, "box": box(r.box)} for r in self.rooms],
            "walls": [{"box": box(w.box), "room_type": w.room_type, "height": w.height} for w in self.walls],
            "doors": [box(d) for d in self.doors],
            "objects": [
                {"category": o.category, "x": o.x, "y": o.y, "facing": o.facing, "instance": o.instance}
                for o in self.objects
            ],
            "robot_start": {"x": self.robot_start.x, "y": self.robot_start.y, "heading": self.robot_start.heading},
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=1)

    @classmethod
    def from_dict(cls, data: Any) -> "House":
        """Build and validate a house from `to_dict` output; malformed data -> ValueError."""
        try:
            if not isinstance(data, dict):
                raise TypeError(f"expected a JSON object, got {type(data).__name__}")
            box = lambda v: Box(*[float(c) for c in v]) if len(v) == 4 else _bad_box(v)  # noqa: E731
            house = cls(
                width=float(data["width"]),
                height=float(data["height"]),
                rooms=[Room(str(r["name"]), str(r["type"]), box(r["box"])) for r in data["rooms"]],
                walls=[Wall(box(w["box"]), str(w.get("room_type", "outer")), float(w.get("height", WALL_HEIGHT))) for w in data["walls"]],
                objects=[
                    PlacedObject(str(o["category"]), float(o["x"]), float(o["y"]), int(o.get("facing", 0)), int(o.get("instance", 0)))
                    for o in data["objects"]
                ],
                robot_start=RobotStart(float(data["robot_start"]["x"]), float(data["robot_start"]["y"]), int(data["robot_start"].get("heading", 0))),
                doors=[box(d) for d in data.get("doors", [])],
                name=str(data.get("name", "house")),
            )
        except (KeyError, TypeError, AttributeError, ValueError) as err:
            missing = f"missing field {err}" if isinstance(err, KeyError) else str(err)
            raise ValueError(f"malformed layout JSON: {missing}") from None
        return house.validate()

    @classmethod
    def from_json(cls, text: str) -> "House":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise ValueError(f"malformed layout JSON: {err}") from None
        return cls.from_dict(data)

    def save(self, path: str | Path) -> None:
        """Write the layout as JSON (atomically: a temporary file, then a rename)."""
        from ..utils.io import atomic_write_text

        atomic_write_text(path, self.to_json())

    @classmethod
    def load(cls, path: str | Path) -> "House":
        return cls.from_json(Path(path).read_text())


def _bad_box(value: Any) -> Box:
    raise TypeError(f"a box needs 4 numbers [x0, y0, x1, y1]; got {value!r}")
