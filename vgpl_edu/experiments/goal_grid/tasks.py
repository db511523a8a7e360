"""Chapter 5.4.1's sizes and test tasks: the budget's `GridScale`, the method names, the goal splits
and the fixed test tasks (map, goal, start) that every method and seed is tested on."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...budget import Scale
from ...utils.seeding import DISSERTATION_SEEDS
from ...world.gridworld import NUM_GOALS, TEST_MAPS, TRAIN_GOALS, UNSEEN_GOALS, load_maps
from ..base import Chapter

CHAPTER = Chapter("goalgrid")  # data/checkpoints/goalgrid/<budget>/ and the shipped data/models/goalgrid/<budget>/
SEEDS = DISSERTATION_SEEDS  # the dissertation's training seeds (chapter 5 names them)
SPLITS = {"seen": TRAIN_GOALS, "unseen": UNSEEN_GOALS, "overall": tuple(range(NUM_GOALS))}
TEST_EPSILON = 0.1  # the authors' code tests with epsilon 0.1
METRICS = ("SR", "SPL", "AS", "MS")
OPTION_KEYS = ("subgoal_reached", "ended_by_cap", "ended_early")  # hierarchical rows: why the options ended


@dataclass(frozen=True)
class GridScale(Scale):
    """How much chapter 5 trains and tests at a budget."""

    low_episodes: int
    """episodes of the low level's pre-training (reach a goal in view)"""
    flat_episodes: int
    """training episodes of each flat DQN"""
    hier_episodes: int
    """training episodes of each hierarchical method"""
    tasks: int
    """fixed test tasks per split (the dissertation: 100)"""
    train_seeds: tuple[int, ...]
    """training seeds: one model per (method, seed), its low level included (the dissertation: 1, 5, 13, 45, 99)"""
    num_envs: int
    """training episodes stepped together (one vector env)"""
    schedule_episodes: int | None = None
    """episodes of the epsilon anneal and of the curriculum (the dissertation: 10,000); None: a third
    and a half of each training"""

    BUDGETS = {
        "smoke": {"low_episodes": 40, "flat_episodes": 10, "hier_episodes": 10, "tasks": 4, "train_seeds": (1,),
                  "num_envs": 8},
        "lesson": {"low_episodes": 1000, "flat_episodes": 300, "hier_episodes": 300, "tasks": 30, "train_seeds": (1, 5),
                   "num_envs": 64},
        # five seeds of every model in about an hour for the three tables on 2 cores (the limit: 90 min):
        # at 1000 episodes per model, the 45 trainings took 2,835 s on one core each (about 24 min on
        # two) and the tests of 500 tasks per split about 10 min, so 2000 episodes take about an hour;
        # 500 tasks per split, so that the seeds, not the task draw, make the interval
        "paper": {"low_episodes": 2000, "flat_episodes": 2000, "hier_episodes": 2000, "tasks": 500, "train_seeds": SEEDS,
                  "num_envs": 64},
        # the dissertation's sizes (Table 5.2): 100,000 episodes per model, epsilon annealed and the
        # curriculum over the first 10,000; for a cluster (README: the estimated core-hours)
        "full": {"low_episodes": 100_000, "flat_episodes": 100_000, "hier_episodes": 100_000, "tasks": 500,
                 "train_seeds": SEEDS, "num_envs": 64, "schedule_episodes": 10_000},
    }


METHOD_NAMES = {"dqn": "DQN", "dqn_onehot": "DQN_ONEHOT", "dqn_full": "DQN_FULL", "h-dqn": "H-DQN",
                "hrl-grg": "HRL-GRG", "-relation": "-relation", "-termination": "-termination",
                "-high-level": "-high-level"}
"""a model's key (a flat DQN variant of `agents.dqn` or a hierarchical method of `agents.hrl_grg`) -> its row name"""
METHOD_KEYS = {v: k for k, v in METHOD_NAMES.items()}


def first_seed(budget: str, seed: int | None = None) -> int:
    """`seed`, or the budget's first training seed (what a notebook shows by default)."""
    return GridScale.at(budget).train_seeds[0] if seed is None else int(seed)


def test_tasks(split: str, n: int, seed: int = 541) -> list[dict]:
    """n fixed tasks (map, goal, start) on the test maps for a split, the same for every method."""
    rng = np.random.default_rng(seed + list(SPLITS).index(split))
    maps, goals, tasks = load_maps(), SPLITS[split], []
    for _ in range(n):
        m = int(rng.choice(TEST_MAPS))
        g = int(rng.choice(goals))
        grid = maps[m]
        goal_cell = tuple(int(v) for v in grid.goals[g])
        dist = grid.distances_from(goal_cell)
        free = [tuple(int(v) for v in c) for c in grid.free_cells() if dist[c[0], c[1]] > 0]
        tasks.append({"map": m, "goal": g, "start": free[int(rng.integers(len(free)))]})
    return tasks


test_tasks.__test__ = False  # a task list, not a pytest test
