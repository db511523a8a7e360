"""Chapter 5.4.2's rooms, houses and tasks: which rooms and houses each split holds, which goals are
seen and unseen, the settings' sizes and caps (section 5.4.2, Table 5.7), the budgets' `RoomScale`,
and the fixed test lists of the tables' cells.

Single rooms: `generate_house(seed, preset="single_room", room_types=(kind,))` rooms of the four
kinds AI2-THOR has (kitchen, living room, bedroom, bathroom). Each kind's rooms split into training
rooms and test rooms (disjoint seeds); each kind's goal categories (the catalog's categories of that
room kind) split into seen and unseen goals, drawn at random with `GOAL_SPLIT_SEED`. The agents see
30 x 30 segmentation + depth with 4 history frames (section 5.4.2), act for at most 200 steps, the
low level at most 10 at a time (Table 5.7); no stop action (`nav6`).

Houses: every catalog category in a house is a possible goal; 10 x 10 inputs, 1000 steps, the low
level at most 50. A single house with seen / unseen goals, and 4 training houses against 4 unseen.

`room_task` / `house_task` build the `MultiSearchTask` a method trains or tests on: which rooms (or
houses), which goals, the images (the camera's, or chapter 4's network's predictions).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ...agents.search import MultiSearchTask, SearchTask
from ...budget import Scale
from ...world.catalog import CATALOG
from ...world.generate import generate_house

ROOM_KINDS = ("kitchen", "living_room", "bedroom", "bathroom")  # AI2-THOR's four kinds of room
ROOM_SEED_BASE = 5000  # room i of kind k: seed 5000 + 1000 k + i (no other experiment draws these)
HOUSE_SEED_BASE = 7000  # multi-room houses for Table 5.6 (chapter 3 and 4 use seeds below 200)
GOAL_SPLIT_SEED = 57
UNSEEN_PER_KIND = 2  # unseen goal categories per room kind (the rest are seen in training)
UNSEEN_HOUSE_GOALS = 4  # unseen goal categories of the houses (drawn among the categories of every training house)
# section 5.4.2 and Table 5.7; "low_hidden": the approach policy's embedding fusion (chapter 4's 512 on 10 x 10;
# 128 on 30 x 30, whose 7,200 inputs would make a 512-unit layer a 14 MB model)
ROOM = {"size": 30, "max_steps": 200, "max_low_steps": 10, "low_hidden": 128}  # AI2-THOR
HOUSE = {"size": 10, "max_steps": 1000, "max_low_steps": 50, "low_hidden": 512}  # House3D
SPLITS = ("seen", "unseen")
TEST_SEED = 5402
"""the seed of every test cell's fixed list of (house, target, start) (`fixed_tests`)"""
TEST_EPSILON = 0.1  # the authors' code tests the high level with epsilon 0.1


@dataclass(frozen=True)
class RoomScale(Scale):
    """How many rooms and houses a budget uses (the dissertation: AI2-THOR's 30 rooms per kind), and
    how long each method trains."""

    train_rooms: int
    """training rooms per kind"""
    test_rooms: int
    """unseen test rooms per kind"""
    train_houses: int
    """Table 5.6's multiple environments: training houses (the dissertation: 4), tested against as many unseen"""
    low_steps: int
    """atomic steps of the low level's pre-training (chapter 4's approach policy, approach a visible object)"""
    flat_steps: int
    """atomic steps of DQN and A2C in the house settings (Table 5.6); in an `EQUAL_BUDGET` setting (the rooms of
    Table 5.5) the flat baselines train HRL-GRG's measured steps instead (`models.method_budget`)"""
    hier_episodes: int
    """training episodes of HRL and HRL-GRG (the dissertation: 100,000)"""
    tests: int
    """fixed test episodes per house of a test cell"""
    train_seeds: tuple[int, ...]
    num_envs: int = 16
    cap_share: float = 1.0
    """the share of a setting's episode cap and low-level steps that a budget runs (smoke: a tenth, so
    that the code path runs in seconds; the settings' own caps everywhere else)"""

    BUDGETS = {
        "smoke": {"train_rooms": 1, "test_rooms": 1, "train_houses": 1, "low_steps": 2_000, "flat_steps": 320,
                  "hier_episodes": 6, "tests": 2, "train_seeds": (1,), "num_envs": 8, "cap_share": 0.1},
        "lesson": {"train_rooms": 2, "test_rooms": 1, "train_houses": 2, "low_steps": 100_000, "flat_steps": 40_000,
                   "hier_episodes": 400, "tests": 20, "train_seeds": (1, 5)},
        # timed on the 2-core machine: each table within the 90 minutes (README, "Chapter 5.4.2 at the paper budget")
        "paper": {"train_rooms": 4, "test_rooms": 2, "train_houses": 4, "low_steps": 300_000, "flat_steps": 150_000,
                  "hier_episodes": 1_500, "tests": 25, "train_seeds": (1, 5, 13, 45, 99)},
        # AI2-THOR: 20 training and 5 test rooms per kind; the dissertation's 100,000 episodes, for a cluster
        "full": {"train_rooms": 20, "test_rooms": 5, "train_houses": 4, "low_steps": 2_000_000,
                 "flat_steps": 5_000_000, "hier_episodes": 100_000, "tests": 100, "train_seeds": (1, 5, 13, 45, 99)},
    }


HOUSE_SEEDS = 3
"""Table 5.6 and Figure 5.6 (the house settings) train the first 3 of `RoomScale.train_seeds` until they are
retrained with equal budgets (issue 33), so that their shipped models stay the ones they are tested with"""


def check_choice(name: str, value: str, allowed) -> None:
    """A ValueError naming the allowed values unless `value` is one of them."""
    if value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(allowed)}; got {value!r}")


# ---------------------------------------------------------------- single rooms (Table 5.5)
def room_seeds(kind: str, split: str, budget: str) -> tuple[int, ...]:
    """The seeds of a kind's training ("seen") or test ("unseen") rooms: training rooms first, the test
    rooms after every training room a budget could use, so the two never meet."""
    check_choice("kind", kind, ROOM_KINDS)
    check_choice("split", split, SPLITS)
    s = RoomScale.at(budget)
    base = ROOM_SEED_BASE + 1000 * ROOM_KINDS.index(kind)
    if split == "seen":
        return tuple(base + i for i in range(s.train_rooms))
    return tuple(base + 500 + i for i in range(s.test_rooms))


@functools.lru_cache(maxsize=64)
def room(seed: int, kind: str):
    return generate_house(seed, preset="single_room", room_types=(kind,))


def kind_categories(kind: str) -> tuple[str, ...]:
    """A kind's possible goals, in catalog order: the catalog's categories of that room kind that the
    generator places in at least a third of the kind's rooms (those of the `full` budget, training and
    test), so that most rooms hold most of their kind's goals."""
    check_choice("kind", kind, ROOM_KINDS)
    seeds = room_seeds(kind, "seen", "full") + room_seeds(kind, "unseen", "full")
    counts = {c.name: sum(c.name in room(s, kind).categories for s in seeds) for c in CATALOG if kind in c.rooms}
    return tuple(c for c, n in counts.items() if n >= len(seeds) / 3)


def _split(categories, unseen: set) -> dict[str, tuple[str, ...]]:
    return {"seen": tuple(c for c in categories if c not in unseen),
            "unseen": tuple(c for c in categories if c in unseen)}


def goal_split(kind: str) -> dict[str, tuple[str, ...]]:
    """A kind's seen and unseen goal categories: `UNSEEN_PER_KIND` drawn at random (seeded) among its
    possible goals (`kind_categories`), the rest seen; the same at every budget."""
    categories = kind_categories(kind)
    rng = np.random.default_rng([GOAL_SPLIT_SEED, ROOM_KINDS.index(kind)])
    return _split(categories, set(rng.choice(categories, UNSEEN_PER_KIND, replace=False).tolist()))


def search_task(house, goals: tuple[str, ...], kind: dict, images: str, segmenter) -> SearchTask | None:
    """The house's search task for those of `goals` it holds a reachable instance of (None: none)."""
    probe = SearchTask(house, tuple(house.categories), max_steps=kind["max_steps"], size=kind["size"])
    targets = tuple(g for g in goals if g in probe.context.searchable)
    if not targets:
        return None
    return SearchTask(house, targets, max_steps=kind["max_steps"], images=images, segmenter=segmenter,
                      size=kind["size"])


def room_task(rooms: str, goals: str, budget: str, images: str = "ground_truth", segmenter=None) -> MultiSearchTask:
    """Object search over every kind's training ("seen") or test ("unseen") rooms, for the seen or unseen
    goals of each room's kind (those the room holds): one task of Table 5.5."""
    check_choice("rooms", rooms, SPLITS)
    check_choice("goals", goals, SPLITS)
    lim = limits("rooms", budget)
    tasks = [t for kind in ROOM_KINDS for s in room_seeds(kind, rooms, budget)
             if (t := search_task(room(s, kind), goal_split(kind)[goals], lim, images, segmenter)) is not None]
    return MultiSearchTask(tuple(tasks))


# ---------------------------------------------------------------- multi-room houses (Table 5.6)
@functools.lru_cache(maxsize=32)
def multi_room_house(seed: int):
    return generate_house(seed, preset="multi_room")


def house_seeds(setting: str, split: str, budget: str) -> tuple[int, ...]:
    """Table 5.6's houses: "single", one house (both goal splits in it); "multiple", the training
    ("seen") houses or as many unseen ones, disjoint seeds."""
    check_choice("setting", setting, ("single", "multiple"))
    check_choice("split", split, SPLITS)
    if setting == "single":
        return (HOUSE_SEED_BASE,)
    n = RoomScale.at(budget).train_houses
    return tuple(HOUSE_SEED_BASE + (1 if split == "seen" else 101) + i for i in range(n))


def house_goal_split() -> dict[str, tuple[str, ...]]:
    """The single house's seen and unseen goals: `UNSEEN_HOUSE_GOALS` of its searchable categories drawn
    at random (seeded), the rest seen."""
    h = multi_room_house(HOUSE_SEED_BASE)
    searchable = SearchTask(h, tuple(h.categories)).context.searchable
    rng = np.random.default_rng([GOAL_SPLIT_SEED, len(ROOM_KINDS)])
    unseen = set(rng.choice(searchable, UNSEEN_HOUSE_GOALS, replace=False).tolist())
    return _split(searchable, unseen)


def house_task(setting: str, split: str, budget: str, images: str = "ground_truth", segmenter=None) -> MultiSearchTask:
    """One column pair of Table 5.6: the single house for its seen or unseen goals, or the training or
    unseen houses of "multiple" for every category each holds."""
    goals = house_goal_split()[split] if setting == "single" else None
    tasks = []
    for s in house_seeds(setting, split, budget):
        h = multi_room_house(s)
        t = search_task(h, goals if goals is not None else tuple(h.categories), limits(setting, budget), images,
                        segmenter)
        if t is not None:
            tasks.append(t)
    return MultiSearchTask(tuple(tasks))


# ---------------------------------------------------------------- the settings' tasks
SETTINGS = {  # setting -> its training task and its test cells {(scenario, split): task}
    "rooms": {"train": ("rooms", "seen", "seen"),
              "cells": {("seen rooms", "seen goals"): ("rooms", "seen", "seen"),
                        ("seen rooms", "unseen goals"): ("rooms", "seen", "unseen"),
                        ("unseen rooms", "seen goals"): ("rooms", "unseen", "seen"),
                        ("unseen rooms", "unseen goals"): ("rooms", "unseen", "unseen")}},
    "house": {"train": ("single", "seen"),
              "cells": {("single house", "seen goals"): ("single", "seen"),
                        ("single house", "unseen goals"): ("single", "unseen")}},
    "houses": {"train": ("multiple", "seen"),
               "cells": {("multiple houses", "seen houses"): ("multiple", "seen"),
                         ("multiple houses", "unseen houses"): ("multiple", "unseen")}},
}


@functools.lru_cache(maxsize=16)
def setting_task(spec: tuple, budget: str) -> MultiSearchTask:
    """The task of a `SETTINGS` entry ("rooms", rooms split, goals split) or (houses setting, split)."""
    return room_task(*spec[1:], budget) if spec[0] == "rooms" else house_task(*spec, budget)


def fixed_tests(spec: tuple, budget: str) -> tuple[MultiSearchTask, list[dict]]:
    """A test cell's task (a `SETTINGS` spec) and its fixed list of (house, target, start), the same for
    every method: `RoomScale.tests` per house, drawn with `TEST_SEED`."""
    task = setting_task(spec, budget)
    return task, task.test_tasks(RoomScale.at(budget).tests, TEST_SEED)


def limits(setting: str, budget: str | None = None) -> dict:
    """Sizes, episode cap and low-level steps of a setting (section 5.4.2, Table 5.7), at a budget's
    `cap_share` of the cap and the low-level steps."""
    lim = dict(ROOM if setting == "rooms" else HOUSE)
    share = 1.0 if budget is None else RoomScale.at(budget).cap_share
    lim["max_steps"], lim["max_low_steps"] = (max(2, round(lim[k] * share)) for k in ("max_steps", "max_low_steps"))
    return lim
