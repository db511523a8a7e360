"""The grid world of chapter 5: generator invariants, the shipped maps, BFS, the GoalGrid env."""
from __future__ import annotations

import json
import re
import warnings

import gymnasium as gym
import networkx as nx
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import vgpl_edu.envs
from vgpl_edu.agents.baselines import OraclePolicy, RandomPolicy
from vgpl_edu.envs import GRID_ENV_IDS, GoalGridEnv
from vgpl_edu.evaluation import evaluate
from vgpl_edu.world import gridworld
from vgpl_edu.world.gridworld import (GRID_SIZE, NUM_GOALS, NUM_MAPS, TEST_MAPS, TRAIN_GOALS, TRAIN_MAPS,
                                      UNSEEN_GOALS, GridMap, generate_map, generate_maps, load_maps, map_seed,
                                      save_maps)

INFO_KEYS = {"pose", "pose_id", "map", "goal", "target", "min_steps", "is_success", "visible_goals", "steps"}


@pytest.fixture(scope="module")
def maps():
    return load_maps()


def make(**kwargs):
    return gym.make("vgpl/GoalGrid-v0", **kwargs)


def free_graph(grid: GridMap) -> nx.Graph:
    g = nx.grid_2d_graph(GRID_SIZE, GRID_SIZE)
    g.remove_nodes_from([tuple(rc) for rc in np.argwhere(grid.obstacles).tolist()])
    return g


# ---------------------------------------------------------------------------- maps
def test_split_constants():
    assert NUM_MAPS == 120 and set(TRAIN_MAPS) | set(TEST_MAPS) == set(range(120))
    assert len(TRAIN_MAPS) == 100 and not set(TRAIN_MAPS) & set(TEST_MAPS)
    assert sorted(TRAIN_GOALS + UNSEEN_GOALS) == list(range(NUM_GOALS)) and len(TRAIN_GOALS) == 12


def test_shipped_maps_follow_section_5_4_1(maps):
    assert len(maps) == NUM_MAPS
    for k, grid in enumerate(maps):
        assert grid.obstacles.shape == (16, 16) and grid.obstacles.dtype == bool, k
        assert grid.obstacles[[0, -1], :].all() and grid.obstacles[:, [0, -1]].all(), k  # the wall
        assert 133 <= (~grid.obstacles).sum() <= 145, k  # the authors' maps' free cells
        assert nx.is_connected(free_graph(grid)), k  # every free cell reaches every other
        cells = [tuple(g) for g in grid.goals.tolist()]
        assert grid.goals.shape == (16, 2) and len(set(cells)) == 16, k
        assert not any(grid.obstacles[r, c] for r, c in cells), k
        for i in range(1, 16):
            if i != 8:  # the 7x7 window centred on the previous goal
                assert max(abs(cells[i][0] - cells[i - 1][0]), abs(cells[i][1] - cells[i - 1][1])) <= 3, (k, i)
        assert grid.seed == map_seed(0, k)


def test_shipped_file_is_the_regeneration_byte_for_byte(tmp_path):
    out = save_maps(generate_maps(), tmp_path / "maps.json")
    assert out.read_bytes() == gridworld.DEFAULT_PATH.read_bytes()
    assert gridworld.main(["--out", str(tmp_path / "cli.json")]) == 0
    assert (tmp_path / "cli.json").read_bytes() == out.read_bytes()
    text = out.read_text()
    assert text.endswith("}\n") and '"regenerate": "python -m vgpl_edu.world.gridworld"' in text


def test_generator_is_deterministic_per_seed(maps):
    a, b = generate_map(7), generate_map(7)
    assert a == b and a.seed == 7
    assert generate_map(8) != a
    assert generate_map(maps[5].seed) == maps[5]
    assert len({map_seed(0, k) for k in range(120)}) == 120
    assert generate_maps(2, seed=1) != generate_maps(2, seed=0)


@pytest.mark.parametrize("k", [0, 57, 119])
def test_bfs_distances_match_networkx(k, maps):
    grid = maps[k]
    graph = free_graph(grid)
    rng = np.random.default_rng(k)
    free = grid.free_cells()
    assert len(free) == graph.number_of_nodes() and (~grid.obstacles[free[:, 0], free[:, 1]]).all()
    for cell in [grid.goals[0], *free[rng.choice(len(free), 4, replace=False)]]:
        dist = grid.distances_from(cell)
        assert dist.dtype == np.int32 and dist.shape == (16, 16)
        expected = np.full((16, 16), -1, np.int32)
        for (r, c), d in nx.single_source_shortest_path_length(graph, tuple(cell.tolist())).items():
            expected[r, c] = d
        assert np.array_equal(dist, expected)
        assert grid.distances_from(tuple(cell.tolist())) is dist  # cached
        assert not dist.flags.writeable


def test_map_round_trip_and_read_only(maps):
    grid = maps[3]
    assert GridMap.from_dict(json.loads(json.dumps(grid.to_dict()))) == grid
    assert grid.to_dict()["obstacles"][0] == "".join("#" if v else "." for v in grid.obstacles[0])
    with pytest.raises(ValueError):
        grid.obstacles[0, 0] = True  # read-only: the cached distances stay right


def test_load_maps_without_the_file_generates_them(maps, tmp_path, monkeypatch):
    missing = tmp_path / "none" / "maps.json"
    monkeypatch.setattr(gridworld, "DEFAULT_PATH", missing)
    assert load_maps() == maps
    assert not missing.exists()  # nothing written
    assert load_maps() is load_maps()  # cached in-process


def _with_goal(grid: GridMap, i: int, cell) -> GridMap:
    goals = grid.goals.copy()
    goals[i] = cell
    return GridMap(grid.obstacles, goals, grid.seed)


def _disconnected(grid: GridMap) -> GridMap:
    """A free cell walled in: its 4 neighbours made obstacles (none of them a goal)."""
    goals = set(map(tuple, grid.goals.tolist()))

    def around(r, c):
        return [(rr, cc) for rr, cc in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)) if 0 <= rr < 16 and 0 <= cc < 16]

    r, c = next((r, c) for r, c in grid.free_cells().tolist()
                if (r, c) not in goals and not goals & set(around(r, c)))
    obstacles = grid.obstacles.copy()
    for cell in around(r, c):
        obstacles[cell] = True
    return GridMap(obstacles, grid.goals, grid.seed)


def _first_obstacle(grid):
    return tuple(np.argwhere(grid.obstacles)[0].tolist())


def _far_goal(grid: GridMap) -> GridMap:
    """Goal 1 moved to a free cell outside the window of goal 0."""
    r0, c0 = grid.goals[0].tolist()
    used = set(map(tuple, grid.goals.tolist()))
    cell = next((r, c) for r, c in grid.free_cells().tolist() if max(abs(r - r0), abs(c - c0)) > 3 and (r, c) not in used)
    return _with_goal(grid, 1, cell)


MAP_ERRORS = {
    "goal on an obstacle": (lambda g: _with_goal(g, 3, _first_obstacle(g)).validate(), r"goal 3 at \(\d+, \d+\) lies on an obstacle"),
    "goal outside": (lambda g: _with_goal(g, 0, (16, 0)).validate(), r"goal 0 at \(16, 0\) lies outside the 16x16 grid"),
    "goals share a cell": (lambda g: _with_goal(g, 9, g.goals[8]).validate(), r"goals must be on distinct cells; goal 9 shares"),
    "chain rule": (lambda g: _far_goal(g).validate(), r"goal 1 at \(\d+, \d+\) lies outside the 7x7 window centred on goal 0"),
    "disconnected": (lambda g: _disconnected(g).validate(), r"the free cells must be 4-connected"),
    "bad obstacles array": (lambda g: GridMap(g.obstacles.astype(int), g.goals).validate(),
                            r"obstacles must be a \(16, 16\) bool array"),
    "bad goals array": (lambda g: GridMap(g.obstacles, g.goals[:3]).validate(), r"goals must be a \(16, 2\) int array"),
    "malformed map dict": (lambda g: GridMap.from_dict({"seed": 1, "goals": []}), r"malformed grid map: missing field 'obstacles'"),
    "bad obstacle row": (lambda g: GridMap.from_dict({**g.to_dict(), "obstacles": ["x" * 16] * 16}),
                         r"malformed grid map: obstacles must be 16 strings"),
    "bad n": (lambda g: generate_maps(0), r"n must be a positive int; got 0"),
}


@pytest.mark.parametrize("case", list(MAP_ERRORS))
def test_map_rules_raise_clear_errors(case, maps):
    call, message = MAP_ERRORS[case]
    with pytest.raises(ValueError, match=message):
        call(maps[0])


def test_malformed_maps_file(tmp_path, maps):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match=r"^malformed grid maps file .*bad\.json: Expecting property name"):
        load_maps(bad)
    doc = json.loads(gridworld.maps_to_json(maps[:2]))
    doc["maps"][1]["goals"][4] = doc["maps"][1]["goals"][5]
    broken = tmp_path / "broken.json"
    broken.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=r"^malformed grid maps file .*broken\.json: map 1: .*distinct cells"):
        load_maps(broken)
    with pytest.raises(FileNotFoundError, match="no grid maps file"):
        load_maps(tmp_path / "absent.json")


# ---------------------------------------------------------------------------- env conformance
def test_registered():
    assert GRID_ENV_IDS == ("vgpl/GoalGrid-v0",) and "vgpl/GoalGrid-v0" in gym.registry
    assert isinstance(make().unwrapped, GoalGridEnv) and vgpl_edu.envs.GoalGridEnv is GoalGridEnv


@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
@pytest.mark.parametrize("split", ["train", "test"])
def test_check_env(split, render_mode):
    env = make(maps=split, render_mode=render_mode)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    env.close()


def rollout(env, seed: int, steps: int):
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [(obs, 0.0, False, False, info)]
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        out.append((obs, r, term, trunc, info))
        if term or trunc:
            obs, info = env.reset()
            out.append((obs, 0.0, False, False, info))
    return out


def test_same_seed_same_rollout():
    a, b = (rollout(make(max_steps=20), seed=123, steps=50) for _ in range(2))
    assert len(a) == len(b)
    for t, (x, y) in enumerate(zip(a, b)):
        assert x[0].keys() == y[0].keys() and all(np.array_equal(x[0][k], y[0][k]) for k in x[0]), t
        assert x[1:] == y[1:], t
    assert any(step[3] for step in a)  # an episode ended along the way (truncated after 20)


def test_defaults_and_spaces():
    train, test = make().unwrapped, make(maps="test").unwrapped
    assert train.maps == TRAIN_MAPS and train.goals == TRAIN_GOALS
    assert test.maps == TEST_MAPS and test.goals == tuple(range(16))
    assert make(maps=[100, 101]).unwrapped.goals == tuple(range(16))
    assert make(maps=range(3), goals=[2, 5]).unwrapped.goals == (2, 5)
    assert make(maps=[0, 1]).unwrapped.goals == TRAIN_GOALS
    seen = {(info["map"], info["goal"]) for info in (train.reset(seed=s)[1] for s in range(200))}
    assert {m for m, _ in seen} <= set(TRAIN_MAPS) and {g for _, g in seen} == set(TRAIN_GOALS)
    assert train.observation_space["window"].shape == (18, 7, 7) and train.action_space.n == 4


def test_observation_and_info_agree(maps):
    env = make(maps="test")
    for obs, _, _, _, info in rollout(env, seed=4, steps=60):
        assert set(info) == INFO_KEYS
        r, c = info["pose"]
        grid = maps[info["map"]]
        win, goal = obs["window"], obs["goal"]
        assert win.dtype == np.float32 and goal.dtype == np.float32
        assert goal.sum() == 1 and goal[info["goal"]] == 1 and info["target"] == f"g{info['goal']}"
        assert info["pose_id"] == r * 16 + c and win[0, 3, 3] == 0  # the agent stands on a free cell
        assert np.array_equal(win[1], win[2 + info["goal"]])  # the designated goal's channel
        assert info["visible_goals"] == tuple(i for i in range(16) if win[2 + i].any())
        assert info["min_steps"] == grid.distances_from((r, c))[tuple(grid.goals[info["goal"]])]
        assert info["is_success"] == (info["min_steps"] == 0)


def _corner_case(maps, corner):
    r0, c0 = corner
    for k in TRAIN_MAPS:
        g = maps[k]
        cells = [tuple(x) for x in g.goals.tolist()]
        near = [i for i, (r, c) in enumerate(cells) if abs(r - r0) <= 3 and abs(c - c0) <= 3]
        if not g.obstacles[r0, c0] and corner not in cells and any(i in TRAIN_GOALS for i in near):
            return k, next(i for i in near if i in TRAIN_GOALS)
    raise AssertionError("no map with a free corner and a goal near it")


@pytest.mark.parametrize("corner", [(1, 1), (14, 14)])  # the free cells nearest the corners (inside the wall)
def test_window_at_a_corner(corner, maps):
    k, goal = _corner_case(maps, corner)
    grid = maps[k]
    env = make()
    obs, info = env.reset(seed=0, options={"map": k, "goal": goal, "start": corner})
    win = obs["window"]
    assert info["pose"] == corner and info["map"] == k
    r0, c0 = corner[0] - 3, corner[1] - 3  # the map cell under window cell (0, 0)
    for i in range(7):
        for j in range(7):
            r, c = r0 + i, c0 + j
            inside = 0 <= r < 16 and 0 <= c < 16
            assert win[0][i, j] == (grid.obstacles[r, c] if inside else 1), (i, j)  # outside reads as obstacle
            cell = (r, c) if inside else None
            for g in range(16):
                assert win[2 + g][i, j] == (cell == tuple(grid.goals[g].tolist())), (i, j, g)
    assert (win[0][:2, :] == 1).all() if corner == (1, 1) else (win[0][5:, :] == 1).all()  # two rows off the map
    assert win[1].sum() == 1 and goal in info["visible_goals"]


def test_stay_on_collision(maps):
    env = make(maps=range(120), goals=range(16))
    k = next(k for k in range(120) if not maps[k].obstacles[1, 1] and (1, 1) not in map(tuple, maps[k].goals.tolist()))
    env.reset(seed=0, options={"map": k, "start": (1, 1)})
    for a in (0, 2):  # up and left into the wall
        *_, info = env.step(a)
        assert info["pose"] == (1, 1) and info["steps"] == (1 if a == 0 else 2)
    grid = maps[k]
    r, c = next((r, c) for r, c in grid.free_cells().tolist()
                if r + 1 < 16 and grid.obstacles[r + 1, c] and (r, c) not in map(tuple, grid.goals.tolist()))
    env.reset(seed=0, options={"map": k, "start": (r, c)})
    assert env.step(1)[4]["pose"] == (r, c)  # down into an obstacle
    free = next(a for a, (dr, dc) in enumerate(((-1, 0), (1, 0), (0, -1), (0, 1)))
                if 0 <= r + dr < 16 and 0 <= c + dc < 16 and not grid.obstacles[r + dr, c + dc])
    dr, dc = ((-1, 0), (1, 0), (0, -1), (0, 1))[free]
    assert env.step(free)[4]["pose"] == (r + dr, c + dc)  # a free move moves


def test_oracle_reaches_the_goal_in_min_steps():
    env = make(maps="test")
    oracle = OraclePolicy(env, seed=0)
    for seed in range(10):
        obs, info = env.reset(seed=seed)
        start_min = info["min_steps"]
        rewards = []
        done = False
        while not done:
            assert oracle.optimal_actions()  # not at the goal yet
            obs, r, term, trunc, info = env.step(oracle(obs, info))
            rewards.append(r)
            done = term or trunc
        assert term and not trunc and info["is_success"] and info["min_steps"] == 0
        assert info["steps"] == start_min == len(rewards) and rewards[-1] == 1.0 and sum(rewards) == 1.0
        assert env.unwrapped.optimal_actions() == []


def test_truncation_at_max_steps():
    env = make(max_steps=5)
    obs, info = env.reset(seed=0)
    while info["min_steps"] <= 10:
        obs, info = env.reset()
    for t in range(1, 6):
        _, r, term, trunc, info = env.step(t % 4)
        assert r == 0.0 and not term and trunc == (t == 5) and info["steps"] == t


def test_curriculum(maps):
    env = make(curriculum_episodes=10_000).unwrapped
    firsts = [env.reset(seed=s, options={"curriculum": 0})[1] for s in range(30)]
    assert all(info["min_steps"] == 1 for info in firsts)  # the one nearest cell (N * 10 / 10000 < 1)
    # episode 4990: the nearest half of the N cells
    info = env.reset(seed=0, options={"map": 0, "goal": 0, "curriculum": 4990})[1]
    dist = maps[0].distances_from(maps[0].goals[0])
    d = np.sort(dist[dist > 0], kind="stable")
    half = [env.reset(seed=s, options={"map": 0, "goal": 0, "curriculum": 4990})[1]["min_steps"] for s in range(100)]
    assert max(half) <= d[len(d) // 2 - 1] and info["min_steps"] <= d[len(d) // 2 - 1]
    late = [env.reset(seed=s, options={"map": 0, "goal": 0, "curriculum": 20_000})[1] for s in range(300)]
    assert max(i["min_steps"] for i in late) > d[len(d) // 2]  # past the curriculum: anywhere
    assert len({i["pose"] for i in late}) > 100
    short = make(curriculum_episodes=10).unwrapped  # (0 + 10) / 10 = 1: anywhere from episode 0
    assert max(short.reset(seed=s, options={"curriculum": 0})[1]["min_steps"] for s in range(50)) > 5


def test_goal_by_target_name():
    env = make(maps="test")
    _, info = env.reset(seed=0, options={"target": "g13"})
    assert info["goal"] == 13 and info["target"] == "g13"


def test_render():
    env = make(render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(3):
        frame = env.render()
        assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
        assert frame.shape[:2] == (16 * 24, 16 * 24)
        env.step(env.action_space.sample())
    plain = make()
    plain.reset(seed=0)
    assert plain.render() is None


def test_evaluate_oracle_and_random():
    env = make()
    result = evaluate(OraclePolicy(env), env, episodes=20, seed=1, progress=False).summary()
    assert result["SR"] == 1.0 and result["SPL"] == 1.0 and result["AS"] == result["MS"]
    rand = evaluate(RandomPolicy.for_env(env), env, episodes=20, seed=1, progress=False).summary()
    assert rand["SR"] < 1.0


def test_oracle_still_refuses_other_envs():
    with pytest.raises(ValueError, match="OraclePolicy needs a vgpl house env"):
        OraclePolicy(gym.make("CartPole-v1"))


def test_step_before_reset():
    with pytest.raises(RuntimeError, match="reset"):
        make().unwrapped.step(0)


# ---------------------------------------------------------------------------- bad input
def _stepped(**kwargs):
    env = make(**kwargs).unwrapped
    env.reset(seed=0)
    return env


def _reset(options, **kwargs):
    return make(**kwargs).reset(seed=0, options=options)


def _obstacle_of_map0(maps):
    return tuple(np.argwhere(maps[0].obstacles)[0].tolist())


TRAIN_IDS = re.escape(", ".join(map(str, TRAIN_GOALS)))
BAD_INPUT = {
    "unknown maps": (lambda m: make(maps="val"),
                     r"maps must be one of 'train', 'test' or a sequence of map ids in \[0, 120\); got 'val'"),
    "map id out of range": (lambda m: make(maps=[3, 120]), r"maps must be one of .*; got \[3, 120\]"),
    "empty maps": (lambda m: make(maps=[]), r"maps must be one of .*; got \[\]"),
    "maps as an int": (lambda m: make(maps=5), r"maps must be one of .*; got 5"),
    "goal id out of range": (lambda m: make(goals=[0, 16]),
                             r"goals must be a sequence of goal ids in \[0, 16\) or None; got \[0, 16\]"),
    "goals as a string": (lambda m: make(goals="g1"), r"goals must be a sequence of goal ids"),
    "bad max_steps": (lambda m: make(max_steps=0), r"max_steps must be a positive int; got 0"),
    "bad curriculum_episodes": (lambda m: make(curriculum_episodes=0), r"curriculum_episodes must be a positive int; got 0"),
    "bad render_mode": (lambda m: GoalGridEnv(render_mode="human"), r"render_mode must be None or 'rgb_array'; got 'human'"),
    "action 4": (lambda m: _stepped().step(4), r"action must be an int in \[0, 4\) \(up, down, left, right\); got 4"),
    "action -1": (lambda m: _stepped().step(-1), r"action must be an int in \[0, 4\) .*; got -1"),
    "action 2.5": (lambda m: _stepped().step(2.5), r"action must be an int in \[0, 4\) .*; got 2.5"),
    "action name": (lambda m: _stepped().step("up"), r"action must be an int in \[0, 4\) .*; got 'up'"),
    "map not in the env's set": (lambda m: _reset({"map": 100}), r"options\['map'\] must be one of 0, 1, 2, .*, 99; got 100"),
    "unseen goal in the train env": (lambda m: _reset({"goal": 2}), rf"options\['goal'\] must be one of {TRAIN_IDS}; got 2"),
    "unknown target": (lambda m: _reset({"target": "g5"}), r"options\['target'\] must be one of g0, g1, g3, .*; got 'g5'"),
    "start on an obstacle": (lambda m: _reset({"map": 0, "start": _obstacle_of_map0(m)}),
                             r"options\['start'\] must be a free cell; \(\d+, \d+\) is an obstacle in map 0"),
    "start on the goal": (lambda m: _reset({"map": 0, "goal": 4, "start": tuple(m[0].goals[4].tolist())}),
                          r"options\['start'\] must not be the goal's cell; \(\d+, \d+\) is goal 4"),
    "start outside": (lambda m: _reset({"start": (16, 0)}), r"options\['start'\] must be a \(row, col\) inside the 16x16 grid; got \(16, 0\)"),
    "start not a pair": (lambda m: _reset({"start": 5}), r"options\['start'\] must be a \(row, col\)"),
    "start and curriculum": (lambda m: _reset({"start": (0, 0), "curriculum": 3}), r"'start' and 'curriculum' exclude each other"),
    "negative curriculum": (lambda m: _reset({"curriculum": -1}), r"options\['curriculum'\] must be an episode index, an int >= 0; got -1"),
    "unknown option": (lambda m: _reset({"house": 0}), r"options: unknown key 'house'; allowed: map, goal, target, start, curriculum"),
}


@pytest.mark.parametrize("case", list(BAD_INPUT))
def test_bad_input_raises_a_clear_value_error(case, maps):
    call, message = BAD_INPUT[case]
    with pytest.raises(ValueError, match=message):
        call(maps)


# ---------------------------------------------------------------- Tables 5.1, 5.3, 5.4: rows and claims
def _grid_rows(sr: dict[str, list[float]], split: str = "unseen", episodes: int | None = 500) -> list[dict]:
    return [{"method": m, "split": split, "SR_seeds": v} | ({"episodes": episodes} if episodes else {})
            for m, v in sr.items()]


def test_grid_rows_carry_their_test_tasks_and_an_sr_interval_floored_at_the_binomial_spread():
    from vgpl_edu.experiments import goal_grid as ch5
    from vgpl_edu.utils.stats import interval

    summary = {"SR": 1.0, "SPL": 0.9, "AS": 10.0, "MS": 9.0, "episodes": 30}
    rows = ch5.method_rows("Oracle", [1, 5], {s: {split: dict(summary) for split in ch5.SPLITS} for s in (1, 5)})
    assert [r["episodes"] for r in rows] == [30] * 3
    assert rows[0]["SR_ci"] == [round(v, 4) for v in interval([1.0, 1.0], trials=30)] and rows[0]["SR_ci"][0] < 1.0
    assert rows[0]["SPL_ci"] is None or rows[0]["SPL_ci"][0] == rows[0]["SPL_ci"][1]  # SPL: no binomial floor


def test_table_5_3_claims_gate_the_learned_baselines_on_random():
    """HRL-GRG above DQN holds only where DQN's SR is above Random's; Random itself is not gated, and
    Tables 5.1 and 5.4 (no Random row) are not either."""
    from vgpl_edu.experiments import goal_grid as ch5
    from vgpl_edu.experiments.base import find_claim
    from vgpl_edu.utils.stats import BASELINE_DID_NOT_LEARN, HOLDS, compare

    sr = {"Random": [0.15, 0.17, 0.16], "HRL-GRG": [0.7, 0.72, 0.68], "H-DQN": [0.4, 0.42, 0.38],
          "DQN": [0.16, 0.15, 0.17]}
    found = ch5.TABLE_5_3.claims({"rows": _grid_rows(sr)})
    assert find_claim(found, "table5.3/sr_above/HRL-GRG/DQN")["verdict"] == BASELINE_DID_NOT_LEARN
    above = find_claim(found, "table5.3/sr_above/HRL-GRG/H-DQN")
    c = compare(sr["HRL-GRG"], sr["H-DQN"], trials=500)
    assert above["verdict"] == HOLDS and above["effect"] == round(c.effect, 4)
    assert above["effect_ci"] == [round(v, 4) for v in c.effect_ci]
    # a result written before the rows carried `episodes`: its budget's tasks per split
    old = {"rows": _grid_rows(sr, episodes=None), "provenance": {"budget": "lesson"}}
    c = compare(sr["HRL-GRG"], sr["H-DQN"], trials=ch5.GridScale.at("lesson").tasks)
    assert find_claim(ch5.TABLE_5_3.claims(old), "table5.3/sr_above/HRL-GRG/H-DQN")["effect_ci"] == [
        round(v, 4) for v in c.effect_ci]
    ablations = ch5.TABLE_5_4.claims({"rows": _grid_rows({"HRL-GRG": [0.7, 0.72, 0.68], "-relation": [0.3, 0.32, 0.28],
                                                          "-termination": [0.6, 0.62, 0.58],
                                                          "-high-level": [0.5, 0.52, 0.48]})})
    harmful = find_claim(ablations, "table5.4/most_harmful/-relation")
    assert harmful["verdict"] == HOLDS and harmful["closest"] == "-high-level"
    assert harmful["effect"] == pytest.approx(0.2) and set(harmful["comparisons"]) == {"-termination", "-high-level"}
