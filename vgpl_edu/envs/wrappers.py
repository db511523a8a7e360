"""Observation wrappers: history stacking (chapters 3-4) and the 10x10 resize."""
from __future__ import annotations

from collections import deque

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .observations import SMALL, check_int, resize_area, resize_labels

GOAL_KEYS = ("target", "target_image")  # the goal description does not change within an episode


def _keys(keys) -> tuple[str, ...]:
    """The wrappers' `keys` argument: a key or a tuple (list) of keys."""
    if isinstance(keys, str):
        return (keys,)
    if not isinstance(keys, (tuple, list)):
        raise ValueError(f"keys must be a tuple of observation keys or None; got {keys!r}")
    return tuple(keys)


class HistoryStack(gym.ObservationWrapper):
    """Stack the last k frames of each image key along a new first axis: (k, ...).

    At reset the first frame is repeated k times. The goal description is passed unstacked.
    `k` is a positive int; `keys` a tuple of observation keys (None: every key but the goal's).
    """

    def __init__(self, env: gym.Env, k: int = 4, keys: tuple[str, ...] | None = None) -> None:
        super().__init__(env)
        self.k = check_int("k", k)
        space = env.observation_space
        self.keys = _keys(keys) if keys is not None else tuple(n for n in space.spaces if n not in GOAL_KEYS)
        for n in self.keys:
            if n not in space.spaces:
                raise ValueError(f"keys: {n!r} is not an observation key; allowed: {', '.join(space.spaces)}")
        new = dict(space.spaces)
        for n in self.keys:
            s = space.spaces[n]
            new[n] = spaces.Box(np.repeat(s.low[None], self.k, 0), np.repeat(s.high[None], self.k, 0), dtype=s.dtype)
        self.observation_space = spaces.Dict(new)
        self._frames = {n: deque(maxlen=self.k) for n in self.keys}

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        for n in self.keys:
            self._frames[n].clear()
            self._frames[n].extend([obs[n]] * self.k)
        return self._stack(obs), info

    def observation(self, obs):
        for n in self.keys:
            self._frames[n].append(obs[n])
        return self._stack(obs)

    def _stack(self, obs):
        out = dict(obs)
        for n in self.keys:
            out[n] = np.stack(self._frames[n])
        return out


class Resize10(gym.ObservationWrapper):
    """Replace full-size "semantic", "depth", "mask" images by their 10x10 versions
    ("semantic10", "depth10", "mask10"), exactly as the envs' own 10x10 observations."""

    RESIZABLE = ("semantic", "depth", "mask")

    def __init__(self, env: gym.Env, keys: tuple[str, ...] | None = None) -> None:
        super().__init__(env)
        space = env.observation_space
        self.keys = _keys(keys) if keys is not None else tuple(n for n in self.RESIZABLE if n in space.spaces)
        for n in self.keys:
            if n not in self.RESIZABLE or n not in space.spaces:
                raise ValueError(f"keys: cannot resize {n!r}; allowed: {', '.join(x for x in self.RESIZABLE if x in space.spaces)}")
        new = {}
        for n, s in space.spaces.items():
            if n in self.keys:
                new[n + "10"] = spaces.Box(float(s.low.min()) if s.dtype != np.uint8 else 0,
                                           float(s.high.max()) if s.dtype != np.uint8 else int(s.high.max()),
                                           (SMALL, SMALL), s.dtype)
            else:
                new[n] = s
        self.observation_space = spaces.Dict(new)

    def observation(self, obs):
        out = {}
        for n, v in obs.items():
            if n in self.keys:
                out[n + "10"] = resize_labels(v) if n == "semantic" else resize_area(v)
            else:
                out[n] = v
        return out
