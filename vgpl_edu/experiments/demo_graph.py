"""Section 6.2: perception accuracy, the precedence graph from perceived quads, and the policy table,
over training seeds.

`python -m vgpl_edu reproduce demo-graph [--seeds 1 5 ...]` (`DEMO_GRAPH`). Per task (salad, stacking):

1. Training, once per training seed (the budget's, the dissertation's 1, 5, 13, 45, 99 at `paper`):
   render the seed's own training demonstrations (`train_demo_seeds`: no two seeds share one), train
   the three perception modules on their ground truth (initial weights and crop sampling seeded by
   the training seed), and build two precedence graphs from them: from their *perceived* quads
   (nodes and edges seen in at least MIN_SHARE of them; a cycle left by perception errors loses its
   least-seen edge) and from their ground-truth quads. The modules and both graphs are one model
   (`trained`): in the model cache, and shipped under `data/models/demo_graph/<budget>/`
   (`<task>-seed<N>`), so `--models shipped` re-tests without rendering a training video; a model
   stays valid while its task's trainer family computes what it did (`family`; docs/ARCHITECTURE.md,
   Validity).
2. Testing on one fixed list, the same for every seed and method: perception scored on the
   held-out demonstrations (seeds from HELD_OUT_SEED); the perceived graph against the
   ground-truth one and the task's true order (edge precision / recall); the graph-driven policy
   (perceiving states with the trained module, its controllers aiming where the camera frames put
   the objects), its random-tie ablation and its true-position ablation (aiming at the simulator's
   positions) in the same worlds: the replayed demonstration's own table and hand, a new layout
   (all objects moved), the other hand, and both. The replay baseline learns nothing: it runs once
   per task in the same worlds. The rows of the policies that localise the objects carry the
   localisation error of their aims over every seed (`localisation_error`: mean and max distance in
   metres from the position aimed at to the true one, and the aims that missed the object: farther
   off than its radius).

Rows of trained things give the mean over the training seeds under the metric's key (`SR`,
`quads`, `recall`, ...), its 95% t interval over the seeds (`SR_ci`; for the policies' SR and goal
shares floored at the binomial spread of the setting's episodes, `stats.interval`) and the per-seed
values (`SR_seeds`), with `n_seeds`. The trainings and the tests run on the `reproduce`
executor (`--executor local|ray`), one job per (task, seed).

The dissertation reports no numbers for section 6.2 (only Figure 6.4), so there is no
dissertation column: what the run must show is the claim of the section, that replay works only
where the demonstration was made and the graph policy works anywhere (`DemoGraphTable.claims`: from
the per-seed values by `stats.compare`, each with its effect and the effect's 95% interval). The table
has no Random row: replay, the baseline that learns nothing, is the reference.
"""
from __future__ import annotations

import functools
import re
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import networkx as nx
import numpy as np

from ..agents.graph_policy import GraphPolicy, GraphPolicyConfig, ReplayPolicy
from ..budget import Scale, get_budget, progress
from ..demos import TASKS
from ..demos.demonstrator import Video, demonstrate, record
from ..demos.perception import ActionTCN, CropNet, Perception, PerceptionConfig, evaluate_perception, train_perception
from ..demos.tabletop import LOOKS, Tabletop, random_layout
from ..evaluation import SummaryTable
from ..graphs.precedence import build_precedence_graph, edge_precision_recall, graph_from_record, graph_record
from ..utils import TorchThreads
from ..utils.checkpoint import CacheEntry, ModelCache
from ..utils.seeding import DISSERTATION_SEEDS
from ..utils.stats import (HOLDS, NOT_SEPARATED, Comparison, against_reference, compare, defined, interval_text,
                           seed_fields)
from ..utils.validity import Family
from .base import Chapter, Table, claim

CHAPTER = Chapter("demo_graph")  # data/checkpoints/demo_graph/<budget>/, shipped: data/models/demo_graph/<budget>/
MIN_SHARE = 0.2  # a node or edge must show in this share of the perceived demonstrations
HELD_OUT_SEED = 10_000  # held-out demonstrations start here
TRAIN_DEMO_STRIDE = 100_000  # training seed s renders the demonstrations (s + 1) * stride + i
EPISODE_SEED = 20_000  # layouts of the evaluation worlds
SETTINGS = ("demo table, same hand", "new layout", "other hand", "new layout, other hand")
AWAY = SETTINGS[1:]  # the settings the demonstration was not made in
METHODS = ("replay", "graph policy", "graph policy, random ties", "graph policy (true positions)")
LEARNED = METHODS[1:]  # the methods that use the trained modules and graph
RATES = ("SR", "goal")  # the policies' metrics that are shares of a setting's episodes (`trials`)
PERCEPTION_METRICS = ("action_frames", "segments_precision", "segments_recall", "object", "state_before",
                      "state_after", "quads", "videos_exact")


@dataclass(frozen=True)
class DemoGraphScale(Scale):
    """How much section 6.2's experiment demonstrates, trains and tests at a budget."""

    train_demos: int
    """demonstrations per task and training seed, to train perception and build the graph"""
    held_out: int
    """held-out demonstrations per task, to score perception (and the demonstrations replayed)"""
    episodes: int
    """evaluation worlds per task and setting, the same for every method and seed"""
    train_seeds: tuple[int, ...]
    """training seeds: one model (perception modules + graphs) per (task, seed)"""

    BUDGETS = {"smoke": {"train_demos": 6, "held_out": 2, "episodes": 2, "train_seeds": (1,)},
               "lesson": {"train_demos": 50, "held_out": 10, "episodes": 10, "train_seeds": (1, 5)},
               "paper": {"train_demos": 100, "held_out": 20, "episodes": 30, "train_seeds": DISSERTATION_SEEDS}}


def train_demo_seeds(seed: int, n: int) -> range:
    """The demonstration seeds training seed `seed` renders: n of them from (seed + 1) * TRAIN_DEMO_STRIDE,
    apart from every other training seed's and from the held-out ones."""
    if n > TRAIN_DEMO_STRIDE - HELD_OUT_SEED:
        raise ValueError(f"at most {TRAIN_DEMO_STRIDE - HELD_OUT_SEED} training demonstrations per seed; got {n}")
    first = (seed + 1) * TRAIN_DEMO_STRIDE
    return range(first, first + n)


def other(hand: str) -> str:
    return "left" if hand == "right" else "right"


# ---------------------------------------------------------------- the model of one (task, seed)
@dataclass(eq=False)  # compared (and hashed) by identity: a test job holds one (`DemoGraphTable.test_jobs`)
class DemoModel:
    """What one training seed learns of a task: the perception modules and the two graphs."""

    task: str
    seed: int
    perception: Perception
    graph: nx.DiGraph
    """the precedence graph from the training videos' perceived quads (what the policy follows)"""
    truth_graph: nx.DiGraph
    """the graph from the same videos' ground-truth quads (the reference of the perceived one)"""
    train_seconds: float


def checkpoint_name(task: str, seed: int) -> str:
    return f"{task}-seed{seed}"


def model_config(task: str, budget: str, seed: int) -> dict:
    """What makes a model: the task, its training demonstrations, the perception settings, MIN_SHARE."""
    demos = train_demo_seeds(seed, DemoGraphScale.at(budget).train_demos)
    return {"task": task, "demo_seeds": [demos.start, demos.stop - 1],
            "perception": asdict(PerceptionConfig(seed=seed)), "min_share": MIN_SHARE}


@TorchThreads(1)  # small networks: one thread is the fastest on 2 cores (restored on return)
def _train(folders: tuple[Path, Path], name: str, config: dict, budget: str) -> None:
    """Train one model into the cache of `folders` (its local and shipped folders), or find it
    there; runs in a worker process too (so the folders are given, not looked up)."""
    task, (first, last) = config["task"], config["demo_seeds"]

    def train():
        return train_demo_model(task, range(first, last + 1), PerceptionConfig(**config["perception"]),
                                config["min_share"], budget, desc=f"{name} demos")

    ModelCache(*folders).get_or_train(name, config, family(task), train, seed=config["perception"]["seed"])


def train_demo_model(task: str, demo_seeds: range, perception_cfg: PerceptionConfig, min_share: float,
                     budget: str, desc: str = "demos") -> tuple[dict, dict]:
    """What `_train` trains, as the model cache stores it: render the demonstrations, train the
    three perception modules on their ground truth, build the graphs from the perceived quads
    (nodes and edges in at least `min_share` of them) and from the true ones. Returns
    ({"action", "object", "state": the networks}, {"objects", "states", "min_count", "graph",
    "truth_graph"})."""
    videos = [record(demonstrate(task, s)) for s in progress(demo_seeds, budget, desc=desc)]
    perception = train_perception(videos, perception_cfg)
    min_count = max(1, round(min_share * len(videos)))
    graph = build_precedence_graph([perception.perceive(v.frames)[0] for v in videos], min_count=min_count,
                                   break_cycles=True)
    truth = build_precedence_graph([v.quads for v in videos])
    nets = {"action": perception.action_net, "object": perception.object_net, "state": perception.state_net}
    return nets, {"objects": list(perception.objects), "states": list(perception.states), "min_count": min_count,
                  "graph": graph_record(graph), "truth_graph": graph_record(truth)}


def _model(entry: CacheEntry) -> DemoModel:
    config = entry.meta["config"]
    objects, states = tuple(entry.extra["objects"]), tuple(entry.extra["states"])
    perception = Perception(entry.load_into(ActionTCN(), "action"), entry.load_into(CropNet(len(objects)), "object"),
                            entry.load_into(CropNet(len(states)), "state"), objects, states,
                            PerceptionConfig(**config["perception"]))
    return DemoModel(config["task"], config["perception"]["seed"], perception,
                     graph_from_record(entry.extra["graph"]), graph_from_record(entry.extra["truth_graph"]),
                     round(float(entry.meta["train_seconds"]), 1))


def model_entry(task: str, budget: str | None = None, seed: int = 1) -> CacheEntry:
    """The model of one task and training seed at a budget, as the cache holds it: the shipped one,
    else the local cache's, else trained now (a few minutes at `lesson`)."""
    budget = get_budget(budget)
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; known: {', '.join(TASKS)}")
    cache, name, config = CHAPTER.model_cache(budget), checkpoint_name(task, seed), model_config(task, budget, seed)
    if cache.lookup(name, config, family(task)) is None:
        _train((cache.root, cache.shipped), name, config, budget)
    return cache.lookup(name, config, family(task))


def trained(task: str, budget: str | None = None, seed: int = 1) -> DemoModel:
    """The model of one task and training seed (`model_entry`; notebook 05 loads the `lesson` models)."""
    return _model(model_entry(task, budget, seed))


def train_missing(budget: str, seeds: Sequence[int], options=None) -> int:
    """Train every model of the table (each task and training seed) the model cache lacks, on the
    run's executor (`CHAPTER.run_jobs`). Returns how many were trained."""
    cache = CHAPTER.model_cache(budget)
    jobs = [((cache.root, cache.shipped), checkpoint_name(task, seed), model_config(task, budget, seed), budget)
            for seed in seeds for task in TASKS
            if cache.lookup(checkpoint_name(task, seed), model_config(task, budget, seed), family(task)) is None]
    CHAPTER.run_jobs(_train, jobs, "perception trainings", options)
    return len(jobs)


# ---------------------------------------------------------------- the trainer families (validity by behaviour)
PROBE_DEMOS = 2  # demonstrations a probe renders (training seed 0's first two)
PROBE_PERCEPTION = PerceptionConfig(epochs_action=10, epochs_crops=1, crops_per_video=8, seed=0)
"""the probes' perception training at its smallest (docs/ARCHITECTURE.md, Validity): one epoch of the
crop networks, since their max-pooled training drifts past the tolerance under other CPU kernels
within a few more (4 epochs: 4e-2; 1 epoch: 2e-4 relative)"""


def _probe(task: str) -> tuple[dict, dict]:
    """A task's model trained at its smallest (`train_demo_model`): two demonstrations rendered, ten
    epochs of the action detector, one of the object and state networks, both graphs built."""
    return train_demo_model(task, train_demo_seeds(0, PROBE_DEMOS), PROBE_PERCEPTION, MIN_SHARE, "smoke", desc="probe")


def family(task: str) -> Family:
    """The trainer family of a task's models: one per task, since each task's demonstrations run
    their own primitives (peel, cut, ... or pick, put on top) through the renderer and perception."""
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; known: {', '.join(TASKS)}")
    return Family(f"demo/{task}", functools.partial(_probe, task))


def families() -> list[Family]:
    """Every trainer family of section 6.2 (`python -m vgpl_edu validity` runs their probes)."""
    return [family(task) for task in TASKS]


def manifest_family(meta: dict) -> Family:
    """The family of a shipped model from its manifest: its config's task (its name "<task>-seed<N>" agrees)."""
    task = (meta.get("config") or {}).get("task")
    if task not in TASKS or not str(meta.get("name", "")).startswith(f"{task}-seed"):
        raise ValueError(f"shipped model {meta.get('name')!r}: its config names task {task!r}; "
                         f"known: {', '.join(TASKS)}")
    return family(task)


# ---------------------------------------------------------------- the fixed test list
def held_out_videos(task: str, n: int) -> list[Video]:
    """The held-out demonstrations of a task (seeds HELD_OUT_SEED ...), the same for every seed and method."""
    return [record(demonstrate(task, HELD_OUT_SEED + s)) for s in range(n)]


def worlds(task: str, videos, episodes: int):
    """(setting, episode, Tabletop factory, replayed video) for every evaluation episode."""
    for e in range(episodes):
        video = videos[e % len(videos)]
        demo = video.demo
        new = random_layout(task, np.random.default_rng([EPISODE_SEED, e]))
        for setting in SETTINGS:
            layout = new if "new layout" in setting else demo.layout
            hand = other(demo.hand) if "other hand" in setting else demo.hand
            yield setting, e, (lambda layout=layout, hand=hand: Tabletop(task, layout, hand=hand, human=False)), video


def policies(model: DemoModel | None) -> dict:
    """The methods tested with a model (the three graph policies), or the replay baseline (None)."""
    if model is None:
        return {"replay": None}
    return {"graph policy": GraphPolicy(model.graph, model.perception, GraphPolicyConfig()),
            "graph policy, random ties": GraphPolicy(model.graph, model.perception, GraphPolicyConfig(tie_break="random")),
            "graph policy (true positions)": GraphPolicy(model.graph, model.perception, GraphPolicyConfig(positions="true"))}


@TorchThreads(1)
def test_model(task: str, budget: str, model: DemoModel | None) -> dict:
    """One job of the test: a model's perception, graphs and three policies on the fixed list, or
    (model None) the replay baseline. Plain results: {"perception": {...}, "graph": {against:
    {...}}, "policy": {(method, setting): [(success, goal, violations), ...]}, "aims": {...}}."""
    scale = DemoGraphScale.at(budget)
    held = held_out_videos(task, scale.held_out)
    out: dict = {"policy": {}, "aims": {}}
    if model is not None:
        out["perception"] = evaluate_perception(model.perception, held)
        out["graph"] = {}
        for reference, against in ((model.truth_graph, "ground-truth quads"), (TASKS[task].true_order(), "true order")):
            p, r = edge_precision_recall(model.graph, reference)
            out["graph"][against] = {"precision": p, "recall": r, "edges": model.graph.number_of_edges(),
                                     "reference_edges": reference.number_of_edges(),
                                     "dropped": [list(e) for e in model.graph.graph.get("dropped", [])]}
    desc = f"{task} {'replay' if model is None else f'seed {model.seed}'} episodes"
    for setting, e, make, video in progress(list(worlds(task, held, scale.episodes)), budget, desc=desc):
        for method, policy in policies(model).items():
            policy = ReplayPolicy(video) if policy is None else policy
            o = policy.run(make(), np.random.default_rng([EPISODE_SEED, e, 1]))
            out["policy"].setdefault((method, setting), []).append((bool(o.success), bool(o.goal), int(o.violations)))
            if method != "replay" and policy.config.positions == "perceived":
                out["aims"].setdefault((method, setting), []).extend(o.aims)
    return out


def localisation_error(aims: list[tuple[str, float]]) -> dict:
    """Over the controllers' aims, (object, metres off): the mean and max distance (m) from where
    they aimed to where the objects were, how many aims, and how many missed their object
    (`off_target`: farther off than its radius), by object."""
    if not aims:
        return {"mean": None, "max": None, "aims": 0, "off_target": {}}
    errors = [e for _, e in aims]
    off = Counter(name for name, e in aims if e > LOOKS[name].radius)
    return {"mean": round(float(np.mean(errors)), 4), "max": round(float(np.max(errors)), 4), "aims": len(errors),
            "off_target": dict(sorted(off.items()))}


def _rates(outcomes: list[tuple[bool, bool, int]]) -> dict:
    return {"SR": float(np.mean([o[0] for o in outcomes])), "goal": float(np.mean([o[1] for o in outcomes])),
            "violations": float(np.mean([o[2] for o in outcomes]))}


def task_rows(task: str, seeds: tuple[int, ...], models: dict, results: dict, replay: dict, scale) -> list[dict]:
    """One task's rows from its test results: `results[seed]` per trained model, `replay` the baseline's."""
    per = [results[s] for s in seeds]
    n = {"n_seeds": len(seeds)}
    perception = {"part": "perception", "method": "perception", "task": task, "videos": scale.held_out}
    for m in PERCEPTION_METRICS:  # shares of frames, segments, crops, quads: only videos_exact counts the videos
        perception |= seed_fields(m, [r["perception"][m] for r in per], digits=3,
                                  trials=scale.held_out if m == "videos_exact" else None)
    rows = [perception | n]
    for against in ("ground-truth quads", "true order"):
        g = [r["graph"][against] for r in per]
        row = {"part": "graph", "method": "graph from perceived quads", "task": task, "against": against}
        for m, digits in (("precision", 3), ("recall", 3), ("edges", 2), ("reference_edges", 2)):
            row |= seed_fields(m, [x[m] for x in g], digits=digits)
        rows.append(row | {"min_count": max(1, round(MIN_SHARE * scale.train_demos)),
                           "dropped_seeds": [x["dropped"] for x in g]} | n)
    train_seconds = round(float(np.mean([models[task, s].train_seconds for s in seeds])), 1)
    for setting in SETTINGS:
        outs = replay["policy"]["replay", setting]
        rows.append({"part": "policy", "method": "replay", "task": task, "scenario": setting,
                     **{k: round(v, 3) for k, v in _rates(outs).items()}, "episodes": len(outs)})
        for method in LEARNED:
            rates = [_rates(r["policy"][method, setting]) for r in per]
            episodes = len(per[0]["policy"][method, setting])
            row = {"part": "policy", "method": method, "task": task, "scenario": setting}
            for m in ("SR", "goal", "violations"):  # SR and goal are shares of the episodes, violations a count
                row |= seed_fields(m, [x[m] for x in rates], digits=3, trials=episodes if m in RATES else None)
            row |= {"episodes": episodes, **n, "train_seconds": train_seconds}
            if (method, setting) in per[0]["aims"]:
                row["localisation_error"] = localisation_error([a for r in per for a in r["aims"][method, setting]])
            rows.append(row)
    return rows


# ---------------------------------------------------------------- tables, claims, the report
def _text(row: dict, key: str, fmt: str = "{:.2f}") -> str:
    return interval_text(row.get(key), row.get(f"{key}_ci"), fmt, seeds=row.get(f"{key}_seeds"))


def tables(result: dict) -> dict[str, SummaryTable]:
    """The tables of a result: perception accuracy, graph edges, the policies (means over the
    training seeds with their 95% t intervals; two seeds: their range), and (in results made since
    the controllers localise the objects) the localisation error of their aims, in cm, over every seed's aims."""
    rows = result["rows"]
    perception = [{"task": r["task"], "videos": r.get("videos"),
                   **{m: _text(r, m) for m in PERCEPTION_METRICS if m in r}, "seeds": r.get("n_seeds")}
                  for r in rows if r["part"] == "perception"]
    graph = [{"task": r["task"], "against": r["against"], "precision": _text(r, "precision"),
              "recall": _text(r, "recall"), "edges": _text(r, "edges", "{:.1f}"),
              "reference_edges": _text(r, "reference_edges", "{:.1f}"), "seeds": r.get("n_seeds")}
             for r in rows if r["part"] == "graph"]
    policy = [{"task": r["task"], "scenario": r["scenario"], "method": r["method"], "SR": _text(r, "SR"),
               "goal": _text(r, "goal"), "violations": _text(r, "violations"), "episodes": r["episodes"],
               "seeds": r.get("n_seeds", "-")}
              for r in rows if r["part"] == "policy"]
    aims = [{"task": r["task"], "scenario": r["scenario"], "method": r["method"],
             "mean_cm": None if e["mean"] is None else round(100 * e["mean"], 2),
             "max_cm": None if e["max"] is None else round(100 * e["max"], 2), "aims": e["aims"],
             "off_target": sum(e.get("off_target", {}).values())}
            for r in rows if r["part"] == "policy" and (e := r.get("localisation_error")) is not None]
    out = {"perception": SummaryTable(perception, columns=list(perception[0])),
           "graph": SummaryTable(graph, columns=list(graph[0])),
           "policy": SummaryTable(policy, columns=list(policy[0]))}
    if aims:
        out["localisation"] = SummaryTable(aims, columns=list(aims[0]))
    return out


def compare_rows(ra: dict, rb: dict, key: str, higher_is_better: bool = True, paired: bool = False) -> Comparison:
    """"a beats b" on `key` from two policy rows' per-seed values (`compare`, `trials` the episodes of a
    share), or, where one of them is the replay baseline (one run, no seeds), the other's seeds against
    its value (`stats.against_reference`); the effect is a - b either way."""
    trials = ra["episodes"] if key in RATES else None
    a, b = ra.get(f"{key}_seeds"), rb.get(f"{key}_seeds")
    if a is None and b is None:
        return Comparison(NOT_SEPARATED, ra[key] - rb[key], (float("nan"), float("nan")))
    if b is None:
        return against_reference(a, rb[key], higher_is_better, trials)
    if a is None:  # a's value is the reference: "b is worse than a", the effect turned to a - b
        c = against_reference(b, ra[key], not higher_is_better, trials)
        return Comparison(c.verdict, 0.0 - c.effect, (0.0 - c.effect_ci[1], 0.0 - c.effect_ci[0]))
    if paired:  # the same models twice: the seeds where both are defined
        both = [(x, y) for x, y in zip(a, b) if x is not None and x == x and y is not None and y == y]
        a, b = [x for x, _ in both], [y for _, y in both]
    return compare(defined(a), defined(b), higher_is_better, paired=paired, trials=trials)


# the claims: (name, method a, method b, settings, metric, a above b?, paired?, the dissertation's word); paired
# where a and b are the same trained models (perception and graph) run in the same worlds with another policy setting
CLAIMS = (
    ("graph policy: higher SR than replay away from the demonstration", "graph policy", "replay", AWAY, "SR",
     True, False, HOLDS),
    ("replay: higher SR than the graph policy on the demonstrated table", "replay", "graph policy", SETTINGS[:1],
     "SR", True, False, None),
    ("graph policy: higher SR than with random ties (the demonstrations' order keeps the cross-object waits)",
     "graph policy", "graph policy, random ties", SETTINGS, "SR", True, True, None),
    ("graph policy (true positions): higher SR than aiming at the perceived positions",
     "graph policy (true positions)", "graph policy", SETTINGS, "SR", True, True, None),
)


def claim_id(a: str, b: str, task: str, setting: str, metric: str = "SR") -> str:
    """The stable id of the claim "method a above method b" on a task and setting, the names in
    lower case joined by "-", e.g. "demo-graph/sr_above/graph-policy/replay/salad/new-layout"."""
    slug = lambda words: re.sub(r"[^a-z0-9]+", "-", words.lower()).strip("-")  # noqa: E731
    return f"demo-graph/{metric.lower()}_above/{slug(a)}/{slug(b)}/{task}/{slug(setting)}"


def format_claims(items: list[dict]) -> str:
    """One line per (task, claim): our verdict in each setting (once, where all settings agree), the
    dissertation's word and each setting's effect with its 95% interval (its own format, not
    `base.format_claims`: it groups a claim's settings and prints the dissertation's word beside ours)."""
    groups: dict[tuple[str, str], list[dict]] = {}
    for c in items:
        groups.setdefault((c["task"], c["claim"]), []).append(c)
    lines = []
    for (task, text), cs in groups.items():
        words = {c["verdict"] for c in cs}
        where = "every setting" if len(cs) == len(SETTINGS) else "; ".join(c["scenario"] for c in cs)
        said = (f"{words.pop()} ({where})" if len(words) == 1 else
                "; ".join(f"{c['scenario']}: {c['verdict']}" for c in cs))
        effects = [f"{c['scenario']} {interval_text(c['effect'], c.get('effect_ci'), '{:+.2f}')}" for c in cs
                   if c.get("effect") is not None]
        theirs = cs[0]["dissertation"]
        lines.append(f"{task}: {text}: {said}" + ("" if theirs is None else f" (dissertation: {theirs})")
                     + (f"; effect: {'; '.join(effects)}" if effects else ""))
    return "\n".join(lines)


# ---------------------------------------------------------------- the table
@dataclass(frozen=True)
class DemoGraphTable(Table):
    """Section 6.2's experiment: one model per (task, training seed), a test job per model and one per
    task for the replay baseline; a job holds its model, loaded here, so workers test what this process found."""

    CHAPTER = CHAPTER

    def default_seeds(self, budget: str) -> Sequence[int]:
        return DemoGraphScale.at(budget).train_seeds

    def train(self, budget: str, seeds: Sequence[int], options=None) -> int:
        return train_missing(budget, seeds, options)

    def model_entries(self, budget: str, seeds: Sequence[int]) -> Iterable:
        return (model_entry(task, budget, seed) for seed in seeds for task in TASKS)

    def test_jobs(self, budget: str, seeds: Sequence[int]) -> list[tuple]:
        models = {(task, seed): trained(task, budget, seed) for seed in seeds for task in TASKS}
        return ([(task, budget, models[task, s]) for task in TASKS for s in seeds]
                + [(task, budget, None) for task in TASKS])

    test_job = staticmethod(test_model)

    def rows(self, budget: str, seeds: Sequence[int], results: dict[tuple, dict]) -> tuple[list[dict], dict]:
        """Both tasks' rows (perception, graph, policies) over the training seeds, and {"test": the
        fixed test list, "train_demo_seeds": each seed's training demonstrations}."""
        scale = DemoGraphScale.at(budget)
        models = {(task, model.seed): model for task, _, model in results if model is not None}
        tested = {(task, None if model is None else model.seed): out for (task, _, model), out in results.items()}
        rows = [r for task in TASKS for r in task_rows(task, tuple(seeds), models, {s: tested[task, s] for s in seeds},
                                                        tested[task, None], scale)]
        first = {s: train_demo_seeds(s, scale.train_demos) for s in seeds}
        return rows, {
            "test": {"held_out_seeds": [HELD_OUT_SEED, HELD_OUT_SEED + scale.held_out - 1],
                     "episode_seed": EPISODE_SEED, "episodes_per_setting": scale.episodes},
            "train_demo_seeds": {str(s): [r.start, r.stop - 1] for s, r in first.items()}}

    def claims(self, result: Mapping) -> list[dict]:
        """The section's claim (replay works only where the demonstration was made, the graph policy
        anywhere) and our ablations', per task and setting, from the per-seed SR (`compare_rows`: the
        graph policy against replay's one run; its ablations paired with it, the same models): `claim_id`,
        with the effect (a - b) and its 95% interval, "task", "scenario" and "dissertation" (its word, or
        None). No claim is gated on Random (`stats.against_learned`): the table has no Random row."""
        rows = {(r["task"], r["method"], r["scenario"]): r for r in result["rows"] if r["part"] == "policy"}
        out = []
        for task in TASKS:
            for text, a, b, settings, key, higher, paired, theirs in CLAIMS:
                for setting in settings:
                    ra, rb = rows.get((task, a, setting)), rows.get((task, b, setting))
                    if ra is None or rb is None:
                        continue
                    out.append(claim(claim_id(a, b, task, setting, key), self.NAME, text,
                                     **compare_rows(ra, rb, key, higher, paired).as_dict(),
                                     task=task, scenario=setting, dissertation=theirs))
        return out

    def format(self, result: dict) -> str:
        """The printed report of `reproduce demo-graph`: the tables and the claims (no dissertation table)."""
        t = tables(result)
        seeds = result.get("provenance", {}).get("seeds")
        out = [f"Means over the training seeds {seeds} with 95% t intervals over them (two seeds: their range; replay "
               "learns nothing: one run per world)",
               "Perception on held-out demonstrations (shares right)", str(t["perception"]),
               "Precedence graph from perceived quads: edge precision / recall", str(t["graph"]),
               "Policies (SR: goal reached in the true order; goal: reached at all; violations per episode)",
               str(t["policy"])]
        if "localisation" in t:
            out += ["Localisation error of the controllers' aims (cm from the position aimed at to the true one, "
                    "every seed's aims)", str(t["localisation"])]
        found = self.claims(result)
        if found:
            out += ["Claims, from the per-seed values (compare; effect a - b with its 95% interval):\n"
                    + format_claims(found)]
        return "\n\n".join(out)


DEMO_GRAPH = DemoGraphTable(NAME="demo-graph", DISSERTATION=(),  # section 6.2 has no table
                            DESCRIPTION=("Section 6.2: perception accuracy, graph from perceived quads, graph policy "
                                         "vs replay (SR, violations), over training seeds"))
