"""The two vision models chapter 4's policies read: its segmentation + depth network (its config
per budget, its training, its trainer family and probe, its cache entry; chapter 3's `-predicted`
rows use it from here) and chapter 2's frozen pixel trunk (method b's features); and a trained
model's identity, which keys what is computed from it."""
from __future__ import annotations

import dataclasses
import functools
import hashlib

import numpy as np
import torch

from ...budget import is_quiet
from ...envs.context import WorldContext
from ...utils import TorchThreads
from ...utils.checkpoint import CacheEntry
from ...utils.validity import Family
from ...vision import detector as detector_module
from ...vision import segdepth
from ...vision.segdepth import SegDepthConfig, SegDepthNet
from ...world import camera
from ...world.camera import target_image
from ...world.catalog import CATEGORY_NAMES
from .tasks import CHAPTER, SEG_HELD_OUT, SEG_TRAIN_HOUSES, ApproachScale, house_context, probe_context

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
    net, record = segdepth.train_segdepth(data, net_cfg, is_quiet(budget))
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

    return CHAPTER.model_cache(budget).get_or_train("segdepth", cfg, segdepth_family(), train, seed=0)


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
    return CHAPTER.model_cache(budget).key(segdepth_config(budget), segdepth_family())


def segdepth_scores(budget: str) -> dict:
    """The network's training size and held-out scores (mIoU, RMSE; per category) for the JSON."""
    entry = segdepth_entry(budget)
    record = entry.extra
    return {"train_views": record["train_views"], "held_out": record["held_out"], "loss": record["loss"],
            "train_seconds": round(float(entry.meta.get("train_seconds") or 0.0), 1)}


# ---------------------------------------------------------------- its trainer family (validity by behaviour)
PROBE_SEGDEPTH = {"net": dataclasses.asdict(SegDepthConfig(channels=(4, 8, 8), aspp_channels=8, skip_channels=4,
                                                           lr=0.1, epochs=2, batch_size=8)),
                  "views_per_house": 24, "max_background": 0.8}
"""the segmentation network's training at its smallest: 24 views, 3 batches of 8, 2 epochs (the poly
schedule runs down); its held-out scores on other views of the same house. Six SGD steps, no more: this
network's training amplifies a last-bit difference fast (fifteen steps at lr 0.3 moved the fingerprint by 0.07
under ATen's generic kernels, six at lr 0.1 move it by 3.0e-5; `data/models/probe_tolerance.json`)"""

PROBE_PREDICTIONS = {"seed": 0, "dropped": 0.1, "depth_noise": 0.05}
"""`probe_predictions`' stand-in: its seed, the share of pixels it drops to background, the depth's relative noise"""


def timeless(record: dict) -> dict:
    """A training record without its wall times (a probe's fingerprint is of what was computed)."""
    return {k: v for k, v in record.items() if k not in ("train_seconds", "seconds")}


def train_probe_segdepth(ctx: WorldContext) -> tuple[SegDepthNet, dict]:
    """The segmentation network's probe training on a house's views (`train_segdepth_model` with
    `PROBE_SEGDEPTH`; the house is its own held-out set): the network and its record."""
    nets, record = train_segdepth_model(PROBE_SEGDEPTH, [ctx], [ctx])
    return nets["net"], timeless(record)


def _probe_segdepth() -> tuple[dict, dict]:
    """The network's probe: its training (`train_probe_segdepth`) and what a model that stands on it
    sees, its predictions at every pose of the probe house (`segdepth.predict_views`): the share of
    pixels per predicted label, each pose's mean predicted depth and the label of every class (the
    probe network predicts background only; `class_to_label` maps the others). Each is a network of its
    own in the fingerprint, so that the record's large counts and one another's scale do not hide it."""
    ctx = probe_context()
    net, record = train_probe_segdepth(ctx)
    labels, depth = segdepth.predict_views(net, ctx)
    classes = np.arange(segdepth.NUM_SEG_CLASSES)
    predicted = {"labels": np.bincount(labels.ravel(), minlength=int(labels.max()) + 1) / labels.size,
                 "depth": depth.astype(np.float64).mean(axis=(1, 2)),
                 "label_of_class": segdepth.class_to_label(classes).astype(np.float64)}
    return {"net": net, **{f"predicted {k}": {k: torch.from_numpy(v)} for k, v in predicted.items()}}, record


def segdepth_family() -> Family:
    """The network's trainer family, "approach/segdepth" (its probe: `train_probe_segdepth`, then
    `segdepth.predict_views`). The families of models that see its predictions name it upstream."""
    return Family("approach/segdepth", _probe_segdepth)


def probe_predictions(ctx: WorldContext) -> tuple[np.ndarray, np.ndarray]:
    """A fixed stand-in for the network's predictions at every pose of a house, in
    `segdepth.predict_views`' form (labels (P, H, W) uint8, depth (P, H, W) float32 metres): the camera's
    labels shifted one pixel right, a seeded tenth of them dropped to background, and its depth times
    seeded noise (`PROBE_PREDICTIONS`). The probes of models that see predicted images see these, not a
    network's: an argmax would carry another CPU's last-bit difference into every discrete choice after
    it. Their families name `segdepth_family` upstream instead (docs/ARCHITECTURE.md, Validity)."""
    p = PROBE_PREDICTIONS
    rng = np.random.default_rng(p["seed"])
    labels = np.roll(ctx.image_table("semantic"), 1, axis=2)
    labels[rng.random(labels.shape) < p["dropped"]] = 0
    true_depth = ctx.image_table("depth")
    noise = (1.0 + p["depth_noise"] * rng.standard_normal(true_depth.shape)).astype(np.float32)
    return labels, np.clip(true_depth * noise, 0.0, segdepth.MAX_DEPTH).astype(np.float32)


# ---------------------------------------------------------------- a trained model's identity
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


# ---------------------------------------------------------------- the pixel trunk (method b)
@functools.lru_cache(maxsize=2)
def pixel_trunk(budget: str):
    """Chapter 2's frozen trunk (the ResNet-50 stand-in; the detector of `reward_from_vision`) and its key."""
    from ..reward_from_vision import detector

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
