"""Batched versions of the `vgpl/` envs: N episodes stepped as array operations.

`gymnasium.make_vec(env_id, num_envs=N)` returns them (each id's `vector_entry_point`);
`vectorization_mode="sync"` still gives gymnasium's SyncVectorEnv of N single envs, the
reference they are tested against.

- `ObjectSearchVectorEnv`, `ObjectApproachVectorEnv` (`house`): the house envs' tabulated
  backend, any mix of houses and targets, caller-given per-pose observation tables.
- `GoalGridVectorEnv` (`grid`): chapter 5's grid world.
"""
from __future__ import annotations

import importlib

_WHERE = {"ObjectSearchVectorEnv": "house", "ObjectApproachVectorEnv": "house", "GoalGridVectorEnv": "grid"}

__all__ = sorted(_WHERE)


def __getattr__(name: str):
    if name in _WHERE:  # imported on first use: the grid world's module does not load the house world's
        return getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
