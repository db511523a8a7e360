"""Gymnasium environments of vgpl_edu, registered on import under the `vgpl/` namespace.

    import vgpl_edu.envs, gymnasium as gym
    env = gym.make("vgpl/ObjectSearch-v0", house=0, target="tv", backend="tabulated")
"""
import gymnasium as gym

from .object_search import ObjectApproachEnv, ObjectSearchEnv, SparseGoalReward
from .wrappers import HistoryStack, Resize10

ENV_IDS = ("vgpl/ObjectSearch-v0", "vgpl/ObjectApproach-v0")

if "vgpl/ObjectSearch-v0" not in gym.registry:
    gym.register("vgpl/ObjectSearch-v0", entry_point="vgpl_edu.envs.object_search:ObjectSearchEnv")
    gym.register("vgpl/ObjectApproach-v0", entry_point="vgpl_edu.envs.object_search:ObjectApproachEnv")

__all__ = ["ENV_IDS", "HistoryStack", "ObjectApproachEnv", "ObjectSearchEnv", "Resize10", "SparseGoalReward"]
