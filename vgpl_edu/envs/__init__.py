"""Gymnasium environments of vgpl_edu, registered on import under the `vgpl/` namespace.

    import vgpl_edu.envs, gymnasium as gym
    env = gym.make("vgpl/ObjectSearch-v0", house=0, target="tv", backend="tabulated")
    grid = gym.make("vgpl/GoalGrid-v0", maps="test")  # the grid world of chapter 5
"""
import gymnasium as gym

from .goal_grid import GoalGridEnv
from .object_search import ObjectApproachEnv, ObjectSearchEnv, SparseGoalReward
from .wrappers import HistoryStack, Resize10

ENV_IDS = ("vgpl/ObjectSearch-v0", "vgpl/ObjectApproach-v0")  # the house envs
GRID_ENV_IDS = ("vgpl/GoalGrid-v0",)  # the grid world of chapter 5 (other arguments: no house)

if "vgpl/ObjectSearch-v0" not in gym.registry:
    gym.register("vgpl/ObjectSearch-v0", entry_point="vgpl_edu.envs.object_search:ObjectSearchEnv")
    gym.register("vgpl/ObjectApproach-v0", entry_point="vgpl_edu.envs.object_search:ObjectApproachEnv")
if "vgpl/GoalGrid-v0" not in gym.registry:
    gym.register("vgpl/GoalGrid-v0", entry_point="vgpl_edu.envs.goal_grid:GoalGridEnv")

__all__ = ["ENV_IDS", "GRID_ENV_IDS", "GoalGridEnv", "HistoryStack", "ObjectApproachEnv", "ObjectSearchEnv",
           "Resize10", "SparseGoalReward"]
