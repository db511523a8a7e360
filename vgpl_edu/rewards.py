"""The reward functions of chapter 2 (Sec. 2.3.2 and the baselines of Sec. 2.4).

Each reward is built on the size a_t of the target's bounding box in the robot's view at step
t, as the object recognition module reports it:

- RF1 ("reward function 1"): +10 at a goal state, -0.01 at every other state. A goal state is
  one where the detected box is at least the goal size: the 5th largest ground-truth box of
  the target over the scene (Sec. 2.3.2, `goal_area_threshold`).
- RF2 ("reward function 2"): r_t = k * a_t at every step, larger or not than before.
- ours (the incremental area reward): r_t = k * a_t if and only if a_t > a_{t-1}, ..., a_0,
  otherwise 0, so the discounted return is gamma^i1 k a_i1 + ... + gamma^it k a_it over the
  steps where the largest box so far grows.

`incremental_area_reward` computes ours on a given sequence of areas (what the tests and the
notebook's Figure 2.3 use). `RF1`, `RF2` and `IncrementalAreaReward` are the same rewards as
env reward hooks: `ObjectSearchEnv(reward_fn=IncrementalAreaReward(k))` calls `reset(env,
info)` at every reset and `hook(env, info) -> float` at every step.

Where a_t comes from is a separate, pluggable callable `area_source(env, info) -> float`:

- `ground_truth_area`: the target's true pixel area (info["target_area"]), and
  `ground_truth_box_area`: the area w * h of its true bounding box, for tests and teaching;
- `DetectorAreaTable`: the detector's box area, precomputed once per (target, lattice pose)
  (`vgpl_edu.vision.detector.detector_area_table` builds one), which is what the policy
  trains with: the reward then comes from visual understanding, not from the simulator.

Areas are in pixels of the camera image, so k = 1 / (W * H) turns a_t into the share of the
image the box covers.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any, Callable

import numpy as np

AreaSource = Callable[[Any, dict], float]


def _check_k(k: float) -> float:
    try:
        k = float(k)
    except (TypeError, ValueError):
        raise ValueError(f"k must be a finite number >= 0; got {k!r}") from None
    if not math.isfinite(k) or k < 0:
        raise ValueError(f"k must be a finite number >= 0; got {k!r}")
    return k


def _as_area(a: Any, where: str = "area") -> float:
    """An area as a float: None or NaN (no detection) reads as 0; negative areas are an error."""
    if a is None:
        return 0.0
    a = float(a)
    if math.isnan(a):
        return 0.0
    if a < 0 or math.isinf(a):
        raise ValueError(f"{where} must be a finite number >= 0 (None / NaN = no detection); got {a!r}")
    return a


def incremental_area_reward(areas: Iterable[float | None], k: float = 1.0) -> list[float]:
    """Our reward on a sequence of box areas (Sec. 2.3.2): r_t = k a_t iff a_t > a_{t-1}, ..., a_0.

    A step with no detection (None, NaN or 0) has area 0; the record starts at 0, so a first
    area of 0 earns 0 and any first positive area earns k a_0.
    """
    k = _check_k(k)
    rewards, best = [], 0.0
    for t, a in enumerate(areas):
        a = _as_area(a, f"areas[{t}]")
        if a > best:
            rewards.append(k * a)
            best = a
        else:
            rewards.append(0.0)
    return rewards


def rf2_reward(areas: Iterable[float | None], k: float = 1.0) -> list[float]:
    """Reward function 2 on a sequence of areas (Sec. 2.4): r_t = k a_t at every step."""
    k = _check_k(k)
    return [k * _as_area(a, f"areas[{t}]") for t, a in enumerate(areas)]


def rf1_reward(at_goal: Iterable[bool], goal_reward: float = 10.0, step_reward: float = -0.01) -> list[float]:
    """Reward function 1 on a sequence of goal flags (Sec. 2.4): +10 at a goal state, -0.01 elsewhere."""
    return [goal_reward if g else step_reward for g in at_goal]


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
def ground_truth_area(env: Any, info: dict) -> float:
    """The target's true visible pixel area in the view (info["target_area"]): tests and teaching only."""
    return float(info["target_area"])


def ground_truth_box_area(env: Any, info: dict) -> float:
    """The area w * h (pixels) of the target's true bounding box, the counterpart of a detected box."""
    _, _, w, h = info["target_box"]
    return float(w) * float(h)


class DetectorAreaTable:
    """The detector's box area of each target at each lattice pose, looked up by (target, pose_id).

    areas: {target category: array (num_poses,) of box areas in pixels, 0 where the detector
    says "not in view"}. Called as an area source: `table(env, info)` reads
    info["target"] and info["pose_id"].
    """

    def __init__(self, areas: Mapping[str, np.ndarray]) -> None:
        if not areas:
            raise ValueError("areas: give at least one target's per-pose areas")
        self.areas: dict[str, np.ndarray] = {}
        for target, arr in areas.items():
            arr = np.asarray(arr, dtype=np.float64)
            if arr.ndim != 1:
                raise ValueError(f"areas[{target!r}] must be one area per pose (1-d); got shape {arr.shape}")
            if not np.all(np.isfinite(arr)) or (arr < 0).any():
                raise ValueError(f"areas[{target!r}] must hold finite areas >= 0")
            arr.flags.writeable = False
            self.areas[target] = arr

    @property
    def targets(self) -> tuple[str, ...]:
        return tuple(self.areas)

    def area(self, target: str, pose_id: int) -> float:
        """The detector's box area of `target` at pose `pose_id` (pixels)."""
        try:
            table = self.areas[target]
        except KeyError:
            raise ValueError(f"target {target!r} is not in this area table; allowed: {', '.join(self.areas)}") from None
        if not 0 <= pose_id < len(table):
            raise ValueError(f"pose_id must lie in [0, {len(table)}); got {pose_id}")
        return float(table[pose_id])

    def __call__(self, env: Any, info: dict) -> float:
        return self.area(info["target"], int(info["pose_id"]))


# ---------------------------------------------------------------- env reward hooks
class RF1:
    """Reward function 1 as an env hook: +10 at a goal state, -0.01 at every other state.

    With `goal_area` (pixels, e.g. `goal_area_threshold` of the true boxes), a state is a goal
    when `area_source(env, info)` (the detector's box area, `DetectorAreaTable`) is at least
    `goal_area`: the reward then comes from the detector, as at train time in Table 2.1. Without
    it, the goal test is the env's success flag (info["is_success"], the simulator's ground
    truth), where an episode ends: for tests and teaching.
    """

    def __init__(self, goal_reward: float = 10.0, step_reward: float = -0.01, goal_area: float | None = None,
                 area_source: AreaSource = ground_truth_box_area) -> None:
        self.goal_reward, self.step_reward = float(goal_reward), float(step_reward)
        if goal_area is not None:
            goal_area = _as_area(goal_area, "goal_area")
            if goal_area <= 0:
                raise ValueError(f"goal_area must be > 0 pixels (or None: the env's goal test); got {goal_area!r}")
        self.goal_area, self.area_source = goal_area, area_source

    def reset(self, env: Any, info: dict) -> None:  # noqa: D102 - nothing to reset
        pass

    def at_goal(self, env: Any, info: dict) -> bool:
        """Whether this state is a goal for RF1."""
        if self.goal_area is None:
            return bool(info["is_success"])
        return _as_area(self.area_source(env, info), "area_source(env, info)") >= self.goal_area

    def __call__(self, env: Any, info: dict) -> float:
        return self.goal_reward if self.at_goal(env, info) else self.step_reward


class RF2:
    """Reward function 2 as an env hook: r_t = k a_t at every step (a_t from `area_source`)."""

    def __init__(self, k: float = 1.0, area_source: AreaSource = ground_truth_area) -> None:
        self.k = _check_k(k)
        self.area_source = area_source

    def reset(self, env: Any, info: dict) -> None:  # noqa: D102 - memoryless
        pass

    def __call__(self, env: Any, info: dict) -> float:
        return self.k * _as_area(self.area_source(env, info), "area_source(env, info)")


class IncrementalAreaReward:
    """Our reward as an env hook (Sec. 2.3.2): r_t = k a_t iff a_t beats the episode's record.

    The record is the largest area seen in the episode, starting with the view at reset (a_0
    earns no reward, as no action led to it), so the rewards of an episode are
    `incremental_area_reward([a_0, a_1, ..., a_T], k)[1:]`. The record is kept per env, so
    one hook may serve every env of a vector env.
    """

    def __init__(self, k: float = 1.0, area_source: AreaSource = ground_truth_area) -> None:
        self.k = _check_k(k)
        self.area_source = area_source
        self.best: dict[int, float] = {}  # id(env) -> the episode's largest area so far

    def reset(self, env: Any, info: dict) -> None:
        self.best[id(env)] = _as_area(self.area_source(env, info), "area_source(env, info)")

    def __call__(self, env: Any, info: dict) -> float:
        a = _as_area(self.area_source(env, info), "area_source(env, info)")
        if a > self.best.get(id(env), 0.0):
            self.best[id(env)] = a
            return self.k * a
        return 0.0


REWARDS = {"RF1": RF1, "RF2": RF2, "ours": IncrementalAreaReward}


def make_reward(name: str, k: float = 1.0, area_source: AreaSource = ground_truth_area,
                goal_area: float | None = None):
    """The hook of one of Table 2.1's reward functions by name: "RF1", "RF2" or "ours".
    `goal_area` is RF1's goal size (None: the env's goal test); `k` is not RF1's."""
    if name not in REWARDS:
        raise ValueError(f"reward name must be one of {', '.join(map(repr, REWARDS))}; got {name!r}")
    if name == "RF1":
        return RF1(goal_area=goal_area, area_source=area_source) if goal_area is not None else RF1()
    return REWARDS[name](k=k, area_source=area_source)
