"""The approach policies, one per (method, setting, training seed): their configs, cache names and
keys, their training on the setting's trained tasks (A2C, `agents.gaple.train_approach`) and the
trained networks, the upstream models they read (the segmentation network, the pixel trunk)
trained first, once."""
from __future__ import annotations

import dataclasses

import torch

from ...agents import gaple
from ...agents.gaple import ApproachConfig
from ...budget import is_quiet
from .models import pixel_trunk, segdepth_entry, segdepth_key, target_features
from .probes import family
from .tasks import CHAPTER, LEARNED, METHOD_CONFIG, SETTINGS, ApproachScale, setting_tasks
from .views import tables_for


def approach_config(method: str, setting: str, budget: str, seed: int) -> ApproachConfig:
    s = ApproachScale.at(budget)
    return ApproachConfig(**METHOD_CONFIG[method], total_steps=s.s1_steps if setting == "s1" else s.s2_steps, seed=seed)


def cache_key(method: str, setting: str, budget: str, seed: int) -> tuple[str, dict]:
    """A policy's cache name and config: its `ApproachConfig`, its trained tasks and the keys of the
    upstream models it reads."""
    cfg = approach_config(method, setting, budget, seed)
    key = {"approach": dataclasses.asdict(cfg), "tasks": [[h, list(t)] for h, t in setting_tasks(setting, "trained", budget)]}
    if cfg.needs_prediction:
        key["segdepth"] = segdepth_key(budget)
    if cfg.pixel:
        key["trunk"] = pixel_trunk(budget)[1]
    return f"{setting}-{method}-seed{seed}", key


def model_entry(method: str, setting: str, budget: str, seed: int):
    """The cached policy of (method, setting, training seed), trained on the first call."""
    name, key = cache_key(method, setting, budget, seed)
    cfg = approach_config(method, setting, budget, seed)

    def train():
        net, record = gaple.train_approach(cfg, tables_for(cfg, setting_tasks(setting, "trained", budget), budget),
                                           is_quiet(budget), desc=f"{setting} {method} seed {seed}")
        return {"net": net}, record

    return CHAPTER.model_cache(budget).get_or_train(name, key, family(method), train, seed=seed)


def trained_net(method: str, setting: str, budget: str, seed: int) -> torch.nn.Module:
    cfg = approach_config(method, setting, budget, seed)
    dim = target_features(budget).shape[1] if cfg.pixel else None
    net = gaple.build_net(cfg, feature_dim=dim)
    model_entry(method, setting, budget, seed).load_into(net, "net")
    if cfg.pixel:
        net.target_features.copy_(torch.from_numpy(target_features(budget)))
    return net


def train_model(method: str, setting: str, budget: str, seed: int) -> None:
    model_entry(method, setting, budget, seed)


def train_missing(methods, budget: str, seeds, options=None) -> int:
    """Train what the cache lacks (the segmentation network first), on `options`' executor."""
    learned = [m for m in methods if m in LEARNED]
    if any(approach_config(m, "s1", budget, 0).needs_prediction for m in learned):
        segdepth_entry(budget)
    if any(METHOD_CONFIG[m].get("pixel") for m in learned):
        pixel_trunk(budget)
    cache = CHAPTER.model_cache(budget)
    jobs = [(m, st, budget, s) for st in SETTINGS for m in learned for s in seeds
            if cache.lookup(*cache_key(m, st, budget, s), family(m)) is None]
    CHAPTER.run_jobs(train_model, jobs, "approach trainings", options)
    return len(jobs)
