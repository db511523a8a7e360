"""HIEM (chapter 3): hierarchical policy learning with intrinsic-extrinsic modelling.

Reading order, as section 3.3:

1. the variants of Tables 3.1 and 3.2 as flags of one agent (`VARIANTS`, `HIEMConfig`), and the
   sub-goals of a house with their intrinsic reward (`SubgoalSpace`), and the networks' inputs
   (`FrameHistory`, `semantic_channels`, `subgoal_channel`);
2. the networks of Figure 3.2: the high level Q_h^e(s, g, sg) with the termination head
   term(s, g, sg) on its trunk (`HighLevelNet`), the extrinsic low level Q_l^e(s, g, sg, a) and the
   proxy Q_l^i(s, sg, a) (`LowLevelNet`, with or without the target input);
3. the updates, one named function per equation: the extrinsic 1-step return R_1^e of Eq. 3.2
   that Eq. 3.3 (high level) and Eq. 3.4 (extrinsic low level) regress to (`extrinsic_target`),
   the termination loss of Eq. 3.5 (`termination_loss`), the intrinsic return of Eq. 3.6
   (`intrinsic_target`), and the schedule of alpha, the probability that the proxy acts
   (`alpha_schedule`).

The Double-DQN core is chapter 5's (`agents.common.double_dqn_targets`), reused here.
This module is the first part of chapter 3: the training loop, the baselines (A2C, DQN,
Option-Critic) and the experiments of Tables 3.1 and 3.2 build on it.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from ..world.catalog import label_of
from .common import double_dqn_targets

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
    episodes, then falling linearly to 0 over `decay_episodes` (the public code's schedule)."""
    if decay_episodes < 1:
        raise ValueError(f"decay_episodes must be positive; got {decay_episodes}")
    return max((decay_episodes - max(episode - delay_episodes, 0)) / decay_episodes, 0.0)


# ---------------------------------------------------------------- the sub-goals (section 3.3.1)
RANDOM = "random"  # the sub-goal that acts at random


class SubgoalSpace:
    """The sub-goals of one house: "approach <category>" for each searchable category of the house
    (one with a reachable goal pose), plus RANDOM, which always acts at random.

    A category is an **available** sub-goal at a pose where it is in view (its visible area is
    above 0; RANDOM always is), and it is **reached** at its goal poses, the same test as a final
    goal's (the area at least the 5th largest, `WorldContext.goals`): the intrinsic reward of
    section 3.3.2 is 1 there. Everything is a lookup over the house's tabulated poses.
    """

    def __init__(self, ctx, categories: Sequence[str] | None = None) -> None:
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
        self._available = np.concatenate([ctx.table.areas[:, self.labels] > 0, always], axis=1)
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

    def intrinsic_reward(self, pose_ids, subgoals) -> np.ndarray:
        """(B,) float32 r^i(s', sg): 1 where pose s' is a goal pose of sub-goal sg's category, else 0."""
        return self._reached[np.asarray(pose_ids), np.asarray(subgoals)].astype(np.float32)


# ---------------------------------------------------------------- the inputs (section 3.3.4)
HISTORY = 4  # observations fed to the networks: the current one and the 3 before it


class FrameHistory:
    """The last `history` 10 x 10 frames of each of `num_envs` envs, oldest first (an episode
    starts with its first frame repeated, as the public code does)."""

    def __init__(self, num_envs: int, history: int = HISTORY, size: int = 10, dtype=np.float32) -> None:
        if num_envs < 1 or history < 1:
            raise ValueError(f"num_envs and history must be positive; got {num_envs}, {history}")
        self.frames = np.zeros((num_envs, history, size, size), dtype=dtype)

    def reset(self, envs, frames: np.ndarray) -> None:
        """Start the episodes of `envs` (indices) with their first frames (len(envs), size, size)."""
        self.frames[np.asarray(envs)] = np.asarray(frames)[:, None]

    def push(self, frames: np.ndarray) -> np.ndarray:
        """Append every env's new frame (num_envs, size, size); returns the history (num_envs, H, size, size)."""
        self.frames[:, :-1] = self.frames[:, 1:]
        self.frames[:, -1] = frames
        return self.frames


def semantic_channels(labels10: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """(..., 10, 10) semantic labels -> (..., K, 10, 10) float32: one mask per category label in
    `labels` (the high level's segmentation input, whose K channels its 1 x 1 convolution reduces)."""
    return (np.asarray(labels10)[..., None, :, :] == np.asarray(labels)[:, None, None]).astype(np.float32)


def subgoal_channel(labels10: np.ndarray, space: SubgoalSpace, subgoals) -> np.ndarray:
    """(B, H, 10, 10) labels and one sub-goal per env -> (B, H, 10, 10) float32: the sub-goal's
    channel of the segmentation (the low levels' input; all zeros for RANDOM)."""
    labels10, subgoals = np.asarray(labels10), np.asarray(subgoals)
    wanted = np.append(space.labels, -1)[subgoals]  # RANDOM is the last sub-goal: no label matches -1
    return (labels10 == wanted[:, None, None, None]).astype(np.float32)


# ---------------------------------------------------------------- the networks (Figure 3.2)
def _mlp(n_in: int, n_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Flatten(), nn.Linear(n_in, n_out), nn.ReLU())


class HighLevelNet(nn.Module):
    """Q_h^e(s, g, sg) and term(s, g, sg) over every sub-goal, on one trunk (Figure 3.2).

    Inputs: `semantic` (B, H, C, 10, 10), the history of H frames of C per-category masks, each
    frame's C channels reduced to one by a 1 x 1 convolution; `depth` (B, H, 10, 10); `target`
    (B, T) one-hot. Each goes through its own fully connected layer, the three are concatenated
    and fused by another; a last layer gives Q_h^e per sub-goal, a second one (sigmoid) term.
    """

    def __init__(self, n_classes: int, n_targets: int, n_subgoals: int, history: int = 4, size: int = 10,
                 hidden: int = 128) -> None:
        super().__init__()
        self.reduce = nn.Conv2d(n_classes, 1, kernel_size=1)  # the segmentation's channels -> 1
        self.semantic_fc = _mlp(history * size * size, hidden)
        self.depth_fc = _mlp(history * size * size, hidden)
        self.target_fc = _mlp(n_targets, hidden)
        self.fusion = nn.Sequential(nn.Linear(3 * hidden, hidden), nn.ReLU())
        self.q_head = nn.Linear(hidden, n_subgoals)
        self.term_head = nn.Linear(hidden, n_subgoals)

    def forward(self, semantic: torch.Tensor, depth: torch.Tensor, target: torch.Tensor
                ) -> tuple[torch.Tensor, torch.Tensor]:
        b, h, c, y, x = semantic.shape
        reduced = self.reduce(semantic.reshape(b * h, c, y, x)).reshape(b, h, y, x)
        joint = torch.cat([self.semantic_fc(reduced), self.depth_fc(depth), self.target_fc(target)], dim=1)
        z = self.fusion(joint)
        return self.q_head(z), torch.sigmoid(self.term_head(z))


class LowLevelNet(nn.Module):
    """Q_l^e(s, g, sg, a) (with the target input) or the proxy Q_l^i(s, sg, a) (without).

    Inputs: `subgoal_mask` (B, H, 10, 10), the sub-goal's channel of the segmentation history;
    `depth` (B, H, 10, 10); `target` (B, T) one-hot, only for the extrinsic low level. Each input
    through its own fully connected layer, concatenated, fused, then one layer to the action values.
    """

    def __init__(self, n_actions: int, n_targets: int | None = None, history: int = 4, size: int = 10,
                 hidden: int = 128) -> None:
        super().__init__()
        self.mask_fc = _mlp(history * size * size, hidden)
        self.depth_fc = _mlp(history * size * size, hidden)
        self.target_fc = None if n_targets is None else _mlp(n_targets, hidden)
        n_in = (2 if n_targets is None else 3) * hidden
        self.fusion = nn.Sequential(nn.Linear(n_in, hidden), nn.ReLU())
        self.q_head = nn.Linear(hidden, n_actions)

    def forward(self, subgoal_mask: torch.Tensor, depth: torch.Tensor, target: torch.Tensor | None = None
                ) -> torch.Tensor:
        parts = [self.mask_fc(subgoal_mask), self.depth_fc(depth)]
        if self.target_fc is not None:
            if target is None:
                raise ValueError("the extrinsic low level Q_l^e(s, g, sg, a) needs the target one-hot")
            parts.append(self.target_fc(target))
        return self.q_head(self.fusion(torch.cat(parts, dim=1)))


# ---------------------------------------------------------------- the updates (Eq. 3.2-3.6)
def best_option_value(next_online: torch.Tensor, next_target: torch.Tensor) -> torch.Tensor:
    """V_h^e(s', g) with the greedy high level, evaluated the Double-DQN way: Q'(s', argmax_sg Q(s', sg))
    (the online network picks, the target network values; sub-goals not available at s' set to -inf
    in `next_online`; 0 where none is). Chapter 5's `double_dqn_targets` with r = 0 and discount 1."""
    zeros = torch.zeros(next_online.shape[0], dtype=next_target.dtype)
    value = double_dqn_targets(zeros, torch.ones_like(zeros), zeros, next_online, next_target)
    return torch.where(torch.isfinite(next_online).any(dim=1), value, zeros)


def extrinsic_target(reward: torch.Tensor, done: torch.Tensor, gamma: float, beta_next: torch.Tensor,
                     q_next_option: torch.Tensor, q_next_best: torch.Tensor) -> torch.Tensor:
    """R_1^e of Eq. 3.2 with the greedy high level: r^e + gamma (1 - done) U(g, sg, s'), where
    U = (1 - term(s')) Q_h^e(s', g, sg) + term(s') V_h^e(s', g), the option continuing with
    probability 1 - beta_next. Eq. 3.3 regresses Q_h^e(s, g, sg) and Eq. 3.4 Q_l^e(s, g, sg, a) to it."""
    return reward + gamma * (1.0 - done) * ((1.0 - beta_next) * q_next_option + beta_next * q_next_best)


def termination_loss(term_next: torch.Tensor, q_next_option: torch.Tensor, v_next: torch.Tensor,
                     margin: float = 0.005) -> torch.Tensor:
    """Eq. 3.5 (Bacon et al.'s termination gradient), as the public code writes it: the mean of
    term(s', g, sg) * (stopgrad(Q_h^e(s', g, sg) - V_h^e(s', g)) + margin). Its gradient raises
    term where the option is worse than the best one by more than the margin, and lowers it
    elsewhere; only term's parameters get a gradient."""
    advantage = (q_next_option - v_next).detach() + margin
    return (term_next * advantage).mean()


def intrinsic_target(reward: torch.Tensor, done: torch.Tensor, gamma: float, q_next: torch.Tensor) -> torch.Tensor:
    """R_1^i of Eq. 3.6: r^i(s', sg) + gamma (1 - done) max_a Q_l^i(s', sg, a); `done` where the
    sub-goal was reached (or the episode ended). `q_next`: (B, A) from the target network."""
    return reward + gamma * (1.0 - done) * q_next.max(dim=1).values
