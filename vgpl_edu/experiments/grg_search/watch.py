"""Chapter 5.4.2's "Watch it learn": HRL-GRG's high level and its GRG (sections 5.3.2 and 5.3.3,
`agents.grg_search`) trained now over object sub-goals in single rooms, over a few quick seeds,
beside Random on the same tests (`vgpl_edu.utils.learning_curves`).

The rooms are the first `WatchSize.rooms` training rooms of each kind (kitchen, living room,
bedroom, bathroom; at smoke the kitchen alone) of Table 5.5's `low_budget`, with each kind's seen
goals. The low level is that budget's pre-trained approach policy (`models.low_net`: "we pre-train
our low-level network to approach a visible object"), frozen, so that what learns in the cell is
what chapter 5 adds: the GRG's counts (Eq. 5.1) and the Double-DQN high level over the candidates
in view (Eq. 5.2). The config is the chapter's (`models.hier_config`: 16 envs, the curriculum and
the epsilon anneal over the first half, N_max^l = 10) with fewer episodes, a replay batch of 32 and
a shorter episode cap (`WatchSize.cap` steps instead of Table 5.7's 200: within 200 steps in one
room a random choice of sub-goals finds the target most of the time, so the choice shows only where
steps are short).

A point of the curve is the current agent tested on fixed starts (`WatchSize.tests` per room, drawn
anywhere in the room with `WATCH_SEED`, the same list at every point and for Random): its success
within the cap, the high level greedy (epsilon 0), the low level sampling its actions from a seeded
generator. The first point is the agent before training (its untrained high level, an empty GRG); the
others are tested as soon as a multiple of `WatchSize.every` episodes has ended
(`train_grg_search`'s `on_episodes`, which changes nothing the training computes). `meta["updates"]`
and `meta["grg_options"]` hold, per seed and point, the high level's updates and the options the GRG
had counted by then.
"""
from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
from tqdm.auto import tqdm

from ...agents import grg_search as grg_agent
from ...agents.baselines import RandomPolicy
from ...agents.gaple import NUM_ACTIONS
from ...agents.search import MultiSearchTask
from ...evaluation import evaluate, success_rate
from ...utils import TorchThreads, seed_everything
from ...utils.learning_curves import LiveCurves, WatchSizes, watch_start
from .models import hier_config, low_config, low_net
from .tasks import ROOM_KINDS, SETTINGS, room, room_seeds, setting_task

__all__ = ["WatchSize", "WATCH_SEED", "watch_rooms", "watch_it_learn"]

WATCH_SEED = 5421
"""the seed of the watch's fixed test starts"""


@dataclass(frozen=True)
class WatchSize(WatchSizes):
    """How much the "Watch it learn" cell trains and tests at a size (a budget name, or "test")."""

    rooms: int
    """training rooms per kind (the first of `low_budget`'s Table 5.5 training rooms)"""
    kinds: int
    """room kinds, the first of `ROOM_KINDS` (kitchen, living room, bedroom, bathroom)"""
    episodes: int
    """training episodes per seed"""
    every: int
    """the agent is tested each time this many more episodes have ended (and once before training)"""
    tests: int
    """fixed test starts per room"""
    cap: int = 40
    """the episode cap, in steps (Table 5.7: 200)"""
    batch_size: int = 32
    """the high level's replay batch (the chapter: 64)"""
    low_budget: str = "lesson"
    """the budget whose rooms and pre-trained approach policy (its training seed 1) the watch uses"""

    SIZES = {
        "smoke": dict(rooms=1, kinds=1, episodes=8, every=4, tests=2, cap=10, low_budget="smoke"),
        "test": dict(rooms=1, kinds=4, episodes=45, every=15, tests=16),
        "lesson": dict(rooms=1, kinds=4, episodes=90, every=15, tests=16),
    }

    def __post_init__(self) -> None:
        if self.episodes % self.every:
            raise ValueError(f"episodes must be a multiple of every; got {self.episodes} and {self.every}")



def watch_rooms(s: WatchSize) -> MultiSearchTask:
    """The watched rooms: the first `s.rooms` training rooms of each of the first `s.kinds` kinds of Table 5.5 at
    `s.low_budget`, with their seen goals, capped at `s.cap` steps."""
    names = {room(seed, kind).name for kind in ROOM_KINDS[:s.kinds]
             for seed in room_seeds(kind, "seen", s.low_budget)[:s.rooms]}
    train = setting_task(SETTINGS["rooms"]["train"], s.low_budget)
    return MultiSearchTask(tuple(dataclasses.replace(t, max_steps=s.cap) for t in train.tasks
                                 if t.house.name in names))


@TorchThreads(1)
def watch_it_learn(size: str = "lesson", seeds: Sequence[int] = (1, 2, 3), progress: bool | None = None) -> LiveCurves:
    """Train HRL-GRG's high level and GRG in the watched rooms once per seed (`WatchSize.at(size)`) on the
    frozen pre-trained approach policy, testing the agent every `every` episodes, and return its curves beside
    Random on the same tests. progress: one bar over every seed's training episodes (None: a bar unless
    `is_quiet(size)`, at smoke)."""
    s = WatchSize.at(size)
    seeds, show = watch_start(size, seeds, progress)
    start = time.perf_counter()
    task = watch_rooms(s)
    low_cfg = low_config("rooms", s.low_budget, 1)
    low = low_net("rooms", s.low_budget, 1)
    low_inputs = grg_agent.low_tables(task, low_cfg)
    tests = task.test_tasks(s.tests, WATCH_SEED)
    x = np.arange(0, s.episodes + 1, s.every)
    success, random, updates, options = {}, {}, {}, {}
    with tqdm(total=s.episodes * len(seeds), desc=f"watch it learn ({size})", unit="ep", disable=not show,
              mininterval=1.0) as bar:
        for seed in seeds:
            bar.set_postfix_str(f"seed {seed}")
            cfg = dataclasses.replace(hier_config("HRL-GRG", "rooms", s.low_budget, seed), episodes=s.episodes,
                                      curriculum_episodes=max(1, s.episodes // 2), eps_episodes=max(1, s.episodes // 2),
                                      batch_size=s.batch_size)

            held: list = [None, None]  # the agent tested last and its tester
            made = {0: (0, 0)}  # episodes -> (the high level's updates, the GRG's recorded options) when tested

            def rate(agent: grg_agent.GRGSearchAgent) -> float:
                """The agent now on the tests, all at once: a tester of one env per test that holds the agent's
                own high level and GRG (the same objects, so it sees them as they learn; it learns nothing)."""
                if held[0] is not agent:
                    held[:] = agent, grg_agent.GRGSearchAgent(
                        dataclasses.replace(agent.cfg, num_envs=len(tests), replay_size=1), task, low_cfg, low,
                        grg=agent.grg, high=agent.high, low_inputs=low_inputs)
                return success_rate(grg_agent.evaluate_grg_search(held[1], tests, seed=seed, epsilon=0.0))

            seed_everything(cfg.seed)  # the agent as `train_grg_search` builds it, before its first episode
            points = {0: rate(grg_agent.GRGSearchAgent(cfg, task, low_cfg, low, low_inputs=low_inputs))}
            shown = [0]

            def test_now(agent: grg_agent.GRGSearchAgent, ended: int) -> None:
                bar.update(ended - shown[0])
                shown[0] = ended
                due = [k for k in range(s.every, ended + 1, s.every) if k not in points]
                if due:  # a multiple of `every` passed (one test, where a pass ended episodes past two)
                    points.update(dict.fromkeys(due, rate(agent)))
                    made.update(dict.fromkeys(due, (agent.learner.updates, int(agent.grg.runs.sum()))))

            grg_agent.train_grg_search(cfg, task, low_cfg, low, low_inputs=low_inputs, quiet=True,
                                       on_episodes=test_now)
            success[seed] = np.array([points[int(v)] for v in x])
            updates[str(seed)] = [made[int(v)][0] for v in x]
            options[str(seed)] = [made[int(v)][1] for v in x]
            env = task.env(len(tests))
            try:
                random[seed] = success_rate(evaluate(RandomPolicy(NUM_ACTIONS, seed=seed), env, len(tests), seed=seed,
                                                     tasks=tests, progress=False).records)
            finally:
                env.close()
    houses = [t.house.name for t in task.tasks]
    return LiveCurves("HRL-GRG (its high level and GRG; the approach low level pre-trained)", x, success, random,
                      size, time.perf_counter() - start, x_label="training episodes",
                      y_label=f"success within {s.cap} steps",
                      note=(f"a point: the agent now, its high level greedy, on {len(tests)} fixed starts in "
                            f"{len(houses)} training room{'s' if len(houses) != 1 else ''} ({s.tests} per room), "
                            f"tested before training and each time {s.every} more episodes have ended"),
                      meta={"sizes": asdict(s), "rooms": houses, "tests": len(tests), "updates": updates,
                            "grg_options": options, "targets": sorted({c for t in task.tasks for c in t.targets})})
