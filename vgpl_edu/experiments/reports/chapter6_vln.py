"""Print README's chapter 6.1 part (Table 6.1, its claims and the discussion) from data/results/table6.1.json and
the shipped `paper` manifests of data/models/vln/paper/ (a maintainer's tool: the README quotes no number by hand,
and every sentence that states a result is printed from the claims, as `TABLE_6_1.claims` judges the rows now).

Its printer: python .ci/readme/chapter6_vln.py . [SECONDS]
SECONDS: the wall time of `reproduce table6.1 --budget paper --ship`, if it was measured (the README's: 2820).
"""
from __future__ import annotations

import glob
import json
from pathlib import Path

from . import command_seconds, took_text
from ...envs.vln import SUCCESS_RADIUS
from .. import vln as V
from ...utils.stats import HOLDS, compare, interval_text


HEADLINES = (
    ("table6.1/drops_less/hierarchical/follower",
     "Since the sub-task is provided as a simple concept, we decouple the policy learning from the language "
     "understanding. As a result, our two-layer hierarchical method is expected to be more robust."),
    ("table6.1/extra_data_raises_unseen_sr/hierarchical",
     "The additional dataset supplements the VLN dataset with sub-goals that are of high variety [...], which in "
     "consequence help to learn a more robust low-level policy."),
    ("table6.1/above_random_walk/hierarchical",
     "The instructions transfer the high-level environment dynamics that enable the policy to generalize towards "
     "the new environments."),
)
"""Section 6.1's headline claims: (claim id, the dissertation's words), for a notebook's claims table
(`reports.claims_table`): the hierarchical model's robustness (its drop from seen to unseen houses against the
follower's), the extra low-level data, and the hierarchical model in houses it never saw."""

def readme_section(data: Path | str, *args: str) -> str:
    """The README's generated block of `.ci/readme/chapter6_vln.py`, printed from the committed JSONs under `data`
    (a data folder: the repository's data/, `vgpl_edu.paths.DATA_DIR`; args: what the block's command passes
    after the repository)."""
    data = Path(data)
    argv = ["", str(data.parent), *args]  # the printer's command line
    seconds = command_seconds(argv[2] if len(argv) > 2 else None)  # SECONDS, or SECONDS+SECONDS across runs

    d = json.loads((data / "results/table6.1.json").read_text())
    models = [json.loads(Path(p).read_text()) for p in sorted(glob.glob(str(data / "models/vln/paper/*.json")))]
    prov, train, data = d["provenance"], d["train"], d["data"]
    seeds = prov["seeds"]
    at = {(r["method"], r["split"]): r for r in d["rows"]}
    claims = {c["id"].split("/", 1)[1]: c for c in V.TABLE_6_1.claims(d)}  # judged now from the rows, never the stored ones
    n_seeds = sorted({r["n_seeds"] for r in d["rows"] if "n_seeds" in r})
    commits = sorted({m["commit"][:7] for m in models})
    dirty = any(m["dirty"] for m in models)
    train_s = sum(m["train_seconds"] for m in models)
    HIER, FOLLOW, ABL = "hierarchical", "follower", "hierarchical, no extra data"
    NAMES = {FOLLOW: "the follower", HIER: "the hierarchical model", ABL: "the hierarchical model without the extra data"}


    def effect(c: dict, fmt: str = "{:+.3f}") -> str:
        return "" if c.get("effect") is None else f" (effect {interval_text(c['effect'], c['effect_ci'], fmt)})"


    def bullet(c: dict) -> str:
        return f"- {c['claim']}: **{c['verdict']}**{effect(c)}"


    def values(xs, fmt: str = "{:.2f}") -> str:
        return ", ".join(fmt.format(x) for x in xs)


    def names(methods) -> str:
        ms = [NAMES[m] for m in methods]
        return ms[0] if len(ms) == 1 else ", ".join(ms[:-1]) + " and " + ms[-1]


    def by_verdict(kind: str) -> dict[str, list[str]]:
        """{verdict: [method, ...]} of the claims `kind/<method>`, in the table's order."""
        out: dict[str, list[str]] = {}
        for m in V.LEARNED:
            out.setdefault(claims[f"{kind}/{V.method_id(m)}"]["verdict"], []).append(m)
        return out


    def sr(m: str, split: str) -> list[float]:
        return at[m, split]["SR_seeds"]


    out = [f"`python -m vgpl_edu reproduce table6.1 --budget paper --ship` (trained at commit {', '.join(commits)}, "
           f"{'a dirty' if dirty else 'clean'} tree) trains the follower, the hierarchical model and the hierarchical model "
           f"without the extra low-level data once per training seed {', '.join(map(str, seeds))}: "
           f"{train['teacher_iterations']:,} batches of {train['batch']} episodes with teacher forcing, then "
           f"{train['student_iterations']:,} with student forcing, on the {data['train_houses']} training houses' routes "
           f"({data['train_routes']} per house, {data['instructions']} instructions each; `{data['folder']}/`). "
           f"The {len(models)} models took {train_s:,.0f} s of training, two at a time on the 2-core machine"
           + took_text(seconds) + ". Each is tested on every "
           f"(route, instruction) of val seen ({data['val_seen_routes']} new routes per training house, "
           f"{at[FOLLOW, 'val seen']['episodes']} episodes) and val unseen ({data['unseen_houses']} houses never trained "
           f"in, {data['val_unseen_routes']} routes each, {at[FOLLOW, 'val unseen']['episodes']} episodes). The random walk "
           f"makes {d['random_walk_hops']} random moves, the training routes' mean, then stops. Means over the "
           f"{' or '.join(map(str, n_seeds))} training seeds with their 95% t intervals over the seeds (a success rate's "
           "floored at its test episodes' binomial spread; `data/results/table6.1.json`, notebook 05):", "",
           "| method | split | SR | SPL | NE (m) | OSR |", "|---|---|---|---|---|---|"]
    for r in d["rows"]:
        cells = [interval_text(r[k], r[f"{k}_ci"], seeds=r.get(f"{k}_seeds")) if f"{k}_ci" in r else f"{r[k]:.2f}"
                 for k in V.METRICS]
        out.append(f"| {r['method']} | {r['split']} | " + " | ".join(cells) + " |")
    out += ["", "The dissertation reports no numbers for section 6.1. Judged by `stats.compare` on the per-seed SR "
            "(`experiments.vln.TABLE_6_1.claims`; a method's own drop paired by seed, two methods unpaired; the effect is "
            "the difference of SR, or of drops in SR, with its 95% interval):", ""]
    out += [bullet(c) for c in claims.values()]
    by_commit: dict[str, list[int]] = {}
    for m in models:
        by_commit.setdefault(m["commit"][:7], []).append(m["seed"])
    out += ["", ("The models were trained " + ("in one run" if len(by_commit) == 1 else f"in {len(by_commit)} runs")
                 + " (" + "; ".join(f"at commit {c}: training seeds {', '.join(map(str, sorted(set(ss))))}"
                                    for c, ss in sorted(by_commit.items(), key=lambda kv: min(kv[1]))) + "). "
                 "The committed table was tested from ")
            + ("the shipped files (`--models shipped`)" if prov.get("models") == "shipped"
               else f"models {prov.get('models')!r}")
            + f" at commit {str(prov['commit'])[:7]} in {prov['wall_time_s']:.0f} s.", ""]

    # -- above the random walk
    floor = at["random walk", "val unseen"]["SR"]
    above = by_verdict("above_random_walk")
    para = [f"SR in unseen houses above the random walk's {floor:.2f}: " + "; ".join(
        f"**{v}** for {names(ms)}" for v, ms in above.items()) + "."]
    for m in [m for v, ms in above.items() if v != HOLDS for m in ms]:  # the per-seed values behind a wide interval
        xs, c = sr(m, "val unseen"), claims[f"above_random_walk/{V.method_id(m)}"]
        low = min(range(len(xs)), key=xs.__getitem__)
        para.append(f"{NAMES[m][0].upper() + NAMES[m][1:]}'s SR in unseen houses is {values(xs)} over seeds "
                    f"{', '.join(map(str, seeds))} (`SR_seeds`): its seed {seeds[low]} ({xs[low]:.2f}) is the lowest, "
                    f"and the t interval over the {len(xs)} seeds of its effect over the random walk is "
                    f"{interval_text(c['effect'], c['effect_ci'], '{:+.2f}')}.")
    out.append(" ".join(para))
    out.append("")

    # -- the section's expectation: the hierarchical model drops less than the follower
    less = claims["drops_less/hierarchical/follower"]
    drop = {m: [a - b for a, b in zip(sr(m, "val seen"), sr(m, "val unseen"))] for m in V.LEARNED}
    diff = [h - f for h, f in zip(drop[HIER], drop[FOLLOW])]
    more = sum(x > 0 for x in diff)
    lo, hi = less["effect_ci"] if less.get("effect_ci") else (None, None)
    where = ("" if lo is None else "includes 0" if lo <= 0 <= hi else "lies above 0: the hierarchical model drops more"
             if lo > 0 else "lies below 0: the hierarchical model drops less")
    own = by_verdict("drops_to_unseen")
    para = [f"The section's expectation, that the hierarchical model's SR drops less from seen to unseen houses than "
            f"the follower's: **{less['verdict']}**{effect(less)}" + (f"; the interval of the difference of the mean "
                                                                     f"drops {where}." if where else ".")]
    para.append(f"Seed by seed ({', '.join(map(str, seeds))}) the SR drops from val seen to val unseen by "
                f"{values(drop[FOLLOW], '{:+.3f}')} for the follower and {values(drop[HIER], '{:+.3f}')} for the "
                f"hierarchical model (val seen minus val unseen `SR_seeds`), so the hierarchical model's drop minus the "
                f"follower's is {values(diff, '{:+.3f}')}: it dropped more than the follower in {more} of the "
                f"{len(diff)} seeds. The claim compares the two methods' drops unpaired (their models of one seed are "
                "separate trainings).")
    para.append("Each model's own drop (paired by seed): " + "; ".join(f"{names(ms)}: **{v}**" for v, ms in own.items())
                + " (effects " + ", ".join(
                    f"{NAMES[m].replace('the ', '', 1)} "
                    + interval_text(claims[f"drops_to_unseen/{V.method_id(m)}"]["effect"],
                                    claims[f"drops_to_unseen/{V.method_id(m)}"]["effect_ci"], "{:+.3f}")
                    for m in V.LEARNED) + ").")
    if HOLDS not in own:
        para.append("Why no model's drop is shown is a hypothesis (not measured; no run in the repository tests it: every "
                   "house of every split comes from the one generator, `world.generate.generate_house`, with other seeds, "
                   "and the views are always `envs.vln.view_features`): our unseen houses come from the same generator as "
                   "the training ones, and the views are semantic class shares and a depth histogram, while R2R's unseen "
                   "houses are other real buildings seen through ResNet features, where followers are reported to lose "
                   "part of their success.")
    out.append(" ".join(para))
    out.append("")

    # -- the hierarchical model against the follower (not one of the table's claims: `stats.compare` on the rows here)
    vs = {s: compare(sr(HIER, s), sr(FOLLOW, s), trials=at[FOLLOW, s]["episodes"]) for s in V.SPLITS}
    para = ["The hierarchical model's SR against the follower's (`stats.compare` of the rows' `SR_seeds`, unpaired, "
            "computed by this printer, not one of the table's claims): " + "; ".join(
                f"in {s}, above it **{c.verdict}** (effect {interval_text(c.effect, c.effect_ci, '{:+.3f}')})"
                for s, c in vs.items()) + "."]
    xs, fs = sr(HIER, "val unseen"), sr(FOLLOW, "val unseen")
    low = min(range(len(xs)), key=xs.__getitem__)
    para.append(f"In unseen houses its seeds reach {values(xs)} and the follower's {values(fs)} (seeds "
                f"{', '.join(map(str, seeds))}); its seed {seeds[low]} ({xs[low]:.2f}) is "
                + (f"{min(fs) - xs[low]:.2f} below the follower's lowest seed" if xs[low] < min(fs) else
                   "within the follower's seeds") + ", and its other seeds "
                + ("lie within the follower's range" if all(min(fs) <= x <= max(fs) for i, x in enumerate(xs) if i != low)
                   else "differ from the follower's of the same seed by "
                        + ", ".join(f"{x - fs[i]:+.2f} (seed {seeds[i]})" for i, x in enumerate(xs) if i != low))
                + ".")
    memory = [m["name"] for m in models if m["config"]["agent"].get("subgoal_memory")]
    if vs["val unseen"].verdict != HOLDS:
        para.append("Why it is not shown to be above the follower is a hypothesis (not measured; the run that would test "
                    "it: `python -c \"import dataclasses as dc; from vgpl_edu.experiments import vln as V; from "
                    "vgpl_edu.agents.vln import evaluate_routes, summarize; [print(s, sp, summarize(evaluate_routes(a, "
                    "V.test_batch(sp, 'paper')))) for s in (" + ", ".join(map(str, seeds)) + ") for a in "
                    "[V.train_agent(dc.replace(V.agent_config('hierarchical', 'paper', s), subgoal_memory=True), "
                    "'paper')[0]['net']] for sp in ('val_seen', 'val_unseen')]\"`): its low level reads the instruction "
                    "only through the views the sub-goal makes it attend to (Eq. 6.6), and its high level's query is only "
                    "what the agent sees (Eq. 6.5), so it cannot tell how far along the instruction it is. "
                    "`VLNConfig(subgoal_memory=True)` adds that memory; "
                    + (f"{len(memory)} of the {len(models)} shipped `paper` models have it"
                       if memory else f"none of the {len(models)} shipped `paper` models has it (their manifests' "
                                      "`config.agent.subgoal_memory`): it was never run at `paper`") + ".")
    out.append(" ".join(para))
    out.append("")

    # -- oracle success against success
    gaps = {m: at[m, "val unseen"]["OSR"] - at[m, "val unseen"]["SR"] for m in V.LEARNED}
    out.append(f"In unseen houses every model's oracle SR is above its SR (OSR minus SR, the share of episodes that came "
               f"within {SUCCESS_RADIUS} m of the goal but stopped farther away: "
               + ", ".join(f"{NAMES[m].replace('the ', '', 1)} {at[m, 'val unseen']['OSR']:.2f} - "
                           f"{at[m, 'val unseen']['SR']:.2f} = {g:.2f}" for m, g in gaps.items())
               + "): in that share of its episodes a model passed the goal and walked on."
               if all(g > 0 for g in gaps.values()) else
               "OSR minus SR in unseen houses: " + ", ".join(f"{NAMES[m]} {g:.2f}" for m, g in gaps.items()) + ".")
    out.append("Notebook 05 draws a route with its instruction, the equations beside their functions, and the attention "
               "over the words along an episode.")
    return "\n".join(out)
