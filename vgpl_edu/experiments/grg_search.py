"""Chapter 5.4.2's settings: object search in single rooms (the AI2-THOR stand-in, Table 5.5) and in
multi-room houses (the House3D stand-in, Table 5.6), on chapter 3's search task.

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

import dataclasses
import functools
from dataclasses import dataclass
from collections.abc import Sequence
from pathlib import Path
from typing import ClassVar

import numpy as np
import torch

from ..agents import flat, gaple, scene_priors
from ..agents import grg_search as grg_agent
from ..agents.baselines import RandomPolicy
from ..agents.common import TrainConfig
from ..agents.gaple import ApproachConfig
from ..agents.grg_search import GRGSearchConfig
from ..agents.search import MultiSearchTask, SearchTask
from ..budget import Scale
from ..envs.records import EpisodeRecord
from ..evaluation import evaluate, spl, success_rate
from ..graphs.grg import GoalsRelationalGraph
from ..playback import StepRecord, house_records
from ..utils import TorchThreads
from ..utils.checkpoint import SHIPPED_DIR, CacheEntry, ModelCache
from ..utils.executor import run_jobs
from ..utils.stats import NOT_SEPARATED, bootstrap_ci, interval_text, seed_fields, verdict
from ..utils.validity import Family
from ..world import generate
from ..world.catalog import CATALOG, CATEGORY_NAMES, label_of
from ..world.generate import generate_house
from ..world.lattice import goal_poses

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
    """atomic steps of DQN, A2C and SCENE PRIORS"""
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
                  "hier_episodes": 1_500, "tests": 25, "train_seeds": (1, 5, 13)},
        # AI2-THOR: 20 training and 5 test rooms per kind; the dissertation's 100,000 episodes, for a cluster
        "full": {"train_rooms": 20, "test_rooms": 5, "train_houses": 4, "low_steps": 2_000_000,
                 "flat_steps": 5_000_000, "hier_episodes": 100_000, "tests": 100, "train_seeds": (1, 5, 13, 45, 99)},
    }


def _check(name: str, value: str, allowed) -> None:
    if value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(allowed)}; got {value!r}")


def room_seeds(kind: str, split: str, budget: str) -> tuple[int, ...]:
    """The seeds of a kind's training ("seen") or test ("unseen") rooms: training rooms first, the test
    rooms after every training room a budget could use, so the two never meet."""
    _check("kind", kind, ROOM_KINDS)
    _check("split", split, SPLITS)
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
    _check("kind", kind, ROOM_KINDS)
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


def _task(house, goals: tuple[str, ...], kind: dict, images: str, segmenter) -> SearchTask | None:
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
    _check("rooms", rooms, SPLITS)
    _check("goals", goals, SPLITS)
    lim = limits("rooms", budget)
    tasks = [t for kind in ROOM_KINDS for s in room_seeds(kind, rooms, budget)
             if (t := _task(room(s, kind), goal_split(kind)[goals], lim, images, segmenter)) is not None]
    return MultiSearchTask(tuple(tasks))


@functools.lru_cache(maxsize=32)
def multi_room_house(seed: int):
    return generate_house(seed, preset="multi_room")


def house_seeds(setting: str, split: str, budget: str) -> tuple[int, ...]:
    """Table 5.6's houses: "single", one house (both goal splits in it); "multiple", the training
    ("seen") houses or as many unseen ones, disjoint seeds."""
    _check("setting", setting, ("single", "multiple"))
    _check("split", split, SPLITS)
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
        t = _task(h, goals if goals is not None else tuple(h.categories), limits(setting, budget), images, segmenter)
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


def limits(setting: str, budget: str | None = None) -> dict:
    """Sizes, episode cap and low-level steps of a setting (section 5.4.2, Table 5.7), at a budget's
    `cap_share` of the cap and the low-level steps."""
    lim = dict(ROOM if setting == "rooms" else HOUSE)
    share = 1.0 if budget is None else RoomScale.at(budget).cap_share
    lim["max_steps"], lim["max_low_steps"] = (max(2, round(lim[k] * share)) for k in ("max_steps", "max_low_steps"))
    return lim


# ---------------------------------------------------------------- the methods and their models
METHODS_5_5 = ("Random", "SCENE PRIORS", "HRL-GRG")
METHODS_5_6 = ("Random", "DQN", "A2C", "HRL", "HRL-GRG")
HIERARCHICAL = {"HRL": "h-dqn", "HRL-GRG": "hrl-grg"}  # HRL: H-DQN with the actor-critic low level
CHECKPOINTS = Path(__file__).resolve().parents[2] / "data" / "checkpoints" / "grg_search"
SHIPPED = SHIPPED_DIR / "grg_search"
TEST_SEED = 5402
TEST_EPSILON = 0.1  # the authors' code tests the high level with epsilon 0.1


def model_cache(budget: str) -> ModelCache:
    return ModelCache(CHECKPOINTS / budget, SHIPPED / budget)


def low_config(setting: str, budget: str, seed: int) -> ApproachConfig:
    s = RoomScale.at(budget)
    lim = limits(setting)
    return ApproachConfig(size=lim["size"], hidden=lim["low_hidden"], total_steps=s.low_steps, num_envs=s.num_envs,
                          seed=seed)


def hier_config(method: str, setting: str, budget: str, seed: int) -> GRGSearchConfig:
    s = RoomScale.at(budget)
    half = max(1, s.hier_episodes // 2)
    return GRGSearchConfig(method=HIERARCHICAL[method], episodes=s.hier_episodes, num_envs=s.num_envs,
                           max_low_steps=limits(setting, budget)["max_low_steps"], curriculum_episodes=half,
                           eps_episodes=half,
                           learning_starts=min(200, 4 * s.num_envs), seed=seed)


def flat_config(budget: str, seed: int) -> TrainConfig:
    s = RoomScale.at(budget)
    return TrainConfig(steps=s.flat_steps, num_envs=s.num_envs, seed=seed,
                       learning_starts=min(1_000, max(64, s.flat_steps // 4)))


def _key(method: str, setting: str, budget: str, seed: int) -> tuple[str, dict]:
    """A model's cache name and config: what it trains on and with."""
    task = setting_task(SETTINGS[setting]["train"], budget)
    cfg = {"setting": setting, "houses": [t.house.name for t in task.tasks],
           "targets": [list(t.targets) for t in task.tasks],
           "size": task.size, "max_steps": task.max_steps}
    if method == "low":
        cfg["approach"] = dataclasses.asdict(low_config(setting, budget, seed))
    elif method in HIERARCHICAL:
        cfg["grg"] = dataclasses.asdict(hier_config(method, setting, budget, seed))
        cfg["low"] = _key("low", setting, budget, seed)[1]
    else:
        cfg["train"] = dataclasses.asdict(flat_config(budget, seed))
        if method == "SCENE PRIORS":
            cfg["corpus"], cfg["embeddings"] = dataclasses.asdict(scene_priors.CorpusConfig()), EMBEDDINGS
    return model_name(method, setting, seed), cfg


def model_name(method: str, setting: str, seed: int) -> str:
    """A model's file name in the cache and under data/models/grg_search/: "rooms-SCENE_PRIORS-seed5"."""
    return f"{setting}-{method.replace(' ', '_')}-seed{seed}"


def final_training_success(method: str, setting: str, seed: int, budget: str = "paper", share: float = 0.1) -> float:
    """The success rate over the last `share` of a shipped model's training (its per-episode successes,
    or the points of its learning curve for SCENE PRIORS, DQN and A2C): did the method learn at this budget?"""
    path = SHIPPED / budget / f"{model_name(method, setting, seed)}.pt"
    if not path.exists():
        raise FileNotFoundError(f"no shipped {budget} model {path.name} "
                                f"(ship it: reproduce <table> --budget {budget} --ship)")
    extra = torch.load(path, weights_only=True)["extra"]
    values = [float(v) for v in extra["success"]] if "success" in extra else [float(v) for _, v in extra["curve"]]
    last = values[-max(1, round(len(values) * share)):]
    return sum(last) / len(last)


EMBEDDINGS = {"dim": 16, "kind": "svd"}  # SCENE PRIORS' fixed category embeddings (the GloVe stand-in)


def corpus_of(cfg: scene_priors.CorpusConfig):
    """SCENE PRIORS' relation graph and embeddings from an external corpus (never an experiment's room)."""
    graph = scene_priors.corpus_graph(cfg)
    return graph, scene_priors.category_embeddings(graph, EMBEDDINGS["dim"], EMBEDDINGS["kind"])


@functools.lru_cache(maxsize=1)
def corpus():
    """SCENE PRIORS' relation graph and embeddings, from the external corpus (`corpus_of` the default corpus)."""
    return corpus_of(scene_priors.CorpusConfig())


def model_entry(method: str, setting: str, budget: str, seed: int) -> CacheEntry:
    """The cached model of (method, setting, training seed), trained on the first call."""
    name, cfg = _key(method, setting, budget, seed)
    train_spec = SETTINGS[setting]["train"]
    task = setting_task(train_spec, budget)
    low = low_net(setting, budget, seed) if method in HIERARCHICAL else None

    @TorchThreads(1)
    def train():
        if method == "low":
            lc = low_config(setting, budget, seed)
            net, record = gaple.train_approach(lc, low_inputs(train_spec, setting, budget), budget=budget)
            return {"net": net}, record
        if method in HIERARCHICAL:
            agent, episodes = grg_agent.train_grg_search(hier_config(method, setting, budget, seed), task,
                                                         low_config(setting, budget, seed), low, desc=method,
                                                         low_inputs=low_inputs(train_spec, setting, budget))
            nets = {} if agent.high is None else {"high": agent.high}
            return nets, {"grg": agent.grg.state_dict(), "success": [bool(r.success) for r in episodes]}
        if method == "SCENE PRIORS":
            return scene_priors.train_scene_priors(task, flat_config(budget, seed), *corpus())
        net = _flat_net(method, task)
        trainer = flat.train_dqn if method == "DQN" else flat.train_a2c
        _, record = trainer(task, flat_config(budget, seed), desc=method, net=net)
        return {"net": net.net}, record

    return model_cache(budget).get_or_train(name, cfg, family(method), train, seed=seed)


def _flat_net(method: str, task: MultiSearchTask):
    """DQN's or A2C's chapter 3 network over the catalog's channels, on `task`'s tables."""
    net = flat.FlatNet(len(CATEGORY_NAMES), task.target_dim, value=method == "A2C", size=task.size)
    return scene_priors.OnTables(net, task.tables.categories, CATEGORY_NAMES)


@functools.lru_cache(maxsize=8)
def low_inputs(spec: tuple, setting: str, budget: str):
    """The low level's tables (`agents.grg_search.low_tables`) on a `SETTINGS` task, built once per process."""
    return grg_agent.low_tables(setting_task(spec, budget), low_config(setting, budget, 0))


def low_net(setting: str, budget: str, seed: int):
    entry = model_entry("low", setting, budget, seed)
    return entry.load_into(gaple.build_net(low_config(setting, budget, seed)), "net")


# ---------------------------------------------------------------- the trainer families (validity by behaviour)
METHOD_KEYS = ("low", "HRL", "HRL-GRG", "SCENE PRIORS", "DQN", "A2C")  # every trained model's method
PROBE_ROOM = (ROOM_SEED_BASE, "kitchen", ("fridge", "dining_table"))
"""the probes' task: the first training kitchen (seed, kind), two of its goals (docs/ARCHITECTURE.md, Validity)"""
PROBE_LIMITS = {"size": 10, "max_steps": 20, "max_low_steps": 5, "low_hidden": 32}
"""the probes' images, episode cap and N_max^l: a setting's `limits` at their smallest"""
PROBE_LOW = ApproachConfig(size=PROBE_LIMITS["size"], hidden=PROBE_LIMITS["low_hidden"], total_steps=160, num_envs=4,
                           n_steps=5, train_cap=12, seed=0)
"""the probes' low level: the approach policy's pre-training (`low_config`) at its smallest: 8 A2C updates"""
PROBE_HIER = {"episodes": 12, "num_envs": 4, "max_low_steps": PROBE_LIMITS["max_low_steps"], "curriculum_episodes": 40,
              "eps_episodes": 4, "batch_size": 8, "replay_size": 500, "target_update": 4, "learning_starts": 8,
              "seed": 0}
"""HRL's and HRL-GRG's training (`hier_config`) at its smallest: the curriculum below its end (fraction < 1),
epsilon annealed, several high-level updates and target copies"""
PROBE_FLAT = TrainConfig(steps=1_600, num_envs=16, batch_size=16, buffer=2_000, learning_starts=64, target_update=20,
                         seed=0)
"""DQN's, A2C's and SCENE PRIORS' training (`flat_config`) at its smallest that reaches a goal (the sparse reward
is 0 otherwise): 80 episodes, epsilon annealed, 96 DQN updates with 4 target copies, 10 A2C updates"""
PROBE_CORPUS = scene_priors.CorpusConfig(rooms=8)
"""SCENE PRIORS' external corpus at its smallest (two rooms of each kind)"""


def probe_task() -> MultiSearchTask:
    """The probes' search task, built as a setting's (`_task`, `room`): one room, two targets. The room is
    generated anew (not `room`'s cache), so that every run of a probe runs, and records, the generator."""
    seed, kind, goals = PROBE_ROOM
    return MultiSearchTask((_task(room.__wrapped__(seed, kind), goals, PROBE_LIMITS, "ground_truth", None),))


def _probe_low_level(task: MultiSearchTask):
    """The probe's low level, trained as `model_entry` trains "low": its tables and the trained network."""
    tables = grg_agent.low_tables(task, PROBE_LOW)
    net, record = gaple.train_approach(PROBE_LOW, tables, desc="probe")
    record = {k: v for k, v in record.items() if k != "train_seconds"}  # a time, not what it computed
    return tables, net, record


def _probe(method: str) -> tuple[dict, dict]:
    """A few hundred steps of a method's training on the probe's room, through `model_entry`'s trainers; HRL
    and HRL-GRG on the probe's low level, trained first inside the probe (what their training stands on)."""
    task = probe_task()
    if method == "low":
        _, net, record = _probe_low_level(task)
        return {"net": net}, record
    if method in HIERARCHICAL:
        tables, low, _ = _probe_low_level(task)
        cfg = GRGSearchConfig(method=HIERARCHICAL[method], **PROBE_HIER)
        agent, episodes = grg_agent.train_grg_search(cfg, task, PROBE_LOW, low, desc="probe", low_inputs=tables)
        nets = {} if agent.high is None else {"high": agent.high}
        return nets, {"grg": agent.grg.state_dict(), "success": [bool(r.success) for r in episodes],
                      "steps": [r.steps for r in episodes]}
    if method == "SCENE PRIORS":
        nets, record = scene_priors.train_scene_priors(task, PROBE_FLAT, *corpus_of(PROBE_CORPUS), desc="probe")
        return nets, record
    net = _flat_net(method, task)
    _, record = (flat.train_dqn if method == "DQN" else flat.train_a2c)(task, PROBE_FLAT, desc="probe", net=net)
    return {"net": net.net}, record


def family(method: str) -> Family:
    """The trainer family of a method's models (every setting): "grg/low", "grg/HRL-GRG", ... (`METHOD_KEYS`)."""
    if method not in METHOD_KEYS:
        raise ValueError(f"unknown grg_search model {method!r}; known: {', '.join(METHOD_KEYS)}")
    return Family(f"grg/{method}", functools.partial(_probe, method))


def families() -> list[Family]:
    """Every trainer family of the chapter (`python -m vgpl_edu validity` runs their probes)."""
    return [family(m) for m in METHOD_KEYS]


def manifest_family(meta: dict) -> Family:
    """The trainer family of a shipped model, from its manifest's name (`model_name`: setting, method, seed)."""
    name, setting = meta["name"], meta["config"]["setting"]
    by_name = {m.replace(" ", "_"): m for m in METHOD_KEYS}
    middle = name[len(setting) + 1:name.rfind("-seed")] if name.startswith(f"{setting}-") else None
    if middle not in by_name:
        raise ValueError(f"manifest {name!r}: not a model of grg_search's methods ({', '.join(METHOD_KEYS)})")
    return family(by_name[middle])


def policy_on(method: str, setting: str, spec: tuple, budget: str, seed: int):
    """A trained method acting on another task of its setting (`SETTINGS` spec): a policy for
    `evaluate`, or (HRL, HRL-GRG) the agent for `evaluate_grg_search`."""
    task = setting_task(spec, budget)
    if method == "Random":
        return RandomPolicy(gaple.NUM_ACTIONS, seed=seed)
    entry = model_entry(method, setting, budget, seed)
    if method in HIERARCHICAL:
        cfg = hier_config(method, setting, budget, seed)
        high = grg_agent.build_high(cfg, task)
        if high is not None:
            entry.load_into(high, "high")
        grg = GoalsRelationalGraph.from_state_dict(entry.extra["grg"])
        return grg_agent.GRGSearchAgent(cfg, task, low_config(setting, budget, seed), low_net(setting, budget, seed),
                                        grg=grg, high=high, low_inputs=low_inputs(spec, setting, budget))
    if method == "SCENE PRIORS":
        graph, emb = corpus()
        net = scene_priors.ScenePriorsNet(graph, emb, gaple.NUM_ACTIONS, size=task.size)
        return scene_priors.scene_priors_policy(task, entry.load_into(net, "net"), seed=seed)
    wrapped = _flat_net(method, task)
    entry.load_into(wrapped.net, "net")
    return flat.FlatPolicy(task, wrapped.eval(), epsilon=0.05, seed=seed)


@TorchThreads(1)
def test_cell(method: str, setting: str, cell: tuple[str, str], budget: str, seed: int) -> dict:
    """A method's model of a training seed on one test cell's fixed tasks: {"SR", "SPL", "episodes"}."""
    spec = SETTINGS[setting]["cells"][cell]
    task = setting_task(spec, budget)
    tests = task.test_tasks(RoomScale.at(budget).tests, TEST_SEED)
    actor = policy_on(method, setting, spec, budget, seed)
    if method in HIERARCHICAL:
        records = grg_agent.evaluate_grg_search(actor, tests, seed=seed, epsilon=TEST_EPSILON)
    else:
        env = task.env(len(tests))
        records = evaluate(actor, env, len(tests), seed=seed, tasks=tests, progress=False).records
        env.close()
    return {"SR": success_rate(records), "SPL": spl(records), "episodes": len(records)}


test_cell.__test__ = False  # a test run, not a pytest test


# ---------------------------------------------------------------- the tables
def train_job(method: str, setting: str, budget: str, seed: int) -> None:
    """Train one model into the cache, or find it there (an executor's job)."""
    model_entry(method, setting, budget, seed)


def _learned(methods) -> list[str]:
    """The models `methods` need, the low levels first (each hierarchical method stands on one)."""
    return (["low"] if any(m in HIERARCHICAL for m in methods) else []) + [m for m in methods if m != "Random"]


def train_missing(methods, settings, budget: str, seeds, options=None) -> int:
    """Train what the cache lacks on `options`' executor: the low levels, then the methods' models."""
    cache, where = model_cache(budget), {} if options is None else {"executor": options.executor,
                                                                      "workers": options.workers}
    keys = _learned(methods)
    count = 0
    for group, desc in ((keys[:1] if keys[:1] == ["low"] else [], "low-level pre-trainings"),
                        ([k for k in keys if k != "low"], "trainings")):
        jobs = [(m, st, budget, s) for st in settings for s in seeds for m in group
                if cache.lookup(*_key(m, st, budget, s), family(m)) is None]
        run_jobs(train_job, jobs, desc=desc, **where)
        count += len(jobs)
    return count


def test_results(methods, settings, budget: str, seeds, options=None) -> dict[tuple, dict]:
    """{(method, setting, cell, seed): {"SR", "SPL", "episodes"}} of every test, on `options`' executor."""
    where = {} if options is None else {"executor": options.executor, "workers": options.workers}
    jobs = [(m, st, cell, budget, s) for st in settings for cell in SETTINGS[st]["cells"] for m in methods
            for s in seeds]
    out = run_jobs(test_cell, jobs, desc="tests", **where)
    return {(m, st, cell, s): r for (m, st, cell, _, s), r in zip(jobs, out)}


@dataclass(frozen=True)
class GRGSearchTable:
    """Table 5.5 (rooms: improvement over Random) or 5.6 (a house, and several): methods, settings."""

    TRAINING_SEEDS: ClassVar[bool] = True

    NAME: str
    DESCRIPTION: str
    methods: tuple[str, ...]
    settings: tuple[str, ...]
    DISSERTATION: tuple

    def seeds(self, budget: str, options=None) -> list[int]:
        return list(getattr(options, "seeds", None) or RoomScale.at(budget).train_seeds)

    def train_models(self, budget: str, options=None) -> int:
        """Train (or find) every model, each looked up here so that `reproduce --ship` ships them all."""
        seeds = self.seeds(budget, options)
        trained = train_missing(self.methods, self.settings, budget, seeds, options)
        for st in self.settings:
            for s in seeds:
                for m in _learned(self.methods):
                    model_entry(m, st, budget, s)
        return trained

    def full_estimate(self, result: dict | None = None) -> dict:
        """Estimated cost at `full`: each shipped `paper` model's training time times the ratio of its
        training length (atomic steps of the low level and the flat methods, episodes of HRL and
        HRL-GRG), over the settings and seeds. Time grows about linearly with the length, and the
        step's cost does not grow with the number of rooms, so this is an estimate."""
        paper, full = RoomScale.at("paper"), RoomScale.at("full")
        cache, seconds, paper_seconds, trainings = model_cache("paper"), 0.0, 0.0, 0
        for st in self.settings:
            for seed in self.seeds("paper"):
                for m in _learned(self.methods):
                    t = cache.train_seconds(model_name(m, st, seed))
                    if t is None:
                        raise ValueError(f"no paper model {m!r} of setting {st}, seed {seed} to time: ship the paper "
                                         f"models first (`reproduce {self.NAME} --budget paper --ship`)")
                    field = "low_steps" if m == "low" else "hier_episodes" if m in HIERARCHICAL else "flat_steps"
                    ratio = getattr(full, field) / getattr(paper, field)
                    seconds, paper_seconds, trainings = seconds + t * ratio, paper_seconds + t, trainings + 1
        n_full, n_paper = len(full.train_seeds), len(self.seeds("paper"))
        return {"table": self.NAME, "trainings": trainings * n_full // n_paper,
                "paper_core_hours": round(paper_seconds / 3600, 2),
                "full_core_hours": round(seconds * n_full / n_paper / 3600, 1),
                "basis": f"paper training times x the ratio of the training lengths ({full.low_steps:,} low-level "
                         f"and {full.flat_steps:,} flat atomic steps, {full.hier_episodes:,} hierarchical episodes "
                         f"at full), {n_full} seeds"}

    def run(self, budget: str, options=None) -> tuple[list[dict], list[int], dict]:
        seeds = self.seeds(budget, options)
        train_missing(self.methods, self.settings, budget, seeds, options)
        results = test_results(self.methods, self.settings, budget, seeds, options)
        rows = []
        for st in self.settings:
            for cell in SETTINGS[st]["cells"]:
                for m in self.methods:
                    row = {"method": m, "scenario": cell[0], "split": cell[1], "setting": st}
                    for k in ("SR", "SPL"):
                        row |= seed_fields(k, [results[(m, st, cell, s)][k] for s in seeds])
                        if self.NAME == "table5.5" and m != "Random":  # the improvement over Random, per seed
                            row |= seed_fields(f"{k}_gain", [results[(m, st, cell, s)][k]
                                                             - results[("Random", st, cell, s)][k] for s in seeds])
                    row["n_seeds"], row["episodes"] = len(seeds), results[(m, st, cell, seeds[0])]["episodes"]
                    rows.append(row)
        return rows, seeds, {"scale": dataclasses.asdict(RoomScale.at(budget)), "claims": claims(self.NAME, rows)}

    def format(self, result: dict) -> str:
        from . import side_by_side

        metrics = ("SR_gain", "SPL_gain") if self.NAME == "table5.5" else ("SR", "SPL")
        lines = [f"{r['method']:<13} {r['scenario']:<16} {r['split']:<13} "
                 + "  ".join(f"{k} {interval_text(r.get(k), r.get(k + '_ci'))}" for k in metrics)
                 for r in result["rows"]
                 if r.get(metrics[0]) is not None]
        return "\n\n".join([str(side_by_side(result, metrics)),
                            f"Means over the training seeds {result['provenance']['seeds']} with 95% intervals:\n"
                            + "\n".join(lines), "Claims:\n" + format_claims(result["claims"])])


def _row(rows: list[dict], method: str, scenario: str, split: str) -> dict:
    for r in rows:
        if (r["method"], r["scenario"], r["split"]) == (method, scenario, split):
            return r
    raise ValueError(f"no row for {method!r} in {scenario} / {split}")


def _paired(a: dict, b: dict, key: str, c: dict | None = None, d: dict | None = None) -> list[float]:
    """Per-seed a - b (or (a - b) - (c - d)) of a metric, over the seeds defined in all of them."""
    rows = [x for x in (a, b, c, d) if x is not None]
    values = zip(*(r[f"{key}_seeds"] for r in rows))
    out = []
    for v in values:
        if None not in v:
            out.append(v[0] - v[1] if len(v) == 2 else (v[0] - v[1]) - (v[2] - v[3]))
    return out


def _positive(diffs: list[float]) -> str:
    """"the difference is above 0", from its 95% bootstrap interval over the seeds."""
    return verdict(bootstrap_ci(diffs), (0.0, 0.0)) if diffs else NOT_SEPARATED


def claims(table: str, rows: list[dict]) -> list[dict]:
    """The dissertation's claims on our rows, each with its verdict (paired over the training seeds)."""
    out = []
    if table == "table5.5":
        for scenario in ("seen rooms", "unseen rooms"):
            for split in ("seen goals", "unseen goals"):
                ours, theirs = _row(rows, "HRL-GRG", scenario, split), _row(rows, "SCENE PRIORS", scenario, split)
                for k in ("SR", "SPL"):
                    out.append({"claim": f"{scenario}, {split}: HRL-GRG improves {k} over Random more than "
                                         "SCENE PRIORS",
                                "verdict": _positive(_paired(ours, theirs, k))})
            cell = {(m, sp): _row(rows, m, scenario, sp) for m in ("HRL-GRG", "SCENE PRIORS")
                    for sp in ("seen goals", "unseen goals")}
            gap = _paired(cell["HRL-GRG", "unseen goals"], cell["SCENE PRIORS", "unseen goals"], "SR",
                          cell["HRL-GRG", "seen goals"], cell["SCENE PRIORS", "seen goals"])
            out.append({"claim": f"{scenario}: HRL-GRG's SR lead over SCENE PRIORS is larger on unseen goals than "
                                 "on seen",
                        "verdict": _positive(gap)})
            drop = _paired(cell["SCENE PRIORS", "seen goals"], cell["SCENE PRIORS", "unseen goals"], "SR")
            out.append({"claim": f"{scenario}: SCENE PRIORS' SR drops from seen to unseen goals",
                        "verdict": _positive(drop)})
    if table == "table5.6":
        for scenario, split in (("single house", "unseen goals"), ("multiple houses", "unseen houses")):
            ours = _row(rows, "HRL-GRG", scenario, split)
            for other in [m for m in METHODS_5_6 if m != "HRL-GRG"]:
                out.append({"claim": f"{scenario}, {split}: HRL-GRG's SR above {other}'s",
                            "verdict": _positive(_paired(ours, _row(rows, other, scenario, split), "SR"))})
        for m in ("DQN", "A2C", "HRL"):
            drop = _paired(_row(rows, m, "single house", "seen goals"), _row(rows, m, "single house", "unseen goals"),
                           "SR")
            out.append({"claim": f"single house: {m}'s SR drops from seen to unseen goals", "verdict": _positive(drop)})
    return out


def format_claims(found: list[dict]) -> str:
    return "\n".join(f"- {c['claim']}: {c['verdict']}" for c in found)


def _diss(method, scenario, split, **values):
    return {"method": method, "scenario": scenario, "split": split, **values}


TABLE_5_5 = GRGSearchTable(
    "table5.5", "HRL-GRG and SCENE PRIORS in single rooms: improvement over Random in SR and SPL, seen / unseen rooms "
                "x seen / unseen goals", METHODS_5_5, ("rooms",),
    tuple(_diss(m, sc, sp, SR_gain=g[0], SPL_gain=g[1]) for m, gains in (
        ("SCENE PRIORS", ((0.25, 0.16), (0.08, 0.07), (0.18, 0.11), (0.12, 0.06))),
        ("HRL-GRG", ((0.37, 0.24), (0.33, 0.23), (0.33, 0.21), (0.38, 0.23))))
        for (sc, sp), g in zip(SETTINGS["rooms"]["cells"], gains)))

TABLE_5_6 = GRGSearchTable(
    "table5.6", "Every method in one house (seen / unseen goals) and in several (seen / unseen houses): SR and SPL",
    METHODS_5_6, ("house", "houses"),
    tuple(_diss(m, sc, sp, SR=v[0], SPL=v[1]) for m, values in (
        ("Random", ((0.20, 0.05), (0.23, 0.04), (0.39, 0.03), (0.60, 0.05))),
        ("DQN", ((0.58, 0.27), (0.18, 0.05), (0.42, 0.06), (0.39, 0.04))),
        ("A2C", ((0.53, 0.18), (0.27, 0.09), (0.48, 0.03), (0.47, 0.03))),  # the dissertation's A3C
        ("HRL", ((0.77, 0.15), (0.05, 0.00), (0.43, 0.05), (0.28, 0.02))),
        ("HRL-GRG", ((0.88, 0.33), (0.79, 0.21), (0.76, 0.20), (0.62, 0.10))))
        for (sc, sp), v in zip([*SETTINGS["house"]["cells"], *SETTINGS["houses"]["cells"]], values)))


# ---------------------------------------------------------------- Figure 5.6: what the GRG learned
STRONG = 0.5  # Figure 5.6 draws the edges with weight >= 0.5


def true_relations() -> set[frozenset]:
    """The generator's placement relations (`world.generate.RELATIONS`) as unordered category pairs."""
    return {frozenset((dependent, anchor)) for dependent, (anchor, _) in generate.RELATIONS.items()}


def same_room_pairs() -> set[frozenset]:
    """The category pairs that can stand in one room: they share a room type in the catalog
    (`Category.rooms`). Every placement relation is one of them; most of them are not relations."""
    return {frozenset((a.name, b.name)) for i, a in enumerate(CATALOG) for b in CATALOG[i + 1:]
            if set(a.rooms) & set(b.rooms)}


def strong_edges(grg: GoalsRelationalGraph, threshold: float = STRONG) -> list[tuple[str, str, float]]:
    """The learned edges i -> j (two categories, i != j) with w_ij >= threshold, strongest first."""
    w, K = grg.weights(), len(CATEGORY_NAMES)
    edges = [(CATEGORY_NAMES[i], CATEGORY_NAMES[j], round(float(w[i, j]), 3)) for i in range(K) for j in range(K)
             if i != j and w[i, j] >= threshold]
    return sorted(edges, key=lambda e: -e[2])


def compare_relations(edges, relations) -> dict[str, list[tuple[str, str]]]:
    """Learned edges (a, b, w) against true relations (pairs), both taken as unordered pairs:
    `found` (learned and true), `spurious` (learned, not true) and `missed` (true, not learned),
    each sorted, a pair written in alphabetical order."""
    learned = {frozenset(e[:2]) for e in edges}
    truth = {frozenset(p) for p in relations}
    as_list = lambda pairs: sorted(tuple(sorted(p)) for p in pairs)  # noqa: E731
    return {"found": as_list(learned & truth), "spurious": as_list(learned - truth), "missed": as_list(truth - learned)}


def _share(edges, pairs: set[frozenset]) -> float | None:
    return sum(frozenset(e[:2]) in pairs for e in edges) / len(edges) if edges else None


class Figure56:
    """Figure 5.6: the object relations HRL-GRG's GRG learned in the training houses (Table 5.6's
    multiple houses), beside the relations the generator placed objects by. Two shares of the
    strong edges, each against chance (its share of all category pairs): true placement relations,
    and pairs that can stand in one room (a weaker relation a house search can also use)."""

    TRAINING_SEEDS: ClassVar[bool] = True
    NAME = "fig5.6"
    DESCRIPTION = "The GRG's learned object relations (edges w >= 0.5) against the generator's relations"
    DISSERTATION: tuple = ()

    def run(self, budget: str, options=None) -> tuple[list[dict], list[int], dict]:
        seeds = TABLE_5_6.seeds(budget, options)
        train_missing(("HRL-GRG",), ("houses",), budget, seeds, options)
        truth, rooms = true_relations(), same_room_pairs()
        per_seed = {}
        for s in seeds:
            grg = GoalsRelationalGraph.from_state_dict(model_entry("HRL-GRG", "houses", budget, s).extra["grg"])
            per_seed[str(s)] = strong_edges(grg)
        K = len(CATEGORY_NAMES)
        pairs = K * (K - 1) / 2
        chance, room_chance = len(truth) / pairs, len(rooms) / pairs  # shares of all category pairs
        shares = [_share(per_seed[str(s)], truth) for s in seeds]
        room_shares = [_share(per_seed[str(s)], rooms) for s in seeds]
        row = {"method": "HRL-GRG", "setting": "houses", "chance": round(chance, 4), "room_chance": round(room_chance, 4),
               "strong_edges": [len(per_seed[str(s)]) for s in seeds]}
        row |= seed_fields("true_share", shares) | seed_fields("room_share", room_shares)
        claims = [{"claim": f"the GRG's strong edges (w >= {STRONG}) are true relations more often than chance "
                            f"({chance:.3f})",
                   "verdict": _positive([v - chance for v in shares if v is not None])},
                  {"claim": f"the GRG's strong edges join categories that share a room type more often than chance "
                            f"({room_chance:.3f})",
                   "verdict": _positive([v - room_chance for v in room_shares if v is not None])}]
        return [row], seeds, {"edges": per_seed, "relations": sorted(sorted(p) for p in truth), "claims": claims}

    def format(self, result: dict) -> str:
        row = result["rows"][0]
        lines = [f"true share of the strong edges {interval_text(row['true_share'], row['true_share_ci'])} "
                 f"(chance {row['chance']:.3f}), strong edges per seed {row['strong_edges']}"]
        lines.append(f"same-room share {interval_text(row['room_share'], row['room_share_ci'])} "
                     f"(chance {row['room_chance']:.3f})")
        lines += [f"{c['claim']}: {c['verdict']}" for c in result["claims"]]
        for seed, edges in result["edges"].items():
            lines.append(f"seed {seed}: " + ", ".join(f"{a} -> {b} {w}" for a, b, w in edges[:12]))
        return "\n".join(lines)


FIG_5_6 = Figure56()


# ---------------------------------------------------------------- Random's success and the goal region
def random_walk_success(spec: tuple, budget: str, goal_k: int = 5, seed: int = 0, walks: int = 20) -> dict:
    """How often a uniformly random walk solves a setting's fixed test tasks within its cap, when the
    goal poses are the views with at least the `goal_k`-th largest target area
    (`world.lattice.goal_poses`; the tables use 5). The walk runs on each house's transition table
    with the env's success test (standing on a goal pose), so goal_k=5 is the tables' Random, up to
    the draw of the actions; each test is walked `walks` times, so SR is close to its expectation.
    Returns {"SR", "goal_poses" (mean per test), "poses" (mean per house)}."""
    if goal_k < 1 or walks < 1:
        raise ValueError(f"goal_k and walks must be at least 1; got {goal_k}, {walks}")
    task = setting_task(spec, budget)
    tests = task.test_tasks(RoomScale.at(budget).tests, TEST_SEED)
    cap = task.max_steps
    rng = np.random.default_rng(seed)
    solved, goal_counts = [], []
    for h, house_task_ in enumerate(task.tasks):
        ctx = house_task_.context
        mine = [t for t in tests if t["house"] == h]
        if not mine:
            continue
        goals = np.zeros((len(mine), len(ctx.lattice)), dtype=bool)
        for i, t in enumerate(mine):
            ids = goal_poses(ctx.table.areas[:, label_of(t["target"])], goal_k)
            goals[i, ids] = True
            goal_counts.append(ids.size)
        goals = np.repeat(goals, walks, axis=0)  # each test's walks side by side
        pose = np.repeat([t["start"] for t in mine], walks)
        done = np.zeros(pose.size, dtype=bool)
        rows = np.arange(pose.size)
        for _ in range(cap):
            pose = ctx.lattice.next_pose[pose, rng.integers(ctx.lattice.next_pose.shape[1], size=pose.size)]
            done |= goals[rows, pose]
        solved += done.tolist()
    return {"SR": round(float(np.mean(solved)), 4), "goal_poses": round(float(np.mean(goal_counts)), 2),
            "poses": round(float(np.mean([len(t.context.lattice) for t in task.tasks])), 1)}


RANDOM_WALK_GOAL_K = (5, 20, 100)  # 5: the tables' goal region; larger: looser ones


def random_walk_table(budget: str, goal_ks=RANDOM_WALK_GOAL_K, table: dict | None = None, seed: int = 0,
                      walks: int = 20) -> str:
    """A markdown table of `random_walk_success` in Table 5.6's four cells, one column per goal_k.
    With `table` (a Table 5.6 result at the same budget) also its Random SR and the dissertation's."""
    head = ["setting", "goals / houses", "poses per house"] + [f"SR, goal_k={k} (goal poses)" for k in goal_ks]
    if table is not None:
        head += ["Random SR in the table", "Random SR dissertation"]
        ours = {(r["scenario"], r["split"]): r for r in table["rows"] if r["method"] == "Random"}
        theirs = {(r["scenario"], r["split"]): r for r in table["dissertation"] if r["method"] == "Random"}
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for setting in ("house", "houses"):
        for cell, spec in SETTINGS[setting]["cells"].items():
            runs = [random_walk_success(spec, budget, k, seed, walks) for k in goal_ks]
            row = [*cell, f"{runs[0]['poses']:,.0f}"] + [f"{r['SR']:.2f} ({r['goal_poses']:.0f})" for r in runs]
            if table is not None:
                row += [interval_text(ours[cell]["SR"], ours[cell]["SR_ci"]), f"{theirs[cell]['SR']:.2f}"]
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)



# ---------------------------------------------------------------- playback: one test episode beside a baseline's
PLAYBACK_BASELINE = {"rooms": "SCENE PRIORS", "house": "HRL", "houses": "HRL"}
"""The method a setting's table sets against HRL-GRG, shown beside it in an animation: Table 5.5's SCENE PRIORS in
the rooms; in Table 5.6's houses HRL, the same hierarchy without the GRG."""


def playback_baseline(setting: str, budget: str, seed: int = 1) -> str:
    """The baseline an animation shows beside HRL-GRG: `PLAYBACK_BASELINE[setting]` where its `budget` model of
    training seed `seed` is shipped (data/models/grg_search/<budget>/), else Random, which needs no model (so that a
    budget without shipped models, smoke, trains nothing for the picture)."""
    _check("setting", setting, tuple(SETTINGS))
    method = PLAYBACK_BASELINE[setting]
    return method if (SHIPPED / budget / f"{model_name(method, setting, seed)}.pt").exists() else "Random"


@TorchThreads(1)
def cell_episode(method: str, setting: str, cell: tuple[str, str], budget: str, seed: int, k: int = 0
                 ) -> tuple[EpisodeRecord, list[str] | None]:
    """Episode k of a test cell's fixed list (the tasks `test_cell` runs: the same house, target and start for every
    method), run alone by a method's model of training seed `seed` and reset with the seed `test_cell` gives that
    episode (seed + k). Returns its record and, for HRL and HRL-GRG, the sub-goal of each step (`run_episodes`'
    `subgoals`: a category or "random"); None for the flat methods."""
    spec = SETTINGS[setting]["cells"][cell]
    task = setting_task(spec, budget)
    tests = task.test_tasks(RoomScale.at(budget).tests, TEST_SEED)
    if not 0 <= k < len(tests):
        raise ValueError(f"k must be in [0, {len(tests)}): the cell's test episodes at {budget}; got {k}")
    actor = policy_on(method, setting, spec, budget, seed)
    if method in HIERARCHICAL:
        labels: list = []
        record = grg_agent.evaluate_grg_search(actor, [tests[k]], seed=seed + k, epsilon=TEST_EPSILON,
                                               subgoals=labels)[0]
        return record, labels[0]
    env = task.env(1)
    try:
        record = evaluate(actor, env, 1, seed=seed + k, tasks=[tests[k]], progress=False).records[0]
    finally:
        env.close()
    return record, None


def option_name(subgoal: str) -> str:
    """A sub-goal as the option it runs: "approach <category>", or "random" (the random low level)."""
    return subgoal if subgoal == "random" else f"approach {subgoal}"


def grg_plans(agent: grg_agent.GRGSearchAgent, target: str, subgoals: Sequence[str]) -> list[tuple[str, ...] | None]:
    """The GRG's plan tau*(sg, g) from each step's sub-goal (a category, or "random") to the target g, as node names
    (node K is "random"): the path whose categories after sg end the option early when they appear. None where
    C(tau*) = 0 (no plan) and everywhere for a method that plans on no GRG (HRL)."""
    if not agent.cfg.flags.uses_grg:
        return [None] * len(subgoals)
    names = [*agent.nodes.categories, "random"]
    goal, plans = agent.nodes.node(target), {}
    for s in set(subgoals):
        path, value = agent.grg.plan(names.index(s), goal)
        plans[s] = tuple(names[v] for v in path) if value > 0 else None
    return [plans[s] for s in subgoals]


def search_playback(task: MultiSearchTask, record: EpisodeRecord, subgoals: Sequence[str] | None = None,
                    agent: grg_agent.GRGSearchAgent | None = None, max_steps: int | None = None) -> list[StepRecord]:
    """One search episode of `task` (an `EpisodeRecord` of its test loop) as playback records
    (`playback.house_records`): its house and lattice, the target's goal poses and goal test, and with `subgoals`
    (one per action, `run_episodes`' list) the option of each step, named as in `plot_option_trajectory`
    (`option_name`), with `agent` also the GRG's plan of each step (`grg_plans`): at t >= 1 the option that chose
    the action into step t, at t = 0 the first option (proposed at the start), as the other chapters' playbacks
    show them. `max_steps` keeps the first max_steps actions."""
    if not 0 <= record.house < len(task.tasks):
        raise ValueError(f"the record's house {record.house!r} is not one of the task's {len(task.tasks)} houses")
    path = list(record.path)
    if subgoals is not None and len(subgoals) != len(path) - 1:
        raise ValueError(f"subgoals: {len(subgoals)} for {len(path) - 1} actions (one per action)")
    options = plans = None
    if subgoals is not None:
        subs = list(subgoals)
        subs = subs[:1] + subs  # the start shows the first option
        options = [option_name(s) for s in subs] if subs else [None]
        if agent is not None:
            plans = grg_plans(agent, record.target, subs) if subs else [None]
    house = task.tasks[record.house]
    ids, flags, _ = house.context.goals(record.target)
    return house_records(house.house, house.context.lattice, path, record.target, goals=ids, is_goal=flags,
                         options=options, grg_paths=plans,
                         max_steps=None if max_steps is None else max(int(max_steps), 0))
