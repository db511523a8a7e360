"""The partially observable goal-driven grid world of chapter 5 (section 5.4.1)."""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..world.gridworld import (GRID_SIZE, NUM_GOALS, NUM_MAPS, TEST_MAPS, TRAIN_GOALS, TRAIN_MAPS, WINDOW,
                               GridMap, draw_grid_map, load_maps)
from .observations import (EPISODE_ENDED, NOT_STARTED, EpisodeNotRunning, check_action, check_int, check_options,
                           check_seed, curriculum_count, is_int)

ACTIONS = ("up", "down", "left", "right")
NUM_ACTIONS = len(ACTIONS)
MOVES = ((-1, 0), (1, 0), (0, -1), (0, 1))  # (d row, d col) of each action
CHANNELS = 2 + NUM_GOALS  # obstacles, designated goal, goal_0 ... goal_15
OPTIONS = ("map", "goal", "target", "start", "curriculum", "near_goal")
START_OPTIONS = ("start", "curriculum", "near_goal")  # at most one of them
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
        free = ~grid.obstacles.ravel()
        self.free = free.tolist()
        r, c = np.divmod(np.arange(n * n), n)
        rr, cc = r[:, None] + np.array(MOVES)[:, 0], c[:, None] + np.array(MOVES)[:, 1]  # (256, 4) after each move
        inside = (rr >= 0) & (rr < n) & (cc >= 0) & (cc < n)
        target = np.where(inside, rr * n + cc, 0)
        # next_cell[cell, action]: the cell after the move (the same on collision or off the map)
        self.next_cell_array = np.where(inside & free[target], target, np.arange(n * n)[:, None])
        self.next_cell_array.flags.writeable = False  # for the vector env
        self.next_cell = self.next_cell_array.tolist()  # lists: faster for the single env's scalar lookups
        near = np.abs(grid.goals[None, :, :] - np.array(_POSES)[:, None, :]).max(axis=2) <= _HALF  # (256, 16)
        bits = (near.astype(np.int64) << np.arange(NUM_GOALS)).sum(axis=1).tolist()  # one bit per goal in view
        as_tuple = {b: tuple(g for g in range(NUM_GOALS) if b >> g & 1) for b in set(bits)}
        self.visible = [as_tuple[b] for b in bits]  # the goals in each cell's window, ascending
        self._per_goal: dict[int, tuple[list[int], np.ndarray]] = {}
        self._near: dict[tuple[int, int], np.ndarray] = {}
        self._windows: np.ndarray | None = None

    @property
    def windows(self) -> np.ndarray:
        """(256, 18, 7, 7) uint8: the window of every cell, the designated-goal channel empty
        (the vector env's table; 0/1 values, so uint8 loses nothing)."""
        if self._windows is None:
            # (18, 16, 16, 7, 7): the window around every cell, a view of the padded stack
            view = np.lib.stride_tricks.sliding_window_view(self.stack, (WINDOW, WINDOW), axis=(1, 2))
            w = view.transpose(1, 2, 0, 3, 4).reshape(GRID_SIZE * GRID_SIZE, CHANNELS, WINDOW, WINDOW).astype(np.uint8)
            w.flags.writeable = False
            self._windows = w
        return self._windows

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

    def near_goal(self, goal: int, radius: int) -> np.ndarray:
        """The free cells at most `radius` rows and columns from `goal` (so the goal is in view
        for radius <= 3) and 1 to 2 * radius steps from it by BFS, in row-major order."""
        out = self._near.get((goal, radius))
        if out is None:
            dist = np.asarray(self.goal_lookups(goal)[0]).reshape(GRID_SIZE, GRID_SIZE)
            gr, gc = (int(v) for v in self.grid.goals[goal])
            box = np.zeros((GRID_SIZE, GRID_SIZE), bool)
            box[max(0, gr - radius):gr + radius + 1, max(0, gc - radius):gc + radius + 1] = True
            out = np.flatnonzero(box & (dist > 0) & (dist <= 2 * radius))
            out.flags.writeable = False
            self._near[(goal, radius)] = out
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
        ok = all(is_int(v) and int(v) in allowed for v in value)
    if not ok:
        raise ValueError(f"{name} must be {what}; got {value!r}")
    return tuple(dict.fromkeys(int(v) for v in value))


def _format_ids(ids: Sequence[int]) -> str:
    return ", ".join(map(str, ids))


def check_settings(maps: str | Sequence[int], goals: Sequence[int] | None, max_steps: int,
                   curriculum_episodes: int) -> tuple[tuple[int, ...], tuple[int, ...], int, int]:
    """The env's arguments checked and resolved: (map ids, goal ids, max_steps,
    curriculum_episodes); a ValueError names a bad one. Shared by the single and the vector env."""
    all_maps = load_maps()
    if len(all_maps) != NUM_MAPS:
        raise ValueError(f"the grid maps file holds {len(all_maps)} maps; need {NUM_MAPS}")
    if isinstance(maps, str) and maps in ("train", "test"):
        map_ids = TRAIN_MAPS if maps == "train" else TEST_MAPS
    else:
        map_ids = _ids("maps", maps, range(NUM_MAPS),
                       f"one of 'train', 'test' or a sequence of map ids in [0, {NUM_MAPS})")
    if goals is None:
        goal_ids = TRAIN_GOALS if set(map_ids) <= set(TRAIN_MAPS) else tuple(range(NUM_GOALS))
    else:
        goal_ids = _ids("goals", goals, range(NUM_GOALS), f"a sequence of goal ids in [0, {NUM_GOALS}) or None")
    return map_ids, goal_ids, check_int("max_steps", max_steps), check_int("curriculum_episodes", curriculum_episodes)


def check_render_mode(render_mode: str | None) -> str | None:
    if render_mode not in (None, "rgb_array"):
        raise ValueError(f"render_mode must be None or 'rgb_array'; got {render_mode!r}")
    return render_mode


def observation_space() -> spaces.Dict:
    """One env's observation space: the 18 x 7 x 7 window and the goal's one-hot."""
    return spaces.Dict({
        "window": spaces.Box(0.0, 1.0, (CHANNELS, WINDOW, WINDOW), np.float32),
        "goal": spaces.Box(0.0, 1.0, (NUM_GOALS,), np.float32),
    })


ACTION_TEXT = f"({', '.join(ACTIONS)})"  # the action space, for errors


def _pick(rng: np.random.Generator, options: dict, key: str, allowed: tuple[int, ...]) -> int:
    if key in options:
        v = options[key]
        if not is_int(v) or int(v) not in allowed:
            raise ValueError(f"options[{key!r}] must be one of {_format_ids(allowed)}; got {v!r}")
        return int(v)
    return allowed[int(rng.integers(len(allowed)))]


def _goal_option(options: dict, goals: tuple[int, ...]) -> dict:
    if "target" not in options:
        return options
    target, names = options["target"], [f"g{g}" for g in goals]
    if target not in names:
        raise ValueError(f"options['target'] must be one of {', '.join(names)}; got {target!r}")
    goal = int(target[1:])
    if options.get("goal", goal) != goal:
        raise ValueError(f"options['goal'] ({options['goal']!r}) and options['target'] ({target!r}) disagree")
    return {**options, "goal": goal}


def _start(rng: np.random.Generator, options: dict, t: _MapTables, map_id: int, goal: int,
           curriculum_episodes: int) -> int:
    given = [k for k in START_OPTIONS if k in options]
    if len(given) > 1:
        raise ValueError(f"options {' and '.join(map(repr, given))} exclude each other; give one")
    goal_cell = t.goal_cells[goal]
    if "start" in options:
        start = options["start"]
        try:
            r, c = (int(v) for v in start)
            ok = ((r, c) == tuple(start) and not any(isinstance(v, (bool, np.bool_)) for v in start)
                  and 0 <= r < GRID_SIZE and 0 <= c < GRID_SIZE)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ValueError(f"options['start'] must be a (row, col) inside the {GRID_SIZE}x{GRID_SIZE} grid; "
                             f"got {start!r}")
        cell = r * GRID_SIZE + c
        if not t.free[cell]:
            raise ValueError(f"options['start'] must be a free cell; ({r}, {c}) is an obstacle in map {map_id}")
        if cell == goal_cell:
            raise ValueError(f"options['start'] must not be the goal's cell; ({r}, {c}) is goal {goal}")
        return cell
    if "near_goal" in options:
        radius = options["near_goal"]
        if not is_int(radius) or radius < 1:
            raise ValueError(f"options['near_goal'] must be a radius, an int >= 1; got {radius!r}")
        near = t.near_goal(goal, int(radius))
        return int(near[int(rng.integers(len(near)))])
    order = t.goal_lookups(goal)[1]
    n = len(order)
    if "curriculum" in options:
        i = options["curriculum"]
        if not is_int(i) or i < 0:
            raise ValueError(f"options['curriculum'] must be an episode index, an int >= 0; got {i!r}")
        n = curriculum_count(n, int(i), curriculum_episodes)  # section 5.4.1
    return int(order[int(rng.integers(n))])


def draw_task(rng: np.random.Generator, maps: tuple[int, ...], goals: tuple[int, ...], curriculum_episodes: int,
              options: dict | None = None) -> tuple[int, int, int]:
    """The episode a reset begins, (map, goal, start cell), with the reset `options` checked.

    What the options leave open is drawn from `rng` in this order: the map, the goal, the
    start. The single env and the vector env both call this, so with the same generator they
    begin the same episode.
    """
    options = _goal_option(check_options(options, OPTIONS), goals)
    map_id = _pick(rng, options, "map", maps)
    goal = _pick(rng, options, "goal", goals)
    cell = _start(rng, options, _tables(map_id), map_id, goal, curriculum_episodes)
    return map_id, goal, cell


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
    `max_steps` steps. Single envs: stepping after the end raises; vector envs: autoreset, as
    gymnasium's. A step after the episode ended (or before the first reset) raises
    `EpisodeNotRunning`, gymnasium's `ResetNeeded`: call `reset()`.

    ## Arguments
    - `maps`: "train" (maps 0-99), "test" (maps 100-119) or a sequence of map ids in [0, 120).
    - `goals`: a sequence of goal ids, or None: the 12 training goals when every map is a
      training map, else all 16.
    - `max_steps`: episode cap, a positive int (100, section 5.4.1).
    - `curriculum_episodes`: length of the curriculum, a positive int (10,000 episodes, section
      5.4.1).
    - `render_mode`: None or "rgb_array" (the whole map, the goals numbered, the designated
      goal framed in black, the path, the agent and its window).

    `reset(options=...)` takes "map" (one of the env's maps), "goal" (one of its goals; or
    "target": "g<goal>"), "start" ((row, col), a free cell other than the goal's) and
    "curriculum" (the episode index i: the start is drawn among the
    max(int(N * min((i + 10) / curriculum_episodes, 1)), 1) free cells nearest to the goal by
    BFS distance, N the number of free cells other than the goal's; ties in row-major order)
    and "near_goal" (a radius r: the start is drawn among the free cells at most r rows and
    columns from the goal, so that it is in view for r <= 3, and at most 2r steps from it: the
    low level's pre-training task). "start", "curriculum" and "near_goal" exclude each other;
    any other key is an error. The action is an int, a numpy integer or a 0-d integer array in
    [0, 4); a bool, a float or a string is an error naming the action space.
    By default the map and the goal are uniform over the env's sets and the start uniform
    over the free cells other than the goal's; the draws are made in that order (map, goal,
    start; `draw_task`). `optimal_actions()` lists the actions that shorten the BFS distance
    to the goal (the Oracle's).

    ## Info
    pose (row, col), pose_id (row * 16 + col), map, goal, target ("g<goal>"), min_steps (BFS
    distance to the goal), is_success, visible_goals (ids of the goals in the window,
    ascending), steps.

    ## Registered Configurations
    - `vgpl/GoalGrid-v0`: this class with its defaults (training maps and goals);
      `gym.make("vgpl/GoalGrid-v0", maps="test")` gives the test split with all 16 goals;
      `gym.make_vec("vgpl/GoalGrid-v0", num_envs=N)` gives `GoalGridVectorEnv`
      (`vgpl_edu.envs.vector.grid`), N episodes stepped as array operations.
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
        self.maps, self.goals, self.max_steps, self.curriculum_episodes = check_settings(
            maps, goals, max_steps, curriculum_episodes)
        self.render_mode = check_render_mode(render_mode)
        self.action_space = spaces.Discrete(NUM_ACTIONS)
        self.observation_space = observation_space()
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
        self._ended = True  # no episode running: step() raises until reset()

    # ------------------------------------------------------------------ helpers
    @property
    def grid(self) -> GridMap:
        """The current episode's map."""
        if self._t is None:
            raise RuntimeError("call reset() before reading the map")
        return self._t.grid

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
        return [a for a in range(NUM_ACTIONS) if self._dist[nxt[a]] < here]

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        options, seed = check_options(options, OPTIONS), check_seed(seed)
        self._ended = True  # until the new episode has begun
        super().reset(seed=seed)
        self._map, self._goal, self._cell = draw_task(self.np_random, self.maps, self.goals,
                                                      self.curriculum_episodes, options)
        t = self._t = _tables(self._map)
        self._goal_cell = t.goal_cells[self._goal]
        self._dist = t.goal_lookups(self._goal)[0]
        stack = t.stack.copy()
        stack[1] = stack[2 + self._goal]  # the designated goal's channel
        self._stack = stack
        self._next = t.next_cell
        self._steps, self._path, self._ended = 0, [self._cell], False
        return self._observe()

    def step(self, action):
        if self._ended:
            raise EpisodeNotRunning(NOT_STARTED if self._t is None else EPISODE_ENDED)
        a = action if type(action) is int and 0 <= action < NUM_ACTIONS else check_action(action, NUM_ACTIONS,
                                                                                          ACTION_TEXT)
        self._cell = cell = self._next[self._cell][a]
        self._steps += 1
        self._path.append(cell)
        obs, info = self._observe()
        terminated = info["is_success"]
        truncated = (not terminated) and self._steps >= self.max_steps
        self._ended = terminated or truncated
        return obs, (1.0 if terminated else 0.0), terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._t is None:
            raise RuntimeError("call reset() before render()")
        return draw_grid_map(self._t.grid, goal=self._goal, agent=_POSES[self._cell],
                             path=[_POSES[i] for i in self._path])
