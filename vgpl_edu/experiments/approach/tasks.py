"""Chapter 4's houses, settings and fixed test lists: the methods and their input flags, the
budget's `ApproachScale`, the houses' world contexts, the targets of each setting, the camera
domains of Table 4.4 and the fixed test starts every method and seed is tested on."""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ...budget import Scale
from ...envs import context
from ...envs.context import WorldContext
from ...world.camera import CameraConfig
from ...world.catalog import CATEGORY_NAMES
from ...world.generate import generate_house
from ...world.physics import MotionConfig
from ...world.sensor import SensorShift
from ..base import Chapter

CHAPTER = Chapter("approach")  # data/checkpoints/approach/<budget>/ and the shipped data/models/approach/<budget>/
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
    pin_contexts([ctx])
    return ctx


def pin_contexts(contexts) -> None:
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


PROBE_HOUSE = 4
"""the probes' house: `generate_house(4, room_types=("bedroom",))`, one furnished 4.6 m x 4 m bedroom
(96 poses, a 37th of a 4-room house's lattice: its tables and predicted views cost little)"""


def probe_context() -> WorldContext:
    """The probes' house, its world context built anew (`fresh_context`)."""
    return fresh_context(generate_house(PROBE_HOUSE, room_types=("bedroom",), name=f"probe-bedroom-{PROBE_HOUSE}"))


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


# ---------------------------------------------------------------- Table 4.4's camera domains
def textured(rgb: np.ndarray) -> np.ndarray:
    """Table 4.4's camera: `SHIFT`'s palette and noise on views overlaid with diagonal stripes."""
    h, w = rgb.shape[-3:-1]
    stripes = 1.0 + TEXTURE_CONTRAST * np.sign(np.sin((np.arange(h)[:, None] + np.arange(w)[None, :]) * 0.9))
    return SHIFT(np.clip(rgb.astype(np.float32) * stripes[..., None], 0, 255).astype(np.uint8))


def domain_of(domain: str):
    """A domain's (image transform or None, move length in m) (`DOMAINS`)."""
    if domain not in DOMAINS:
        raise ValueError(f"domain must be one of {', '.join(DOMAINS)}; got {domain!r}")
    transform, step = DOMAINS[domain]
    return (textured if transform else None), step
