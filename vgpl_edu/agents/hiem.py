"""HIEM (chapter 3): hierarchical policy learning with intrinsic-extrinsic modelling.

Reading order, as section 3.3:

1. the variants of Tables 3.1 and 3.2 as flags of one agent (`VARIANTS`, `HIEMConfig`), and the
   sub-goals of a house with their intrinsic reward (`SubgoalSpace`); the networks' inputs are
   `agents.search`'s (4 frames of the 10 x 10 segmentation and depth, the target's one-hot);
2. the networks of Figure 3.2 (in `agents.nets`, since chapter 5.4.2's high levels in the houses
   use them too): the high level Q_h^e(s, g, sg) with the termination head term(s, g, sg) on its
   trunk (`HighLevelNet`), the extrinsic low level Q_l^e(s, g, sg, a) and the proxy
   Q_l^i(s, sg, a) (`LowLevelNet`, with or without the target input);
3. the equations, one named function each: Q_h^e as the low level's expected value (Eq. 3.1,
   `option_value`), the extrinsic 1-step return R_1^e of Eq. 3.2 that Eq. 3.3 (the high level) and
   Eq. 3.4 (the extrinsic low level) regress to (`extrinsic_target`; the squared error is chapter
   5's `Learner.step`), the termination loss of Eq. 3.5 (`termination_loss`; these two live in the
   core, `agents.common`, since Option-Critic computes them too), the intrinsic return of Eq. 3.6
   (`intrinsic_target`), and alpha's schedule (`alpha_schedule`);
4. training: the proxy's pre-training (`agents.hiem_proxy.train_proxy`, with its test policy
   `ProxyPolicy` on its approach task), then who acts when (Figure 3.1, `HIEMAgent`) and the loop
   (`train_hiem`, one replay of atomic transitions, Double DQN);
5. testing: `HIEMPolicy` for `vgpl_edu.evaluation.evaluate`.

The core of the agents (`agents.common`) brings the Double-DQN learner, epsilon-greedy, the training
sizes (`TrainConfig`) and the nav6 `NUM_ACTIONS`; the baselines of Table 3.1 are
`agents.flat` (DQN, A2C) and `agents.option_critic`; `experiments.hiem` runs the tables.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from ..utils.seeding import seed_everything
from ..world.catalog import label_of
from ..utils.checks import check_int, check_range, check_shape, check_values_in
from .common import (NUM_ACTIONS, Learner, ReplayBuffer, TrainConfig, double_dqn_targets, epsilon_greedy_choices,
                     extrinsic_target, termination_loss)
from .nets import HighLevelNet, LowLevelNet
from .search import SearchInputs, SearchTables, SearchTask, state_spec, subgoal_inputs, to_tensors

# variant -> (termination learned?, how alpha behaves): the ablations of Table 3.1 are flags
VARIANTS: dict[str, tuple[bool, str]] = {
    "HIEM": (True, "decay"),  # alpha decays 1 -> 0: the proxy explores first, the extrinsic low level acts last
    "HIEM-term": (False, "decay"),  # term = 0: an option ends only when forced (sub-goal reached / out of view / 25 steps)
    "HIEM-low": (True, "one"),  # alpha = 1: only the proxy ever acts
    "HIEM-proxy": (True, "zero"),  # alpha = 0: no proxy, the extrinsic low level explores alone
    "h-DQN": (False, "one"),  # Kulkarni et al.: no learned termination, the intrinsic low level always acts
}


@dataclass(frozen=True)
class HIEMConfig:
    """What the agent learns with (the variant's flags and the public code's constants)."""

    variant: str = "HIEM"
    """one of VARIANTS"""
    gamma: float = 0.99
    termination_margin: float = 0.005
    """xi of Eq. 3.5 in the public code: stopgrad(Q(s', sg) - V(s')) + xi"""
    alpha_decay_episodes: int = 10_000
    """episodes over which alpha falls from 1 to 0 (the public code: 10,000)"""
    alpha_delay_episodes: int = 100
    """episodes before alpha starts to fall (the public code: 100)"""
    max_option_steps: int = 25
    """low-level steps before an option is ended whatever term() says"""
    low_from_proxy: bool = False
    """Q_l^e starts as a copy of the pre-trained proxy (`LowLevelNet.start_from`) instead of random
    weights (not the dissertation's; a flag to try at laptop scale, where alpha reaches 0 early)"""

    def __post_init__(self) -> None:
        if self.variant not in VARIANTS:
            raise ValueError(f"variant must be one of {', '.join(map(repr, VARIANTS))}; got {self.variant!r}")
        if not 0 < self.gamma <= 1:
            raise ValueError(f"gamma must lie in (0, 1]; got {self.gamma}")
        if self.alpha_decay_episodes < 1 or self.alpha_delay_episodes < 0 or self.max_option_steps < 1:
            raise ValueError("alpha_decay_episodes and max_option_steps must be positive, alpha_delay_episodes "
                             f"non-negative; got {self.alpha_decay_episodes}, {self.max_option_steps}, "
                             f"{self.alpha_delay_episodes}")

    @property
    def learns_termination(self) -> bool:
        return VARIANTS[self.variant][0]

    def alpha(self, episode: int) -> float:
        """The probability that the proxy low level acts in training episode `episode`."""
        mode = VARIANTS[self.variant][1]
        if mode == "one":
            return 1.0
        if mode == "zero":
            return 0.0
        return alpha_schedule(episode, self.alpha_decay_episodes, self.alpha_delay_episodes)


def alpha_schedule(episode: int, decay_episodes: int, delay_episodes: int) -> float:
    """alpha = max((decay - max(episode - delay, 0)) / decay, 0): 1 for the first `delay_episodes`
    episodes, then falling linearly to 0 over `decay_episodes` (the public code's schedule). Three ints:
    episode >= 0, decay_episodes >= 1, delay_episodes >= 0."""
    check_int("episode", episode, 0, what=" (the training episode's index)")
    check_int("decay_episodes", decay_episodes, None, what=" (the episodes over which alpha falls to 0)")
    if decay_episodes < 1:
        raise ValueError(f"decay_episodes must be positive; got {decay_episodes}")
    check_int("delay_episodes", delay_episodes, 0, what=" (the episodes before alpha falls)")
    return max((decay_episodes - max(episode - delay_episodes, 0)) / decay_episodes, 0.0)


# ---------------------------------------------------------------- the sub-goals (section 3.3.1)
RANDOM = "random"  # the sub-goal that acts at random


class SubgoalSpace:
    """The sub-goals of one house: "approach <category>" for each searchable category of the house
    (one with a reachable goal pose), plus RANDOM, which always acts at random.

    A category is an **available** sub-goal at a pose where it is in view (its visible area is
    above 0; RANDOM always is) in the images the networks see (`tables`: the camera's, or chapter
    4's predicted segmentation; None: the camera's), and it is **reached** at its goal poses, the
    same test as a final goal's (the true area at least the 5th largest, `WorldContext.goals`): the
    intrinsic reward of section 3.3.2 is 1 there. Everything is a lookup over the tabulated poses.
    """

    def __init__(self, ctx, categories: Sequence[str] | None = None, tables: SearchTables | None = None) -> None:
        categories = tuple(ctx.searchable if categories is None else categories)
        unknown = [c for c in categories if c not in ctx.searchable]
        if unknown:
            raise ValueError(f"sub-goal categories without a reachable goal pose in {ctx.house.name}: {unknown}; "
                             f"the house has {', '.join(ctx.searchable)}")
        if not categories:
            raise ValueError(f"house {ctx.house.name} has no searchable category to approach")
        self.names: tuple[str, ...] = categories + (RANDOM,)
        self.labels = np.array([label_of(c) for c in categories], dtype=np.int64)
        always = np.ones((len(ctx.lattice), 1), dtype=bool)
        visible = (ctx.table.areas[:, self.labels] > 0 if tables is None
                   else tables.visible[:, [tables.channel(c) for c in categories]])
        self._available = np.concatenate([visible, always], axis=1)
        never = np.zeros((len(ctx.lattice), 1), dtype=bool)
        self._reached = np.concatenate([np.stack([ctx.goals(c)[1] for c in categories], axis=1), never], axis=1)

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        if name not in self.names:
            raise ValueError(f"unknown sub-goal {name!r}; this house has {', '.join(self.names)}")
        return self.names.index(name)

    def available(self, pose_ids) -> np.ndarray:
        """(B, K) bool: which sub-goals the high level may propose at each pose."""
        return self._available[np.asarray(pose_ids)]

    def channels(self, tables: SearchTables) -> np.ndarray:
        """(K,) the segmentation channel of each sub-goal's category in `tables` (-1 for RANDOM)."""
        return np.array([tables.channel(c) for c in self.names[:-1]] + [-1], dtype=np.int64)

    def intrinsic_reward(self, pose_ids, subgoals) -> np.ndarray:
        """(B,) float32 r^i(s', sg): 1 where pose s' is a goal pose of sub-goal sg's category, else 0."""
        return self._reached[np.asarray(pose_ids), np.asarray(subgoals)].astype(np.float32)


# ---------------------------------------------------------------- the updates (Eq. 3.2-3.6)
# Eq. 3.2's R_1^e (`extrinsic_target`) and Eq. 3.5 (`termination_loss`) are in the core, `agents.common`:
# Option-Critic computes them too.
def best_option_value(next_online: torch.Tensor, next_target: torch.Tensor) -> torch.Tensor:
    """V_h^e(s', g) with the greedy high level, evaluated the Double-DQN way: Q'(s', argmax_sg Q(s', sg))
    (the online network picks, the target network values; sub-goals not available at s' set to -inf
    in `next_online`; 0 where none is). Chapter 5's `double_dqn_targets` with r = 0 and discount 1.
    next_online, next_target: (B, K) tensors. Returns (B,)."""
    dims = check_shape("next_online", next_online, ("B", "K"), numpy=False)
    check_shape("next_target", next_target, ("B", "K"), dims, numpy=False)
    zeros = torch.zeros(next_online.shape[0], dtype=next_target.dtype)
    value = double_dqn_targets(zeros, torch.ones_like(zeros), zeros, next_online, next_target)
    return torch.where(torch.isfinite(next_online).any(dim=1), value, zeros)


def option_value(q_low: torch.Tensor, policy: torch.Tensor | None = None) -> torch.Tensor:
    """Eq. 3.1: Q_h^e(s, g, sg) = sum_a pi_l(a | s, g, sg) Q_l^e(s, g, sg, a); `q_low` (B, A), `policy`
    (B, A) the low level's action probabilities (in [0, 1]), or None for the greedy pi_l (then the max).
    Tensors; returns (B,)."""
    dims = check_shape("q_low", q_low, ("B", "A"), numpy=False)
    if policy is None:
        return q_low.max(dim=1).values
    check_shape("policy", policy, ("B", "A"), dims, numpy=False)
    check_values_in("policy", policy, 0.0, 1.0, " (the low level's action probabilities)")
    return (policy * q_low).sum(dim=1)


def intrinsic_target(reward: torch.Tensor, done: torch.Tensor, gamma: float, q_next: torch.Tensor,
                     q_next_online: torch.Tensor | None = None) -> torch.Tensor:
    """R_1^i of Eq. 3.6: r^i(s', sg) + gamma (1 - done) max_a Q_l^i(s', sg, a); `done` where the
    sub-goal was reached (or the episode ended). `q_next`: (B, A) from the target network; with
    `q_next_online` the max is taken the Double-DQN way (the online net picks a, the target values it).
    reward, done: (B,) tensors; q_next, q_next_online: (B, A); gamma in [0, 1]. Returns (B,)."""
    dims = check_shape("reward", reward, ("B",), numpy=False)
    check_shape("done", done, ("B",), dims, numpy=False)
    check_shape("q_next", q_next, ("B", "A"), dims, numpy=False)
    check_range("gamma", gamma, 0.0, 1.0, what=" (the discount)")
    if q_next_online is None:
        return reward + gamma * (1.0 - done) * q_next.max(dim=1).values
    check_shape("q_next_online", q_next_online, ("B", "A"), dims, numpy=False)
    return double_dqn_targets(reward, torch.full_like(reward, gamma), done, q_next_online, q_next)


# ---------------------------------------------------------------- the training curves (section 3.3.3)
def curve_point(curve: list, step: int, successes: list[bool], every: int, *more: float) -> None:
    """Append (step, success rate of the last 100 episodes, ...) every `every` steps."""
    if successes and step % every == 0:
        curve.append((step, float(np.mean(successes[-100:])), *more))


# ---------------------------------------------------------------- who acts when (Figure 3.1)
PROXY, EXTRINSIC, RANDOM_ACTS = 0, 1, 2  # which low-level policy acts for an option
ACTORS = ("proxy", "extrinsic", "random")


class HIEMAgent:
    """HIEM (or an ablation) acting in N envs at once, in training and in testing.

    Where an option ended, the high level proposes a sub-goal among those available (in view),
    epsilon-greedy on Q_h^e. The low level that acts for it is drawn once per option: the proxy
    pi_l^p with probability alpha (acting with `proxy_epsilon` random actions), else the extrinsic
    low level pi_l (epsilon-greedy on Q_l^e); the RANDOM sub-goal always acts at random. After
    each step the option ends at s' if it is forced to (sub-goal reached, out of view, or
    `max_option_steps` done) or, for a variant that learns termination, with probability
    term(s', g, sg); and always where the episode ended.
    """

    def __init__(self, cfg: HIEMConfig, space: SubgoalSpace, tables: SearchTables, high: HighLevelNet,
                 low: LowLevelNet | None, proxy: LowLevelNet | None, num_envs: int, rng: np.random.Generator) -> None:
        if proxy is None and VARIANTS[cfg.variant][1] != "zero":
            raise ValueError(f"variant {cfg.variant} needs the pre-trained proxy low level (only HIEM-proxy has none)")
        if low is None and VARIANTS[cfg.variant][1] != "one":
            raise ValueError(f"variant {cfg.variant} needs the extrinsic low level Q_l^e")
        self.cfg, self.space, self.tables, self.rng = cfg, space, tables, rng
        self.high, self.low, self.proxy = high, low, proxy
        self.channel_of = space.channels(tables)
        self.subgoal = np.full(num_envs, len(space) - 1, np.int64)
        self.option_steps = np.zeros(num_envs, np.int64)
        self.actor = np.full(num_envs, RANDOM_ACTS, np.int64)
        self.needs_option = np.ones(num_envs, bool)

    def propose(self, state: dict, q: torch.Tensor, epsilon: float, alpha: np.ndarray) -> None:
        """New options where needed: sg epsilon-greedy on Q_h^e(s, g, .) (`q`, (N, K)) among the
        available sub-goals, and who acts for it (the proxy with probability alpha)."""
        idx = np.flatnonzero(self.needs_option)
        if idx.size == 0:
            return
        sg = epsilon_greedy_choices(q[idx], epsilon, self.rng, self.space.available(state["poses"][idx, -1]),
                                    draws="coins_first")
        self.subgoal[idx], self.option_steps[idx] = sg, 0
        by_proxy = self.rng.random(idx.size) < np.asarray(alpha)[idx]
        self.actor[idx] = np.where(by_proxy, PROXY, EXTRINSIC)
        self.actor[idx[sg == len(self.space) - 1]] = RANDOM_ACTS
        self.needs_option[idx] = False

    def act(self, state: dict, epsilon: float, proxy_epsilon: float) -> np.ndarray:
        """One atomic action per env from the low level acting for its option."""
        actions = self.rng.integers(NUM_ACTIONS, size=len(self.subgoal))
        mask, depth = subgoal_inputs(state, self.tables, self.channel_of[self.subgoal])
        target = torch.from_numpy(state["target"])
        for who, eps in ((PROXY, proxy_epsilon), (EXTRINSIC, epsilon)):
            rows = np.flatnonzero(self.actor == who)
            if rows.size:
                with torch.no_grad():
                    q = self.proxy(mask[rows], depth[rows]) if who == PROXY else self.low(mask[rows], depth[rows], target[rows])
                actions[rows] = epsilon_greedy_choices(q, eps, self.rng, draws="coins_first")
        return actions

    def end_options(self, next_pose_ids, episode_ended: np.ndarray) -> np.ndarray:
        """After a step: count it and end the options that must end at s': sub-goal reached, out of
        view, `max_option_steps` done, or the episode over. Returns `forced` (N,) bool (where the
        option had to end whatever term says: Eq. 3.2's target then takes beta' = 1)."""
        self.option_steps += 1
        rows, next_pose_ids = np.arange(len(self.subgoal)), np.asarray(next_pose_ids)
        reached = self.space.intrinsic_reward(next_pose_ids, self.subgoal) > 0
        out_of_view = ~self.space.available(next_pose_ids)[rows, self.subgoal]
        forced = reached | out_of_view | (self.option_steps >= self.cfg.max_option_steps)
        self.needs_option |= forced | np.asarray(episode_ended, bool)
        return forced

    def draw_terminations(self, term: torch.Tensor) -> None:
        """The learned termination at the current state s' of the options that go on: each ends
        with probability term(s', g, sg) (`term` (N, K)); nothing for a variant with term = 0."""
        if not self.cfg.learns_termination:
            return
        rows = np.flatnonzero(~self.needs_option)
        beta = term.detach().numpy()[rows, self.subgoal[rows]]
        self.needs_option[rows[self.rng.random(rows.size) < beta]] = True


def build_nets(task: SearchTask, cfg: HIEMConfig) -> tuple[HighLevelNet, LowLevelNet | None]:
    """The variant's untrained networks: the high level (with term) and, unless alpha = 1, Q_l^e."""
    n_sub = len(SubgoalSpace(task.context))
    high = HighLevelNet(len(task.house.categories), task.target_dim, n_sub, size=task.size)
    return high, (LowLevelNet(NUM_ACTIONS, task.target_dim, size=task.size) if VARIANTS[cfg.variant][1] != "one"
                  else None)


StepHook = Callable[[int, dict[str, nn.Module], float], None]
"""`train_hiem`'s `on_step`: (atomic steps done, the nets {"high"[, "low"]}, alpha's mean over the envs)"""


def train_hiem(task: SearchTask, cfg: HIEMConfig, train: TrainConfig, proxy: LowLevelNet | None,
               desc: str | None = None, quiet: bool | None = None,
               on_step: StepHook | None = None) -> tuple[dict[str, nn.Module], dict]:
    """Train HIEM (or the ablation `cfg.variant`) on `task` with the frozen proxy: Q_h^e and term by
    Eq. 3.3 and 3.5, Q_l^e by Eq. 3.4, Double DQN on one replay of atomic transitions. Returns the
    nets {"high", "low"} and the training record (success-rate curve with alpha, episodes).

    quiet: no progress bar (None: `budget.is_quiet()`). on_step: called after every vector step (a
    watch's test of the policy so far, `experiments.hiem.watch`); it must leave the nets' weights and
    modes alone and draw from its own random streams, so that the training computes the same numbers
    with it as without."""
    from .. import budget as _budget

    seed_everything(train.seed)
    rng = np.random.default_rng(train.seed)
    N = train.num_envs
    env = task.env(N)
    tables = task.tables
    space = SubgoalSpace(task.context, tables=tables)
    high, low = build_nets(task, cfg)
    if low is not None and proxy is not None and cfg.low_from_proxy:
        low.start_from(proxy)
    high_learner = Learner(high, train.lr, "adam", clip=10.0, target_update=train.target_update)
    term_opt = torch.optim.Adam(high.term_head.parameters(), lr=train.lr) if cfg.learns_termination else None
    low_learner = None if low is None else Learner(low, train.lr, "adam", clip=10.0, target_update=train.target_update)
    agent = HIEMAgent(cfg, space, tables, high, low, proxy, N, rng)
    inputs = SearchInputs(N, tables)
    obs, info = env.reset(seed=train.seed)
    inputs.start(np.arange(N), info["pose_id"], obs["target"])
    spec = state_spec(obs["target"].shape[1])
    replay = ReplayBuffer(train.buffer, {**spec, **{"next_" + k: v for k, v in spec.items()}, "subgoal": ((), np.int64),
                                         "action": ((), np.int64), "reward": ((), np.float32), "done": ((), np.float32),
                                         "forced": ((), bool), "next_available": ((len(space),), bool)})
    episode, started = np.arange(N), N  # each env's episode index: alpha's schedule counts episodes
    successes: list[bool] = []
    curve: list[tuple] = []
    bar = _budget.progress(None, total=train.steps, desc=desc or cfg.variant, unit="step", quiet=quiet)
    nets = {"high": high} | ({"low": low} if low is not None else {})
    for step in range(0, train.steps, N):
        state = inputs.state()
        eps, alpha = train.epsilon(step), np.array([cfg.alpha(int(e)) for e in episode])
        with torch.no_grad():  # one forward pass: term(s) ends the options that go on, Q_h^e(s) proposes new ones
            q, term = high(*inputs.tensors(state))
        agent.draw_terminations(term)
        agent.propose(state, q, eps, alpha)
        subgoal = agent.subgoal.copy()
        actions = agent.act(state, eps, train.proxy_epsilon)
        obs, reward, terminated, truncated, info = env.step(actions)
        ended = terminated | truncated
        nxt = inputs.step(obs, info)
        forced = agent.end_options(nxt["poses"][:, -1], ended)
        replay.add_batch(**state, **{"next_" + k: v for k, v in nxt.items()}, subgoal=subgoal, action=actions,
                         reward=reward.astype(np.float32), done=terminated.astype(np.float32), forced=forced,
                         next_available=space.available(nxt["poses"][:, -1]))
        for i in np.flatnonzero(ended).tolist():
            episode[i], started = started, started + 1
        successes.extend(terminated[ended].tolist())
        if len(replay) >= train.learning_starts:
            for _ in range(train.updates_per_step):
                _update(replay.sample(train.batch_size, rng), cfg, space, tables, high_learner, term_opt, low_learner)
        curve_point(curve, step, successes, 100 * N, float(alpha.mean()))
        bar.update(N)
        if on_step is not None:
            on_step(step + N, nets, float(alpha.mean()))
    bar.close()
    env.close()
    return nets, {"curve": curve, "episodes": started, "alpha_end": cfg.alpha(started)}


def _update(b: dict[str, torch.Tensor], cfg: HIEMConfig, space: SubgoalSpace, tables: SearchTables,
            high_learner: Learner, term_opt: torch.optim.Optimizer | None, low_learner: Learner | None) -> None:
    """One batch: Q_h^e (Eq. 3.3), then term (Eq. 3.5: only its last layer, on the trunk Q_h^e learns), then
    Q_l^e (Eq. 3.4), all toward the same R_1^e of Eq. 3.2."""
    high, high_target = high_learner.q, high_learner.q_target
    x = to_tensors(b, tables)
    x_next = to_tensors({"poses": b["next_poses"], "target": b["next_target"]}, tables)
    sg, rows = b["subgoal"], torch.arange(len(b["subgoal"]))
    q, _ = high(*x)
    with torch.no_grad():
        z_next = high.trunk(*x_next)
        q_next = high.q_head(z_next)
        q_next_target, _ = high_target(*x_next)
        q_next_masked = q_next.detach().masked_fill(~b["next_available"], -np.inf)
        q_next_best = best_option_value(q_next_masked, q_next_target)  # V_h^e(s', g), Double-DQN evaluated
        beta_next = (torch.sigmoid(high.term_head(z_next))[rows, sg] if cfg.learns_termination
                     else torch.zeros_like(q_next_best))
        beta_next = torch.where(b["forced"], torch.ones_like(beta_next), beta_next)
        target = extrinsic_target(b["reward"], b["done"], cfg.gamma, beta_next, q_next_target[rows, sg], q_next_best)
    high_learner.step(q[rows, sg], target)  # Eq. 3.3
    free = (~b["forced"]) & (b["done"] == 0)  # where term(s') decided whether the option goes on
    if term_opt is not None and free.any():  # Eq. 3.5 on theta_t, term's own last layer on the trunk's features
        term_next = torch.sigmoid(high.term_head(z_next))
        loss = termination_loss(term_next[rows, sg][free], q_next[rows, sg][free], q_next_masked.max(dim=1).values[free],
                                cfg.termination_margin)
        term_opt.zero_grad()
        loss.backward()
        term_opt.step()
    acted = sg != len(space) - 1  # the RANDOM sub-goal's actions are random, not Q_l^e's
    if low_learner is not None and acted.any():  # Eq. 3.4: Q_l^e(s, g, sg, a) regresses to the same R_1^e
        mask, depth = subgoal_inputs(b, tables, space.channels(tables)[sg.numpy()])
        q_low = low_learner.q(mask, depth, b["target"]).gather(1, b["action"][:, None]).squeeze(1)
        low_learner.step(q_low[acted], target[acted])


class HIEMPolicy:
    """A trained HIEM (or ablation) as a test policy for `evaluate` on `task.env(N)`: alpha is that
    of the end of training, every choice epsilon-greedy with `epsilon`. `log` keeps, per step,
    each env's sub-goal, which low level acted (`ACTORS`) and the option's steps so far (`timeline`);
    `terms`, per step, each env's term(s, g, sg) of the option it held where term could end it (the
    option not forced to end there, the variant learning term), NaN elsewhere."""

    def __init__(self, task: SearchTask, cfg: HIEMConfig, high: HighLevelNet, low: LowLevelNet | None,
                 proxy: LowLevelNet | None, alpha: float, epsilon: float = 0.05, seed: int = 0) -> None:
        self.task, self.cfg, self.alpha, self.epsilon = task, cfg, float(alpha), float(epsilon)
        self.tables = task.tables
        self.space = SubgoalSpace(task.context, tables=self.tables)
        self.nets = tuple(None if n is None else n.eval() for n in (high, low, proxy))
        self.rng = np.random.default_rng(seed)
        self.log: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self.terms: list[np.ndarray] = []

    def reset(self, obs: dict, info: dict) -> None:
        n = len(info["pose_id"])
        self.inputs = SearchInputs(n, self.tables)
        self.inputs.start(np.arange(n), info["pose_id"], obs["target"])
        self.agent = HIEMAgent(self.cfg, self.space, self.tables, *self.nets, n, self.rng)
        self.first, self.log, self.terms = True, [], []

    def __call__(self, obs: dict, info: dict) -> np.ndarray:
        n = len(info["pose_id"])
        if not self.first:  # the step just taken: s' is this state
            nxt = self.inputs.step(obs, info)
            self.agent.end_options(nxt["poses"][:, -1], np.zeros(n, bool))
        self.first = False
        state = self.inputs.state()
        with torch.no_grad():
            q, term = self.nets[0](*self.inputs.tensors(state))
        free = ~self.agent.needs_option & self.cfg.learns_termination  # the options term may end here
        held = term.numpy()[np.arange(n), self.agent.subgoal]
        self.terms.append(np.where(free, held, np.nan))
        self.agent.draw_terminations(term)
        self.agent.propose(state, q, self.epsilon, np.full(n, self.alpha))
        actions = self.agent.act(state, self.epsilon, self.epsilon)
        self.log.append((self.agent.subgoal.copy(), self.agent.actor.copy(), self.agent.option_steps.copy()))
        return actions

    def timeline(self, env: int = 0, steps: int | None = None) -> dict[str, list]:
        """What env `env` did step by step: the sub-goal's name, who acted (`ACTORS`) and whether
        the option ended after the step (`plot_who_acts`, Figure 3.3's colours)."""
        log = self.log[:steps]
        subgoals = [self.space.names[int(sg[env])] for sg, _, _ in log]
        actors = [ACTORS[int(a[env])] for _, a, _ in log]
        ended = [int(log[t + 1][2][env]) == 0 for t in range(len(log) - 1)] + [True]
        return {"subgoals": subgoals, "actors": actors, "ended": ended}
