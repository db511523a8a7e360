"""Print README's chapter 5 section (the goal grid world of 5.4.1: Tables 5.1, 5.3 and 5.4) from
data/results/, the shipped `paper` manifests of data/models/goalgrid/paper/ and the 1,000-episode
run of data/bench/ (a maintainer's tool: the README quotes no number by hand).

Its printer: python .ci/readme/chapter5_grid.py .
Every sentence that states a result is printed from the JSONs' rows and claims (`TABLE.claims`,
recomputed from the rows); a reason nothing measured is printed as a hypothesis with the run that
would test it.
"""
from __future__ import annotations

import glob
import json
from collections import Counter
from pathlib import Path

from .. import goal_grid as G
from ...utils import stats
from ...utils.stats import interval_text
from ...world import gridworld

HEADLINES = (
    ("table5.3/sr_above/HRL-GRG/H-DQN",
     "Whereas H-DQN achieves comparable performance to our method for seen goals, but it struggles to generalize "
     "towards unseen goals. On the other hand, our proposed method generalizes well to both seen goals and unseen "
     "goals"),
    ("table5.3/sr_above/HRL-GRG/DQN",
     "the performance of DQN leaves much to be desired for both seen goals and unseen goals"),
    ("table5.3/grg_chains/HRL-GRG",
     "Figure 5.3 shows a visualization of the learned GRG, which captures the goal relations well."),
    ("table5.4/most_harmful/-relation",
     "The results reported in Table 5.4 clearly show that both of them contribute to the performance of our "
     "proposed method, whereas weighing the candidate sub-goals by relations contributes more."),
    ("table5.1/sr_above/DQN/DQN_ONEHOT",
     "It is empirically shown to be better than embedding the goal with a one-hot vector (DQN_ONEHOT) or full "
     "observations of all goal positions (DQN_FULL) (see Table 5.1)."),
)
"""Section 5.4.1's headline claims (the dissertation's words, quoted) for notebook 04's claims table
(`reports.claims_table`): the claim id and its words; the claims of Tables 5.1, 5.3 and 5.4."""


def readme_section(data: Path | str, *args: str) -> str:
    """The README's generated block of `.ci/readme/chapter5_grid.py`, printed from the committed JSONs under `data`
    (a data folder: the repository's data/, `vgpl_edu.paths.DATA_DIR`; args: what the block's command passes
    after the repository)."""
    data = Path(data)
    argv = ["", str(data.parent), *args]  # the printer's command line

    BENCH_1000 = "data/bench/table5.3-paper-1000-episodes.json"  # as the README names it
    LEARNED = ("DQN", "DQN_ONEHOT", "DQN_FULL", "H-DQN", "HRL-GRG", "-relation", "-termination", "-high-level")
    WORD = {stats.HOLDS: "above", stats.DOES_NOT_HOLD: "below", stats.NOT_SEPARATED: "not separated from"}

    d = {t: json.loads((data / f"results/{t}.json").read_text()) for t in G.TABLES}
    models = [json.loads(Path(p).read_text()) for p in sorted(glob.glob(str(data / "models/goalgrid/paper/*.json")))]
    scale = G.GridScale.at("paper")
    seeds = d["table5.3"]["provenance"]["seeds"]
    hrl_cfg = next(m["config"] for m in models if m["name"].startswith("hrl-grg-seed"))


    def row(t, method, split):
        return next(r for r in d[t]["rows"] if r["method"] == method and r["split"] == split)


    def theirs(t, method, split):
        return next(r for r in d[t]["dissertation"] if r["method"] == method and r["split"] == split)


    def trials(r):
        return r.get("episodes") or scale.tasks


    def cell(r, k):
        return interval_text(r[k], r[f"{k}_ci"], seeds=r[f"{k}_seeds"])


    def effect(c):
        if c.get("effect") is None:
            return ""
        ci = c.get("effect_ci")
        return f" (effect {c['effect']:+.2f}" + (f" [{ci[0]:+.2f}, {ci[1]:+.2f}]" if ci else "") + ")"


    def bullet(c):
        text = f"- {c['claim']}: **{c['verdict']}**{effect(c)}"
        if c["id"].endswith("/most_harmful/-relation"):
            text += (f"; it rests on the closest runner-up, {c['closest']} minus -relation; each: " + "; ".join(
                f"{k} above -relation **{v['verdict']}**{effect(v)}" for k, v in c["comparisons"].items()))
        if c["id"].endswith("/grg_chains/HRL-GRG"):
            text += " (the effect: the seeds' chain fraction minus one half)"
        return text


    by_commit = {}
    for m in models:
        by_commit.setdefault(m["commit"][:7], set()).add(m["name"].rsplit("-seed", 1)[0])
    train_s = sum(m["train_seconds"] for m in models)
    kinds = "; ".join(", ".join(sorted(v)) + f" at commit {k}" for k, v in sorted(by_commit.items()))
    out = []
    w = out.append
    w(f"`python -m vgpl_edu reproduce table5.3 --budget paper` (and `table5.4`, `table5.1`) trains every method once per "
      f"training seed {', '.join(map(str, seeds))} (a pre-trained low level per seed, {scale.low_episodes:,} episodes, "
      f"then each method for {scale.hier_episodes:,} episodes on the {len(gridworld.TRAIN_MAPS)} training maps with the "
      f"{len(gridworld.TRAIN_GOALS)} training goals), tests every (method, seed) on the same {scale.tasks} fixed tasks per "
      f"split on the {len(gridworld.TEST_MAPS)} unseen maps, writes `data/results/<table>.json` (each metric's mean over "
      "the seeds, its 95% t interval over them, `SR_ci`, the per-seed values, `SR_seeds`, and for the hierarchical "
      "methods why their options ended) and prints the dissertation's numbers beside ours. Where each committed table's "
      "models came from (`provenance.models`), the commit it was tested at and its test time: "
      + "; ".join(f"`{t}` {x['provenance'].get('models', 'not recorded')} at {x['provenance']['commit'][:7]}, "
                  f"{x['provenance']['wall_time_s']:.0f} s" for t, x in d.items())
      + f". The {len(models)} shipped models ({kinds}"
      f"; {'a dirty tree' if any(m['dirty'] for m in models) else 'clean trees'}) took {train_s:,.0f} s of training in "
      f"all ({train_s / 3600:.2f} core-hours) on the 2-core machine, two at a time and beside other jobs (each model's "
      "time is in its manifest).\n")
    shared = [m for m in dict.fromkeys(r["method"] for t in d for r in d[t]["rows"])
              if sum(any(r["method"] == m for r in d[t]["rows"]) for t in d) > 1]
    same = [m for m in shared if len({json.dumps([r[f"{k}_seeds"] for k in G.METRICS])
                                      for t in d for r in d[t]["rows"] if r["method"] == m}) == len(G.SPLITS)]
    w(f"Each table has {len(seeds)} training seeds: means over them with 95% t intervals over the seeds (SR's spread "
      f"floored at the binomial one of its {scale.tasks} test tasks per seed, `utils.stats.interval`); effects are "
      "differences of mean SR with their 95% interval (`utils.stats.compare`, Welch's t). The methods in more than one "
      f"table ({', '.join(shared)}) are the same shipped files on the same tasks; their per-seed values are identical "
      f"across the tables for {', '.join(same) or 'none of them'}"
      + (f" and differ for {', '.join(m for m in shared if m not in same)}" if len(same) < len(shared) else "")
      + ". Full rows (AS, MS, all goals) in `data/results/` and notebook 04.\n")
    for t, title in (("table5.1", "Table 5.1, the flat DQNs"), ("table5.3", "Table 5.3, the methods"),
                     ("table5.4", "Table 5.4, HRL-GRG's ablations")):
        w(f"{title} (`{t}.json`, {d[t]['provenance']['seeds'].__len__()} seeds):\n")
        w("| method | SR seen | SR unseen | SPL unseen | SR seen / unseen, SPL unseen dissertation |")
        w("|---|---|---|---|---|")
        for m in dict.fromkeys(r["method"] for r in d[t]["rows"]):
            s, u = row(t, m, "seen"), row(t, m, "unseen")
            ts, tu = theirs(t, m, "seen"), theirs(t, m, "unseen")
            w(f"| {m} | {cell(s, 'SR')} | {cell(u, 'SR')} | {cell(u, 'SPL')} | "
              f"{ts['SR']:.2f} / {tu['SR']:.2f}, {tu['SPL']:.2f} |")
        gate = ("; against a learned baseline gated on its SR above Random's: \"baseline did not learn\" otherwise"
                if any(r["method"] == "Random" for r in d[t]["rows"]) else "; no Random row: not gated")
        w(f"\nJudged on the per-seed values (`goal_grid.{t.upper().replace('TABLE', 'TABLE_').replace('.', '_')}.claims`"
          f"{gate}):\n")
        out += [bullet(c) for c in G.TABLES[t].claims(d[t])]
        w("")

    # ---------------------------------------------------------------- against the dissertation, from the rows
    t53 = d["table5.3"]
    oracle = {s: row("table5.3", "Oracle", s)["MS"] for s in G.SPLITS}
    oracle_theirs = [theirs("table5.3", "Oracle", s)["MS"] for s in G.SPLITS]
    rnd = {s: row("table5.3", "Random", s) for s in G.SPLITS}
    rnd_vs = {s: stats.against_reference(r["SR_seeds"], theirs("table5.3", "Random", s)["SR"], trials=trials(r))
              for s, r in rnd.items()}
    w(f"How hard the test tasks are. Our maps have {gridworld.FREE_CELLS[0]}-{gridworld.FREE_CELLS[1]} free cells "
      "(`world.gridworld.FREE_CELLS`, the authors' range). The Oracle's steps (`table5.3.json`, Oracle's `MS`) are "
      + ", ".join(f"{oracle[s]:.1f} ({s})" for s in G.SPLITS)
      + f" against the dissertation's {min(oracle_theirs):.1f}-{max(oracle_theirs):.1f}; Random's SR is "
      + "; ".join(f"{s} {cell(r, 'SR')}, {WORD[rnd_vs[s].verdict]} the dissertation's "
                  f"{theirs('table5.3', 'Random', s)['SR']:.2f}" for s, r in rnd.items())
      + " (our seeds' t interval against its number, `utils.stats.against_reference`).\n")

    ours_vs = []
    for m in LEARNED:
        t = next(t for t in d if any(r["method"] == m for r in d[t]["rows"]))
        r = row(t, m, "unseen")
        ref = theirs(t, m, "unseen")["SR"]
        ours_vs.append((m, r, ref, stats.against_reference(r["SR_seeds"], ref, trials=trials(r)).verdict))
    n = Counter(v for *_, v in ours_vs)
    w(f"Against the dissertation's unseen-goal SR, of the {len(ours_vs)} learned methods ours is "
      + ", ".join(f"{WORD[v]} it in {n[v]}" for v in (stats.HOLDS, stats.DOES_NOT_HOLD, stats.NOT_SEPARATED) if n[v])
      + ": " + "; ".join(f"{m} {r['SR']:.2f} against {ref:.2f} ({WORD[v]})" for m, r, ref, v in ours_vs) + ".\n")

    bench = data / Path(BENCH_1000).relative_to("data")
    if bench.exists():
        b = json.loads(bench.read_text())
        r1000 = next(r for r in b["rows"] if r["method"] == "HRL-GRG" and r["split"] == "unseen")
        r2000 = row("table5.3", "HRL-GRG", "unseen")
        n_tr = trials(r2000)
        again = stats.seed_fields("SR", r1000["SR_seeds"], trials=n_tr)  # today's interval of the stored per-seed values
        more = stats.compare(stats.defined(r2000["SR_seeds"]), stats.defined(r1000["SR_seeds"]), trials=n_tr)
        episodes_1000 = int(Path(BENCH_1000).stem.split("-")[2])  # the run's episodes per model, as its name says
        w(f"Twice the training: HRL-GRG's unseen SR after {episodes_1000:,} episodes per model (`{BENCH_1000}`, its "
          f"`SR_seeds`, interval recomputed) is {cell(again, 'SR')}, after {scale.hier_episodes:,} "
          f"{cell(r2000, 'SR')}; {scale.hier_episodes:,} above {episodes_1000:,}: **{more.verdict}**"
          f"{effect(more.as_dict())}.\n")

    h = row("table5.3", "HRL-GRG", "unseen")
    hrl_vs = next(v for m, *_, v in ours_vs if m == "HRL-GRG")
    w(f"Where HRL-GRG's unseen-goal episodes go (`table5.3.json`, the HRL-GRG unseen row, means over the seeds): "
      f"{100 * h['subgoal_reached']:.0f}% of its options towards a goal in view reach it within the "
      f"{hrl_cfg['run']['max_low_steps']} low-level steps (`subgoal_reached`), {100 * h['ended_by_cap']:.0f}% of all "
      f"options run out of them (`ended_by_cap`), {100 * h['ended_early']:.0f}% end because a goal on the plan came into "
      f"view (`ended_early`), and the tasks it fails are {h['MS_failed']:.1f} shortest-path steps long (`MS_failed`) "
      f"against {h['MS']:.1f} for those it solves (`MS`). Hypothesis (not measured; the run that would test it: "
      f"`python -m vgpl_edu reproduce table5.3 --budget full`, which also trains the low level "
      f"{G.GridScale.at('full').low_episodes // scale.low_episodes}x longer, though not alone): the pre-trained low level "
      f"is what holds HRL-GRG {WORD[hrl_vs]} the dissertation's unseen SR at our scale. Notebook 04 discusses every "
      "row.\n")

    est = [G.TABLES[t].full_estimate(d[t]) for t in G.TABLES]
    w(f"`reproduce <table> --budget full --estimate` gives the dissertation-sized runs "
      f"({G.GridScale.at('full').hier_episodes:,} episodes per model) from these training times: "
      + ", ".join(f"{e['table']} {e['full_core_hours']} core-hours ({e['trainings']} trainings)" for e in est) + ".")
    return "\n".join(out)
