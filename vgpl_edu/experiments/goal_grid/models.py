"""The chapter's models: their configs at a budget, their cache names and keys, and the model cache
(`CHAPTER.model_cache`): every learned method trains once per training seed, on its seed's
pre-trained low level (the low level's config is part of its key), so the three tables share the
low level, DQN and HRL-GRG."""
from __future__ import annotations

import dataclasses
from collections.abc import Sequence

from ...agents import dqn
from ...agents.dqn import DQNConfig, check_variant
from ...agents.hrl_grg import HierarchicalAgent, HRLConfig
from ...agents.nets import QNetwork
from ...envs.goal_grid import NUM_ACTIONS
from ...utils.checkpoint import CacheEntry
from ...world.gridworld import NUM_GOALS
from .probes import family, flat_training, hierarchical_training, low_level_training
from .tasks import CHAPTER, METHOD_KEYS, METHOD_NAMES, GridScale, first_seed


# ---------------------------------------------------------------- the runs and their configs
def low_level_config(scale: GridScale, seed: int) -> DQNConfig:
    """The low level's pre-training: reach a goal in view, from at most 3 cells away, 20 steps.

    gamma 0.9 for this short task: with 0.99 the action gaps (about 2% of Q) were not resolved
    at our budget (greedy success 0.34 vs 0.76 with 0.9, 3,000 episodes)."""
    return DQNConfig(variant="dqn", episodes=scale.low_episodes, eps_episodes=_schedule(scale, scale.low_episodes, 3),
                     gamma=0.9, update_every=2, max_steps=20, start_radius=3, num_envs=scale.num_envs, seed=seed)


def _schedule(scale: GridScale, episodes: int, share: int) -> int:
    """The epsilon-anneal or curriculum length: the scale's `schedule_episodes`, else episodes // share."""
    return episodes // share if scale.schedule_episodes is None else min(scale.schedule_episodes, episodes)


def flat_config(variant: str, scale: GridScale, seed: int) -> DQNConfig:
    """DQN / DQN_ONEHOT / DQN_FULL on the whole task with the curriculum (init: the low level)."""
    n = scale.flat_episodes
    return DQNConfig(variant=variant, episodes=n, eps_episodes=_schedule(scale, n, 3),
                     curriculum_episodes=_schedule(scale, n, 2), update_every=8, num_envs=scale.num_envs, seed=seed)


def hierarchical_config(method: str, scale: GridScale, seed: int) -> HRLConfig:
    """H-DQN, HRL-GRG or an ablation with the curriculum, on the frozen low level."""
    n = scale.hier_episodes
    return HRLConfig(method=method, episodes=n, eps_episodes=_schedule(scale, n, 3),
                     curriculum_episodes=_schedule(scale, n, 2), update_every=4, num_envs=scale.num_envs, seed=seed)


def checkpoint_name(key: str, seed: int) -> str:
    """The cache name of a method's model for a training seed: "dqn-seed1", "relation-ablation-seed5"..."""
    return key.lstrip("-") + ("-ablation" if key.startswith("-") else "") + f"-seed{seed}"


def _key(cfg, scale: GridScale) -> dict:
    """The cache config of a model built on the low level: its own config and its seed's low level's."""
    return {"run": dataclasses.asdict(cfg), "low_level": dataclasses.asdict(low_level_config(scale, cfg.seed))}


def cache_key(key: str, budget: str, seed: int) -> tuple[str, DQNConfig | HRLConfig, object]:
    """A model's (cache name, run config, cache config): "low_level", a flat variant or a
    hierarchical method, for one training seed."""
    scale = GridScale.at(budget)
    if key == "low_level":
        cfg = low_level_config(scale, seed)
        return f"low_level-seed{seed}", cfg, cfg
    cfg = flat_config(key, scale, seed) if key in dqn.VARIANTS else hierarchical_config(key, scale, seed)
    return checkpoint_name(key, seed), cfg, _key(cfg, scale)


# ---------------------------------------------------------------- the model cache
def low_level_entry(budget: str, seed: int | None = None) -> CacheEntry:
    """A training seed's pre-trained low level (trained on the first call, then read back)."""
    name, cfg, _ = cache_key("low_level", budget, first_seed(budget, seed))
    return CHAPTER.model_cache(budget).get_or_train(name, cfg, family("low_level"),
                                                    lambda: low_level_training(cfg, "low level"), seed=cfg.seed)


def low_level(budget: str, seed: int | None = None) -> QNetwork:
    return low_level_entry(budget, seed).load_into(QNetwork(2, NUM_ACTIONS), "net")


def _built_on_low_level(key: str, budget: str, seed: int | None) -> CacheEntry:
    """A flat variant's or a hierarchical method's model of a training seed (the budget's first by
    default), trained on that seed's low level where the cache lacks it."""
    name, cfg, config = cache_key(key, budget, first_seed(budget, seed))
    low = low_level(budget, cfg.seed)  # first, so that the low level's training is not timed as this model's
    training = flat_training if key in dqn.VARIANTS else hierarchical_training
    return CHAPTER.model_cache(budget).get_or_train(name, config, family(key),
                                                    lambda: training(cfg, low, METHOD_NAMES[key]), seed=cfg.seed)


def flat_dqn_entry(variant: str, budget: str, seed: int | None = None) -> CacheEntry:
    """A flat DQN variant's model of a training seed, as the cache holds it (`flat_dqn` loads it)."""
    return _built_on_low_level(variant, budget, seed)


def flat_dqn(variant: str, budget: str, seed: int | None = None) -> QNetwork:
    """DQN / DQN_ONEHOT / DQN_FULL on the whole task, initialised from its seed's low level."""
    channels, onehot = check_variant(variant)
    net = QNetwork(len(channels), NUM_ACTIONS, NUM_GOALS if onehot else 0)
    return flat_dqn_entry(variant, budget, seed).load_into(net, "net")


def hierarchical_entry(method: str, budget: str, seed: int | None = None) -> CacheEntry:
    """A hierarchical method's model of a training seed, as the cache holds it (`hierarchical` loads it)."""
    return _built_on_low_level(method, budget, seed)


def hierarchical(method: str, budget: str, seed: int | None = None) -> HierarchicalAgent:
    """H-DQN, HRL-GRG or an ablation of a training seed, on top of that seed's pre-trained low level."""
    seed = first_seed(budget, seed)
    entry = hierarchical_entry(method, budget, seed)
    agent = HierarchicalAgent(hierarchical_config(method, GridScale.at(budget), seed), low_level(budget, seed))
    if agent.high is not None:
        entry.load_into(agent.high, "high")
    agent.grg.load_state_dict(entry.extra["grg"])
    return agent


def model_entry(key: str, budget: str, seed: int) -> CacheEntry:
    """One model of a training seed ("low_level", a flat variant or a hierarchical method): found in
    the cache, else trained into it."""
    return low_level_entry(budget, seed) if key == "low_level" else _built_on_low_level(key, budget, seed)


def train_model(key: str, budget: str, seed: int) -> None:
    """Train one model of a training seed into the cache, or find it there (an executor's job)."""
    model_entry(key, budget, seed)


def model_keys(methods: Sequence[str]) -> list[str]:
    """The models a table's methods need, each seed's low level first (its models start from it);
    none for Oracle and Random."""
    keys = [METHOD_KEYS[m] for m in methods if m in METHOD_KEYS]
    return ["low_level", *keys] if keys else []


def train_missing(methods: Sequence[str], budget: str, seeds: Sequence[int], options=None) -> int:
    """Train the models of `methods` that the cache lacks, one per training seed: each seed's
    low level first (its models start from it), then the others, each on `options`' executor
    (`CHAPTER.run_jobs`). Returns how many were trained."""
    cache = CHAPTER.model_cache(budget)

    def missing(keys: list[str]) -> list[tuple[str, str, int]]:
        out = []
        for seed in seeds:
            for k in keys:
                name, _, config = cache_key(k, budget, seed)
                if cache.lookup(name, config, family(k)) is None:
                    out.append((k, budget, seed))
        return out

    keys = model_keys(methods)
    first = missing(keys[:1])
    CHAPTER.run_jobs(train_model, first, "low-level trainings", options)
    rest = sorted(missing(keys[1:]), key=lambda job: job[0] == "-high-level")  # -high-level has no network: seconds
    CHAPTER.run_jobs(train_model, rest, "trainings", options)
    return len(first) + len(rest)


def training_seconds(method: str, budget: str, seed: int) -> float | None:
    """Training wall time recorded in the cache for a method's model of a seed (None for Oracle / Random)."""
    key = METHOD_KEYS.get(method)
    seconds = CHAPTER.model_cache(budget).train_seconds(checkpoint_name(key, seed)) if key else None
    return None if seconds is None else round(seconds, 1)
