"""Chapter 2's object search as tables, so that policy training runs at table-lookup speed.

The world is static and the robot's poses are a lattice, so everything a policy of Figure 2.4
sees at a pose can be computed once per scene:

- the frozen trunk's features of the view at every lattice pose (the detector's trunk, the
  stand-in for the dissertation's ResNet-50), and of each target image;
- the detector's output at every (target, pose): its box area (what the rewards are built on,
  0 where it says "not in view") and the 5 x 5 binary location map of where it puts the
  target (the third input of Figure 2.4);
- the lattice's transition table next_pose[pose, action] (the 8 actions with camera tilt),
  the ground-truth goal poses (the env's success test), RF1's goal size (the 5th largest true
  box, Sec. 2.3.2) and the start poses.

`SceneTables` holds these for one scene (a house and its targets). `TableSearch` steps N
episodes at once through the tables of one or more scenes, as array operations: the training
and test "env" of the A2C agent (`vgpl_edu.agents.a2c`) and of the random walk. Its poses,
goal tests and rewards are those of `ObjectSearchEnv(action_set="search8",
backend="tabulated")` with the reward hooks of `vgpl_edu.rewards` (tests/test_a2c.py checks).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Callable, Sequence

import numpy as np
import torch

from ..envs.object_search import ObjectSearchEnv
from ..evaluation import EpisodeRecord, EvaluationResult
from ..rewards import DetectorAreaTable, goal_area_threshold
from ..vision.detector import TorchThreads, detected_areas
from ..world.catalog import label_of

GRID = 5  # the location map is GRID x GRID
REWARDS = ("ours", "RF1", "RF2", "RF1-true", "none")  # "none": no reward (evaluation, random walk)
RF1_GOAL, RF1_STEP = 10.0, -0.01  # reward function 1: +10 at a goal state, -0.01 elsewhere


def location_maps(prob: np.ndarray, boxes: np.ndarray, threshold: float, n: int = GRID) -> np.ndarray:
    """The detector's binary location maps (N, n * n): a cell is 1 where the predicted box
    (centre x, centre y, w, h, normalised) overlaps it and the presence probability is at
    least `threshold`; all zeros where the target is not detected. Row-major, top row first."""
    prob, boxes = np.asarray(prob), np.asarray(boxes, dtype=np.float64)
    lo, hi = boxes[:, :2] - boxes[:, 2:] / 2, boxes[:, :2] + boxes[:, 2:] / 2  # (N, 2) x and y extents
    edges = np.arange(n) / n  # left / top edge of each cell
    cols = (lo[:, :1] < edges + 1 / n) & (hi[:, :1] > edges)  # (N, n)
    rows = (lo[:, 1:] < edges + 1 / n) & (hi[:, 1:] > edges)
    maps = rows[:, :, None] & cols[:, None, :] & (prob >= threshold)[:, None, None]
    return maps.reshape(len(prob), n * n).astype(np.float32)


@dataclass
class SceneTables:
    """Everything the policy and the rewards need at every lattice pose of one scene."""

    name: str  # the scene's name (house key)
    targets: tuple[str, ...]  # target categories, T of them
    next_pose: np.ndarray  # (P, A) int64 pose after each action (stay on collision)
    view_features: np.ndarray  # (P, D) float32 frozen trunk features of each pose's view
    target_features: np.ndarray  # (T, D) float32 frozen trunk features of each target image
    presence: np.ndarray  # (T, P) float32 the detector's presence probability
    location: np.ndarray  # (T, P, GRID * GRID) float32 the detector's binary location maps
    areas: np.ndarray  # (T, P) float32 the detector's box area in pixels, 0 if not detected
    goal_area: np.ndarray  # (T,) float32 RF1's goal size: the 5th largest true box area (pixels)
    is_goal: np.ndarray  # (T, P) bool ground-truth goal poses (the env's success test)
    min_steps: np.ndarray  # (T, P) int32 minimal steps to the nearest goal pose (-1: unreachable)
    starts: np.ndarray  # (T, P) bool poses an episode may start from (the env's start="random")
    image_pixels: int  # W * H of the camera image (k / image_pixels per pixel of area)

    @property
    def num_poses(self) -> int:
        return self.next_pose.shape[0]

    @property
    def num_actions(self) -> int:
        return self.next_pose.shape[1]

    @property
    def feature_dim(self) -> int:
        return self.view_features.shape[1]

    def select(self, targets: Sequence[str]) -> "SceneTables":
        """The same scene with only some of its targets (in the given order)."""
        targets = (targets,) if isinstance(targets, str) else tuple(targets)
        for t in targets:
            if t not in self.targets:
                raise ValueError(f"targets: {t!r} is not a target of scene {self.name!r}; "
                                 f"allowed: {', '.join(self.targets)}")
        idx = [self.targets.index(t) for t in targets]
        per_target = ("target_features", "presence", "location", "areas", "goal_area", "is_goal", "min_steps",
                      "starts")
        return replace(self, targets=targets, **{f: getattr(self, f)[idx] for f in per_target})

    @property
    def detected_goal(self) -> np.ndarray:
        """(T, P) bool: RF1's goal states as the detector sees them, its box at least `goal_area`."""
        return self.areas >= self.goal_area[:, None]

    def area_table(self) -> DetectorAreaTable:
        """The detector's areas as the area source of the env reward hooks (`vgpl_edu.rewards`)."""
        return DetectorAreaTable(dict(zip(self.targets, self.areas)))


@torch.no_grad()
def build_scene_tables(detector, house, targets: Sequence[str], name: str | None = None,
                       view_transform: Callable[[np.ndarray], np.ndarray] | None = None, **env_kwargs) -> SceneTables:
    """Tables of one scene from a trained `SiameseDetector` (its frozen trunk gives the features).

    house: whatever `ObjectSearchEnv` takes; targets: categories of the house.
    view_transform: applied to the (P, H, W, 3) uint8 views before the trunk and the detector
    see them (e.g. `vgpl_edu.world.sensor.SensorShift()` for the Table 2.2 stand-in); the
    target images and the ground truth are not changed. env_kwargs go to `ObjectSearchEnv`.
    """
    targets = (targets,) if isinstance(targets, str) else tuple(targets)
    env = ObjectSearchEnv(house=house, target=targets, target_as="image", action_set="search8",
                          backend="tabulated", observation=("depth10",), **env_kwargs)
    ctx, lattice = env.ctx, env.lattice
    views = ctx.image_table("rgb")
    if view_transform is not None:
        views = np.ascontiguousarray(view_transform(views))
    with TorchThreads(1):
        detector.eval()
        f_view = detector.embed(views)  # (P, D)
        f_target = detector.embed(np.stack([ctx.target_image(t, env.target_instance) for t in targets]))  # (T, D)
        presence, location, areas = [], [], []
        for j in range(len(targets)):
            logits, boxes = detector.heads(f_view, f_target[j:j + 1].expand(len(f_view), -1))
            prob, boxes = torch.sigmoid(logits).numpy(), boxes.numpy()
            presence.append(prob)
            areas.append(detected_areas(detector, prob, boxes))
            location.append(location_maps(prob, boxes, detector.cfg.threshold))
    level = lattice.pitch == env.motion.level_pitch
    is_goal, dist, starts, goal_area = [], [], [], []
    for t in targets:
        _, flags, d = ctx.goals(t)
        box = ctx.table.boxes[:, label_of(t)].astype(np.float64)
        goal_area.append(goal_area_threshold(box[:, 2] * box[:, 3], ctx.goal_k))
        is_goal.append(flags)
        dist.append(d)
        starts.append(~flags & (d > 0) & level)  # ObjectSearchEnv._start_pose("random")
    return SceneTables(
        name=name or env.house.name, targets=targets, next_pose=lattice.next_pose.astype(np.int64),
        view_features=f_view.numpy().astype(np.float32), target_features=f_target.numpy().astype(np.float32),
        presence=np.stack(presence).astype(np.float32), location=np.stack(location),
        areas=np.stack(areas).astype(np.float32), goal_area=np.array(goal_area, np.float32), is_goal=np.stack(is_goal),
        min_steps=np.stack(dist).astype(np.int32), starts=np.stack(starts),
        image_pixels=env.camera.width * env.camera.height)


def _pad(arrays: list[np.ndarray], length: int, fill=0) -> np.ndarray:
    """Stack arrays whose first axis differs, padding it to `length`."""
    out = np.full((len(arrays), length, *arrays[0].shape[1:]), fill, dtype=arrays[0].dtype)
    for i, a in enumerate(arrays):
        out[i, :len(a)] = a
    return out


class TableSearch:
    """N object-search episodes stepped together through the tables of one or more scenes.

    A task is a (scene, target) pair; each episode draws one uniformly (or is given one), and
    a start pose uniformly among the task's start poses. `step(actions)` moves every episode
    by next_pose, computes the rewards from the detector's areas, and ends an episode at a
    ground-truth goal pose (terminated) or after `max_steps` (truncated). With `autoreset`
    an ended episode restarts in the same call, so the returned state is the new episode's
    first one and `done` marks that no value may be bootstrapped across it (n-step returns).
    Without it, an ended episode stays put and its later actions are ignored (evaluation).

    Rewards (Sec. 2.3.2 and 2.4; a_t = detector box area / image pixels, the image share):
    "ours" r_t = k a_t iff a_t exceeds every earlier a of the episode (a_0 at the start
    included), else 0; "RF2" r_t = k a_t; "RF1" +10 where the detector's box is at least the goal
    size (`SceneTables.detected_goal`), -0.01 elsewhere; "RF1-true" the same at the true goal
    poses (the simulator's goal test: an ablation, not a reward from vision); "none" 0. Every
    episode ends at a true goal pose, whatever its reward.
    """

    def __init__(self, scenes: Sequence[SceneTables], num_envs: int, reward: str = "ours", k: float = 1.0,
                 max_steps: int = 1000, seed: int = 0, autoreset: bool = True) -> None:
        if reward not in REWARDS:
            raise ValueError(f"reward must be one of {', '.join(map(repr, REWARDS))}; got {reward!r}")
        if not scenes:
            raise ValueError("scenes: give at least one SceneTables")
        if num_envs < 1 or max_steps < 1:
            raise ValueError(f"num_envs and max_steps must be positive; got {num_envs}, {max_steps}")
        if len({s.feature_dim for s in scenes}) != 1 or len({s.num_actions for s in scenes}) != 1:
            raise ValueError("scenes: every scene must have the same feature size and action set")
        self.scenes, self.reward, self.k, self.max_steps = list(scenes), reward, float(k), int(max_steps)
        self.num_envs, self.autoreset = int(num_envs), autoreset
        self.rng = np.random.default_rng(seed)
        self.num_actions = scenes[0].num_actions
        self.tasks = [(s, j) for s, sc in enumerate(scenes) for j in range(len(sc.targets))]  # (scene, target)
        self.task_names = [(sc.name, sc.targets[j]) for sc, j in ((self.scenes[s], j) for s, j in self.tasks)]
        P = max(s.num_poses for s in scenes)
        # per scene (S, P, ...) and per task (K, P, ...), padded to the largest scene
        self.next_pose = _pad([s.next_pose for s in scenes], P)
        self.view_features = torch.from_numpy(_pad([s.view_features for s in scenes], P))
        self.target_features = torch.from_numpy(np.stack([scenes[s].target_features[j] for s, j in self.tasks]))
        self.location = torch.from_numpy(_pad([scenes[s].location[j] for s, j in self.tasks], P))
        self.share = _pad([scenes[s].areas[j] / scenes[s].image_pixels for s, j in self.tasks], P)
        self.is_goal = _pad([scenes[s].is_goal[j] for s, j in self.tasks], P, False)
        self.detected_goal = _pad([scenes[s].detected_goal[j] for s, j in self.tasks], P, False)
        self.min_steps = _pad([scenes[s].min_steps[j] for s, j in self.tasks], P, -1)
        self.start_ids = [np.flatnonzero(scenes[s].starts[j]) for s, j in self.tasks]
        for (name, target), ids in zip(self.task_names, self.start_ids):
            if ids.size == 0:
                raise ValueError(f"scene {name!r}, target {target!r}: no start pose")
        self.task_scene = np.array([s for s, _ in self.tasks], dtype=np.int64)
        n = self.num_envs
        self.task, self.pose = np.zeros(n, np.int64), np.zeros(n, np.int64)
        self.steps, self.best = np.zeros(n, np.int64), np.zeros(n)
        self.start_pose, self.active = np.zeros(n, np.int64), np.ones(n, bool)
        self.reset()

    # ------------------------------------------------------------------ episodes
    def reset(self, tasks: np.ndarray | None = None, starts: np.ndarray | None = None) -> None:
        """Start every episode anew: given task indices / start poses, or drawn at random."""
        self._begin(np.arange(self.num_envs), tasks, starts)
        self.active[:] = True

    def _begin(self, idx: np.ndarray, tasks=None, starts=None) -> None:
        if tasks is None:
            tasks = self.rng.integers(len(self.tasks), size=idx.size)
        tasks = np.asarray(tasks, dtype=np.int64)
        if starts is None:
            starts = np.array([self.start_ids[t][self.rng.integers(self.start_ids[t].size)] for t in tasks.tolist()],
                              dtype=np.int64)
        self.task[idx], self.pose[idx], self.start_pose[idx] = tasks, starts, starts
        self.steps[idx] = 0
        self.best[idx] = self.share[tasks, starts]  # the record starts with the view at reset

    def observation(self) -> dict[str, torch.Tensor]:
        """The policy's inputs for the current poses (Figure 2.4): features, map, scene."""
        scene = self.task_scene[self.task]
        return {"view": self.view_features[scene, self.pose], "target": self.target_features[self.task],
                "location": self.location[self.task, self.pose], "scene": torch.from_numpy(scene)}

    def step(self, actions) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Apply one action per episode: rewards (N,), done (N,), and about the episodes that
        ended here: {"ended": their ids, "success", "length" (steps), "task", "start" (pose)}."""
        a = np.asarray(actions, dtype=np.int64)
        if a.shape != (self.num_envs,) or a.min(initial=0) < 0 or a.max(initial=0) >= self.num_actions:
            raise ValueError(f"actions must be {self.num_envs} ints in [0, {self.num_actions}); got {actions!r}")
        act = self.active
        scene = self.task_scene[self.task]
        self.pose = np.where(act, self.next_pose[scene, self.pose, a], self.pose)
        self.steps += act
        share = self.share[self.task, self.pose]
        goal = self.is_goal[self.task, self.pose]
        if self.reward == "ours":  # r_t = k a_t iff a_t > a_{t-1}, ..., a_0
            reward = np.where(share > self.best, self.k * share, 0.0)
            self.best = np.maximum(self.best, share)
        elif self.reward == "RF2":
            reward = self.k * share
        elif self.reward == "RF1":  # the detector's goal test
            reward = np.where(self.detected_goal[self.task, self.pose], RF1_GOAL, RF1_STEP)
        elif self.reward == "RF1-true":  # the simulator's goal test
            reward = np.where(goal, RF1_GOAL, RF1_STEP)
        else:
            reward = np.zeros(self.num_envs)
        reward = np.where(act, reward, 0.0)
        done = act & (goal | (self.steps >= self.max_steps))
        ended = np.flatnonzero(done)
        info = {"ended": ended, "success": goal[ended], "length": self.steps[ended].copy(),
                "task": self.task[ended].copy(), "start": self.start_pose[ended].copy()}
        if self.autoreset and ended.size:
            self._begin(ended)
        elif not self.autoreset:
            self.active = act & ~done
        return reward, done, info


# ---------------------------------------------------------------- evaluation through the tables
Act = Callable[[dict[str, torch.Tensor], np.random.Generator], np.ndarray]


def random_walk(obs: dict[str, torch.Tensor], rng: np.random.Generator, num_actions: int = 8) -> np.ndarray:
    """The random-walk baseline: an action drawn uniformly, whatever the robot sees."""
    return rng.integers(num_actions, size=len(obs["scene"]))


def evaluate_tables(act: Act, scenes: Sequence[SceneTables], episodes_per_target: int = 10, max_steps: int = 5000,
                    seed: int = 0, method: str = "") -> EvaluationResult:
    """Run `episodes_per_target` episodes of every (scene, target) from random starts, all at
    once; an episode ends at a goal pose (success) or after `max_steps` (Sec. 2.4.2).

    act(obs, rng) -> actions for a batch of observations (see `TableSearch.observation`).
    Returns the episodes as `vgpl_edu.evaluation` records: SR is `summary()["SR"]` and AL,
    the average length of the successful episodes, is `summary()["AS"]`.
    """
    if episodes_per_target < 1:
        raise ValueError(f"episodes_per_target must be positive; got {episodes_per_target}")
    rng = np.random.default_rng(seed)
    tasks = np.repeat(np.arange(sum(len(s.targets) for s in scenes)), episodes_per_target)  # task = (scene, target)
    search = TableSearch(scenes, len(tasks), reward="none", max_steps=max_steps, seed=seed, autoreset=False)
    search.reset(tasks=tasks)
    success, length = np.zeros(len(tasks), bool), np.zeros(len(tasks), np.int64)
    while search.active.any():
        _, _, info = search.step(act(search.observation(), rng))
        success[info["ended"]], length[info["ended"]] = info["success"], info["length"]
    records = [EpisodeRecord(episode=i, seed=seed, target=f"{search.task_names[t][0]}/{search.task_names[t][1]}",
                             success=bool(success[i]), steps=int(length[i]),
                             min_steps=int(search.min_steps[t, search.start_pose[i]]), total_reward=0.0,
                             discounted_reward=0.99 ** int(length[i]) if success[i] else 0.0)
               for i, t in enumerate(tasks.tolist())]
    return EvaluationResult(records, method=method)


def summarize(result: EvaluationResult) -> dict[str, Any]:
    """AL (average length of the successful episodes) and SR of an evaluation, rounded."""
    s = result.summary()
    al = s["AS"]
    return {"AL": None if al != al else round(float(al), 1), "SR": round(float(s["SR"]), 4),
            "episodes": int(s["episodes"])}
