"""What every vector env of the package does the same way: autoreset modes, reset seeds and masks.

Both batched envs (`house`, `grid`) keep one `np_random` per sub-env, seeded as gymnasium's
SyncVectorEnv seeds its envs, which is what makes them step exactly like N single envs.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode

from ..observations import check_seed, is_int

MODES = {"next_step": AutoresetMode.NEXT_STEP, "same_step": AutoresetMode.SAME_STEP,
         "disabled": AutoresetMode.DISABLED}


def autoreset_mode_of(mode: str | AutoresetMode, allowed: Sequence[str] = tuple(MODES)) -> AutoresetMode:
    """An AutoresetMode from the enum, its value ("NextStep") or its name ("next_step"), one of `allowed`."""
    key = mode.value if isinstance(mode, AutoresetMode) else str(mode)
    key = {m.value: name for name, m in MODES.items()}.get(key, key.lower())
    if key not in allowed:
        names = ", ".join(map(repr, allowed))
        raise ValueError(f"autoreset_mode must be one of {names} (AutoresetMode); got {mode!r}")
    return MODES[key]


def reset_seeds(seed: int | Sequence[int | None] | None, n: int) -> list[int | None]:
    """Per-env seeds as SyncVectorEnv makes them: None for all, an int >= 0 -> seed + i, or a list
    of n ints >= 0 or Nones."""
    if seed is None:
        return [None] * n
    if is_int(seed):
        return [check_seed(seed) + i for i in range(n)]
    if not isinstance(seed, (Sequence, np.ndarray)) or isinstance(seed, str):
        raise ValueError(f"seed must be an int >= 0, a list of {n} ints or Nones, or None; got {seed!r}")
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"seed: a list gives one seed per env ({n}); got {len(seeds)}")
    return [check_seed(s, f"seed[{i}]") for i, s in enumerate(seeds)]


def reset_mask(options: dict, n: int) -> np.ndarray:
    """options["reset_mask"] (removed from options) as SyncVectorEnv checks it; all envs if absent."""
    mask = options.pop("reset_mask", None)
    if mask is None:
        return np.ones(n, bool)
    if not (isinstance(mask, np.ndarray) and mask.shape == (n,) and mask.dtype == np.bool_ and mask.any()):
        raise ValueError(f"options['reset_mask'] must be a numpy bool array of shape ({n},) with at least one True; "
                         f"got {mask!r}")
    return mask


def seed_sub_envs(rngs: list, seeds: list[int | None], idx: np.ndarray) -> None:
    """Seed the generators of the sub-envs `idx` in place, as gymnasium.Env.reset seeds np_random
    (a seed of None keeps a generator that exists)."""
    for i in idx.tolist():
        if seeds[i] is not None or rngs[i] is None:
            rngs[i] = seeding.np_random(seeds[i])[0]
