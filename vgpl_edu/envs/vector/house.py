"""N object-search (or object-approach) episodes stepped as array operations.

The house world is static and the robot's poses form a lattice, so one step of N episodes is a
handful of table lookups: the next pose of every episode (`next_pose[pose, action]`), its goal
flag, minimal steps, target area and observation images, each one numpy fancy-indexing call
over all N. The tables are the `tabulated` backend's (`WorldContext`); several houses and
targets mix freely, so one env can serve chapter 2's four scenes with their 16 targets.

Poses of all houses share one global index (house h's pose p is `pose_offset[h] + p`); what
depends on the target too (goal flags, areas, attention masks, the reward's inputs) is indexed
by task, a (house, target) pair: `task_offset[k] + p`.

Equivalence: with the same seeds, the observations, rewards, terminations, truncations, infos
and autoresets are those of N single `ObjectSearchEnv`s in gymnasium's `SyncVectorEnv`
(tests/test_vector_house.py checks step by step): every sub-env keeps its own `np_random`,
seeded as SyncVectorEnv seeds its envs, and draws its target and start in the single env's
order. Rewards are the objects of `vgpl_edu.rewards`, on arrays.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ...rewards import Reward
from ..object_search import ObjectSearchEnv
from ..observations import NOT_STARTED, EpisodeNotRunning, check_int, check_options, curriculum_count, is_int
from .common import autoreset_mode_of, reset_mask, reset_seeds, seed_sub_envs

INFO_KEYS = ("pose", "pose_id", "target", "visible", "target_area", "target_box", "phi", "min_steps",
             "is_success", "collided", "steps")  # as the single env's info, plus "house" (its index)
RESET_OPTIONS = ("house", "target", "start", "reset_mask")


def _per_house(value, n: int, name: str, per_house: bool) -> list:
    """`value` for each of n houses: a list of n values (`per_house`), or the same value for all."""
    if per_house:
        if len(value) != n:
            raise ValueError(f"{name}: a list gives one entry per house; got {len(value)} for {n} houses")
        return list(value)
    return [value] * n


class ObjectSearchVectorEnv(VectorEnv):
    """
    ## Description
    `num_envs` episodes of `ObjectSearchEnv` (tabulated backend) stepped together as array
    operations. `gymnasium.make_vec("vgpl/ObjectSearch-v0", num_envs=N, **kwargs)` returns it.
    Single envs: stepping after the end raises; vector envs: autoreset, as gymnasium's.

    ## Arguments
    Those of `ObjectSearchEnv` (see its documentation), with:
    - `house`: one house, or a list of houses (then a reset draws a task, a (house, target)
      pair, uniformly among all of them);
    - `target`: as the single env's, or with several houses a list of one entry per house;
    - `extra_observations`: as the single env's, or a list of one dict per house;
    - `backend`: "tabulated" only (the vector env steps the tables);
    - `autoreset_mode`: "next_step" (as SyncVectorEnv; the step after an episode ends resets
      it and ignores its action) or "same_step" (the ended episode's last observation and info
      are in info["final_obs"] / info["final_info"], the returned observation is the new one's).
    - `max_steps` caps the episodes (gymnasium's `max_episode_steps` is refused unless None).
    - `curriculum_episodes` (vector env only; None: none): section 5.4.1's curriculum for a learner
      that resets through the autoreset (a flat baseline of chapter 5.4.2 gets HRL-GRG's): the k-th
      episode begun (counted over the N envs, in the order they begin, from the first reset on)
      starts among the nearest (k + 10) / curriculum_episodes of its target's starts
      (`WorldContext.nearest_starts`, `observations.curriculum_count`), drawn with the sub-env's own
      generator; a "start" option overrides it.

    `reset(seed=..., options=...)`: seed an int (env i gets seed + i), a list or None; options
    "house" (an index into the houses), "target", "start" (a pose id; each a value for every
    env, or a sequence of num_envs values) and "reset_mask" (reset only these envs); any other
    key is an error.

    ## Info
    The single env's keys, as SyncVectorEnv batches them (an array per key and a boolean
    `_key` mask), plus "house", the index of the episode's house.
    """

    def __init__(self, num_envs: int, house: Any = 0, target: Any = None, backend: str = "tabulated",
                 reward_fn: Reward | None = None, extra_observations: Any = None,
                 autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP, render_mode: str | None = None,
                 curriculum_episodes: int | None = None, **kwargs: Any) -> None:
        num_envs = check_int("num_envs", num_envs)
        if curriculum_episodes is not None:
            curriculum_episodes = check_int("curriculum_episodes", curriculum_episodes)
        if backend != "tabulated":
            raise ValueError(f"the vector env steps the tabulated tables: backend must be 'tabulated'; got {backend!r} "
                             "(for the live backend use gymnasium.make_vec(..., vectorization_mode='sync'))")
        if render_mode is not None:
            raise ValueError("the vector env does not render; make a single env (or vectorization_mode='sync') to render")
        if reward_fn is not None and not isinstance(reward_fn, Reward):
            raise ValueError("reward_fn of the vector env must be a vgpl_edu.rewards.Reward (RF1, RF2, "
                             f"IncrementalAreaReward, ...), which works on arrays; got {reward_fn!r}")
        cap = kwargs.pop("max_episode_steps", None)  # gymnasium.make_vec passes the spec's (None here)
        if cap is not None:
            raise ValueError(f"max_episode_steps: the house vector env caps its episodes with max_steps; got {cap!r}")
        self.autoreset_mode = autoreset_mode_of(autoreset_mode, ("next_step", "same_step"))
        several = isinstance(house, (list, tuple))
        houses = list(house) if several else [house]
        if not houses:
            raise ValueError("house: give a house or a non-empty list of houses")
        H = len(houses)
        # with a list of houses, a list of lists (or of None) gives each house its targets
        per_house = several and isinstance(target, (list, tuple)) and all(
            t is None or isinstance(t, (list, tuple)) for t in target)
        targets = _per_house(target, H, "target", per_house)
        extras = _per_house(extra_observations, H, "extra_observations",
                            several and isinstance(extra_observations, (list, tuple)))
        # one template single env per house: its validation, world context, spaces and tables
        self.templates = [ObjectSearchEnv(house=h, target=t, backend="tabulated", reward_fn=reward_fn,
                                          extra_observations=x, **kwargs) for h, t, x in zip(houses, targets, extras)]
        first = self.templates[0]
        for env in self.templates[1:]:
            if env.observation_space != first.observation_space or env.action_space != first.action_space:
                raise ValueError("every house must give the same observation and action spaces "
                                 "(same keys, camera, action set and extra observation shapes)")
        self.num_envs = num_envs
        self.reward_fn = first.reward_fn
        self.max_steps, self.start_mode = first.max_steps, first.start_mode
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.metadata = {"autoreset_mode": self.autoreset_mode}
        self.render_mode = None
        self._build_tables()
        N = self.num_envs
        self._rngs: list[np.random.Generator | None] = [None] * N
        self._g = np.zeros(N, np.int64)  # global pose id
        self._task = np.zeros(N, np.int64)
        self._steps = np.zeros(N, np.int64)
        self._state = None  # the reward's per-episode state (e.g. the record of ours)
        self._autoreset = np.zeros(N, bool)
        self._all = np.ones(N, bool)
        self._all.flags.writeable = False
        self._started = False
        self.curriculum_episodes = curriculum_episodes
        self.episodes_begun = 0  # the curriculum's episode index of the next episode to begin

    # ------------------------------------------------------------------ tables
    def _build_tables(self) -> None:
        envs = self.templates
        sizes = [len(e.lattice) for e in envs]
        self.pose_offset = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        self.next_pose = np.concatenate([e.lattice.next_pose + off for e, off in zip(envs, self.pose_offset)])
        self.local_pose = np.concatenate([np.arange(n) for n in sizes]).astype(np.int64)
        self.tasks = [(h, t) for h, e in enumerate(envs) for t in e.targets]
        self.task_house = np.array([h for h, _ in self.tasks], np.int64)
        self.task_names = np.array([t for _, t in self.tasks], dtype=object)
        self.task_offset = np.concatenate([[0], np.cumsum([sizes[h] for h, _ in self.tasks])[:-1]]).astype(np.int64)
        self._starts = [envs[h].ctx.start_poses(t, envs[h].start_mode) for h, t in self.tasks]
        # per (global) pose
        self._pose_info = np.empty(sum(sizes), dtype=object)
        self._pose_info[:] = [p for e in envs for p in e._pose_info]
        self._visible = np.empty(sum(sizes), dtype=object)
        self._visible[:] = [v for e in envs for v in e.ctx.visible]
        obs_pose, obs_task = {}, {}
        for k in envs[0].keys:
            if k in ("mask", "mask10"):
                obs_task[k] = np.concatenate([envs[h].ctx.image_table(k, t) for h, t in self.tasks])
            else:
                obs_pose[k] = np.concatenate([e.ctx.image_table(k) for e in envs])
        for k, (kind, _) in envs[0].extras.items():
            if kind == "pose":
                obs_pose[k] = np.concatenate([e.extras[k][1] for e in envs])
            else:
                obs_task[k] = np.concatenate([envs[h].extras[k][1][t] for h, t in self.tasks])
        self._obs_pose, self._obs_task = obs_pose, obs_task
        goal_key = envs[0].target_key
        self._goal_key = goal_key
        goal_obs = []
        for h, t in self.tasks:
            envs[h]._set_target(t)
            goal_obs.append(envs[h]._goal_obs)
        self._goal_obs = np.stack(goal_obs)
        # per task and pose
        is_goal, min_steps, area, boxes = [], [], [], []
        for h, t in self.tasks:
            lookups = envs[h].ctx.target_lookups(t)
            is_goal.append(np.asarray(lookups[0], bool))
            min_steps.append(np.asarray(lookups[1], np.int64))
            area.append(np.asarray(lookups[2]))
            boxes.extend(lookups[3])
        self._is_goal, self._min_steps = np.concatenate(is_goal), np.concatenate(min_steps)
        self._area = np.concatenate(area)
        self._area_dtype = np.int64 if self._area.dtype.kind in "iu" else np.float64
        self._boxes = np.empty(len(boxes), dtype=object)
        self._boxes[:] = boxes
        cam = envs[0].camera
        self._pixels = cam.width * cam.height
        inputs = [self.reward_fn.inputs(envs[h].ctx, t) for h, t in self.tasks]
        self._reward_inputs = {k: np.concatenate([x[k] for x in inputs]) for k in inputs[0]}

    # ------------------------------------------------------------------ episodes
    def _option(self, options: dict, key: str, i: int):
        value = options[key]
        if isinstance(value, (list, tuple, np.ndarray)):
            if len(value) != self.num_envs:
                raise ValueError(f"options[{key!r}]: a sequence gives one value per env ({self.num_envs}); "
                                 f"got {len(value)}")
            return value[i]
        return value

    def _house_option(self, options: dict, i: int) -> int:
        """options["house"] for env i: an index into the houses."""
        h = self._option(options, "house", i)
        if not is_int(h) or not 0 <= h < len(self.templates):
            raise ValueError(f"options['house'] must be a house index in [0, {len(self.templates)}); got {h!r}")
        return int(h)

    def _begin(self, i: int, options: dict) -> None:
        """Start episode i anew (its task and start pose drawn as the single env draws them)."""
        rng = self._rngs[i]
        if "target" in options:
            target = self._option(options, "target", i)
            if not isinstance(target, str):
                raise ValueError(f"options['target'] must be a category name (e.g. 'tv'); got {target!r}")
            if "house" in options:
                h = self._house_option(options, i)
            elif len(self.templates) == 1:
                h = 0
            else:
                hs = sorted({h for h, t in self.tasks if t == target})
                if len(hs) != 1:
                    raise ValueError(f"options['target'] {target!r} is a target of {len(hs)} of the houses; "
                                     "give options['house'] too")
                h = hs[0]
            self.templates[h]._check_target(target, "options['target']")
            if (h, target) not in self.tasks:
                raise ValueError(f"options['target'] {target!r} is not a target of house {h}; allowed: "
                                 f"{', '.join(t for hh, t in self.tasks if hh == h)}")
            k = self.tasks.index((h, target))
        elif "house" in options:
            h = self._house_option(options, i)
            ks = [k for k, (hh, _) in enumerate(self.tasks) if hh == h]
            k = ks[int(rng.integers(len(ks)))]
        else:
            k = int(rng.integers(len(self.tasks)))
        h = int(self.task_house[k])
        if "start" in options:
            pid = self._option(options, "start", i)
            n = len(self.templates[h].lattice)
            if not is_int(pid) or not 0 <= pid < n:
                raise ValueError(f"options['start'] must be a pose id in [0, {n}); got {pid!r}")
            pid = int(pid)
        elif self.curriculum_episodes is not None:
            nearest = self.templates[h].ctx.nearest_starts(self.task_names[k], self.start_mode)
            pid = int(nearest[rng.integers(curriculum_count(len(nearest), self.episodes_begun,
                                                            self.curriculum_episodes))])
        else:
            starts = self._starts[k]
            pid = int(starts[rng.integers(starts.size)])
        self.episodes_begun += 1
        self._task[i], self._g[i], self._steps[i] = k, self.pose_offset[h] + pid, 0

    def _start_state(self, idx: np.ndarray) -> None:
        """The reward's state of the episodes that just began."""
        ti = self._task_index(idx)
        state = self.reward_fn.start({k: v[ti] for k, v in self._reward_inputs.items()})
        if state is None:
            return
        if self._state is None:
            self._state = np.zeros((self.num_envs, *np.shape(state)[1:]), dtype=np.asarray(state).dtype)
        self._state[idx] = state

    def _task_index(self, idx=slice(None)) -> np.ndarray:
        return self.task_offset[self._task[idx]] + self.local_pose[self._g[idx]]

    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict | None = None):
        N = self.num_envs
        options = check_options(options, RESET_OPTIONS)
        seeds, mask = reset_seeds(seed, N), reset_mask(options, N)
        super().reset(seed=seeds[0] if is_int(seed) else None)
        idx = np.flatnonzero(mask)
        seed_sub_envs(self._rngs, seeds, idx)
        for i in idx.tolist():
            self._begin(i, options)
        self._start_state(idx)
        self._autoreset[idx] = False
        self._started = True
        return self._observe(np.zeros(N, bool))

    def step(self, actions):
        if not self._started:
            raise EpisodeNotRunning(NOT_STARTED)
        a = np.asarray(actions)
        n_actions = self.single_action_space.n
        if a.shape != (self.num_envs,) or a.dtype.kind not in "iu" or a.min() < 0 or a.max() >= n_actions:
            raise ValueError(f"actions must be {self.num_envs} ints in [0, {n_actions}) ({', '.join(self.templates[0].actions)}); "
                             f"got {actions!r}")
        resetting = self._autoreset if self.autoreset_mode == AutoresetMode.NEXT_STEP else np.zeros(self.num_envs, bool)
        move = ~resetting
        g = self._g
        new = self.next_pose[g, a]
        collided = move & (new == g)
        self._g = np.where(move, new, g)
        self._steps += move
        ti = self._task_index()
        success = self._is_goal[ti]
        reward, state = self.reward_fn({k: v[ti] for k, v in self._reward_inputs.items()}, success, self._state)
        reward = np.where(move, reward, 0.0).astype(np.float64)
        if state is not None:
            self._state = np.where(move, state, self._state)
        terminated = move & success
        truncated = move & ~success & (self._steps >= self.max_steps)
        done = terminated | truncated
        final = None
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            final = self._observe(collided)
        redo = np.flatnonzero(resetting | (done if final is not None else False))
        for i in redo.tolist():
            self._begin(i, {})
        if redo.size:
            self._start_state(redo)
        if redo.size:
            collided[redo] = False  # a new episode's first view: nothing collided
        obs, info = self._observe(collided)
        if final is not None:
            ended = np.flatnonzero(done)
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in ended.tolist():
                final_obs[i] = {k: v[i] for k, v in final[0].items()}
            final_info = {k: v for k, v in final[1].items()}
            for k in list(final_info):
                if k.startswith("_"):
                    final_info[k] = done
            info |= {"final_obs": final_obs, "_final_obs": done, "final_info": final_info, "_final_info": done}
        self._autoreset = done if self.autoreset_mode == AutoresetMode.NEXT_STEP else np.zeros(self.num_envs, bool)
        return obs, reward, terminated, truncated, info

    def _observe(self, collided: np.ndarray) -> tuple[dict, dict]:
        g, task = self._g, self._task
        ti = self._task_index()
        # np.take copies whole rows: about twice as fast as fancy indexing on these image tables
        obs = {k: np.take(v, g, axis=0) for k, v in self._obs_pose.items()}
        obs |= {k: np.take(v, ti, axis=0) for k, v in self._obs_task.items()}
        obs[self._goal_key] = np.take(self._goal_obs, task, axis=0)
        obs = {k: obs[k] for k in self.single_observation_space.spaces}  # the single env's key order
        area = self._area[ti].astype(self._area_dtype)
        info = {"pose": self._pose_info[g], "pose_id": self.local_pose[g], "target": self.task_names[task],
                "visible": self._visible[g], "target_area": area, "target_box": self._boxes[ti],
                "phi": area / self._pixels, "min_steps": self._min_steps[ti], "is_success": self._is_goal[ti],
                "collided": collided.copy(), "steps": self._steps.copy(), "house": self.task_house[task]}
        for k in list(info):
            info["_" + k] = self._all  # every env has every key (one read-only array)
        return obs, info

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.templates:
            env.close()


class ObjectApproachVectorEnv(ObjectSearchVectorEnv):
    """`ObjectApproachEnv` batched: starts where the target is visible, chapter 4's defaults
    (attention mask + depth at 10x10, a 1000-step cap). See `ObjectSearchVectorEnv`."""

    def __init__(self, num_envs: int, house: Any = 0, target: Any = None, observation=("mask10", "depth10"),
                 max_steps: int = 1000, start: str = "visible", **kwargs: Any) -> None:
        super().__init__(num_envs, house=house, target=target, observation=observation, max_steps=max_steps,
                         start=start, **kwargs)
