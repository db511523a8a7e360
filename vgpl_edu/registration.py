"""Registration of the `vgpl/` environments, run by `import vgpl_edu`.

Entry points are strings, so registering imports gymnasium only: the env modules (pymunk, the
camera, the grid maps) load on the first `gym.make`. Each id also names its batched version
as `vector_entry_point`, so `gym.make_vec(env_id, num_envs=N)` steps N episodes as array
operations (`vgpl_edu.envs.vector`), while `vectorization_mode="sync"` still gives gymnasium's
`SyncVectorEnv`, the reference the vector envs are tested against.
"""
from __future__ import annotations

ENVS: dict[str, tuple[str, str]] = {  # id -> (entry point, vector entry point)
    "vgpl/ObjectSearch-v0": ("vgpl_edu.envs.object_search:ObjectSearchEnv",
                             "vgpl_edu.envs.vector.house:ObjectSearchVectorEnv"),
    "vgpl/ObjectApproach-v0": ("vgpl_edu.envs.object_search:ObjectApproachEnv",
                               "vgpl_edu.envs.vector.house:ObjectApproachVectorEnv"),
    "vgpl/GoalGrid-v0": ("vgpl_edu.envs.goal_grid:GoalGridEnv",
                         "vgpl_edu.envs.vector.grid:GoalGridVectorEnv"),
}


def register_envs() -> None:
    """Register every `vgpl/` id with gymnasium (idempotent)."""
    import gymnasium as gym

    for env_id, (entry_point, vector_entry_point) in ENVS.items():
        if env_id not in gym.registry:
            gym.register(env_id, entry_point=entry_point, vector_entry_point=vector_entry_point)


def registered_ids() -> tuple[str, ...]:
    """The `vgpl/` ids of gymnasium's registry (what env tests parametrise over)."""
    import gymnasium as gym

    register_envs()
    return tuple(sorted(k for k in gym.registry if k.startswith("vgpl/")))
