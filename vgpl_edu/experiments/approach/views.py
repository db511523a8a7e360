"""What a method sees at every pose of a house: the segmentation network's predicted labels and
depth, the pixel trunk's features (each computed once per model, house and domain, then kept on
disk), and a method's tables over its houses' views (`agents.gaple.ApproachTables`)."""
from __future__ import annotations

import functools
import inspect

import numpy as np

from ...agents.gaple import ApproachConfig, ApproachTables, HouseViews
from ...utils.validity import source_hash
from ...vision import segdepth
from .models import (embed, model_id, pixel_trunk, segdepth_entry, segdepth_key, segdepth_net, target_features,
                     weights_id)
from .tasks import CHAPTER, SHIFT, TEXTURE_CONTRAST, domain_of, house_context, pin_contexts, textured

VIEW_MODULES = ("vgpl_edu.world.camera", "vgpl_edu.world.lattice", "vgpl_edu.world.generate", "vgpl_edu.envs.context",
                "vgpl_edu.envs.observations", "vgpl_edu.world.sensor", "vgpl_edu.world.physics")
"""what renders a house's views at every pose (with the network's identity, the views cache's key)"""


def cached_views(kind: str, key: dict, compute) -> tuple[np.ndarray, ...]:
    """`compute()`'s arrays, kept on disk beside the models (`CHAPTER.cached_arrays`, folder "views")
    under a digest of `key` and the code that renders the views, so that worker processes and
    tables share one computation of a house's views."""
    key = {"kind": kind, **key, "code": source_hash(VIEW_MODULES), "transform": inspect.getsource(textured),
           "shift": repr(SHIFT), "texture": TEXTURE_CONTRAST}
    return CHAPTER.cached_arrays("views", f"{kind}-house{key['house']}-{key['domain']}", key, compute)


@functools.lru_cache(maxsize=24)
def predicted_views(seed: int, budget: str, domain: str = "rendered") -> tuple[np.ndarray, np.ndarray]:
    """The network's semantic labels and depth at every pose of a house, seen in a domain
    (computed once per network, house and domain; then read from disk)."""
    transform, step = domain_of(domain)
    net_id = segdepth_key(budget) | model_id(segdepth_entry(budget))
    return cached_views("predicted", {"segdepth": net_id, "house": seed, "domain": domain, "step": step},
                        lambda: segdepth.predict_views(segdepth_net(budget), house_context(seed, step), transform))


@functools.lru_cache(maxsize=24)
def pixel_features(seed: int, budget: str, domain: str = "rendered") -> np.ndarray:
    """The pixel trunk's features of the view at every pose of a house, seen in a domain
    (computed once per trunk, house and domain; then read from disk)."""
    transform, step = domain_of(domain)

    def compute():
        rgb = house_context(seed, step).image_table("rgb")
        return (embed(pixel_trunk(budget)[0], transform(rgb) if transform else rgb),)

    trunk, key = pixel_trunk(budget)
    return cached_views("pixel", {"trunk": key, "weights": weights_id(trunk), "house": seed, "domain": domain,
                                  "step": step}, compute)[0]


def house_views(seed: int, budget: str, needs: tuple[bool, bool], domain: str = "rendered") -> tuple:
    """(ctx, predicted images or None, pixel features or None) of a house, seen in a domain."""
    ctx = house_context(seed, domain_of(domain)[1])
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
    pin_contexts([v.ctx for v in views])
    return ApproachTables(cfg, views, target_feats if cfg.pixel else None)
