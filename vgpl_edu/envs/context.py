"""Per-house precomputation shared by every env on the same house.

A `WorldContext` holds the lattice (reachable poses and the transition table), the camera's
per-pose table (areas, boxes, and the images the tabulated backend serves), goal poses and
minimal steps per target. Building one costs about a second for a four-room house; it is
cached, so making many envs on one house (vector envs, evaluation) pays it once.
"""
from __future__ import annotations

import os
from collections import OrderedDict
from functools import cached_property
from pathlib import Path

import numpy as np

from ..world.camera import CameraConfig, Scene, target_image
from ..world.catalog import label_of
from ..world.generate import generate_house
from ..world.lattice import Lattice, PoseTable, build_pose_table, goal_poses
from ..world.layout import House
from ..world.physics import MotionConfig
from .observations import check_int, is_int, resize_area, resize_labels

_CACHE: "OrderedDict[tuple, WorldContext]" = OrderedDict()
_CACHE_SIZE = 6


def resolve_house(house) -> House:
    """A House from a House, a seed (an int >= 0: a generated multi-room house) or the path of a
    layout .json (a str or a pathlib.Path)."""
    if isinstance(house, House):
        return house.validate()
    if is_int(house):
        if house < 0:
            raise ValueError(f"house seed must be >= 0; got {house}")
        return generate_house(int(house))
    if isinstance(house, (str, os.PathLike)) and os.fspath(house).endswith(".json"):
        path = Path(house)
        if not path.is_file():
            raise ValueError(f"house: the layout file {str(path)!r} is missing")
        return House.load(path)
    raise ValueError(f"house must be a House, an int seed or a path to a layout .json; got {house!r}")


class WorldContext:
    """Lattice + pose table + per-target goal data for one (house, action set, motion, camera)."""

    def __init__(self, house: House, action_set: str, motion: MotionConfig, camera: CameraConfig, goal_k: int = 5):
        self.house = house
        self.camera = camera
        self.lattice = Lattice(house, action_set, motion)
        self.scene = Scene.from_house(house)
        self.table: PoseTable = build_pose_table(self.lattice, camera, keep_images=True, rgb=False)
        self.goal_k = goal_k
        self._goals: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._images: dict[str, np.ndarray] = {}
        self._lookups: dict[str, tuple[list, list, list, list]] = {}
        self._targets: dict[tuple[str, int], np.ndarray] = {}
        self._starts: dict[tuple[str, str], np.ndarray] = {}
        self.frame_cache: dict[int, dict[str, np.ndarray]] = {}  # live backend's rendered frames

    @classmethod
    def get(cls, house: House, action_set: str, motion: MotionConfig, camera: CameraConfig, goal_k: int = 5) -> "WorldContext":
        """The cached context of these settings (built on first use); `goal_k` a positive int."""
        goal_k = check_int("goal_k", goal_k, 1, what=" (the 5 of the goal rule)")
        key = (house.fingerprint(), action_set, motion, camera, goal_k)
        ctx = _CACHE.get(key)
        if ctx is None:
            ctx = cls(house, action_set, motion, camera, goal_k)
            _CACHE[key] = ctx
            while len(_CACHE) > _CACHE_SIZE:
                _CACHE.popitem(last=False)
        _CACHE.move_to_end(key)
        return ctx

    @cached_property
    def visible(self) -> list[tuple[str, ...]]:
        """Categories visible at every pose (area > 0)."""
        from ..world.catalog import CATEGORY_NAMES

        seen = self.table.areas[:, 3:] > 0
        names = np.array(CATEGORY_NAMES, dtype=object)
        return [tuple(names[row]) for row in seen]

    @cached_property
    def searchable(self) -> tuple[str, ...]:
        """Categories of the house with at least one reachable goal pose."""
        return tuple(c for c in self.house.categories if len(self.goals(c)[0]) > 0)

    @cached_property
    def _position_groups(self) -> tuple[np.ndarray, list[np.ndarray]]:
        _, inverse = np.unique(self.lattice.xy, axis=0, return_inverse=True)
        inverse = inverse.ravel()
        order = np.argsort(inverse, kind="stable")
        groups = np.split(order, np.flatnonzero(np.diff(inverse[order])) + 1)
        return inverse, groups

    def same_position(self, pid: int) -> np.ndarray:
        """Ids of every pose at the position of `pid` (its headings and pitches)."""
        inverse, groups = self._position_groups
        return groups[inverse[pid]]

    def goals(self, target: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(goal pose ids, is-goal flags per pose, minimal steps per pose) of a target."""
        if target not in self._goals:
            ids = goal_poses(self.table.areas[:, label_of(target)], self.goal_k)
            flags = np.zeros(len(self.lattice), dtype=bool)
            flags[ids] = True
            dist = self.lattice.distances_to(ids)
            for a in (flags, dist):
                a.flags.writeable = False
            self._goals[target] = (ids, flags, dist)
        return self._goals[target]

    def start_poses(self, target: str, mode: str = "random") -> np.ndarray:
        """The pose ids an episode may start from (every env draws uniformly among them):
        "random", any level-pitch pose that is not a goal and can reach one; "visible", those
        where the target is in view; "house", the layout's robot start."""
        key = (target, mode)
        if key not in self._starts:
            if mode == "house":
                ids = np.array([self.lattice.start], dtype=np.int64)
            elif mode in ("random", "visible"):
                _, is_goal, dist = self.goals(target)
                ok = ~is_goal & (dist > 0) & (self.lattice.pitch == self.lattice.motion.level_pitch)
                if mode == "visible":
                    ok &= self.table.areas[:, label_of(target)] > 0
                ids = np.flatnonzero(ok)
            else:
                raise ValueError(f"start must be one of 'random', 'visible', 'house'; got {mode!r}")
            if ids.size == 0:
                raise ValueError(f"no start pose with start={mode!r} for target {target!r}")
            ids.flags.writeable = False
            self._starts[key] = ids
        return self._starts[key]

    def nearest_starts(self, target: str, mode: str = "random") -> np.ndarray:
        """`start_poses(target, mode)` ordered by their minimal steps to a goal, nearest first (ties in
        pose order): the order section 5.4.1's curriculum draws from (`observations.curriculum_count`)."""
        key = (target, mode, "nearest")
        if key not in self._starts:
            starts = self.start_poses(target, mode)
            ids = starts[np.argsort(self.goals(target)[2][starts], kind="stable")]
            ids.flags.writeable = False
            self._starts[key] = ids
        return self._starts[key]

    def target_lookups(self, target: str) -> tuple[list, list, list, list]:
        """Python lists per pose for an env's hot path: is-goal, minimal steps, target area, box."""
        if target not in self._lookups:
            _, flags, dist = self.goals(target)
            label = label_of(target)
            boxes = [tuple(b) for b in self.table.boxes[:, label].tolist()]
            self._lookups[target] = (flags.tolist(), dist.tolist(), self.table.areas[:, label].tolist(), boxes)
        return self._lookups[target]

    def image_table(self, key: str, target: str | None = None) -> np.ndarray:
        """The tabulated backend's image of `key` at every pose (built on first use)."""
        if key in ("mask", "mask10"):
            name = f"{key}:{target}"
        else:
            name = key
        if name not in self._images:
            t = self.table
            if key == "semantic":
                arr = t.semantic
            elif key == "depth":
                arr = t.depth
            elif key == "rgb":
                arr = build_pose_table(self.lattice, self.camera, keep_images=False, rgb=True).rgb
            elif key == "semantic10":
                arr = resize_labels(t.semantic)
            elif key == "depth10":
                arr = resize_area(t.depth)
            elif key == "mask":
                arr = (t.semantic == label_of(target)).astype(np.float32)
            elif key == "mask10":
                arr = resize_area((t.semantic == label_of(target)).astype(np.float32))
            else:  # pragma: no cover - keys are validated by the env
                raise KeyError(key)
            arr = np.ascontiguousarray(arr)
            arr.flags.writeable = False
            self._images[name] = arr
        return self._images[name]

    def target_image(self, target: str, instance: int) -> np.ndarray:
        key = (target, instance)
        if key not in self._targets:
            img = target_image(target, instance, self.camera)
            img.flags.writeable = False
            self._targets[key] = img
        return self._targets[key]
