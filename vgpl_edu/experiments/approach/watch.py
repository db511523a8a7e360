"""Chapter 4's "Watch it learn": GAPLE's network and training (section 4.3.3, `agents.gaple`) trained now
on a small approach task, over a few quick seeds, beside a) random on the same tests
(`vgpl_edu.utils.learning_curves`).

The task is `tests/test_gaple.py`'s: one generated living room (`ROOM_SEED`, a single room of 1,816 poses)
and three of its objects as the trained targets, every episode starting where its target is in view.
The inputs are the camera's true segmentation and depth, i.e. method c) (`METHOD_CONFIG["c"]`), so that no
segmentation network has to predict the room's views first; the config is the chapter's
(`ApproachConfig`: 16 envs, 10-step returns, RMSProp at 7e-4, a 200-step training cap), with a smaller
training length.

A point of the curve is the current policy tested on fixed starts (`WatchSize.starts` per target,
drawn among the poses where it is in view and at most `NEAR` steps from a goal; the same list at every
point and for Random): its success
within 5x the minimal steps (Figure 4.6's widest window), actions sampled from a seeded generator as
the chapter's tests do (`ApproachPolicy`). The first point is the untrained network. Testing happens
between updates (`train_approach`'s `after_update`) and changes nothing the training computes.
"""
from __future__ import annotations

import functools
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
from torch import nn
from tqdm.auto import tqdm

from ...agents.baselines import RandomPolicy
from ...agents.gaple import NUM_ACTIONS, ApproachConfig, ApproachPolicy, ApproachTables, HouseViews, train_approach
from ...envs.context import WorldContext
from ...evaluation import evaluate, success_within
from ...utils import TorchThreads
from ...utils.learning_curves import LiveCurves, WatchSizes, watch_start
from ...world.camera import CameraConfig
from ...world.generate import generate_house
from ...world.physics import MotionConfig
from .tasks import KS, METHOD_CONFIG, METHOD_NAMES, TEST_SEED

__all__ = ["WatchSize", "ROOM_SEED", "WATCH_TARGETS", "NEW_TARGETS", "WATCH_METHOD", "NEAR", "watch_room",
           "watch_tests", "watch_it_learn"]

ROOM_SEED = 2
"""`generate_house(2, preset="single_room", room_types=("living_room",))`: the watched room"""
WATCH_TARGETS = ("tv", "sofa", "houseplant")
"""the trained targets (three of the room's six objects)"""
NEW_TARGETS = ("coffee_table", "floor_lamp", "bookshelf")
"""the room's other three objects, never trained on: the trained policy is tested on them at the end
(setting 1's question, new objects in the same environment, asked live)"""
WATCH_METHOD = "c"
"""the watched method: GAPLE's network on the camera's true segmentation and depth"""
K = max(KS)
"""a test succeeds within K x its minimal steps (Figure 4.6's widest window)"""
NEAR = 10
"""the tests start at most this many steps from a goal (about half of the poses where the target is in view)"""


@dataclass(frozen=True)
class WatchSize(WatchSizes):
    """How much the "Watch it learn" cell trains and tests at a size (a budget name, or "test")."""

    steps: int
    """environment steps of training per seed (all 16 envs together)"""
    every: int
    """the policy is tested every this many environment steps (and once before training)"""
    starts: int
    """fixed test starts per target"""
    near: int = NEAR
    """the test starts are at most this many steps from a goal (a test that fails runs K times that)"""

    SIZES = {
        "smoke": dict(steps=800, every=800, starts=1),
        "test": dict(steps=12_800, every=1_600, starts=10),
        "lesson": dict(steps=64_000, every=3_200, starts=20),
    }

    def __post_init__(self) -> None:
        update = ApproachConfig.num_envs * ApproachConfig.n_steps  # the steps of one update
        if self.every % update or self.steps % self.every:
            raise ValueError(f"every must be a multiple of an update's {update} steps and steps of every; got "
                             f"{self.every} and {self.steps}")



@functools.lru_cache(maxsize=1)
def watch_room() -> WorldContext:
    """The watched room's world context (its lattice and the camera's images at every pose)."""
    house = generate_house(ROOM_SEED, preset="single_room", room_types=("living_room",))
    return WorldContext.get(house, "nav6", MotionConfig(), CameraConfig())


def watch_tests(ctx: WorldContext, targets: Sequence[str], starts: int, near: int | None = None) -> list[dict]:
    """The fixed test list: `starts` poses per target where it is in view and, where `near` is given,
    at most `near` steps from a goal (drawn with `TEST_SEED`)."""
    rng = np.random.default_rng([TEST_SEED, ROOM_SEED])
    tests = []
    for t in targets:
        poses = ctx.start_poses(t, "visible")
        if near is not None:
            poses = poses[ctx.goals(t)[2][poses] <= near]
        tests += [{"house": 0, "target": t, "start": int(p)} for p in rng.choice(poses, starts)]
    return tests


class _Tests:
    """A fixed test list on the room's tables of some targets, and its env (capped at K x the longest
    minimal steps: a test past K x its own has failed already)."""

    def __init__(self, ctx: WorldContext, targets: Sequence[str], s: WatchSize) -> None:
        self.tables = ApproachTables(ApproachConfig(**METHOD_CONFIG[WATCH_METHOD]), [HouseViews(ctx, tuple(targets))])
        self.tests = watch_tests(ctx, targets, s.starts, s.near)
        self.minimal = np.array([ctx.goals(t["target"])[2][t["start"]] for t in self.tests])
        self.env = self.tables.env(len(self.tests), max_steps=int(K * self.minimal.max()))

    def rate(self, policy, seed: int) -> float:
        """The policy's success within K x the minimal steps on the list."""
        result = evaluate(policy, self.env, len(self.tests), seed=seed, tasks=self.tests, progress=False)
        return float(success_within(result.records, K))

    def policy(self, net: nn.Module, seed: int) -> ApproachPolicy:
        return ApproachPolicy(self.tables, net, seed=seed)


@TorchThreads(1)
def watch_it_learn(size: str = "lesson", seeds: Sequence[int] = (1, 2, 3), progress: bool | None = None) -> LiveCurves:
    """Train GAPLE (method c)) on the watched room once per seed (`WatchSize.at(size)`), testing the
    policy every `every` steps, and return its curves beside a) random on the same tests; `meta["new"]`
    holds each seed's trained policy and Random on the room's three other objects (`NEW_TARGETS`).
    progress: one bar over every seed's training steps (None: a bar unless `is_quiet(size)`, at smoke)."""
    s = WatchSize.at(size)
    seeds, show = watch_start(size, seeds, progress)
    start = time.perf_counter()
    ctx = watch_room()
    trained, other = _Tests(ctx, WATCH_TARGETS, s), _Tests(ctx, NEW_TARGETS, s)  # the same lists for every seed
    x = np.arange(0, s.steps + 1, s.every)
    success, random, new = {}, {}, {"success": {}, "random": {}}
    with tqdm(total=s.steps * len(seeds), desc=f"watch it learn ({size})", unit="step", disable=not show,
              mininterval=1.0) as bar:
        for seed in seeds:
            bar.set_postfix_str(f"seed {seed}")
            cfg = ApproachConfig(**METHOD_CONFIG[WATCH_METHOD], total_steps=s.steps, seed=seed)
            points: dict[int, float] = {}

            def test_now(net: nn.Module, steps: int) -> None:
                if steps:
                    bar.update(cfg.num_envs * cfg.n_steps)  # one update's steps
                if steps % s.every == 0:
                    points[steps] = trained.rate(trained.policy(net, seed), seed)
                    net.train()  # ApproachPolicy set eval mode (no dropout or batch norm: it computes the same)

            net, _ = train_approach(cfg, trained.tables, quiet=True, desc=f"watch seed {seed}", after_update=test_now)
            success[seed] = np.array([points[int(v)] for v in x])
            random[seed] = trained.rate(RandomPolicy(NUM_ACTIONS, seed=seed), seed)
            new["success"][str(seed)] = other.rate(other.policy(net, seed), seed)
            new["random"][str(seed)] = other.rate(RandomPolicy(NUM_ACTIONS, seed=seed), seed)
    for t in (trained, other):
        t.env.close()
    minimal = trained.minimal
    return LiveCurves(f"GAPLE, {METHOD_NAMES[WATCH_METHOD]}", x, success, random, size, time.perf_counter() - start,
                      x_label="environment steps", y_label=f"success within {K}x the minimal steps",
                      note=(f"a point: the policy now on {len(minimal)} fixed starts in a room of {len(ctx.lattice):,} "
                            f"poses, {s.starts} per target ({', '.join(WATCH_TARGETS)}), at most {s.near} steps from a "
                            f"goal ({minimal.mean():.1f} on average), tested every {s.every:,} steps"),
                      meta={"sizes": asdict(s), "room_seed": ROOM_SEED, "targets": list(WATCH_TARGETS),
                            "method": WATCH_METHOD, "minimal_steps": minimal.tolist(),
                            "new": {"targets": list(NEW_TARGETS), **new}})
