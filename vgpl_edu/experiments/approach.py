"""Chapter 4: Tables 4.1-4.4 and Figures 4.6 and 4.8, the generalizable approach policy.

The world (the House3D stand-in): generated 4-room houses (`generate_house(seed)`), every
category of a house a single instance (section 4.4.1 keeps only such targets).

- The segmentation + depth network (`vgpl_edu.vision.segdepth`) trains on the views of 20 houses
  (seeds 100-119) and is scored on 4 held-out houses (120-123); no policy house is among them, so
  the policies' predicted inputs are the network's on houses it never saw.
- Setting 1 (s1): train on 6 targets of house 0, test on those and on 5 other targets of the house.
- Setting 2 (s2): train on 6 targets in each of houses 1-4, test there and on 6 targets in each
  of the unseen houses 5-8.
- Every test: 100 fixed starts per (house, target) where the target is in view (drawn with
  `TEST_SEED`), a 1000-step cap, the same list for every method; success within 1x, 3x and 5x
  the minimal steps, and the average steps of the successes.

Methods (section 4.4.3): a) random; b) Ye et al. 2018 (pixel features + binary attention mask)
with the true ("b-gt") and the predicted ("b-pred") mask; c) true segmentation and depth; d) true
segmentation and predicted depth; e) predicted segmentation and depth. Table 4.3 blocks b-pred's
target channel ("b-pred-blocked"). Each learned method trains once per training seed per setting;
rows are means over the seeds with 95% bootstrap intervals and the per-seed values.

Table 4.4's stand-in (the Active Vision Dataset is real images): method e)'s models tested, without
retraining, in the same houses seen through a different camera (`SensorShift`'s palette and noise,
plus a stripe texture over the image), and with 0.3 m moves (the AVD's 30 cm; its 30 degree turns
break the pose lattice, whose positions stay on a grid only with 90 degree turns).

Figure 4.8: for pairs of poses with the same heading, the L1 distance between normalised depth
features and between the pixel trunk's features, against their Manhattan distance in steps.
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import inspect
import json
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
import torch

from ..agents import gaple
from ..agents.baselines import RandomPolicy
from ..agents.gaple import ApproachConfig, ApproachPolicy, ApproachTables, HouseViews
from ..budget import Scale
from ..envs import context
from ..envs.context import WorldContext
from ..evaluation import (EpisodeRecord, average_minimal_steps, average_steps, evaluate, success_rate,
                          success_within)
from ..playback import StepRecord, house_records
from ..utils import TorchThreads
from ..utils.checkpoint import SHIPPED_DIR, CacheEntry, ModelCache
from ..utils.executor import run_jobs
from ..utils.io import atomic_write_json, atomic_write_npz
from ..utils.stats import bootstrap_ci, interval_text, seed_fields, verdict
from ..utils.validity import Family, source_hash
from ..vision import detector as detector_module
from ..vision import segdepth
from ..vision.dataset import TRAIN_INSTANCES, build_dataset, object_crops
from ..vision.detector import TrunkConfig, pretrain_trunk
from ..vision.segdepth import SegDepthConfig, SegDepthNet
from ..world import camera
from ..world.camera import CameraConfig, target_image
from ..world.catalog import CATEGORY_NAMES
from ..world.draw import colorize_depth, colorize_semantic
from ..world.generate import generate_house
from ..world.physics import MotionConfig
from ..world.sensor import SensorShift

CHECKPOINTS = Path(__file__).resolve().parents[2] / "data" / "checkpoints" / "approach"
SHIPPED = SHIPPED_DIR / "approach"
TEST_MODULES = ("vgpl_edu.evaluation", "vgpl_edu.agents.gaple")
"""what scores a model on its test list (with the model's identity, the test cache's key)"""
TEST_SEED = 404
TARGET_SEED = 4  # draws each house's targets
SEG_TRAIN_HOUSES = tuple(range(100, 120))
SEG_HELD_OUT = tuple(range(120, 124))
S1_HOUSE, S2_TRAIN, S2_NEW = 0, (1, 2, 3, 4), (5, 6, 7, 8)
SETTINGS = ("s1", "s2")
CONDITIONS = ("trained", "new")
KS = (1, 3, 5)

METHODS = ("a", "b-gt", "c", "d", "b-pred", "e")
BLOCKED = "b-pred-blocked"
LEARNED = ("b-gt", "c", "d", "b-pred", "e", BLOCKED)
METHOD_CONFIG = {  # method -> its input flags (`ApproachConfig`)
    "b-gt": {"segmentation": "ground_truth", "depth": None, "pixel": True},
    "c": {"segmentation": "ground_truth", "depth": "ground_truth"},
    "d": {"segmentation": "ground_truth", "depth": "predicted"},
    "b-pred": {"segmentation": "predicted", "depth": None, "pixel": True},
    "e": {"segmentation": "predicted", "depth": "predicted"},
    BLOCKED: {"segmentation": "predicted", "depth": None, "pixel": True, "block_target": True},
}
METHOD_NAMES = {"a": "a) random", "b-gt": "b) gt. mask", "c": "c) gt. seg. + gt. depth",
                "d": "d) gt. seg. + pred. depth", "b-pred": "b) pred. mask", "e": "e) pred. seg. + pred. depth",
                BLOCKED: "b) pred. mask, target blocked"}
# Table 4.4's other camera: SensorShift's palette and noise, and a stripe texture over the image
SHIFT = SensorShift(hue_deg=40.0, saturation=0.7, brightness=0.85, noise_std=10.0, seed=4)
TEXTURE_CONTRAST = 0.15
DOMAINS = {"rendered": (None, 0.2), "shifted": ("shift", 0.2), "shifted+0.3m": ("shift", 0.3)}


@dataclass(frozen=True)
class ApproachScale(Scale):
    """How much chapter 4 trains and tests at a budget."""

    seg_train_houses: int
    """houses whose views train the segmentation + depth network (the first of SEG_TRAIN_HOUSES)"""
    seg_held_out: int
    """held-out houses its mIoU and RMSE are measured on"""
    seg_views: int
    """views drawn per house (of those at most 80% background)"""
    seg_epochs: int
    """passes of SGD over the training views"""
    s1_steps: int
    """environment steps of each setting-1 policy"""
    s2_steps: int
    """environment steps of each setting-2 policy"""
    tests: int
    """fixed test starts per (house, target) (the dissertation: 100)"""
    train_seeds: tuple[int, ...]
    """training seeds: one model per (method, setting, seed)"""
    distance_pairs: int = 3000
    """pose pairs per house for Figure 4.8"""
    s2_houses: int = 4
    """setting 2's trained and unseen houses (4 each; fewer only at `smoke`, which proves the code path)"""
    test_cap: int = 1000
    """steps before a test episode fails (the dissertation: 1000)"""

    BUDGETS = {
        "smoke": {"seg_train_houses": 2, "seg_held_out": 1, "seg_views": 40, "seg_epochs": 4, "s1_steps": 2_000,
                  "s2_steps": 2_000, "tests": 2, "train_seeds": (1,), "distance_pairs": 300, "s2_houses": 1,
                  "test_cap": 30},
        "lesson": {"seg_train_houses": 20, "seg_held_out": 4, "seg_views": 150, "seg_epochs": 4, "s1_steps": 150_000,
                   "s2_steps": 300_000, "tests": 20, "train_seeds": (1, 5)},
        # 77 minutes on 2 cores as measured (README): the network (15 min), 36 policies (about 35 min on two
        # workers), the tests (about 27 min: a test forwards only the envs whose episode is still counted)
        "paper": {"seg_train_houses": 20, "seg_held_out": 4, "seg_views": 700, "seg_epochs": 6, "s1_steps": 400_000,
                  "s2_steps": 800_000, "tests": 100, "train_seeds": (1, 5, 13)},
        # the dissertation trained each policy 20-40 GPU-hours; for a cluster
        "full": {"seg_train_houses": 20, "seg_held_out": 4, "seg_views": 2000, "seg_epochs": 20,
                 "s1_steps": 10_000_000, "s2_steps": 20_000_000, "tests": 100, "train_seeds": (1, 5, 13, 45, 99)},
    }


def model_cache(budget: str) -> ModelCache:
    return ModelCache(CHECKPOINTS / budget, SHIPPED / budget)


# ---------------------------------------------------------------- houses and targets
MOTION = {0.2: MotionConfig(), 0.3: MotionConfig(step=0.3)}


@functools.lru_cache(maxsize=32)
def house_context(seed: int, step: float = 0.2) -> WorldContext:
    """A generated 4-room house's world context (lattice, pose tables), 0.2 m or 0.3 m moves; held
    here for the process (a setting uses 9 houses; `WorldContext`'s own cache keeps 6)."""
    return WorldContext.get(generate_house(seed), "nav6", MOTION[step], CameraConfig())


def fresh_context(house, step: float = 0.2) -> WorldContext:
    """A house's world context built anew (not from a cache) and put in `WorldContext`'s cache, so
    the envs made next on the house use it: what the probes start from, so that every module
    which builds a house's tables runs inside them (docs/ARCHITECTURE.md, Validity)."""
    ctx = WorldContext(house, "nav6", MOTION[step], CameraConfig())
    _pin([ctx])
    return ctx


def _pin(contexts) -> None:
    """Put these contexts back in `WorldContext`'s cache, so the envs built next find them
    instead of building them again (its key: house fingerprint, action set, motion, camera, goal_k)."""
    for ctx in contexts:
        context._CACHE[(ctx.house.fingerprint(), "nav6", ctx.lattice.motion, ctx.camera, ctx.goal_k)] = ctx


@functools.lru_cache(maxsize=32)
def house_targets(seed: int) -> tuple[str, ...]:
    """A house's searchable categories in a fixed random order (`TARGET_SEED`): setting 1 trains on
    the first 6 of house 0 and tests on the next 5; setting 2 uses each house's first 6."""
    names = list(house_context(seed).searchable)
    order = np.random.default_rng([TARGET_SEED, seed]).permutation(len(names))
    return tuple(names[i] for i in order)


def setting_tasks(setting: str, condition: str, budget: str | None = None) -> list[tuple[int, tuple[str, ...]]]:
    """[(house seed, targets)] of a setting's trained or new condition (`ApproachScale.s2_houses` of
    setting 2's houses)."""
    if setting not in SETTINGS or condition not in CONDITIONS:
        raise ValueError(f"setting must be one of {SETTINGS} and condition one of {CONDITIONS}; got {setting!r}, "
                         f"{condition!r}")
    if setting == "s1":
        targets = house_targets(S1_HOUSE)
        return [(S1_HOUSE, targets[:6] if condition == "trained" else targets[6:11])]
    houses = (S2_TRAIN if condition == "trained" else S2_NEW)[:ApproachScale.at(budget).s2_houses]
    return [(h, house_targets(h)[:6]) for h in houses]


# ---------------------------------------------------------------- the segmentation + depth network
SMOKE_NET = {"channels": (8, 16, 16), "aspp_channels": 16, "skip_channels": 8}
"""`smoke`'s network: the same architecture, narrow (it proves the code path; segmenting every pose of a
house with the full-width network is most of the smoke tests' time)"""


def segdepth_config(budget: str) -> dict:
    s = ApproachScale.at(budget)
    net = SegDepthConfig(epochs=s.seg_epochs, **(SMOKE_NET if budget == "smoke" else {}))
    return {"net": dataclasses.asdict(net), "train_houses": list(SEG_TRAIN_HOUSES[:s.seg_train_houses]),
            "held_out": list(SEG_HELD_OUT[:s.seg_held_out]), "views_per_house": s.seg_views, "max_background": 0.8}


def train_segdepth_model(cfg: dict, train_houses, held_out, budget: str | None = None) -> tuple[dict, dict]:
    """The network of `cfg` (`segdepth_config`'s form) trained on the views of the `train_houses`
    (WorldContexts) and scored on those of `held_out`: ({"net": net}, its training record with
    "train_views" and the "held_out" scores). The budget's model and the family's probe train here."""
    net_cfg = SegDepthConfig(**cfg["net"])
    data = segdepth.build_segdepth_data(train_houses, cfg["max_background"], cfg["views_per_house"], seed=net_cfg.seed)
    net, record = segdepth.train_segdepth(data, net_cfg, budget)
    held = segdepth.build_segdepth_data(held_out, cfg["max_background"], cfg["views_per_house"], seed=net_cfg.seed + 1)
    record |= {"train_views": len(data), "held_out": segdepth.evaluate_segdepth(net, held)}
    return {"net": net}, record


def segdepth_entry(budget: str) -> CacheEntry:
    """The budget's segmentation + depth network (trained on first use): its cache entry, whose
    record holds the training curve and the held-out scores."""
    cfg = segdepth_config(budget)

    def train():
        return train_segdepth_model(cfg, [house_context(h) for h in cfg["train_houses"]],
                                    [house_context(h) for h in cfg["held_out"]], budget)

    return model_cache(budget).get_or_train("segdepth", cfg, family("segdepth"), train, seed=0)


_SEGDEPTH_NETS: dict[tuple, SegDepthNet] = {}


def segdepth_net(budget: str) -> SegDepthNet:
    """The budget's trained network, loaded once per process and model file. Every call looks its
    model up, so that a run which uses it (chapter 3's `-predicted` rows) ships it with `--ship`,
    even where an earlier run in the same process loaded it first."""
    entry = segdepth_entry(budget)
    key = (budget, str(entry.path), entry.meta.get("sha256") or entry.meta.get("date"))
    if key not in _SEGDEPTH_NETS:
        _SEGDEPTH_NETS[key] = entry.load_into(SegDepthNet(SegDepthConfig(**segdepth_config(budget)["net"])), "net")
    return _SEGDEPTH_NETS[key]


def segdepth_key(budget: str) -> dict:
    """What a model trained on the network's predictions names it by in its config (its config and family)."""
    return model_cache(budget).key(segdepth_config(budget), family("segdepth"))


def model_id(entry: CacheEntry) -> dict:
    """A trained model's identity, for the caches of what it computes (its predicted views, its
    tests): its name, its version (a shipped model's sha256, else its training date) and the
    fingerprint of the code that trained it, so a retrained model computes them anew."""
    meta = entry.meta
    return {"name": meta.get("name"), "version": meta.get("sha256") or meta.get("date"),
            "fingerprint": (meta.get("probe") or {}).get("values")}


def weights_id(net: torch.nn.Module) -> str:
    """A digest of a network's weights (the frozen pixel trunk's: the identity of the model its features come from)."""
    h = hashlib.sha256()
    for name, t in sorted(net.state_dict().items()):
        h.update(name.encode() + b"\0" + t.detach().contiguous().cpu().numpy().tobytes())
    return h.hexdigest()[:16]


def textured(rgb: np.ndarray) -> np.ndarray:
    """Table 4.4's camera: `SHIFT`'s palette and noise on views overlaid with diagonal stripes."""
    h, w = rgb.shape[-3:-1]
    stripes = 1.0 + TEXTURE_CONTRAST * np.sign(np.sin((np.arange(h)[:, None] + np.arange(w)[None, :]) * 0.9))
    return SHIFT(np.clip(rgb.astype(np.float32) * stripes[..., None], 0, 255).astype(np.uint8))


# ---------------------------------------------------------------- the pixel trunk (method b)
@functools.lru_cache(maxsize=2)
def pixel_trunk(budget: str):
    """Chapter 2's frozen trunk (the ResNet-50 stand-in; the detector of `reward_from_vision`) and its key."""
    from .reward_from_vision import detector

    net, _, key = detector("paper" if budget == "full" else budget)
    return net.trunk.eval(), key


@torch.no_grad()
def embed(trunk, images: np.ndarray, batch: int = 512) -> np.ndarray:
    with TorchThreads(1):
        return torch.cat([trunk.embed(detector_module.to_tensor(images[i:i + batch]))
                          for i in range(0, len(images), batch)]).numpy().astype(np.float32)


def catalog_features(trunk) -> np.ndarray:
    """A trunk's features of each catalog category's target image (an instance no house holds)."""
    return embed(trunk, np.stack([target_image(c, camera.TARGET_INSTANCE) for c in CATEGORY_NAMES]))


@functools.lru_cache(maxsize=2)
def target_features(budget: str) -> np.ndarray:
    """The budget's trunk's features of each catalog category's target image."""
    return catalog_features(pixel_trunk(budget)[0])


def _domain(domain: str):
    if domain not in DOMAINS:
        raise ValueError(f"domain must be one of {', '.join(DOMAINS)}; got {domain!r}")
    transform, step = DOMAINS[domain]
    return (textured if transform else None), step


VIEW_MODULES = ("vgpl_edu.world.camera", "vgpl_edu.world.lattice", "vgpl_edu.world.generate", "vgpl_edu.envs.context",
                "vgpl_edu.envs.observations", "vgpl_edu.world.sensor", "vgpl_edu.world.physics")
"""what renders a house's views at every pose (with the network's identity, the views cache's key)"""


def _views_cached(kind: str, key: dict, compute) -> tuple[np.ndarray, ...]:
    """`compute()`'s arrays, kept on disk beside the models (CHECKPOINTS/views) under a digest of
    `key`, so that worker processes and tables share one computation of a house's views."""
    key = {"kind": kind, **key, "code": source_hash(VIEW_MODULES), "transform": inspect.getsource(textured),
           "shift": repr(SHIFT), "texture": TEXTURE_CONTRAST}
    digest = hashlib.sha256(json.dumps(key, sort_keys=True, default=str).encode()).hexdigest()[:16]
    path = CHECKPOINTS / "views" / f"{kind}-house{key['house']}-{key['domain']}-{digest}.npz"
    if path.exists():
        with np.load(path) as f:
            return tuple(f[f"a{i}"] for i in range(len(f.files)))
    arrays = compute()
    atomic_write_npz(path, **{f"a{i}": a for i, a in enumerate(arrays)})
    return arrays


@functools.lru_cache(maxsize=24)
def predicted_views(seed: int, budget: str, domain: str = "rendered") -> tuple[np.ndarray, np.ndarray]:
    """The network's semantic labels and depth at every pose of a house, seen in a domain
    (computed once per network, house and domain; then read from disk)."""
    transform, step = _domain(domain)
    net_id = segdepth_key(budget) | model_id(segdepth_entry(budget))
    return _views_cached("predicted", {"segdepth": net_id, "house": seed, "domain": domain, "step": step},
                         lambda: segdepth.predict_views(segdepth_net(budget), house_context(seed, step), transform))


@functools.lru_cache(maxsize=24)
def pixel_features(seed: int, budget: str, domain: str = "rendered") -> np.ndarray:
    """The pixel trunk's features of the view at every pose of a house, seen in a domain
    (computed once per trunk, house and domain; then read from disk)."""
    transform, step = _domain(domain)

    def compute():
        rgb = house_context(seed, step).image_table("rgb")
        return (embed(pixel_trunk(budget)[0], transform(rgb) if transform else rgb),)

    trunk, key = pixel_trunk(budget)
    return _views_cached("pixel", {"trunk": key, "weights": weights_id(trunk), "house": seed, "domain": domain,
                                   "step": step}, compute)[0]


def house_views(seed: int, budget: str, needs: tuple[bool, bool], domain: str = "rendered") -> tuple:
    """(ctx, predicted images or None, pixel features or None) of a house, seen in a domain."""
    ctx = house_context(seed, _domain(domain)[1])
    return (ctx, predicted_views(seed, budget, domain) if needs[0] else None,
            pixel_features(seed, budget, domain) if needs[1] else None)


def tables_for(cfg: ApproachConfig, tasks, budget: str, domain: str = "rendered") -> ApproachTables:
    """A method's tables over [(house seed, targets)]."""
    views = []
    for seed, targets in tasks:
        ctx, predicted, features = house_views(seed, budget, (cfg.needs_prediction, cfg.pixel), domain)
        views.append(HouseViews(ctx, tuple(targets), predicted, features))
    return build_tables(cfg, views, target_features(budget) if cfg.pixel else None)


def build_tables(cfg: ApproachConfig, views: list[HouseViews], target_feats: np.ndarray | None) -> ApproachTables:
    """A method's tables over its houses' views (their contexts pinned for the envs made next)."""
    _pin([v.ctx for v in views])
    return ApproachTables(cfg, views, target_feats if cfg.pixel else None)


# ---------------------------------------------------------------- the models
def approach_config(method: str, setting: str, budget: str, seed: int) -> ApproachConfig:
    s = ApproachScale.at(budget)
    return ApproachConfig(**METHOD_CONFIG[method], total_steps=s.s1_steps if setting == "s1" else s.s2_steps, seed=seed)


def _key(method: str, setting: str, budget: str, seed: int) -> tuple[str, dict]:
    cfg = approach_config(method, setting, budget, seed)
    key = {"approach": dataclasses.asdict(cfg), "tasks": [[h, list(t)] for h, t in setting_tasks(setting, "trained", budget)]}
    if cfg.needs_prediction:
        key["segdepth"] = segdepth_key(budget)
    if cfg.pixel:
        key["trunk"] = pixel_trunk(budget)[1]
    return f"{setting}-{method}-seed{seed}", key


def model_entry(method: str, setting: str, budget: str, seed: int):
    """The cached policy of (method, setting, training seed), trained on the first call."""
    name, key = _key(method, setting, budget, seed)
    cfg = approach_config(method, setting, budget, seed)

    def train():
        net, record = gaple.train_approach(cfg, tables_for(cfg, setting_tasks(setting, "trained", budget), budget), budget,
                                           desc=f"{setting} {method} seed {seed}")
        return {"net": net}, record

    return model_cache(budget).get_or_train(name, key, family(method), train, seed=seed)


def trained_net(method: str, setting: str, budget: str, seed: int):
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
    where = {} if options is None else {"executor": options.executor, "workers": options.workers}
    learned = [m for m in methods if m in LEARNED]
    if any(approach_config(m, "s1", budget, 0).needs_prediction for m in learned):
        segdepth_entry(budget)
    if any(METHOD_CONFIG[m].get("pixel") for m in learned):
        pixel_trunk(budget)
    cache = model_cache(budget)
    jobs = [(m, st, budget, s) for st in SETTINGS for m in learned for s in seeds
            if cache.lookup(*_key(m, st, budget, s), family(m)) is None]
    run_jobs(train_model, jobs, desc="approach trainings", **where)
    return len(jobs)


# ---------------------------------------------------------------- the trainer families (validity by behaviour)
PROBE_HOUSE = 4
"""the probes' house: `generate_house(4, room_types=("bedroom",))`, one furnished 4.6 m x 4 m bedroom
(96 poses, a 37th of a 4-room house's lattice: its tables and predicted views cost little)"""
PROBE_TARGETS = ("bed", "dresser")
"""its two (house, target) pairs for the schedule: the probe network predicts pixels of both, so
the reward on the predicted mask pays (held-out mIoU about 0.6)"""
PROBE_SEGDEPTH = {"net": dataclasses.asdict(SegDepthConfig(channels=(4, 8, 8), aspp_channels=8, skip_channels=4,
                                                           lr=0.3, epochs=5, batch_size=8)),
                  "views_per_house": 24, "max_background": 0.8}
"""the segmentation network's training at its smallest: 24 views, 3 batches of 8, 5 epochs (the poly
schedule runs down); its held-out scores on other views of the same house"""
PROBE_TRUNK = TrunkConfig(channels=(4, 8, 8), epochs=1, batch_size=16, seed=0)
"""the pixel trunk's pre-training (chapter 2's, `vision.detector.pretrain_trunk`) at its smallest"""
PROBE_TRUNK_VIEWS = 16  # rendered views whose object crops pre-train it
PROBE_TRUNK_HOUSE = "single_room-0"  # of this house
PROBE_POLICY = {"total_steps": 320, "num_envs": 4, "n_steps": 10, "train_cap": 20, "hidden": 64, "branch": 8, "seed": 0}
"""a policy's A2C at its smallest: 8 updates of 4 envs x 10 steps, episodes cut at 20 steps (so the
least-trained schedule restarts some)"""


def _timeless(record: dict) -> dict:
    """A training record without its wall times (a probe's fingerprint is of what was computed)."""
    return {k: v for k, v in record.items() if k not in ("train_seconds", "seconds")}


def _probe_context() -> WorldContext:
    return fresh_context(generate_house(PROBE_HOUSE, room_types=("bedroom",), name=f"probe-bedroom-{PROBE_HOUSE}"))


def train_probe_segdepth(ctx: WorldContext) -> tuple[SegDepthNet, dict]:
    """The segmentation network's probe training on a house's views (`train_segdepth_model` with
    `PROBE_SEGDEPTH`; the house is its own held-out set): the network and its record. A probe of
    a model that sees the network's predictions trains it first (docs/ARCHITECTURE.md, Validity)."""
    nets, record = train_segdepth_model(PROBE_SEGDEPTH, [ctx], [ctx])
    return nets["net"], _timeless(record)


def train_probe_trunk() -> tuple[torch.nn.Module, dict]:
    """Chapter 2's pixel trunk pre-trained at its smallest (`PROBE_TRUNK`) on the object crops of
    a few views of a one-room house (chapter 2's data set names houses by key): the stand-in,
    inside a probe, for the trained detector's trunk."""
    views = build_dataset([PROBE_TRUNK_HOUSE], PROBE_TRUNK_VIEWS, TRAIN_INSTANCES,
                          np.random.default_rng(PROBE_TRUNK.seed))
    crops, labels = object_crops(views)
    trunk, record = pretrain_trunk(crops, labels, PROBE_TRUNK)
    return trunk, {**_timeless(record), "crops": len(labels)}


def _probe_segdepth() -> tuple[dict, dict]:
    net, record = train_probe_segdepth(_probe_context())
    return {"net": net}, record


def _probe(method: str) -> tuple[dict, dict]:
    """A few hundred steps of a method's A2C training (`gaple.train_approach`, `PROBE_POLICY`) on
    `PROBE_TARGETS` of the probe house, through the same tables as its models; a method that sees
    predicted images trains the probe's segmentation network first and sees its predictions at
    every pose, method b) a probe trunk whose features it sees."""
    ctx = _probe_context()
    cfg = ApproachConfig(**METHOD_CONFIG[method], **PROBE_POLICY)
    nets, record = {}, {}
    predicted = features = target_feats = None
    if cfg.needs_prediction:
        seg, record["segdepth"] = train_probe_segdepth(ctx)
        predicted = segdepth.predict_views(seg, ctx)
        nets["segdepth"] = seg
    if cfg.pixel:
        trunk, record["trunk"] = train_probe_trunk()
        features, target_feats = embed(trunk, ctx.image_table("rgb")), catalog_features(trunk)
        nets["trunk"] = trunk
    views = [HouseViews(ctx, PROBE_TARGETS, predicted, features)]
    net, record["policy"] = gaple.train_approach(cfg, build_tables(cfg, views, target_feats), desc="probe")
    record["policy"] = _timeless(record["policy"])
    return {**nets, "net": net}, record


def family(key: str) -> Family:
    """The trainer family of a model: "segdepth" (the segmentation + depth network) or a learned
    method (`METHOD_CONFIG`: each input variant trains its own network on its own inputs)."""
    if key == "segdepth":
        return Family("approach/segdepth", _probe_segdepth)
    if key not in METHOD_CONFIG:
        raise ValueError(f"unknown approach model {key!r}; known: segdepth, {', '.join(METHOD_CONFIG)}")
    return Family(f"approach/{key}", functools.partial(_probe, key))


def families() -> list[Family]:
    """Every trainer family of the chapter (`python -m vgpl_edu validity` runs their probes)."""
    return [family("segdepth"), *(family(m) for m in METHOD_CONFIG)]


def manifest_family(meta: dict) -> Family:
    """The trainer family of a shipped model, from its manifest: the network ("segdepth") or the
    method whose input flags its config's "approach" holds (its name, "<setting>-<method>-seed<n>", agreeing)."""
    name, config = meta["name"], meta["config"]
    if name == "segdepth":
        return family("segdepth")
    flags = {k: config["approach"][k] for k in ("segmentation", "depth", "pixel", "block_target")}
    found = [m for m in METHOD_CONFIG if {k: getattr(ApproachConfig(**METHOD_CONFIG[m]), k) for k in flags} == flags]
    if len(found) != 1 or not name.startswith(tuple(f"{st}-{found[0]}-seed" for st in SETTINGS)):
        raise ValueError(f"manifest {name!r}: its input flags {flags} name no single method of "
                         f"{', '.join(METHOD_CONFIG)}")
    return family(found[0])


# ---------------------------------------------------------------- testing
def test_tasks(tasks, n: int, step: float = 0.2) -> list[dict]:
    """The fixed test list: `n` starts per (house, target), drawn (with replacement, `TEST_SEED`)
    among the poses where the target is in view (on the lattice of `step` m moves). House indices
    follow `tasks`' order."""
    out = []
    for h, (seed, targets) in enumerate(tasks):
        ctx = house_context(seed, step)
        for t in targets:
            rng = np.random.default_rng([TEST_SEED, seed, CATEGORY_NAMES.index(t)])
            starts = ctx.start_poses(t, "visible")
            out += [{"house": h, "target": t, "start": int(p)} for p in rng.choice(starts, n)]
    return out


def metrics(records) -> dict:
    out = {f"within_{k}x": success_within(records, k) for k in KS}
    return out | {"SR": success_rate(records), "AS": average_steps(records), "MS": average_minimal_steps(records)}


def _test_key(method: str, setting: str, condition: str, domain: str, budget: str, seed: int) -> dict:
    """What a test's metrics depend on: the model (its config and identity, `model_id`), the
    network whose predictions it sees, the test list and the source that scores it."""
    model = None if method == "a" else {"config": _key(method, setting, budget, seed)[1],
                                        **model_id(model_entry(method, setting, budget, seed))}
    needs = method != "a" and approach_config(method, setting, budget, seed).needs_prediction
    return {"model": model, "segdepth": model_id(segdepth_entry(budget)) if needs else None,
            "tasks": [[h, list(t)] for h, t in setting_tasks(setting, condition, budget)], "domain": domain,
            "tests": ApproachScale.at(budget).tests, "cap": ApproachScale.at(budget).test_cap, "seed": seed, "method": method,
            "test_code": source_hash(TEST_MODULES if domain == "rendered"
                                     else (*TEST_MODULES, "vgpl_edu.world.sensor", __name__))}


@TorchThreads(1)
def test_method(method: str, setting: str, condition: str, budget: str, seed: int, domain: str = "rendered") -> dict:
    """A method's model of a training seed on a condition's fixed test list; the metrics are kept
    beside the models (keyed by the model, the tasks and the test code) so the tables share one run."""
    key = _test_key(method, setting, condition, domain, budget, seed)
    digest = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    path = CHECKPOINTS / budget / "tests" / f"{setting}-{condition}-{method}-{domain}-seed{seed}-{digest}.json"
    if path.exists():
        return json.loads(path.read_text())
    out = metrics(run_tests(method, setting, condition, budget, seed, domain)[1])
    atomic_write_json(path, out)
    return out


@TorchThreads(1)
def run_tests(method: str, setting: str, condition: str, budget: str, seed: int, domain: str = "rendered",
              houses: int | None = None, per_target: int | None = None) -> tuple[list[dict], list[EpisodeRecord]]:
    """A method's model of a training seed on a condition's fixed test list, not cached: the tests
    (`test_tasks`: house index, target, start pose) and `evaluate`'s records, one per test, their
    pose ids (`EpisodeRecord.path`) included. `test_method` scores the whole list; `houses` keeps
    the condition's first houses and `per_target` the first starts of each (house, target) of that
    list (e.g. to watch a few episodes: `episode_steps`)."""
    tasks = setting_tasks(setting, condition, budget)[:houses]
    tests = test_tasks(tasks, ApproachScale.at(budget).tests, _domain(domain)[1])
    if per_target is not None:
        if per_target < 1:
            raise ValueError(f"per_target must be a positive int; got {per_target!r}")
        n = ApproachScale.at(budget).tests  # test_tasks lists n starts per (house, target), in blocks
        tests = [t for i, t in enumerate(tests) if i % n < per_target]
    cfg = approach_config(method if method != "a" else "c", setting, budget, seed)
    tables = tables_for(cfg, tasks, budget, domain)
    env = tables.env(len(tests), max_steps=ApproachScale.at(budget).test_cap, motion=MOTION[DOMAINS[domain][1]])
    policy = RandomPolicy(gaple.NUM_ACTIONS, seed=seed) if method == "a" else ApproachPolicy(
        tables, trained_net(method, setting, budget, seed), seed=seed)
    result = evaluate(policy, env, episodes=len(tests), seed=seed, tasks=tests, method=method, progress=False)
    env.close()
    return tests, result.records


# ---------------------------------------------------------------- one episode to watch (notebook 03)
def shown_test(method_records: list[EpisodeRecord], baseline_records: list[EpisodeRecord], k: int = max(KS)) -> int:
    """Which of the same tests to watch, two methods' records of them in the same order: the first
    where `method` succeeds within k times the minimal steps and the baseline does not; else the
    first where both do and `method` takes fewer steps; else the first where `method` succeeds
    within k x; else the first test (0). The notebook prints every test's outcome beside it, so the
    pick shows one episode, not the table's rate."""
    if len(method_records) != len(baseline_records) or not method_records:
        raise ValueError(f"give both methods' records of the same tests; got {len(method_records)} and "
                         f"{len(baseline_records)}")
    ok = [[r.success and r.steps <= k * r.min_steps for r in recs] for recs in (method_records, baseline_records)]
    rules = (lambda i: ok[0][i] and not ok[1][i],
             lambda i: ok[0][i] and ok[1][i] and method_records[i].steps < baseline_records[i].steps,
             lambda i: ok[0][i])
    for rule in rules:
        found = [i for i in range(len(method_records)) if rule(i)]
        if found:
            return found[0]
    return 0


PREDICTED_VIEWS = ("predicted semantic", "predicted depth")
"""the view names `episode_steps(..., predicted=True)` adds: the network's output at each pose"""


def episode_steps(record: EpisodeRecord, test: dict, setting: str, condition: str, budget: str,
                  max_steps: int | None = None, predicted: bool = False) -> list[StepRecord]:
    """A test episode as playback records (`vgpl_edu.playback.house_records`): its house (the
    test's house index among the condition's houses), its target with the target's goal poses and
    goal test, and the camera's images at every pose of `record.path`, the first `max_steps`
    actions. predicted: also the segmentation network's labels and depth there (`PREDICTED_VIEWS`,
    what methods d), e) and b-pred read; `predicted_views` of the budget's network)."""
    if record.path[:1] != [test["start"]]:
        raise ValueError(f"the record's path starts at {record.path[:1]}, the test at pose {test['start']}: "
                         "not this test's episode")
    house = setting_tasks(setting, condition, budget)[test["house"]][0]
    ctx = house_context(house)
    goal_ids, is_goal, _ = ctx.goals(test["target"])
    steps = house_records(ctx.house, ctx.lattice, record.path, test["target"], goals=goal_ids, is_goal=is_goal,
                          max_steps=max_steps)
    if predicted:
        labels, depth = predicted_views(house, budget)
        for s in steps:
            s.views[PREDICTED_VIEWS[0]] = colorize_semantic(labels[s.where])
            s.views[PREDICTED_VIEWS[1]] = colorize_depth(depth[s.where], ctx.camera.max_depth)
    return steps


def test_all(methods, budget: str, seeds, options=None, domains=("rendered",)) -> dict[tuple, dict]:
    """{(method, setting, condition, seed, domain): metrics} on `options`' executor."""
    where = {} if options is None else {"executor": options.executor, "workers": options.workers}
    jobs = [(m, st, c, budget, s, d) for d in domains for m in methods for st in SETTINGS for c in CONDITIONS
            for s in seeds]
    return {(m, st, c, s, d): out for (m, st, c, _, s, d), out in zip(jobs, run_jobs(test_method, jobs, desc="tests", **where))}


# ---------------------------------------------------------------- Figure 4.8
def feature_distances(seed: int, budget: str, pairs: int, max_steps: int = 20) -> dict:
    """Mean L1 distance between normalised features of same-heading pose pairs, by their Manhattan
    distance in steps (1..max_steps): "depth" (the 10 x 10 depth / 10 m) and "pixel" (the trunk's
    features, each dimension scaled to [0, 1] over the house's poses), both divided by their length."""
    ctx, _, features = house_views(seed, budget, (False, True))
    lat = ctx.lattice
    level = np.flatnonzero(lat.pitch == lat.motion.level_pitch)
    depth = ctx.image_table("depth10")[level].reshape(len(level), -1) / ctx.camera.max_depth
    pixel = features[level]
    pixel = (pixel - pixel.min(0)) / np.maximum(pixel.max(0) - pixel.min(0), 1e-6)
    cells = np.rint(lat.xy[level] / lat.motion.step).astype(np.int64)
    heading = lat.heading[level]
    rng = np.random.default_rng([TEST_SEED, seed])
    out = {"distance_steps": list(range(1, max_steps + 1)), "depth": [], "pixel": [], "pairs": []}
    for d in out["distance_steps"]:
        a = rng.integers(len(level), size=pairs * 20)
        b = rng.integers(len(level), size=pairs * 20)
        ok = (heading[a] == heading[b]) & (np.abs(cells[a] - cells[b]).sum(1) == d)
        a, b = a[ok][:pairs], b[ok][:pairs]
        out["pairs"].append(int(a.size))
        for name, f in (("depth", depth), ("pixel", pixel)):
            out[name].append(round(float(np.abs(f[a] - f[b]).mean()), 5) if a.size else None)
    return out


def growth(curve: list, near: int = 1, far: int = 9) -> float:
    """Relative growth of a distance curve from `near` to `far` steps: (f(far) - f(near)) / f(near)."""
    return (curve[far - 1] - curve[near - 1]) / curve[near - 1]


# ---------------------------------------------------------------- the tables
def _seeds(results, method, setting, condition, seeds, metric, domain="rendered") -> list:
    return [results[(method, setting, condition, s, domain)][metric] for s in seeds]


def approach_rows(results: dict, methods, seeds) -> list[dict]:
    """Table 4.1's (and Figure 4.6's) rows: per method and setting, success within 1x, 3x and 5x on
    trained and new objects / houses and the drop between them (per seed, then mean and interval);
    Table 4.2's average steps of the successes and the minimal steps."""
    rows = []
    for m in methods:
        for st in SETTINGS:
            row = {"method": m, "setting": st, "name": METHOD_NAMES[m]}
            for k in KS:
                tr = _seeds(results, m, st, "trained", seeds, f"within_{k}x")
                nw = _seeds(results, m, st, "new", seeds, f"within_{k}x")
                row |= seed_fields(f"trained_{k}x", tr) | seed_fields(f"new_{k}x", nw)
                row |= seed_fields(f"drop_{k}x", [a - b for a, b in zip(tr, nw)])
            for c in CONDITIONS:
                row |= seed_fields(f"steps_{c}", _seeds(results, m, st, c, seeds, "AS"))
                row[f"minimal_{c}"] = round(float(np.mean(_seeds(results, m, st, c, seeds, "MS"))), 2)
                row |= seed_fields(f"SR_{c}", _seeds(results, m, st, c, seeds, "SR"))
            row["n_seeds"] = len(seeds)
            rows.append(row)
    return rows


def _diss41(method, *values):
    out = {"method": method}
    for (k, st), v in zip([(k, st) for k in KS for st in SETTINGS], values):
        out.setdefault(st, {})[f"drop_{k}x"] = round(v / 100, 4)
    return [{"method": method, "setting": st, **vals} for st, vals in out.items() if st != "method"]


DISSERTATION_4_1 = sum([_diss41("a", 0.50, -1.70, 1.00, -3.30, 0.10, -5.00),
                        _diss41("b-gt", 25.20, 1.00, 51.80, 9.20, 44.80, 9.80),
                        _diss41("c", 30.70, 1.10, 33.10, 2.10, 23.10, 1.30),
                        _diss41("d", 20.90, 0.10, 17.60, 1.20, 16.80, 1.40),
                        _diss41("b-pred", 24.00, 1.00, 25.90, 3.70, 21.70, 7.30),
                        _diss41("e", 19.40, -0.50, 5.50, 2.00, 0.60, 2.40)], [])
DISSERTATION_4_2 = [{"method": m, "setting": st, "steps_trained": a, "steps_new": b}
                    for m, (s1, s2) in {"minimal": ((3.88, 3.89), (2.58, 2.06)), "a": ((213.71, 202.15), (166.62, 109.85)),
                                        "b-gt": ((5.88, 7.85), (4.34, 3.64)), "b-pred": ((4.70, 5.82), (6.15, 5.94)),
                                        "c": ((5.85, 13.99), (6.14, 5.14)), "d": ((8.45, 13.43), (7.96, 5.96)),
                                        "e": ((10.31, 16.44), (3.77, 4.22))}.items()
                    for st, (a, b) in (("s1", s1), ("s2", s2))]
DISSERTATION_4_3 = [{"method": BLOCKED, "setting": "s1", "trained_5x": 0.638, "new_5x": 0.254, "drop_5x": 0.384},
                    {"method": BLOCKED, "setting": "s2", "trained_5x": 0.4236, "new_5x": 0.276, "drop_5x": 0.1476}]
DISSERTATION_4_4 = [{"method": "e", "setting": "s1", "SR_trained": 0.68, "SR_new": 0.584, "steps_trained": 37.86,
                     "steps_new": 45.23},
                    {"method": "e", "setting": "s2", "SR_trained": 0.726, "SR_new": 0.62, "steps_trained": 33.19,
                     "steps_new": 44.39}]


def _ci(rows, method, setting, field, domain="rendered"):
    for r in rows:
        if r["method"] == method and r["setting"] == setting and r.get("domain", "rendered") == domain:
            return r[f"{field}_ci"]
    raise ValueError(f"no row for {method!r} in {setting!r} ({domain})")


def claims(rows: list[dict]) -> list[dict]:
    """Chapter 4's claims on Table 4.1's rows, each with its verdict from the intervals over seeds."""
    out = []
    for st in SETTINGS:
        have = {r["method"] for r in rows if r["setting"] == st}
        for k in KS:
            for ours, theirs in (("d", "b-gt"), ("e", "b-pred")):
                if {ours, theirs} <= have:
                    out.append({"claim": f"{st}: {ours}) drops less than {theirs} from trained to new (within {k}x)",
                                "verdict": verdict(_ci(rows, ours, st, f"drop_{k}x"), _ci(rows, theirs, st, f"drop_{k}x"),
                                                   higher_is_better=False)})
        for k in KS:
            for a, b in (("b-gt", "d"), ("b-pred", "e")):
                if {a, b} <= have:
                    out.append({"claim": f"{st}: on trained objects {a} above {b} (within {k}x; it may overfit)",
                                "verdict": verdict(_ci(rows, a, st, f"trained_{k}x"), _ci(rows, b, st, f"trained_{k}x"))})
            for a, b in (("c", "d"), ("d", "e")):
                if {a, b} <= have:
                    out.append({"claim": f"{st}: on trained objects {a}) above {b}) (within {k}x)",
                                "verdict": verdict(_ci(rows, a, st, f"trained_{k}x"), _ci(rows, b, st, f"trained_{k}x"))})
    return out


def blocked_claims(rows: list[dict], e_rows: list[dict]) -> list[dict]:
    """Table 4.3's claim (4.4.4): b) with its target channel blocked still generalizes worse than e),
    so its overfitting is not the target image's doing: its drop from trained to new (within 5x)
    above e)'s, in each setting (e's rows from the same tests as Table 4.1's)."""
    out = []
    for st in SETTINGS:
        if any(r["setting"] == st for r in rows) and any(r["setting"] == st for r in e_rows):
            out.append({"claim": f"{st}: b) with its target channel blocked still drops more than e) from trained to new "
                                 "(within 5x)",
                        "verdict": verdict(_ci(rows, BLOCKED, st, "drop_5x"), _ci(e_rows, "e", st, "drop_5x"))})
    return out


def shift_claims(rows: list[dict]) -> list[dict]:
    """Table 4.4's claims, per setting and shifted domain (another camera; with 0.3 m moves): what
    the shift costs e) on new objects / houses (within 5x), and whether e) still succeeds less
    often on new than on trained ones there (the dissertation: it generalizes on real images)."""
    out = []
    for st in [st for st in SETTINGS if any(r["setting"] == st for r in rows)]:
        for d in [d for d in DOMAINS if d != "rendered"]:
            out.append({"claim": f"{st}: the {d} camera costs e) success on new objects / houses (within 5x)",
                        "verdict": verdict(_ci(rows, "e", st, "within_5x_new"), _ci(rows, "e", st, "within_5x_new", d))})
            out.append({"claim": f"{st} [{d}]: e) succeeds less often on new than on trained (within 5x)",
                        "verdict": verdict(_ci(rows, "e", st, "within_5x_trained", d),
                                           _ci(rows, "e", st, "within_5x_new", d))})
    return out


def distance_claim(result: dict) -> dict:
    """Figure 4.8's claim: depth distance grows with physical distance over 1-9 steps while the
    pixel features' stays nearly flat: depth's relative growth above the pixel features', over houses."""
    houses = result["houses"]
    depth = [growth(h["depth"]) for h in houses.values()]
    pixel = [growth(h["pixel"]) for h in houses.values()]
    return {"claim": "depth-feature distance grows more from 1 to 9 steps than pixel-feature distance",
            "depth_growth": seed_fields("g", depth)["g"], "pixel_growth": seed_fields("g", pixel)["g"],
            "verdict": verdict(bootstrap_ci(depth), bootstrap_ci(pixel))}


def format_claims(found: list[dict]) -> str:
    return "\n".join(f"{c['claim']}: {c['verdict']}" for c in found)


def _cell(row: dict, field: str, pct: bool = True) -> str:
    v, ci = row.get(field), row.get(f"{field}_ci")
    if pct and v is not None:
        return interval_text(100 * v, None if ci is None else [100 * ci[0], 100 * ci[1]], "{:.1f}")
    return interval_text(v, ci, "{:.1f}")


def _theirs(result: dict, row: dict, field: str, pct: bool = True) -> str:
    for r in result["dissertation"]:
        if r["method"] == row["method"] and r["setting"] == row["setting"] and field in r:
            return f"{100 * r[field]:.1f}" if pct else f"{r[field]:.2f}"
    return "-"


def format_result(result: dict) -> str:
    """The printed report: our rows with intervals beside the dissertation's, then the claims."""
    name, rows = result["table"], result["rows"]
    if name == "fig4.8":
        lines = [f"{h}: depth {c['depth'][:9]}\n{' ' * len(h)}  pixel {c['pixel'][:9]}" for h, c in result["houses"].items()]
        return "\n".join(lines + [f"{result['claim']['claim']}: {result['claim']['verdict']}"])
    fields = {"table4.1": [f"drop_{k}x" for k in KS], "fig4.6": [f"{c}_{k}x" for c in CONDITIONS for k in KS],
              "table4.2": ["steps_trained", "steps_new"], "table4.3": ["trained_5x", "new_5x", "drop_5x"],
              "table4.4": ["SR_trained", "SR_new", "steps_trained", "steps_new"]}[name]
    lines = []
    for r in rows:
        label = f"{r['setting']} {METHOD_NAMES.get(r['method'], r['method'])}" + (f" [{r['domain']}]" if "domain" in r else "")
        cells = []
        for f in fields:
            pct = not f.startswith("steps")
            cells.append(f"{f} {_cell(r, f, pct)} (diss. {_theirs(result, r, f, pct)})")
        lines.append(f"{label}: " + "; ".join(cells))
    out = "Means over the training seeds %s, 95%% bootstrap intervals (success in %%):\n" % result["provenance"]["seeds"]
    out += "\n".join(lines)
    if name == "table4.1":
        out += "\n\nClaims, on the intervals over the training seeds:\n" + format_claims(claims(rows))
    elif name == "table4.4" or "claims" in result:
        found = shift_claims(rows) if name == "table4.4" else result["claims"]
        out += "\n\nClaims, on the intervals over the training seeds:\n" + format_claims(found)
    return out


@dataclass(frozen=True)
class ApproachTable:
    """One of chapter 4's results: which methods it tests, and how its rows are cut."""

    TRAINING_SEEDS: ClassVar[bool] = True

    NAME: str
    DESCRIPTION: str
    methods: tuple[str, ...]
    DISSERTATION: tuple

    def format(self, result: dict) -> str:
        return format_result(result)

    def seeds(self, budget: str, options=None) -> list[int]:
        return list(getattr(options, "seeds", None) or ApproachScale.at(budget).train_seeds)

    def train_models(self, budget: str, options=None) -> int:
        """Train (or find) every model of the table and look each up, so `reproduce --ship` ships them."""
        seeds = self.seeds(budget, options)
        if self.NAME == "fig4.8":
            pixel_trunk(budget)
            return 0
        trained = train_missing(self.methods, budget, seeds, options)
        if any(approach_config(m, "s1", budget, 0).needs_prediction for m in self.methods if m in LEARNED):
            segdepth_entry(budget)
        for m in [m for m in self.methods if m in LEARNED]:
            for st in SETTINGS:
                for s in seeds:
                    model_entry(m, st, budget, s)
        return trained

    def run(self, budget: str, options=None):
        seeds = self.seeds(budget, options)
        scale = ApproachScale.at(budget)
        extra = {"scale": dataclasses.asdict(scale), "settings": {st: {c: setting_tasks(st, c, budget) for c in CONDITIONS}
                                                                 for st in SETTINGS}}
        if self.NAME == "fig4.8":
            houses = {f"house{h}": feature_distances(h, budget, scale.distance_pairs)
                      for h in (S1_HOUSE, *S2_TRAIN[:scale.s2_houses], *S2_NEW[:scale.s2_houses])}
            result = {"houses": houses}
            result["claim"] = distance_claim(result)
            rows = [{"method": "depth vs pixel", "setting": "all", "depth_growth": result["claim"]["depth_growth"],
                     "pixel_growth": result["claim"]["pixel_growth"]}]
            return rows, seeds, extra | result
        train_missing(self.methods, budget, seeds, options)
        extra["segdepth"] = segdepth_scores(budget)
        if self.NAME == "table4.4":
            results = test_all(self.methods, budget, seeds, options, domains=tuple(DOMAINS))
            rows = []
            for d in DOMAINS:
                for st in SETTINGS:
                    row = {"method": "e", "setting": st, "domain": d}
                    for c in CONDITIONS:
                        row |= seed_fields(f"SR_{c}", _seeds(results, "e", st, c, seeds, "SR", d))
                        row |= seed_fields(f"within_5x_{c}", _seeds(results, "e", st, c, seeds, "within_5x", d))
                        row |= seed_fields(f"steps_{c}", _seeds(results, "e", st, c, seeds, "AS", d))
                    row["n_seeds"] = len(seeds)
                    rows.append(row)
            return rows, seeds, extra
        results = test_all(self.methods, budget, seeds, options)
        rows = approach_rows(results, self.methods, seeds)
        if self.NAME == "table4.1":
            extra["claims"] = claims(rows)
        if self.NAME == "table4.3":  # e)'s drops, from its own (cached) tests, for the claim
            train_missing(("e",), budget, seeds, options)
            extra["claims"] = blocked_claims(rows, approach_rows(test_all(("e",), budget, seeds, options), ("e",), seeds))
        return rows, seeds, extra


def segdepth_scores(budget: str) -> dict:
    """The network's training size and held-out scores (mIoU, RMSE; per category) for the JSON."""
    entry = segdepth_entry(budget)
    record = entry.extra
    return {"train_views": record["train_views"], "held_out": record["held_out"], "loss": record["loss"],
            "train_seconds": round(float(entry.meta.get("train_seconds") or 0.0), 1)}


TABLE_4_1 = ApproachTable("table4.1", "Success-rate drop from trained to new objects (s1) and houses (s2), within 1x, 3x "
                          "and 5x the minimal steps", METHODS, tuple(DISSERTATION_4_1))
TABLE_4_2 = ApproachTable("table4.2", "Average steps of the successful approaches, trained and new objects / houses",
                          METHODS, tuple(DISSERTATION_4_2))
TABLE_4_3 = ApproachTable("table4.3", "Method b) with predicted inputs and the target channel blocked (within 5x)",
                          (BLOCKED,), tuple(DISSERTATION_4_3))
TABLE_4_4 = ApproachTable("table4.4", "Method e) seen through another camera (palette, texture, noise) and with 0.3 m "
                          "moves, without retraining (the stand-in for the Active Vision Dataset)", ("e",),
                          tuple(DISSERTATION_4_4))
FIG_4_6 = ApproachTable("fig4.6", "Success within 1x, 3x and 5x the minimal steps on trained and new objects / houses "
                        "(the bars of Figure 4.6)", METHODS, ())
FIG_4_8 = ApproachTable("fig4.8", "Feature distance against physical distance (steps): depth and pixel-trunk features",
                        (), ())
