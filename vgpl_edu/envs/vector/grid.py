"""N goal-grid episodes (chapter 5) stepped as array operations.

The grid world is a table: per map, the cell after each move (`next_cell`, 256 x 4), the
7 x 7 window of every cell (18 channels, the designated goal's left empty and filled from the
goal's own channel at lookup), the goal cells and the BFS distance of every cell to every goal.
One step of N episodes is a few numpy fancy-indexing calls over all N (the next cells, the
windows, the infos); only resets, which are rare, loop over the envs that reset.

Equivalence: with the same seeds, the observations, rewards, terminations, truncations, infos
and autoresets are those of N single `GoalGridEnv`s in gymnasium's `SyncVectorEnv`
(tests/test_vector_grid.py checks step by step): every sub-env keeps its own `np_random`,
seeded as SyncVectorEnv seeds its envs, and a reset draws the map, the goal and the start
through the single env's own `draw_task`, in its order.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ...world.gridworld import GRID_SIZE, NUM_GOALS, draw_grid_map
from ..goal_grid import (ACTIONS, NUM_ACTIONS, OPTIONS, _tables, check_render_mode, check_settings, draw_task,
                         observation_space)
from ..observations import NOT_STARTED, EpisodeNotRunning, check_int, check_options
from .common import autoreset_mode_of, reset_mask, reset_seeds, seed_sub_envs

CELLS = GRID_SIZE * GRID_SIZE
INFO_KEYS = ("pose", "pose_id", "map", "goal", "target", "min_steps", "is_success", "visible_goals", "steps")
RESET_OPTIONS = (*OPTIONS, "reset_mask")
_POSE_TUPLES = np.empty(CELLS, dtype=object)  # cell -> (row, col), as the single env's info["pose"]
_POSE_TUPLES[:] = [divmod(i, GRID_SIZE) for i in range(CELLS)]
_TARGETS = np.array([f"g{g}" for g in range(NUM_GOALS)], dtype=object)
_ONEHOTS = np.eye(NUM_GOALS, dtype=np.float32)


class GoalGridVectorEnv(VectorEnv):
    """
    ## Description
    `num_envs` episodes of `GoalGridEnv` (`vgpl_edu.envs.goal_grid`) stepped together as array
    operations. `gymnasium.make_vec("vgpl/GoalGrid-v0", num_envs=N, **kwargs)` returns it.
    Single envs: stepping after the end raises; vector envs: autoreset, as gymnasium's (here
    unless `autoreset_mode="disabled"`).

    ## Arguments
    Those of `GoalGridEnv` (maps, goals, max_steps, curriculum_episodes, render_mode), with:
    - `autoreset_mode`: "next_step" (the default, as SyncVectorEnv: the step after an episode
      ends resets it and ignores its action), "same_step" (the ended episode's last observation
      and info are in info["final_obs"] / info["final_info"], the returned observation is the
      new episode's) or "disabled" (the caller resets ended envs with `options["reset_mask"]`,
      e.g. to give the next episode its curriculum index; stepping an ended env is an error);
    - `max_episode_steps`: gymnasium's TimeLimit (truncated once the episode has taken that
      many steps), which `make_vec` passes when the registered spec has one.

    ## Reset
    `reset(seed=..., options=...)`: `seed` an int (env i gets seed + i, as SyncVectorEnv
    seeds its envs), a list of num_envs ints or Nones, or None. `options`: the single env's
    ("map", "goal", "target", "start", "curriculum", "near_goal"), each either one value for
    every env or a sequence of num_envs values (None: that env has no such option; "start" is
    per env when it is a sequence of (row, col) pairs), and "reset_mask", a bool array of shape
    (num_envs,): reset only those envs (the others keep their episodes; their info entries are
    masked out, as SyncVectorEnv gives them). Any other key is an error.

    ## Info
    The single env's keys (pose, pose_id, map, goal, target, min_steps, is_success,
    visible_goals, steps) batched as SyncVectorEnv batches them: an array per key (object
    arrays of tuples for pose and visible_goals, of str for target) and a boolean `_key` mask.

    `optimal_actions()` is the Oracle's: a (num_envs, 4) bool array, True for the actions that
    shorten the BFS distance to the goal.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 8, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int,
        maps: str | Sequence[int] = "train",
        goals: Sequence[int] | None = None,
        max_steps: int = 100,
        curriculum_episodes: int = 10_000,
        render_mode: str | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
    ) -> None:
        num_envs = check_int("num_envs", num_envs)
        if max_episode_steps is not None:
            max_episode_steps = check_int("max_episode_steps", max_episode_steps, 1, what=" or None")
        self.maps, self.goals, self.max_steps, self.curriculum_episodes = check_settings(
            maps, goals, max_steps, curriculum_episodes)
        self.render_mode = check_render_mode(render_mode)
        self.autoreset_mode = autoreset_mode_of(autoreset_mode)
        self.max_episode_steps = max_episode_steps
        self.num_envs = N = num_envs
        self.metadata = {**type(self).metadata, "autoreset_mode": self.autoreset_mode}
        self.single_observation_space = observation_space()
        self.single_action_space = spaces.Discrete(NUM_ACTIONS)
        self.observation_space = batch_space(self.single_observation_space, N)
        self.action_space = batch_space(self.single_action_space, N)
        self._build_tables()
        # the episodes' state, one entry per env
        self._rngs: list[np.random.Generator | None] = [None] * N
        self._row = np.zeros(N, np.int64)  # the episode's map as a row of the tables
        self._goal = np.zeros(N, np.int64)
        self._goal_cell = np.zeros(N, np.int64)
        self._cell = np.zeros(N, np.int64)
        self._steps = np.zeros(N, np.int64)
        self._autoreset = np.zeros(N, bool)  # ended: reset on the next step (or, disabled, by the caller)
        self._paths: list[list[int]] = [[] for _ in range(N)]  # cells visited, kept only for render()
        self._started = False

    # ------------------------------------------------------------------ tables
    def _build_tables(self) -> None:
        tables = [_tables(m) for m in self.maps]
        self._map_ids = np.array(self.maps, np.int64)
        self._next = np.stack([t.next_cell_array for t in tables])  # (M, 256, 4)
        # (M * 256, 18, 7, 7) uint8: every cell's window, the designated channel empty; row m * 256 + cell
        self._windows = np.concatenate([t.windows for t in tables])
        self._goal_cells = np.array([t.goal_cells for t in tables], np.int64)  # (M, 16)
        self._visible = np.empty((len(tables), CELLS), dtype=object)  # goals in each cell's window
        for k, t in enumerate(tables):
            for cell, goals in enumerate(t.visible):
                self._visible[k, cell] = goals
        self._dist = np.zeros((len(tables), NUM_GOALS, CELLS), np.int64)  # BFS steps, filled per (map, goal)
        self._have_dist = np.zeros((len(tables), NUM_GOALS), bool)
        self._row_of = {m: k for k, m in enumerate(self.maps)}

    # ------------------------------------------------------------------ episodes
    def _env_options(self, options: dict) -> list[dict]:
        """One single-env options dict per env: a sequence of num_envs values is split."""
        N = self.num_envs
        per_env: list[dict] = [{} for _ in range(N)]
        for key, value in options.items():
            split = isinstance(value, (list, tuple, np.ndarray)) and (
                key != "start" or (len(value) > 0 and all(v is None or isinstance(v, (list, tuple, np.ndarray))
                                                          for v in value)))
            if split:
                if len(value) != N:
                    raise ValueError(f"options[{key!r}]: a sequence gives one value per env ({N}); got {len(value)}")
                for d, v in zip(per_env, value):
                    if v is not None:
                        d[key] = v.item() if isinstance(v, np.generic) else v
            else:
                for d in per_env:
                    d[key] = value
        return per_env

    def _begin(self, idx: np.ndarray, options: list[dict]) -> None:
        """Begin new episodes in envs `idx`, drawn as the single env draws them (`draw_task`)."""
        tasks = [draw_task(self._rngs[i], self.maps, self.goals, self.curriculum_episodes, options[i])
                 for i in idx.tolist()]
        for i, (m, g, cell) in zip(idx.tolist(), tasks):
            k = self._row_of[m]
            if not self._have_dist[k, g]:
                self._dist[k, g] = _tables(m).goal_lookups(g)[0]
                self._have_dist[k, g] = True
            self._row[i], self._goal[i], self._cell[i] = k, g, cell
            self._goal_cell[i] = self._goal_cells[k, g]
            if self.render_mode is not None:
                self._paths[i] = [cell]
        self._steps[idx] = 0
        self._autoreset[idx] = False

    def _observe(self) -> dict:
        # np.take copies whole rows, far faster than fancy indexing a strided view
        window = np.take(self._windows, self._row * CELLS + self._cell, axis=0).astype(np.float32)  # (N, 18, 7, 7)
        window[:, 1] = window[np.arange(self.num_envs), 2 + self._goal]  # the designated goal's channel
        return {"window": window, "goal": _ONEHOTS[self._goal]}

    def _info(self, mask: np.ndarray | None = None) -> dict:
        """The single envs' infos batched; envs outside `mask` zero (None in object arrays)."""
        cell, goal = self._cell, self._goal
        info = {"pose": _POSE_TUPLES[cell], "pose_id": cell.copy(), "map": self._map_ids[self._row],
                "goal": goal.copy(), "target": _TARGETS[goal], "min_steps": self._dist[self._row, goal, cell],
                "is_success": cell == self._goal_cell, "visible_goals": self._visible[self._row, cell],
                "steps": self._steps.copy()}
        if mask is not None and not mask.all():
            for v in info.values():
                v[~mask] = None if v.dtype == object else 0
        for k in INFO_KEYS:  # fresh masks: no two calls return a shared array (gymnasium's env checker)
            info["_" + k] = np.ones(self.num_envs, bool) if mask is None else mask.copy()
        return info

    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict | None = None):
        N = self.num_envs
        options = check_options(options, RESET_OPTIONS)
        seeds = reset_seeds(seed, N)
        mask = reset_mask(options, N)
        per_env = self._env_options(options)
        idx = np.flatnonzero(mask)
        seed_sub_envs(self._rngs, seeds, idx)
        self._begin(idx, per_env)
        self._started = True
        return self._observe(), self._info(mask)

    def _check_actions(self, actions: Any) -> np.ndarray:
        a = np.asarray(actions)
        ok = a.shape == (self.num_envs,) and a.dtype.kind in "iu"  # ints, as every env takes (no floats, no bools)
        if ok:
            a = a.astype(np.int64, copy=False)
            ok = bool(np.all((a >= 0) & (a < NUM_ACTIONS)))
        if not ok:
            raise ValueError(f"actions must be {self.num_envs} ints in [0, {NUM_ACTIONS}) ({', '.join(ACTIONS)}), "
                             f"one per env; got {actions!r}")
        return a

    def step(self, actions):
        if not self._started:
            raise EpisodeNotRunning(NOT_STARTED)
        a = self._check_actions(actions)
        mode = self.autoreset_mode
        if mode == AutoresetMode.DISABLED and self._autoreset.any():
            raise EpisodeNotRunning(f"envs {np.flatnonzero(self._autoreset).tolist()} have ended (autoreset_mode "
                                    "'disabled'): reset them with options={'reset_mask': ...} before stepping")
        resetting = self._autoreset if mode == AutoresetMode.NEXT_STEP else np.zeros(self.num_envs, bool)
        move = ~resetting
        self._cell = np.where(move, self._next[self._row, self._cell, a], self._cell)
        self._steps += move
        success = self._cell == self._goal_cell
        terminated = move & success
        truncated = move & ~success & (self._steps >= self.max_steps)
        if self.max_episode_steps is not None:  # gymnasium's TimeLimit
            truncated |= move & (self._steps >= self.max_episode_steps)
        done = terminated | truncated
        if self.render_mode is not None:
            for i in np.flatnonzero(move).tolist():
                self._paths[i].append(int(self._cell[i]))
        final = None
        if mode == AutoresetMode.SAME_STEP and done.any():
            final = self._observe(), self._info(done)
        redo = np.flatnonzero(resetting | done) if final is not None else np.flatnonzero(resetting)
        if redo.size:
            self._begin(redo, [{}] * self.num_envs)  # autoreset: no options, as SyncVectorEnv's env.reset()
        obs, info = self._observe(), self._info()
        if final is not None:
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(done).tolist():
                final_obs[i] = {k: v[i] for k, v in final[0].items()}
            info |= {"final_obs": final_obs, "_final_obs": done.copy(),
                     "final_info": final[1], "_final_info": done.copy()}
        self._autoreset = np.zeros(self.num_envs, bool) if mode == AutoresetMode.SAME_STEP else done
        return obs, terminated.astype(np.float64), terminated, truncated, info

    # ------------------------------------------------------------------ extras
    def optimal_actions(self) -> np.ndarray:
        """(num_envs, 4) bool: the moves that shorten each env's BFS distance to its goal (the
        Oracle's; all False at the goal itself)."""
        if not self._started:
            raise RuntimeError("call reset() before optimal_actions()")
        dist = self._dist[self._row, self._goal]  # (N, 256)
        rows = np.arange(self.num_envs)
        after = dist[rows[:, None], self._next[self._row, self._cell]]  # (N, 4)
        return after < dist[rows, self._cell][:, None]

    @property
    def np_random(self) -> tuple[np.random.Generator, ...]:
        """Each sub-env's generator (as SyncVectorEnv's `np_random`; unseeded ones seeded at random)."""
        seed_sub_envs(self._rngs, [None] * self.num_envs, np.arange(self.num_envs))
        return tuple(self._rngs)

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One frame per env (as the single env's "rgb_array"), or None without a render mode."""
        if self.render_mode is None:
            return None
        if not self._started:
            raise RuntimeError("call reset() before render()")
        return tuple(draw_grid_map(_tables(int(self._map_ids[k])).grid, goal=int(g), agent=divmod(int(c), GRID_SIZE),
                                   path=[divmod(p, GRID_SIZE) for p in path])
                     for k, g, c, path in zip(self._row, self._goal, self._cell, self._paths))
