"""Print README's chapter 2 section (Table 2.1, its ablation and its Table 2.2 stand-in) from
data/results/table2.1.json and the shipped `paper` manifests of data/models/reward_from_vision/paper/
(a maintainer's tool: the README quotes no number, verdict or comparison by hand).

Its printer: python .ci/readme/chapter2.py . [TEST_SECONDS]
TEST_SECONDS: the wall time of `pytest -m paper tests/test_shipped_models.py -k "table2.1 or demo-graph"`, if measured.
Every sentence that states a result is printed from the claims (`TABLE_2_1.claims`, `sensor_claims`, recomputed
from the rows) or from a named field of the JSON; a reason nothing measured is printed as a hypothesis.
"""
from __future__ import annotations

import glob
import json
from pathlib import Path

from ..reward_from_vision import TABLE_2_1
from ..reward_from_vision.tables import (CLAIMS, GATED, interval, row_compare,
                                         sensor_claims)
from ..reward_from_vision.tasks import (ABLATION, METHODS, SCENARIOS, SHIFTED,
                                        SHIFTED_METHODS, TRAINED, Table21Scale)
from ...utils.stats import (DOES_NOT_HOLD, HOLDS, NOT_SEPARATED, VERDICTS, against_reference,
                            interval_text)

HEADLINES = (
    ("table2.1/al_below/ours-low/random-walk/1obj-1scene",
     "trained model based on our proposed reward function outperforms other baseline methods with a significant "
     "margin (less steps to find the target object [...]"),
    ("table2.1/sr_above/ours-high/random-walk/1obj-1scene", "[...] with a higher success rate"),
    ("table2.1/sr_above/RF1/random-walk/1obj-1scene",
     "reward function 1 and 2's performances are worse than random walk, or can not converge"),
    ("table2.1/sr_above/RF2/random-walk/1obj-1scene",
     "\"-\" indicates the model does not converge or during testing the robot is trapped in sub-optimal states for "
     "good (Table 2.1, Reward Func. 2: -, 0.0%)"),
    ("table2.1/al_above/ours-high/ours-low/16obj-4scene",
     "model trained with multiple objects and multiple scenes takes more steps to achieve higher success rates with "
     "the high exploration rate"),
)
"""Chapter 2's headline claims (section 2.4.2's observations): (claim id, the dissertation's words), for a
notebook's claims table (`reports.claims_table`); the first scenario's, where the dissertation tested every
method, and the 16-object one for the exploration rate."""


def readme_section(data: Path | str, *args: str) -> str:
    """The README's generated block of `.ci/readme/chapter2.py`, printed from the committed JSONs under `data`
    (a data folder: the repository's data/, `vgpl_edu.paths.DATA_DIR`; args: what the block's command passes
    after the repository)."""
    data = Path(data)
    argv = ["", str(data.parent), *args]  # the printer's command line
    test_s = float(argv[2]) if len(argv) > 2 else None

    d = json.loads((data / "results/table2.1.json").read_text())
    prov, det = d["provenance"], d["detector"]
    rows = {(r["method"], r["scenario"]): r for r in d["rows"] + d.get("ablation", [])}
    theirs = {(r["method"], r["scenario"]): r for r in d["dissertation"]}
    models = [json.loads(Path(p).read_text()) for p in
              sorted(glob.glob(str(data / "models/reward_from_vision/paper/**/*.json"), recursive=True))]
    policies = [m for m in models if m["name"] != "detector"]
    commits = sorted({m.get("trained_commit", m["commit"])[:7] for m in models})
    dirty = any(m["dirty"] for m in models)
    train_s = sum(m["train_seconds"] for m in models)
    scale = Table21Scale.at("paper")
    seeds = prov["seeds"]
    n = len(seeds)
    scenarios = list(SCENARIOS)
    diss_scenarios = [s for s in scenarios if any(k[1] == s for k in theirs)]
    HEAD = {"1obj-1scene": "1 obj, 1 scene", "4obj-1scene": "4 objs, 1 scene", "16obj-4scene": "16 objs, 4 scenes",
            "1obj-multiroom": "1 obj, multi-room"}  # the table's columns
    LABEL = {s: h.replace(", ", " / ") for s, h in HEAD.items()}  # a scenario in the text
    NAME = {"ours-high": "ours, high exploration", "ours-low": "ours, low exploration"}
    NAME |= {m: f"{m} (ablation)" for m in ABLATION}
    MODELS_HOW = {"shipped": "by re-testing the shipped models (`--models shipped`",
                  "auto": "by the run that trained them (`--models auto`",
                  "train": "by the run that trained them (`--models train`"}

    found = TABLE_2_1.claims(d)
    sensor = sensor_claims(d)
    by_name = {name: [c for c in found if c["claim"] == name] for name, *_ in CLAIMS}


    def effect_text(c):
        """A claim's effect with its 95% interval, in the metric's units ("" where undefined)."""
        e = c.get("effect")
        if e is None:
            return ""
        return interval_text(e, c.get("effect_ci"), "{:+.0f}" if abs(e) >= 10 else "{:+.3f}")


    def al(v):
        return "-" if v is None else f"{v:.0f}" if v >= 100 else f"{v:.3g}"


    def where(cs):
        """The scenarios of these claims, as text."""
        return ", ".join(LABEL[c["scenario"]] for c in cs)


    def tally(cs):
        """'**holds** in all 4 scenarios' or '**holds** in 3 (...), **not separated at this budget** in 1 (...)'."""
        words = [v for v in VERDICTS if any(c["verdict"] == v for c in cs)]
        if len(words) == 1:
            return f"**{words[0]}** in {'all ' if len(cs) > 1 else ''}{len(cs)} scenario{'s' if len(cs) > 1 else ''}"
        return ", ".join(f"**{v}** in {sum(c['verdict'] == v for c in cs)} ({where([c for c in cs if c['verdict'] == v])})"
                         for v in words)


    out = []
    w = out.append
    sizes = sorted(scale.train_steps.values())
    w(f"`python -m vgpl_edu reproduce table2.1 --budget paper` trains the detector on rendered houses that include the "
      f"searched ones ({det['seconds']['total']:.0f} s), tabulates the trunk's features and the detector's output at "
      f"every lattice pose, trains {len(policies)} A2C policies ({len(TRAINED)} methods x {len(scenarios)} scenarios x "
      f"{n} training seeds {', '.join(map(str, seeds))}; {sizes[0] / 1e6:.1f} M to {sizes[-1] / 1e6:.1f} M environment "
      f"steps each) two at a time in worker processes, and tests every (method, seed) on the same "
      f"{scale.episodes_per_target} starts per target with the {scale.max_steps}-step cap. The {len(models)} models "
      f"(trained at commit {', '.join(commits)}, {'a dirty' if dirty else 'clean'} tree) took {train_s:,.0f} s of "
      f"training ({train_s / 3600:.1f} core-hours) on the 2-core machine; the committed `data/results/table2.1.json` "
      f"was written {MODELS_HOW.get(prov.get('models'), 'by `reproduce` (')}, {prov['wall_time_s']:.0f} s; commit "
      f"{prov['commit'][:7]}, {'a dirty' if prov['dirty'] else 'clean'} tree). `pytest -m paper "
      f"tests/test_shipped_models.py -k \"table2.1 or demo-graph\"` re-tests this table and the demo-graph one from "
      f"their shipped models and checks that each gives exactly its committed rows"
      + (f" ({test_s:.0f} s for the two)" if test_s else "") + ". RF1 pays +10 at the task's goal states, as the "
      "dissertation defines it; RF2 and ours read the detector's box area. The detector scores presence AUC / "
      f"accuracy {det['splits']['held_out_houses']['auc']:.2f} / {det['splits']['held_out_houses']['accuracy']:.2f} "
      "on held-out houses (never rendered in training) and "
      f"{det['splits']['unseen_instances']['auc']:.2f} / {det['splits']['unseen_instances']['accuracy']:.2f} on target "
      f"images of unseen instances (`detector` in the JSON). AL / SR, means over the {n} training seeds, with the SR's "
      "95% t interval over the seeds (AL intervals, learning curves and the Table 2.2 stand-in in the JSON and "
      "notebook 01; the dissertation's AL / SR beside ours where it has them, '-' for an AL it does not give):\n")
    head = "| method | " + " | ".join(HEAD[s] + (" | (diss.)" if s in diss_scenarios else "") for s in scenarios) + " |"
    w(head)
    w("|" + "---|" * head.count(" | ") + "---|")
    for m in METHODS + ABLATION:
        cells = []
        for s in scenarios:
            r = rows.get((m, s))
            cells.append("not run" if r is None else f"{al(r['AL'])} / {interval(r, 'SR')}")
            if s in diss_scenarios:
                t = theirs.get((m, s), {})
                cells.append("" if t.get("SR") is None else f"{al(t.get('AL'))} / {t['SR']:.2f}")
        w(f"| {NAME.get(m, m)} | " + " | ".join(cells) + " |")

    w(f"\nJudged on the per-seed values (`reward_from_vision.TABLE_2_1.claims`, printed by `reproduce`): Welch's t over "
      f"the {n} seeds, an SR's spread floored at one seed's binomial spread over its test episodes; the effect is the "
      "first method's mean minus the second's (steps for AL, success rate for SR) with its 95% interval; a claim "
      f"that a method beats {' or '.join(GATED)} needs that method's SR "
      "above the random walk's in the scenario, else its verdict is the gate's. Each claim in the four scenarios, "
      "the dissertation's word beside it:\n")
    for name, cs in by_name.items():
        if not cs:
            continue
        word = cs[0]["dissertation"]
        effects = ", ".join(f"{LABEL[c['scenario']]} {effect_text(c)}" for c in cs if effect_text(c))
        w(f"- {name}" + (f" (dissertation: {word})" if word else "") + f": {tally(cs)}"
          + (f" (effect: {effects})" if effects else ""))
    shifted_diss = {m: theirs.get((m, SHIFTED)) for m in SHIFTED_METHODS}
    for c in sensor:
        t = shifted_diss.get(c["method"])
        r = rows[c["method"], SHIFTED]
        w(f"- Table 2.2 stand-in, {c['claim']} ({LABEL['1obj-1scene']} tested again through it, paired over the seeds): "
          f"**{c['verdict']}** (AL {al(c['AL'][0])} -> {al(c['AL'][1])}, SR {c['SR'][0]:.2f} -> {interval(r, 'SR')}"
          + (f"; effect {effect_text(c)}" if effect_text(c) else "")
          + (f"; the dissertation's real robot: AL {al(t['AL'])}, SR {t['SR']:.2f}" if t else "") + ")")

    # ---------------------------------------------------------------- what the verdicts say
    w("\nWhat the verdicts say:\n")
    main = [c for name in ("ours-low: shorter AL than random walk", "ours-high: higher SR than random walk",
                           "ours-low: shorter AL than RF1",
                           "ours-low: learns faster than RF1 (mean success of the training episodes)")
            for c in by_name.get(name, [])]
    counts = {v: sum(c["verdict"] == v for c in main) for v in VERDICTS}
    exceptions = [c for c in main if c["verdict"] != HOLDS]
    w(f"- **Ours against the baselines** (the chapter's main claim): of its {len(main)} verdicts above (ours-low's AL "
      "below the random walk's and RF1's, ours-high's SR above the random walk's, ours-low's training episodes "
      "succeeding more often than RF1's, in each scenario), " + ", ".join(
          f"{k} {'is' if k == 1 else 'are'} **{v}**" for v, k in counts.items() if k)
      + ("; the exceptions: " + "; ".join(f"{c['claim']} in {LABEL[c['scenario']]} (**{c['verdict']}**)"
                                           for c in exceptions) if exceptions else "") + ".")
    rf2 = by_name["RF2: higher SR than random walk"]
    rf2_below = [c for c in rf2 if c["verdict"] == DOES_NOT_HOLD]
    rf2_other = [c for c in rf2 if c not in rf2_below]
    SHORTER = {HOLDS: "shorter", DOES_NOT_HOLD: "longer", NOT_SEPARATED: "not separated"}  # "a's AL below b's"
    rf2_al = {}
    for s in scenarios:
        if ("RF2", s) in rows and ("random walk", s) in rows:
            word = SHORTER[row_compare(rows["RF2", s], rows["random walk", s], "AL", False).verdict]
            rf2_al.setdefault(word, []).append(f"{LABEL[s]} ({al(rows['RF2', s]['AL'])} against "
                                               f"{al(rows['random walk', s]['AL'])})")
    rf2_als = "; ".join(f"{word} in {', '.join(v)}" for word, v in rf2_al.items())
    w(f"- **RF2 against the random walk**: RF2's SR lies below the random walk's in {len(rf2_below)} of {len(rf2)} "
      "scenarios" + (f" (in {where(rf2_other)}: {tally(rf2_other)})" if rf2_other else "")
      + f"; the AL of its successful episodes against the random walk's (`compare`): {rf2_als}. RF2 pays k times the "
      "detector's box area of the target at every step (`vgpl_edu.rewards.RF2`), more or not than before"
      + (". Hypothesis (not measured; the run that would test it: record the distance to the target at the end of each "
         "failed RF2 test episode, which `evaluate_method` does not keep; notebook 01 plays one RF2 episode): where its "
         "SR lies below the random walk's, its policies learn to stay beside the target, where the box is large, rather "
         "than reach a goal pose (the dissertation's \"trapped\")." if rf2_below else "."))
    rf1 = by_name["RF1: higher SR than random walk"]
    rf1_differs = [c for c in rf1 if c["verdict"] != c["dissertation"]  # where the dissertation tested RF1
                   and theirs.get(("RF1", c["scenario"]), {}).get("SR") is not None]
    curves = ", ".join(f"{LABEL[s]} {rows['RF1', s]['curve']['SR'][0]:.2f} -> {rows['RF1', s]['curve']['SR'][-1]:.2f}"
                       for s in scenarios if "curve" in rows.get(("RF1", s), {}))
    w(f"- **RF1 against the random walk**: RF1's SR above the random walk's: {tally(rf1)} (the dissertation's verdict "
      f"on it: {rf1[0]['dissertation']}). RF1 earns +10 only at the goal states (-0.01 at every other step); the "
      "success of its training episodes "
      f"from the training curve's first window to its last (means over the seeds, the `curve.SR` of RF1's rows): "
      f"{curves}.")
    abl = by_name.get("RF1: higher SR than RF1-detector (the ablation)", [])
    if abl:
        gate = {c["scenario"]: c.get("baseline_vs_random") for c in abl}
        gated = [{"scenario": s, "verdict": v} for s, v in gate.items() if v is not None]
        g = d.get("rf1_goals", [])
        hit = sum(r["detected_goals"] > 0 for r in g)
        true_hit = sum(r["detected_and_true"] > 0 for r in g)
        w(f"- **The ablation RF1-detector**, RF1 paid where the detector's box reaches the goal size instead of at the "
          f"task's goal states: its SR above the random walk's (the gate of the claim on it): {tally(gated)}"
          + (f". In {LABEL['16obj-4scene']} the detector draws a goal-sized box for {hit} of the {len(g)} targets, "
             f"{true_hit} of them at a true goal pose (`rf1_goals` in the JSON: `detected_goals` > 0, "
             f"`detected_and_true` > 0): for the other {len(g) - hit} targets RF1-detector never earns its +10"
             if g else "")
          + ("." if not rf1_differs else
             f". Hypothesis (not measured: the dissertation's code and scenes are not in the repository, so no run here "
             f"tests it): our RF1's verdict differs from the dissertation's in {where(rf1_differs)} because its RF1 was "
             "paid at fewer goal states than ours, as RF1-detector is."))
    hl = by_name["ours-high: longer AL than ours-low"]
    hl_als = ", ".join(f"{LABEL[c['scenario']]} {al(rows['ours-high', c['scenario']]['AL'])} against "
                       f"{al(rows['ours-low', c['scenario']]['AL'])}" for c in hl)
    w(f"- **High exploration, longer AL** (the dissertation: {hl[0]['dissertation']}): {tally(hl)} (AL, ours-high against "
      f"ours-low: {hl_als}).")

    # ours against the dissertation's numbers: each row's interval against its one number
    DIRECTION = {"AL": {HOLDS: "longer", DOES_NOT_HOLD: "shorter", NOT_SEPARATED: "not separated"},
                 "SR": {HOLDS: "higher", DOES_NOT_HOLD: "lower", NOT_SEPARATED: "not separated"}}
    w("\nAgainst the dissertation's numbers (each of our rows' 95% t interval over the seeds against its one number, "
      "`stats.against_reference`; its scenarios only):\n")
    differs = {"AL": [], "SR": []}  # (method, scenario) where our row's interval excludes the dissertation's number
    for m in METHODS:
        parts = []
        for key in ("AL", "SR"):
            got = {}
            for s in diss_scenarios:
                r, t = rows.get((m, s)), theirs.get((m, s), {})
                if r is None or t.get(key) is None:
                    continue
                trials = r["episodes"] if key == "SR" else None
                verdict = against_reference(r[f"{key}_seeds"], t[key], trials=trials).verdict
                if verdict != NOT_SEPARATED:
                    differs[key].append((m, s))
                got.setdefault(DIRECTION[key][verdict], []).append(
                    f"{LABEL[s]} ({al(r[key]) if key == 'AL' else f'{r[key]:.2f}'} against "
                    f"{al(t[key]) if key == 'AL' else f'{t[key]:.2f}'})")
            if got:
                parts.append(f"{key} " + "; ".join(f"{word} in {', '.join(v)}" for word, v in got.items()))
        if parts:
            w(f"- {NAME.get(m, m)}: " + ". ".join(parts))
    trained_al = [(m, s) for m, s in differs["AL"] if m in TRAINED]
    walk_sr = [s for m, s in differs["SR"] if m == "random walk"]
    goals = [r["true_goals"] for r in d.get("rf1_goals", [])]
    if trained_al:
        w(f"\nHypothesis (not measured; the run that would test it: `python -m vgpl_edu reproduce table2.1 --budget full`, "
          f"{Table21Scale.at('full').train_steps['1obj-1scene'] // scale.train_steps['1obj-1scene']} times the training "
          f"steps): our trained methods' AL differs from the dissertation's ("
          + "; ".join(f"{m} in {', '.join(LABEL[s] for k, s in trained_al if k == m)}"
                      for m in dict.fromkeys(m for m, _ in trained_al)) + ") because of the training (A2C for "
          f"{sizes[0] / 1e6:.1f} M to {sizes[-1] / 1e6:.1f} M steps on a tabulated world, against a GPU-trained A3C on "
          "AI2-THOR).")
    if walk_sr:
        w("\nHypothesis (not measured: the dissertation's AI2-THOR scenes are not in the "
          f"repository, so no run here tests it): our random walk's SR differs from the dissertation's (in "
          f"{', '.join(LABEL[s] for s in walk_sr)}) because of the scenes (ours: "
          + (f"{min(goals)} to {max(goals)} true goal poses per target in {LABEL['16obj-4scene']}, "
             "`rf1_goals[].true_goals`; " if goals else "") + f"a {scale.max_steps}-step cap as the dissertation's).")
    return "\n".join(out)
