"""Chapter 5.4.2's models: each method's config at a budget, its cache name and key, its training (the
low level first: HRL and HRL-GRG stand on chapter 4's approach policy), and a trained method acting on a
test task (`policy_on`). Models lie in `CHAPTER`'s cache (data/checkpoints/grg_search/<budget>/) and
ship to data/models/grg_search/<budget>/."""
from __future__ import annotations

import dataclasses
import functools
from collections.abc import Iterable, Sequence

import torch

from ...agents import flat, gaple, scene_priors
from ...agents import grg_search as grg_agent
from ...agents.baselines import RandomPolicy
from ...agents.common import TrainConfig
from ...agents.gaple import ApproachConfig
from ...agents.grg_search import GRGSearchConfig
from ...agents.search import FlatPolicy
from ...budget import is_quiet
from ...graphs.grg import GoalsRelationalGraph
from ...utils import TorchThreads
from ...utils.checkpoint import CacheEntry
from ...utils.training import training_success
from ..base import Chapter
from .methods import EMBEDDINGS, HIERARCHICAL, corpus, flat_net
from .probes import family
from .tasks import SETTINGS, RoomScale, limits, setting_task

CHAPTER = Chapter("grg_search")


def low_config(setting: str, budget: str, seed: int) -> ApproachConfig:
    s = RoomScale.at(budget)
    lim = limits(setting)
    return ApproachConfig(size=lim["size"], hidden=lim["low_hidden"], total_steps=s.low_steps, num_envs=s.num_envs,
                          seed=seed)


def hier_config(method: str, setting: str, budget: str, seed: int) -> GRGSearchConfig:
    s = RoomScale.at(budget)
    half = max(1, s.hier_episodes // 2)
    return GRGSearchConfig(method=HIERARCHICAL[method], episodes=s.hier_episodes, num_envs=s.num_envs,
                           max_low_steps=limits(setting, budget)["max_low_steps"], curriculum_episodes=half,
                           eps_episodes=half,
                           learning_starts=min(200, 4 * s.num_envs), seed=seed)


def flat_config(budget: str, seed: int) -> TrainConfig:
    s = RoomScale.at(budget)
    return TrainConfig(steps=s.flat_steps, num_envs=s.num_envs, seed=seed,
                       learning_starts=min(1_000, max(64, s.flat_steps // 4)))


def model_key(method: str, setting: str, budget: str, seed: int) -> tuple[str, dict]:
    """A model's cache name and config: what it trains on and with."""
    task = setting_task(SETTINGS[setting]["train"], budget)
    cfg = {"setting": setting, "houses": [t.house.name for t in task.tasks],
           "targets": [list(t.targets) for t in task.tasks],
           "size": task.size, "max_steps": task.max_steps}
    if method == "low":
        cfg["approach"] = dataclasses.asdict(low_config(setting, budget, seed))
    elif method in HIERARCHICAL:
        cfg["grg"] = dataclasses.asdict(hier_config(method, setting, budget, seed))
        cfg["low"] = model_key("low", setting, budget, seed)[1]
    else:
        cfg["train"] = dataclasses.asdict(flat_config(budget, seed))
        if method == "SCENE PRIORS":
            cfg["corpus"], cfg["embeddings"] = dataclasses.asdict(scene_priors.CorpusConfig()), EMBEDDINGS
    return model_name(method, setting, seed), cfg


def model_name(method: str, setting: str, seed: int) -> str:
    """A model's file name in the cache and under data/models/grg_search/: "rooms-SCENE_PRIORS-seed5"."""
    return f"{setting}-{method.replace(' ', '_')}-seed{seed}"


def final_training_success(method: str, setting: str, seed: int, budget: str = "paper", share: float = 0.1) -> float:
    """The success rate over the last `share` of a shipped model's training (its per-episode successes,
    or the points of its learning curve for SCENE PRIORS, DQN and A2C): did the method learn at this budget?"""
    path = CHAPTER.shipped_file(budget, model_name(method, setting, seed))
    if not path.exists():
        raise FileNotFoundError(f"no shipped {budget} model {path.name} "
                                f"(ship it: reproduce <table> --budget {budget} --ship)")
    return training_success(torch.load(path, weights_only=True)["extra"], share)[1]


def model_entry(method: str, setting: str, budget: str, seed: int) -> CacheEntry:
    """The cached model of (method, setting, training seed), trained on the first call."""
    name, cfg = model_key(method, setting, budget, seed)
    train_spec = SETTINGS[setting]["train"]
    task = setting_task(train_spec, budget)
    low = low_net(setting, budget, seed) if method in HIERARCHICAL else None

    @TorchThreads(1)
    def train():
        if method == "low":
            lc = low_config(setting, budget, seed)
            net, record = gaple.train_approach(lc, low_inputs(train_spec, setting, budget), quiet=is_quiet(budget))
            return {"net": net}, record
        if method in HIERARCHICAL:
            agent, episodes = grg_agent.train_grg_search(hier_config(method, setting, budget, seed), task,
                                                         low_config(setting, budget, seed), low, desc=method,
                                                         low_inputs=low_inputs(train_spec, setting, budget))
            nets = {} if agent.high is None else {"high": agent.high}
            return nets, {"grg": agent.grg.state_dict(), "success": [bool(r.success) for r in episodes]}
        if method == "SCENE PRIORS":
            return scene_priors.train_scene_priors(task, flat_config(budget, seed), *corpus())
        net = flat_net(method, task)
        trainer = flat.train_dqn if method == "DQN" else flat.train_a2c
        _, record = trainer(task, flat_config(budget, seed), desc=method, net=net)
        return {"net": net.net}, record

    return CHAPTER.model_cache(budget).get_or_train(name, cfg, family(method), train, seed=seed)


@functools.lru_cache(maxsize=8)
def low_inputs(spec: tuple, setting: str, budget: str):
    """The low level's tables (`agents.grg_search.low_tables`) on a `SETTINGS` task, built once per process."""
    return grg_agent.low_tables(setting_task(spec, budget), low_config(setting, budget, 0))


def low_net(setting: str, budget: str, seed: int):
    entry = model_entry("low", setting, budget, seed)
    return entry.load_into(gaple.build_net(low_config(setting, budget, seed)), "net")


# ---------------------------------------------------------------- training what a run needs
def train_job(method: str, setting: str, budget: str, seed: int) -> None:
    """Train one model into the cache, or find it there (an executor's job)."""
    model_entry(method, setting, budget, seed)


def learned(methods: Iterable[str]) -> list[str]:
    """The models `methods` need, the low levels first (each hierarchical method stands on one)."""
    methods = list(methods)
    return (["low"] if any(m in HIERARCHICAL for m in methods) else []) + [m for m in methods if m != "Random"]


def train_missing(methods, settings, budget: str, seeds: Sequence[int], options=None) -> int:
    """Train what the cache lacks on `options`' executor: the low levels, then the methods' models."""
    cache = CHAPTER.model_cache(budget)
    keys = learned(methods)
    count = 0
    for group, desc in ((keys[:1] if keys[:1] == ["low"] else [], "low-level pre-trainings"),
                        ([k for k in keys if k != "low"], "trainings")):
        jobs = [(m, st, budget, s) for st in settings for s in seeds for m in group
                if cache.lookup(*model_key(m, st, budget, s), family(m)) is None]
        CHAPTER.run_jobs(train_job, jobs, desc, options)
        count += len(jobs)
    return count


def policy_on(method: str, setting: str, spec: tuple, budget: str, seed: int):
    """A trained method acting on another task of its setting (`SETTINGS` spec): a policy for
    `evaluate`, or (HRL, HRL-GRG) the agent for `evaluate_grg_search`."""
    task = setting_task(spec, budget)
    if method == "Random":
        return RandomPolicy(gaple.NUM_ACTIONS, seed=seed)
    entry = model_entry(method, setting, budget, seed)
    if method in HIERARCHICAL:
        cfg = hier_config(method, setting, budget, seed)
        high = grg_agent.build_high(cfg, task)
        if high is not None:
            entry.load_into(high, "high")
        grg = GoalsRelationalGraph.from_state_dict(entry.extra["grg"])
        return grg_agent.GRGSearchAgent(cfg, task, low_config(setting, budget, seed), low_net(setting, budget, seed),
                                        grg=grg, high=high, low_inputs=low_inputs(spec, setting, budget))
    if method == "SCENE PRIORS":
        graph, emb = corpus()
        net = scene_priors.ScenePriorsNet(graph, emb, gaple.NUM_ACTIONS, size=task.size)
        return scene_priors.scene_priors_policy(task, entry.load_into(net, "net"), seed=seed)
    wrapped = flat_net(method, task)
    entry.load_into(wrapped.net, "net")
    return FlatPolicy(task, wrapped.eval(), epsilon=0.05, seed=seed)
