"""Print README's chapter 5.4.2 part (Tables 5.5, 5.6 and Figure 5.6, where committed) from data/results/ and
the shipped `paper` manifests and models of data/models/grg_search/paper/ (a maintainer's tool: the README quotes
no number by hand, and every sentence that states a result is chosen by the verdicts and numbers of the JSON).

Its printer: python .ci/readme/chapter5_search.py . [table5.5=SECONDS] [table5.6=SECONDS]
SECONDS: the wall time of the training `reproduce <table> --budget paper --ship`, if it was measured.
"""
from __future__ import annotations

import functools
import glob
import json
from pathlib import Path

import numpy as np

from . import command_seconds, took_text
from .. import grg_search as G
from ..grg_search.tables import above_random, drops
from ...utils.stats import (BASELINE_DID_NOT_LEARN, DOES_NOT_HOLD, HOLDS, NOT_SEPARATED, VERDICTS,
                            against_reference, defined, interval_text)


HEADLINES = (
    ("table5.5/sr_gain_above/HRL-GRG/SCENE_PRIORS/unseen_rooms/unseen_goals",
     "We report the results in Table 5.5 where we compare the two methods in terms of their performance improvement "
     "over the RANDOM method. [...] we observe a superior generalization ability of our method especially to the "
     "unseen goals."),
    ("table5.5/sr_drops_unseen/SCENE_PRIORS/seen_rooms",
     "Table 5.5 indicates an overfitting issue of the SCENE PRIORS method as reported in Yang et al. (2018) as well."),
    ("table5.6/sr_above/HRL-GRG/HRL/single_house/unseen_goals",
     "Similar to the grid-world domain, the baseline methods lack generalization ability towards achieving the "
     "unseen goals, even though they perform fairly well for the seen ones."),
    ("table5.6/sr_above/HRL-GRG/HRL/multiple_houses/unseen_houses",
     "all the baselines struggle with the object search task under multiple environments even during the training "
     "stage. In comparison, our method achieves far superior performance with the help of the object relations "
     "captured by our GRG"),
    ("fig5.6/true_share_above_chance/HRL-GRG",
     "Figure 5.6: The object relations captured by our GRG in the House3D environment for the robotic object search "
     "task."),
)
"""Section 5.4.2's headline claims (the dissertation's words, quoted) for notebook 04b's claims table
(`reports.claims_table`): the claim id and its words; the claims of Tables 5.5 and 5.6 and Figure 5.6."""


def readme_section(data: Path | str, *args: str) -> str:
    """The README's generated block of `.ci/readme/chapter5_search.py`, printed from the committed JSONs under `data`
    (a data folder: the repository's data/, `vgpl_edu.paths.DATA_DIR`; args: what the block's command passes
    after the repository)."""
    data = Path(data)
    argv = ["", str(data.parent), *args]  # the printer's command line
    # table=SECONDS, or SECONDS+SECONDS for a table trained across runs (`reports.command_seconds`)
    command_s = {a.split("=")[0]: command_seconds(a.split("=")[1]) for a in argv[2:]}

    # the random walk runs once per (cell, goal_k): `random_walk_table` and the sentences below read the same runs
    G.figure.random_walk_success = functools.lru_cache(maxsize=None)(G.figure.random_walk_success)
    PREFIXES = {"table5.5": ("rooms-",), "table5.6": ("house-", "houses-")}
    FULL = "python -m vgpl_edu reproduce {table} --budget full"  # the dissertation-sized run of a table


    def manifests(table: str) -> list[dict]:
        paths = sorted(glob.glob(str(data / "models/grg_search/paper/*.json")))
        found = [json.loads(Path(p).read_text()) for p in paths]
        return [m for m in found if m["name"].startswith(PREFIXES[table])]


    def config_of(models: list[dict], method: str) -> dict:
        return next(m["config"] for m in models if m["name"].split("-seed")[0].endswith(method.replace(" ", "_")))


    def intro(table: str, d: dict, what: str) -> str:
        models = manifests(table)
        commits = sorted({m["commit"][:7] for m in models})
        dirty = any(m["dirty"] for m in models)
        train_s = sum(m["train_seconds"] for m in models)
        prov = d["provenance"]
        scale = d["scale"]
        low = config_of(models, "low")["approach"]
        seconds = command_s.get(table)
        how = prov.get("models", "unrecorded")
        return (f"`python -m vgpl_edu reproduce {table} --budget paper --ship` (trained at commit {', '.join(commits)}, "
                f"{'a dirty tree' if dirty else 'clean tree'}) pre-trains the low level (chapter 4's approach policy, "
                f"{low['total_steps']:,} atomic steps) once per training seed {', '.join(map(str, prov['seeds']))}, "
                f"{what}, then tests every (method, seed) on the same fixed tasks ({scale['tests']} per house in each "
                f"test cell). The {len(models)} models took {train_s:,.0f} s of training, two at a time on the 2-core "
                f"machine (each model's time is in its manifest)"
                + took_text(seconds or [])
                + f". The table was tested at commit {prov['commit'][:7]} with `--models {how}`"
                + (" (from the shipped files)" if how == "shipped" else "")
                + f" in {prov['wall_time_s']:.0f} s (`provenance` of `data/results/{table}.json`). Means over the "
                f"{len(prov['seeds'])} training seeds with 95% t intervals over the seeds (`utils.stats.interval`; a row "
                f"of fewer than 3 seeds prints its range; notebook 04b):\n")


    def fmt(values) -> str:
        return ", ".join(f"{v:.2f}" for v in values)


    def text(row: dict, key: str, f: str = "{:.2f}") -> str:
        return interval_text(row.get(key), row.get(f"{key}_ci"), f, seeds=row.get(f"{key}_seeds"))


    def effect(c) -> str:
        """" (effect +0.12 [0.03, 0.21])" of a claim or a `Comparison`, "" where undefined."""
        e, ci = (c.get("effect"), c.get("effect_ci")) if isinstance(c, dict) else (c.effect, c.effect_ci)
        if e is None or e != e:
            return ""
        if ci is None or any(v != v for v in ci) or ci[0] == ci[1]:
            return f" (effect {e:+.2f})"
        return f" (effect {e:+.2f} [{ci[0]:.2f}, {ci[1]:.2f}])"


    def bullets(found: list[dict]) -> list[str]:
        return [f"- {c['claim']}: **{c['verdict']}**{effect(c)}" for c in found]


    def counts(verdicts: list[str]) -> str:
        """"**holds** in 3, **not separated at this budget** in 1 of 4" (the verdicts in `VERDICTS`' order)."""
        return ", ".join(f"**{v}** in {verdicts.count(v)}" for v in VERDICTS if verdicts.count(v)) + f" of {len(verdicts)}"


    def words(items: list[str]) -> str:
        return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


    def by_verdict(pairs: list[tuple[str, object]]) -> str:
        """(label, comparison) pairs grouped: "holds in a, b (effects ...); not separated at this budget in c (...)"."""
        out = []
        for v in VERDICTS:
            mine = [(label, c) for label, c in pairs if c.verdict == v]
            if mine:
                out.append(f"**{v}** in {len(mine)} of {len(pairs)}: "
                           + "; ".join(f"{label}{effect(c)}" for label, c in mine))
        return "; ".join(out)


    def against_theirs(row: dict, key: str, theirs: float, trials=None):
        """Our seeds' mean against the dissertation's one number (`stats.against_reference`)."""
        return against_reference(row[f"{key}_seeds"], theirs, trials=trials)


    def gate_table(rows: dict, methods: tuple, cells: list, keys: tuple = ("SR",)) -> list[str]:
        """A markdown table: each learned method's metric (each of `keys`) above the same cell's Random's (the
        gate of every claim about that metric against it, `experiments.grg_search.tables.above_random`), verdict
        and effect; a row per (method, metric) when there are several metrics."""
        label = "method" if len(keys) == 1 else "method, metric"
        out = [f"| {label} | " + " | ".join(f"{sc}, {sp}" for sc, sp in cells) + " |", "|---|" + "---|" * len(cells)]
        for m in methods:
            for k in keys:
                found = [above_random(rows[(m, *cell)], rows[("Random", *cell)], k) for cell in cells]
                name = m if len(keys) == 1 else f"{m}, {k}"
                out.append(f"| {name} | " + " | ".join(f"{c.verdict}{effect(c)}" for c in found) + " |")
        return out


    def training_table(methods: tuple, settings: tuple, seeds: list) -> list[str]:
        """Each method's training success over the last tenth of its training, per seed
        (`experiments.grg_search.final_training_success`, read from the shipped models)."""
        out = ["| method | " + " | ".join(settings) + " |", "|---|" + "---|" * len(settings)]
        for m in methods:
            out.append(f"| {m} | " + " | ".join(fmt(G.final_training_success(m, st, s) for s in seeds) for st in settings)
                       + " |")
        return out


    out = []
    w = out.append

    # ---------------------------------------------------------------- Table 5.5
    path55 = data / "results/table5.5.json"
    if path55.exists():
        d = json.loads(path55.read_text())
        models = manifests("table5.5")
        sp_cfg = config_of(models, "SCENE PRIORS")
        sp, hg = sp_cfg["train"], config_of(models, "HRL-GRG")["grg"]
        rooms = d["scale"]["train_rooms"]
        seeds = d["provenance"]["seeds"]
        cells = list(G.SETTINGS["rooms"]["cells"])
        equal = "rooms" in d.get("equal_budget", [])
        sp_what = (f"SCENE PRIORS ({sp['steps']:,} atomic steps, the most HRL-GRG took in any training seed with its "
                   f"low level's pre-training (`models.method_budget`), with HRL-GRG's curriculum over "
                   f"{sp_cfg['curriculum_episodes']:,} episodes, learning rate {sp['lr']:g} and entropy weight "
                   f"{sp_cfg['entropy_weight']:g} from the sweep below)" if equal else
                   f"SCENE PRIORS ({sp['steps']:,} atomic steps)")
        sweeps = [m for m in models if "-sweep" in m["name"]]
        w(intro("table5.5", d, (f"sweeps SCENE PRIORS' learning rate and entropy weight ({len(sweeps)} runs), "
                                if sweeps else "") +
                f"trains {sp_what} and HRL-GRG ({hg['episodes']:,} episodes) on the seen goals of {rooms} training "
                f"rooms of each of the four kinds ({d['scale']['test_rooms']} unseen rooms per kind for testing)"))
        w("Table 5.5, the improvement over Random (the same seed's Random on the same tasks):\n")
        w("| cell | Random SR | method | SR gain ours | SPL gain ours | SR / SPL gain dissertation |")
        w("|---|---|---|---|---|---|")
        rows = {(r["method"], r["scenario"], r["split"]): r for r in d["rows"]}
        theirs = {(r["method"], r["scenario"], r["split"]): r for r in d["dissertation"]}
        for scenario, split in cells:
            rnd = rows[("Random", scenario, split)]
            for m in ("SCENE PRIORS", "HRL-GRG"):
                r, t = rows[(m, scenario, split)], theirs[(m, scenario, split)]
                w(f"| {scenario}, {split} | {text(rnd, 'SR')} | {m} | {text(r, 'SR_gain')} | {text(r, 'SPL_gain')} | "
                  f"{t['SR_gain']:.2f} / {t['SPL_gain']:.2f} |")
        claims = G.TABLE_5_5.claims(d)
        w("\nThe claims, recomputed from the rows' per-seed values (`experiments.grg_search.TABLE_5_5.claims`: "
          "`utils.stats.compare` of the per-seed values, each with its effect and the effect's 95% interval; a claim "
          "against SCENE PRIORS counts only where SCENE PRIORS' score in the claim's metric is above Random's in the "
          "cell, its SR for an SR claim and its SPL for an SPL claim, else \"baseline did not learn\"):\n")
        family = [c for c in claims if "_gain_above/" in c["id"]]
        w(f"- HRL-GRG improves SR / SPL over Random more than SCENE PRIORS, {len(family)} cells and metrics: "
          f"{counts([c['verdict'] for c in family])}")
        out += bullets(claims)

        w(f"\nWhich methods learned: each one's SR and SPL above the same cell's Random's (`compare`, unpaired; "
          f"the gates of the claims above):\n")
        out += gate_table(rows, ("SCENE PRIORS", "HRL-GRG"), cells, ("SR", "SPL"))
        rnd_sr = [rows[("Random", *c)]["SR"] for c in cells]
        tail = {m: [G.final_training_success(m, "rooms", s) for s in seeds] for m in ("SCENE PRIORS", "HRL-GRG", "low")}
        for block in (G.tables.budget_text(d), G.tables.sweep_text(d)):
            if block:  # printed by `TABLE_5_5.format` from the JSON (`total_env_steps`, `sweeps`)
                w("\n" + block.replace("\n  ", "\n- ").replace(":\n", ":\n\n", 1))
        w(f"\nIn the last tenth of its training (`experiments.grg_search.final_training_success`, from the shipped "
          f"models) SCENE PRIORS succeeded in {fmt(tail['SCENE PRIORS'])} of its episodes and HRL-GRG in "
          f"{fmt(tail['HRL-GRG'])} (training seeds {', '.join(map(str, seeds))}), against Random's test SR of "
          f"{min(rnd_sr):.2f}-{max(rnd_sr):.2f} in the four cells; the low level HRL-GRG stands on reached its visible "
          f"object in {fmt(tail['low'])} of its last tenth of pre-training episodes.\n")

        curves = {m: [G.models.training_curve(m, "rooms", s) for s in seeds] for m in ("SCENE PRIORS", "HRL-GRG")}
        tenths_mean = {m: [None if any(c[k] is None for c in cs) else float(np.mean([c[k] for c in cs]))
                           for k in range(10)] for m, cs in curves.items()}
        w("Their training success at each tenth of training, the mean over the seeds "
          "(`grg_search.models.training_curve`; SCENE PRIORS' points average its last 100 episodes; both trained "
          "with HRL-GRG's curriculum, whose first episodes start near the goal): "
          + "; ".join(f"{m} " + " ".join("-" if v is None else f"{v:.2f}" for v in vs) for m, vs in tenths_mean.items())
          + ".\n")

        # HRL-GRG against Random, and against the dissertation's improvement
        hrl_vs_random = [(f"{sc}, {sp}", above_random(rows[("HRL-GRG", sc, sp)], rows[("Random", sc, sp)], "SR"))
                         for sc, sp in cells]
        hrl_vs_diss = [(f"{sc}, {sp}", against_theirs(rows[("HRL-GRG", sc, sp)], "SR_gain",
                                                      theirs[("HRL-GRG", sc, sp)]["SR_gain"])) for sc, sp in cells]
        sp_vs_random = [(f"{sc}, {sp}", above_random(rows[("SCENE PRIORS", sc, sp)], rows[("Random", sc, sp)], "SR"))
                        for sc, sp in cells]
        w(f"HRL-GRG's SR above Random's: {by_verdict(hrl_vs_random)}. HRL-GRG's SR gain above the dissertation's "
          f"(its one number per cell, `stats.against_reference`): {by_verdict(hrl_vs_diss)}. SCENE PRIORS' SR above "
          f"Random's: {by_verdict(sp_vs_random)}.")
        gated = [c for c in claims if c["verdict"] == BASELINE_DID_NOT_LEARN]
        if gated:
            w(f"So {len(gated)} of the table's {len(claims)} claims are \"{BASELINE_DID_NOT_LEARN}\": SCENE PRIORS' "
              "score in the claim's metric is not above Random's in the cell that gates it (the cell itself, or its "
              "seen goals for the two seen-to-unseen SR claims), whatever HRL-GRG's effect"
              + (": at this budget the table compares HRL-GRG with Random, not with SCENE PRIORS."
                 if len(gated) == len(claims) else "."))
        # the dissertation's second observation: the lead on unseen goals against the lead on seen
        lead = {c["id"].rsplit("/", 1)[1].replace("_", " "): c for c in claims if "/unseen_sr_lead_larger/" in c["id"]}
        diss_lead = {sc: [theirs[("HRL-GRG", sc, sp)]["SR_gain"] - theirs[("SCENE PRIORS", sc, sp)]["SR_gain"]
                          for sp in ("seen goals", "unseen goals")] for sc in ("seen rooms", "unseen rooms")}
        hrl_drop = [(sc, drops(rows[("HRL-GRG", sc, "seen goals")], rows[("HRL-GRG", sc, "unseen goals")],
                               rows[("Random", sc, "seen goals")])) for sc in ("seen rooms", "unseen rooms")]
        w(f"\nThe dissertation's second observation, that HRL-GRG's SR lead over SCENE PRIORS is larger on unseen goals "
          f"(its leads, seen / unseen goals: "
          + "; ".join(f"{sc} {a:.2f} / {b:.2f}" for sc, (a, b) in diss_lead.items()) + "): "
          + "; ".join(f"{sc} **{c['verdict']}**{effect(c)}" for sc, c in lead.items())
          + f". The rows measure both parts of the lead: HRL-GRG's SR drop from seen to unseen goals (paired, "
          "`tables.drops`): "
          + by_verdict(hrl_drop) + "; SCENE PRIORS' (paired): "
          + "; ".join(f"{c['id'].rsplit('/', 1)[1].replace('_', ' ')} **{c['verdict']}**{effect(c)}"
                      for c in claims if "/sr_drops_unseen/" in c["id"]) + ".")
        cap = G.limits("rooms", "paper")["max_steps"]
        learned = [label for label, c in sp_vs_random if c.verdict == HOLDS]
        if equal and len(learned) < len(sp_vs_random):
            tried = sorted({(r["lr"], r["entropy_weight"]) for r in d.get("sweeps", [])})
            first_cell = cells[0]
            gain, their_gain = rows[("SCENE PRIORS", *first_cell)], theirs[("SCENE PRIORS", *first_cell)]["SR_gain"]
            sp_curve = tenths_mean["SCENE PRIORS"]
            spl_learned = [f"{sc}, {sp}" for sc, sp in cells if above_random(
                rows[("SCENE PRIORS", sc, sp)], rows[("Random", sc, sp)], "SPL").verdict == HOLDS]

            def where(found: list[str]) -> str:
                return "none of the four cells" if not found else f"{len(found)} of the four cells ({words(found)})"
            w(f"\nSCENE PRIORS' SR is above Random's in {where(learned)} and its SPL in {where(spl_learned)} (the gates "
              f"above). "
              f"Its SR gain in {', '.join(first_cell)} is {text(gain, 'SR_gain')} (the dissertation's "
              f"{their_gain:.2f}). Its training success "
              + (f"goes from {sp_curve[0]:.2f} in the first tenth of training, when the curriculum starts its "
                 f"episodes near the goal, to {sp_curve[-1]:.2f} in the last, when they start anywhere (the curve "
                 "above). " if None not in (sp_curve[0], sp_curve[-1]) else "is in the curve above. ")
              + f"What was tried: "
              f"HRL-GRG's whole budget ({sp['steps']:,} atomic steps, the most of its seeds, its pre-training "
              f"included) with its curriculum, "
              f"and the sweep's {len(tried)} settings of learning rate and entropy weight ("
              + ", ".join(f"{lr:g} / {e:g}" for lr, e in tried) + ") on a quarter of those steps, the best kept. "
              f"Hypothesis (not measured; the run that would test it: `{FULL.format(table='table5.5')}`): a flat "
              f"actor-critic on the sparse success reward of {cap}-step episodes needs more steps than the hierarchy "
              "whose low level is pre-trained to approach what it sees.")
        elif not any(c.verdict == HOLDS for _, c in sp_vs_random):
            w(f"\nSCENE PRIORS is above Random in none of the four cells. Hypothesis (not measured; the run that would test it: `{FULL.format(table='table5.5')}`, SCENE PRIORS at "
          f"the dissertation's training length): SCENE PRIORS, a flat actor-critic on the sparse success reward of "
          f"{cap}-step episodes, has not started to learn in {sp['steps']:,} atomic steps, while HRL-GRG's high level "
          f"only picks which object in view its pre-trained approach policy goes to, so that {hg['episodes']:,} "
          f"episodes are enough for it; the gap in this table would then be one of the budget, not the dissertation's "
          f"argument for the hierarchy. `python -m vgpl_edu reproduce table5.5 --budget full --estimate` gives that "
          f"run's time (see Budgets).")
        else:
            w(f"\n`python -m vgpl_edu reproduce table5.5 --budget full --estimate` gives the dissertation-sized run "
              f"(see Budgets).")

    # ---------------------------------------------------------------- Table 5.6
    path56 = data / "results/table5.6.json"
    if path56.exists():
        d = json.loads(path56.read_text())
        models = manifests("table5.6")
        flat, hg = config_of(models, "DQN")["train"], config_of(models, "HRL-GRG")["grg"]
        seeds = d["provenance"]["seeds"]
        cells = [*G.SETTINGS["house"]["cells"], *G.SETTINGS["houses"]["cells"]]
        w("")
        w(intro("table5.6", d, f"trains DQN and A2C ({flat['steps']:,} atomic steps), HRL and HRL-GRG "
                               f"({hg['episodes']:,} episodes) in one house (seen goals) and in "
                               f"{d['scale']['train_houses']} training houses"))
        w("| setting | goals / houses | method | SR ours | SPL ours | SR / SPL dissertation |")
        w("|---|---|---|---|---|---|")
        theirs = {(r["method"], r["scenario"], r["split"]): r for r in d["dissertation"]}
        rows = {(r["method"], r["scenario"], r["split"]): r for r in d["rows"]}
        for r in d["rows"]:
            t = theirs[(r["method"], r["scenario"], r["split"])]
            w(f"| {r['scenario']} | {r['split']} | {r['method']} | {text(r, 'SR')} | {text(r, 'SPL')} | "
              f"{t['SR']:.2f} / {t['SPL']:.2f} |")
        claims = G.TABLE_5_6.claims(d)
        w("\nThe claims, recomputed from the rows' per-seed values (`experiments.grg_search.TABLE_5_6.claims`; a claim "
          "against DQN, A2C or HRL counts only where that method's SR is above Random's in the cell, else \"baseline "
          "did not learn\"):\n")
        family = [c for c in claims if "/sr_above/" in c["id"]]
        w(f"- HRL-GRG's SR above every other method's on unseen goals and in unseen houses, {len(family)} pairs: "
          f"{counts([c['verdict'] for c in family])}")
        out += bullets(claims)
        w("\nWhich methods learned: each one's SR above the same cell's Random's (`compare`, unpaired; the gate of the "
          "claims above):\n")
        out += gate_table(rows, ("DQN", "A2C", "HRL", "HRL-GRG"), cells)
        w("\nTheir training success over the last tenth of training, per training seed "
          f"{', '.join(map(str, seeds))} (`experiments.grg_search.final_training_success`, from the shipped models; "
          "the flat methods' and HRL's training episodes explore):\n")
        out += training_table(("DQN", "A2C", "HRL", "HRL-GRG"), ("house", "houses"), seeds)

        episodes = {c: rows[("HRL-GRG", *c)]["episodes"] for c in cells}
        hrl_vs_diss = [(f"{sc}, {sp}", against_theirs(rows[("HRL-GRG", sc, sp)], "SR", theirs[("HRL-GRG", sc, sp)]["SR"],
                                                      episodes[(sc, sp)])) for sc, sp in cells]
        w(f"\nHRL-GRG's SR above the dissertation's (its one number per cell, `stats.against_reference`): "
          f"{by_verdict(hrl_vs_diss)}.")
        flat_learned = {m: [c for c in cells if above_random(rows[(m, *c)], rows[("Random", *c)], "SR").verdict == HOLDS]
                        for m in ("DQN", "A2C")}
        diss_flat = [(m, theirs[(m, *cells[0])]["SR"]) for m in ("DQN", "A2C")]
        w(words([f"{m}'s SR is above Random's in {len(c)} of {len(cells)} cells"
                 + (f" ({'; '.join(', '.join(x) for x in c)})" if c else "") for m, c in flat_learned.items()])
          + f" (the gate table); in the dissertation's single house, seen goals, their SR is "
          f"{words([f'{m} {v:.2f}' for m, v in diss_flat])} against its Random's {theirs[('Random', *cells[0])]['SR']:.2f}."
          + ("" if any(flat_learned.values()) else
             f" Hypothesis (not measured; the run that would test it: `{FULL.format(table='table5.6')}`): flat learners "
             f"on a {G.limits('house', 'paper')['max_steps']}-step cap have not started to learn in {flat['steps']:,} "
             "atomic steps."))
        # HRL: seen -> unseen goals in the single house, seen -> unseen houses
        hrl_claim = next(c for c in claims if c["id"].endswith("/sr_drops_unseen/HRL/single_house"))
        houses_drop = drops(rows[("HRL", "multiple houses", "seen houses")], rows[("HRL", "multiple houses", "unseen houses")],
                            rows[("Random", "multiple houses", "seen houses")])
        diss_hrl = [theirs[("HRL", *c)]["SR"] for c in cells]
        w(f"\nHRL (H-DQN on the same pre-trained low level): its SR drops from seen to unseen goals in the single house: "
          f"**{hrl_claim['verdict']}**{effect(hrl_claim)}; from seen to unseen houses (paired, `tables.drops`): "
          f"**{houses_drop.verdict}**{effect(houses_drop)}. The dissertation's HRL goes from {diss_hrl[0]:.2f} to "
          f"{diss_hrl[1]:.2f} on unseen goals in its single house and from {diss_hrl[2]:.2f} to {diss_hrl[3]:.2f} in "
          "unseen houses."
          + (" Hypothesis (not measured; the run that would test it: the sub-goals HRL's high level picks on the single "
             "house's unseen goals, e.g. `python -c \"from vgpl_edu.experiments import grg_search as G; "
             "print(G.cell_episode('HRL', 'house', ('single house', 'unseen goals'), 'paper', 1)[1])\"` over the cell's "
             "tasks, against HRL-GRG's): HRL's high level scores every category from the whole view and does not learn "
             "which sub-goal serves a goal it was never given, which is what the GRG's relations supply."
             if hrl_claim["verdict"] == HOLDS else
             " So at this budget the rows do not show the dissertation's HRL losing its success on unseen goals."))
        widths = {}
        for setting in ("house", "houses"):
            found = [r["SR_ci"][1] - r["SR_ci"][0] for r in d["rows"] if r["setting"] == setting and r.get("SR_ci")]
            widths[setting] = (sum(found) / len(found), min(r["episodes"] for r in d["rows"] if r["setting"] == setting))
        w(f"\nThe SR intervals are {widths['house'][0]:.2f} wide on average in the single house ({widths['house'][1]} "
          f"test episodes per seed and cell) and {widths['houses'][0]:.2f} in the multiple houses "
          f"({widths['houses'][1]}), over {len(seeds)} training seeds.")

        w("\nRandom's SR is a property of the task: the chance that a "
          f"{G.limits('house', 'paper')['max_steps']}-step random walk passes a goal pose. "
          "`experiments.grg_search.random_walk_table` walks each fixed test task 20 times on its house's transition "
          "table, with the tables' goal region (the views with at least the 5th largest target area) and looser ones "
          "(goal_k, with the mean goal poses per target in brackets):\n")
        w(G.random_walk_table("paper", table=d))
        ks = G.figure.RANDOM_WALK_GOAL_K
        walk = {c: [G.figure.random_walk_success(G.SETTINGS[st]["cells"][c], "paper", k) for k in ks]
                for st in ("house", "houses") for c in G.SETTINGS[st]["cells"]}
        inside = [f"{sc}, {sp}" for (sc, sp), runs in walk.items() if rows[("Random", sc, sp)].get("SR_ci")
                  and rows[("Random", sc, sp)]["SR_ci"][0] <= runs[0]["SR"] <= rows[("Random", sc, sp)]["SR_ci"][1]]
        reach = [(f"{sc}, {sp}", runs[-1]["SR"], theirs[("Random", sc, sp)]["SR"]) for (sc, sp), runs in walk.items()]
        poses = [runs[0]["poses"] for runs in walk.values()]
        diss_rnd = {c: theirs[("Random", *c)]["SR"] for c in cells}
        w(f"\nWith the tables' goal region (goal_k={ks[0]}) the walk's SR lies inside our Random's interval in "
          f"{len(inside)} of {len(walk)} cells" + (f" ({'; '.join(inside)})" if inside else "")
          + f"; with goal_k={ks[-1]} it reaches the dissertation's Random in "
          + f"{sum(a >= b for _, a, b in reach)} of {len(reach)} cells ("
          + "; ".join(f"{c} {a:.2f} against {b:.2f}" for c, a, b in reach) + "). "
          f"The dissertation's Random ranges from {min(diss_rnd.values()):.2f} "
          f"({' / '.join(min(diss_rnd, key=diss_rnd.get))}) to {max(diss_rnd.values()):.2f} "
          f"({' / '.join(max(diss_rnd, key=diss_rnd.get))}) over its four cells, ours (goal_k={ks[0]}) from "
          f"{min(r[0]['SR'] for r in walk.values()):.2f} to {max(r[0]['SR'] for r in walk.values()):.2f}; our houses "
          f"come from one generator, with {min(poses):,.0f}-{max(poses):,.0f} poses per house (the table above). "
          "Hypothesis (not measured; the run that would test it needs the dissertation's houses, starts and goal test, "
          "which it does not give): its goal region was larger (boxes tie in size when a large object fills the frame), "
          "its starts were nearer (ours are drawn anywhere in the house), and its houses or target lists differ between "
          "its settings. Notebook 04b runs the same walk.")

    # ---------------------------------------------------------------- Figure 5.6
    path_fig = data / "results/fig5.6.json"
    if path_fig.exists():
        d = json.loads(path_fig.read_text())
        r = d["rows"][0]
        n = len(defined(r["true_share_seeds"]))
        w(f"\nFigure 5.6 (`reproduce fig5.6`, from the HRL-GRG models of Table 5.6's training houses; means over {n} "
          f"training seeds with 95% t intervals): {text(r, 'true_share')} of the GRG's strong edges (w >= {G.STRONG}) "
          f"are relations the generator placed objects by, against {r['chance']:.3f} of all category pairs, and "
          f"{text(r, 'room_share')} join two categories that share a room type, against {r['room_chance']:.3f}; "
          f"strong edges per seed {r['strong_edges']}.\n")
        claims = G.FIG_5_6.claims(d)
        out += bullets(claims)
        true_c, room_c = claims
        said = {HOLDS: "more often than chance", DOES_NOT_HOLD: "less often than chance",
                NOT_SEPARATED: "not separated from chance"}
        w(f"\nThe GRG counts which category's sub-goal led to which goal. Two kinds of relation can make a sub-goal "
          f"useful in a house: which room a goal is in (categories that share a room type) and where in that room it "
          f"stands (the generator's placement relations). The strong edges join categories of one room type "
          f"{said.get(room_c['verdict'], room_c['verdict'])} ({r['room_share']:.2f} against {r['room_chance']:.3f}, "
          f"{r['room_share'] / r['room_chance']:.1f} times chance) and are placement relations "
          f"{said.get(true_c['verdict'], true_c['verdict'])} ({r['true_share']:.2f} against {r['chance']:.3f}, "
          f"{r['true_share'] / r['chance']:.1f} times chance). Drawn as a graph in notebook 04b. "
          "`reproduce table5.6 --budget full --estimate` gives the dissertation-sized run (see Budgets).")

    return "\n".join(out)
