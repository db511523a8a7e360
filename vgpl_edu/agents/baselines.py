"""The two reference policies of every table: Random and Oracle (section 3.4.2).

Random ignores the observation and draws an action uniformly. Oracle ignores it too and takes
an optimal action: one step along a shortest path on the lattice to the nearest goal pose
(ties broken at random), so its SPL is 1 by construction. In the goal grid of chapter 5 the
env itself lists the optimal actions (`GoalGridEnv.optimal_actions()`, BFS on the map).
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np


class RandomPolicy:
    """Uniformly random actions from a seeded generator."""

    def __init__(self, num_actions: int, seed: int = 0) -> None:
        if num_actions < 1:
            raise ValueError(f"num_actions must be positive; got {num_actions}")
        self.num_actions = int(num_actions)
        self.rng = np.random.default_rng(seed)

    @classmethod
    def for_env(cls, env: gym.Env, seed: int = 0) -> "RandomPolicy":
        """For a single env or a vector env (its single action space)."""
        return cls(getattr(env, "single_action_space", env.action_space).n, seed)

    def __call__(self, obs, info):
        """An action; on a vector env's batch (info of arrays), one action per env."""
        steps = info.get("steps") if isinstance(info, dict) else None
        if isinstance(steps, np.ndarray):
            return self.rng.integers(self.num_actions, size=len(steps))
        return int(self.rng.integers(self.num_actions))


class OraclePolicy:
    """Shortest-path actions: on the env's lattice (house envs; needs `info["pose_id"]` and
    `info["target"]`), or among the env's own `optimal_actions()` (the goal grid). On a vector
    env (a batch of infos) one action per env."""

    def __init__(self, env: gym.Env | gym.vector.VectorEnv, seed: int = 0) -> None:
        base = getattr(env, "unwrapped", env)
        self.rng = np.random.default_rng(seed)
        self.optimal_actions = getattr(base, "optimal_actions", None)  # the grid env's BFS moves
        if self.optimal_actions is not None:
            return
        houses = getattr(base, "templates", None) or [base]  # a house vector env: one single env per house
        if not all(hasattr(h, "ctx") for h in houses):
            raise ValueError("OraclePolicy needs a vgpl house env (ObjectSearch / ObjectApproach, single or vector) "
                             "or an env with optimal_actions() (GoalGrid)")
        self.houses = [(h.ctx, h.lattice.next_pose) for h in houses]

    def _best(self, house: int, target: str, pose_id: int) -> int:
        ctx, next_pose = self.houses[house]
        dist = ctx.goals(target)[2]
        after = dist[next_pose[pose_id]]  # minimal steps after each action
        after = np.where(after < 0, np.iinfo(np.int32).max, after)
        best = np.flatnonzero(after == after.min())
        return int(best[self.rng.integers(best.size)])

    def __call__(self, obs, info):
        batch = isinstance(info.get("pose_id"), np.ndarray)
        if self.optimal_actions is not None:
            best = self.optimal_actions()  # empty only at the goal itself: any action then
            if batch or isinstance(best, np.ndarray):  # the vector grid: an (N, 4) mask
                return np.array([int(self.rng.choice(np.flatnonzero(row))) if row.any() else 0 for row in best])
            return int(best[self.rng.integers(len(best))]) if best else 0
        if batch:
            houses = info.get("house", np.zeros(len(info["pose_id"]), np.int64))
            return np.array([self._best(int(h), t, int(p)) for h, t, p in zip(houses, info["target"], info["pose_id"])])
        return self._best(0, info["target"], info["pose_id"])
