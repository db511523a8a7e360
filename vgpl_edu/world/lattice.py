"""The lattice of poses: every pose the robot can reach, shortest paths, goal poses, tables.

States S of the task are the poses reachable from the robot's start on the 0.2 m x 90 degree
lattice (times the camera pitches for the 8-action set), found by breadth-first search with
the physics' collision rule. The transition function T is then a table `next_pose[s, a]`, and
shortest path lengths (minimal steps, for SPL and AS / MS) are BFS distances on it.

Goal poses for a target (chapter 2's rule, used in every chapter): the poses whose target
area in the view is at least the 5th largest area over the house.

`PoseTable` holds the camera's results at every pose (semantic and depth images, optionally
RGB, per-category areas and boxes), so that an environment step can be a table lookup.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from ..utils.checks import check_int, check_shape
from .camera import CameraConfig, Scene, category_areas, render
from .catalog import NUM_CLASSES, label_of
from .layout import House
from .physics import MotionConfig, Pose, RobotWorld, action_names

UNREACHABLE = -1


class Lattice:
    """Reachable poses of a house for an action set, with the transition table T."""

    def __init__(self, house: House, action_set: str = "nav6", motion: MotionConfig | None = None) -> None:
        self.house = house
        self.action_set = action_set
        self.actions = action_names(action_set)
        self.world = RobotWorld(house, motion)
        self.motion = self.world.motion
        start = self.world.pose
        if not self.world.is_free(start.x, start.y):
            raise ValueError(f"robot start ({start.x:.2f}, {start.y:.2f}) lies inside an obstacle")
        poses: list[Pose] = [start]
        index = {start: 0}
        rows: list[list[int]] = []
        queue = deque([start])
        while queue:  # breadth-first search over the collision rule
            pose = queue.popleft()
            row = []
            for action in self.actions:
                nxt, _ = self.world.transition(pose, action)
                if nxt not in index:
                    index[nxt] = len(poses)
                    poses.append(nxt)
                    queue.append(nxt)
                row.append(index[nxt])
            rows.append(row)
        self.poses = poses
        self.index = index
        self.next_pose = np.asarray(rows, dtype=np.int32)  # (num_poses, num_actions)
        self.next_pose.flags.writeable = False
        self.start = 0
        arr = np.asarray(poses, dtype=np.float64)
        self.xy = arr[:, :2]
        self.heading = arr[:, 2].astype(np.int64)
        self.pitch = arr[:, 3].astype(np.int64)

    def __len__(self) -> int:
        return len(self.poses)

    @property
    def theta(self) -> np.ndarray:
        """Heading of every pose in radians."""
        return np.radians(self.heading * self.motion.turn_deg)

    @property
    def pitch_rad(self) -> np.ndarray:
        return np.radians(np.asarray(self.motion.pitch_levels_deg)[self.pitch])

    def pose_id(self, pose: Pose) -> int:
        try:
            return self.index[pose]
        except KeyError:
            raise ValueError(f"pose {pose} is not a reachable lattice pose") from None

    def cells(self) -> np.ndarray:
        """Distinct reachable positions (x, y)."""
        return np.unique(self.xy, axis=0)

    # ---------------------------------------------------------------- shortest paths
    def distances_to(self, goals) -> np.ndarray:
        """Minimal steps from every pose to the nearest of `goals` (UNREACHABLE = -1).

        Multi-source BFS backwards over T, one frontier per step, in numpy.
        """
        goals = np.atleast_1d(np.asarray(goals, dtype=np.int64))
        dist = np.full(len(self), UNREACHABLE, dtype=np.int32)
        if goals.size == 0:
            return dist
        frontier = np.zeros(len(self), dtype=bool)
        frontier[goals] = True
        dist[goals] = 0
        d = 0
        while frontier.any():
            d += 1
            reaches = frontier[self.next_pose].any(axis=1)  # poses with a move into the frontier
            frontier = reaches & (dist == UNREACHABLE)
            dist[frontier] = d
        return dist

    def distances_from(self, source: int) -> np.ndarray:
        """Minimal steps from `source` to every pose (UNREACHABLE = -1), BFS forwards over T."""
        dist = np.full(len(self), UNREACHABLE, dtype=np.int32)
        dist[source] = 0
        frontier = np.array([source])
        d = 0
        while frontier.size:
            d += 1
            nxt = np.unique(self.next_pose[frontier].ravel())
            nxt = nxt[dist[nxt] == UNREACHABLE]
            dist[nxt] = d
            frontier = nxt
        return dist

    def shortest_path(self, source: int, goals) -> tuple[list[int], list[int]]:
        """A shortest path from `source` to the nearest goal: (pose ids, action indices)."""
        to_goal = self.distances_to(goals)
        if to_goal[source] == UNREACHABLE:
            raise ValueError(f"no goal pose is reachable from pose {source}")
        path, actions = [source], []
        while to_goal[path[-1]] > 0:
            nxt = self.next_pose[path[-1]]
            a = int(np.argmin(np.where(to_goal[nxt] >= 0, to_goal[nxt], np.iinfo(np.int32).max)))
            actions.append(a)
            path.append(int(nxt[a]))
        return path, actions

    def to_networkx(self):
        """The lattice as a networkx DiGraph (edge attribute `action`; self-loops dropped)."""
        import networkx as nx

        g = nx.DiGraph()
        g.add_nodes_from(range(len(self)))
        for s, row in enumerate(self.next_pose):
            for a, t in enumerate(row):
                if t != s and not g.has_edge(s, int(t)):
                    g.add_edge(s, int(t), action=self.actions[a])
        return g


def goal_poses(areas: np.ndarray, k: int = 5) -> np.ndarray:
    """Ids of the goal poses: target area at least the k-th largest area (and above zero).
    areas: (P,) the target's area (pixels, >= 0) at every pose; k: a positive int (the 5 of the rule)."""
    areas = np.asarray(areas)
    check_shape("areas", areas, ("P",))
    if areas.dtype == np.bool_ or not np.issubdtype(areas.dtype, np.number):
        raise ValueError(f"areas must hold numbers (pixels per pose), got dtype {areas.dtype}")
    check_int("k", k, 1, what=" (the k-th largest area is the goal threshold)")
    if areas.size and areas.min() < 0:
        raise ValueError(f"areas must be >= 0 (pixels per pose), got {areas.min()} at pose {int(areas.argmin())}")
    if areas.size == 0 or areas.max() <= 0:
        return np.zeros(0, dtype=np.int64)
    threshold = np.sort(areas)[-min(k, areas.size)]
    return np.flatnonzero((areas >= threshold) & (areas > 0))


def all_bounding_boxes(semantic: np.ndarray) -> np.ndarray:
    """Box (x, y, w, h) of every semantic class in each image: (n, H, W) -> (n, NUM_CLASSES, 4)."""
    n, H, W = semantic.shape
    sem = semantic.astype(np.int64)
    cols = np.zeros((n, NUM_CLASSES, W), dtype=bool)
    rows = np.zeros((n, NUM_CLASSES, H), dtype=bool)
    img = np.arange(n)[:, None, None]
    cols[img, sem, np.arange(W)[None, None, :]] = True
    rows[img, sem, np.arange(H)[None, :, None]] = True
    x0, x1 = np.argmax(cols, -1), W - 1 - np.argmax(cols[..., ::-1], -1)
    y0, y1 = np.argmax(rows, -1), H - 1 - np.argmax(rows[..., ::-1], -1)
    box = np.stack([x0, y0, x1 - x0 + 1, y1 - y0 + 1], -1)
    return np.where(cols.any(-1)[..., None], box, 0).astype(np.int16)


@dataclass
class PoseTable:
    """The camera's results at every lattice pose (index = pose id)."""

    areas: np.ndarray  # (P, NUM_CLASSES) int32 visible pixel area of every class
    boxes: np.ndarray  # (P, NUM_CLASSES, 4) int16 bounding boxes (x, y, w, h)
    semantic: np.ndarray | None = None  # (P, H, W) uint8
    depth: np.ndarray | None = None  # (P, H, W) float32
    rgb: np.ndarray | None = None  # (P, H, W, 3) uint8

    def goal_poses(self, target: str, k: int = 5) -> np.ndarray:
        return goal_poses(self.areas[:, label_of(target)], k)


def render_poses(lattice: Lattice, scene: Scene, camera: CameraConfig, ids, rgb: bool = True) -> dict[str, np.ndarray]:
    """Render the camera at the given pose ids (a batch)."""
    ids = np.asarray(ids)
    return render(scene, camera, lattice.xy[ids, 0], lattice.xy[ids, 1], lattice.theta[ids], lattice.pitch_rad[ids], rgb=rgb)


def build_pose_table(lattice: Lattice, camera: CameraConfig | None = None, keep_images: bool = True,
                     rgb: bool = False, chunk: int = 64) -> PoseTable:
    """Render every lattice pose in chunks; keep areas and boxes, and the images if asked."""
    camera = camera or CameraConfig()
    scene = Scene.from_house(lattice.house)
    P = len(lattice)
    areas = np.zeros((P, NUM_CLASSES), dtype=np.int32)
    boxes = np.zeros((P, NUM_CLASSES, 4), dtype=np.int16)
    sem = np.zeros((P, camera.height, camera.width), dtype=np.uint8) if keep_images else None
    dep = np.zeros((P, camera.height, camera.width), dtype=np.float32) if keep_images else None
    col = np.zeros((P, camera.height, camera.width, 3), dtype=np.uint8) if rgb else None
    for lo in range(0, P, chunk):
        ids = np.arange(lo, min(lo + chunk, P))
        out = render_poses(lattice, scene, camera, ids, rgb=rgb)
        areas[ids] = category_areas(out["semantic"])
        boxes[ids] = all_bounding_boxes(out["semantic"])
        if keep_images:
            sem[ids], dep[ids] = out["semantic"], out["depth"]
        if rgb:
            col[ids] = out["rgb"]
    for arr in (areas, boxes, sem, dep, col):
        if arr is not None:
            arr.flags.writeable = False
    return PoseTable(areas, boxes, sem, dep, col)
