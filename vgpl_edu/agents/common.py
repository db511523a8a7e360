"""Shared machinery of the value-based agents, written once: replay, epsilon, the Double-DQN
loss, optimisers, checkpoints.
"""
from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn


class ReplayBuffer:
    """A ring buffer of transitions, one preallocated numpy array per field.

    spec: {field: (shape, dtype)}; `add(**fields)` stores one transition, `sample(n, rng)`
    returns a dict of torch tensors of n transitions drawn uniformly.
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

    def sample(self, n: int, rng: np.random.Generator) -> dict[str, torch.Tensor]:
        idx = rng.integers(self.size, size=n)
        return {k: torch.from_numpy(arr[idx]) for k, arr in self.data.items()}


def linear_epsilon(step: int, start: float, end: float, duration: int) -> float:
    """Epsilon annealed linearly from `start` to `end` over `duration` steps (or episodes)."""
    if duration <= 0:
        return end
    return end + (start - end) * max(0.0, 1.0 - step / duration)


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
        opt = torch.optim.RMSprop if optimizer == "rmsprop" else torch.optim.Adam
        self.opt = opt(self.q.parameters(), lr=lr)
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


def save_checkpoint(path: str | Path, nets: dict[str, nn.Module], config: Any, extra: dict | None = None) -> Path:
    """torch.save of state dicts plus a JSON of the config and version, both written atomically."""
    from .. import __version__
    from ..utils.io import atomic_write_json

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save({k: n.state_dict() for k, n in nets.items()} | {"extra": extra or {}}, tmp)
    tmp.replace(path)
    cfg = asdict(config) if hasattr(config, "__dataclass_fields__") else dict(config)
    atomic_write_json(path.with_suffix(".json"), {"version": __version__, "config": cfg})
    return path


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """The state dicts of a checkpoint (weights_only); a clear ValueError if corrupt or missing."""
    path = Path(path)
    try:
        return torch.load(path, weights_only=True)
    except FileNotFoundError:
        raise ValueError(f"checkpoint {path} does not exist") from None
    except Exception as err:  # a truncated or foreign file
        raise ValueError(f"checkpoint {path} is corrupt or not a vgpl_edu checkpoint: {err}") from None


def read_checkpoint_config(path: str | Path) -> dict[str, Any]:
    return json.loads(Path(path).with_suffix(".json").read_text())
