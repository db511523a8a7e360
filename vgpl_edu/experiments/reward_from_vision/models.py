"""Chapter 2's models: the detector (once per budget, its data and training sizes in `DetectorScale`)
and the policies (one per method, scenario and training seed), their configs and cache names, the
model cache (`CHAPTER`: data/checkpoints/reward_from_vision/<budget>/, the policies in a folder per
scenario; shipped under data/models/reward_from_vision/<budget>/) and the trainings it lacks.

Chapter 4 uses the detector's frozen trunk (`detector(budget)[0].trunk`, keyed by `detector`'s key)."""
from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

from ...agents.a2c import A2CConfig, make_net, target_table, train_a2c
from ...budget import Scale, is_quiet
from ...utils.checkpoint import ModelCache
from ...vision.dataset import DatasetConfig, house_keys
from ...vision.detector import DetectorConfig, SiameseDetector, Trunk, TrunkConfig
from ...vision.search_scene import SearchScene
from ...world.camera import CameraConfig
from ..base import Chapter
from .probes import family, train_detector, training_record
from .tasks import HOUSES, TRAINED, Table21Scale

CHAPTER = Chapter("reward_from_vision")


def a2c_config(method: str, budget: str, scenario: str, seed: int) -> A2CConfig:
    """The A2C configuration of a trained method (the same hyperparameters for every reward)."""
    return A2CConfig(**TRAINED[method], total_steps=Table21Scale.at(budget).train_steps[scenario], seed=seed)


def checkpoint_name(method: str, seed: int) -> str:
    """A policy's file name in the model cache, e.g. "ours-low-seed5"."""
    return f"{method}-seed{seed}"


# ---------------------------------------------------------------- the detector, once per budget
@dataclass(frozen=True)
class DetectorScale(Scale):
    """How much data the detector renders and how long it trains at a budget (`full`: paper's)."""

    train_houses: tuple[str, ...]
    """the generated houses rendered for training (the searched houses are added: `detector_configs`)"""
    test_houses: tuple[str, ...]
    """the held-out houses, never rendered in training"""
    views_per_house: int
    """random views rendered per house and split"""
    trunk_epochs: int
    """epochs of the trunk's pre-training on object crops"""
    detector_epochs: int
    """epochs of SGD on Eq. 2.1"""

    BUDGETS = {
        "smoke": {"train_houses": house_keys("multi_room", (0,)) + house_keys("single_room", (0,)),
                  "test_houses": house_keys("multi_room", (100,)) + house_keys("single_room", (100,)),
                  "views_per_house": 120, "trunk_epochs": 3, "detector_epochs": 10},
        "lesson": {"train_houses": house_keys("multi_room", range(6)) + house_keys("single_room", range(6)),
                   "test_houses": house_keys("multi_room", (100, 101)) + house_keys("single_room", (100, 101)),
                   "views_per_house": 500, "trunk_epochs": 6, "detector_epochs": 30},
        "paper": {"train_houses": house_keys("multi_room", range(12)) + house_keys("single_room", range(12)),
                  "test_houses": house_keys("multi_room", range(100, 104)) + house_keys("single_room", range(100, 104)),
                  "views_per_house": 700, "trunk_epochs": 10, "detector_epochs": 40},
    }


def detector_configs(budget: str) -> tuple[DatasetConfig, TrunkConfig, DetectorConfig]:
    """The detector's data (the budget's houses plus the searched ones), trunk and training."""
    s = DetectorScale.at(budget)
    houses = tuple(dict.fromkeys(s.train_houses + tuple(HOUSES)))
    return (DatasetConfig(train_houses=houses, test_houses=s.test_houses, views_per_house=s.views_per_house),
            TrunkConfig(epochs=s.trunk_epochs), DetectorConfig(epochs=s.detector_epochs))


def detector(budget: str) -> tuple[SiameseDetector, dict, dict]:
    """The budget's detector (trained on first use, then loaded from the model cache), its
    report (`fit_detector`: held-out scores, sizes, seconds) and its cache key (what a policy
    trained on its outputs depends on)."""
    data, trunk_cfg, cfg = detector_configs(budget)
    cam = CameraConfig()
    config = {"detector": asdict(cfg), "trunk": asdict(trunk_cfg), "image_shape": [cam.height, cam.width],
              "data": asdict(data)}

    cache = CHAPTER.model_cache(budget)
    entry = cache.get_or_train("detector", config, family("detector"),
                               lambda: train_detector(budget, data, trunk_cfg, cfg), seed=cfg.seed)
    net = SiameseDetector(Trunk(trunk_cfg.channels), (cam.height, cam.width), cfg)
    entry.load_into(net, "detector")
    net.trunk.freeze()
    return net.eval(), entry.extra["report"], cache.key(config, family("detector"))


# ---------------------------------------------------------------- the policies
def policy_config(method: str, budget: str, scenario: str, scenes: list[SearchScene], detector_key: dict,
                  seed: int) -> dict:
    """What a trained policy is keyed by in the model cache (with its method's `family`): its A2C
    config (its training seed included), the scenes and targets it trains on, and the detector
    whose outputs it sees (its config and family: `detector`'s key)."""
    return {"a2c": asdict(a2c_config(method, budget, scenario, seed)),
            "scenes": {s.name: list(s.targets) for s in scenes}, "detector": detector_key}


def policy_cache(budget: str, scenario: str) -> ModelCache:
    """The model cache of a scenario's policies: a folder per scenario beside the budget's detector."""
    return ModelCache(CHAPTER.checkpoint_root / budget / scenario, CHAPTER.shipped_root / budget / scenario)


def train_policy(folders: tuple[Path, Path], method: str, config: dict, scenes: list[SearchScene], budget: str,
                 desc: str) -> dict:
    """Train one policy into the model cache of `folders` (its local and shipped folders), or find
    it there; runs in a worker process too (so the folders are given, not looked up). The
    training record keeps the learning curve (`learning_curve`), not every episode."""
    cfg = A2CConfig(**config["a2c"])

    def train():
        net, history = train_a2c(cfg, scenes, is_quiet(budget), desc=desc)
        return {"net": net}, training_record(cfg, history)

    name = checkpoint_name(method, cfg.seed)
    return ModelCache(*folders).get_or_train(name, config, family(method), train, seed=cfg.seed).extra


def policy(method: str, budget: str, scenario: str, scenes: list[SearchScene], detector_key: dict, seed: int):
    """A trained method's network of one training seed and its training record (with
    "train_seconds"): from the model cache if this config, these scenes, this detector and this
    code made it, else trained now."""
    config = policy_config(method, budget, scenario, scenes, detector_key, seed)
    cache, name = policy_cache(budget, scenario), checkpoint_name(method, seed)
    if cache.lookup(name, config, family(method)) is None:
        train_policy((cache.root, cache.shipped), method, config, scenes, budget, f"{scenario} {name}")
    entry = cache.lookup(name, config, family(method))
    cfg = A2CConfig(**config["a2c"])
    net = entry.load_into(make_net(cfg, scenes[0].feature_dim, len(scenes), target_features=target_table(scenes)))
    return net, entry.extra | {"train_seconds": round(entry.meta["train_seconds"], 1)}


def train_missing(budget: str, tables: dict[str, list[SearchScene]], detector_key: dict, seeds, options=None) -> int:
    """Train every policy of the table (each method, scenario and training seed) that the model
    cache lacks, on `options`' executor (`vgpl_edu.utils.executor.run_jobs`: by default one worker
    process per core, at most 2, each training on one thread; or Ray tasks), the longest first.
    Returns how many were trained."""
    jobs = []
    for scenario, scenes in tables.items():
        cache = policy_cache(budget, scenario)
        for seed in seeds:
            for method in TRAINED:
                config = policy_config(method, budget, scenario, scenes, detector_key, seed)
                if cache.lookup(checkpoint_name(method, seed), config, family(method)) is None:
                    jobs.append((config["a2c"]["total_steps"] * len(scenes),
                                 ((cache.root, cache.shipped), method, config, scenes, budget,
                                  f"{scenario} {checkpoint_name(method, seed)}")))
    jobs = [args for _, args in sorted(jobs, key=lambda j: -j[0])]
    CHAPTER.run_jobs(train_policy, jobs, "policy trainings", options)
    return len(jobs)
