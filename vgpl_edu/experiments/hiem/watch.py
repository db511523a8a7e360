"""Chapter 3's "Watch it learn": HIEM (section 3.3, `agents.hiem.train_hiem`, on a proxy pre-trained by
`agents.hiem_proxy.train_proxy`) trained now on a small search task, over a few quick seeds, beside Random
on the same tests (`vgpl_edu.utils.learning_curves`).

The task is small so that the curve rises within a notebook cell: the probes' bedroom (`WATCH_HOUSE`,
`generate_house(4, room_types=("bedroom",))`: 96 poses, 3 searchable targets, each a few steps from a
random start), every searchable category a target, random starts and a short episode cap
(`WatchSize.max_steps`). The agent is HIEM itself, the same code as Table 3.1's, with smaller sizes:
8 envs, a shorter replay warm-up, more frequent target-network copies, and alpha falling from 1 to 0
over the first episodes (`WatchSize`).

A point of the curve is the current policy tested on a fixed list of (target, start) pairs (the same
at every point and for Random): its success rate, every choice epsilon-greedy with the chapter's test
epsilon (`TEST_EPSILON`) and alpha = 0, HIEM's own high and low levels acting without the proxy (as
Table 3.1 tests HIEM once its alpha has reached 0). It is not the training episodes' success,
whose first points count only the short episodes that ended first (`utils.training`). The first point
comes after the first vector step, before any update. The test runs on copies of the networks, with
its own env and random streams, between two steps of the training (`train_hiem`'s `on_step`), so the
training computes what it computes without it.
"""
from __future__ import annotations

import copy
import functools
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
from tqdm.auto import tqdm

from ...agents.baselines import RandomPolicy
from ...agents.common import NUM_ACTIONS, TrainConfig
from ...agents.hiem import HIEMConfig, HIEMPolicy, train_hiem
from ...agents.hiem_proxy import train_proxy
from ...agents.search import SearchTask
from ...evaluation import evaluate
from ...utils import TorchThreads
from ...utils.learning_curves import LiveCurves, WatchSizes, watch_start
from ...world.generate import generate_house
from .tasks import TEST_EPSILON, TEST_SEED

__all__ = ["WATCH_HOUSE", "WatchSize", "watch_task", "watch_it_learn"]

WATCH_HOUSE = 4
"""`generate_house(4, room_types=("bedroom",))`: one small bedroom (the probes' house, `probes.PROBE_HOUSE`)"""


@dataclass(frozen=True)
class WatchSize(WatchSizes):
    """How much the "Watch it learn" HIEM trains and tests at a size (a budget name, or "test")."""

    steps: int
    """atomic steps of HIEM's training per seed (all envs together)"""
    proxy_steps: int
    """atomic steps of the proxy's pre-training per seed (it is frozen afterwards, as in Table 3.1)"""
    points: int
    """tests of the policy along the training (the curve's points), every steps / points steps"""
    tests: int
    """fixed (target, start) test pairs, each target in turn (`SearchTask.test_tasks`)"""
    max_steps: int = 20
    """an episode's cap in atomic steps (training and tests)"""
    num_envs: int = 8
    """envs stepped side by side"""
    learning_starts: int = 200
    """transitions in the replay before the first update"""
    target_update: int = 50
    """updates between target-network copies"""
    alpha_decay_episodes: int = 20
    """alpha falls from 1 to 0 over these training episodes (`HIEMConfig`)"""
    alpha_delay_episodes: int = 2
    """episodes before alpha falls"""

    SIZES = {
        "smoke": dict(steps=256, proxy_steps=128, points=2, tests=6),
        "test": dict(steps=1_920, proxy_steps=800, points=20, tests=24),
        "lesson": dict(steps=9_600, proxy_steps=3_200, points=24, tests=48),
    }

    def __post_init__(self) -> None:
        if self.steps % (self.points * self.num_envs):
            raise ValueError(f"steps ({self.steps}) must be a multiple of points x num_envs "
                             f"({self.points} x {self.num_envs}): a test falls between two vector steps")

    @property
    def every(self) -> int:
        """atomic steps between two tests of the policy"""
        return self.steps // self.points


    def train_config(self, steps: int, seed: int) -> TrainConfig:
        """A training of `steps` atomic steps with these sizes (the chapter's `TrainConfig` otherwise)."""
        return TrainConfig(steps=steps, num_envs=self.num_envs, seed=seed, learning_starts=self.learning_starts,
                           target_update=self.target_update)


@functools.lru_cache(maxsize=4)
def watch_task(max_steps: int = WatchSize.max_steps) -> SearchTask:
    """The watched search task: the bedroom, every searchable category a target, random starts."""
    house = generate_house(WATCH_HOUSE, room_types=("bedroom",))
    return SearchTask(house, tuple(SearchTask(house, tuple(house.categories)).context.searchable), max_steps)


@TorchThreads(1)
def watch_it_learn(size: str = "lesson", seeds: Sequence[int] = (1, 2, 3), progress: bool | None = None) -> LiveCurves:
    """Train HIEM on the watched task once per seed (`WatchSize.at(size)`: first its proxy, then HIEM),
    testing the policy `points` times along the training, and return its curves beside Random on the
    same tests. progress: one bar over every seed's training steps (None: a bar unless `is_quiet(size)`,
    i.e. at smoke)."""
    s = WatchSize.at(size)
    seeds, show = watch_start(size, seeds, progress)
    start, cpu = time.perf_counter(), time.process_time()
    task = watch_task(s.max_steps)
    tests = task.test_tasks(s.tests, TEST_SEED)
    env = task.env(len(tests))
    cfg = HIEMConfig(alpha_decay_episodes=s.alpha_decay_episodes, alpha_delay_episodes=s.alpha_delay_episodes)
    x = np.array([s.num_envs] + [k * s.every for k in range(1, s.points + 1)])
    success, random, episodes = {}, {}, {}
    per_seed = s.proxy_steps + s.steps
    with tqdm(total=per_seed * len(seeds), desc=f"watch it learn ({size})", unit="step", disable=not show,
              mininterval=1.0) as bar:
        for seed in seeds:
            bar.set_postfix_str(f"seed {seed}: proxy")
            proxy, _ = train_proxy(task, s.train_config(s.proxy_steps, seed), quiet=True)
            bar.update(s.proxy_steps)
            bar.set_postfix_str(f"seed {seed}: HIEM")
            points: list[float] = []

            def test_now(steps: int, nets: dict, _alpha: float) -> None:
                bar.update(s.num_envs)
                if steps in x:  # the networks as they are now, copied: the training's own stay untouched;
                    # alpha 0: the policy HIEM learns (pi_h with pi_l), without the proxy
                    high, low = copy.deepcopy(nets["high"]), copy.deepcopy(nets.get("low"))
                    policy = HIEMPolicy(task, cfg, high, low, proxy, alpha=0.0, epsilon=TEST_EPSILON, seed=seed)
                    tested = evaluate(policy, env, len(tests), seed=seed, tasks=tests, progress=False)
                    points.append(tested.summary()["SR"])

            _, record = train_hiem(task, cfg, s.train_config(s.steps, seed), proxy, quiet=True, on_step=test_now)
            success[seed], episodes[seed] = np.array(points), record["episodes"]
            walk = evaluate(RandomPolicy(NUM_ACTIONS, seed=seed), env, len(tests), seed=seed, tasks=tests,
                            progress=False)
            random[seed] = walk.summary()["SR"]
    env.close()
    ctx = task.context
    return LiveCurves("HIEM", x, success, random, size, time.perf_counter() - start, x_label="training steps",
                      y_label="success rate on the fixed tests",
                      note=(f"a point: the policy now on {len(tests)} fixed (target, start) pairs in a bedroom of "
                            f"{len(ctx.lattice)} poses, targets {', '.join(task.targets)}, at most {s.max_steps} "
                            f"steps, epsilon {TEST_EPSILON}, alpha 0: HIEM's own low level acts"),
                      meta={"sizes": asdict(s), "house": task.house.name, "episodes": episodes,
                            "cpu_seconds": round(time.process_time() - cpu, 1)})
