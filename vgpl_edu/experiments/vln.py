"""Section 6.1, Table 6.1: instruction following in seen and unseen houses, over training seeds.

`python -m vgpl_edu reproduce table6.1 [--seeds 1 5 ...]` trains, once per training seed, the
EnvDrop-style follower, the hierarchical model and the hierarchical model without section 6.1's
extra low-level data (`vgpl_edu.agents.vln`), on the training routes of `data/vln/<budget>/`
(`python -m vgpl_edu vln-data`), and tests each on every (route, instruction) of val seen (new
routes in the training houses) and val unseen (houses never trained in): SR, SPL, navigation
error (metres) and oracle SR, R2R's metrics (`vgpl_edu.envs.vln.VLNBatch.metrics`). Two rows that
learn nothing frame them: the shortest path (the expert the agents imitate: SR 1) and a random
walk of the training routes' mean length (the floor).

The dissertation reports no numbers for section 6.1; it expects the hierarchical model to be
"more robust", which we test as: it drops less from seen to unseen houses than the follower.
"""
from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..agents import vln as agent_module
from ..agents.vln import VLNAgent, VLNConfig, evaluate_routes, summarize
from ..budget import Scale, get_budget
from ..envs import vln as world
from ..playback import StepRecord, route_records
from ..utils import TorchThreads
from ..utils.checkpoint import CHECKPOINTS_DIR, SHIPPED_DIR, CacheEntry, ModelCache, sha256_file
from ..utils.executor import run_jobs
from ..utils.seeding import DISSERTATION_SEEDS
from ..utils.stats import NOT_SEPARATED, bootstrap_ci, interval_text, seed_fields, verdict
from ..utils.validity import Family
from . import training_seeds

NAME = "table6.1"
DESCRIPTION = ("Section 6.1: instruction following in seen and unseen houses: SR, SPL, navigation error and "
               "oracle SR of the follower and the hierarchical model, over training seeds")
DISSERTATION: list[dict] = []  # section 6.1 gives no table: its claim is tested below
TRAINING_SEEDS = True
METHODS = ("shortest path", "random walk", "follower", "hierarchical", "hierarchical, no extra data")
LEARNED = {  # method -> its VLNConfig fields: the ablation is a flag
    "follower": {"model": "follower"},
    "hierarchical": {"model": "hierarchical", "extra_low_level": True},
    "hierarchical, no extra data": {"model": "hierarchical", "extra_low_level": False},
}
SPLITS = {"val seen": "val_seen", "val unseen": "val_unseen"}  # row name -> data split
METRICS = ("SR", "SPL", "NE", "OSR")
TEST_SEED = 6100  # the random walk's draws
CHECKPOINTS = CHECKPOINTS_DIR / "vln"
SHIPPED = SHIPPED_DIR / "vln"  # the committed models (`reproduce table6.1 --ship`)


@dataclass(frozen=True)
class VLNTrainScale(Scale):
    """How long each agent trains at a budget (the data's sizes: `envs.vln.VLNScale`)."""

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


def train_seeds(budget: str, options=None) -> tuple[int, ...]:
    return training_seeds(VLNTrainScale, budget, options)


def model_name(method: str, seed: int) -> str:
    return f"{method.replace(',', '').replace(' ', '_')}-seed{seed}"


def agent_config(method: str, budget: str, seed: int) -> VLNConfig:
    """The VLNConfig of a method at a budget and training seed."""
    if method not in LEARNED:
        raise ValueError(f"method must be one of {', '.join(LEARNED)}; got {method!r}")
    s = VLNTrainScale.at(budget)
    return VLNConfig(**LEARNED[method], teacher_iterations=s.teacher_iterations,
                     student_iterations=s.student_iterations, batch=s.batch, seed=seed)


def data_fingerprint(budget: str) -> dict:
    """The training data a model learns from: the sha256 of the budget's committed files."""
    folder = world.DATA_DIR / budget
    return {name: sha256_file(folder / name)[:16] for name in ("train.json", "objects.json", "vocab.json")}


def model_config(method: str, budget: str, seed: int) -> dict:
    return {"agent": asdict(agent_config(method, budget, seed)), "data": data_fingerprint(budget)}


def model_cache(budget: str) -> ModelCache:
    return ModelCache(CHECKPOINTS / budget, shipped=SHIPPED / budget)


def episodes(routes: list) -> list[tuple]:
    """Every (route, instruction index) of some routes: one VLN episode each."""
    return [(r, i) for r in routes for i in range(len(r.instructions))]


def episode_batch(pairs: list[tuple], vocab) -> world.VLNBatch:
    """The episodes `pairs` ((route, instruction index), `episodes`) as one VLNBatch."""
    return world.VLNBatch([r for r, _ in pairs], vocab, instruction_index=[i for _, i in pairs])


def _sampler(routes: list, vocab, batch: int):
    """make_batch(rng): `batch` episodes drawn uniformly from every (route, instruction) of `routes`."""
    pairs = episodes(routes)

    def make(rng: np.random.Generator) -> world.VLNBatch:
        return episode_batch([pairs[k] for k in rng.integers(len(pairs), size=batch)], vocab)
    return make


def train_agent(cfg: VLNConfig, data: str, budget: str | None = None) -> tuple[dict, dict]:
    """Train one agent on the training routes of `data/vln/<data>/` (and its object routes, with
    `cfg.extra_low_level`): ({"net": the agent}, its record: loss and phase per batch, the vocabulary's size).
    `budget` only labels the progress bar."""
    routes, vocab = world.load_dataset(data), world.load_vocab(data)
    extra = _sampler(world.load_object_routes(data), vocab, cfg.batch) if cfg.extra_low_level else None
    agent, record = agent_module.train(cfg, _sampler(routes["train"], vocab, cfg.batch), len(vocab),
                                       world.FEATURE_DIM + world.ANGLE_DIM, budget, extra)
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


def family(method: str) -> Family:
    """The trainer family of a learned method's models: "vln/follower", "vln/hierarchical", ..."""
    if method not in LEARNED:
        raise ValueError(f"unknown VLN model {method!r}; known: {', '.join(LEARNED)}")
    return Family(f"vln/{method}", functools.partial(_probe, method))


def families() -> list[Family]:
    """Every trainer family of the section (`python -m vgpl_edu validity` runs their probes)."""
    return [family(m) for m in LEARNED]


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
    cache, name, config = model_cache(budget), model_name(method, seed), model_config(method, budget, seed)
    if cache.lookup(name, config, family(method)) is None:
        _train((cache.root, cache.shipped), name, method, budget, seed)
    return cache.lookup(name, config, family(method))


def trained_agent(method: str, budget: str | None = None, seed: int = 1) -> VLNAgent:
    """The trained agent of a method and seed (`model_entry`), ready to test."""
    budget = get_budget(budget)
    entry = model_entry(method, budget, seed)
    agent = VLNAgent(entry.extra["vocab_size"], world.FEATURE_DIM + world.ANGLE_DIM, agent_config(method, budget, seed))
    return entry.load_into(agent)


def train_missing(budget: str, seeds, options=None) -> int:
    """Train every (method, seed) model the cache lacks on the run's executor; how many trained."""
    cache = model_cache(budget)
    jobs = [((cache.root, cache.shipped), model_name(m, s), m, budget, s) for s in seeds for m in LEARNED
            if cache.lookup(model_name(m, s), model_config(m, budget, s), family(m)) is None]
    where = {} if options is None else {"executor": options.executor, "workers": options.workers}
    run_jobs(_train, jobs, desc="VLN trainings", **where)
    return len(jobs)


def _look_up_all(budget: str, seeds) -> None:
    """Look every (method, seed) model up in this process: the trainings ran in worker processes,
    and `reproduce --ship` ships the models this process has used (`checkpoint.used_entries`)."""
    for m in LEARNED:
        for s in seeds:
            model_entry(m, budget, s)


def train_models(budget: str | None = None, options=None) -> int:
    """Train (or find) every model of the table (`reproduce --ship` trains, ships, then tests once)."""
    budget = get_budget(budget)
    seeds = train_seeds(budget, options)
    n = train_missing(budget, seeds, options)
    _look_up_all(budget, seeds)
    return n


# ---------------------------------------------------------------- the fixed test list and the baselines
def test_batch(split: str, budget: str) -> world.VLNBatch:
    """Every (route, instruction) of a split as one batch: the same episodes for every method."""
    return episode_batch(episodes(world.load_dataset(budget)[split]), world.load_vocab(budget))


def random_walk_hops(budget: str) -> int:
    """The random walk's length: the training routes' mean number of hops, rounded."""
    return int(round(np.mean([len(r.path) - 1 for r in world.load_dataset(budget)["train"]])))


def run_baseline(method: str, batch: world.VLNBatch, hops: int, seed: int = TEST_SEED) -> list[dict]:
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
def _test(method: str, budget: str, seed: int | None) -> dict[str, dict]:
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


def _paired_positive(diffs: list[float]) -> str:
    return verdict(bootstrap_ci(diffs), (0.0, 0.0)) if diffs else NOT_SEPARATED


def claims(rows: list[dict]) -> list[dict]:
    """The section's expectation and the checks around it, from the rows' per-seed values."""
    at = {(r["method"], r["split"]): r for r in rows}
    seeds = lambda m, s: at[m, s]["SR_seeds"]  # noqa: E731
    drop = {m: [a - b for a, b in zip(seeds(m, "val seen"), seeds(m, "val unseen"))] for m in LEARNED}
    out = [{"claim": "the hierarchical model's SR drops less from seen to unseen houses than the follower's",
            "verdict": _paired_positive([f - h for f, h in zip(drop["follower"], drop["hierarchical"])])},
           {"claim": "the extra low-level data raises the hierarchical model's SR in unseen houses",
            "verdict": _paired_positive([a - b for a, b in zip(seeds("hierarchical", "val unseen"),
                                                                seeds("hierarchical, no extra data", "val unseen"))])}]
    floor = at["random walk", "val unseen"]["SR"]
    for m in LEARNED:
        out.append({"claim": f"{m}: SR in unseen houses above the random walk's ({floor:.2f})",
                    "verdict": verdict(at[m, "val unseen"]["SR_ci"], (floor, floor))})
        out.append({"claim": f"{m}: SR drops from seen to unseen houses", "verdict": _paired_positive(drop[m])})
    return out


def run(budget: str | None = None, options=None) -> tuple[list[dict], list[int], dict]:
    """Table 6.1's rows (a method x split each, metrics over the training seeds) and the claims."""
    budget = get_budget(budget)
    seeds = train_seeds(budget, options)
    train_missing(budget, seeds, options)
    _look_up_all(budget, seeds)
    jobs = [(m, budget, None) for m in METHODS if m not in LEARNED] + [(m, budget, s) for m in LEARNED for s in seeds]
    where = {} if options is None else {"executor": options.executor, "workers": options.workers}
    results = dict(zip([(m, s) for m, _, s in jobs], run_jobs(_test, jobs, desc="VLN tests", **where)))
    rows = []
    for m in METHODS:
        for split in SPLITS:
            if m not in LEARNED:
                r = results[m, None][split]
                rows.append({"method": m, "split": split, **{k: round(r[k], 4) for k in METRICS},
                             "episodes": r["episodes"]})
                continue
            per = [results[m, s][split] for s in seeds]
            row = {"method": m, "split": split}
            for k in METRICS:
                row |= seed_fields(k, [p[k] for p in per])
            train_seconds = [model_cache(budget).train_seconds(model_name(m, s)) for s in seeds]
            rows.append(row | {"episodes": per[0]["episodes"], "n_seeds": len(seeds),
                               "train_seconds": round(float(np.mean(train_seconds)), 1)})
    data = world.VLNScale.at(budget)
    return rows, list(seeds), {"claims": claims(rows), "random_walk_hops": random_walk_hops(budget),
                               "data": asdict(data) | {"folder": f"data/vln/{budget}"},
                               "train": asdict(VLNTrainScale.at(budget))}


def format(result: dict) -> str:  # noqa: A001 (the experiments' report hook)
    """Table 6.1 as printed: every method's metrics per split, intervals over the seeds, then the claims."""
    lines = [f"{'method':<28} {'split':<11} " + " ".join(f"{k:>18}" for k in METRICS)]
    for r in result["rows"]:
        cells = [interval_text(r[k], r.get(f"{k}_ci")) if f"{k}_ci" in r else f"{r[k]:.2f}" for k in METRICS]
        lines.append(f"{r['method']:<28} {r['split']:<11} " + " ".join(f"{c:>18}" for c in cells))
    lines.append("(the dissertation reports no numbers for section 6.1)")
    lines += [f"- {c['claim']}: {c['verdict']}" for c in result["claims"]]
    return "\n".join(lines)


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


def playback_records(batch: world.VLNBatch, trace: list[dict], b: int = 0, top_words: int | None = 3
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


def contrast_route(agents: dict[str, VLNAgent], routes: Sequence[world.Route], vocab) -> tuple[int, dict[str, list[bool]]]:
    """Which route to watch two agents on (instruction 0 of each, greedy, as `evaluate_routes` tests): the first of
    `routes` where the first agent succeeds and the second does not; else the first where the second succeeds and
    the first does not; else the first both succeed on; else route 0. Returns (that index, {agent name: success per
    route}), so that a notebook can print how typical the pick is."""
    if len(agents) != 2:
        raise ValueError(f"agents: give two named agents, e.g. {{'hierarchical': a, 'follower': b}}; got {len(agents)}")
    if not routes:
        raise ValueError("routes: no route to choose from")
    success = {name: [bool(m["success"]) for m in evaluate_routes(agent, world.VLNBatch(list(routes), vocab))]
               for name, agent in agents.items()}
    a, b = success.values()
    for rule in (lambda i: a[i] and not b[i], lambda i: b[i] and not a[i], lambda i: a[i] and b[i]):
        found = next((i for i in range(len(routes)) if rule(i)), None)
        if found is not None:
            return found, success
    return 0, success
