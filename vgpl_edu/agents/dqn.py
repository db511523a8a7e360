"""Double DQN in the goal grid world (chapter 5): the low-level network and the flat baselines.

One network (`agents.nets.QNetwork`, which HRL-GRG's high level uses too) and one training loop
serve every DQN of chapter 5; the methods differ only in their inputs (Table 5.1):

- `dqn`: obstacles + the designated goal's position where visible (the dissertation's DQN,
  and the input of every low-level network: there the "designated" channel is the sub-goal's);
- `dqn_onehot`: obstacles + every goal's position, the goal as a one-hot vector;
- `dqn_full`: obstacles + the designated goal + every goal's position.

The low level is pre-trained on the fully observable task "reach a goal you can see" (every
episode starts within `start_radius` cells of its goal) and then initialises the flat DQN and
the low levels of H-DQN and HRL-GRG (`vgpl_edu.agents.hrl_grg`).
Network (the authors' code): conv(50, 3x3) - pool - conv(100, 3x3) - pool - FC100.

Training steps `num_envs` episodes together (a `GoalGridVectorEnv` the trainer builds from the
config) and picks the actions of all of them with one forward pass. Updates happen every
`update_every` env steps counted over all envs, so the updates per env step do not depend on
`num_envs`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ..budget import progress
from ..envs.goal_grid import NUM_ACTIONS
from ..envs.vector.grid import GoalGridVectorEnv
from ..utils import TorchThreads, seed_everything
from ..world.gridworld import NUM_GOALS, WINDOW
from .common import (Learner, ReplayBuffer, Rollout, VectorEpisodes, double_dqn_targets, epsilon_greedy_choices,
                     linear_epsilon, load_matching)
from .nets import QNetwork

# window channels: 0 obstacles, 1 designated goal, 2 + i goal i
VARIANTS: dict[str, tuple[tuple[int, ...], bool]] = {
    "dqn": ((0, 1), False),
    "dqn_onehot": ((0, *range(2, 2 + NUM_GOALS)), True),
    "dqn_full": (tuple(range(2 + NUM_GOALS)), False),
}


def check_variant(variant: str) -> tuple[tuple[int, ...], bool]:
    try:
        return VARIANTS[variant]
    except KeyError:
        raise ValueError(f"variant must be one of {', '.join(map(repr, VARIANTS))}; got {variant!r}") from None


@dataclass
class DQNConfig:
    """A goal-grid Double DQN run: the task it trains on and its hyperparameters (defaults:
    Table 5.2 where it fits our scale)."""

    variant: str = "dqn"
    """which inputs (see VARIANTS)"""
    episodes: int = 3000
    """training episodes"""
    num_envs: int = 16
    """episodes stepped together (one vector env); the updates per env step do not depend on it"""
    maps: str | tuple[int, ...] = "train"
    """training maps (GoalGridEnv's `maps`: "train", "test" or map ids)"""
    max_steps: int = 100
    """episode cap (N_max)"""
    curriculum_episodes: int = 1000
    """episodes of the start-near-the-goal curriculum (section 5.4.1: 10,000)"""
    start_radius: int | None = None
    """if set, every episode starts at most this many cells from its goal, in view (the env's
    "near_goal" option: the low level's pre-training task); else the curriculum"""
    gamma: float = 0.99
    """discount factor"""
    lr: float = 5e-4
    """learning rate (Table 5.2: 1e-4 for 100,000 episodes; ours trains ~30x fewer)"""
    optimizer: str = "adam"
    """'rmsprop' (Table 5.2) or 'adam'"""
    batch_size: int = 64
    """batch size"""
    replay_size: int = 10_000
    """replay capacity (the authors' code: 10k)"""
    update_every: int = 4
    """env steps, counted over all envs, between updates (Table 5.2: 10)"""
    target_update: int = 500
    """updates between target-network copies (Table 5.2: 10,000 steps)"""
    learning_starts: int = 500
    """transitions collected before the first update"""
    eps_start: float = 1.0
    """initial exploration rate"""
    eps_end: float = 0.1
    """final exploration rate"""
    eps_episodes: int = 1000
    """episodes over which epsilon anneals"""
    seed: int = 0
    """training seed (networks, exploration; env i is reset with seed + i)"""


def make_env(cfg: DQNConfig) -> GoalGridVectorEnv:
    """The run's vector env; the trainer resets ended episodes itself, with their options."""
    return GoalGridVectorEnv(cfg.num_envs, maps=cfg.maps, max_steps=cfg.max_steps,
                             curriculum_episodes=cfg.curriculum_episodes, autoreset_mode="disabled")


def episode_options(cfg: DQNConfig):
    """Episode k's reset options: near the goal (pre-training) or the curriculum's index k."""
    if cfg.start_radius is not None:
        return lambda k: {"near_goal": cfg.start_radius}
    return lambda k: {"curriculum": k}


def to_input(window: np.ndarray, channels: tuple[int, ...]) -> np.ndarray:
    """The network's channels of a window, (C, 7, 7), or of a batch of them, (B, C, 7, 7)."""
    return window[..., list(channels), :, :]


def epsilon_greedy(net: QNetwork, x: np.ndarray, extra: np.ndarray | None, epsilon, rng: np.random.Generator,
                   num_actions: int = NUM_ACTIONS) -> np.ndarray:
    """Epsilon-greedy actions of the network for a batch, (B,): one forward pass for the rows that act
    greedily (the core's `epsilon_greedy_choices`, chapter 5's draw order "choices_first").

    x: (B, C, 7, 7) inputs; extra: (B, 16) goal one-hots or None; epsilon: a float or (B,).
    """
    def q(rows: np.ndarray) -> torch.Tensor:
        return net(torch.from_numpy(np.ascontiguousarray(x[rows], dtype=np.float32)),
                   None if extra is None else torch.from_numpy(np.ascontiguousarray(extra[rows])))

    return epsilon_greedy_choices(q, epsilon, rng, draws="choices_first", shape=(len(x), num_actions))


class DQNPolicy:
    """A trained goal-grid DQN as a policy for `vgpl_edu.evaluation.evaluate` (epsilon-greedy),
    on a single env (one action) or a vector env (one action per env)."""

    def __init__(self, net: QNetwork, variant: str = "dqn", epsilon: float = 0.1, seed: int = 0) -> None:
        self.net, self.epsilon = net.eval(), epsilon
        self.channels, self.onehot = check_variant(variant)
        self.rng = np.random.default_rng(seed)

    def __call__(self, obs, info):
        window, goal = obs["window"], obs["goal"]
        single = window.ndim == 3
        if single:
            window, goal = window[None], goal[None]
        actions = epsilon_greedy(self.net, to_input(window, self.channels), goal if self.onehot else None,
                                 self.epsilon, self.rng)
        return int(actions[0]) if single else actions


def update(net: QNetwork, learner: Learner, replay: ReplayBuffer, cfg: DQNConfig, onehot: bool,
           rng: np.random.Generator) -> float:
    """One Double-DQN step on a replay batch: y = r + gamma (1 - done) Q'(s', argmax_a Q(s', a))."""
    b = replay.sample(cfg.batch_size, rng)
    x, x2 = b["x"].float(), b["x2"].float()  # stored as bool (the windows are 0/1)
    g = b["g"] if onehot else None
    q_taken = net(x, g).gather(1, b["a"][:, None]).squeeze(1)
    with torch.no_grad():
        y = double_dqn_targets(b["r"], torch.full_like(b["r"], cfg.gamma), b["done"], net(x2, g),
                               learner.q_target(x2, g))
    return learner.step(q_taken, y)


@TorchThreads(1)  # small networks: one thread is the fastest on a few cores
def train_dqn(cfg: DQNConfig, init_state: dict | None = None, desc: str = "DQN",
              quiet: bool | None = None) -> tuple[QNetwork, Rollout]:
    """Train a goal-grid Double DQN on the env its config describes; returns the network and
    what its training episodes did (returns, steps, ...; in episode order). quiet: no progress bar
    (None: `budget.is_quiet()`, so none at smoke or under `VGPL_QUIET`)."""
    channels, onehot = check_variant(cfg.variant)
    rng = seed_everything(cfg.seed)
    env = make_env(cfg)
    net = QNetwork(len(channels), int(env.single_action_space.n), NUM_GOALS if onehot else 0)
    if init_state is not None:
        load_matching(net, init_state)
    learner = Learner(net, cfg.lr, cfg.optimizer, target_update=cfg.target_update)
    shape = (len(channels), WINDOW, WINDOW)
    replay = ReplayBuffer(cfg.replay_size, {
        "x": (shape, bool), "g": ((NUM_GOALS,), np.float32), "a": ((), np.int64), "r": ((), np.float32),
        "x2": (shape, bool), "done": ((), np.float32)})
    episodes = VectorEpisodes(env, cfg.episodes, episode_options(cfg))
    obs, info = episodes.reset(seed=cfg.seed)
    out, running = Rollout.empty(cfg.episodes), np.zeros(env.num_envs)
    out.min_steps[episodes.episode[episodes.active]] = info["min_steps"][episodes.active]
    credit = 0  # env steps since the last update
    bar = progress(None, total=cfg.episodes, desc=desc, unit="ep", quiet=quiet)
    while episodes.active.any():
        live = episodes.active
        x, g = to_input(obs["window"], channels), obs["goal"]
        eps = linear_epsilon(episodes.episode, cfg.eps_start, cfg.eps_end, cfg.eps_episodes)
        a = epsilon_greedy(net, x, g if onehot else None, eps, rng)  # (N,): one forward pass
        obs, r, terminated, truncated, info = env.step(a)
        x2 = to_input(obs["window"], channels)
        replay.add_batch(x=x[live], g=g[live], a=a[live], r=r[live], x2=x2[live], done=terminated[live])
        running += r
        if len(replay) >= cfg.learning_starts:
            credit += int(live.sum())
            while credit >= cfg.update_every:
                update(net, learner, replay, cfg, onehot, rng)
                credit -= cfg.update_every
        ended = terminated | truncated
        if ended.any():
            done = ended & live
            k = episodes.episode[done]
            out.returns[k], out.success[k], out.steps[k] = running[done], terminated[done], info["steps"][done]
            running[ended] = 0.0
            bar.update(int(done.sum()))
            obs, info = episodes.next(ended)  # the next episodes begin (their curriculum index)
            new = ended & episodes.active
            out.min_steps[episodes.episode[new]] = info["min_steps"][new]
    bar.close()
    env.close()
    return net.eval(), out
