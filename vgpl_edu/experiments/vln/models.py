"""Section 6.1's methods and models: the learned methods and the test's metrics, the dataset's and the training's
sizes per budget (`VLNScale`, `VLNTrainScale`), an agent's config and cache name, the episodes of a batch, the
training (`train_agent`), the trainer families (validity by behaviour) and the model cache (`CHAPTER`:
data/checkpoints/vln/<budget>/, shipped under data/models/vln/<budget>/; `model_entry`, `train_missing`)."""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ...agents import vln as agent_module
from ...agents.vln import VLNAgent, VLNConfig
from ...budget import Scale, get_budget, is_quiet
from ...envs import vln as world, vln_data
from ...envs.vln_batch import VLNBatch
from ...envs.vln_data import VLNSizes
from ...utils import TorchThreads
from ...utils.checkpoint import CacheEntry, ModelCache, sha256_file
from ...utils.seeding import DISSERTATION_SEEDS
from ...utils.validity import ChapterFamilies, Family
from ..base import Chapter

CHAPTER = Chapter("vln")  # data/checkpoints/vln/<budget>/, shipped: data/models/vln/<budget>/
METHODS = ("shortest path", "random walk", "follower", "hierarchical", "hierarchical, no extra data")
LEARNED = {  # method -> its VLNConfig fields: the ablation is a flag
    "follower": {"model": "follower"},
    "hierarchical": {"model": "hierarchical", "extra_low_level": True},
    "hierarchical, no extra data": {"model": "hierarchical", "extra_low_level": False},
}
SPLITS = {"val seen": "val_seen", "val unseen": "val_unseen"}  # row name -> data split
METRICS = ("SR", "SPL", "NE", "OSR")
RATES = ("SR", "OSR")  # the metrics that are success rates over a split's episodes (`seed_fields`' trials)
TEST_SEED = 6100  # the random walk's draws


@dataclass(frozen=True)
class VLNScale(Scale, VLNSizes):
    """The VLN dataset's sizes at a budget (`envs.vln_data.VLNSizes`; `python -m vgpl_edu vln-data`
    writes them to data/vln/<budget>/)."""

    BUDGETS = {
        "smoke": {"train_houses": 2, "unseen_houses": 1, "train_routes": 6, "val_seen_routes": 2,
                  "val_unseen_routes": 4, "object_routes": 6},
        "lesson": {"train_houses": 6, "unseen_houses": 2, "train_routes": 40, "val_seen_routes": 8,
                   "val_unseen_routes": 20, "object_routes": 40},
        "paper": {"train_houses": 12, "unseen_houses": 4, "train_routes": 60, "val_seen_routes": 10,
                  "val_unseen_routes": 30, "object_routes": 60},
        "full": {"train_houses": 40, "unseen_houses": 10, "train_routes": 100, "val_seen_routes": 20,
                 "val_unseen_routes": 50, "object_routes": 100},
    }


@dataclass(frozen=True)
class VLNTrainScale(Scale):
    """How long each agent trains at a budget (the data's sizes: `VLNScale`)."""

    teacher_iterations: int
    """batches of imitation with teacher forcing"""
    student_iterations: int
    """batches of imitation with student forcing"""
    batch: int
    """episodes per batch"""
    train_seeds: tuple[int, ...]
    """training seeds: one model per (method, seed)"""

    BUDGETS = {"smoke": {"teacher_iterations": 3, "student_iterations": 3, "batch": 8, "train_seeds": (1,)},
               "lesson": {"teacher_iterations": 500, "student_iterations": 500, "batch": 32, "train_seeds": (1, 5)},
               "paper": {"teacher_iterations": 1500, "student_iterations": 1500, "batch": 32,
                         "train_seeds": DISSERTATION_SEEDS},
               "full": {"teacher_iterations": 5000, "student_iterations": 5000, "batch": 64,
                        "train_seeds": DISSERTATION_SEEDS}}


def method_id(method: str) -> str:
    """A method's name in a cache name or claim id: "hierarchical, no extra data" -> "hierarchical_no_extra_data"."""
    return method.replace(",", "").replace(" ", "_")


def model_name(method: str, seed: int) -> str:
    return f"{method_id(method)}-seed{seed}"


def agent_config(method: str, budget: str, seed: int) -> VLNConfig:
    """The VLNConfig of a method at a budget and training seed."""
    if method not in LEARNED:
        raise ValueError(f"method must be one of {', '.join(LEARNED)}; got {method!r}")
    s = VLNTrainScale.at(budget)
    return VLNConfig(**LEARNED[method], teacher_iterations=s.teacher_iterations,
                     student_iterations=s.student_iterations, batch=s.batch, seed=seed)


def data_fingerprint(budget: str) -> dict:
    """The training data a model learns from: the sha256 of the budget's committed files."""
    folder = vln_data.dataset_folder(budget)
    return {name: sha256_file(folder / name)[:16] for name in ("train.json", "objects.json", "vocab.json")}


def model_config(method: str, budget: str, seed: int) -> dict:
    return {"agent": asdict(agent_config(method, budget, seed)), "data": data_fingerprint(budget)}


def episodes(routes: list) -> list[tuple]:
    """Every (route, instruction index) of some routes: one VLN episode each."""
    return [(r, i) for r in routes for i in range(len(r.instructions))]


def episode_batch(pairs: list[tuple], vocab) -> VLNBatch:
    """The episodes `pairs` ((route, instruction index), `episodes`) as one VLNBatch."""
    return VLNBatch([r for r, _ in pairs], vocab, instruction_index=[i for _, i in pairs])


def _sampler(routes: list, vocab, batch: int):
    """make_batch(rng): `batch` episodes drawn uniformly from every (route, instruction) of `routes`."""
    pairs = episodes(routes)

    def make(rng: np.random.Generator) -> VLNBatch:
        return episode_batch([pairs[k] for k in rng.integers(len(pairs), size=batch)], vocab)
    return make


def train_agent(cfg: VLNConfig, data: str, budget: str | None = None) -> tuple[dict, dict]:
    """Train one agent on the training routes of `data/vln/<data>/` (and its object routes, with
    `cfg.extra_low_level`): ({"net": the agent}, its record: loss and phase per batch, the vocabulary's size).
    `budget` only labels the progress bar."""
    routes, vocab = vln_data.load_dataset(data), vln_data.load_vocab(data)
    extra = _sampler(vln_data.load_object_routes(data), vocab, cfg.batch) if cfg.extra_low_level else None
    agent, record = agent_module.train(cfg, _sampler(routes["train"], vocab, cfg.batch), len(vocab),
                                       world.FEATURE_DIM + world.ANGLE_DIM, is_quiet(budget), extra)
    return {"net": agent}, {"loss": record["loss"], "phase": record["phase"], "vocab_size": len(vocab)}


# ---------------------------------------------------------------- the trainer families (validity by behaviour)
PROBE_DATA = "smoke"  # the probes train on the committed smoke routes (data/vln/smoke/)
PROBE_TRAIN = {"teacher_iterations": 4, "student_iterations": 4, "batch": 4, "seed": 0}
"""the probes' training (`agent_config`) at its smallest: four batches of each phase, so that with the extra data
both phases also see object-route batches (every other batch) (docs/ARCHITECTURE.md, Validity)"""


def _probe(method: str) -> tuple[dict, dict]:
    """A few batches of a method's training (`train_agent`, as `_train` runs it), teacher then student forcing.
    The record keeps the losses (and phases), not the vocabulary's size: a constant of the data, it would
    outweigh the losses in the record's fingerprint."""
    nets, record = train_agent(VLNConfig(**LEARNED[method], **PROBE_TRAIN), PROBE_DATA)
    return nets, {k: v for k, v in record.items() if k != "vocab_size"}


family = ChapterFamilies("vln", tuple(LEARNED), _probe)
"""the trainer families, one per learned method: ``family("follower")`` is "vln/follower", ``families()``
every one (`python -m vgpl_edu validity` runs their probes)"""
families = family.all


def manifest_family(meta: dict) -> Family:
    """The trainer family of a shipped model, from its manifest's agent config (model and the extra-data flag)."""
    agent = meta["config"]["agent"]
    found = [m for m, fields in LEARNED.items()
             if all(agent.get(k, False) == v for k, v in {"extra_low_level": False, **fields}.items())]
    if len(found) != 1:
        raise ValueError(f"manifest {meta.get('name')!r}: its agent config matches no learned method "
                         f"({', '.join(LEARNED)})")
    return family(found[0])


@TorchThreads(1)  # small networks: one thread is the fastest on 2 cores
def _train(folders: tuple[Path, Path], name: str, method: str, budget: str, seed: int) -> None:
    """Train one (method, seed) model into the cache of `folders`, or find it there (a worker job)."""
    config = model_config(method, budget, seed)

    def train():
        return train_agent(agent_config(method, budget, seed), budget, budget)

    ModelCache(*folders).get_or_train(name, config, family(method), train, seed=seed)


def model_entry(method: str, budget: str | None = None, seed: int = 1) -> CacheEntry:
    """A (method, seed) model at a budget: shipped, else the local cache's, else trained now."""
    budget = get_budget(budget)
    cache, name, config = CHAPTER.model_cache(budget), model_name(method, seed), model_config(method, budget, seed)
    if cache.lookup(name, config, family(method)) is None:
        _train((cache.root, cache.shipped), name, method, budget, seed)
    return cache.lookup(name, config, family(method))


def trained_agent(method: str, budget: str | None = None, seed: int = 1) -> VLNAgent:
    """The trained agent of a method and seed (`model_entry`), ready to test."""
    budget = get_budget(budget)
    entry = model_entry(method, budget, seed)
    agent = VLNAgent(entry.extra["vocab_size"], world.FEATURE_DIM + world.ANGLE_DIM, agent_config(method, budget, seed))
    return entry.load_into(agent)


def train_missing(budget: str, seeds: Sequence[int], options=None) -> int:
    """Train every (method, seed) model the cache lacks on the run's executor; how many trained."""
    cache = CHAPTER.model_cache(budget)
    jobs = [((cache.root, cache.shipped), model_name(m, s), m, budget, s) for s in seeds for m in LEARNED
            if cache.lookup(model_name(m, s), model_config(m, budget, s), family(m)) is None]
    CHAPTER.run_jobs(_train, jobs, "VLN trainings", options)
    return len(jobs)
