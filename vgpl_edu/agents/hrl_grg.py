"""HRL-GRG (section 5.3) and H-DQN in the goal grid world, with the ablations of Table 5.4.

One agent class; the methods are flags of `HRLConfig`:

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
position as its "designated goal" channel. An option ends when the sub-goal is reached, after
`max_low_steps` (N_max^l = 10) steps, or, with termination, as soon as a goal on the plan
tau*(sg, g) (`GoalsRelationalGraph.plan`) after sg appears (section 5.3.4; "appears": it was not in view when the option
began, else the high level could have chosen it). The relations C(tau*) are read once per
episode (the authors' code), the plan tau*(sg, g) when sg is first chosen in the episode; every
ended option updates the GRG's counts while learning.

`run_episodes` is the two-level loop of section 5.3.1, batched over the N envs of a vector
env, for training (learning=True) and for testing; with records=True it also returns what
each episode did, option by option (notebook 04 draws Figure 5.4 from it). An ended option is
one SMDP transition for the high level: its discounted reward and the discount gamma^N_t.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch

from ..budget import progress
from ..envs.goal_grid import NUM_ACTIONS
from ..envs.vector.grid import GoalGridVectorEnv
from ..graphs.grg import GoalsRelationalGraph
from ..utils import TorchThreads, seed_everything
from ..world.gridworld import NUM_GOALS, WINDOW
from .common import Learner, ReplayBuffer, Rollout, VectorEpisodes, double_dqn_targets, linear_epsilon
from .dqn import QNetwork

RANDOM = NUM_GOALS  # the back-up "random" sub-goal, GRG node 16
NUM_NODES = NUM_GOALS + 1
NONE = -1  # no option running: the high level chooses at the next step
METHODS = ("h-dqn", "hrl-grg", "-relation", "-termination", "-high-level")
_CENTRE = WINDOW // 2  # the agent's cell in its window


@dataclass
class HRLConfig:
    """A hierarchical method of Tables 5.3 / 5.4: the task it trains on and its hyperparameters."""

    method: str = "hrl-grg"
    """one of METHODS"""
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

    @property
    def use_relation(self) -> bool:
        return self.method in ("hrl-grg", "-termination", "-high-level")

    @property
    def use_termination(self) -> bool:
        return self.method in ("hrl-grg", "-relation", "-high-level")

    @property
    def uses_grg(self) -> bool:
        return self.method != "h-dqn"

    @property
    def high_network(self) -> str | None:
        return {"h-dqn": "onehot", "-high-level": None}.get(self.method, "candidate")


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


def _argmax_random(scores: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Row-wise argmax, ties broken uniformly at random (-inf marks what cannot be chosen)."""
    best = scores == scores.max(axis=1, keepdims=True)
    return np.argmax(rng.random(scores.shape) * best, axis=1)


@dataclass
class OptionState:
    """The running option of each of N envs and its episode's GRG plan, one row per env."""

    goal: np.ndarray
    """(N,) the episode's designated goal g"""
    weight: np.ndarray
    """(N, 17) C(tau*(sg, g)) of every node sg, planned at the episode's start (1 without relation)"""
    on_plan: np.ndarray
    """(N, 17, 16) bool: the goals on the plan tau*(sg, g) after sg, per sg (termination)"""
    planned: np.ndarray
    """(N, 17) bool: on_plan[:, sg] is planned (once per episode, when sg is first chosen)"""
    subgoal: np.ndarray
    """(N,) the running option's sub-goal sg; NONE: the high level chooses at the next step"""
    steps: np.ndarray
    """(N,) low-level steps the option has taken, N_t"""
    reward: np.ndarray
    """(N,) the option's discounted extrinsic reward so far, sum_t gamma^t r_t+1"""
    first_seen: np.ndarray
    """(N, 16) the option's step at which each goal first appeared, 0: not yet (the GRG's events)"""
    better: np.ndarray
    """(N, 16) bool: goals whose appearance ends the option (on the plan, not in view at its start)"""
    view: np.ndarray
    """(N, 17, 7, 7) bool: what the high level saw when it chose (for replay)"""

    @classmethod
    def empty(cls, n: int) -> OptionState:
        return cls(goal=np.zeros(n, np.int64), weight=np.ones((n, NUM_NODES), np.float32),
                   on_plan=np.zeros((n, NUM_NODES, NUM_GOALS), bool), planned=np.zeros((n, NUM_NODES), bool),
                   subgoal=np.full(n, NONE, np.int64),
                   steps=np.zeros(n, np.int64), reward=np.zeros(n), first_seen=np.zeros((n, NUM_GOALS), np.int64),
                   better=np.zeros((n, NUM_GOALS), bool), view=np.zeros((n, NUM_NODES, WINDOW, WINDOW), bool))


class HierarchicalAgent:
    """High level (sub-goal choice) + frozen low level (actions) + the GRG."""

    def __init__(self, cfg: HRLConfig, low_net: QNetwork, grg: GoalsRelationalGraph | None = None) -> None:
        if cfg.method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(map(repr, METHODS))}; got {cfg.method!r}")
        self.cfg = cfg
        self.low = low_net.eval()
        for p in self.low.parameters():
            p.requires_grad_(False)
        self.grg = grg if grg is not None else GoalsRelationalGraph(NUM_NODES, cfg.max_low_steps, cfg.gamma)
        kind = cfg.high_network
        if kind == "candidate":  # Q_h(s, sg (.) C(tau*_{sg,g})): one value per candidate
            self.high = QNetwork(2, 1)
        elif kind == "onehot":  # H-DQN: Q over every goal + random, final goal one-hot
            self.high = QNetwork(1 + NUM_GOALS, NUM_NODES, extra_dim=NUM_GOALS)
        else:
            self.high = None
        self.learner = Learner(self.high, cfg.lr, cfg.optimizer, target_update=cfg.target_update) if self.high else None
        view = ((NUM_NODES, WINDOW, WINDOW), bool)  # the windows are 0/1
        self.replay = ReplayBuffer(cfg.replay_size, {
            "view": view, "goal": ((NUM_GOALS,), np.float32), "subgoal": ((), np.int64),
            "weight": ((NUM_NODES,), np.float32), "reward": ((), np.float32), "discount": ((), np.float32),
            "done": ((), np.float32), "view2": view, "mask2": ((NUM_NODES,), bool),
            "target_q": ((NUM_NODES,), np.float32), "target_copy": ((), np.int64)}) if self.high else None
        self._plans: dict[tuple[int, int], np.ndarray] = {}  # (sg, g) -> plan_mask, for the GRG's current counts
        self._plans_counts = -1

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

    def choose(self, window: np.ndarray, goal: np.ndarray, weight: np.ndarray, epsilon: np.ndarray,
               rng: np.random.Generator) -> np.ndarray:
        """A sub-goal for each of k envs, (k,): greedy in Q_h (or, -high-level, in C), else explore."""
        mask = candidate_mask(window)
        if self.high is None:  # -high-level: graph planning alone
            scores = np.where(mask, weight, -np.inf)
        else:
            with torch.inference_mode():
                scores = self.q_values(self.high, torch.from_numpy(high_view(window)), torch.from_numpy(goal),
                                       torch.from_numpy(weight), torch.from_numpy(mask)).numpy()
        choice = _argmax_random(scores, rng)
        explore = rng.random(len(window)) < epsilon
        if explore.any():
            if self.cfg.use_relation:  # sample from softmax(C / T) (Gumbel-max)
                logits = np.where(mask, weight / self.cfg.softmax_temperature, -np.inf)
            else:  # uniformly among the candidates
                logits = np.where(mask, 0.0, -np.inf)
            sampled = np.argmax(logits + rng.gumbel(size=logits.shape), axis=1)
            choice = np.where(explore, sampled, choice)
        return choice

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

    # ---------------------------------------------------------------- options
    def plan_mask(self, subgoal: int, goal: int) -> np.ndarray:
        """(16,) bool: the goals on tau*(sg, g) after sg (none where C(tau*) = 0), from
        `GoalsRelationalGraph.plan`; kept while the GRG counts stay the same."""
        counts = int(self.grg.counts.sum())
        if counts != self._plans_counts:
            self._plans, self._plans_counts = {}, counts
        mask = self._plans.get((subgoal, goal))
        if mask is None:
            mask = self._plans[subgoal, goal] = np.zeros(NUM_GOALS, bool)
            path, value = self.grg.plan(subgoal, goal)
            if value > 0:
                mask[[v for v in path[1:] if v < NUM_GOALS]] = True
        return mask

    def plan_episodes(self, opt: OptionState, idx: np.ndarray, goal: np.ndarray) -> None:
        """New episodes in envs `idx`: their relations C(tau*(sg, g)), read once per episode."""
        opt.goal[idx], opt.subgoal[idx], opt.planned[idx] = goal, NONE, False
        if self.cfg.uses_grg and self.cfg.use_relation:
            opt.weight[idx] = self.grg.relations()[:, goal].T  # C(tau*(sg, g)) for every sg

    def begin_options(self, opt: OptionState, idx: np.ndarray, obs: dict, epsilon: np.ndarray,
                      rng: np.random.Generator) -> None:
        """The high level proposes a sub-goal in envs `idx` (one batched forward)."""
        window = obs["window"][idx]
        sg = self.choose(window, obs["goal"][idx], opt.weight[idx], epsilon, rng)
        opt.subgoal[idx], opt.steps[idx], opt.reward[idx], opt.first_seen[idx] = sg, 0, 0.0, 0
        opt.view[idx] = high_view(window) > 0
        if self.cfg.uses_grg and self.cfg.use_termination:
            first = ~opt.planned[idx, sg]  # sub-goals first chosen in their episode: plan tau*(sg, g) now
            for i, s in zip(idx[first].tolist(), sg[first].tolist()):
                opt.on_plan[i, s], opt.planned[i, s] = self.plan_mask(s, int(opt.goal[i])), True
            opt.better[idx] = opt.on_plan[idx, sg] & ~visible_goals(window)

    def end_options(self, opt: OptionState, idx: np.ndarray, obs: dict, terminated: np.ndarray,
                    learning: bool) -> None:
        """The options of envs `idx` are over: count them in the GRG and store them for the high
        level as one SMDP transition each (discount gamma^N_t)."""
        if learning and self.cfg.uses_grg:
            seen = np.pad(opt.first_seen[idx], ((0, 0), (0, NUM_NODES - NUM_GOALS)))  # node 16 is never seen
            self.grg.record_many(opt.subgoal[idx], seen)
        if learning and self.high is not None:
            window = obs["window"][idx]
            self.replay.add_batch(view=opt.view[idx], goal=obs["goal"][idx], subgoal=opt.subgoal[idx],
                                  weight=opt.weight[idx], reward=opt.reward[idx],
                                  discount=self.cfg.gamma ** opt.steps[idx], done=terminated[idx],
                                  view2=high_view(window) > 0, mask2=candidate_mask(window),
                                  target_q=np.zeros((len(idx), NUM_NODES)), target_copy=np.full(len(idx), -1))
        opt.subgoal[idx] = NONE

    def update(self, rng: np.random.Generator) -> float:
        """One Double-DQN step on the high level: Eq. 5.2 with the option's return and discount,
        y = R + gamma^N_t (1 - done) Q'(s', argmax_sg' Q(s', g, sg'))."""
        idx = self.replay.sample_indices(self.cfg.batch_size, rng)
        b = self.replay.take(idx)
        view, view2, sg = b["view"].float(), b["view2"].float(), b["subgoal"]
        chosen = torch.nn.functional.one_hot(sg, NUM_NODES).bool()
        q_taken = self.q_values(self.high, view, b["goal"], b["weight"], chosen).gather(1, sg[:, None]).squeeze(1)
        with torch.no_grad():
            online = self.q_values(self.high, view2, b["goal"], b["weight"], b["mask2"])
        y = double_dqn_targets(b["reward"], b["discount"], b["done"], online, self._target_values(idx, b))
        return self.learner.step(q_taken, y)

    def _target_values(self, idx: np.ndarray, b: dict[str, torch.Tensor]) -> torch.Tensor:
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


# ---------------------------------------------------------------- the two-level loop
def run_episodes(agent: HierarchicalAgent, env: GoalGridVectorEnv, episodes: int, rng: np.random.Generator, *,
                 learning: bool, epsilon: float | Callable[[np.ndarray], np.ndarray],
                 options: Callable[[int], dict] | None = None, seed: int | None = None,
                 records: bool = False, desc: str | None = None) -> Rollout:
    """Run `episodes` episodes of the two-level loop (section 5.3.1) on the N envs of `env`
    (autoreset "disabled"): learning=True trains (GRG counts, high-level replay and updates),
    learning=False tests. `epsilon`: the high level's exploration, a float or a function of the
    envs' episode indices; `options(k)`: episode k's reset options (a curriculum index, a task).
    """
    cfg, n = agent.cfg, env.num_envs
    run = VectorEpisodes(env, episodes, options)
    out = Rollout.empty(episodes, records)
    trace = _Traces(agent, n) if records else None
    obs, info = run.reset(seed)
    opt = OptionState.empty(n)
    agent.plan_episodes(opt, np.arange(n), info["goal"])
    out.min_steps[run.episode[run.active]] = info["min_steps"][run.active]
    if trace:
        trace.start(np.flatnonzero(run.active), info)
    credit = 0  # options stored since the last high-level update
    quiet = {} if learning else {"disable": True}  # a progress bar while training (not at the smoke budget)
    bar = progress(None, total=episodes, desc=desc or cfg.method, unit="ep", **quiet)
    while run.active.any():
        live = run.active
        # 1. the high level proposes a sub-goal wherever no option runs (one batched forward)
        choose = np.flatnonzero(live & (opt.subgoal == NONE))
        if choose.size:
            eps = epsilon(run.episode[choose]) if callable(epsilon) else np.full(choose.size, epsilon)
            agent.begin_options(opt, choose, obs, eps, rng)
            if trace:
                trace.begin(opt, choose, obs)
        # 2. the low level acts in every env (one batched forward); the envs step
        actions = agent.low_actions(obs["window"], opt.subgoal, rng)
        obs, reward, terminated, truncated, info = env.step(actions)
        ended = terminated | truncated
        # 3. the options' N_t, discounted reward and the goals that first appeared (the GRG's events)
        opt.steps += 1
        opt.reward += cfg.gamma ** (opt.steps - 1) * reward
        seen = visible_goals(obs["window"])
        opt.first_seen = np.where((opt.first_seen == 0) & seen, opt.steps[:, None], opt.first_seen)
        # 4. which options end: sub-goal reached, N_max^l steps, a better goal appeared, episode over
        sg = opt.subgoal
        reached = (sg >= 0) & (sg != RANDOM) & (obs["window"][np.arange(n), 2 + np.clip(sg, 0, NUM_GOALS - 1),
                                                               _CENTRE, _CENTRE] > 0)
        better = (seen & opt.better).any(axis=1) if cfg.use_termination and cfg.uses_grg else np.zeros(n, bool)
        over = live & (reached | better | (opt.steps >= cfg.max_low_steps) | ended)
        if trace:
            trace.step(opt, live, info, over, reached, terminated, better)
        if over.any():
            agent.end_options(opt, np.flatnonzero(over), obs, terminated, learning)
            if learning and agent.high is not None and len(agent.replay) >= cfg.learning_starts:
                credit += int(over.sum())
                while credit >= cfg.update_every:
                    agent.update(rng)
                    credit -= cfg.update_every
        # 5. episodes that ended: their results, then the next episodes begin (planned anew)
        if ended.any():
            done = ended & live
            k = run.episode[done]
            # the only reward of an episode is the 1 at its goal: its return is its last reward
            out.returns[k], out.success[k], out.steps[k] = reward[done], terminated[done], info["steps"][done]
            if trace:
                trace.finish(out.traces, np.flatnonzero(done), k, terminated)
            bar.update(int(done.sum()))
            obs, info = run.next(ended)
            fresh = np.flatnonzero(ended)
            agent.plan_episodes(opt, fresh, info["goal"][fresh])
            new = ended & run.active
            out.min_steps[run.episode[new]] = info["min_steps"][new]
            if trace:
                trace.start(np.flatnonzero(new), info)
    bar.close()
    return out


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
def train_hierarchical(cfg: HRLConfig, low_net: QNetwork, desc: str | None = None) -> tuple[HierarchicalAgent, Rollout]:
    """Train a hierarchical method with the curriculum of section 5.4.1 on the env its config
    describes; returns the agent and what its training episodes did (returns, steps, ...)."""
    rng = seed_everything(cfg.seed)
    agent = HierarchicalAgent(cfg, low_net)
    out = run_episodes(agent, make_env(cfg), cfg.episodes, rng, learning=True,
                       epsilon=lambda k: linear_epsilon(k, cfg.eps_start, cfg.eps_end, cfg.eps_episodes),
                       options=lambda k: {"curriculum": k}, seed=cfg.seed, desc=desc)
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

