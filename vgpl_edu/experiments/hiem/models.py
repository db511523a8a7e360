"""Chapter 3's models: each training's schedule and HIEM's flags at a budget, a model's cache name and
config (`model_key`), the model cache (`CHAPTER`: data/checkpoints/hiem/<budget>/, shipped under
data/models/hiem/<budget>/), training what it lacks in dependency order (`train_missing`) and a
model's test policy."""
from __future__ import annotations

import dataclasses

import numpy as np

from ...agents import hiem
from ...agents.baselines import OraclePolicy, RandomPolicy
from ...agents.common import NUM_ACTIONS, TrainConfig
from ...agents.flat import FlatNet
from ...agents.hiem import HIEMConfig, HIEMPolicy
from ...agents.nets import LowLevelNet
from ...agents.option_critic import OCConfig, OptionCriticNet, OptionCriticPolicy
from ...agents.search import FlatPolicy
from ...utils import TorchThreads
from ...utils.checkpoint import CacheEntry
from ..base import Chapter
from .probes import family, train_method
from .tasks import (HOUSE_3_1, PREDICTED, SEGMENTER_BUDGET, TEST_EPSILON, VARIANT_OF, SearchScale, is_learned, proxies,
                    proxy_of, search_task, split, uses_proxy)

CHAPTER = Chapter("hiem")


def train_config(budget: str, seed: int, proxy: bool = False, house_seed: int = HOUSE_3_1) -> TrainConfig:
    """A training's schedule: Table 3.1's house trains longer than Table 3.2's at `paper`."""
    s = SearchScale.at(budget)
    main = house_seed == HOUSE_3_1
    steps = (s.proxy_steps if main else s.other_house_proxy_steps) if proxy else (s.steps if main else s.other_house_steps)
    return TrainConfig(steps=steps, num_envs=s.num_envs, seed=seed, learning_starts=min(1_000, max(64, steps // 4)))


def hiem_config(method: str, budget: str, house_seed: int = HOUSE_3_1) -> HIEMConfig:
    """A HIEM variant's flags and alpha's schedule, scaled with the house's training steps."""
    s = SearchScale.at(budget)
    share = train_config(budget, 0, False, house_seed).steps / s.steps  # Table 3.2's houses train shorter at paper
    return HIEMConfig(variant=VARIANT_OF[split(method)[0]], alpha_decay_episodes=max(1, round(s.alpha_decay_episodes * share)),
                      alpha_delay_episodes=round(s.alpha_delay_episodes * share))


def model_key(method: str, house_seed: int, budget: str, seed: int) -> tuple[str, dict]:
    """A model's cache name and config (what it is trained with)."""
    base, images = split(method)
    cfg = {"house": house_seed, "train": dataclasses.asdict(train_config(budget, seed, base == "proxy", house_seed))}
    if images == "predicted":
        from ..approach import segdepth_key

        cfg["images"] = {"segdepth": segdepth_key(SEGMENTER_BUDGET[budget])}
    if base in VARIANT_OF:
        cfg["hiem"] = dataclasses.asdict(hiem_config(method, budget, house_seed))
        cfg["proxy"] = model_key(proxy_of(method), house_seed, budget, seed)[1]
    if base == "OC":
        cfg["oc"] = dataclasses.asdict(OCConfig())
    return f"house{house_seed}-{method}-seed{seed}", cfg


def model_entry(method: str, house_seed: int, budget: str, seed: int) -> CacheEntry:
    """The cached model of (method, house, training seed), trained on the first call."""
    name, cfg = model_key(method, house_seed, budget, seed)
    base, images = split(method)
    task = search_task(house_seed, images, budget)
    proxy = trained_proxy(house_seed, budget, seed, images) if uses_proxy(method) else None
    train_cfg = train_config(budget, seed, base == "proxy", house_seed)
    cfg_hiem = hiem_config(method, budget, house_seed) if base in VARIANT_OF else None

    @TorchThreads(1)
    def train():
        return train_method(method, task, train_cfg, cfg_hiem, proxy)

    return CHAPTER.model_cache(budget).get_or_train(name, cfg, family(method), train, seed=seed)


def trained_proxy(house_seed: int, budget: str, seed: int, images: str = "ground_truth") -> LowLevelNet:
    """The frozen proxy low level of (house, training seed), on the camera's or the predicted images."""
    method = "proxy" + (PREDICTED if images == "predicted" else "")
    return model_entry(method, house_seed, budget, seed).load_into(LowLevelNet(NUM_ACTIONS), "net")


def test_policy(method: str, house_seed: int, budget: str, seed: int, env):
    """The test policy of a method's model of a training seed (Oracle / Random: nothing trained)."""
    base, images = split(method)
    task = search_task(house_seed, images, budget)
    if method == "Oracle":
        return OraclePolicy(env, seed=seed)
    if method == "Random":
        return RandomPolicy(NUM_ACTIONS, seed=seed)
    entry = model_entry(method, house_seed, budget, seed)
    if base in VARIANT_OF:
        cfg = hiem_config(method, budget, house_seed)
        high, low = hiem.build_nets(task, cfg)
        entry.load_into(high, "high")
        if low is not None:
            entry.load_into(low, "low")
        proxy = trained_proxy(house_seed, budget, seed, images) if uses_proxy(method) else None
        return HIEMPolicy(task, cfg, high, low, proxy, alpha=entry.extra["alpha_end"], epsilon=TEST_EPSILON, seed=seed)
    if base == "OC":
        net = OptionCriticNet(len(task.house.categories), task.target_dim, OCConfig().num_options, size=task.size)
        return OptionCriticPolicy(task, entry.load_into(net, "net"), epsilon=TEST_EPSILON, seed=seed)
    net = FlatNet(len(task.house.categories), task.target_dim, value=base == "A2C", size=task.size)
    return FlatPolicy(task, entry.load_into(net, "net"), epsilon=TEST_EPSILON, seed=seed)


def train_model(method: str, house_seed: int, budget: str, seed: int) -> None:
    """Train one model into the cache, or find it there (an executor's job)."""
    model_entry(method, house_seed, budget, seed)


def train_missing(methods, houses, budget: str, seeds, options=None) -> int:
    """Train what the cache lacks: chapter 4's segmentation network first, here, where a
    `-predicted` model needs it (once, not by every worker), then each (house, seed)'s proxy,
    then the methods' models, on `options`' executor. Returns how many were trained (the
    segmentation network not counted: it is chapter 4's model)."""
    cache = CHAPTER.model_cache(budget)
    learned = [m for m in methods if is_learned(m)]

    def missing(keys) -> list[tuple]:
        return [(k, h, budget, s) for h in houses for s in seeds for k in keys
                if cache.lookup(*model_key(k, h, budget, s), family(k)) is None]

    first = missing(proxies(learned))
    if any(split(job[0])[1] == "predicted" for job in first + missing(learned)):
        from ..approach import segdepth_entry

        segdepth_entry(SEGMENTER_BUDGET[budget])  # trained here if missing, before the workers read it
    CHAPTER.run_jobs(train_model, first, "proxy pre-trainings", options)
    rest = missing(learned)
    CHAPTER.run_jobs(train_model, rest, "trainings", options)
    return len(first) + len(rest)


def mean_train_seconds(method: str, houses, budget: str, seeds) -> float | None:
    """A method's mean training time per model over the houses and seeds (None: it trains nothing)."""
    if not is_learned(method):
        return None
    cache = CHAPTER.model_cache(budget)
    times = [cache.train_seconds(model_key(method, h, budget, s)[0]) for h in houses for s in seeds]
    return None if None in times else round(float(np.mean(times)), 1)
