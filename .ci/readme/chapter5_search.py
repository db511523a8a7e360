"""Print README's chapter 5.4.2 part (Tables 5.5, 5.6 and Figure 5.6, where committed) from data/results/ and
the shipped `paper` manifests of data/models/grg_search/paper/ (a maintainer's tool: the README quotes no number
by hand).

usage: python .ci/readme/chapter5_search.py . [table5.5=SECONDS] [table5.6=SECONDS]
SECONDS: the wall time of the training `reproduce <table> --budget paper --ship`, if it was measured.
"""
import glob
import json
import sys
from pathlib import Path

repo = Path(sys.argv[1])
command_s = dict((a.split("=")[0], float(a.split("=")[1])) for a in sys.argv[2:])
sys.path.insert(0, str(repo))
from vgpl_edu.experiments import grg_search as G  # noqa: E402
from vgpl_edu.utils.stats import interval_text  # noqa: E402

PREFIXES = {"table5.5": ("rooms-",), "table5.6": ("house-", "houses-")}


def manifests(table: str) -> list[dict]:
    paths = sorted(glob.glob(str(repo / "data/models/grg_search/paper/*.json")))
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
    return (f"`python -m vgpl_edu reproduce {table} --budget paper --ship` (trained at commit {', '.join(commits)}, "
            f"{'a dirty tree' if dirty else 'clean tree'}) pre-trains the low level (chapter 4's approach policy, "
            f"{low['total_steps']:,} atomic steps) once per training seed {', '.join(map(str, prov['seeds']))}, "
            f"{what}, then tests every (method, seed) on the same fixed tasks ({scale['tests']} per house in each "
            f"test cell). The {len(models)} models took {train_s:,.0f} s of training, two at a time on the 2-core "
            f"machine (each model's time is in its manifest)"
            + (f"; the command took {seconds / 60:.0f} minutes" if seconds else "")
            + f". The table was tested "
            f"{'from the shipped files' if prov.get('models') == 'shipped' else 'in the same run'}"
            f" in {prov['wall_time_s']:.0f} s. Means over the seeds with 95% bootstrap intervals "
            f"(`data/results/{table}.json`, notebook 04b):\n")


def fmt(values) -> str:
    return ", ".join(f"{v:.2f}" for v in values)


def claims_text(found: list[dict]) -> list[str]:
    return [f"- {c['claim']}: **{c['verdict']}**" for c in found]


out = []
w = out.append
path55 = repo / "data/results/table5.5.json"
if path55.exists():
    d = json.loads(path55.read_text())
    models = manifests("table5.5")
    sp, hg = config_of(models, "SCENE PRIORS")["train"], config_of(models, "HRL-GRG")["grg"]
    rooms = d["scale"]["train_rooms"]
    w(intro("table5.5", d, f"trains SCENE PRIORS ({sp['steps']:,} atomic steps) and HRL-GRG ({hg['episodes']:,} "
                            f"episodes) on the seen goals of {rooms} training rooms of each of the four kinds "
                            f"({d['scale']['test_rooms']} unseen rooms per kind for testing)"))
    w("Table 5.5, the improvement over Random (the same seed's Random on the same tasks):\n")
    w("| cell | Random SR | method | SR gain ours | SPL gain ours | SR / SPL gain dissertation |")
    w("|---|---|---|---|---|---|")
    rows = {(r["method"], r["scenario"], r["split"]): r for r in d["rows"]}
    theirs = {(r["method"], r["scenario"], r["split"]): r for r in d["dissertation"]}
    for scenario, split in G.SETTINGS["rooms"]["cells"]:
        rnd = rows[("Random", scenario, split)]
        for m in ("SCENE PRIORS", "HRL-GRG"):
            r, t = rows[(m, scenario, split)], theirs[(m, scenario, split)]
            w(f"| {scenario}, {split} | {interval_text(rnd['SR'], rnd['SR_ci'])} | {m} | "
              f"{interval_text(r['SR_gain'], r['SR_gain_ci'])} | {interval_text(r['SPL_gain'], r['SPL_gain_ci'])} | "
              f"{t['SR_gain']:.2f} / {t['SPL_gain']:.2f} |")
    w("\nJudged on the intervals of the per-seed differences (`experiments.grg_search.TABLE_5_5.claims`):\n")
    out += claims_text(G.TABLE_5_5.claims(d))
    rnd_sr = [r["SR"] for r in d["rows"] if r["method"] == "Random"]
    tail = {m: [G.final_training_success(m, "rooms", s) for s in d["provenance"]["seeds"]]
            for m in ("SCENE PRIORS", "low")}
    w(f"\nIn its last tenth of training SCENE PRIORS succeeded in {fmt(tail['SCENE PRIORS'])} of its episodes "
      f"(training seeds {', '.join(map(str, d['provenance']['seeds']))}), against Random's test SR of "
      f"{min(rnd_sr):.2f}-{max(rnd_sr):.2f} in the four cells; the low level HRL-GRG "
      f"stands on reached its visible object in {fmt(tail['low'])} of its last tenth of pre-training episodes.")

path56 = repo / "data/results/table5.6.json"
if path56.exists():
    d = json.loads(path56.read_text())
    models = manifests("table5.6")
    flat, hg = config_of(models, "DQN")["train"], config_of(models, "HRL-GRG")["grg"]
    w("")
    w(intro("table5.6", d, f"trains DQN and A2C ({flat['steps']:,} atomic steps), HRL and HRL-GRG "
                           f"({hg['episodes']:,} episodes) in one house (seen goals) and in "
                           f"{d['scale']['train_houses']} training houses"))
    w("| setting | goals / houses | method | SR ours | SPL ours | SR / SPL dissertation |")
    w("|---|---|---|---|---|---|")
    theirs = {(r["method"], r["scenario"], r["split"]): r for r in d["dissertation"]}
    for r in d["rows"]:
        t = theirs[(r["method"], r["scenario"], r["split"])]
        w(f"| {r['scenario']} | {r['split']} | {r['method']} | {interval_text(r['SR'], r['SR_ci'])} | "
          f"{interval_text(r['SPL'], r['SPL_ci'])} | {t['SR']:.2f} / {t['SPL']:.2f} |")
    w("")
    out += claims_text(G.TABLE_5_6.claims(d))
    w("\nRandom's SR is a property of the task: the chance that a 1000-step random walk passes a goal pose. "
      "`experiments.grg_search.random_walk_table` walks each fixed test task 20 times on its house's transition "
      "table, with the tables' goal region (the views with at least the 5th largest target area) and looser ones "
      "(goal_k, with the mean goal poses per target in brackets):\n")
    w(G.random_walk_table("paper", table=d))

path_fig = repo / "data/results/fig5.6.json"
if path_fig.exists():
    d = json.loads(path_fig.read_text())
    r = d["rows"][0]
    w(f"\nFigure 5.6 (`reproduce fig5.6`, from the HRL-GRG models of Table 5.6's training houses): "
      f"{interval_text(r['true_share'], r['true_share_ci'])} of the GRG's strong edges (w >= {G.STRONG}) are "
      f"relations the generator placed objects by, against {r['chance']:.3f} of all category pairs, and "
      f"{interval_text(r['room_share'], r['room_share_ci'])} join two categories that share a room type, against "
      f"{r['room_chance']:.3f}; strong edges per seed {r['strong_edges']}.\n")
    out += claims_text(G.FIG_5_6.claims(d))

print("\n".join(out))
