"""Print README's chapter 3 results (Tables 3.1 and 3.2, the `-predicted` rows and what the verdicts say) from
data/results/table3.1.json and table3.2.json and the shipped `paper` manifests (a maintainer's tool: the README
quotes no number, verdict or comparison by hand).

Its printer: python .ci/readme/chapter3.py . [COMMAND_SECONDS [COMMAND_SECONDS_3_2]]
COMMAND_SECONDS: the wall time of the training `reproduce table3.1 --budget paper --ship`, if it was measured;
COMMAND_SECONDS_3_2: that of `reproduce table3.2 --budget paper --ship`.
Every sentence that states a result is printed from the claims (`TABLE_3_1.claims`, `TABLE_3_2.claims`, recomputed
from the rows) or from a named field of a JSON; a reason nothing measured is printed as a hypothesis.
"""
from __future__ import annotations

import glob
import inspect
import json
from pathlib import Path

from ..hiem import (INTRINSIC, METHODS_PREDICTED, NO_INTRINSIC, TABLE_3_1, TABLE_3_2,
                    VARIANT_OF, SearchScale, above, is_learned, split)
from ...envs.object_search import ObjectSearchEnv
from ...utils.stats import (BASELINE_DID_NOT_LEARN, DOES_NOT_HOLD, HOLDS, NOT_SEPARATED,
                            VERDICTS, against_reference, interval_text)

HEADLINES = (
    ("table3.1/spl_above/HIEM/DQN",
     "Table 3.1 shows comparisons of all the methods in performing the object search task. It demonstrates the "
     "superiority of our method over all metrics"),
    ("table3.1/intrinsic_helps/HIEM/DQN",
     "The intrinsic rewards help to explore. [...] all the other methods where no intrinsic rewards is involved "
     "achieve unsatisfactory success rate."),
    ("table3.1/spl_above/HIEM/HIEM-low",
     "Our intrinsic-extrinsic modeling contributes to a more optimal policy. [...] our HIEM adopts the novel "
     "intrinsic-extrinsic modeling and yields a more optimal policy"),
    ("table3.1/termination_helps/HIEM/HIEM-term",
     "Early termination to the non-optimal low-level policy is necessary. [...] mitigated by terminating the "
     "low-level policy at a valuable state in HIEM-low and HIEM when comparing them with H-DQN and HIEM-term"),
    ("table3.2/spl_above/HIEM/DQN",
     "We also report in Table 3.2 the average SPL achieved by all methods on 4 random environments. It further "
     "validates the superiority of our HIEM on other environments as well."),
)
"""Chapter 3's headline claims (section 3.4.3's observations, quoted) for a notebook's claims table
(`reports.claims_table`): the claim id and the dissertation's words; the claims of Tables 3.1 and 3.2."""


def readme_section(data: Path | str, *args: str) -> str:
    """The README's generated block of `.ci/readme/chapter3.py`, printed from the committed JSONs under `data`
    (a data folder: the repository's data/, `vgpl_edu.paths.DATA_DIR`; args: what the block's command passes
    after the repository)."""
    data = Path(data)
    argv = ["", str(data.parent), *args]  # the printer's command line
    command_s = float(argv[2]) if len(argv) > 2 else None
    command_32_s = float(argv[3]) if len(argv) > 3 else None

    CAP = inspect.signature(ObjectSearchEnv).parameters["max_steps"].default  # chapter 3's episode cap
    PAPER, FULL = SearchScale.at("paper"), SearchScale.at("full")

    d = json.loads((data / "results/table3.1.json").read_text())
    d2 = json.loads((data / "results/table3.2.json").read_text())
    t41 = json.loads((data / "results/table4.1.json").read_text())
    rows = {r["method"]: r for r in d["rows"]}
    theirs = {r["method"]: r for r in d["dissertation"]}
    prov = d["provenance"]
    seeds = ", ".join(str(s) for s in prov["seeds"])
    n = len(prov["seeds"])
    models = [json.loads(Path(p).read_text())
              for p in sorted(glob.glob(str(data / "models/hiem/paper/house2-*.json")))]
    proxies = [m for m in models if "-proxy-" in m["name"] and "HIEM-proxy" not in m["name"]]
    commits = sorted({m["commit"][:7] for m in models})
    dirty = any(m["dirty"] for m in models)
    train_s = sum(m["train_seconds"] for m in models)
    cfg = json.loads((data / "models/hiem/paper/house2-HIEM-seed1.json").read_text())["config"]
    predicted = [m for m in METHODS_PREDICTED if m in rows]
    found = TABLE_3_1.claims(d)
    by_id = {c["id"]: c for c in found}
    trials = d["tests_per_house"]


    def effect_text(c):
        """A claim's effect with its 95% interval ("" where undefined)."""
        return "" if c.get("effect") is None else interval_text(c["effect"], c.get("effect_ci"), "{:+.3f}")


    def gate_text(c):
        """Where the claim is gated and its baseline did not learn: the gate's own verdict."""
        if c["verdict"] != BASELINE_DID_NOT_LEARN:
            return ""
        b = c["id"].split("/")[-1]
        metric = "SR" if "/intrinsic_helps/" in c["id"] else "SPL"
        return f"; {b}'s {metric} above Random's: {c['baseline_vs_random']}"


    def bullet(c, text=None):
        e = effect_text(c)
        return f"- {text or c['claim']}: **{c['verdict']}**" + (f" (effect {e}{gate_text(c)})" if e else "")


    def joined(items):
        items = list(items)
        return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


    def cell(r, k):
        return interval_text(r.get(k), r.get(f"{k}_ci"), seeds=r.get(f"{k}_seeds"))


    def models_how(p):
        if p.get("models") == "shipped":
            return "from the shipped files"
        return f"in the same run (`--models {p.get('models')}`)"


    out = []
    w = out.append
    # ---------------------------------------------------------------- Table 3.1
    w(f"`python -m vgpl_edu reproduce table3.1 --budget paper --ship` (trained at commit {', '.join(commits)}, "
      f"{'a dirty tree' if dirty else 'clean tree'}) pre-trains a proxy per training seed "
      f"({cfg['proxy']['train']['steps']:,} atomic steps on the approach sub-task), trains A2C, DQN, Option-Critic, "
      f"H-DQN and HIEM with its three ablations ({cfg['train']['steps']:,} steps each) once per training seed {seeds} "
      f"in one generated living room with 6 targets, "
      + ("and the same for DQN, H-DQN and HIEM on chapter 4's network's images (each with its own proxy pre-trained "
         "on them), " if predicted else "")
      + f"then tests every (method, seed) on the same "
      f"{d['tests_per_house']} (target, start) pairs with a {CAP}-step cap. The {len(models)} models "
      f"({len(proxies)} of them proxies) took {train_s:,.0f} s of training, two at a time on the 2-core machine (each "
      f"model's time is in its manifest)"
      + (f"; the command took {command_s / 60:.0f} minutes" if command_s else "")
      + f". The table below was tested {models_how(prov)} in {prov['wall_time_s']:.0f} s (commit "
      f"{prov['commit'][:7]}). Means over the {n} training seeds with 95% t intervals over the seeds (full rows, AS and "
      "MS included, in `data/results/table3.1.json` and notebook 02):\n")
    w("| method | SR ours | SPL ours | AR ours | SR / SPL / AR dissertation |")
    w("|---|---|---|---|---|")
    for m, r in rows.items():
        if m in METHODS_PREDICTED:
            continue
        t = theirs[m]
        w(f"| {m} | " + " | ".join(cell(r, k) for k in ("SR", "SPL", "AR"))
          + f" | {t['SR']:.2f} / {t['SPL']:.2f} / {t['AR']:.2f} |")
    w(f"\nJudged on the per-seed values (`experiments.hiem.TABLE_3_1.claims`: Welch's t over the {n} seeds, an SR's "
      "spread floored at one seed's binomial spread over its test pairs; the effect is the first method's mean minus "
      "the second's with its 95% interval; a claim against a learned method whose score is not above Random's gets "
      "the gate's verdict, and the gate's own verdict is printed beside it):\n")
    intrinsic = [c for c in found if c["id"].startswith("table3.1/intrinsic_helps/")]
    for c in found:
        if c in intrinsic or c["id"].split("/")[1] in ("predicted_costs", "predicted_spl_above"):
            continue
        w(bullet(c))
    counts = {v: sum(c["verdict"] == v for c in intrinsic) for v in VERDICTS}
    major = max(counts, key=counts.get)
    pairs = f"SR of each of {joined(INTRINSIC)} above each of {joined(NO_INTRINSIC)} ({len(intrinsic)} pairs)"
    effects = [c["effect"] for c in intrinsic if c["verdict"] == major and c.get("effect") is not None]
    w(f"- intrinsic rewards help, {pairs}: " + ", ".join(f"**{v}** in {k}" for v, k in counts.items() if k)
      + (f" (effects{'' if counts[major] == len(intrinsic) else f' of the {counts[major]} **{major}**'}: "
         f"{min(effects):+.3f} to {max(effects):+.3f})" if effects else ""))
    for c in intrinsic:
        if c["verdict"] != major:
            w("  " + bullet(c, c["claim"].split(": ", 1)[1]))

    # what the verdicts say, Table 3.1
    no_learn = sorted({c["id"].split("/")[-1] for c in intrinsic if c["verdict"] == BASELINE_DID_NOT_LEARN},
                      key=NO_INTRINSIC.index)
    text = (f"The chapter's first observation, that the intrinsic rewards make exploration work: its {len(intrinsic)} "
            "pairs give " + ", ".join(f"**{v}** in {k}" for v, k in counts.items() if k) + ".")
    if no_learn:
        text += (f" {joined(no_learn)}, the methods without intrinsic rewards, {'is' if len(no_learn) == 1 else 'are'} "
                 "not above Random's SR (" + "; ".join(
                     f"{b}: {next(c['baseline_vs_random'] for c in intrinsic if c['id'].endswith('/' + b))}"
                     for b in no_learn) + "), so the pairs against them show nothing. Against Random itself (not one of "
                 "the table's claims; `hiem.tables.above`, as the claims compare): " + "; ".join(
                     f"{a}'s SR above Random's **{x.verdict}** ({interval_text(x.effect, x.effect_ci, '{:+.3f}')})"
                     for a in INTRINSIC for x in [above(d["rows"], a, "Random", "SR", trials)]) + ".")
    term = [c for c in found if c["id"].startswith("table3.1/termination_helps/")]
    text += " Termination's help: " + "; ".join(f"{c['claim'].split(': ', 1)[1]} **{c['verdict']}**" for c in term) + "."
    hl = by_id["table3.1/spl_above/HIEM/HIEM-low"]
    text += f" HIEM's SPL above HIEM-low's: **{hl['verdict']}** (effect {effect_text(hl)})"
    if hl["verdict"] != HOLDS:
        text += (". Hypothesis (not measured; the run that would test it: the approach success of HIEM's extrinsic low "
                 "level at alpha = 0 against that of the frozen proxy on the proxy's sub-task, which no command here runs, "
                 f"or `python -m vgpl_edu reproduce table3.1 --budget full`, {FULL.steps:,} steps per learner): HIEM's "
                 f"low level, trained for {PAPER.steps:,} steps instead of the dissertation's two days, approaches its "
                 "sub-goal worse than the proxy it replaces once alpha reaches 0")
    w("\n" + text + ".")

    # ours against the dissertation's numbers, Table 3.1
    DIRECTION = {HOLDS: "above", DOES_NOT_HOLD: "below", NOT_SEPARATED: "not separated from"}
    where = {}
    for m, r in rows.items():
        if m in METHODS_PREDICTED or not r.get("n_seeds", 0) > 1:
            continue
        for k in ("SR", "SPL", "AR"):
            x = against_reference(r[f"{k}_seeds"], theirs[m][k], trials=trials if k == "SR" else None)
            where.setdefault(DIRECTION[x.verdict], []).append(f"{m} {k}")
    below = sorted({x.split()[0] for x in where.get("below", []) if is_learned(x.split()[0])},
                   key=list(rows).index)  # the learned methods with a metric below the dissertation's
    driven = [m for m in below if m in VARIANT_OF]  # those that act with the proxy low level
    w(f"\nAgainst the dissertation's numbers (each of our rows' 95% t interval against its one number, "
      f"`stats.against_reference`; {sum(map(len, where.values()))} (method, metric) pairs): " + "; ".join(
          f"{word} it in {len(v)} ({', '.join(v)})" for word, v in where.items())
      + "." + (f" Hypothesis (not measured; the run that would test it: `python -m vgpl_edu reproduce table3.1 --budget "
               f"full`, {FULL.steps:,} steps per learner and a {FULL.proxy_steps:,}-step proxy): {joined(below)} "
               f"{'lies' if len(below) == 1 else 'lie'} below it because of the shorter training ({PAPER.steps:,} steps "
               "per learner)" + (f", and {joined(driven)} also because of the proxy low level "
                                 f"{'it acts' if len(driven) == 1 else 'they act'} with, "
               f"pre-trained for {PAPER.proxy_steps:,} steps, which reaches its sub-goal less often than the "
               "dissertation's two-day one" if driven else "") + "." if below else "")
      + f" `reproduce table3.1 --budget full --estimate` gives the dissertation-sized run ({FULL.steps:,} steps per "
      "learner): see Budgets.")

    # ---------------------------------------------------------------- Table 3.2
    p2 = d2["provenance"]
    houses = d2["houses"]
    m2 = [json.loads(Path(p).read_text()) for h in houses
          for p in sorted(glob.glob(str(data / f"models/hiem/paper/house{h}-*.json")))]
    rows2 = {r["method"]: r for r in d2["rows"]}
    theirs2 = {r["method"]: r for r in d2["dissertation"]}
    learned2 = [m for m in rows2 if m != "Random"]
    w(f"\n`python -m vgpl_edu reproduce table3.2 --budget paper --ship` (trained at commit "
      f"{', '.join(sorted({m['commit'][:7] for m in m2}))}, {'a dirty' if any(m['dirty'] for m in m2) else 'clean'} "
      f"tree, from a clean clone, with the same weights, byte for byte, as first trained at commit 26798a1) trains "
      f"{joined(learned2)} (with its proxy) anew in each of {len(houses)} other generated living rooms (houses "
      f"{', '.join(map(str, houses))}), {PAPER.other_house_steps:,} steps per learner and "
      f"{PAPER.other_house_proxy_steps:,} "
      f"per proxy, with training seeds {', '.join(map(str, p2['seeds']))}; {len(m2)} models, "
      f"{sum(m['train_seconds'] for m in m2):,.0f} s of training, two at a time"
      + (f" ({command_32_s / 60:.0f} minutes for the command, alone on the 2-core machine)" if command_32_s else "")
      + f"; re-tested {models_how(p2)} in {p2['wall_time_s']:.0f} s (commit {p2['commit'][:7]}). Average SPL over the "
      f"houses (per seed the mean over the {len(houses)} houses), the mean over the {len(p2['seeds'])} training seeds "
      "with its 95% t interval over the seeds:\n")
    w("| method | SPL ours | per house | SPL dissertation |")
    w("|---|---|---|---|")
    for m, r in rows2.items():
        w(f"| {m} | {cell(r, 'SPL')} | " + ", ".join(f"{r['SPL_houses'][str(h)]:.2f}" for h in houses)
          + f" | {theirs2[m]['SPL']:.2f} |")
    w("")
    found2 = TABLE_3_2.claims(d2)
    for c in found2:
        w(bullet(c))
    where2 = {}
    for m, r in rows2.items():
        x = against_reference(r["SPL_seeds"], theirs2[m]["SPL"])
        where2.setdefault(DIRECTION[x.verdict], []).append(f"{m} ({r['SPL']:.2f} against {theirs2[m]['SPL']:.2f})")
    w("\nAgainst the dissertation's average SPL (`stats.against_reference`): " + "; ".join(
        f"{word} it: {', '.join(v)}" for word, v in where2.items()) + ".")

    # ---------------------------------------------------------------- the -predicted rows
    if predicted:
        w(f"\nThe `-predicted` rows: the same agents on chapter 4's shipped `paper` network's segmentation and depth "
          f"instead of the camera's ground truth, the same seeds and test pairs. SR, SPL and AR, camera against network "
          f"(the dissertation's agents always saw its network's predictions, so its one row stands for both):\n")
        w("| agent | SR camera | SR network | SPL camera | SPL network | AR camera | AR network |")
        w("|---|---|---|---|---|---|---|")
        for m in predicted:
            gt, pr = rows[split(m)[0]], rows[m]
            w(f"| {split(m)[0]} | " + " | ".join(cell(r, k) for k in ("SR", "SPL", "AR") for r in (gt, pr)) + " |")
        w("")
        costs = [c for c in found if c["id"].split("/")[1] == "predicted_costs"]
        among = [c for c in found if c["id"].split("/")[1] == "predicted_spl_above"]
        for c in costs + among:
            w(bullet(c))
        gaps = [(split(m)[0], rows[split(m)[0]]["SPL"] - rows[m]["SPL"]) for m in predicted]
        text = ("\nOn the network's images each agent's mean SPL is " + ", ".join(
            f"{abs(g):.3f} {'lower' if g > 0 else 'higher'} ({a})" for a, g in gaps) + " than on the camera's. "
            "The cost claims compare the camera's and the network's agents, trained apart, unpaired: "
            + "; ".join(f"{split(c['id'].split('/')[2])[0]} **{c['verdict']}**" for c in costs) + ". Among the agents, "
            "HIEM against " + "; ".join(
                f"{b}: on the camera's images **{by_id[f'table3.1/spl_above/HIEM/{b}']['verdict']}**, on the network's "
                f"**{by_id[f'table3.1/predicted_spl_above/HIEM-predicted/{b}-predicted']['verdict']}**"
                for b in ("DQN", "H-DQN")
                if f"table3.1/predicted_spl_above/HIEM-predicted/{b}-predicted" in by_id) + ".")
        held = t41["segdepth"]["held_out"]
        text += (f" Our network's mean IoU on held-out houses is {held['mIoU']:.3f} (`table4.1.json`, "
                 "`segdepth.held_out.mIoU`; chapter 4 below), the dissertation's on House3D renders 0.436.")
        if any(c["verdict"] == HOLDS for c in costs):
            text += (" Hypothesis (not measured; the run that would test it: count, in each test episode of "
                     f"{joined([split(c['id'].split('/')[2])[0] for c in costs if c['verdict'] == HOLDS])} on the "
                     "network's images, the sub-goals chosen that the camera does not see and the targets the camera sees "
                     "that the network misses, which no command here records): the cost comes from the network's misses "
                     "(a target it does not see cannot be chosen as a sub-goal) and phantoms (the agent walks to a "
                     "sub-goal and finds nothing there).")
        text += (" Notebook 02 shows both images side by side and how often the network sees each target where the "
                 "camera does.")
        w(text)
    return "\n".join(out)
