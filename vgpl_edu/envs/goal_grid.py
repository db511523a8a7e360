"""The partially observable goal-driven grid world of chapter 5 (section 5.4.1)."""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..world.gridworld import (GRID_SIZE, NUM_GOALS, NUM_MAPS, TEST_MAPS, TRAIN_GOALS, TRAIN_MAPS, WINDOW,
                               GridMap, draw_grid_map, load_maps)

ACTIONS = ("up", "down", "left", "right")
MOVES = ((-1, 0), (1, 0), (0, -1), (0, 1))  # (d row, d col) of each action
CHANNELS = 2 + NUM_GOALS  # obstacles, designated goal, goal_0 ... goal_15
OPTIONS = ("map", "goal", "target", "start", "curriculum")
_HALF = WINDOW // 2
_PAD = GRID_SIZE + 2 * _HALF  # 22
_POSES = [divmod(i, GRID_SIZE) for i in range(GRID_SIZE * GRID_SIZE)]


class _MapTables:
    """Per-map lookups for the hot path (shared by every env on that map)."""

    def __init__(self, grid: GridMap) -> None:
        n = GRID_SIZE
        self.grid = grid
        # (18, 22, 22): the map's channels with a 3-cell border that reads as obstacle; the
        # designated-goal channel (1) stays empty here and is filled per episode
        stack = np.zeros((CHANNELS, _PAD, _PAD), dtype=np.float32)
        stack[0] = 1.0
        stack[0, _HALF:_HALF + n, _HALF:_HALF + n] = grid.obstacles
        goals = grid.goals.tolist()
        for i, (r, c) in enumerate(goals):
            stack[2 + i, r + _HALF, c + _HALF] = 1.0
        stack.flags.writeable = False
        self.stack = stack
        self.goal_cells = [r * n + c for r, c in goals]
        free = (~grid.obstacles).ravel().tolist()
        self.free = free
        self.next_cell = []  # next_cell[cell][action]: the cell after the move (the same on collision)
        for i, (r, c) in enumerate(_POSES):
            row = []
            for dr, dc in MOVES:
                rr, cc = r + dr, c + dc
                j = rr * n + cc
                row.append(j if 0 <= rr < n and 0 <= cc < n and free[j] else i)
            self.next_cell.append(row)
        self.visible = [tuple(g for g, (gr, gc) in enumerate(goals) if abs(gr - r) <= _HALF and abs(gc - c) <= _HALF)
                        for r, c in _POSES]
        self._per_goal: dict[int, tuple[list[int], np.ndarray]] = {}

    def goal_lookups(self, goal: int) -> tuple[list[int], np.ndarray]:
        """BFS distances to `goal` (flat list) and the start cells sorted by that distance
        (free cells other than the goal cell; a stable sort, so ties keep row-major order)."""
        out = self._per_goal.get(goal)
        if out is None:
            dist = self.grid.distances_from(self.grid.goals[goal]).ravel()
            cells = np.flatnonzero(dist > 0)
            order = cells[np.argsort(dist[cells], kind="stable")]
            order.flags.writeable = False
            out = (dist.tolist(), order)
            self._per_goal[goal] = out
        return out


_TABLES: dict[int, _MapTables] = {}


def _tables(map_id: int) -> _MapTables:
    t = _TABLES.get(map_id)
    if t is None:
        t = _TABLES[map_id] = _MapTables(load_maps()[map_id])
    return t


def _ids(name: str, value: Any, allowed: Sequence[int], what: str) -> tuple[int, ...]:
    """A non-empty tuple of distinct ints from `allowed`, else ValueError naming `name`."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)) or len(value) == 0:
        ok = False
    else:
        ok = all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) and int(v) in allowed for v in value)
    if not ok:
        raise ValueError(f"{name} must be {what}; got {value!r}")
    return tuple(dict.fromkeys(int(v) for v in value))


def _format_ids(ids: Sequence[int]) -> str:
    return ", ".join(map(str, ids))


class GoalGridEnv(gym.Env):
    """
    ## Description
    The grid world of chapter 5 (section 5.4.1), a partially observable goal-driven task: in
    a 16 x 16 map with about 35% obstacles and 16 goals, the agent must reach the designated
    goal while it sees only the 7 x 7 window around itself. The goals follow a pattern (g_i
    lies within the 7 x 7 window of g_{i-1}, except for g0 and g8) that the Goals Relational
    Graph learns to exploit. Maps come from `data/goalgrid/maps.json`
    (`vgpl_edu.world.gridworld`): 0-99 train, 100-119 test.

    ## Action Space
    `Discrete(4)`:

    | Num | Action | Effect            |
    |-----|--------|-------------------|
    | 0   | up     | row - 1           |
    | 1   | down   | row + 1           |
    | 2   | left   | col - 1           |
    | 3   | right  | col + 1           |

    A move into an obstacle or off the map leaves the agent where it was.

    ## Observation Space
    A `Dict`:
    - "window": `Box(0, 1, (18, 7, 7), float32)`, the 7 x 7 cells centred on the agent (the
      agent at [3, 3]), row 0 up. Channel 0: obstacles (cells outside the map read as
      obstacle); channel 1: the designated goal's cell, if inside the window; channel 2 + i:
      goal i's cell, if inside the window.
    - "goal": `Box(0, 1, (16,), float32)`, the one-hot of the designated goal.

    ## Rewards
    1 on standing on the designated goal, 0 otherwise.

    ## Termination
    Terminated on reaching the designated goal (`info["is_success"]`); truncated after
    `max_steps` steps.

    ## Arguments
    - `maps`: "train" (maps 0-99), "test" (maps 100-119) or a sequence of map ids in [0, 120).
    - `goals`: a sequence of goal ids, or None: the 12 training goals when every map is a
      training map, else all 16.
    - `max_steps`: episode cap (100, section 5.4.1).
    - `curriculum_episodes`: length of the curriculum (10,000 episodes, section 5.4.1).
    - `render_mode`: None or "rgb_array" (the whole map, the goals numbered, the designated
      goal framed in black, the path, the agent and its window).

    `reset(options=...)` takes "map" (one of the env's maps), "goal" (one of its goals; or
    "target": "g<goal>"), "start" ((row, col), a free cell other than the goal's) and
    "curriculum" (the episode index i: the start is drawn among the
    max(int(N * min((i + 10) / curriculum_episodes, 1)), 1) free cells nearest to the goal by
    BFS distance, N the number of free cells other than the goal's; ties in row-major order).
    By default the map and the goal are uniform over the env's sets and the start uniform
    over the free cells other than the goal's. `optimal_actions()` lists the actions that
    shorten the BFS distance to the goal (the Oracle's).

    ## Info
    pose (row, col), pose_id (row * 16 + col), map, goal, target ("g<goal>"), min_steps (BFS
    distance to the goal), is_success, visible_goals (ids of the goals in the window,
    ascending), steps.

    ## Registered Configurations
    - `vgpl/GoalGrid-v0`: this class with its defaults (training maps and goals);
      `gym.make("vgpl/GoalGrid-v0", maps="test")` gives the test split with all 16 goals.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 8}

    def __init__(
        self,
        maps: str | Sequence[int] = "train",
        goals: Sequence[int] | None = None,
        max_steps: int = 100,
        curriculum_episodes: int = 10_000,
        render_mode: str | None = None,
    ) -> None:
        all_maps = load_maps()
        if len(all_maps) != NUM_MAPS:
            raise ValueError(f"the grid maps file holds {len(all_maps)} maps; need {NUM_MAPS}")
        if isinstance(maps, str) and maps in ("train", "test"):
            self.maps = TRAIN_MAPS if maps == "train" else TEST_MAPS
        else:
            self.maps = _ids("maps", maps, range(NUM_MAPS),
                             f"one of 'train', 'test' or a sequence of map ids in [0, {NUM_MAPS})")
        if goals is None:
            self.goals = TRAIN_GOALS if set(self.maps) <= set(TRAIN_MAPS) else tuple(range(NUM_GOALS))
        else:
            self.goals = _ids("goals", goals, range(NUM_GOALS), f"a sequence of goal ids in [0, {NUM_GOALS}) or None")
        if not isinstance(max_steps, (int, np.integer)) or isinstance(max_steps, bool) or max_steps < 1:
            raise ValueError(f"max_steps must be a positive int; got {max_steps!r}")
        if (not isinstance(curriculum_episodes, (int, np.integer)) or isinstance(curriculum_episodes, bool)
                or curriculum_episodes < 1):
            raise ValueError(f"curriculum_episodes must be a positive int; got {curriculum_episodes!r}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array'; got {render_mode!r}")
        self.max_steps, self.curriculum_episodes = int(max_steps), int(curriculum_episodes)
        self.render_mode = render_mode
        self.action_space = spaces.Discrete(len(ACTIONS))
        self.observation_space = spaces.Dict({
            "window": spaces.Box(0.0, 1.0, (CHANNELS, WINDOW, WINDOW), np.float32),
            "goal": spaces.Box(0.0, 1.0, (NUM_GOALS,), np.float32),
        })
        eye = np.eye(NUM_GOALS, dtype=np.float32)
        self._onehots = [eye[i] for i in range(NUM_GOALS)]
        # the episode's state (set by reset)
        self._t: _MapTables | None = None
        self._map = self._goal = self._goal_cell = self._cell = -1
        self._dist: list[int] = []  # BFS distance to the goal per flat cell
        self._next: list[list[int]] = []  # the map's next_cell table
        self._stack = np.zeros((CHANNELS, _PAD, _PAD), np.float32)  # padded channels, designated goal filled
        self._steps = 0
        self._path: list[int] = []  # flat cells visited, start included

    # ------------------------------------------------------------------ helpers
    @property
    def grid(self) -> GridMap:
        """The current episode's map."""
        if self._t is None:
            raise RuntimeError("call reset() before reading the map")
        return self._t.grid

    def _pick(self, options: dict, key: str, allowed: tuple[int, ...]) -> int:
        if key in options:
            v = options[key]
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or int(v) not in allowed:
                raise ValueError(f"options[{key!r}] must be one of {_format_ids(allowed)}; got {v!r}")
            return int(v)
        return allowed[int(self.np_random.integers(len(allowed)))]

    def _goal_option(self, options: dict) -> dict:
        if "target" not in options:
            return options
        target, names = options["target"], [f"g{g}" for g in self.goals]
        if target not in names:
            raise ValueError(f"options['target'] must be one of {', '.join(names)}; got {target!r}")
        goal = int(target[1:])
        if options.get("goal", goal) != goal:
            raise ValueError(f"options['goal'] ({options['goal']!r}) and options['target'] ({target!r}) disagree")
        return {**options, "goal": goal}

    def _start(self, options: dict, order: np.ndarray) -> int:
        if "start" in options and "curriculum" in options:
            raise ValueError("options 'start' and 'curriculum' exclude each other; give one")
        if "start" in options:
            start = options["start"]
            try:
                r, c = (int(v) for v in start)
                ok = (r, c) == tuple(start) and 0 <= r < GRID_SIZE and 0 <= c < GRID_SIZE
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise ValueError(f"options['start'] must be a (row, col) inside the {GRID_SIZE}x{GRID_SIZE} grid; "
                                 f"got {start!r}")
            cell = r * GRID_SIZE + c
            if not self._t.free[cell]:
                raise ValueError(f"options['start'] must be a free cell; ({r}, {c}) is an obstacle in map {self._map}")
            if cell == self._goal_cell:
                raise ValueError(f"options['start'] must not be the goal's cell; ({r}, {c}) is goal {self._goal}")
            return cell
        n = len(order)
        if "curriculum" in options:
            i = options["curriculum"]
            if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or i < 0:
                raise ValueError(f"options['curriculum'] must be an episode index, an int >= 0; got {i!r}")
            n = max(int(n * min((int(i) + 10) / self.curriculum_episodes, 1.0)), 1)  # section 5.4.1
        return int(order[int(self.np_random.integers(n))])

    def _observe(self) -> tuple[dict, dict]:
        cell = self._cell
        r, c = _POSES[cell]
        obs = {"window": self._stack[:, r:r + WINDOW, c:c + WINDOW].copy(),  # padded: rows r-3..r+3 of the map
               "goal": self._onehots[self._goal].copy()}
        info = {
            "pose": (r, c),
            "pose_id": cell,
            "map": self._map,
            "goal": self._goal,
            "target": f"g{self._goal}",
            "min_steps": self._dist[cell],
            "is_success": cell == self._goal_cell,
            "visible_goals": self._t.visible[cell],
            "steps": self._steps,
        }
        return obs, info

    def optimal_actions(self) -> list[int]:
        """The actions that shorten the BFS distance to the goal from the current cell (none
        at the goal itself)."""
        if self._t is None:
            raise RuntimeError("call reset() before optimal_actions()")
        here, nxt = self._dist[self._cell], self._t.next_cell[self._cell]
        return [a for a in range(len(ACTIONS)) if self._dist[nxt[a]] < here]

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = sorted(set(options) - set(OPTIONS))
        if unknown:
            raise ValueError(f"options: unknown key {unknown[0]!r}; allowed: {', '.join(OPTIONS)}")
        options = self._goal_option(options)
        self._map = self._pick(options, "map", self.maps)
        self._goal = self._pick(options, "goal", self.goals)
        t = self._t = _tables(self._map)
        self._goal_cell = t.goal_cells[self._goal]
        dist, order = t.goal_lookups(self._goal)
        self._dist = dist
        self._cell = self._start(options, order)
        stack = t.stack.copy()
        stack[1] = stack[2 + self._goal]  # the designated goal's channel
        self._stack = stack
        self._next = t.next_cell
        self._steps, self._path = 0, [self._cell]
        return self._observe()

    def step(self, action):
        if self._t is None:
            raise RuntimeError("call reset() before step()")
        try:
            a = int(action)
        except (TypeError, ValueError):
            a = -1
        if a != action or not 0 <= a < 4:
            raise ValueError(f"action must be an int in [0, 4) ({', '.join(ACTIONS)}); got {action!r}")
        self._cell = cell = self._next[self._cell][a]
        self._steps += 1
        self._path.append(cell)
        obs, info = self._observe()
        terminated = info["is_success"]
        truncated = (not terminated) and self._steps >= self.max_steps
        return obs, (1.0 if terminated else 0.0), terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._t is None:
            raise RuntimeError("call reset() before render()")
        return draw_grid_map(self._t.grid, goal=self._goal, agent=_POSES[self._cell],
                             path=[_POSES[i] for i in self._path])
