"""`python -m vgpl_edu bench`: env steps/s and camera rays/s beside a yardstick.

Machines are noisy, so every figure is also given as a ratio to gymnasium's CartPole-v1
stepped through `gymnasium.make` in the same run, with the same random actions.
"""
from __future__ import annotations

import time

import gymnasium as gym
import numpy as np


def steps_per_second(env: gym.Env, steps: int, seed: int = 0) -> float:
    """Random-action steps per second, resets included."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def rays_per_second(house, batch: int, repeats: int) -> float:
    from .world.camera import CameraConfig, Scene, render

    cfg, scene = CameraConfig(), Scene.from_house(house)
    rng = np.random.default_rng(0)
    x = rng.uniform(1.0, house.width - 1.0, batch)
    y = rng.uniform(1.0, house.height - 1.0, batch)
    th = rng.uniform(0, 2 * np.pi, batch)
    render(scene, cfg, x, y, th, 0.0)
    start = time.perf_counter()
    for _ in range(repeats):
        render(scene, cfg, x, y, th, np.zeros(batch))
    return batch * cfg.width * repeats / (time.perf_counter() - start)


def run(steps: int = 50_000, house_seed: int = 0) -> list[dict]:
    """Measure everything; returns rows (name, value, unit, ratio to CartPole)."""
    import vgpl_edu.envs  # noqa: F401 - registers the envs
    from .envs.context import _CACHE, WorldContext
    from .world.generate import generate_house
    from .world.camera import CameraConfig
    from .world.physics import MotionConfig

    house = generate_house(house_seed)
    rows = []
    cartpole = steps_per_second(gym.make("CartPole-v1"), steps)
    rows.append({"name": "CartPole-v1 (gymnasium.make), yardstick", "value": cartpole, "unit": "steps/s"})

    _CACHE.clear()
    start = time.perf_counter()
    WorldContext.get(house, "nav6", MotionConfig(), CameraConfig())
    rows.append({"name": "house precompute (lattice + pose table, 4 rooms)", "value": time.perf_counter() - start, "unit": "s"})

    tab = gym.make("vgpl/ObjectSearch-v0", house=house, backend="tabulated", observation=("semantic10", "depth10"))
    rows.append({"name": "ObjectSearch tabulated, semantic10 + depth10", "value": steps_per_second(tab, steps), "unit": "steps/s"})
    full = ("rgb", "semantic", "depth")
    live = gym.make("vgpl/ObjectSearch-v0", house=house, backend="live", observation=full)
    live.unwrapped.ctx.frame_cache.clear()
    rows.append({"name": f"ObjectSearch live, 64-col rgb + semantic + depth, {steps} steps from a cold frame cache",
                 "value": steps_per_second(live, steps), "unit": "steps/s"})
    rows.append({"name": "ObjectSearch live, same, warm frame cache", "value": steps_per_second(live, steps), "unit": "steps/s"})
    nocache = gym.make("vgpl/ObjectSearch-v0", house=house, backend="live", observation=full, cache_frames=False)
    rows.append({"name": "ObjectSearch live, same, no frame cache (a render every step)",
                 "value": steps_per_second(nocache, max(steps // 25, 200)), "unit": "steps/s"})
    grid = gym.make("vgpl/GoalGrid-v0", maps="train")
    rows.append({"name": "GoalGrid (chapter 5), 18 x 7 x 7 window", "value": steps_per_second(grid, steps), "unit": "steps/s"})
    rows.append({"name": "camera, one pose per call (64 rays)", "value": rays_per_second(house, 1, 500), "unit": "rays/s"})
    rows.append({"name": "camera, 256 poses per call", "value": rays_per_second(house, 256, 5), "unit": "rays/s"})
    for r in rows:
        r["x CartPole"] = r["value"] / cartpole if r["unit"] == "steps/s" else None
    return rows


def format_rows(rows: list[dict]) -> str:
    width = max(len(r["name"]) for r in rows)
    lines = [f"{'measure':<{width}}  {'value':>12}  {'unit':<8}  x CartPole", "-" * (width + 36)]
    for r in rows:
        ratio = f"{r['x CartPole']:.2f}" if r["x CartPole"] is not None else ""
        value = f"{r['value']:,.0f}" if r["value"] >= 100 else f"{r['value']:.2f}"
        lines.append(f"{r['name']:<{width}}  {value:>12}  {r['unit']:<8}  {ratio}")
    return "\n".join(lines)
