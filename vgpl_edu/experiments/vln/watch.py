"""Notebook 05's "Watch it learn": the follower (Eq. 6.2-6.4) trained now in one small house, over a few
quick seeds, tested on fixed held-out routes of the house, beside Table 6.1's random walk on the same
routes (`watch_it_learn`; `vgpl_edu.utils.learning_curves`)."""
from __future__ import annotations

import functools
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
from tqdm.auto import tqdm

from ...agents import vln as agent_module
from ...agents.vln import VLNAgent, VLNConfig, evaluate_routes, summarize
from ...envs import vln as world, vln_data
from ...envs.vln_routes import Route, sample_routes
from ...utils import TorchThreads
from ...utils.learning_curves import LiveCurves, WatchSizes, watch_start
from .models import TEST_SEED, _sampler, episode_batch, episodes
from .tables import run_baseline

__all__ = ["WATCH_HOUSE", "WATCH_HELD_OUT", "WATCH_SEED", "WatchSize", "watch_routes", "watch_it_learn"]

WATCH_HOUSE = vln_data.VLN_SEED_BASE  # the first training house of every budget's data (9000)
WATCH_HELD_OUT = 48
"""held-out routes: the first routes drawn in the house, the same at every size, never trained on"""
WATCH_SEED = 6101  # the routes' draws (instructions, start headings); no other experiment uses it


@dataclass(frozen=True)
class WatchSize(WatchSizes):
    """How the follower of "Watch it learn" trains at one size (`watch_it_learn`; `WatchSize.at(size)`, a budget
    name or "test")."""

    updates: int
    """teacher-forcing updates (batches) per training seed"""
    batch: int
    """episodes per batch"""
    every: int
    """updates between two tests on the held-out routes (and one test before the first update)"""
    routes: int
    """training routes in the house, one instruction each (drawn after the held-out ones)"""
    lr: float = 5e-3
    """Adam's learning rate"""
    hidden: int = 64
    """LSTM size (the word embedding has half of it): smaller than Table 6.1's 128, to train in seconds"""

    SIZES = {
        "smoke": dict(updates=2, batch=4, every=2, routes=50),
        "test": dict(updates=60, batch=16, every=10, routes=600),
        "lesson": dict(updates=300, batch=16, every=15, routes=2000),
    }

    def __post_init__(self) -> None:
        if min(self.updates, self.batch, self.every, self.routes) < 1 or self.updates % self.every:
            raise ValueError(f"updates, batch, every and routes must be positive, and updates a multiple of every; "
                             f"got {self}")


@functools.lru_cache(maxsize=4)
def watch_routes(routes: int) -> tuple[tuple[Route, ...], tuple[Route, ...]]:
    """(training routes, held-out routes) of the watch's house: `WATCH_HELD_OUT` + `routes` distinct
    shortest paths of 4 to 7 hops with one instruction each, the held-out ones drawn first (so that
    they are the same whatever `routes` is)."""
    graph = world.nav_graph(WATCH_HOUSE)
    drawn = sample_routes(graph, WATCH_HOUSE, WATCH_HELD_OUT + routes, np.random.default_rng([WATCH_SEED, WATCH_HOUSE]),
                          instructions=1)
    return tuple(drawn[WATCH_HELD_OUT:]), tuple(drawn[:WATCH_HELD_OUT])


@TorchThreads(1)
def watch_it_learn(size: str = "lesson", seeds: Sequence[int] = (1, 2, 3), progress: bool | None = None) -> LiveCurves:
    """The follower (Eq. 6.2-6.4) learning to follow instructions in one small house, live: per training
    seed, `WatchSize.updates` batches of teacher forcing (`agents.vln.train`, the trainer of Table 6.1,
    with a smaller network), and its greedy success on the fixed held-out routes of the house before the
    first update and every `every` updates (`agents.vln.train`'s `on_update`, which changes no trained
    number). Beside it, the random walk of Table 6.1 on the same routes (one level per seed). size: a
    budget name or "test" (`WatchSize.at`); progress: one bar over every seed's updates (None: unless
    `is_quiet(size)`; "test" is quiet)."""
    w = WatchSize.at(size)
    seeds, show = watch_start(size, seeds, progress)
    if progress is None and size == "test":
        show = False  # the size of tests/test_watch_it_learn.py: quiet whatever the budget
    train_routes, held = watch_routes(w.routes)
    vocab = vln_data.load_vocab("lesson")
    hops = int(round(np.mean([len(r.path) - 1 for r in train_routes])))  # the random walk's length
    bar = tqdm(total=len(seeds) * w.updates, desc=f"follower, {len(seeds)} seeds", disable=not show)
    success, random = {}, {}
    start, cpu = time.perf_counter(), time.process_time()
    for seed in seeds:
        cfg = VLNConfig(model="follower", embedding=w.hidden // 2, hidden=w.hidden, teacher_iterations=w.updates,
                        student_iterations=0, batch=w.batch, lr=w.lr, seed=seed)
        points = []

        def look(updates: int, agent: VLNAgent) -> None:
            if updates:
                bar.update(1)
            if updates % w.every == 0:
                points.append(summarize(evaluate_routes(agent, episode_batch(episodes(held), vocab)))["SR"])

        agent_module.train(cfg, _sampler(list(train_routes), vocab, w.batch), len(vocab),
                           world.FEATURE_DIM + world.ANGLE_DIM, quiet=True, on_update=look)
        success[seed] = points
        walk = run_baseline("random walk", episode_batch(episodes(held), vocab), hops, TEST_SEED + seed)
        random[seed] = summarize(walk)["SR"]
    bar.close()
    return LiveCurves(
        "the follower (Eq. 6.2-6.4)", np.arange(0, w.updates + 1, w.every), success, random, size,
        time.perf_counter() - start, x_label="teacher-forcing updates", y_label="success rate on held-out routes",
        note=(f"each point: its greedy success on the same {len(held)} held-out routes of house {WATCH_HOUSE}, "
              f"never trained on, tested every {w.every} updates of {w.batch} training episodes"),
        meta={"size": asdict(w), "house": WATCH_HOUSE, "held_out": len(held), "train_routes": len(train_routes),
              "random_walk_hops": hops, "cpu_seconds": time.process_time() - cpu})
