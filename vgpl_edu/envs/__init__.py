"""Gymnasium environments of vgpl_edu, registered under the `vgpl/` namespace by `import vgpl_edu`.

    import vgpl_edu, gymnasium as gym
    env = gym.make("vgpl/ObjectSearch-v0", house=0, target="tv", backend="tabulated")
    grid = gym.make("vgpl/GoalGrid-v0", maps="test")  # the grid world of chapter 5
"""
from .goal_grid import GoalGridEnv
from .observations import EpisodeNotRunning
from .object_search import ObjectApproachEnv, ObjectSearchEnv, SparseGoalReward
from .wrappers import HistoryStack, Resize10

from ..registration import ENVS

# the registered ids by kind (from the one registration table, not a hand-kept list)
ENV_IDS = tuple(i for i, (entry, _) in ENVS.items() if entry.startswith("vgpl_edu.envs.object_search:"))  # houses
GRID_ENV_IDS = tuple(i for i, (entry, _) in ENVS.items() if entry.startswith("vgpl_edu.envs.goal_grid:"))  # chapter 5


__all__ = ["ENV_IDS", "EpisodeNotRunning", "GRID_ENV_IDS", "GoalGridEnv", "HistoryStack", "ObjectApproachEnv", "ObjectSearchEnv",
           "Resize10", "SparseGoalReward"]
