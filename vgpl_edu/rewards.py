"""The reward functions of chapter 2 (Sec. 2.3.2 and the baselines of Sec. 2.4), each written once.

Each reward is built on the size a_t of the target's bounding box in the robot's view at step
t, as the object recognition module reports it:

- RF1 ("reward function 1"): +10 at a goal state, -0.01 at every other state. A goal state is
  one of the task's goal states, the env's goal test (the dissertation's definition). Its
  ablation "RF1-detector" takes the goal test from the detector instead: a goal state is one
  where the detected box is at least the goal size, the 5th largest ground-truth box of the
  target over the scene (Sec. 2.3.2, `goal_area_threshold`).
- RF2 ("reward function 2"): r_t = k * a_t at every step, larger or not than before.
- ours (the incremental area reward): r_t = k * a_t if and only if a_t > a_{t-1}, ..., a_0,
  otherwise 0, so the discounted return is gamma^i1 k a_i1 + ... + gamma^it k a_it over the
  steps where the largest box so far grows.

The three step functions `rf1_reward`, `rf2_reward` and `incremental_area_reward` work on numpy
arrays (one entry per episode) as well as on single numbers. They are the only implementation:
the single env (`ObjectSearchEnv(reward_fn=...)`), the batched vector env
(`vgpl_edu.envs.vector`) and notebook 01 all call them, through the reward objects below, so an
edit to one of them changes what every policy trains on. `reward_sequence` applies one to a
given sequence of areas (the tests and Figure 2.3).

A reward object (`SparseGoalReward`, `RF1`, `RF2`, `IncrementalAreaReward`) tells an env which
per-pose inputs it needs for a (house, target) (`inputs(ctx, target)`: arrays over the lattice,
looked up once per episode's target), the state an episode starts with (`start`) and the reward
of a step (`__call__`). Where a_t comes from is an area source with `per_pose(ctx, target)`:

- `GroundTruthArea()`: the target's true visible pixel area, and `GroundTruthBoxArea()`: the
  area w * h of its true bounding box (tests and teaching);
- `DetectorAreaTable`: the detector's box area, precomputed per (target, lattice pose)
  (`vgpl_edu.vision.detector.detector_area_table` builds one), which is what the policy trains
  with: the reward then comes from visual understanding, not from the simulator.

Areas are in pixels of the camera image, so k = 1 / (W * H) turns a_t into the share of the
image the box covers.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any, Protocol

import numpy as np

Inputs = dict[str, np.ndarray]  # a reward's inputs: per pose (P,) arrays, or their values at some poses


# ---------------------------------------------------------------- the rewards, on arrays
def rf1_reward(at_goal, goal_reward: float = 10.0, step_reward: float = -0.01) -> np.ndarray:
    """Reward function 1 (Sec. 2.4): +10 at a goal state, -0.01 elsewhere; `at_goal` bools per episode
    (an array of any shape, or one bool); returns its shape."""
    if np.asarray(at_goal).dtype != np.bool_:
        raise ValueError(f"at_goal must hold bools (whether each episode is at a goal state); got dtype "
                         f"{np.asarray(at_goal).dtype}")
    return np.where(at_goal, goal_reward, step_reward)


def rf2_reward(area, k: float = 1.0) -> np.ndarray:
    """Reward function 2 (Sec. 2.4): r_t = k a_t at every step; `area` a_t per episode (any shape), k >= 0."""
    _check_k(k)
    return k * np.asarray(area, dtype=np.float64)


def incremental_area_reward(area, record, k: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Ours (Sec. 2.3.2): r_t = k a_t iff a_t > a_{t-1}, ..., a_0, else 0.

    area: a_t per episode; record: max(a_0, ..., a_{t-1}) per episode, the same shape (one number
    each for one episode); k >= 0. Returns (r_t, the new record max(a_0, ..., a_t)), that shape.
    """
    _check_k(k)
    area = np.asarray(area, dtype=np.float64)
    if area.shape != np.shape(record):
        raise ValueError(f"record must have area's shape {area.shape} (one record per episode); got "
                         f"{np.shape(record)}")
    reward = np.where(area > record, k * area, 0.0)
    return reward, np.maximum(record, area)


# ---------------------------------------------------------------- checks and sequences
def _check_k(k: float) -> float:
    try:
        k = float(k)
    except (TypeError, ValueError):
        raise ValueError(f"k must be a finite number >= 0; got {k!r}") from None
    if not math.isfinite(k) or k < 0:
        raise ValueError(f"k must be a finite number >= 0; got {k!r}")
    return k


def check_areas(areas: Iterable[float | None], where: str = "areas") -> np.ndarray:
    """Areas as a float array: None or NaN (no detection) read as 0; negative or infinite areas are an error."""
    a = np.array([np.nan if v is None else v for v in areas] if not isinstance(areas, np.ndarray) else areas,
                 dtype=np.float64)
    a = np.where(np.isnan(a), 0.0, a)
    bad = np.flatnonzero((a < 0) | np.isinf(a))
    if bad.size:
        raise ValueError(f"{where}[{bad[0]}] must be a finite number >= 0 (None / NaN = no detection); "
                         f"got {a[bad[0]]!r}")
    return a


def reward_sequence(reward: str, areas: Iterable[float | None] = (), k: float = 1.0,
                    at_goal: Iterable[bool] | None = None) -> list[float]:
    """The rewards r_0, ..., r_T of one reward function along a sequence of areas a_0, ..., a_T.

    reward: "ours" (the record starts at 0, so a first positive area earns k a_0), "RF2", or
    "RF1" (then `at_goal` gives the goal flags). A step with no detection (None, NaN) has area 0.
    """
    if reward == "RF1":
        if at_goal is None:
            raise ValueError("reward_sequence('RF1', ...) needs at_goal, the goal flag of each step")
        return [float(r) for r in rf1_reward(np.asarray(list(at_goal), dtype=bool))]
    if reward not in ("ours", "RF2"):
        raise ValueError(f"reward must be one of 'ours', 'RF1', 'RF2'; got {reward!r}")
    k, a = _check_k(k), check_areas(areas)
    if reward == "RF2":
        return [float(r) for r in rf2_reward(a, k)]
    out, record = [], 0.0
    for a_t in a:  # one step at a time, exactly as an env calls it
        r, record = incremental_area_reward(a_t, record, k)
        out.append(float(r))
    return out


def goal_area_threshold(box_areas: Iterable[float], k: int = 5) -> float:
    """The goal size of Sec. 2.3.2: "the size of the fifth largest bounding box (among all the
    ground-truth bounding box instances)" of a target, from its true box area at every pose.

    A view whose (detected) box is at least this large is a goal state for RF1. Fewer than k
    boxes: the smallest of them; no box at all (every area 0): an error, the target has no goal.
    """
    if int(k) != k or k < 1:
        raise ValueError(f"k must be a positive int; got {k!r}")
    areas = np.asarray(list(box_areas) if not isinstance(box_areas, np.ndarray) else box_areas, dtype=np.float64)
    if areas.ndim != 1 or not np.all(np.isfinite(areas)) or (areas < 0).any():
        raise ValueError("box_areas must be one finite area >= 0 per pose (1-d)")
    boxes = np.sort(areas[areas > 0])
    if boxes.size == 0:
        raise ValueError("box_areas: the target is in no view (every area is 0), so it has no goal size")
    return float(boxes[-min(int(k), boxes.size)])


# ---------------------------------------------------------------- where a_t comes from
class AreaSource(Protocol):
    """Gives a_t at every lattice pose of a house for one target (pixels, 0 = not in view)."""

    def per_pose(self, ctx: Any, target: str) -> np.ndarray: ...


def _house_key(ctx: Any) -> str:
    return ctx.house.name


def _per_target(mapping: Mapping, ctx: Any, target: str, what: str):
    """mapping[(house name, target)] or mapping[target]: per-target values, optionally per house."""
    key = (_house_key(ctx), target)
    if key in mapping:
        return mapping[key]
    if target in mapping:
        return mapping[target]
    raise ValueError(f"{what}: no entry for target {target!r} (nor for {key!r}); has: "
                     f"{', '.join(map(repr, mapping))}")


class GroundTruthArea:
    """The target's true visible pixel area in the view (the simulator's): tests and teaching only."""

    def per_pose(self, ctx: Any, target: str) -> np.ndarray:
        from .world.catalog import label_of

        return ctx.table.areas[:, label_of(target)].astype(np.float64)


class GroundTruthBoxArea:
    """The area w * h (pixels) of the target's true bounding box, the counterpart of a detected box."""

    def per_pose(self, ctx: Any, target: str) -> np.ndarray:
        from .world.catalog import label_of

        box = ctx.table.boxes[:, label_of(target)].astype(np.float64)
        return box[:, 2] * box[:, 3]


class DetectorAreaTable:
    """The detector's box area of each target at each lattice pose.

    areas: {target: array (num_poses,)} or {(house name, target): array} (scenes that share a
    target category), box areas in pixels, 0 where the detector says "not in view".
    """

    def __init__(self, areas: Mapping[Any, np.ndarray]) -> None:
        if not areas:
            raise ValueError("areas: give at least one target's per-pose areas")
        self.areas: dict[Any, np.ndarray] = {}
        for target, arr in areas.items():
            arr = np.asarray(arr, dtype=np.float64)
            if arr.ndim != 1:
                raise ValueError(f"areas[{target!r}] must be one area per pose (1-d); got shape {arr.shape}")
            if not np.all(np.isfinite(arr)) or (arr < 0).any():
                raise ValueError(f"areas[{target!r}] must hold finite areas >= 0")
            arr.flags.writeable = False
            self.areas[target] = arr

    @property
    def targets(self) -> tuple:
        return tuple(self.areas)

    def per_pose(self, ctx: Any, target: str) -> np.ndarray:
        table = _per_target(self.areas, ctx, target, "DetectorAreaTable")
        if len(table) != len(ctx.lattice):
            raise ValueError(f"DetectorAreaTable for {target!r} has {len(table)} poses; the house "
                             f"{_house_key(ctx)!r} has {len(ctx.lattice)}")
        return table


# ---------------------------------------------------------------- reward objects of the envs
class Reward:
    """A reward of the house envs, on arrays.

    An env calls `inputs(ctx, target)` once per (house, target) for per-pose arrays, looks them up
    at the episode's poses, calls `start(x)` at reset (the episode's state, or None) and
    `reward, state = self(x, is_success, state)` at every step; x maps each input to its values
    at the current poses (arrays, one entry per episode; numbers in the single env).
    """

    def inputs(self, ctx: Any, target: str) -> Inputs:
        return {}

    def start(self, x: Inputs):
        return None

    def __call__(self, x: Inputs, is_success, state):  # pragma: no cover - every reward overrides it
        raise NotImplementedError


class SparseGoalReward(Reward):
    """The envs' default reward: 1 on reaching a goal pose, else 0."""

    def __call__(self, x: Inputs, is_success, state):
        return np.where(is_success, 1.0, 0.0), state


class RF1(Reward):
    """Reward function 1: +10 at a goal state, -0.01 at every other state (`rf1_reward`).

    Without `goal_area`, the goal test is the env's success flag (the task's goal states, where an
    episode ends): RF1 as the dissertation defines it, Table 2.1's "RF1". With `goal_area`
    (pixels: one number, or {target: number} / {(house name, target): number}, e.g.
    `goal_area_threshold` of the true boxes), a state is a goal where `area_source` (the
    detector's box area, `DetectorAreaTable`) is at least the goal size: the goal test then
    comes from the detector, Table 2.1's ablation "RF1-detector".
    """

    def __init__(self, goal_reward: float = 10.0, step_reward: float = -0.01,
                 goal_area: float | Mapping[Any, float] | None = None,
                 area_source: AreaSource | None = None) -> None:
        self.goal_reward, self.step_reward = float(goal_reward), float(step_reward)
        if goal_area is not None:
            for key, value in (goal_area.items() if isinstance(goal_area, Mapping) else [(None, goal_area)]):
                if not (isinstance(value, (int, float, np.number)) and math.isfinite(value) and value > 0):
                    where = "goal_area" if key is None else f"goal_area[{key!r}]"
                    raise ValueError(f"{where} must be > 0 pixels (or goal_area=None: the env's goal test); "
                                     f"got {value!r}")
        self.goal_area = goal_area
        self.area_source = area_source if area_source is not None else GroundTruthBoxArea()

    def goal_size(self, ctx: Any, target: str) -> float:
        """RF1's goal size for a target of a house (pixels)."""
        if isinstance(self.goal_area, Mapping):
            return float(_per_target(self.goal_area, ctx, target, "goal_area"))
        return float(self.goal_area)

    def inputs(self, ctx: Any, target: str) -> Inputs:
        if self.goal_area is None:
            return {}
        return {"at_goal": self.area_source.per_pose(ctx, target) >= self.goal_size(ctx, target)}

    def __call__(self, x: Inputs, is_success, state):
        at_goal = is_success if self.goal_area is None else x["at_goal"]
        return rf1_reward(at_goal, self.goal_reward, self.step_reward), state


class RF2(Reward):
    """Reward function 2: r_t = k a_t at every step (`rf2_reward`, a_t from `area_source`)."""

    def __init__(self, k: float = 1.0, area_source: AreaSource | None = None) -> None:
        self.k = _check_k(k)
        self.area_source = area_source if area_source is not None else GroundTruthArea()

    def inputs(self, ctx: Any, target: str) -> Inputs:
        return {"area": self.area_source.per_pose(ctx, target)}

    def __call__(self, x: Inputs, is_success, state):
        return rf2_reward(x["area"], self.k), state


class IncrementalAreaReward(Reward):
    """Ours (Sec. 2.3.2, `incremental_area_reward`): r_t = k a_t iff a_t beats the episode's record.

    The record starts with the view at reset (a_0 earns no reward, as no action led to it), so
    the rewards of an episode are `reward_sequence("ours", [a_0, ..., a_T], k)[1:]`. The record
    is the env's per-episode state, so one reward object may serve any number of envs.
    """

    def __init__(self, k: float = 1.0, area_source: AreaSource | None = None) -> None:
        self.k = _check_k(k)
        self.area_source = area_source if area_source is not None else GroundTruthArea()

    def inputs(self, ctx: Any, target: str) -> Inputs:
        return {"area": self.area_source.per_pose(ctx, target)}

    def start(self, x: Inputs):
        return np.asarray(x["area"], dtype=np.float64).copy()

    def __call__(self, x: Inputs, is_success, state):
        return incremental_area_reward(x["area"], state, self.k)


REWARD_NAMES = ("ours", "RF1", "RF2", "RF1-detector")


def make_reward(name: str, k: float = 1.0, area_source: AreaSource | None = None,
                goal_area: float | Mapping[Any, float] | None = None) -> Reward:
    """Table 2.1's reward functions by name: "ours", "RF2", "RF1" (+10 at the env's goal states,
    the dissertation's RF1) or "RF1-detector" (its ablation: a goal where `area_source` reaches
    `goal_area`). `k` is not RF1's."""
    if name not in REWARD_NAMES:
        raise ValueError(f"reward name must be one of {', '.join(map(repr, REWARD_NAMES))}; got {name!r}")
    if name == "RF1-detector":
        if goal_area is None:
            raise ValueError("reward 'RF1-detector' needs goal_area, the goal size in pixels ('RF1' uses the env's "
                             "goal test)")
        return RF1(goal_area=goal_area, area_source=area_source)
    if name == "RF1":
        return RF1()
    return (IncrementalAreaReward if name == "ours" else RF2)(k=k, area_source=area_source)
