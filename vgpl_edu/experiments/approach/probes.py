"""Chapter 4's trainer families (docs/ARCHITECTURE.md, Validity): the segmentation network's
("approach/segdepth", its probe beside the network in `models`) and one per learned method, each
input variant of `METHOD_CONFIG` training its own policy on its own inputs; their probes, and the
family of a shipped model from its manifest. A method that sees predicted images names the network's
family upstream, and its probe sees `probe_predictions`, a fixed stand-in for the network's."""
from __future__ import annotations

import functools

import numpy as np
import torch

from ...agents import gaple
from ...agents.gaple import ApproachConfig, HouseViews
from ...utils.validity import Family
from ...vision.dataset import TRAIN_INSTANCES, build_dataset, object_crops
from ...vision.detector import TrunkConfig, pretrain_trunk
from .models import catalog_features, embed, probe_predictions, segdepth_family, timeless
from .tasks import METHOD_CONFIG, SETTINGS, probe_context
from .views import build_tables

PROBE_TARGETS = ("bed", "dresser")
"""the probe house's two (house, target) pairs for the schedule (`tasks.PROBE_HOUSE`): both show in
`probe_predictions`, so the reward on the predicted mask pays"""
PROBE_TRUNK = TrunkConfig(channels=(4, 8, 8), epochs=1, batch_size=16, seed=0)
"""the pixel trunk's pre-training (chapter 2's, `vision.detector.pretrain_trunk`) at its smallest"""
PROBE_TRUNK_VIEWS = 16  # rendered views whose object crops pre-train it
PROBE_TRUNK_HOUSE = "single_room-0"  # of this house
PROBE_POLICY = {"total_steps": 320, "num_envs": 4, "n_steps": 10, "train_cap": 20, "hidden": 64, "branch": 8, "seed": 0}
"""a policy's A2C at its smallest: 8 updates of 4 envs x 10 steps, episodes cut at 20 steps (so the
least-trained schedule restarts some)"""


def train_probe_trunk() -> tuple[torch.nn.Module, dict]:
    """Chapter 2's pixel trunk pre-trained at its smallest (`PROBE_TRUNK`) on the object crops of
    a few views of a one-room house (chapter 2's data set names houses by key): the stand-in,
    inside a probe, for the trained detector's trunk."""
    views = build_dataset([PROBE_TRUNK_HOUSE], PROBE_TRUNK_VIEWS, TRAIN_INSTANCES,
                          np.random.default_rng(PROBE_TRUNK.seed))
    crops, labels = object_crops(views)
    trunk, record = pretrain_trunk(crops, labels, PROBE_TRUNK)
    return trunk, {**timeless(record), "crops": len(labels)}


def _probe(method: str) -> tuple[dict, dict]:
    """A few hundred steps of a method's A2C training (`gaple.train_approach`, `PROBE_POLICY`) on
    `PROBE_TARGETS` of the probe house, through the same tables as its models; a method that sees
    predicted images sees `probe_predictions` at every pose (its family names the network's
    upstream), method b) a probe trunk, trained first, whose features it sees."""
    ctx = probe_context()
    cfg = ApproachConfig(**METHOD_CONFIG[method], **PROBE_POLICY)
    nets, record = {}, {}
    predicted = features = target_feats = None
    if cfg.needs_prediction:
        predicted = probe_predictions(ctx)
    if cfg.pixel:
        trunk, record["trunk"] = train_probe_trunk()
        features, target_feats = embed(trunk, ctx.image_table("rgb")), catalog_features(trunk)
        nets["trunk"] = trunk
    views = [HouseViews(ctx, PROBE_TARGETS, predicted, features)]
    net, record["policy"] = gaple.train_approach(cfg, build_tables(cfg, views, target_feats), desc="probe")
    record["policy"] = timeless(record["policy"])
    return {**nets, "net": net}, record


def family(key: str) -> Family:
    """The trainer family of a model: "segdepth" (the segmentation + depth network) or a learned
    method (`METHOD_CONFIG`: each input variant trains its own network on its own inputs)."""
    if key == "segdepth":
        return segdepth_family()
    if key not in METHOD_CONFIG:
        raise ValueError(f"unknown approach model {key!r}; known: segdepth, {', '.join(METHOD_CONFIG)}")
    upstream = (segdepth_family(),) if ApproachConfig(**METHOD_CONFIG[key]).needs_prediction else ()
    return Family(f"approach/{key}", functools.partial(_probe, key), upstream)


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
