"""Section 6.1, Table 6.1: instruction following in seen and unseen houses, over training seeds.

`python -m vgpl_edu reproduce table6.1 [--seeds 1 5 ...]` (`TABLE_6_1`) trains, once per training seed, the
EnvDrop-style follower, the hierarchical model and the hierarchical model without section 6.1's
extra low-level data (`vgpl_edu.agents.vln`), on the training routes of `data/vln/<budget>/`
(`python -m vgpl_edu vln-data`), and tests each on every (route, instruction) of val seen (new
routes in the training houses) and val unseen (houses never trained in): SR, SPL, navigation
error (metres) and oracle SR, R2R's metrics (`vgpl_edu.envs.vln_batch.VLNBatch.metrics`). Two rows that
learn nothing frame them: the shortest path (the expert the agents imitate: SR 1) and a random
walk of the training routes' mean length (the floor).

The dissertation reports no numbers for section 6.1; it expects the hierarchical model to be
"more robust", which we test as: it drops less from seen to unseen houses than the follower
(`VLNTable.claims`).
"""
from __future__ import annotations

import functools
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from ..agents import vln as agent_module
from ..agents.vln import VLNAgent, VLNConfig, evaluate_routes, summarize
from ..budget import Scale, get_budget, is_quiet
from ..envs import vln as world, vln_data
from ..envs.vln_batch import VLNBatch
from ..envs.vln_data import VLNSizes
from ..envs.vln_routes import Route, sample_routes
from ..playback import StepRecord, route_records
from ..utils import TorchThreads
from ..utils.checkpoint import CacheEntry, ModelCache, sha256_file
from ..utils.learning_curves import LiveCurves
from ..utils.seeding import DISSERTATION_SEEDS
from ..utils.stats import NOT_SEPARATED, against_learned, against_reference, compare, defined, interval_text, seed_fields
from ..utils.training import training_fields
from ..utils.validity import ChapterFamilies, Family
from .base import Chapter, Table, claim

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
                         "train_seeds": (1, 5, 13)},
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


# ---------------------------------------------------------------- the fixed test list and the baselines
def test_batch(split: str, budget: str) -> VLNBatch:
    """Every (route, instruction) of a split as one batch: the same episodes for every method."""
    return episode_batch(episodes(vln_data.load_dataset(budget)[split]), vln_data.load_vocab(budget))


def random_walk_hops(budget: str) -> int:
    """The random walk's length: the training routes' mean number of hops, rounded."""
    return int(round(np.mean([len(r.path) - 1 for r in vln_data.load_dataset(budget)["train"]])))


def run_baseline(method: str, batch: VLNBatch, hops: int, seed: int = TEST_SEED) -> list[dict]:
    """The shortest path (the expert's actions) or a random walk: `hops` uniformly random moves
    among the real candidates, then STOP."""
    if method not in ("shortest path", "random walk"):
        raise ValueError(f"method must be 'shortest path' or 'random walk'; got {method!r}")
    rng = np.random.default_rng(seed)
    obs, done, t = batch.reset(), np.zeros(len(batch), bool), 0
    while not done.all():
        if method == "shortest path":
            actions = batch.teacher_actions()
        else:
            real = obs["candidate_mask"][:, 1:].sum(1)
            actions = np.where(t < hops, 1 + (rng.random(len(batch)) * real).astype(np.int64), 0)
        obs, done = batch.step(actions)
        t += 1
    return batch.metrics()


@TorchThreads(1)
def test_method(method: str, budget: str, seed: int | None) -> dict[str, dict]:
    """One job of the test: a method (a trained seed's, or a baseline with seed None) on both
    splits. Returns {row split: summarize(metrics) | {"episodes": n}}."""
    out = {}
    for row_split, split in SPLITS.items():
        batch = test_batch(split, budget)
        if method in LEARNED:
            metrics = evaluate_routes(trained_agent(method, budget, seed), batch)
        else:
            metrics = run_baseline(method, batch, random_walk_hops(budget), TEST_SEED + len(out))
        out[row_split] = summarize(metrics) | {"episodes": len(metrics)}
    return out


@dataclass(frozen=True)
class VLNTable(Table):
    """Table 6.1: one model per (learned method, training seed); a test job per model and one per
    baseline (seed None), each on both splits (`test_method`)."""

    CHAPTER = CHAPTER

    def default_seeds(self, budget: str) -> Sequence[int]:
        return VLNTrainScale.at(budget).train_seeds

    def train(self, budget: str, seeds: Sequence[int], options=None) -> int:
        return train_missing(budget, seeds, options)

    def model_entries(self, budget: str, seeds: Sequence[int]) -> Iterable:
        """Every (method, seed) model, looked up in this process: the trainings ran in worker
        processes, and `reproduce --ship` ships the models this process has used."""
        return (model_entry(m, budget, s) for m in LEARNED for s in seeds)

    def test_jobs(self, budget: str, seeds: Sequence[int]) -> list[tuple]:
        baselines = [(m, budget, None) for m in METHODS if m not in LEARNED]
        return baselines + [(m, budget, s) for m in LEARNED for s in seeds]

    test_job = staticmethod(test_method)

    def rows(self, budget: str, seeds: Sequence[int], results: dict[tuple, dict]) -> tuple[list[dict], dict]:
        """Table 6.1's rows (a method x split each, metrics over the training seeds), and the JSON's
        claims (as judged now: `claims` judges any result's rows again), the random walk's length,
        the data's and the training's sizes."""
        rows = []
        for m in METHODS:
            for split in SPLITS:
                if m not in LEARNED:
                    r = results[m, budget, None][split]
                    rows.append({"method": m, "split": split, **{k: round(r[k], 4) for k in METRICS},
                                 "episodes": r["episodes"]})
                    continue
                per = [results[m, budget, s][split] for s in seeds]
                row = {"method": m, "split": split}
                for k in METRICS:  # a success rate's interval floored at its episodes' binomial spread
                    row |= seed_fields(k, [p[k] for p in per], trials=per[0]["episodes"] if k in RATES else None)
                train_seconds = [CHAPTER.model_cache(budget).train_seconds(model_name(m, s)) for s in seeds]
                rows.append(row | {"episodes": per[0]["episodes"], "n_seeds": len(seeds),
                                   "train_seconds": round(float(np.mean(train_seconds)), 1)}
                            | training_fields([model_entry(m, budget, s).extra for s in seeds]))  # did it learn
        data = VLNScale.at(budget)
        return rows, {"claims": self.claims({"rows": rows}), "random_walk_hops": random_walk_hops(budget),
                      "data": asdict(data) | {"folder": f"data/vln/{budget}"},
                      "train": asdict(VLNTrainScale.at(budget))}

    def claims(self, result: Mapping) -> list[dict]:
        """The section's expectation and the checks around it, from the rows' per-seed SR (`compare`, with
        the split's episodes as `trials`), each with its effect and the effect's 95% interval:

        - a method's drop from seen to unseen houses: the same models measured twice, paired by seed;
        - the hierarchical model against the follower (their drops) and against its ablation: different
          trainings, unpaired (Welch; the drops are differences of rates, so no `trials`), each per-seed
          drop itself a paired difference of one model's two splits; the baseline (the
          follower, the ablation) must beat the random walk first (`against_learned`), in the split the
          claim rests on (the follower: val seen, where its drop starts; the ablation: val unseen);
        - a method above the random walk: the random walk is one run without seeds, so the method's
          interval against its value (`stats.against_reference`)."""
        at = {(r["method"], r["split"]): r for r in result["rows"]}
        sr = lambda m, s: at[m, s]["SR_seeds"]  # noqa: E731
        trials = {s: at["random walk", s]["episodes"] for s in SPLITS}
        both = min(trials.values())  # a drop's two rates: the fewer episodes (the wider binomial spread)
        drop = {m: [None if a is None or b is None else a - b for a, b in zip(sr(m, "val seen"), sr(m, "val unseen"))]
                for m in LEARNED}
        floor = {s: at["random walk", s]["SR"] for s in SPLITS}
        learned = {(m, s): against_reference(sr(m, s), floor[s], trials=trials[s]) for m in LEARNED for s in SPLITS}
        t = self.NAME
        less = against_learned(compare(defined(drop["hierarchical"]), defined(drop["follower"]),
                                       higher_is_better=False),
                               learned["follower", "val seen"])
        extra = against_learned(compare(defined(sr("hierarchical", "val unseen")),
                                        defined(sr("hierarchical, no extra data", "val unseen")),
                                        trials=trials["val unseen"]),
                                learned["hierarchical, no extra data", "val unseen"])
        out = [claim(f"{t}/drops_less/hierarchical/follower", t,
                     "the hierarchical model's SR drops less from seen to unseen houses than the follower's",
                     **less.as_dict()),
               claim(f"{t}/extra_data_raises_unseen_sr/hierarchical", t,
                     "the extra low-level data raises the hierarchical model's SR in unseen houses",
                     **extra.as_dict())]
        for m in LEARNED:
            out.append(claim(f"{t}/above_random_walk/{method_id(m)}", t,
                             f"{m}: SR in unseen houses above the random walk's ({floor['val unseen']:.2f})",
                             **learned[m, "val unseen"].as_dict(), random_walk_sr=floor["val unseen"]))
            pairs = [(a, b) for a, b in zip(sr(m, "val seen"), sr(m, "val unseen")) if a is not None and b is not None]
            drops = (compare([a for a, _ in pairs], [b for _, b in pairs], paired=True, trials=both).as_dict()
                     if pairs else {"verdict": NOT_SEPARATED, "effect": None, "effect_ci": None})
            out.append(claim(f"{t}/drops_to_unseen/{method_id(m)}", t, f"{m}: SR drops from seen to unseen houses",
                             **drops))
        return out

    def format(self, result: dict, claims: bool = True) -> str:
        """Table 6.1 as printed: every method's metrics per split with their 95% t intervals over the seeds
        (two seeds: their range), then (with `claims`) the claims judged on its rows."""
        lines = [f"{'method':<28} {'split':<11} " + " ".join(f"{k:>18}" for k in METRICS)]
        for r in result["rows"]:
            cells = [interval_text(r[k], r.get(f"{k}_ci"), seeds=r.get(f"{k}_seeds")) if f"{k}_ci" in r
                     else f"{r[k]:.2f}" for k in METRICS]
            lines.append(f"{r['method']:<28} {r['split']:<11} " + " ".join(f"{c:>18}" for c in cells))
        lines.append("(the dissertation reports no numbers for section 6.1)")
        # each verdict with its effect (the difference of SR) and the effect's interval
        for c in self.claims(result) if claims else ():
            effect = ("" if c.get("effect") is None else
                      f" (effect {interval_text(c['effect'], c['effect_ci'], '{:+.3f}')})")
            lines.append(f"- {c['claim']}: {c['verdict']}{effect}")
        return "\n".join(lines)


TABLE_6_1 = VLNTable(NAME="table6.1", DISSERTATION=(),  # section 6.1 gives no table: its claims are tested
                     DESCRIPTION=("Section 6.1: instruction following in seen and unseen houses: SR, SPL, "
                                  "navigation error and oracle SR of the follower and the hierarchical model, "
                                  "over training seeds"))


# ---------------------------------------------------------------- playback: a recorded episode, step by step
def attended_words(tokens: Sequence[int], beta: Sequence[float], vocab, top: int = 3) -> list[tuple[str, float]]:
    """The `top` words of an instruction (its token ids, padding included) that an attention beta (one weight per
    token, Eq. 6.3's or 6.5's) weighs most, strongest first, as (word, weight); padding never counts, <eos> does
    (the model may attend to it)."""
    tokens, beta = np.asarray(tokens), np.asarray(beta, dtype=float)
    if tokens.shape != beta.shape or tokens.ndim != 1:
        raise ValueError(f"tokens and beta must be 1-D of the same length; got {tokens.shape} and {beta.shape}")
    if top < 1:
        raise ValueError(f"top must be at least 1; got {top}")
    real = np.flatnonzero(tokens != vocab.pad_id)
    order = real[np.argsort(-beta[real], kind="stable")][:top]
    return [(vocab.tokens[int(tokens[j])], float(beta[j])) for j in order]


ATTENTION_MARGIN = 0.05
"""how far a new most attended word must be ahead of the old one for `attention_shifts` to count a change"""


def attention_shifts(tokens: Sequence[int], betas: np.ndarray, vocab, margin: float = ATTENTION_MARGIN) -> dict:
    """How an episode's word attention beta_t (one row per step, Eq. 6.3's or 6.5's; over the tokens of
    its instruction, padding included) moves from step to step:

    - "top": the most attended word per step (padding never counts) and "top_weight" its weight;
    - "flips": the steps t >= 1 whose most attended word differs from step t - 1's;
    - "changes": those of the flips where the new word's weight exceeds the old word's weight at that
      step by at least `margin` (two near-tied words trading places is not a change of sub-goal);
    - "moved": per step t >= 1, how much beta moved, its total variation 0.5 * sum_j |beta_t,j - beta_t-1,j|
      (0: the same weights, 1: weight on other words entirely).
    """
    tokens, betas = np.asarray(tokens), np.asarray(betas, dtype=float)
    if betas.ndim != 2 or tokens.shape != betas.shape[1:]:
        raise ValueError(f"betas must be (steps, {tokens.shape[0] if tokens.ndim == 1 else '?'}) for tokens "
                         f"{tokens.shape}; got {betas.shape}")
    if margin < 0:
        raise ValueError(f"margin must be >= 0; got {margin}")
    real = tokens != vocab.pad_id
    top = [int(j) for j in np.argmax(np.where(real, betas, -np.inf), axis=1)]
    flips = [t for t in range(1, len(top)) if top[t] != top[t - 1]]
    return {"top": [vocab.tokens[int(tokens[j])] for j in top],
            "top_weight": [float(betas[t, j]) for t, j in enumerate(top)],
            "flips": flips,
            "changes": [t for t in flips if betas[t, top[t]] - betas[t, top[t - 1]] >= margin],
            "moved": [float(v) for v in 0.5 * np.abs(np.diff(betas, axis=0)).sum(1)],
            "margin": margin}


def playback_records(batch: VLNBatch, trace: list[dict], b: int = 0, top_words: int | None = 3
                     ) -> list[StepRecord]:
    """Episode b of a rolled-out batch (`agents.vln.rollout(..., record=True)`: `trace` is its "trace") as playback
    records (`playback.route_records`): the viewpoints visited, start first, and its last viewpoint once more where
    the agent chose STOP, so that the playback shows the stop. With `top_words`, each step's sub-goal is the
    `top_words` instruction words its word attention beta_t weighs most, with their weights
    (`attended_words`: for the hierarchical model, the high level's attentive instruction of Eq. 6.5): at t >= 1
    that of the decision that led into step t, at t = 0 that of the first decision (made at the start), as the
    other chapters' playbacks show their first option."""
    if not 0 <= b < len(batch):
        raise ValueError(f"b must be in [0, {len(batch)}); got {b}")
    steps = [t for t in trace if t["alive"][b]]
    traj = batch.trajectory(b)
    moves = sum(int(t["action"][b]) > 0 for t in steps)
    if moves != len(traj) - 1:
        raise ValueError(f"the trace has {moves} moves of episode {b} and its trajectory {len(traj) - 1}: give the "
                         "trace of the rollout that ran this batch last")
    stopped = bool(steps) and int(steps[-1]["action"][b]) == 0
    if stopped:
        traj = traj + [traj[-1]]
    subgoals = None
    if top_words is not None:
        tokens = batch.instruction[b]
        subgoals = [", ".join(f"'{w}' {p:.2f}" for w, p in attended_words(tokens, t["words"][b], batch.vocab,
                                                                          top_words)) for t in steps]
        subgoals = subgoals[:1] + subgoals if subgoals else [None]  # the start shows the first decision's
    return route_records(batch.graphs[b], batch.routes[b], traj, subgoals=subgoals)


def contrast_route(agents: dict[str, VLNAgent], routes: Sequence[Route], vocab) -> tuple[int, dict[str, list[bool]]]:
    """Which route to watch two agents on (instruction 0 of each, greedy, as `evaluate_routes` tests): the first of
    `routes` where the first agent succeeds and the second does not; else the first where the second succeeds and
    the first does not; else the first both succeed on; else route 0. Returns (that index, {agent name: success per
    route}), so that a notebook can print how typical the pick is."""
    if len(agents) != 2:
        raise ValueError(f"agents: give two named agents, e.g. {{'hierarchical': a, 'follower': b}}; got {len(agents)}")
    if not routes:
        raise ValueError("routes: no route to choose from")
    success = {name: [bool(m["success"]) for m in evaluate_routes(agent, VLNBatch(list(routes), vocab))]
               for name, agent in agents.items()}
    a, b = success.values()
    for rule in (lambda i: a[i] and not b[i], lambda i: b[i] and not a[i], lambda i: a[i] and b[i]):
        found = next((i for i in range(len(routes)) if rule(i)), None)
        if found is not None:
            return found, success
    return 0, success


# ---------------------------------------------------------------- Watch it learn: the follower in a small house
WATCH_HOUSE = vln_data.VLN_SEED_BASE  # the first training house of every budget's data (9000)
WATCH_HELD_OUT = 48
"""held-out routes: the first routes drawn in the house, the same at every size, never trained on"""
WATCH_SEED = 6101  # the routes' draws (instructions, start headings); no other experiment uses it


@dataclass(frozen=True)
class WatchSize:
    """How the follower of "Watch it learn" trains at one size (`watch_it_learn`)."""

    updates: int
    """teacher-forcing updates (batches) per training seed"""
    batch: int
    """episodes per batch"""
    every: int
    """updates between two tests on the held-out routes (and one test before the first update)"""
    routes: int
    """training routes in the house, one instruction each (drawn after the held-out ones)"""
    lr: float = 5e-3
    """Adam's learning rate"""
    hidden: int = 64
    """LSTM size (the word embedding has half of it): smaller than Table 6.1's 128, to train in seconds"""

    def __post_init__(self) -> None:
        if min(self.updates, self.batch, self.every, self.routes) < 1 or self.updates % self.every:
            raise ValueError(f"updates, batch, every and routes must be positive, and updates a multiple of every; "
                             f"got {self}")


WATCH_SIZES = {
    "smoke": WatchSize(updates=2, batch=4, every=2, routes=50),
    "test": WatchSize(updates=60, batch=16, every=10, routes=600),
    "lesson": WatchSize(updates=300, batch=16, every=15, routes=2000),
}
WATCH_SIZES |= {"paper": WATCH_SIZES["lesson"], "full": WATCH_SIZES["lesson"]}


@functools.lru_cache(maxsize=4)
def watch_routes(routes: int) -> tuple[tuple[Route, ...], tuple[Route, ...]]:
    """(training routes, held-out routes) of the watch's house: `WATCH_HELD_OUT` + `routes` distinct
    shortest paths of 4 to 7 hops with one instruction each, the held-out ones drawn first (so that
    they are the same whatever `routes` is)."""
    graph = world.nav_graph(WATCH_HOUSE)
    drawn = sample_routes(graph, WATCH_HOUSE, WATCH_HELD_OUT + routes, np.random.default_rng([WATCH_SEED, WATCH_HOUSE]),
                          instructions=1)
    return tuple(drawn[WATCH_HELD_OUT:]), tuple(drawn[:WATCH_HELD_OUT])


@TorchThreads(1)
def watch_it_learn(size: str = "lesson", seeds: Sequence[int] = (1, 2, 3), progress: bool | None = None) -> LiveCurves:
    """The follower (Eq. 6.2-6.4) learning to follow instructions in one small house, live: per training
    seed, `WatchSize.updates` batches of teacher forcing (`agents.vln.train`, the trainer of Table 6.1,
    with a smaller network), and its greedy success on the fixed held-out routes of the house before the
    first update and every `every` updates (`agents.vln.train`'s `on_update`, which changes no trained
    number). Beside it, the random walk of Table 6.1 on the same routes (one level per seed). size: a
    budget name or "test" (`WATCH_SIZES`); progress: one bar over every seed's updates (None: unless
    `is_quiet(size)`; "test" is quiet)."""
    if size not in WATCH_SIZES:
        raise ValueError(f"size must be one of {', '.join(map(repr, WATCH_SIZES))}; got {size!r}")
    w = WATCH_SIZES[size]
    seeds = [int(s) for s in seeds]
    train_routes, held = watch_routes(w.routes)
    vocab = vln_data.load_vocab("lesson")
    hops = int(round(np.mean([len(r.path) - 1 for r in train_routes])))  # the random walk's length
    show = not (size == "test" or is_quiet(size)) if progress is None else progress
    bar = tqdm(total=len(seeds) * w.updates, desc=f"follower, {len(seeds)} seeds", disable=not show)
    success, random = {}, {}
    start, cpu = time.perf_counter(), time.process_time()
    for seed in seeds:
        cfg = VLNConfig(model="follower", embedding=w.hidden // 2, hidden=w.hidden, teacher_iterations=w.updates,
                        student_iterations=0, batch=w.batch, lr=w.lr, seed=seed)
        points = []

        def look(updates: int, agent: VLNAgent) -> None:
            if updates:
                bar.update(1)
            if updates % w.every == 0:
                points.append(summarize(evaluate_routes(agent, episode_batch(episodes(held), vocab)))["SR"])

        agent_module.train(cfg, _sampler(list(train_routes), vocab, w.batch), len(vocab),
                           world.FEATURE_DIM + world.ANGLE_DIM, quiet=True, on_update=look)
        success[seed] = points
        walk = run_baseline("random walk", episode_batch(episodes(held), vocab), hops, TEST_SEED + seed)
        random[seed] = summarize(walk)["SR"]
    bar.close()
    return LiveCurves(
        "the follower (Eq. 6.2-6.4)", np.arange(0, w.updates + 1, w.every), success, random, size,
        time.perf_counter() - start, x_label="teacher-forcing updates", y_label="success rate on held-out routes",
        note=(f"each point: its greedy success on the same {len(held)} held-out routes of house {WATCH_HOUSE}, "
              f"never trained on, tested every {w.every} updates of {w.batch} training episodes"),
        meta={"size": asdict(w), "house": WATCH_HOUSE, "held_out": len(held), "train_routes": len(train_routes),
              "random_walk_hops": hops, "cpu_seconds": time.process_time() - cpu})
