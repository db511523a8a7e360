"""Section 6.2: perception accuracy, the precedence graph from perceived quads, and the policy table.

`python -m vgpl_edu reproduce demo-graph`. Per task (salad, stacking):
1. render training demonstrations (seeds 0..n-1) and held-out ones (seeds 10000..), train the
   three perception modules on the training videos' ground truth and score them on held-out ones;
2. build the precedence graph from the training videos' *perceived* quads (nodes and edges seen
   in at least MIN_SHARE of them; a cycle left by perception errors loses its least-seen edge) and compare it with the graph from their ground-truth quads
   and with the task's true order (edge precision / recall);
3. run the graph-driven policy (perceiving states with the trained module, its controllers
   aiming where the camera frames put the objects), its random-tie ablation, its true-position
   ablation (aiming at the simulator's positions) and the replay baseline, each in the same
   worlds: the replayed demonstration's own table and hand, a new layout (all objects moved), the
   other hand, and both. The rows of the policies that localise the objects carry the
   localisation error of their aims (`localisation_error`: mean and max distance in metres from
   the position aimed at to the true one, over every object the controllers aimed at, and the
   aims that missed the object: farther off than its radius).
The dissertation reports no numbers for section 6.2 (only Figure 6.4), so there is no
dissertation column: what the run must show is the claim of the section, that replay works only
where the demonstration was made and the graph policy works anywhere.
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

from ..agents.graph_policy import GraphPolicy, GraphPolicyConfig, ReplayPolicy
from ..budget import Scale, progress
from ..demos import TASKS
from ..demos.demonstrator import demonstrate, record
from ..demos.perception import PerceptionConfig, evaluate_perception, train_perception
from ..demos.tabletop import LOOKS, Tabletop, random_layout
from ..evaluation import SummaryTable
from ..graphs.precedence import build_precedence_graph, edge_precision_recall
from ..utils import TorchThreads

NAME = "demo-graph"
DESCRIPTION = "Section 6.2: perception accuracy, graph from perceived quads, graph policy vs replay (SR, violations)"
DISSERTATION: list[dict] = []  # section 6.2 has no table
MIN_SHARE = 0.2  # a node or edge must show in this share of the perceived demonstrations
HELD_OUT_SEED = 10_000  # held-out demonstrations start here
EPISODE_SEED = 20_000  # layouts of the evaluation worlds
SETTINGS = ("demo table, same hand", "new layout", "other hand", "new layout, other hand")
METHODS = ("replay", "graph policy", "graph policy, random ties", "graph policy (true positions)")


@dataclass(frozen=True)
class DemoGraphScale(Scale):
    """How much section 6.2's experiment demonstrates, trains and tests at a budget."""

    train_demos: int
    """demonstrations per task, to train perception and build the graph"""
    held_out: int
    """held-out demonstrations per task, to score perception (and the demonstrations replayed)"""
    episodes: int
    """evaluation episodes per task, method and setting"""

    BUDGETS = {"smoke": {"train_demos": 6, "held_out": 2, "episodes": 2},
               "lesson": {"train_demos": 50, "held_out": 10, "episodes": 10},
               "paper": {"train_demos": 100, "held_out": 20, "episodes": 50}}


def other(hand: str) -> str:
    return "left" if hand == "right" else "right"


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


@TorchThreads(1)  # small networks: one thread is the fastest on 2 cores (restored on return)
def run_task(task: str, budget: str, scale: DemoGraphScale) -> list[dict]:
    train = [record(demonstrate(task, s)) for s in progress(range(scale.train_demos), budget, desc=f"{task} demos")]
    held = [record(demonstrate(task, HELD_OUT_SEED + s)) for s in range(scale.held_out)]
    perception = train_perception(train, PerceptionConfig())
    accuracy = evaluate_perception(perception, held)
    rows = [{"part": "perception", "method": "perception", "task": task, "videos": len(held),
             **{k: round(v, 3) for k, v in accuracy.items()}}]

    perceived = [perception.perceive(v.frames)[0] for v in train]
    truth_graph = build_precedence_graph([v.quads for v in train])
    min_count = max(1, round(MIN_SHARE * len(train)))
    graph = build_precedence_graph(perceived, min_count=min_count, break_cycles=True)
    for reference, against in ((truth_graph, "ground-truth quads"), (TASKS[task].true_order(), "true order")):
        p, r = edge_precision_recall(graph, reference)
        rows.append({"part": "graph", "method": "graph from perceived quads", "task": task, "against": against,
                     "precision": round(p, 3), "recall": round(r, 3), "edges": graph.number_of_edges(),
                     "reference_edges": reference.number_of_edges(), "min_count": min_count,
                     "dropped": [list(e) for e in graph.graph["dropped"]]})

    policies = {"replay": None,
                "graph policy": GraphPolicy(graph, perception, GraphPolicyConfig()),
                "graph policy, random ties": GraphPolicy(graph, perception, GraphPolicyConfig(tie_break="random")),
                "graph policy (true positions)": GraphPolicy(graph, perception, GraphPolicyConfig(positions="true"))}
    results: dict[tuple[str, str], list] = {}
    for setting, e, make, video in progress(list(worlds(task, held, scale.episodes)), budget, desc=f"{task} episodes"):
        for method, policy in policies.items():
            policy = ReplayPolicy(video) if policy is None else policy
            outcome = policy.run(make(), np.random.default_rng([EPISODE_SEED, e, 1]))
            results.setdefault((method, setting), []).append(outcome)
    for (method, setting), outs in results.items():
        row = {"part": "policy", "method": method, "task": task, "scenario": setting,
               "SR": round(float(np.mean([o.success for o in outs])), 3),
               "goal": round(float(np.mean([o.goal for o in outs])), 3),
               "violations": round(float(np.mean([o.violations for o in outs])), 3),
               "episodes": len(outs)}
        policy = policies[method]
        if policy is not None and policy.config.positions == "perceived":
            row["localisation_error"] = localisation_error([aim for o in outs for aim in o.aims])
        rows.append(row)
    return rows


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


def run(budget: str, options=None) -> tuple[list[dict], list[int]]:
    """Both tasks' rows (perception, graph, policies); their perception modules train in this
    process (`options` unused: two small trainings, one after the other)."""
    scale = DemoGraphScale.at(budget)
    rows = [r for task in TASKS for r in run_task(task, budget, scale)]
    seeds = [0, scale.train_demos - 1, HELD_OUT_SEED, HELD_OUT_SEED + scale.held_out - 1, EPISODE_SEED]
    return rows, seeds


def tables(result: dict) -> dict[str, SummaryTable]:
    """The tables of a result: perception accuracy, graph edges, the policies, and (in results
    made since the controllers localise the objects) the localisation error of their aims, in cm."""
    rows = result["rows"]
    perception = [{k: v for k, v in r.items() if k not in ("part", "method")} for r in rows if r["part"] == "perception"]
    graph = [{k: r[k] for k in ("task", "against", "precision", "recall", "edges", "reference_edges")}
             for r in rows if r["part"] == "graph"]
    policy = [{k: r[k] for k in ("task", "scenario", "method", "SR", "goal", "violations", "episodes")}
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


def format(result: dict) -> str:
    """The printed report of `reproduce demo-graph`."""
    t = tables(result)
    return "\n\n".join([
        "Perception on held-out demonstrations (shares right)", str(t["perception"]),
        "Precedence graph from perceived quads: edge precision / recall", str(t["graph"]),
        "Policies (SR: goal reached in the true order; goal: reached at all; violations per episode)",
        str(t["policy"])] + ([
        "Localisation error of the controllers' aims (cm from the position aimed at to the true one)",
        str(t["localisation"])] if "localisation" in t else []))
