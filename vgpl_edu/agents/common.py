"""Shared machinery of the value-based agents, written once: replay, epsilon, the Double-DQN
loss, optimisers, the episodes that N vector envs share. (Checkpoints: `vgpl_edu.utils.checkpoint`.)
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import nn


class ReplayBuffer:
    """A ring buffer of transitions, one preallocated numpy array per field.

    spec: {field: (shape, dtype)}; `add(**fields)` stores one transition, `add_batch(**fields)`
    several (each field with a leading batch dimension, e.g. one transition per vector env),
    `sample(n, rng)` returns a dict of torch tensors of n transitions drawn uniformly.
    """

    def __init__(self, capacity: int, spec: dict[str, tuple[tuple[int, ...], Any]]) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be positive; got {capacity}")
        self.capacity = int(capacity)
        self.data = {k: np.zeros((self.capacity, *shape), dtype=dtype) for k, (shape, dtype) in spec.items()}
        self.size = 0
        self._next = 0

    def __len__(self) -> int:
        return self.size

    def add(self, **fields) -> None:
        i = self._next
        for k, arr in self.data.items():
            arr[i] = fields[k]
        self._next = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def add_batch(self, **fields) -> None:
        """Store k transitions at once: every field an array of k rows (k may be 0)."""
        k = len(next(iter(fields.values())))
        if k == 0:
            return
        if k > self.capacity:  # only the last `capacity` would survive
            fields = {name: np.asarray(v)[-self.capacity:] for name, v in fields.items()}
            k = self.capacity
        idx = (self._next + np.arange(k)) % self.capacity
        for name, arr in self.data.items():
            arr[idx] = fields[name]
        self._next = int((self._next + k) % self.capacity)
        self.size = min(self.size + k, self.capacity)

    def sample_indices(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n slots drawn uniformly (with replacement) among the stored transitions."""
        return rng.integers(self.size, size=n)

    def take(self, idx: np.ndarray) -> dict[str, torch.Tensor]:
        """The transitions in slots `idx` as torch tensors, one per field."""
        return {k: torch.from_numpy(arr[idx]) for k, arr in self.data.items()}

    def sample(self, n: int, rng: np.random.Generator) -> dict[str, torch.Tensor]:
        return self.take(self.sample_indices(n, rng))


@dataclass
class Rollout:
    """What a run of episodes did, one entry per episode (in episode order)."""

    returns: np.ndarray
    """the sum of each episode's rewards"""
    success: np.ndarray
    """bool: the episode terminated at its goal"""
    steps: np.ndarray
    """env steps the episode took"""
    min_steps: np.ndarray
    """shortest path length from its start to its goal"""
    traces: list[dict] | None = None
    """per episode what it did step by step, where the loop records it"""

    @classmethod
    def empty(cls, episodes: int, records: bool = False) -> Rollout:
        return cls(np.zeros(episodes), np.zeros(episodes, bool), np.zeros(episodes, np.int64),
                   np.zeros(episodes, np.int64), [None] * episodes if records else None)


class VectorEpisodes:
    """`total` episodes shared by the N envs of a vector env whose autoreset is disabled.

    Env i runs episode `episode[i]`; when it ends, `next` resets it with `options(k)` for the
    next episode k not yet started, so each episode's index can drive its epsilon and its
    curriculum. Once every episode has started, an env that ends turns idle (`episode[i] ==
    -1`, `active[i]` False): it is reset anyway (an env without autoreset must be before it
    steps again), and its steps count for nothing.
    """

    def __init__(self, env: Any, total: int, options: Callable[[int], dict] | None = None) -> None:
        if isinstance(total, bool) or not isinstance(total, (int, np.integer)) or total < 1:
            raise ValueError(f"episodes must be a positive int; got {total!r}")
        self.env, self.total, self.options = env, int(total), options or (lambda k: {})
        n = env.num_envs
        self.episode = np.where(np.arange(n) < total, np.arange(n), -1)
        self.started = min(n, self.total)

    @property
    def active(self) -> np.ndarray:
        """(N,) bool: the envs running one of the `total` episodes."""
        return self.episode >= 0

    def _reset(self, mask: np.ndarray, seed: int | None = None) -> tuple[dict, dict]:
        per_env = [self.options(int(k)) if m and k >= 0 else {} for k, m in zip(self.episode, mask)]
        keys = sorted({key for d in per_env for key in d})
        options = {key: [d.get(key) for d in per_env] for key in keys}  # one value (or None) per env
        return self.env.reset(seed=seed, options={**options, "reset_mask": mask})

    def reset(self, seed: int | None = None) -> tuple[dict, dict]:
        """Begin the first N episodes (env i gets seed + i)."""
        return self._reset(np.ones(self.env.num_envs, bool), seed)

    def next(self, ended: np.ndarray) -> tuple[dict, dict]:
        """Reset the `ended` envs, each into the next episode not yet started (or idle)."""
        for i in np.flatnonzero(ended).tolist():
            if self.started < self.total:
                self.episode[i], self.started = self.started, self.started + 1
            else:
                self.episode[i] = -1
        return self._reset(np.asarray(ended, bool))


def linear_epsilon(step, start: float, end: float, duration: int):
    """Epsilon annealed linearly from `start` to `end` over `duration` steps (or episodes);
    `step` an int or an array of them (one per env: each env's episode index)."""
    if duration <= 0:
        return end + 0.0 * np.asarray(step, dtype=float)
    return end + (start - end) * np.clip(1.0 - np.asarray(step, dtype=float) / duration, 0.0, 1.0)


def double_dqn_targets(reward: torch.Tensor, discount: torch.Tensor, done: torch.Tensor,
                       next_online: torch.Tensor, next_target: torch.Tensor) -> torch.Tensor:
    """Double DQN (van Hasselt et al. 2016): y = r + discount (1 - done) Q'(s', argmax_a Q(s', a)).

    next_online, next_target: (B, A) Q values of s' from the online and target networks, with
    invalid choices already set to -inf in next_online. `discount` is gamma^k for a k-step
    transition (an option that ran k low-level steps).
    """
    best = next_online.argmax(dim=1, keepdim=True)
    bootstrap = next_target.gather(1, best).squeeze(1)
    bootstrap = torch.where(torch.isfinite(bootstrap), bootstrap, torch.zeros_like(bootstrap))
    return reward + discount * (1.0 - done) * bootstrap


class Learner:
    """Online and target networks, optimiser, gradient clipping and target syncs."""

    def __init__(self, net: nn.Module, lr: float, optimizer: str = "rmsprop", clip: float = 40.0,
                 target_update: int = 1000) -> None:
        if optimizer not in ("rmsprop", "adam"):
            raise ValueError(f"optimizer must be one of 'rmsprop', 'adam'; got {optimizer!r}")
        self.q = net
        self.q_target = _copy_net(net)
        if optimizer == "adam":  # fused: one kernel for every parameter, ~3x faster on these small nets
            self.opt = torch.optim.Adam(self.q.parameters(), lr=lr, fused=True)
        else:
            self.opt = torch.optim.RMSprop(self.q.parameters(), lr=lr)
        self.clip, self.target_update, self.updates = clip, target_update, 0

    def step(self, q_taken: torch.Tensor, target: torch.Tensor) -> float:
        """One gradient step on the squared TD error (Eq. 5.2's form), then maybe sync the target."""
        loss = nn.functional.mse_loss(q_taken, target.detach())
        self.opt.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(self.q.parameters(), self.clip)
        self.opt.step()
        self.updates += 1
        if self.updates % self.target_update == 0:
            self.q_target.load_state_dict(self.q.state_dict())
        return float(loss.detach())


def _copy_net(net: nn.Module) -> nn.Module:
    import copy

    clone = copy.deepcopy(net)
    for p in clone.parameters():
        p.requires_grad_(False)
    return clone


def load_matching(net: nn.Module, state: dict[str, torch.Tensor]) -> list[str]:
    """Copy every parameter whose name and shape match (pre-trained initialisation); returns them."""
    own = net.state_dict()
    taken = [k for k, v in state.items() if k in own and own[k].shape == v.shape]
    own.update({k: state[k] for k in taken})
    net.load_state_dict(own)
    return taken
