"""Double DQN in the goal grid world (chapter 5): the low-level network and the flat baselines.

One network and one training loop serve every DQN of chapter 5; the methods differ only in
their inputs (Table 5.1):

- `dqn`: obstacles + the designated goal's position where visible (the dissertation's DQN,
  and the input of every low-level network: there the "designated" channel is the sub-goal's);
- `dqn_onehot`: obstacles + every goal's position, the goal as a one-hot vector;
- `dqn_full`: obstacles + the designated goal + every goal's position.

The low level is pre-trained on the fully observable task "reach a goal you can see" and then
initialises the flat DQN and the low levels of H-DQN and HRL-GRG (`vgpl_edu.agents.hrl_grg`).
Network (the authors' code): conv(50, 3x3) - pool - conv(100, 3x3) - pool - FC100.
"""
from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from ..budget import progress
from ..world.gridworld import NUM_GOALS, WINDOW
from .common import Learner, ReplayBuffer, double_dqn_targets, linear_epsilon, load_matching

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


class QNetwork(nn.Module):
    """conv(50, 3x3) - maxpool - conv(100, 3x3) - maxpool - FC100 - out, on (C, 7, 7) windows.

    Pooling rounds up ("SAME" padding, as in TensorFlow): 7 -> 4 -> 2. Rounding down would
    drop the window's last row and column, and the agent would be blind on two sides.
    """

    def __init__(self, in_channels: int, out_dim: int, extra_dim: int = 0, hidden: int = 100) -> None:
        super().__init__()
        self.conv = nn.Sequential(
            nn.Conv2d(in_channels, 50, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2, ceil_mode=True),  # (50, 4, 4)
            nn.Conv2d(50, 100, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2, ceil_mode=True),  # (100, 2, 2)
            nn.Flatten(),
        )
        self.head = nn.Sequential(nn.Linear(400 + extra_dim, hidden), nn.ReLU(), nn.Linear(hidden, out_dim))

    def forward(self, x: torch.Tensor, extra: torch.Tensor | None = None) -> torch.Tensor:
        h = self.conv(x)
        if extra is not None:
            h = torch.cat([h, extra], dim=1)
        return self.head(h)


@dataclass
class DQNConfig:
    """Hyperparameters of a goal-grid Double DQN (defaults: Table 5.2 where it fits our scale)."""

    variant: str = "dqn"
    """which inputs (see VARIANTS)"""
    episodes: int = 3000
    """training episodes"""
    max_steps: int = 100
    """episode cap (N_max; the low-level pre-training uses its own, `low_steps`)"""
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
    """env steps between updates (Table 5.2: 10)"""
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
    curriculum_episodes: int = 1000
    """episodes of the start-near-the-goal curriculum (ROADMAP: 10,000)"""
    seed: int = 0
    """training seed"""


def to_input(window: np.ndarray, channels: tuple[int, ...]) -> np.ndarray:
    return window[list(channels)]


class DQNPolicy:
    """A trained goal-grid DQN as a policy for `vgpl_edu.evaluation.evaluate` (epsilon-greedy)."""

    def __init__(self, net: QNetwork, variant: str = "dqn", epsilon: float = 0.1, seed: int = 0) -> None:
        self.net, self.epsilon = net.eval(), epsilon
        self.channels, self.onehot = check_variant(variant)
        self.rng = np.random.default_rng(seed)

    def __call__(self, obs, info) -> int:
        return act(self.net, to_input(obs["window"], self.channels), obs["goal"] if self.onehot else None,
                   self.epsilon, self.rng, 4)


def act(net: QNetwork, x: np.ndarray, extra: np.ndarray | None, epsilon: float, rng: np.random.Generator,
        num_actions: int) -> int:
    """Epsilon-greedy action of a Q network on one input."""
    if rng.random() < epsilon:
        return int(rng.integers(num_actions))
    with torch.inference_mode():
        q = net(torch.from_numpy(x[None]), None if extra is None else torch.from_numpy(extra[None]))
    return int(q.argmax())


def reset_near_goal(env: gym.Env, seed: int, radius: int, rng: np.random.Generator):
    """Reset to a random map and goal, then start where the goal is visible (at most `radius`
    cells away in each direction) and reachable in at most 2 * radius steps."""
    from ..world.gridworld import load_maps

    _, info = env.reset(seed=seed)
    grid = load_maps()[info["map"]]
    gr, gc = (int(v) for v in grid.goals[info["goal"]])
    dist = grid.distances_from((gr, gc))
    free = [(r, c) for r in range(max(0, gr - radius), min(dist.shape[0], gr + radius + 1))
            for c in range(max(0, gc - radius), min(dist.shape[1], gc + radius + 1))
            if 0 < dist[r, c] <= 2 * radius]
    start = free[int(rng.integers(len(free)))]
    return env.reset(options={"map": info["map"], "goal": info["goal"], "start": start})


def train_dqn(cfg: DQNConfig, env: gym.Env, init_state: dict | None = None,
              start_near_goal: int | None = None, desc: str = "DQN") -> tuple[QNetwork, list[float]]:
    """Train a goal-grid Double DQN; returns the network and the per-episode returns.

    start_near_goal: if set, every episode starts at most this many cells (Chebyshev) from the
    goal, where the goal is visible (the low-level pre-training task); otherwise episodes
    follow the curriculum of section 5.4.1.
    """
    channels, onehot = check_variant(cfg.variant)
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    net = QNetwork(len(channels), 4, NUM_GOALS if onehot else 0)
    if init_state is not None:
        load_matching(net, init_state)
    learner = Learner(net, cfg.lr, cfg.optimizer, target_update=cfg.target_update)
    shape = (len(channels), WINDOW, WINDOW)
    replay = ReplayBuffer(cfg.replay_size, {
        "x": (shape, np.float32), "g": ((NUM_GOALS,), np.float32), "a": ((), np.int64), "r": ((), np.float32),
        "x2": (shape, np.float32), "done": ((), np.float32)})
    returns, steps = [], 0
    for episode in progress(range(cfg.episodes), desc=desc):
        if start_near_goal is None:
            obs, info = env.reset(seed=cfg.seed * 100_003 + episode, options={"curriculum": episode})
        else:
            obs, info = reset_near_goal(env, cfg.seed * 100_003 + episode, start_near_goal, rng)
        x = to_input(obs["window"], channels)
        eps = linear_epsilon(episode, cfg.eps_start, cfg.eps_end, cfg.eps_episodes)
        total, done = 0.0, False
        while not done:
            a = act(net, x, obs["goal"] if onehot else None, eps, rng, 4)
            obs, r, terminated, truncated, info = env.step(a)
            x2 = to_input(obs["window"], channels)
            replay.add(x=x, g=obs["goal"], a=a, r=r, x2=x2, done=float(terminated))
            x, total, steps = x2, total + r, steps + 1
            done = terminated or truncated
            if len(replay) >= cfg.learning_starts and steps % cfg.update_every == 0:
                b = replay.sample(cfg.batch_size, rng)
                g = b["g"] if onehot else None
                q_taken = net(b["x"], g).gather(1, b["a"][:, None]).squeeze(1)
                with torch.no_grad():
                    y = double_dqn_targets(b["r"], torch.full_like(b["r"], cfg.gamma), b["done"],
                                           net(b["x2"], g), learner.q_target(b["x2"], g))
                learner.step(q_taken, y)
        returns.append(total)
    return net.eval(), returns
