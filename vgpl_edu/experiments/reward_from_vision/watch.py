"""Chapter 2's "Watch it learn": A2C with our reward (Sec. 2.3.2) trained now on a tiny search task,
over a few quick seeds, beside a random walk on the same task (`vgpl_edu.utils.learning_curves`).

The task is Table 2.1's, made small: one square living room with a tv on its east wall and a
houseplant in a corner, the tv the target, the `search8` actions, training episodes capped at
`WatchSize.max_steps`. So that the curve shows the reward and A2C rather than the detector, a
perfect detector stands in for the trained one: a_t is the tv's true box area and the 5 x 5
location map is drawn from the true box. The view features come from a frozen trunk with random
weights (a fixed seed): they tell one view from another, and what they mean for finding the tv is
left for the policy to learn. The trainer is Table 2.1's (`agents.a2c.train_a2c`, low exploration,
the same hyperparameters), with a shorter training.

A point of the curve is the success rate of the training episodes that *started* in a window of
training (every one of them has ended: the windows stop `max_steps` before the end), not of those
that ended there, where the short successful ones come first. Random is the random walk's success
rate from the env's random starts under the same cap, one level per seed.
"""
from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace

import numpy as np
import torch
from tqdm.auto import tqdm

from ...agents.a2c import A2CConfig, search_env, train_a2c
from ...agents.baselines import RandomPolicy
from ...envs.object_search import ObjectSearchEnv
from ...evaluation import evaluate
from ...utils.learning_curves import LiveCurves, WatchSizes, watch_start
from ...vision.dataset import box_from_pixels
from ...vision.detector import DetectorConfig, SiameseDetector, Trunk
from ...vision.search_scene import SearchScene, build_search_scene, location_maps
from ...world import Box, House, PlacedObject, RobotStart, Room, Wall, label_of

__all__ = ["WatchSize", "tiny_room", "tiny_scene", "start_windows", "watch_it_learn"]

TARGET = "tv"
METHOD = "A2C with our reward"


@dataclass(frozen=True)
class WatchSize(WatchSizes):
    """How much the "Watch it learn" cell trains at a size (a budget name, or "test")."""

    room: float
    """side of the square living room (m)"""
    train_steps: int
    """environment steps of A2C training per seed (all parallel episodes together)"""
    max_steps: int
    """training episode cap (steps)"""
    points: int
    """points of the curve: windows of training by when an episode started"""
    random_episodes: int
    """random-walk episodes per seed for Random's level"""

    SIZES = {
        "smoke": dict(room=2.4, train_steps=4_000, max_steps=50, points=5, random_episodes=16),
        "test": dict(room=2.4, train_steps=40_000, max_steps=200, points=20, random_episodes=100),
        "lesson": dict(room=4.2, train_steps=160_000, max_steps=400, points=20, random_episodes=200),
    }



def tiny_room(size: float = 2.4) -> House:
    """A `size` m square living room: a tv on the east wall facing west, a houseplant in a corner."""
    t = 0.06
    walls = [Wall(Box(0.0, 0.0, size, t), "living_room"), Wall(Box(0.0, size - t, size, size), "living_room"),
             Wall(Box(0.0, t, t, size - t), "living_room"), Wall(Box(size - t, t, size, size - t), "living_room")]
    objects = [PlacedObject("tv", size - 0.25, size / 2, 180), PlacedObject("houseplant", 0.35, 0.35, 0)]
    return House(size, size, [Room("room", "living_room", Box(0.0, 0.0, size, size))], walls, objects,
                 RobotStart(size / 2, size / 2, 0), name=f"tiny-{size:g}").validate()


@torch.no_grad()
def tiny_scene(size: float = 2.4) -> SearchScene:
    """The tables of the tiny room with the tv as the target, as `build_search_scene` makes them, with a
    perfect detector: the true box's area, presence and location map at every pose; the view and
    target features from an untrained frozen trunk (seeded, so the same at every call)."""
    house = tiny_room(size)
    env = ObjectSearchEnv(house, target=TARGET, action_set="search8", backend="tabulated", observation=("depth10",))
    with torch.random.fork_rng():  # the trunk's random weights leave the caller's generator alone
        torch.manual_seed(0)
        net = SiameseDetector(Trunk(), (env.camera.height, env.camera.width), DetectorConfig()).eval()
    net.trunk.set_standardisation(env.ctx.image_table("rgb"))
    scene = build_search_scene(net, house, (TARGET,))
    box = env.ctx.table.boxes[:, label_of(TARGET)].astype(np.float64)  # (P, 4) true pixel boxes
    seen = (box[:, 2] > 0).astype(np.float64)
    return replace(scene, areas=(box[:, 2] * box[:, 3])[None].astype(np.float32),
                   presence=seen[None].astype(np.float32),
                   location=location_maps(seen, box_from_pixels(box, env.camera.width, env.camera.height), 0.5)[None])


def start_windows(history: dict, num_envs: int, steps_per_env: int, max_steps: int, points: int
                  ) -> tuple[np.ndarray, np.ndarray]:
    """The success rate of `train_a2c`'s training episodes by when they started: the training's
    `steps_per_env` steps of each env (its updates times n), up to `max_steps` before their end (so
    that every episode started there has ended), cut into `points` equal windows. Returns (the
    windows' ends in environment steps, all envs together; the success rate of the episodes that
    started in each, NaN where none did)."""
    ends = np.asarray(history["end_step"], dtype=np.int64) // num_envs  # each env's steps done when it ended
    starts = ends - np.asarray(history["length"], dtype=np.int64)
    success = np.asarray(history["success"], dtype=float)
    horizon = steps_per_env - max_steps  # the last start whose episode surely ended
    if horizon < points:
        raise ValueError(f"{steps_per_env} steps per env leave too few past the cap {max_steps} for {points} points")
    edges = np.linspace(0, horizon, points + 1)
    window = np.searchsorted(edges, starts, side="right") - 1
    rates = np.array([success[window == w].mean() if (window == w).any() else np.nan for w in range(points)])
    return edges[1:] * num_envs, rates


def watch_it_learn(size: str = "lesson", seeds: Sequence[int] = (1, 2, 3), progress: bool | None = None) -> LiveCurves:
    """Train A2C with our reward on the tiny room once per seed (`WatchSize.at(size)`) and return its
    curves beside the random walk's level on the same task. progress: one bar over every seed's
    updates (None: a bar unless `is_quiet(size)`, i.e. at smoke)."""
    s = WatchSize.at(size)
    seeds, show = watch_start(size, seeds, progress)
    start = time.perf_counter()
    scene = tiny_scene(s.room)
    configs = {seed: A2CConfig(reward="ours", exploration="low", total_steps=s.train_steps, max_steps=s.max_steps,
                               seed=seed) for seed in seeds}
    updates = max(1, s.train_steps // (A2CConfig.num_envs * A2CConfig.n_steps))  # as `train_a2c` counts them
    success, random, x = {}, {}, None
    with tqdm(total=updates * len(seeds), desc=f"watch it learn ({size})", unit="update", disable=not show,
              mininterval=1.0) as bar:
        for seed, cfg in configs.items():
            bar.set_postfix_str(f"seed {seed}")
            _, history = train_a2c(cfg, [scene], quiet=True, on_update=lambda u: bar.update(1))
            x, success[seed] = start_windows(history, cfg.num_envs, updates * cfg.n_steps, cfg.max_steps, s.points)
            env = search_env([scene], num_envs=s.random_episodes, reward="none", max_steps=s.max_steps,
                             autoreset_mode="next_step")
            walk = evaluate(RandomPolicy.for_env(env, seed=seed), env, episodes=s.random_episodes, seed=seed,
                            progress=False)
            env.close()
            random[seed] = float(walk.summary()["SR"])
    n_poses = scene.num_poses
    return LiveCurves(METHOD, x, success, random, size, time.perf_counter() - start,
                      x_label="environment steps", y_label="success rate of the training episodes",
                      note=(f"a point: the share of successes among the training episodes that started in one of "
                            f"{s.points} equal windows of training, each episode capped at {s.max_steps} steps; a "
                            f"{s.room:g} m room of {n_poses} poses, the true box as the detector"),
                      meta={"sizes": asdict(s), "updates_per_seed": updates, "poses": n_poses})
