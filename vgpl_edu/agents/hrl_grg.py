"""HRL-GRG (section 5.3) and H-DQN in the goal grid world, with the ablations of Table 5.4.

One agent class; the methods are flags of `HRLConfig` (`agents.options.MethodFlags`):

| method         | high level                                          | relation | termination |
|----------------|-----------------------------------------------------|----------|-------------|
| `h-dqn`        | Q over all goals + random, one-hot final goal       | -        | -           |
| `hrl-grg`      | one Q per candidate, its map x C(tau*(sg, g))       | yes      | yes         |
| `-relation`    | same network, candidate map not weighted            | no       | yes         |
| `-termination` | as hrl-grg                                          | yes      | no          |
| `-high-level`  | no network: the candidate with the best C(tau*)     | yes      | yes         |

Exploration (with probability epsilon) samples a candidate from softmax(C / T) where the
method uses the relation (the authors' code), and uniformly otherwise (h-dqn, -relation).

`-relation` uses no relation value C(tau*) anywhere: C neither weighs the candidates' inputs,
nor picks the sub-goal, nor drives exploration, so its choices do not depend on the GRG at all.
The GRG's other role stays, as Table 5.4 disables one role per row: an option ends when a goal
on the plan tau*(sg, g) appears. That reads which goals lie on the plan, not how strong the
relation is, and never picks among the candidates.

Candidates (the sub-goal space) are the goals visible in the 7x7 window plus a back-up
"random" sub-goal (GRG node 16), under which the low level acts at random. The low level is
the pre-trained goal-reaching DQN of `vgpl_edu.agents.dqn`, frozen here, given the sub-goal's
position as its "designated goal" channel. A sub-goal is reached when the agent stands on it.
The option loop is `agents.options` (shared with the houses, `agents.grg_search`): an option
ends when the sub-goal is reached, after `max_low_steps` (N_max^l = 10) steps, or, with
termination, as soon as a goal on the plan tau*(sg, g) (`GoalsRelationalGraph.plan`) after sg
appears (section 5.3.4; "appears": it was not in view when the option began). The relations
C(tau*) are read once per episode (the authors' code), the plan tau*(sg, g) when sg is first
chosen in the episode; every ended option updates the GRG's counts while learning.

`run_episodes` is the two-level loop of section 5.3.1 (`options.run_options`), batched over the N
envs of a vector env, for training (learning=True) and for testing; with records=True it also
returns what each episode did, option by option (notebook 04 draws Figure 5.4 from it). An ended
option is one SMDP transition for the high level: its discounted reward and the discount gamma^N_t.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch

from ..envs.goal_grid import NUM_ACTIONS
from ..envs.vector.grid import GoalGridVectorEnv
from ..graphs.grg import GoalsRelationalGraph
from ..utils import TorchThreads, seed_everything
from ..world.gridworld import NUM_GOALS, WINDOW
from .common import Rollout, VectorEpisodes, linear_epsilon
from .nets import QNetwork
from .options import HighInputs, MethodFlags, OptionAgent, OptionEpisodes, OptionState, run_options

RANDOM = NUM_GOALS  # the back-up "random" sub-goal, GRG node 16
NUM_NODES = NUM_GOALS + 1
_CENTRE = WINDOW // 2  # the agent's cell in its window


@dataclass
class HRLConfig(MethodFlags):
    """A hierarchical method of Tables 5.3 / 5.4: the task it trains on and its hyperparameters."""

    method: str = "hrl-grg"
    """one of `agents.options.METHODS`"""
    episodes: int = 3000
    """training episodes"""
    num_envs: int = 16
    """episodes stepped together (one vector env); the updates per option do not depend on it"""
    maps: str | tuple[int, ...] = "train"
    """training maps (GoalGridEnv's `maps`: "train", "test" or map ids)"""
    max_steps: int = 100
    """N_max, the episode cap"""
    curriculum_episodes: int = 1000
    """episodes of the start-near-the-goal curriculum (section 5.4.1: 10,000)"""
    max_low_steps: int = 10
    """N_max^l, the low level's steps per option"""
    gamma: float = 0.99
    """discount factor (also the GRG's gamma in x_k = gamma^(k-1))"""
    lr: float = 5e-4
    """learning rate of the high level"""
    optimizer: str = "adam"
    """'rmsprop' (Table 5.2) or 'adam'"""
    batch_size: int = 64
    """batch size"""
    replay_size: int = 10_000
    """replay capacity (options)"""
    update_every: int = 1
    """options, counted over all envs, between high-level updates"""
    target_update: int = 300
    """updates between target-network copies"""
    learning_starts: int = 200
    """options collected before the first update"""
    eps_start: float = 1.0
    """initial exploration rate of the high level"""
    eps_end: float = 0.1
    """final exploration rate"""
    eps_episodes: int = 1000
    """episodes over which epsilon anneals"""
    low_epsilon: float = 0.1
    """random actions of the frozen low level (the authors' code: 0.1)"""
    softmax_temperature: float = 0.1
    """exploration samples a candidate from softmax(C / T) (the authors' code)"""
    seed: int = 0
    """training seed (networks, choices, actions; env i is reset with seed + i)"""


# ---------------------------------------------------------------- what the high level sees
def high_view(window: np.ndarray) -> np.ndarray:
    """(B, 17, 7, 7): obstacles and every goal's channel (the window without the designated one)."""
    return window[:, [0, *range(2, 2 + NUM_GOALS)]]


def visible_goals(window: np.ndarray) -> np.ndarray:
    """(B, 16) bool: the goals in view."""
    return window[:, 2:].any(axis=(2, 3))


def candidate_mask(window: np.ndarray) -> np.ndarray:
    """(B, 17) bool: the sub-goal space, the goals in view plus the random sub-goal."""
    return np.concatenate([visible_goals(window), np.ones((len(window), 1), bool)], axis=1)


def high_inputs(window: np.ndarray, goal: np.ndarray) -> HighInputs:
    """What the high level sees in B envs: their windows (B, 18, 7, 7) and goals' one-hots (B, 16)."""
    view = high_view(window)
    return HighInputs(inputs=(torch.from_numpy(view), torch.from_numpy(goal)), mask=candidate_mask(window),
                      in_view=visible_goals(window), start={"view": view > 0, "goal": goal})


class HierarchicalAgent(OptionAgent):
    """High level (sub-goal choice) + frozen low level (actions) + the GRG, on the goal grid."""

    def __init__(self, cfg: HRLConfig, low_net: QNetwork, grg: GoalsRelationalGraph | None = None) -> None:
        self.low = low_net.eval()
        for p in self.low.parameters():
            p.requires_grad_(False)
        kind = cfg.high_network
        if kind == "candidate":  # Q_h(s, sg (.) C(tau*_{sg,g})): one value per candidate
            high = QNetwork(2, 1)
        elif kind == "onehot":  # H-DQN: Q over every goal + random, final goal one-hot
            high = QNetwork(1 + NUM_GOALS, NUM_NODES, extra_dim=NUM_GOALS)
        else:
            high = None
        view = ((NUM_NODES, WINDOW, WINDOW), bool)  # the windows are 0/1
        super().__init__(cfg, NUM_GOALS, high, grg, state={"view": view, "goal": ((NUM_GOALS,), np.float32)},
                         next_state={"view2": view, "target_q": ((NUM_NODES,), np.float32),
                                     "target_copy": ((), np.int64)},
                         optimizer=cfg.optimizer, update_every=cfg.update_every)

    # ---------------------------------------------------------------- the high level
    def q_values(self, net: QNetwork, view: torch.Tensor, goal: torch.Tensor, weight: torch.Tensor,
                 mask: torch.Tensor) -> torch.Tensor:
        """Q_h(s, g, sg) for the candidates in `mask`, -inf elsewhere: (B, 17).

        view (B, 17, 7, 7), goal (B, 16) one-hot, weight (B, 17) C(tau*(sg, g)), mask (B, 17) bool.
        """
        if self.cfg.high_network == "onehot":
            return net(view, goal).masked_fill(~mask, float("-inf"))
        b, c = mask.nonzero(as_tuple=True)
        loc = torch.cat([view[:, 1:], torch.ones_like(view[:, :1])], dim=1)  # (B, 17, 7, 7): sg's map; all 1 for random
        x = torch.stack([view[b, 0], loc[b, c] * weight[b, c, None, None]], dim=1)  # (n, 2, 7, 7): sg (.) C(tau*)
        out = torch.full(mask.shape, float("-inf"))
        return out.index_put((b, c), net(x).squeeze(1))

    def replayed(self, b: dict[str, torch.Tensor]) -> tuple[tuple, tuple]:
        return (b["view"].float(), b["goal"]), (b["view2"].float(), b["goal"])

    def target_values(self, idx: np.ndarray, b: dict[str, torch.Tensor], next_inputs: tuple) -> torch.Tensor:
        """Q_target(s', g, .) of the replay entries `idx`, (B, 17). The target network changes
        only when it is copied (every `target_update` updates), so each entry keeps its values
        until then: the same numbers as a forward pass per update, and most passes saved."""
        data, copies = self.replay.data, self.learner.updates // self.learner.target_update
        stale = np.flatnonzero(data["target_copy"][idx] != copies)
        if stale.size:
            rows = torch.from_numpy(stale)
            with torch.no_grad():
                q = self.q_values(self.learner.q_target, b["view2"][rows].float(), b["goal"][rows], b["weight"][rows],
                                  b["mask2"][rows])
            data["target_q"][idx[stale]], data["target_copy"][idx[stale]] = q.numpy(), copies
        return torch.from_numpy(data["target_q"][idx])

    # ---------------------------------------------------------------- the low level
    def low_actions(self, window: np.ndarray, subgoal: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """One action per env, (N,): the frozen low level heads for the sub-goal, given as its
        "designated goal" channel; random under the random sub-goal or with low_epsilon."""
        n = len(window)
        actions = rng.integers(NUM_ACTIONS, size=n)
        greedy = np.flatnonzero((subgoal >= 0) & (subgoal != RANDOM) & (rng.random(n) >= self.cfg.low_epsilon))
        if greedy.size:
            x = np.stack([window[greedy, 0], window[greedy, 2 + subgoal[greedy]]], axis=1)  # (n, 2, 7, 7)
            with torch.inference_mode():
                actions[greedy] = self.low(torch.from_numpy(x)).argmax(1).numpy()
        return actions


# ---------------------------------------------------------------- the two-level loop
class GridEpisodes(OptionEpisodes):
    """The option loop's view of the goal grid: `episodes` episodes on a vector env (autoreset
    "disabled", `VectorEpisodes`), their `Rollout` and, with records, their traces (`_Traces`)."""

    def __init__(self, agent: HierarchicalAgent, env: GoalGridVectorEnv, episodes: int,
                 options: Callable[[int], dict] | None, seed: int | None, records: bool) -> None:
        self.agent, self.env, self.seed = agent, env, seed
        self.run = VectorEpisodes(env, episodes, options)
        self.total, self.out = self.run.total, Rollout.empty(episodes, records)
        self.trace = _Traces(agent, env.num_envs) if records else None
        self.obs, self.info = {}, {}

    @property
    def episode(self) -> np.ndarray:
        return self.run.episode

    def reset(self) -> np.ndarray:
        self.obs, self.info = self.run.reset(self.seed)
        self._started(self.run.active)
        return self.info["goal"]

    def _started(self, new: np.ndarray) -> None:
        self.out.min_steps[self.run.episode[new]] = self.info["min_steps"][new]
        if self.trace:
            self.trace.start(np.flatnonzero(new), self.info)

    def high_inputs(self, idx: np.ndarray) -> HighInputs:
        return high_inputs(self.obs["window"][idx], self.obs["goal"][idx])

    def began(self, opt: OptionState, idx: np.ndarray) -> None:
        if self.trace:
            self.trace.begin(opt, idx, self.obs)

    def step(self, subgoal: np.ndarray, live: np.ndarray, rng: np.random.Generator):
        actions = self.agent.low_actions(self.obs["window"], subgoal, rng)
        self.obs, reward, terminated, truncated, self.info = self.env.step(actions)
        return reward, terminated, terminated | truncated

    def in_view(self) -> np.ndarray:
        return visible_goals(self.obs["window"])

    def at(self, nodes: np.ndarray) -> np.ndarray:
        """The agent stands on the goal: the goal's channel is set at the window's centre."""
        return self.obs["window"][np.arange(len(nodes)), 2 + nodes, _CENTRE, _CENTRE] > 0

    def next_state(self, idx: np.ndarray) -> dict[str, np.ndarray]:
        window = self.obs["window"][idx]
        return {"view2": high_view(window) > 0, "mask2": candidate_mask(window),
                "target_q": np.zeros((len(idx), NUM_NODES)), "target_copy": np.full(len(idx), -1)}

    def checked(self, opt, live, over, reached, terminated, appeared) -> None:
        if self.trace:
            self.trace.step(opt, live, self.info, over, reached, terminated, appeared)

    def next_episodes(self, ended, live, reward, terminated):
        done = ended & live
        k = self.run.episode[done]
        # the only reward of an episode is the 1 at its goal: its return is its last reward
        self.out.returns[k], self.out.success[k], self.out.steps[k] = reward[done], terminated[done], \
            self.info["steps"][done]
        if self.trace:
            self.trace.finish(self.out.traces, np.flatnonzero(done), k, terminated)
        self.obs, self.info = self.run.next(ended)
        self._started(ended & self.run.active)
        fresh = np.flatnonzero(ended)
        return fresh, self.info["goal"][fresh]


def run_episodes(agent: HierarchicalAgent, env: GoalGridVectorEnv, episodes: int, rng: np.random.Generator, *,
                 learning: bool, epsilon: float | Callable[[np.ndarray], np.ndarray],
                 options: Callable[[int], dict] | None = None, seed: int | None = None,
                 records: bool = False, desc: str | None = None, quiet: bool | None = None,
                 on_episodes: Callable[[int], None] | None = None) -> Rollout:
    """Run `episodes` episodes of the two-level loop (section 5.3.1, `options.run_options`) on the N
    envs of `env` (autoreset "disabled"): learning=True trains (GRG counts, high-level replay and
    updates), learning=False tests. `epsilon`: the high level's exploration, a float or a function of
    the envs' episode indices; `options(k)`: episode k's reset options (a curriculum index, a task);
    `quiet` and `on_episodes`: `run_options`'.
    """
    run = GridEpisodes(agent, env, episodes, options, seed, records)
    run_options(agent, run, rng, learning=learning, epsilon=epsilon, desc=desc, quiet=quiet, on_episodes=on_episodes)
    return run.out


class _Traces:
    """records=True: what each env's episode does, step by step and option by option."""

    def __init__(self, agent: HierarchicalAgent, n: int) -> None:
        self.agent, self.current = agent, [None] * n

    def start(self, idx: np.ndarray, info: dict) -> None:
        for i in idx.tolist():
            cell = tuple(info["pose"][i])
            self.current[i] = {"map": int(info["map"][i]), "goal": int(info["goal"][i]), "start": cell,
                               "min_steps": int(info["min_steps"][i]), "cells": [cell], "subgoals": [], "options": []}

    def begin(self, opt: OptionState, idx: np.ndarray, obs: dict) -> None:
        for i in idx.tolist():
            t, sg, goal = self.current[i], int(opt.subgoal[i]), int(opt.goal[i])
            plan, value = self.agent.grg.plan(sg, goal) if self.agent.cfg.uses_grg else ([sg, goal], float("nan"))
            t["options"].append({"subgoal": sg, "first": len(t["cells"]) - 1,
                                 "in_view": tuple(np.flatnonzero(visible_goals(obs["window"][i:i + 1])[0]).tolist()),
                                 "relation": float(opt.weight[i, sg]), "plan": plan, "plan_value": value,
                                 "ends_on": tuple(np.flatnonzero(opt.better[i]).tolist())})

    def step(self, opt: OptionState, live: np.ndarray, info: dict, over: np.ndarray, reached: np.ndarray,
             terminated: np.ndarray, better: np.ndarray) -> None:
        cap = self.agent.cfg.max_low_steps
        for i in np.flatnonzero(live).tolist():
            t = self.current[i]
            t["cells"].append(tuple(info["pose"][i]))
            t["subgoals"].append(int(opt.subgoal[i]))  # the sub-goal that chose this step's action
            if over[i]:
                o = t["options"][-1]
                o["last"] = len(t["cells"]) - 1
                o["ended"] = ("sub-goal reached" if reached[i] else "goal reached" if terminated[i]
                              else "a goal on its plan appeared" if better[i]
                              else f"{cap} low-level steps" if opt.steps[i] >= cap else "episode truncated")

    def finish(self, traces: list, idx: np.ndarray, episodes: np.ndarray, terminated: np.ndarray) -> None:
        for i, k in zip(idx.tolist(), episodes.tolist()):
            t, self.current[i] = self.current[i], None
            t["success"], t["steps"] = bool(terminated[i]), len(t["cells"]) - 1
            traces[k] = t


# ---------------------------------------------------------------- training and testing
def make_env(cfg: HRLConfig) -> GoalGridVectorEnv:
    """The run's vector env; the loop resets ended episodes itself, with their options."""
    return GoalGridVectorEnv(cfg.num_envs, maps=cfg.maps, max_steps=cfg.max_steps,
                             curriculum_episodes=cfg.curriculum_episodes, autoreset_mode="disabled")


@TorchThreads(1)  # small networks: one thread is the fastest on a few cores
def train_hierarchical(cfg: HRLConfig, low_net: QNetwork, desc: str | None = None, quiet: bool | None = None,
                       on_episodes: Callable[[HierarchicalAgent, int], None] | None = None
                       ) -> tuple[HierarchicalAgent, Rollout]:
    """Train a hierarchical method with the curriculum of section 5.4.1 on the env its config
    describes; returns the agent and what its training episodes did (returns, steps, ...). `quiet`:
    the progress bar (None: `budget.is_quiet()`); `on_episodes(agent, n)`, where given, is called
    whenever episodes end, n of them so far (a watch tests the agent there; `options.run_options`)."""
    rng = seed_everything(cfg.seed)
    agent = HierarchicalAgent(cfg, low_net)
    hook = None if on_episodes is None else (lambda n: on_episodes(agent, n))
    out = run_episodes(agent, make_env(cfg), cfg.episodes, rng, learning=True,
                       epsilon=lambda k: linear_epsilon(k, cfg.eps_start, cfg.eps_end, cfg.eps_episodes),
                       options=lambda k: {"curriculum": k}, seed=cfg.seed, desc=desc, quiet=quiet, on_episodes=hook)
    return agent, out


@TorchThreads(1)
def evaluate_hierarchical(agent: HierarchicalAgent, tasks: list[dict], seed: int, epsilon: float = 0.1,
                          maps: str | tuple[int, ...] = "test", records: bool = False) -> Rollout:
    """Test an agent on fixed tasks (reset options: map, goal, start), all at once: one env per
    task, no learning, the agent's draws from `default_rng(seed)` (test epsilon 0.1, the
    authors' code)."""
    env = GoalGridVectorEnv(len(tasks), maps=maps, max_steps=agent.cfg.max_steps, autoreset_mode="disabled")
    return run_episodes(agent, env, len(tasks), np.random.default_rng(seed), learning=False, epsilon=epsilon,
                        options=lambda k: tasks[k], seed=seed, records=records)
