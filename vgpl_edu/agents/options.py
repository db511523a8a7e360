"""HRL-GRG's option loop (section 5.3), written once for the goal grid world (`agents.hrl_grg`,
section 5.4.1) and for object search in the houses (`agents.grg_search`, section 5.4.2).

In reading order:

- `METHODS` and `MethodFlags`: the methods of Table 5.4 as flags of their name (what uses the
  relation C(tau*), the plan's termination, a GRG, which high-level network);
- `OptionState`: the running option of each of N envs, one row per env (its sub-goal, steps,
  discounted reward, the goals that appeared, its plan, what the high level saw when it chose);
- `OptionAgent`: the high level over options and the GRG, the same in both worlds: choosing a
  sub-goal (greedy in Q_h, or C alone for -high-level; exploring from softmax(C / T)), the plan
  tau*(sg, g) that ends an option early, beginning and ending options (the GRG's counts, one SMDP
  transition per option), and the Double-DQN update of Eq. 5.2. A world's agent subclasses it with
  what differs: what its high level sees (`q_values`, `replayed`) and its low level;
- `OptionEpisodes`: what a world's run gives the loop (its observations, the low level's step,
  how a sub-goal is reached, the episodes and their records), one subclass per world;
- `run_options`: the two-level loop of section 5.3.1 over N envs.

An option ends when its sub-goal is reached, after `max_low_steps` (N_max^l) steps, with the
plan's termination (section 5.3.4) as soon as a goal on the plan tau*(sg, g) after sg appears
(it was not in view when the option began, else the high level could have chosen it; no plan
where C(tau*) = 0), or when the episode ends. Node K of the GRG is the "random" sub-goal (RANDOM),
under which the low level acts at random; it is never reached and never seen.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from ..budget import progress
from ..graphs.grg import GoalsRelationalGraph
from .common import Learner, ReplayBuffer, double_dqn_targets

METHODS = ("h-dqn", "hrl-grg", "-relation", "-termination", "-high-level")
NONE = -1  # no option running: the high level chooses at the next step


def check_method(method: str) -> None:
    """A ValueError unless `method` is one of METHODS."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(map(repr, METHODS))}; got {method!r}")


class MethodFlags:
    """What the method of Table 5.4 named `self.method` uses (both worlds' configs inherit these)."""

    method: str

    @property
    def use_relation(self) -> bool:
        """C(tau*(sg, g)) weighs the candidates, picks them (-high-level) and drives exploration."""
        return self.method in ("hrl-grg", "-termination", "-high-level")

    @property
    def use_termination(self) -> bool:
        """An option ends when a goal on its plan tau*(sg, g) appears."""
        return self.method in ("hrl-grg", "-relation", "-high-level")

    @property
    def uses_grg(self) -> bool:
        """The GRG counts the ended options (every method but H-DQN)."""
        return self.method != "h-dqn"

    @property
    def high_network(self) -> str | None:
        """"candidate": one Q_h per candidate from its map x C(tau*); "onehot": H-DQN's Q over every
        node with the goal's one-hot; None: no network (-high-level plans on the GRG alone)."""
        return {"h-dqn": "onehot", "-high-level": None}.get(self.method, "candidate")


# ---------------------------------------------------------------- each env's option
@dataclass
class OptionState:
    """The running option of each of N envs and its episode's GRG plans, one row per env; K goals
    (nodes 0..K-1) and RANDOM (node K)."""

    goal: np.ndarray
    """(N,) the episode's goal node g"""
    weight: np.ndarray
    """(N, K + 1) C(tau*(sg, g)) of every node sg, read at the episode's start (1 without relation)"""
    on_plan: np.ndarray
    """(N, K + 1, K) bool: the goals on the plan tau*(sg, g) after sg, per sg (termination)"""
    planned: np.ndarray
    """(N, K + 1) bool: on_plan[:, sg] is planned (once per episode, when sg is first chosen)"""
    subgoal: np.ndarray
    """(N,) the running option's sub-goal sg; NONE: the high level chooses at the next step"""
    steps: np.ndarray
    """(N,) low-level steps the option has taken, N_t"""
    reward: np.ndarray
    """(N,) the option's discounted extrinsic reward so far, sum_t gamma^t r_t+1"""
    first_seen: np.ndarray
    """(N, K + 1) the option's step at which each node first appeared, 0: not yet (the GRG's events;
    RANDOM never appears)"""
    better: np.ndarray
    """(N, K) bool: goals whose appearance ends the option (on the plan, not in view at its start)"""
    start: dict[str, np.ndarray]
    """what the high level saw when it chose, per field of the world's replay state s (N, ...)"""

    @classmethod
    def empty(cls, n: int, num_goals: int, start: dict[str, tuple[tuple[int, ...], Any]]) -> OptionState:
        """N envs, no option running; `start`: {field: (shape, dtype)} of the high level's state."""
        k = num_goals
        return cls(goal=np.zeros(n, np.int64), weight=np.ones((n, k + 1), np.float32),
                   on_plan=np.zeros((n, k + 1, k), bool), planned=np.zeros((n, k + 1), bool),
                   subgoal=np.full(n, NONE, np.int64), steps=np.zeros(n, np.int64), reward=np.zeros(n),
                   first_seen=np.zeros((n, k + 1), np.int64), better=np.zeros((n, k), bool),
                   start={name: np.zeros((n, *shape), dtype) for name, (shape, dtype) in start.items()})

    def advance(self, reward: np.ndarray, seen: np.ndarray, gamma: float) -> None:
        """One low-level step in every env: N_t, the discounted reward, the goals `seen` (N, K) that
        appeared for the first time in the option."""
        k = self.better.shape[1]
        self.steps += 1
        self.reward += gamma ** (self.steps - 1) * reward
        self.first_seen[:, :k] = np.where((self.first_seen[:, :k] == 0) & seen, self.steps[:, None],
                                          self.first_seen[:, :k])


@dataclass
class HighInputs:
    """What the high level sees in k envs when it chooses their sub-goals."""

    inputs: tuple
    """Q_h's inputs as the world's `q_values(net, *inputs, weight, mask)` takes them"""
    mask: np.ndarray
    """(k, K + 1) bool: the candidates, the sub-goal space (RANDOM always)"""
    in_view: np.ndarray
    """(k, K) bool: the goals in view now (they cannot end the option by appearing)"""
    start: dict[str, np.ndarray]
    """the replay's fields of the state s, k rows each"""


def _argmax_random(scores: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Row-wise argmax, ties broken uniformly at random (-inf marks what cannot be chosen)."""
    best = scores == scores.max(axis=1, keepdims=True)
    return np.argmax(rng.random(scores.shape) * best, axis=1)


# ---------------------------------------------------------------- the high level and the GRG
class OptionAgent:
    """The high level over options (Q_h, `None` for -high-level), its replay and learner, and the GRG of
    K + 1 nodes, for a config with the fields both worlds share (gamma, max_low_steps, lr, batch_size,
    replay_size, target_update, learning_starts, softmax_temperature) and `MethodFlags`.

    A world's subclass gives `q_values(net, *inputs, weight, mask)` (Q_h of the candidates, -inf
    elsewhere), `replayed(batch)` (a replay batch's inputs of s and s') and the replay's fields of s
    (`state`) and s' (`next_state`; "mask2", the candidates at s', is added here).
    """

    def __init__(self, cfg: Any, num_goals: int, high: torch.nn.Module | None, grg: GoalsRelationalGraph | None,
                 state: dict[str, tuple[tuple[int, ...], Any]], next_state: dict[str, tuple[tuple[int, ...], Any]],
                 *, optimizer: str = "adam", update_every: int = 1) -> None:
        check_method(cfg.method)
        self.cfg, self.K, self.update_every = cfg, int(num_goals), int(update_every)
        self.grg = grg if grg is not None else GoalsRelationalGraph(self.K + 1, cfg.max_low_steps, cfg.gamma)
        if self.grg.num_goals != self.K + 1:
            raise ValueError(f"the GRG has {self.grg.num_goals} nodes; these goals need {self.K + 1}")
        self.high = high
        self.learner = Learner(high, cfg.lr, optimizer, target_update=cfg.target_update) if high is not None else None
        self.state_spec = dict(state)
        nodes = ((self.K + 1,), np.float32)
        self.replay = ReplayBuffer(cfg.replay_size, {
            **self.state_spec, "subgoal": ((), np.int64), "weight": nodes, "reward": ((), np.float32),
            "discount": ((), np.float32), "done": ((), np.float32), **next_state,
            "mask2": ((self.K + 1,), bool)}) if high is not None else None
        self._plans: dict[tuple[int, int], np.ndarray] = {}  # (sg, g) -> plan_mask, for the GRG's current counts
        self._plans_counts = -1

    @property
    def terminates_on_plan(self) -> bool:
        """An option ends when a goal on its plan appears (the method's termination, on a GRG)."""
        return self.cfg.uses_grg and self.cfg.use_termination

    def option_state(self, n: int) -> OptionState:
        """N envs' option state, no option running."""
        return OptionState.empty(n, self.K, self.state_spec)

    # ---------------------------------------------------------------- Q_h: the world's
    def q_values(self, net: torch.nn.Module, *args) -> torch.Tensor:
        """Q_h(s, g, sg) of the candidates in the last argument `mask` (B, K + 1), -inf elsewhere."""
        raise NotImplementedError  # abstract: each world's adapter overrides it

    def replayed(self, batch: dict[str, torch.Tensor]) -> tuple[tuple, tuple]:
        """A replay batch's `q_values` inputs of s and of s'."""
        raise NotImplementedError  # abstract: each world's adapter overrides it

    def target_values(self, idx: np.ndarray, batch: dict[str, torch.Tensor], next_inputs: tuple) -> torch.Tensor:
        """Q_target(s', g, .) of the replay entries `idx`, (B, K + 1): the target network's forward pass."""
        with torch.no_grad():
            return self.q_values(self.learner.q_target, *next_inputs, batch["weight"], batch["mask2"])

    # ---------------------------------------------------------------- choosing a sub-goal
    def relations(self, goal: np.ndarray) -> np.ndarray:
        """(n, K + 1) C(tau*(sg, g)) of every node sg for each goal node g (1 without the relation)."""
        if self.cfg.uses_grg and self.cfg.use_relation:
            return self.grg.relations()[:, goal].T.astype(np.float32)
        return np.ones((len(goal), self.K + 1), np.float32)

    def exploration_logits(self, mask: np.ndarray, weight: np.ndarray) -> np.ndarray:
        """Exploration samples a candidate from softmax(C / T) where the method uses the relation (the
        authors' code), uniformly among the candidates otherwise: the logits, -inf off the candidates."""
        if self.cfg.use_relation:
            return np.where(mask, weight / self.cfg.softmax_temperature, -np.inf)
        return np.where(mask, 0.0, -np.inf)

    def choose(self, seen: HighInputs, weight: np.ndarray, epsilon: np.ndarray, rng: np.random.Generator
               ) -> np.ndarray:
        """A sub-goal for each of k envs, (k,): greedy in Q_h (-high-level: in C), ties at random;
        with probability epsilon (k,) sampled from `exploration_logits` (Gumbel-max)."""
        if self.high is None:  # -high-level: graph planning alone
            scores = np.where(seen.mask, weight, -np.inf)
        else:
            with torch.inference_mode():
                scores = self.q_values(self.high, *seen.inputs, torch.from_numpy(weight),
                                       torch.from_numpy(seen.mask)).numpy()
        choice = _argmax_random(scores, rng)
        explore = rng.random(len(seen.mask)) < epsilon
        if explore.any():
            logits = self.exploration_logits(seen.mask, weight)
            choice = np.where(explore, np.argmax(logits + rng.gumbel(size=logits.shape), axis=1), choice)
        return choice

    def plan_mask(self, subgoal: int, goal: int) -> np.ndarray:
        """(K,) bool: the goals on tau*(sg, g) after sg (none where C(tau*) = 0), from
        `GoalsRelationalGraph.plan`; kept while the GRG counts stay the same."""
        counts = int(self.grg.counts.sum())
        if counts != self._plans_counts:
            self._plans, self._plans_counts = {}, counts
        mask = self._plans.get((subgoal, goal))
        if mask is None:
            mask = self._plans[subgoal, goal] = np.zeros(self.K, bool)
            path, value = self.grg.plan(subgoal, goal)
            if value > 0:
                mask[[v for v in path[1:] if v < self.K]] = True
        return mask

    # ---------------------------------------------------------------- options
    def plan_episodes(self, opt: OptionState, idx: np.ndarray, goal: np.ndarray) -> None:
        """New episodes in envs `idx` with goal nodes `goal`: their relations C(tau*(sg, g)), read once
        per episode; no option runs and nothing is planned yet."""
        opt.goal[idx], opt.subgoal[idx], opt.planned[idx] = goal, NONE, False
        opt.weight[idx] = self.relations(np.asarray(goal))

    def begin_options(self, opt: OptionState, idx: np.ndarray, seen: HighInputs, epsilon: np.ndarray,
                      rng: np.random.Generator) -> None:
        """The high level proposes a sub-goal in envs `idx` (one batched forward); a sub-goal first chosen
        in its episode is planned, tau*(sg, g), and the goals on the plan not in view end the option."""
        sg = self.choose(seen, opt.weight[idx], epsilon, rng)
        opt.subgoal[idx], opt.steps[idx], opt.reward[idx], opt.first_seen[idx] = sg, 0, 0.0, 0
        for name, value in seen.start.items():
            opt.start[name][idx] = value
        if self.terminates_on_plan:
            first = ~opt.planned[idx, sg]
            for i, s in zip(idx[first].tolist(), sg[first].tolist()):
                opt.on_plan[i, s], opt.planned[i, s] = self.plan_mask(s, int(opt.goal[i])), True
            opt.better[idx] = opt.on_plan[idx, sg] & ~seen.in_view

    def end_options(self, opt: OptionState, idx: np.ndarray, next_state: dict[str, np.ndarray],
                    terminated: np.ndarray, learning: bool) -> None:
        """The options of envs `idx` are over: while learning, count them in the GRG and store each for the
        high level as one SMDP transition (its discounted reward, discount gamma^N_t; `next_state`: the
        replay's fields of s', "mask2" among them)."""
        if learning and self.cfg.uses_grg:
            self.grg.record_many(opt.subgoal[idx], opt.first_seen[idx])
        if learning and self.high is not None:
            self.replay.add_batch(**{name: value[idx] for name, value in opt.start.items()},
                                  subgoal=opt.subgoal[idx], weight=opt.weight[idx], reward=opt.reward[idx],
                                  discount=self.cfg.gamma ** opt.steps[idx], done=terminated[idx], **next_state)
        opt.subgoal[idx] = NONE

    def update(self, rng: np.random.Generator) -> float:
        """One Double-DQN step on the high level: Eq. 5.2 with the option's return and discount,
        y = R + gamma^N_t (1 - done) Q'(s', argmax_sg' Q(s', g, sg'))."""
        idx = self.replay.sample_indices(self.cfg.batch_size, rng)
        b = self.replay.take(idx)
        inputs, next_inputs = self.replayed(b)
        sg = b["subgoal"]
        chosen = torch.nn.functional.one_hot(sg, self.K + 1).bool()
        q_taken = self.q_values(self.high, *inputs, b["weight"], chosen).gather(1, sg[:, None]).squeeze(1)
        with torch.no_grad():
            online = self.q_values(self.high, *next_inputs, b["weight"], b["mask2"])
        target = self.target_values(idx, b, next_inputs)
        return self.learner.step(q_taken, double_dqn_targets(b["reward"], b["discount"], b["done"], online, target))


# ---------------------------------------------------------------- the loop
class OptionEpisodes:
    """A world's run of `total` episodes on N envs, as the option loop sees it; `episode` (N,) the episode
    each env runs (-1: idle, all started). Subclasses say what the high level sees, how the low level
    steps and how a sub-goal is reached, and keep the episodes' records."""

    total: int
    episode: np.ndarray

    @property
    def live(self) -> np.ndarray:
        """(N,) bool: the envs running one of the `total` episodes."""
        return self.episode >= 0

    def reset(self) -> np.ndarray:
        """Begin the first N episodes; returns their goal nodes (N,)."""
        raise NotImplementedError  # abstract: each world's adapter overrides it

    def high_inputs(self, idx: np.ndarray) -> HighInputs:
        """What the high level sees now in envs `idx`."""
        raise NotImplementedError  # abstract: each world's adapter overrides it

    def began(self, opt: OptionState, idx: np.ndarray) -> None:
        """Options began in envs `idx` (the low level's inputs, records)."""

    def step(self, subgoal: np.ndarray, live: np.ndarray, rng: np.random.Generator
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The low level acts in every env under its sub-goal and the envs step: (reward, terminated, ended)."""
        raise NotImplementedError  # abstract: each world's adapter overrides it

    def in_view(self) -> np.ndarray:
        """(N, K) bool: the goals in view after the step."""
        raise NotImplementedError  # abstract: each world's adapter overrides it

    def at(self, nodes: np.ndarray) -> np.ndarray:
        """(N,) bool: env i reached goal node `nodes[i]` (0..K-1) at the step."""
        raise NotImplementedError  # abstract: each world's adapter overrides it

    def next_state(self, idx: np.ndarray) -> dict[str, np.ndarray]:
        """The replay's fields of s' in envs `idx` (after the step), "mask2" (the candidates) among them."""
        raise NotImplementedError  # abstract: each world's adapter overrides it

    def checked(self, opt: OptionState, live: np.ndarray, over: np.ndarray, reached: np.ndarray,
                terminated: np.ndarray, appeared: np.ndarray) -> None:
        """The step's options were checked: `over` end (records)."""

    def next_episodes(self, ended: np.ndarray, live: np.ndarray, reward: np.ndarray, terminated: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
        """Record the episodes that ended (`ended & live`), begin the next ones in the `ended` envs:
        (the envs that begin one, their goal nodes)."""
        raise NotImplementedError  # abstract: each world's adapter overrides it


def run_options(agent: OptionAgent, run: OptionEpisodes, rng: np.random.Generator, *, learning: bool,
                epsilon: float | Callable[[np.ndarray], np.ndarray], desc: str | None = None,
                quiet: bool | None = None, on_episodes: Callable[[int], None] | None = None) -> None:
    """The two-level loop of section 5.3.1 on the N envs of `run`: learning=True trains (GRG counts,
    high-level replay and updates, one per `update_every` ended options once `learning_starts` are
    stored), learning=False tests. `epsilon`: the high level's exploration, a float or a function of
    the envs' episode indices. The records are `run`'s. `quiet`: the training's progress bar (None:
    `budget.is_quiet()`; a test has none). `on_episodes(n)`, where given, is called after each pass in
    which episodes ended, with how many have ended so far (a "Watch it learn" curve tests the agent
    there, on its own envs and random stream: the loop's numbers do not change)."""
    cfg, K = agent.cfg, agent.K
    goal = run.reset()
    n = len(run.episode)
    opt = agent.option_state(n)
    agent.plan_episodes(opt, np.arange(n), goal)
    credit = 0  # options stored since the last high-level update
    finished = 0  # episodes ended so far (`on_episodes`)
    # a progress bar while training (not at the smoke budget, nor where quiet), none while testing
    bar = progress(None, total=run.total, desc=desc or cfg.method, unit="ep", quiet=quiet if learning else True)
    while run.live.any():
        live = run.live
        # 1. the high level proposes a sub-goal wherever no option runs (one batched forward)
        choose = np.flatnonzero(live & (opt.subgoal == NONE))
        if choose.size:
            eps = epsilon(run.episode[choose]) if callable(epsilon) else np.full(choose.size, float(epsilon))
            agent.begin_options(opt, choose, run.high_inputs(choose), eps, rng)
            run.began(opt, choose)
        # 2. the low level acts in every env (one batched forward); the envs step
        reward, terminated, ended = run.step(opt.subgoal, live, rng)
        # 3. the options' N_t, discounted reward and the goals that first appeared (the GRG's events)
        seen = run.in_view()
        opt.advance(reward, seen, cfg.gamma)
        # 4. which options end: sub-goal reached, a goal on the plan appeared, N_max^l steps, episode over
        sg = opt.subgoal
        reached = (sg >= 0) & (sg < K) & run.at(np.clip(sg, 0, K - 1))
        appeared = (seen & opt.better).any(axis=1) if agent.terminates_on_plan else np.zeros(n, bool)
        over = live & (reached | appeared | (opt.steps >= cfg.max_low_steps) | ended)
        run.checked(opt, live, over, reached, terminated, appeared)
        if over.any():
            idx = np.flatnonzero(over)
            agent.end_options(opt, idx, run.next_state(idx), terminated, learning)
            if learning and agent.high is not None and len(agent.replay) >= cfg.learning_starts:
                credit += idx.size
                while credit >= agent.update_every:
                    agent.update(rng)
                    credit -= agent.update_every
        # 5. episodes that ended: their records, then the next episodes begin (planned anew)
        if ended.any():
            bar.update(int((ended & live).sum()))
            finished += int((ended & live).sum())
            fresh, goal = run.next_episodes(ended, live, reward, terminated)
            if fresh.size:
                agent.plan_episodes(opt, fresh, goal)
            if on_episodes is not None:
                on_episodes(finished)
    bar.close()
