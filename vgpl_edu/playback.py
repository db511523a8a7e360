"""Episodes as the animations and the interactive panel show them: one `StepRecord` per time step.

Every chapter keeps what its test loop did in its own form: pose ids (`EpisodeRecord.path`,
chapters 2-5.4.2), grid cells and sub-goals (chapter 5.4.1's episode dicts), viewpoints
(chapter 6.1's `VLNBatch.trajectory`). The builders below turn each of them into the same list
of `StepRecord`s: where the agent is, the first-person images it sees there, the reward, the
target area Phi, whether the goal test holds, and the option or sub-goal that acts (with the
GRG path where there is one). `vgpl_edu.plotting.animate_episode` animates such a list and
`vgpl_edu.interactive.Panel` shows the latest one after every button press.

A record holds its images (a 64 x 48 camera: about 30 KB a step) and a reference to the map it
is drawn on (`HouseMap`, `GridMapView`, `RouteMap`), which draws the path so far on demand, so
a long episode does not keep one map picture per step.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from .world.camera import CameraConfig, Scene, render
from .world.catalog import label_of
from .world.draw import colorize_depth, colorize_semantic, top_down
from .world.gridworld import GOAL_PALETTE, GRID_SIZE, NUM_GOALS, WINDOW, GridMap, draw_grid_map
from .world.layout import House

VIEW_KEYS = ("rgb", "semantic", "depth")
VIEW_TITLES = {"rgb": "RGB", "semantic": "semantic", "depth": "depth", "window": "7x7 view"}


# ---------------------------------------------------------------------------- maps
@dataclass(frozen=True, eq=False)
class HouseMap:
    """A house from above with the lattice's poses (chapters 1-5.4.2): `draw(path)` is
    `world.draw.top_down` with the robot at the path's last pose and its view wedge, the objects named."""

    house: House
    lattice: Any  # world.lattice.Lattice
    goals: tuple[int, ...] = ()
    target: str | None = None
    fov_deg: float = 90.0

    def draw(self, path: Sequence[int]) -> np.ndarray:
        lat = self.lattice
        p = lat.poses[int(path[-1])]
        return top_down(self.house, (p.x, p.y, p.heading), [tuple(lat.xy[int(i)]) for i in path], self.fov_deg,
                        lat.motion.turn_deg, goals=[tuple(lat.xy[i]) for i in self.goals], highlight=self.target, labels=True)


@dataclass(frozen=True, eq=False)
class GridMapView:
    """Chapter 5.4.1's grid map with its designated goal: `draw(path)` of flat cells."""

    grid: GridMap
    goal: int

    def draw(self, path: Sequence[int]) -> np.ndarray:
        cells = [divmod(int(c), GRID_SIZE) for c in path]
        return draw_grid_map(self.grid, goal=self.goal, agent=cells[-1], path=cells)


@dataclass(frozen=True, eq=False)
class RouteMap:
    """Chapter 6.1's navigation graph (`envs.vln.NavGraph`) with a route's goal viewpoint:
    `draw(path)` of viewpoints, headings from `headings` (radians, one per step)."""

    graph: Any  # envs.vln.NavGraph
    goal: int
    headings: tuple[float, ...] = ()
    fov_deg: float = 90.0

    def draw(self, path: Sequence[int]) -> np.ndarray:
        xy = self.graph.xy
        t = len(path) - 1
        theta = self.headings[t] if t < len(self.headings) else 0.0
        v = int(path[-1])
        # top_down takes the heading in units of turn_deg: one degree here
        return top_down(self.graph.house, (xy[v, 0], xy[v, 1], math.degrees(theta)), [tuple(xy[int(i)]) for i in path],
                        self.fov_deg, 1.0, goals=[tuple(xy[self.goal])], labels=True)


MapView = HouseMap | GridMapView | RouteMap


# ---------------------------------------------------------------------------- one step
@dataclass
class StepRecord:
    """What the agent saw and did at time step t (t = 0 is the start, before any action)."""

    t: int
    """Time step: 0 at the start, then one per action."""
    where: int
    """Pose id (houses), flat cell row * 16 + col (grid) or viewpoint (chapter 6.1)."""
    map: MapView
    """The map this episode is drawn on (shared by all its records)."""
    views: dict[str, np.ndarray] = field(default_factory=dict)
    """First-person images, RGB uint8 (H, W, 3): "rgb", "semantic", "depth" or "window"."""
    action: str | None = None
    """Name of the action that led here (None at t = 0)."""
    reward: float | None = 0.0
    """The env's reward for that action (0 at t = 0; None where the episode's source kept no
    per-step rewards, e.g. an `EpisodeRecord.path` rebuilt without `rewards=`)."""
    phi: float | None = None
    """Target area Phi: the target's share of the image (houses; None elsewhere)."""
    success: bool = False
    """Whether the goal test holds here."""
    option: str | None = None
    """The option or sub-goal that chose the action leading to this step, if the agent has one (at
    t = 0, the first option: the one proposed at the start)."""
    grg_path: tuple[str, ...] | None = None
    """The GRG's planned path of sub-goals at this step (chapter 5), if there is one."""

    def caption(self) -> str:
        """One line for a title: the step, the action, the reward, Phi and the goal test."""
        parts = [f"t={self.t}"]
        if self.action is not None:
            parts.append(self.action)
        if self.reward is not None:
            parts.append(f"r={self.reward:g}")
        if self.phi is not None:
            parts.append(f"Phi={self.phi:.3f}")
        parts.append("goal test holds" if self.success else "goal test fails")
        return "  ".join(parts)

    def detail(self) -> str:
        """The option / sub-goal and the GRG path, or ''."""
        out = []
        if self.option is not None:
            out.append(f"option: {self.option}")
        if self.grg_path:
            out.append("GRG path: " + " > ".join(self.grg_path))
        return "   ".join(out)


def map_image(records: Sequence[StepRecord], t: int) -> np.ndarray:
    """The map of `records` with the path up to step t and the agent there."""
    if not 0 <= t < len(records):
        raise ValueError(f"t must be in [0, {len(records)}); got {t}")
    return records[t].map.draw([r.where for r in records[: t + 1]])


def _check_path(path: Sequence[int], what: str, size: int | None = None) -> list[int]:
    """The path as ints; a clear error if it is empty or (with `size`) leaves [0, size)."""
    path = [int(p) for p in path]
    if not path:
        raise ValueError(f"{what}: an empty path; give at least the start")
    if size is not None:
        bad = [p for p in path if not 0 <= p < size]
        if bad:
            raise ValueError(f"{what}: id {bad[0]} out of range; there are {size}")
    return path


def _per_step(values: Sequence | None, n: int, name: str, offset: int = 0) -> list:
    """A per-step list of length n (None where not given); `offset` pads the front (values for
    the actions, t >= 1, have one fewer entry than the path)."""
    if values is None:
        return [None] * n
    values = list(values)
    if len(values) + offset != n:
        raise ValueError(f"{name}: {len(values)} values for a path of {n} steps"
                         f"{' (one per action: the path length minus 1)' if offset else ''}")
    return [None] * offset + values


def _cut(values: Sequence | None, full: int, keep: int) -> list | None:
    """The first `keep` of per-step `values` given for the whole path (`full` of them); other
    lengths pass through, for `_per_step` to reject with a clear message."""
    return None if values is None else list(values)[:keep] if len(values) == full else values


def _images(scene: Scene, camera: CameraConfig, x, y, theta, pitch) -> tuple[list[dict[str, np.ndarray]], np.ndarray]:
    """Camera images at several poses in one batched render, colourised for display, and the
    semantic labels (n, H, W)."""
    out = render(scene, camera, np.asarray(x, float), np.asarray(y, float), np.asarray(theta, float),
                 np.asarray(pitch, float))
    views = [{"rgb": out["rgb"][i], "semantic": colorize_semantic(out["semantic"][i]),
              "depth": colorize_depth(out["depth"][i], camera.max_depth)} for i in range(len(out["rgb"]))]
    return views, out["semantic"]


# ---------------------------------------------------------------------------- builders
def house_records(house: House, lattice, path: Sequence[int], target: str | None = None, *,
                  goals: Sequence[int] = (), is_goal: Sequence[bool] | None = None, camera: CameraConfig | None = None,
                  actions: Sequence[int] | None = None, rewards: Sequence[float] | None = None,
                  options: Sequence[str | None] | None = None, grg_paths: Sequence | None = None,
                  max_steps: int | None = None) -> list[StepRecord]:
    """Records of a house episode from its pose ids (an `EpisodeRecord.path`).

    goals: the target's goal poses (drawn on the map); is_goal: the goal test per lattice pose
    (`WorldContext.goals(target)[1]`), else a pose is a success when it is in `goals`. The
    actions are read off the lattice (the first action that moves between consecutive poses;
    a collision shows as "blocked") unless given. options / grg_paths: one per step of the path;
    rewards: one per action. max_steps keeps the first max_steps + 1 poses.
    """
    path = _check_path(path, "path (lattice pose ids)", len(lattice))
    if max_steps is not None and max_steps + 1 < len(path):  # cut the per-step inputs with the path
        full, keep = len(path), max_steps + 1
        path = path[:keep]
        options, grg_paths = (_cut(v, full, keep) for v in (options, grg_paths))
        actions, rewards = (_cut(v, full - 1, keep - 1) for v in (actions, rewards))
    n = len(path)
    camera = camera or CameraConfig()
    goal_set = set(int(g) for g in goals)
    hmap = HouseMap(house, lattice, tuple(int(g) for g in goals), target, camera.fov_deg)
    views, semantic = _images(Scene.from_house(house), camera, lattice.xy[path, 0], lattice.xy[path, 1],
                              lattice.theta[path], lattice.pitch_rad[path])
    # Phi: the target's share of the image, from the same frames
    phi = (semantic == label_of(target)).reshape(n, -1).mean(axis=1).tolist() if target is not None else [None] * n
    names = _per_step([lattice.actions[a] for a in actions] if actions is not None else None, n, "actions", 1)
    if actions is None:
        nxt = lattice.next_pose
        for t in range(1, n):
            moved = np.flatnonzero(nxt[path[t - 1]] == path[t])
            names[t] = lattice.actions[int(moved[0])] if path[t] != path[t - 1] and moved.size else (
                "blocked" if path[t] == path[t - 1] else "jump")
    rew = _per_step(rewards, n, "rewards", 1)
    opts = _per_step(options, n, "options")
    grg = _per_step(grg_paths, n, "grg_paths")
    flags = [bool(is_goal[p]) for p in path] if is_goal is not None else [p in goal_set for p in path]
    rew = [0.0] + [None if r is None else float(r) for r in rew[1:]]  # None: no per-step reward was kept
    return [StepRecord(t, p, hmap, views[t], names[t], rew[t], phi[t], flags[t], opts[t],
                       tuple(grg[t]) if grg[t] is not None else None) for t, p in enumerate(path)]


def window_image(window: np.ndarray, cell_px: int = 24) -> np.ndarray:
    """The grid agent's 7 x 7 view (18, 7, 7) as a picture: obstacles dark, goals in their
    colour and number, the designated goal framed in black, the agent in the centre."""
    window = np.asarray(window)
    if window.ndim != 3 or window.shape[0] < 3 or window.shape[1] != window.shape[2]:
        raise ValueError(f"window must be (channels, k, k) with obstacle, designated and goal channels; got {window.shape}")
    k, s = window.shape[1], int(cell_px)
    img = np.full((k * s, k * s, 3), 248, np.uint8)
    img[np.repeat(np.repeat(window[0] > 0.5, s, 0), s, 1)] = (55, 55, 60)
    img[::s, :] = img[:, ::s] = (205, 205, 210)
    for g in range(window.shape[0] - 2):
        for r, c in zip(*np.nonzero(window[2 + g] > 0.5)):
            cv2.rectangle(img, (c * s + 1, r * s + 1), (c * s + s - 2, r * s + s - 2),
                          tuple(int(v) for v in GOAL_PALETTE[g % len(GOAL_PALETTE)]), -1)
            cv2.putText(img, str(g), (c * s + s // 4, r * s + 3 * s // 4), cv2.FONT_HERSHEY_SIMPLEX, s / 64,
                        (20, 20, 20), 1, cv2.LINE_AA)
    for r, c in zip(*np.nonzero(window[1] > 0.5)):
        cv2.rectangle(img, (c * s - 1, r * s - 1), (c * s + s, r * s + s), (10, 10, 10), max(s // 6, 2))
    h = k // 2
    cv2.circle(img, (h * s + s // 2, h * s + s // 2), s // 3, (20, 60, 200), -1, cv2.LINE_AA)
    return img


def goal_name(g) -> str:
    """A grid-world GRG node's name: "g3" for goal 3, "random" for node 16 (the back-up random
    sub-goal, `agents.hrl_grg.RANDOM`); a name passes through."""
    if not isinstance(g, (int, np.integer)):
        return str(g)
    return "random" if int(g) == NUM_GOALS else f"g{int(g)}"


def grid_records(map_id: int, goal: int, cells: Sequence[int], *, subgoals: Sequence | None = None,
                 grg_paths: Sequence | None = None) -> list[StepRecord]:
    """Records of a chapter 5.4.1 episode: map id, designated goal and the flat cells visited
    (start first). subgoals: the high level's sub-goal per step (an int goal id or a name);
    grg_paths: the GRG's planned path per step (goal ids or names)."""
    from .envs.goal_grid import ACTIONS, MOVES, _tables

    from .world.gridworld import NUM_MAPS

    cells = _check_path(cells, "cells")
    if not 0 <= int(map_id) < NUM_MAPS:
        raise ValueError(f"map_id must be in [0, {NUM_MAPS}); got {map_id!r}")
    if not 0 <= int(goal) < NUM_GOALS:
        raise ValueError(f"goal must be in [0, {NUM_GOALS}); got {goal!r}")
    bad = [c for c in cells if not 0 <= c < GRID_SIZE * GRID_SIZE]
    if bad:
        raise ValueError(f"cells must be flat cells row * {GRID_SIZE} + col in [0, {GRID_SIZE * GRID_SIZE}); got {bad[0]}")
    t = _tables(int(map_id))  # the env's own per-map tables: the padded channel stack it cuts windows from
    n_cells = GRID_SIZE
    gmap = GridMapView(t.grid, int(goal))
    stack = t.stack.copy()
    stack[1] = stack[2 + int(goal)]
    goal_cell = t.goal_cells[int(goal)]
    w = WINDOW
    subs = _per_step(subgoals, len(cells), "subgoals")
    grg = _per_step(grg_paths, len(cells), "grg_paths")
    out = []
    for i, c in enumerate(cells):
        r, col = divmod(c, n_cells)
        action = None
        if i:
            pr, pc = divmod(cells[i - 1], n_cells)
            d = (r - pr, col - pc)
            action = ACTIONS[MOVES.index(d)] if d in MOVES else "blocked" if d == (0, 0) else "jump"
        out.append(StepRecord(i, c, gmap, {"window": window_image(stack[:, r:r + w, col:col + w])}, action,
                              1.0 if (i and c == goal_cell) else 0.0, None, c == goal_cell,
                              goal_name(subs[i]) if subs[i] is not None else None,
                              tuple(goal_name(g) for g in grg[i]) if grg[i] is not None else None))
    return out


def route_records(graph, route, trajectory: Sequence[int], *, headings: Sequence[float] | None = None,
                  subgoals: Sequence[str | None] | None = None, camera: CameraConfig | None = None,
                  success_radius: float | None = None) -> list[StepRecord]:
    """Records of a chapter 6.1 episode: the viewpoints visited (`VLNBatch.trajectory(b)`).

    The agent looks along its last move (the route's start heading at t = 0) unless
    `headings` (radians, one per step) says otherwise; subgoals: the high level's sub-goal
    (e.g. the most attended words) per step. The goal test is the R2R one: within
    `success_radius` metres (geodesic) of the route's goal.
    """
    from .envs.vln import SUCCESS_RADIUS

    traj = _check_path(trajectory, "trajectory (viewpoints)", len(graph))
    radius = SUCCESS_RADIUS if success_radius is None else float(success_radius)
    if headings is None:
        headings = [route.start_theta] + [graph.heading(a, b) if a != b else None for a, b in zip(traj, traj[1:])]
        for i in range(1, len(headings)):
            headings[i] = headings[i - 1] if headings[i] is None else headings[i]
    headings = [float(h) for h in _per_step(headings, len(traj), "headings")]
    camera = camera or CameraConfig()
    rmap = RouteMap(graph, int(route.goal), tuple(headings), camera.fov_deg)
    xy = graph.xy[traj]
    views = _images(Scene.from_house(graph.house), camera, xy[:, 0], xy[:, 1], headings, np.zeros(len(traj)))[0]
    subs = _per_step(subgoals, len(traj), "subgoals")
    out = []
    for i, v in enumerate(traj):
        action = None if i == 0 else ("stop" if v == traj[i - 1] else f"to viewpoint {v}")
        out.append(StepRecord(i, v, rmap, views[i], action, None, None,
                              bool(graph.distances[v, route.goal] <= radius), subs[i]))
    return out


# ---------------------------------------------------------------------------- a live env
def env_record(env, t: int, obs: dict, info: dict, reward: float = 0.0, action: int | None = None,
               option: str | None = None, grg_path: Sequence | None = None) -> StepRecord:
    """The record of a live `vgpl/` env's current step (what `Panel` shows after each press)."""
    from .envs.goal_grid import ACTIONS, GoalGridEnv
    from .envs.object_search import ObjectSearchEnv

    u = env.unwrapped
    if isinstance(u, GoalGridEnv):
        views = {"window": window_image(obs["window"])}
        where, phi, mview, names = int(info["pose_id"]), None, GridMapView(u.grid, int(info["goal"])), ACTIONS
    elif isinstance(u, ObjectSearchEnv):
        pid = int(info["pose_id"])
        lat = u.lattice
        views = _images(u.ctx.scene, u.camera, lat.xy[[pid], 0], lat.xy[[pid], 1], lat.theta[[pid]],
                        lat.pitch_rad[[pid]])[0][0]
        goal_ids = tuple(int(g) for g in u.ctx.goals(info["target"])[0])
        where, phi, names = pid, float(info["phi"]), u.actions
        mview = HouseMap(u.house, lat, goal_ids, info["target"], u.camera.fov_deg)
    else:
        raise TypeError(f"env_record takes a vgpl/ env (ObjectSearchEnv, ObjectApproachEnv or GoalGridEnv); "
                        f"got {type(u).__name__}")
    return StepRecord(int(t), where, mview, views, None if action is None else names[int(action)], float(reward), phi,
                      bool(info["is_success"]), option, tuple(grg_path) if grg_path is not None else None)


def run_records(env, policy: Callable[[Any, dict], int], seed: int = 0, options: dict | None = None,
                max_steps: int | None = None) -> list[StepRecord]:
    """Reset a `vgpl/` env with `seed` (and `options`), run `policy(obs, info)` until the episode
    ends (or for `max_steps` actions) and return one record per step, the start included."""
    obs, info = env.reset(seed=seed, options=options)
    if callable(getattr(policy, "reset", None)):
        policy.reset(obs, info)
    records = [env_record(env, 0, obs, info)]
    done, t = False, 0
    while not done and (max_steps is None or t < max_steps):
        a = int(policy(obs, info))
        obs, reward, terminated, truncated, info = env.step(a)
        t += 1
        records.append(env_record(env, t, obs, info, reward, a))
        done = terminated or truncated
    return records
