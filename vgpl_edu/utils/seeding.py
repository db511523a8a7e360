"""Same seed, same numbers: one call seeds every source of randomness the package uses."""

from __future__ import annotations

import random

import numpy as np

DISSERTATION_SEEDS = (1, 5, 13, 45, 99)  # the training seeds chapter 5 names; every table's default at `paper`


def seed_everything(seed: int) -> np.random.Generator:
    """Seed ``random``, numpy's legacy global generator and torch; return ``default_rng(seed)``.

    Environments are seeded separately, through ``env.reset(seed=...)`` and
    ``env.action_space.seed(...)``.
    """
    random.seed(seed)
    np.random.seed(seed)
    import torch  # lazily, so that ``import vgpl_edu`` does not import torch

    torch.manual_seed(seed)
    return np.random.default_rng(seed)
