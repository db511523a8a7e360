"""Print README's chapter 6.2 part (the demonstration precedence graph) from data/results/demo-graph.json, the
shipped `paper` manifests and models of data/models/demo_graph/paper/ (a maintainer's tool: the README quotes no
number by hand, and every sentence that states a result is chosen by the verdicts and numbers of the JSON).

Its printer: python .ci/readme/chapter6_demo.py .
"""
from __future__ import annotations

import glob
import json
from pathlib import Path

from ...demos import TASKS
from .. import demo_graph as D
from ...graphs.precedence import graph_from_record
from ...utils.checkpoint import models_source
from ...utils.stats import HOLDS, VERDICTS, interval_text


HEADLINES = (
    ("demo-graph/sr_above/graph-policy/replay/salad/new-layout",
     "Equipped with the learned precedence graph, our high-level network is expected to generalize well to new "
     "configurations of the demonstrated task, such as making salads in a novel kitchen with all ingredients "
     "placed in different positions."),
    ("demo-graph/sr_above/graph-policy/replay/stacking/other-hand",
     "Therefore, simply mimicking the action sequences of human demonstrators inevitably constrains the robots "
     "with handedness."),
    ("demo-graph/sr_above/graph-policy/replay/stacking/new-layout-other-hand",
     "Instead of learning an action policy from human demonstrations, we hereby propose to capture a middle level "
     "representation of human demonstrations as a high-level environment dynamic to facilitate the robot learning "
     "of the generalizable action policy."),
)
"""Section 6.2's headline claims: (claim id, the dissertation's words), for a notebook's claims table
(`reports.claims_table`): the graph policy against the replay of a demonstration in a new layout, with the other
hand, and with both."""

def readme_section(data: Path | str, *args: str) -> str:
    """The README's generated block of `.ci/readme/chapter6_demo.py`, printed from the committed JSONs under `data`
    (a data folder: the repository's data/, `vgpl_edu.paths.DATA_DIR`; args: what the block's command passes
    after the repository)."""
    data = Path(data)
    argv = ["", str(data.parent), *args]  # the printer's command line

    d = json.loads((data / "results/demo-graph.json").read_text())
    models = [json.loads(Path(p).read_text()) for p in sorted(glob.glob(str(data / "models/demo_graph/paper/*.json")))]
    prov, test = d["provenance"], d["test"]
    seeds = prov["seeds"]
    tasks = list(TASKS)
    rows = d["rows"]
    perception = {r["task"]: r for r in rows if r["part"] == "perception"}
    graph = {(r["task"], r["against"]): r for r in rows if r["part"] == "graph"}
    policy = {(r["task"], r["method"], r["scenario"]): r for r in rows if r["part"] == "policy"}
    claims = D.DEMO_GRAPH.claims(d)


    def text(row: dict, key: str, f: str = "{:.2f}") -> str:
        return interval_text(row.get(key), row.get(f"{key}_ci"), f, seeds=row.get(f"{key}_seeds"))


    def per_task(fn) -> str:
        """"a / b": one value per task, in `tasks`' order."""
        return " / ".join(fn(t) for t in tasks)


    def span(values, f: str = "{:.2f}") -> str:
        values = sorted(values)
        return f.format(values[0]) if f.format(values[0]) == f.format(values[-1]) else \
            f"{f.format(values[0])}-{f.format(values[-1])}"


    def effect(c: dict) -> str:
        e, ci = c.get("effect"), c.get("effect_ci")
        if e is None:
            return ""
        if ci is None or ci[0] == ci[1]:
            return f"effect {e:+.2f}"
        return f"effect {e:+.2f} [{ci[0]:.2f}, {ci[1]:.2f}]"


    def words(items: list[str]) -> str:
        return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


    def tally(found: list[dict]) -> str:
        """"**holds** in 5, **not separated at this budget** in 1 of 6" (the verdicts in `VERDICTS`' order)."""
        return ", ".join(f"**{v}** in {sum(c['verdict'] == v for c in found)}" for v in VERDICTS
                         if any(c["verdict"] == v for c in found)) + f" of {len(found)}"


    def family(text_: str) -> list[dict]:
        return [c for c in claims if c["claim"] == text_]


    # ---------------------------------------------------------------- the method, the run, the header
    commits = sorted({m["commit"][:7] for m in models})
    dirty = any(m["dirty"] for m in models)
    train_s = [m["train_seconds"] for m in models]
    demos = {s: b - a + 1 for s, (a, b) in d["train_demo_seeds"].items()}
    how = prov.get("models", "unrecorded")
    out = [f"`python -m vgpl_edu reproduce demo-graph --budget paper --ship` (trained at commit {', '.join(commits)}, "
           f"{'a dirty' if dirty else 'clean'} tree) trains one model per task and training seed "
           f"({', '.join(map(str, seeds))}): each seed renders its own {span(demos.values(), '{:.0f}')} training "
           "demonstrations, trains the three perception modules on them, and builds the precedence graph from their "
           f"*perceived* quads (nodes and edges seen in at least {D.MIN_SHARE:.0%} of them). The {len(models)} models "
           f"took {sum(train_s):,.0f} s of training in all ({min(train_s):.0f}-{max(train_s):.0f} s each, two at a time; "
           f"their manifests) and are shipped in `data/models/demo_graph/paper/` "
           f"({span([m['bytes'] / 1e6 for m in models], '{:.1f}')} MB each). The table was tested at commit "
           f"{prov['commit'][:7]} with `--models {how}`" + (" (from the shipped files)" if how == "shipped" else "")
           + f" in {prov['wall_time_s']:.0f} s on two cores (`provenance` of `data/results/demo-graph.json`). The test "
           f"list is fixed for every seed and method: {test['held_out_seeds'][1] - test['held_out_seeds'][0] + 1} "
           f"held-out demonstrations per task, and {test['episodes_per_setting']} worlds per setting. The graph policy's "
           "controllers aim where the camera frames put each object (`demos.perception.locate_objects`: colour masks of "
           "the top-down frame), not at the simulator's positions. Means over the "
           f"{len(seeds)} training seeds with 95% t intervals over the seeds (`utils.stats.interval`; success rates "
           "floored at the binomial spread of their test episodes; a row of fewer than 3 seeds prints its range):", ""]
    w = out.append

    # ---------------------------------------------------------------- perception and the graph
    LABELS = (("action_frames", "action frames"), ("object", "object"), ("state_before", "state before"),
              ("state_after", "state after"), ("quads", "whole quads"), ("videos_exact", "whole videos"))
    w(f"- Held-out perception, {' / '.join(tasks)}: "
      + ", ".join(f"{label} {per_task(lambda t, k=k: text(perception[t], k))}" for k, label in LABELS) + ".")
    # each seed's perceived graph against its ground-truth one and against the true order, and the edges it lacks
    missing: dict[str, set] = {}
    cross: dict[str, set] = {}
    for t in tasks:
        true = TASKS[t].true_order()
        for s in seeds:
            with models_source("shipped"):  # the models the table was tested with; never trains here
                g = graph_from_record(D.model_entry(t, "paper", s).extra["graph"])
            lack = set(true.edges) - set(g.edges)
            missing.setdefault(t, set()).update(lack)
            objects = {n: data["quad"][0] for n, data in g.nodes(data=True)}
            cross.setdefault(t, set()).update((u, v) for u, v in lack if u in objects and v in objects
                                              and objects[u] != objects[v])
    same = all(all(v == 1 for v in graph[t, "ground-truth quads"][k]) for t in tasks for k in ("precision_seeds", "recall_seeds"))
    dropped = sum(len(x) for t in tasks for x in graph[t, "ground-truth quads"]["dropped_seeds"])
    truth_line = (f"every seed's perceived graph equals its ground-truth one (edge precision and recall 1.00"
                  + (", no edge dropped" if not dropped else f", {dropped} edges dropped to break cycles") + ")"
                  if same else
                  f"against the graph of the same demonstrations' ground-truth quads the perceived graph's edge precision "
                  f"is {per_task(lambda t: text(graph[t, 'ground-truth quads'], 'precision'))} and its recall "
                  f"{per_task(lambda t: text(graph[t, 'ground-truth quads'], 'recall'))} ({dropped} edges dropped to "
                  "break cycles)")
    order = {t: graph[t, "true order"] for t in tasks}
    edges = per_task(lambda t: f"{order[t]['edges']:.0f}")
    reference = per_task(lambda t: f"{order[t]['reference_edges']:.0f}")
    lacking = "; ".join(f"{t}: " + ", ".join(f"{u} -> {v}" for u, v in sorted(missing[t])) for t in tasks)
    n_cross, n_missing = sum(len(cross[t]) for t in tasks), sum(len(missing[t]) for t in tasks)
    w(f"- Graph ({' / '.join(tasks)}): {truth_line}. Against the true order its precision is "
      f"{per_task(lambda t: text(order[t], 'precision'))} and its recall {per_task(lambda t: text(order[t], 'recall'))} "
      f"({edges} of {reference} edges)."
      + (f" The edges the seeds' graphs lack (read from the shipped models), {lacking}, join two different objects in "
         f"{n_cross} of {n_missing} cases: the rule that builds the graph (`graphs.precedence.demo_edges`) links two "
         "actions only through one object's state, so it cannot produce an edge between two objects." if n_missing else ""))

    # ---------------------------------------------------------------- the policies
    w("")
    w(f"Task success (goal reached in the true order), {' / '.join(tasks)}; replay learns nothing and runs once per "
      "world:")
    w("")
    COLUMNS = {"graph policy": "graph policy (perceived positions)"}
    w("| setting | " + " | ".join(COLUMNS.get(m, m) for m in D.METHODS) + " |")
    w("|---|" + "---|" * len(D.METHODS))
    for setting in D.SETTINGS:
        cells = []
        for m in D.METHODS:
            found = [policy[t, m, setting] for t in tasks]
            cells.append(" / ".join(text(r, "SR") if "SR_seeds" in r else f"{r['SR']:.2f}" for r in found))
        w(f"| {setting} | " + " | ".join(cells) + " |")

    w("")
    w("The claims, recomputed from the rows' per-seed values (`demo_graph.DEMO_GRAPH.claims`: `utils.stats.compare`, "
      "paired where the same models run with another policy setting; against replay's one run "
      "`utils.stats.against_reference`), each with its effect (a - b) and the effect's 95% interval:")
    w("")
    for t in tasks:
        for text_, *_ in D.CLAIMS:
            found = [c for c in family(text_) if c["task"] == t]
            if not found:
                continue
            theirs = found[0].get("dissertation")
            parts = []
            for v in VERDICTS:
                mine = [c for c in found if c["verdict"] == v]
                if mine:
                    where = "every setting" if len(mine) == len(D.SETTINGS) else \
                        f"{len(mine)} of {len(found)} settings" if len(found) > 1 else mine[0]["scenario"]
                    parts.append(f"**{v}** in {where} (" + "; ".join(f"{c['scenario']}: {effect(c)}" for c in mine) + ")")
            w(f"- {t}, {text_}: " + "; ".join(parts) + ("" if theirs is None else f"; the dissertation: {theirs}"))

    # the section's claim: away from the demonstration, and on the demonstrated table
    away = family(D.CLAIMS[0][0])
    home = family(D.CLAIMS[1][0])
    replay_away = [policy[t, "replay", s]["SR"] for t in tasks for s in D.AWAY]
    held = [c for c in away if c["verdict"] == HOLDS]
    lead = ("**Replay works only where the demonstration was made; the graph policy works anywhere**"
            if len(held) == len(away) and all(c["verdict"] != HOLDS for c in home)
            and min(policy[t, "replay", D.SETTINGS[0]]["SR"] for t in tasks) > max(replay_away) else
            f"**The graph policy's SR is above replay's in {len(held)} of {len(away)} (task, setting) pairs away from "
            f"the demonstration**")
    w("")
    w(f"{lead}: away from the demonstration replay's SR is {span(replay_away)} and the graph policy's "
      f"{span(policy[c['task'], 'graph policy', c['scenario']]['SR'] for c in away)}; the graph policy's SR above "
      f"replay's: " + tally(away) + ". On the demonstrated table replay's SR ("
      + per_task(lambda t: f"{policy[t, 'replay', D.SETTINGS[0]]['SR']:.2f}") + ") against the graph policy's ("
      + per_task(lambda t: text(policy[t, "graph policy", D.SETTINGS[0]], "SR")) + "), replay's SR above it: "
      + "; ".join(f"{c['task']} **{c['verdict']}**" for c in home) + ".")

    # aiming at the perceived positions
    truepos = family(D.CLAIMS[3][0])
    identical = [(t, s) for t in tasks for s in D.SETTINGS
                 if policy[t, "graph policy (true positions)", s]["SR_seeds"] == policy[t, "graph policy", s]["SR_seeds"]]
    aims = {t: [policy[t, "graph policy", s]["localisation_error"] for s in D.SETTINGS
                if policy[t, "graph policy", s].get("localisation_error")] for t in tasks}
    n_aims = {t: sum(e["aims"] for e in aims[t]) for t in tasks}
    mean_mm = {t: 1000 * sum(e["mean"] * e["aims"] for e in aims[t]) / n_aims[t] for t in tasks if n_aims[t]}
    max_m = max(e["max"] for t in tasks for e in aims[t])
    off = {t: {} for t in tasks}
    for t in tasks:
        for e in aims[t]:
            for name, k in e.get("off_target", {}).items():
                off[t][name] = off[t].get(name, 0) + k
    w("")
    w(f"Aiming at the simulator's positions instead of the perceived ones (the true-position ablation), its SR above the "
      f"graph policy's: " + tally(truepos) + f"; it gives the very same per-seed SR in {len(identical)} of {len(tasks) * len(D.SETTINGS)} "
      f"(task, setting) pairs. The graph policy's aims (every seed's, `localisation_error` of its rows) are "
      + per_task(lambda t: f"{mean_mm[t]:.0f} mm") + f" from the true positions on average, at most {max_m:.2f} m; "
      + "; ".join(f"{sum(off[t].values()):,} of the {n_aims[t]:,} {t} aims land farther from their object than its "
                  f"radius" + (f" ({', '.join(f'{k} {n}' for n, k in sorted(off[t].items()))})" if off[t] else "")
                  for t in tasks) + ".")
    fails = [(t, s) for t in tasks for s in D.SETTINGS if policy[t, "graph policy", s]["SR"] < 1]
    if fails:
        w("Where the graph policy fails (" + "; ".join(f"{t}, {s}" for t, s in fails) + ") it reaches the goal in "
          + span(policy[x, "graph policy", s]["goal"] for x, s in fails) + " of the episodes with "
          + span(policy[x, "graph policy", s]["violations"] for x, s in fails) + " precedence violations per episode. "
          "Hypothesis (not measured; the run that would test it: the same worlds with the perceived graph and "
          "ground-truth states, `agents.graph_policy.GraphPolicy(model.graph, None)` in `demo_graph.test_model`): "
          "its failures come from a misread state (the state module's held-out accuracy is in the first bullet) rather "
          "than from a primitive that went wrong.")

    # random ties: the cross-object limit
    ties = family(D.CLAIMS[2][0])
    rt = {t: [policy[t, "graph policy, random ties", s] for s in D.SETTINGS] for t in tasks}
    w("")
    w(f"With random tie-breaking the SR is " + per_task(lambda t: span(r["SR"] for r in rt[t]))
      + f", the goal is reached in " + per_task(lambda t: span(r["goal"] for r in rt[t]))
      + " of the episodes, with " + per_task(lambda t: span(r["violations"] for r in rt[t]))
      + " precedence violations per episode; the graph policy's SR above it: " + tally(ties) + "."
      + (f" The steps the graph does not order are the cross-object waits it lacks (above); the graph policy keeps "
         f"them only by breaking ties in the demonstrations' mean order (`GraphPolicyConfig.tie_break = \"demo order\"`, "
         "the nodes' `mean_rank`), which is outside the dissertation's precedence graph."
         if all(c["verdict"] == HOLDS for c in ties) and n_cross else ""))
    w("")
    w(("The dissertation reports no numbers for section 6.2" if not D.DEMO_GRAPH.DISSERTATION else
       "The dissertation's numbers are in `demo_graph.DEMO_GRAPH.DISSERTATION`")
      + "; `data/results/demo-graph.json` holds the full tables, notebook 05 discusses them.")

    return "\n".join(out)
