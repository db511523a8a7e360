"""The option loop of HRL-GRG (`agents.options`) through the goal grid's adapter (`agents.hrl_grg`):
scripted episodes whose options must begin and end where a reference, written from the rules of
section 5.3 and the map alone (not from the env or the loop), says; and the loop's SMDP transitions
and updates on a toy world of three goals."""
from dataclasses import dataclass

import numpy as np
import pytest
import torch

import vgpl_edu  # noqa: F401 - registers the envs
from vgpl_edu.agents.hrl_grg import RANDOM, HierarchicalAgent, HRLConfig, evaluate_hierarchical
from vgpl_edu.agents.nets import QNetwork
from vgpl_edu.agents.options import (NONE, HighInputs, MethodFlags, OptionAgent, OptionEpisodes, check_method,
                                     run_options)
from vgpl_edu.envs.goal_grid import MOVES
from vgpl_edu.world.gridworld import CHAIN_STARTS, GRID_SIZE, TRAIN_GOALS, load_maps

MAP = 0


# ---------------------------------------------------------------- the grid world, from its map alone
def _in_view(grid, cell) -> set[int]:
    """The goals in the 7 x 7 window around `cell`."""
    return {j for j, g in enumerate(grid.goals.tolist()) if max(abs(g[0] - cell[0]), abs(g[1] - cell[1])) <= 3}


def _move(grid, cell, action):
    r, c = cell[0] + MOVES[action][0], cell[1] + MOVES[action][1]
    inside = 0 <= r < GRID_SIZE and 0 <= c < GRID_SIZE
    return (r, c) if inside and not grid.obstacles[r, c] else cell


def _path_to(grid, start, target) -> list[int]:
    """Actions of a shortest path from `start` to `target` (BFS distances, the first shortening move)."""
    dist, cell, actions = grid.distances_from(target), tuple(start), []
    while cell != tuple(target):
        a = next(a for a in range(4) if dist[_move(grid, cell, a)] == dist[cell] - 1)
        actions.append(a)
        cell = _move(grid, cell, a)
    return actions


def _task(grid):
    """A chain pair (j, g): the goal g (a training goal) follows j, and a start from which neither is in view,
    6 to 12 steps from j: (j, g, start)."""
    for g in TRAIN_GOALS:
        j = g - 1
        if g in CHAIN_STARTS:
            continue
        for start in map(tuple, grid.free_cells().tolist()):
            d = grid.distances_from(grid.goals[j])[start]
            if not {j, g} & _in_view(grid, start) and 6 <= d <= 12:
                return j, g, start
    raise AssertionError("no such task on the map")


def _reference(grid, cells, goal, subgoals, plans, cap, termination):
    """Each option's (sub-goal, first step, last step, why it ended, the goals that end it on sight) from the
    rules: reached its sub-goal; the episode's goal reached; a goal on its plan tau*(sg, g), not in view when
    it began, came into view (with termination); N_max^l steps; the episode's end."""
    out, t, k, last = [], 0, 0, len(cells) - 1
    while t < last:
        sg, first = subgoals[k], t
        ends_on = plans.get(sg, set()) - _in_view(grid, cells[t]) if termination else set()
        k += 1
        while True:
            t += 1
            if sg != RANDOM and cells[t] == tuple(grid.goals[sg]):
                why = "sub-goal reached"
            elif cells[t] == tuple(grid.goals[goal]):
                why = "goal reached"
            elif ends_on & _in_view(grid, cells[t]):
                why = "a goal on its plan appeared"
            elif t - first >= cap:
                why = f"{cap} low-level steps"
            elif t == last:
                why = "episode truncated"
            else:
                continue
            break
        out.append((sg, first, t, why, ends_on))
    return out


def _scripted(agent, task, actions, subgoals):
    """One test episode where the high level proposes `subgoals` one option after another and the low level
    plays `actions`; checks what the high level saw at each choice. Returns the episode's trace."""
    grid, steps, options, cells = load_maps()[MAP], [0], [0], [tuple(task["start"])]
    for a in actions:
        cells.append(_move(grid, cells[-1], a))

    def choose(seen: HighInputs, weight, epsilon, rng):
        view = _in_view(grid, cells[steps[0]])
        assert set(np.flatnonzero(seen.in_view[0])) == view  # the goals in view, as the window shows them
        assert set(np.flatnonzero(seen.mask[0])) == view | {RANDOM}  # the candidates: those, and random
        options[0] += 1
        return np.array([subgoals[options[0] - 1]])

    def low_actions(window, subgoal, rng):
        assert subgoal[0] == subgoals[options[0] - 1]  # the low level acts under the running option
        steps[0] += 1
        return np.array([actions[steps[0] - 1]])

    agent.choose, agent.low_actions = choose, low_actions
    (trace,) = evaluate_hierarchical(agent, [task], seed=0, maps=(MAP,), records=True).traces
    assert trace["cells"] == cells[:len(trace["cells"])]
    return trace


@pytest.mark.parametrize("method", ["hrl-grg", "-termination", "h-dqn"])
def test_grid_options_end_where_the_rules_say(method):
    """The walk approaches goal j (not in view at the start), reaches it and goes on to the episode's goal g
    (j -> g is a chain); the GRG's plans are tau*(random, g) = random -> j -> g and tau*(j, g) = j -> g. The
    options alternate random and j; each must end exactly where the reference says, and between the methods
    every rule ends some option."""
    grid = load_maps()[MAP]
    j, g, start = _task(grid)
    to_j = _path_to(grid, start, grid.goals[j])
    actions = to_j + [3, 2, 3, 2] + _path_to(grid, grid.goals[j], grid.goals[g])  # right, left twice at j
    cfg = HRLConfig(method=method, max_low_steps=4, max_steps=100)
    agent = HierarchicalAgent(cfg, QNetwork(2, 4))
    for _ in range(20):
        agent.grg.record(RANDOM, {j: 1})
        agent.grg.record(j, {g: 1})
    plans = {}
    if cfg.uses_grg:
        assert agent.grg.plan(RANDOM, g)[0] == [RANDOM, j, g] and agent.grg.plan(j, g)[0] == [j, g]
        plans = {RANDOM: {j, g}, j: {g}}
    subgoals = [RANDOM, j] * 20
    trace = _scripted(agent, {"map": MAP, "goal": g, "start": start}, actions, subgoals)
    assert trace["success"] and trace["steps"] == len(actions)
    cells = trace["cells"]
    expected = _reference(grid, cells, g, subgoals, plans, cfg.max_low_steps, cfg.use_termination and cfg.uses_grg)
    got = [(o["subgoal"], o["first"], o["last"], o["ended"], set(o["ends_on"])) for o in trace["options"]]
    assert got == expected
    reasons = {why for *_, why, _ in expected}
    assert {"4 low-level steps", "goal reached"} <= reasons
    if method == "hrl-grg":  # j comes into view on the way: the random option hands over at once
        assert "a goal on its plan appeared" in reasons
        assert expected[0][3] == "a goal on its plan appeared" and j in _in_view(grid, cells[expected[0][2]])
    else:  # no plan ends an option: the options of j run to j or to N_max^l
        assert "a goal on its plan appeared" not in reasons and "sub-goal reached" in reasons


def test_a_plan_is_made_once_per_episode_from_the_goals_not_in_view():
    """begin_options plans tau*(sg, g) when sg is first chosen in its episode and keeps that plan for the
    episode, though the GRG changes; a new episode plans anew; goals in view at the start never end the option."""
    agent = HierarchicalAgent(HRLConfig(method="-high-level", max_low_steps=4), QNetwork(2, 4))
    grid = load_maps()[MAP]
    j, g, start = _task(grid)
    for _ in range(20):
        agent.grg.record(RANDOM, {j: 1})
        agent.grg.record(j, {g: 1})
    opt = agent.option_state(2)
    agent.plan_episodes(opt, np.arange(2), np.array([g, g]))
    window = np.zeros((2, 18, 7, 7), np.float32)
    window[1, 2 + g, 0, 0] = 1.0  # env 1 sees g
    seen = HighInputs(inputs=(), mask=np.array([[False] * 16 + [True]] * 2), in_view=window[:, 2:].any(axis=(2, 3)),
                      start={"view": np.zeros((2, 17, 7, 7), bool), "goal": np.zeros((2, 16), np.float32)})
    agent.begin_options(opt, np.arange(2), seen, np.zeros(2), np.random.default_rng(0))
    assert (opt.subgoal == RANDOM).all() and opt.planned[:, RANDOM].all()
    assert set(np.flatnonzero(opt.better[0])) == {j, g} and set(np.flatnonzero(opt.better[1])) == {j}
    for _ in range(200):  # the GRG now plans random -> g directly
        agent.grg.record(RANDOM, {g: 1})
    assert agent.grg.plan(RANDOM, g)[0] == [RANDOM, g]
    opt.subgoal[:] = NONE
    agent.begin_options(opt, np.arange(2), seen, np.zeros(2), np.random.default_rng(0))
    assert set(np.flatnonzero(opt.better[0])) == {j, g}  # the episode's plan
    agent.plan_episodes(opt, np.array([0]), np.array([g]))  # env 0 begins a new episode
    agent.begin_options(opt, np.array([0]), HighInputs((), seen.mask[:1], seen.in_view[:1],
                                                       {k: v[:1] for k, v in seen.start.items()}),
                        np.zeros(1), np.random.default_rng(0))
    assert set(np.flatnonzero(opt.better[0])) == {g}


# ---------------------------------------------------------------- the loop on a toy world
TOY_RANDOM = 3  # three goals, node 3 the random sub-goal


@dataclass
class ToyConfig(MethodFlags):
    method: str = "hrl-grg"
    gamma: float = 0.9
    max_low_steps: int = 3
    lr: float = 1e-2
    batch_size: int = 2
    replay_size: int = 100
    target_update: int = 1000
    learning_starts: int = 1
    softmax_temperature: float = 0.1

    def __post_init__(self) -> None:
        check_method(self.method)


class ToyAgent(OptionAgent):
    """Three goals; Q_h of every candidate is one linear unit of the option's start step t."""

    def __init__(self, cfg: ToyConfig, update_every: int = 1) -> None:
        super().__init__(cfg, 3, torch.nn.Linear(1, 1), None, state={"t": ((), np.int64)},
                         next_state={"t2": ((), np.int64)}, update_every=update_every)

    def q_values(self, net, t, weight, mask):
        q = net(torch.as_tensor(t, dtype=torch.float32)[:, None]).expand(-1, 4)
        return q.masked_fill(~torch.as_tensor(mask), float("-inf"))

    def replayed(self, b):
        return (b["t"],), (b["t2"],)


class ToyEpisodes(OptionEpisodes):
    """One env; episode k lasts `lengths[k]` steps and ends at its goal (reward 1) where `success[k]`; goal 0
    is in view from step 2 on, and the agent stands on goal 1 at step 4."""

    def __init__(self, lengths, success):
        self.lengths, self.success, self.total = lengths, success, len(lengths)
        self.episode, self.t = np.array([0]), 0

    def reset(self):
        return np.array([2])

    def high_inputs(self, idx):
        view = self.in_view()
        t = np.array([self.t])
        return HighInputs((t,), np.concatenate([view, [[True]]], axis=1), view, {"t": t})

    def step(self, subgoal, live, rng):
        self.t += 1
        end = self.t == self.lengths[self.episode[0]]
        win = end and self.success[self.episode[0]]
        return np.array([float(win)]), np.array([win]), np.array([end])

    def in_view(self):
        return np.array([[self.t >= 2, False, False]])

    def at(self, nodes):
        return np.array([self.t == 4 and nodes[0] == 1])

    def next_state(self, idx):
        return {"t2": np.array([self.t]), "mask2": np.ones((1, 4), bool)}

    def next_episodes(self, ended, live, reward, terminated):
        k = self.episode[0] + 1
        self.episode[0], self.t = (k, 0) if k < self.total else (-1, self.t)
        return (np.array([0]), np.array([2])) if k < self.total else (np.zeros(0, int), np.zeros(0, int))


def test_the_loop_stores_one_smdp_transition_per_option_and_updates_per_option():
    """Episode 0 (7 steps, a success), then episode 1 (3 steps, cut off): each ended option is one transition
    for the high level, its start step s and end step s', its return sum_t gamma^t r_t+1, its discount
    gamma^N_t and done only where the goal ended the episode; one update per stored option once learning
    starts; the GRG counts, per option, the step at which each goal first appeared."""
    cfg = ToyConfig(method="-termination", max_low_steps=5)
    agent = ToyAgent(cfg)
    plan = iter([1, TOY_RANDOM, 1, TOY_RANDOM])
    began = []
    run = ToyEpisodes([7, 3], [True, False])

    def choose(seen, weight, epsilon, rng):
        began.append((int(run.episode[0]), run.t))
        return np.array([next(plan)])

    agent.choose = choose
    run_options(agent, run, np.random.default_rng(0), learning=True, epsilon=0.5)
    # episode 0: option 1 from t = 0 reaches goal 1 at t = 4; random from 4 runs to the episode's end at 7;
    # episode 1: option 1 from 0 ends with the episode at 3 (a failure)
    assert began == [(0, 0), (0, 4), (1, 0)]
    n = len(agent.replay)
    assert n == 3 and agent.learner.updates == 3  # learning_starts 1: an update per stored option
    d = {k: v[:n] for k, v in agent.replay.data.items()}
    assert d["subgoal"].tolist() == [1, TOY_RANDOM, 1]
    assert d["t"].tolist() == [0, 4, 0] and d["t2"].tolist() == [4, 7, 3]  # s at the option's start, s' at its end
    assert d["discount"] == pytest.approx([0.9 ** 4, 0.9 ** 3, 0.9 ** 3])
    assert d["reward"] == pytest.approx([0.0, 0.9 ** 2, 0.0])  # the goal's 1 at the option's third step
    assert d["done"].tolist() == [0.0, 1.0, 0.0]  # the goal ended episode 0; episode 1 was cut off, not done
    # the GRG: goal 0 first appeared at the 2nd step of each option 1 (from t = 0), at the 1st of the random one
    counts = agent.grg.counts
    assert counts[1, 0, 1] == 2 and counts[TOY_RANDOM, 0, 0] == 1  # event k - 1 (0-based) for step k
    assert counts[1, 2, cfg.max_low_steps] == 2  # goal 2 never seen: event N + 1


def test_updates_come_every_update_every_options():
    agent = ToyAgent(ToyConfig(method="-termination", max_low_steps=1), update_every=2)
    agent.choose = lambda seen, *_: np.array([TOY_RANDOM])
    run_options(agent, ToyEpisodes([5], [False]), np.random.default_rng(0), learning=True, epsilon=0.0)
    assert len(agent.replay) == 5 and agent.learner.updates == 2  # options 1..5, an update after every second
