"""Chapter 5's "Watch it learn" (section 5.4.1): the goal grid world's Double DQN (`agents.dqn`) trained
now, over a few quick seeds, beside Random on the same kind of episodes (`vgpl_edu.utils.learning_curves`).

The watched agent is DQN on the task the chapter trains it on first: "We first train the method DQN to
achieve the goal from where the goal is observable and we take the model as the pre-trained model for
the DQN and the low-level networks of both H-DQN and our method" (every episode starts at most 3 cells
from its goal, in view; 20 steps; `models.low_level_config`, with fewer episodes and, at the small
sizes, fewer envs and updates). Why not HRL-GRG: its high level, trained for 200 to 300 episodes on
the shipped `lesson` low level (`hrl_grg.train_hierarchical`'s `on_episodes` testing it greedily on 40
fixed tasks every 25 to 30 episodes, seeds 1 to 3), stayed between 0.15 and 0.33 without a trend when
this watch was built, at 30 to 85 s of CPU per seed: it does not rise within the cell's two minutes, so
the cell watches the network every hierarchical method of the chapter stands on.

A point of the curve is the success rate of `WatchSize.window` consecutive training episodes in the
order they started (the trainer's record is in that order, `Rollout`; every episode is drawn the same
way, so the first to end are not the easy ones), while epsilon anneals from 1 to 0.1 over the first third
of training (`eps_episodes`). Random is tested on `WatchSize.random_episodes` episodes drawn the same
way. At the end each seed's greedy policy and Random are also tested on fixed episodes of the same kind on
the 20 test maps, never trained on (`meta["unseen_maps"]`).
"""
from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import gymnasium as gym
import numpy as np
from tqdm.auto import tqdm

from ...agents.baselines import RandomPolicy
from ...agents.dqn import DQNConfig, DQNPolicy, train_dqn
from ...evaluation import evaluate
from ...utils import TorchThreads
from ...utils.learning_curves import LiveCurves, WatchSizes, watch_start
from .models import low_level_config
from .tasks import GridScale

__all__ = ["WatchSize", "WATCH_SEED", "watch_config", "watch_it_learn"]

WATCH_SEED = 5410
"""the seed of Random's episodes and of the fixed episodes on the test maps"""


@dataclass(frozen=True)
class WatchSize(WatchSizes):
    """How much the "Watch it learn" cell trains at a size (a budget name, or "test")."""

    episodes: int
    """training episodes per seed"""
    window: int
    """training episodes per point of the curve (in the order they started)"""
    num_envs: int
    """episodes stepped together"""
    update_every: int
    """env steps, counted over all envs, between Double-DQN updates (the chapter's low level: 2)"""
    batch_size: int
    """replay batch (the chapter: 64)"""
    target_update: int
    """updates between target-network copies"""
    learning_starts: int
    """transitions stored before the first update"""
    random_episodes: int = 200
    """Random's episodes per seed, and the fixed episodes on the test maps"""

    SIZES = {
        "smoke": dict(episodes=16, window=4, num_envs=8, update_every=4, batch_size=16, target_update=50,
                      learning_starts=64, random_episodes=16),
        "test": dict(episodes=128, window=8, num_envs=16, update_every=4, batch_size=32, target_update=100,
                     learning_starts=128, random_episodes=100),
        "lesson": dict(episodes=240, window=12, num_envs=32, update_every=2, batch_size=64, target_update=200,
                       learning_starts=240),
    }

    def __post_init__(self) -> None:
        if self.episodes % self.window or self.episodes // self.window < 2:
            raise ValueError(f"episodes must be at least two windows and a multiple of window; got {self.episodes} "
                             f"and {self.window}")



def watch_config(s: WatchSize, seed: int) -> DQNConfig:
    """The chapter's low-level pre-training (`models.low_level_config`) at the watch's size."""
    return dataclasses.replace(low_level_config(GridScale.at("lesson"), seed), episodes=s.episodes,
                               eps_episodes=max(1, s.episodes // 3), num_envs=s.num_envs, update_every=s.update_every,
                               batch_size=s.batch_size, target_update=s.target_update,
                               learning_starts=s.learning_starts)


def _success(policy, cfg: DQNConfig, maps: str, episodes: int) -> float:
    """A policy's success rate on `episodes` episodes drawn as the training draws them (start at most
    `start_radius` cells from the goal, `max_steps` steps), on `maps`; episode i reset with WATCH_SEED + i."""
    env = gym.make_vec("vgpl/GoalGrid-v0", num_envs=min(episodes, 50), maps=maps, max_steps=cfg.max_steps)
    try:
        result = evaluate(policy, env, episodes=episodes, seed=WATCH_SEED, tasks=[{"near_goal": cfg.start_radius}],
                          progress=False)
    finally:
        env.close()
    return float(result.summary()["SR"])


@TorchThreads(1)
def watch_it_learn(size: str = "lesson", seeds: Sequence[int] = (1, 2, 3), progress: bool | None = None) -> LiveCurves:
    """Train DQN on the low level's pre-training task once per seed (`WatchSize.at(size)`) and return its
    curves (the training episodes' success in the order they started, windowed) beside Random on episodes
    drawn the same way; `meta["unseen_maps"]` holds each seed's greedy policy and Random on the test maps.
    progress: one bar over every seed's training episodes (None: a bar unless `is_quiet(size)`, at smoke)."""
    s = WatchSize.at(size)
    seeds, show = watch_start(size, seeds, progress)
    start = time.perf_counter()
    x = np.arange(s.window, s.episodes + 1, s.window)
    success, random, unseen = {}, {}, {"success": {}, "random": {}}
    with tqdm(total=s.episodes * len(seeds), desc=f"watch it learn ({size})", unit="ep", disable=not show,
              mininterval=1.0) as bar:
        for seed in seeds:
            bar.set_postfix_str(f"seed {seed}")
            cfg = watch_config(s, seed)
            net, run = train_dqn(cfg, desc=f"watch seed {seed}", quiet=True)  # the cell's one bar is this one
            bar.update(s.episodes)
            success[seed] = run.success.astype(float).reshape(-1, s.window).mean(axis=1)
            random[seed] = _success(RandomPolicy(4, seed=seed), cfg, "train", s.random_episodes)
            unseen["success"][str(seed)] = _success(DQNPolicy(net, "dqn", epsilon=0.0, seed=seed), cfg, "test",
                                                    s.random_episodes)
            unseen["random"][str(seed)] = _success(RandomPolicy(4, seed=seed), cfg, "test", s.random_episodes)
    cfg = watch_config(s, seeds[0])
    return LiveCurves("DQN (the low level's pre-training: reach the goal in view)", x, success, random, size,
                      time.perf_counter() - start, x_label="training episodes",
                      y_label=f"success within {cfg.max_steps} steps",
                      note=(f"a point: {s.window} training episodes in the order they started, each starting at most "
                            f"{cfg.start_radius} cells from its goal on the training maps, epsilon annealed from "
                            f"{cfg.eps_start:g} to {cfg.eps_end:g} over the first {cfg.eps_episodes} episodes; Random "
                            f"on {s.random_episodes} episodes drawn the same way"),
                      meta={"sizes": asdict(s), "config": asdict(cfg) | {"seed": None},
                            "unseen_maps": {"episodes": s.random_episodes, **unseen}})
