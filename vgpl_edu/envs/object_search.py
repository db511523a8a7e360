"""Object search and object approach in the house world (chapters 2-5).

Both envs share one class: `ObjectApproachEnv` only changes where an episode starts (where
the target is already visible, chapter 4) and its defaults.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Callable

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..rewards import Reward, SparseGoalReward
from ..world.camera import TARGET_INSTANCE, CameraConfig, category_areas, render, visible_categories
from ..world.catalog import CATEGORY_NAMES, category, label_of
from ..world.draw import colorize_depth, colorize_semantic, panels, side_by_side, top_down
from ..world.lattice import all_bounding_boxes
from ..world.physics import MotionConfig, RobotWorld, action_names
from .context import WorldContext, resolve_house
from .observations import (EPISODE_ENDED, NOT_STARTED, EpisodeNotRunning, check_action, check_extra_observations,
                           check_int, check_observation, check_options, check_seed, extra_space, image_space, is_int,
                           resize_area, resize_labels, target_space)

BACKENDS = ("live", "tabulated")
STARTS = ("random", "visible", "house")
RESET_OPTIONS = ("target", "start")


class ObjectSearchEnv(gym.Env):
    """
    ## Description
    A robot in a house of rooms looks for a target object with its first-person camera
    (chapter 1's task, chapters 2, 3 and 5). Its pose lives on a 0.2 m x 90 degree lattice
    (times the camera pitches with the `search8` actions); an episode succeeds when the robot
    reaches a goal pose of the target: a pose whose target area in the view is at least the
    5th largest over the house.

    ## Action Space
    `Discrete(6)` (`action_set="nav6"`) or `Discrete(8)` (`"search8"`):

    | Num | Action        | Effect                                  |
    |-----|---------------|-----------------------------------------|
    | 0   | move_forward  | 0.2 m along the heading                 |
    | 1   | move_backward | 0.2 m against the heading               |
    | 2   | move_left     | 0.2 m to the left (strafe)              |
    | 3   | move_right    | 0.2 m to the right                      |
    | 4   | rotate_left   | turn 90 degrees counter-clockwise       |
    | 5   | rotate_right  | turn 90 degrees clockwise               |
    | 6   | tilt_up       | camera pitch one level up (search8)     |
    | 7   | tilt_down     | camera pitch one level down (search8)   |

    A move that would collide leaves the robot where it was.

    ## Observation Space
    A `Dict` with the keys named by `observation`: "rgb" (H, W, 3) uint8, "semantic" (H, W)
    uint8 labels (`vgpl_edu.world.SEMANTIC_CLASSES`), "depth" (H, W) float32 metres, "mask"
    (H, W) float32 target attention mask, and their 10x10 versions "semantic10", "depth10",
    "mask10". Plus the goal description: "target", a one-hot float32 vector over the catalog
    (`target_as="label"`), or "target_image", the target alone on a plain background
    (`target_as="image"`, a different instance than the house's).

    Plus `extra_observations`: tables the caller computed per lattice pose (e.g. chapter 2's
    frozen-trunk features of each pose's view), served as further keys.

    ## Rewards
    Sparse: 1 on reaching a goal pose, 0 otherwise (`vgpl_edu.rewards.SparseGoalReward`).
    `reward_fn` replaces it: one of the reward objects of `vgpl_edu.rewards` (chapter 2's RF1,
    RF2 and incremental area reward, the same code the vector env runs), or any callable
    `reward_fn(env, info) -> float` with an optional `reset(env, info)` (single env only).

    ## Termination
    Terminated on reaching a goal pose (`info["is_success"]`); truncated after `max_steps`.
    Single envs: stepping after the end raises; vector envs: autoreset, as gymnasium's. A step
    after the episode ended (or before the first reset) raises `EpisodeNotRunning`, gymnasium's
    `ResetNeeded`: call `reset()`.

    ## Arguments
    - `house`: a `House`, an int seed >= 0 (a generated multi-room house) or a layout .json
      path (a str or a pathlib.Path).
    - `target`: a category name, a sequence of names (one drawn per episode) or None (any
      searchable category of the house); `reset(options={"target": name})` overrides it.
    - `target_as`: "label" or "image"; `target_instance`: the target image's instance.
    - `action_set`: "nav6" or "search8".
    - `backend`: "live" (pymunk moves and a camera render per new pose) or "tabulated"
      (transition and image tables precomputed over the lattice); same observations.
    - `observation`: a tuple of observation keys (above).
    - `max_steps`: episode cap, a positive int (500 by default, chapter 3).
    - `start`: "random" (any non-goal pose), "visible" (target in view) or "house" (the
      layout's robot start); `reset(options={"start": pose_id})` overrides it. The reset
      options are "target" and "start"; any other key is an error.
    - `extra_observations`: {key: array (P, ...)} per lattice pose, or {key: {target: array
      (P, ...)}} per target and pose (the env never computes them; it looks them up).
    - `reward_fn`, `render_mode` ("rgb_array"), `camera` (a `CameraConfig`), `motion` (a
      `MotionConfig`), `goal_k` (the 5 of the goal rule, a positive int), `target_instance` (an
      int >= 0), `cache_frames` (a bool; live backend: keep rendered frames per pose).

    The action is an int, a numpy integer or a 0-d integer array in [0, n); a bool, a float or
    a string is an error naming the action space.

    ## Info
    pose (x, y, heading deg, pitch deg), pose_id, target, visible (categories in view),
    target_area (pixels), target_box (x, y, w, h), phi (target share of the image),
    min_steps (to the nearest goal pose), is_success, collided, steps.

    ## Registered Configurations
    - `vgpl/ObjectSearch-v0`: this class with its defaults.
    - `vgpl/ObjectApproach-v0`: `ObjectApproachEnv`, starting where the target is visible.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        house: Any = 0,
        target: str | tuple[str, ...] | list[str] | None = None,
        target_as: str = "label",
        action_set: str = "nav6",
        backend: str = "live",
        observation: tuple[str, ...] | str = ("rgb", "semantic", "depth"),
        max_steps: int = 500,
        start: str = "random",
        reward_fn: Callable[["ObjectSearchEnv", dict], float] | None = None,
        render_mode: str | None = None,
        camera: CameraConfig | None = None,
        motion: MotionConfig | None = None,
        goal_k: int = 5,
        target_instance: int = TARGET_INSTANCE,
        cache_frames: bool = True,
        extra_observations: dict | None = None,
    ) -> None:
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {', '.join(map(repr, BACKENDS))}; got {backend!r}")
        if start not in STARTS:
            raise ValueError(f"start must be one of {', '.join(map(repr, STARTS))}; got {start!r}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array'; got {render_mode!r}")
        max_steps = check_int("max_steps", max_steps)
        goal_k = check_int("goal_k", goal_k, 1, what=" (the 5 of the goal rule)")
        target_instance = check_int("target_instance", target_instance, 0)
        if not isinstance(cache_frames, (bool, np.bool_)):
            raise ValueError(f"cache_frames must be a bool; got {cache_frames!r}")
        for name, value, kind in (("camera", camera, CameraConfig), ("motion", motion, MotionConfig)):
            if value is not None and not isinstance(value, kind):
                raise ValueError(f"{name} must be a {kind.__name__} or None; got {type(value).__name__}")
        if reward_fn is not None and (isinstance(reward_fn, type) or not callable(reward_fn)):
            got = f"the class {reward_fn.__name__}" if isinstance(reward_fn, type) else type(reward_fn).__name__
            raise ValueError("reward_fn must be a reward object (e.g. vgpl_edu.rewards.RF1()) or a callable "
                             f"(env, info) -> float, got {got}")
        self.actions = action_names(action_set)
        self.keys = check_observation(observation, allow_empty=bool(extra_observations))
        self.target_key, target_box_space = target_space(target_as, camera or CameraConfig())
        self.house = resolve_house(house)
        self.camera = camera or CameraConfig()
        self.motion = motion or MotionConfig()
        self.ctx = WorldContext.get(self.house, action_set, self.motion, self.camera, goal_k)
        self.lattice = self.ctx.lattice
        # the live backend's own pymunk space and robot (the lattice's world is shared by every env)
        self.world = RobotWorld(self.house, self.motion) if backend == "live" else None
        self.targets = self._check_targets(target)
        self.action_set, self.backend, self.target_as = action_set, backend, target_as
        self.max_steps, self.start_mode, self.render_mode = max_steps, start, render_mode
        self.target_instance, self.cache_frames = target_instance, cache_frames
        self.reward_fn = reward_fn if reward_fn is not None else SparseGoalReward()
        self.extras = check_extra_observations(extra_observations, len(self.lattice), self.targets)
        self.action_space = spaces.Discrete(len(self.actions))
        self._n_actions = len(self.actions)
        self._action_text = f"for action_set {action_set!r} ({', '.join(self.actions)})"  # for errors
        self.observation_space = spaces.Dict(
            {**{k: image_space(k, self.camera) for k in self.keys}, self.target_key: target_box_space,
             **{k: extra_space(v if kind == "pose" else next(iter(v.values()))) for k, (kind, v) in self.extras.items()}})
        m = self.motion
        self._pose_info = [(p.x, p.y, p.heading * m.turn_deg, m.pitch_levels_deg[p.pitch]) for p in self.lattice.poses]
        self._next = self.lattice.next_pose.tolist()  # python lists: the fastest lookups per step
        self._target: str | None = None
        self._pid = self.lattice.start
        self._path: list[int] = []
        self._ended = True  # no episode running: step() raises until reset()

    # ------------------------------------------------------------------ set-up helpers
    def _check_targets(self, target) -> tuple[str, ...]:
        searchable = self.ctx.searchable
        if target is None:
            if not searchable:
                raise ValueError("this house has no searchable category")
            return searchable
        if not isinstance(target, (str, Sequence, np.ndarray)):
            raise ValueError(f"target must be a category name, a sequence of names or None; got {target!r}")
        names = (target,) if isinstance(target, str) else tuple(target)
        if not names:
            raise ValueError("target: an empty sequence; give a category name, a sequence of names or None")
        for name in names:
            self._check_target(name)
        return names

    def _check_target(self, name: str, where: str = "target") -> str:
        if not isinstance(name, str):
            raise ValueError(f"{where} must be a category name (e.g. 'tv'); got {name!r}")
        category(name)  # unknown category -> ValueError listing the catalog
        if name not in self.house.categories:
            raise ValueError(f"target {name!r} is not in this house; allowed: {', '.join(self.house.categories)}")
        if name not in self.ctx.searchable:
            raise ValueError(f"target {name!r} has no reachable goal pose in this house; allowed: {', '.join(self.ctx.searchable)}")
        return name

    def _set_target(self, name: str) -> None:
        """Per-target lookups for the hot path, as python lists."""
        self._target = name
        self._label = label_of(name)
        self._goal_ids = self.ctx.goals(name)[0]
        self._is_goal, self._min_steps, self._areas, self._boxes = self.ctx.target_lookups(name)
        if self.target_key == "target":
            vec = np.zeros(len(CATEGORY_NAMES), dtype=np.float32)
            vec[CATEGORY_NAMES.index(name)] = 1.0
        else:
            vec = self.ctx.target_image(name, self.target_instance)
        vec.flags.writeable = False
        self._goal_obs = vec
        if self.backend == "tabulated":
            self._tables = [(k, self.ctx.image_table(k, name)) for k in self.keys]
        self._extra_tables = [(k, v if kind == "pose" else v[name]) for k, (kind, v) in self.extras.items()]
        if isinstance(self.reward_fn, Reward):
            self._reward_inputs = self.reward_fn.inputs(self.ctx, name)

    def _start_pose(self, mode: str) -> int:
        """A start pose drawn uniformly among `WorldContext.start_poses` (the vector env's rule too)."""
        candidates = self.ctx.start_poses(self._target, mode)
        return int(candidates[self.np_random.integers(candidates.size)])

    # ------------------------------------------------------------------ observations
    def _frame(self, pid: int, need_rgb: bool = False) -> dict[str, np.ndarray]:
        """Live backend: render the camera at a pose.

        With `cache_frames`, a miss renders every pose at the same position (all headings and
        pitches) in one batched call and keeps them: the world is static, so a frame is a pure
        function of the pose, and the batch costs little more than one frame.
        """
        need_rgb = need_rgb or "rgb" in self.keys
        cache = self.ctx.frame_cache
        frame = cache.get(pid) if self.cache_frames else None
        if frame is None or (need_rgb and "rgb" not in frame):
            lat = self.lattice
            ids = self.ctx.same_position(pid) if self.cache_frames else np.array([pid])
            out = render(self.ctx.scene, self.camera, lat.xy[ids, 0], lat.xy[ids, 1], lat.theta[ids],
                         lat.pitch_rad[ids], rgb=need_rgb)
            # the camera's measurements, taken from these frames (not from the pose table)
            areas = category_areas(out["semantic"]).tolist()
            boxes = all_bounding_boxes(out["semantic"]).tolist()
            for n, i in enumerate(ids.tolist()):
                f = {k: v[n] for k, v in out.items()}
                f["areas"], f["boxes"] = areas[n], [tuple(b) for b in boxes[n]]
                f["visible"] = visible_categories(f["semantic"])
                if self.cache_frames:
                    cache[i] = f
                if i == pid:
                    frame = f
        return frame

    def _observe(self, pid: int, collided: bool) -> tuple[dict, dict]:
        if self.backend == "tabulated":
            obs = {k: table[pid].copy() for k, table in self._tables}  # fresh arrays, never views
            area, box = self._areas[pid], self._boxes[pid]
            visible = self.ctx.visible[pid]
        else:
            frame = self._frame(pid)
            sem = frame["semantic"]
            obs = {}
            for k in self.keys:
                if k in ("rgb", "semantic", "depth"):
                    obs[k] = frame[k].copy()
                elif k == "semantic10":
                    obs[k] = resize_labels(sem)
                elif k == "depth10":
                    obs[k] = resize_area(frame["depth"])
                else:
                    mask = (sem == self._label).astype(np.float32)
                    obs[k] = mask if k == "mask" else resize_area(mask)
            area, box, visible = frame["areas"][self._label], frame["boxes"][self._label], frame["visible"]
        obs[self.target_key] = self._goal_obs.copy()
        for k, table in self._extra_tables:
            obs[k] = np.array(table[pid])  # a fresh array, 0-d for a table of scalars
        info = {
            "pose": self._pose_info[pid],
            "pose_id": pid,
            "target": self._target,
            "visible": visible,
            "target_area": area,
            "target_box": box,
            "phi": area / (self.camera.width * self.camera.height),
            "min_steps": self._min_steps[pid],
            "is_success": self._is_goal[pid],
            "collided": collided,
            "steps": self._steps,
        }
        return obs, info

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        options, seed = check_options(options, RESET_OPTIONS), check_seed(seed)
        self._ended = True  # until the new episode has begun
        super().reset(seed=seed)
        target = options.get("target")
        if target is None:
            target = self.targets[int(self.np_random.integers(len(self.targets)))]
        self._set_target(self._check_target(target, "options['target']"))
        if "start" in options:
            pid = options["start"]
            if not is_int(pid) or not 0 <= pid < len(self.lattice):
                raise ValueError(f"options['start'] must be a pose id in [0, {len(self.lattice)}); got {pid!r}")
            pid = int(pid)
        else:
            pid = self._start_pose(self.start_mode)
        self._pid, self._steps, self._path, self._ended = pid, 0, [pid], False
        if self.backend == "live":
            self.world.place(self.lattice.poses[pid])
        obs, info = self._observe(pid, False)
        if isinstance(self.reward_fn, Reward):
            self._reward_state = self.reward_fn.start({k: v[pid] for k, v in self._reward_inputs.items()})
        elif hasattr(self.reward_fn, "reset"):
            self.reward_fn.reset(self, info)
        return obs, info

    def step(self, action):
        if self._ended:
            raise EpisodeNotRunning(NOT_STARTED if self._target is None else EPISODE_ENDED)
        a = action if type(action) is int and 0 <= action < self._n_actions else check_action(
            action, self._n_actions, self._action_text)
        prev = self._pid
        if self.backend == "tabulated":
            pid = self._next[prev][a]
        else:
            self.world.step(self.actions[a])  # pymunk swept-circle collision check
            pid = self.lattice.index[self.world.pose]
        self._pid = pid
        self._steps += 1
        self._path.append(pid)
        obs, info = self._observe(pid, pid == prev)
        if isinstance(self.reward_fn, Reward):
            x = {k: v[pid] for k, v in self._reward_inputs.items()}
            reward, self._reward_state = self.reward_fn(x, info["is_success"], self._reward_state)
            reward = float(reward)
        else:
            reward = float(self.reward_fn(self, info))
        terminated = info["is_success"]
        truncated = (not terminated) and self._steps >= self.max_steps
        self._ended = terminated or truncated
        return obs, reward, terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        pid, lat = self._pid, self.lattice
        house = self.house
        path = [tuple(lat.xy[i]) for i in self._path]
        goals = [tuple(lat.xy[i]) for i in getattr(self, "_goal_ids", [])]
        pose = lat.poses[pid]
        top = top_down(house, (pose.x, pose.y, pose.heading), path, self.camera.fov_deg, self.motion.turn_deg,
                       goals=goals, highlight=self._target)
        if self.backend == "tabulated" and "rgb" in self.keys:
            t = self.ctx.table
            frame = {"rgb": self.ctx.image_table("rgb")[pid], "semantic": t.semantic[pid], "depth": t.depth[pid]}
        elif self.backend == "tabulated":
            out = render(self.ctx.scene, self.camera, lat.xy[pid, 0], lat.xy[pid, 1], lat.theta[pid], lat.pitch_rad[pid])
            frame = {k: v[0] for k, v in out.items()}
        else:
            frame = self._frame(pid, need_rgb=True)
        views = [frame["rgb"], colorize_semantic(frame["semantic"]), colorize_depth(frame["depth"], self.camera.max_depth)]
        return side_by_side(top, panels(views, max(top.shape[0], 3 * self.camera.height * 2)))


class ObjectApproachEnv(ObjectSearchEnv):
    """Approach a visible target (chapter 4): `ObjectSearchEnv` starting only where the target
    is in view, with chapter 4's defaults (attention mask + depth at 10x10, a 1000-step cap).
    See `ObjectSearchEnv` for every section of the documentation."""

    def __init__(self, house: Any = 0, target=None, observation=("mask10", "depth10"), max_steps: int = 1000,
                 start: str = "visible", **kwargs) -> None:
        super().__init__(house=house, target=target, observation=observation, max_steps=max_steps, start=start, **kwargs)
