"""Print README's chapter 4 section from the results JSONs, the shipped manifests and (for the previous
run's verdicts and weights) the repository's history.

Its printer: python .ci/readme/chapter4.py . [CHAIN_LOG]  (a maintainer's tool: the README quotes no number by hand)
CHAIN_LOG lines: '=== NAME start HH:MM:SS EPOCH' / '=== NAME end HH:MM:SS EPOCH rc=0'.
Every sentence that states a result is printed from the JSONs' rows and claims (`TABLE.claims`, recomputed
from the rows); a reason nothing measured is printed as a hypothesis with the run that would test it.
"""
from __future__ import annotations

import glob
import json
from collections import Counter
from pathlib import Path

from .. import approach as A
from ..approach.tables import _cell, result_episodes
from ..base import find_claim
from ...utils import stats

HEADLINES = (
    ("table4.1/drops_less/d/b-gt/s1/5x",
     "the results indicate a clear generalization capability improvement of our method d) comparing with the "
     "method b) that both take ground truth attention mask [Fig. 4.6, Table 4.1; setting 1, new objects]"),
    ("table4.1/drops_less/e/b-pred/s1/5x",
     "[...] and our method e) with the method b) that both take predicted attention mask [setting 1, new objects]"),
    ("table4.1/drops_less/e/b-pred/s2/5x",
     "on new objects under Setting 1) and under Setting 2) where each model is trained with multiple different "
     "environments, method b) performs worse than our method [setting 2, new houses]"),
    ("table4.3/drops_more/b-pred-blocked/e/s1/5x",
     "The results indicate that the modified method b) [its target object input channel blocked] remains to have "
     "concerns on generalizing well [Table 4.3]"),
    ("fig4.8/grows_more/depth/pixel",
     "within a small range of physical distances (1 to 9 steps), the distance in the depth feature space increases "
     "notably [...] the distance in ResNet-50 feature space grows almost independently w.r.t. the growing of the "
     "physical distance [Fig. 4.8]"),
)
"""Chapter 4's headline claims, (claim id, the dissertation's words), for notebook 03's claims table
(`reports.claims_table`); every claim of the tables is behind `reports.all_claims`."""


def readme_section(data: Path | str, *args: str) -> str:
    """The README's generated block of `.ci/readme/chapter4.py`, printed from the committed JSONs under `data`
    (a data folder: the repository's data/, `vgpl_edu.paths.DATA_DIR`; args: what the block's command passes
    after the repository)."""
    data = Path(data)
    argv = ["", str(data.parent), *args]  # the printer's command line

    R = data / "results"
    M = data / "models" / "approach" / "paper"
    LEARNED = ("b-gt", "c", "d", "b-pred", "e")
    METHODS = ("a", *LEARNED)
    DISSERTATION_MIOU = 0.436  # the dissertation's held-out mean IoU (its chapter 4 text; no Table object holds it)
    WHAT = {"s1": "objects", "s2": "houses"}


    def load(t):
        return json.loads((R / f"{t}.json").read_text())


    def cell(row, f, theirs=None):
        s = _cell(row, f)  # in %, with its interval (fewer than 3 seeds: their range)
        return s if theirs is None else f"{s} ({100 * theirs:.1f})"


    def steps_cell(row, f, theirs=None):
        s = _cell(row, f, pct=False)
        return s if theirs is None else f"{s} ({theirs:.2f})"


    def diss(result, method, setting, field):
        for d in result["dissertation"]:
            if d["method"] == method and d["setting"] == setting and field in d:
                return d[field]
        return None


    def effect(c, scale=100.0, unit=" points", fmt="{:+.1f}"):
        """' (effect +1.2 [+0.3, +2.1] points)' where the claim has an effect."""
        if c.get("effect") is None:
            return ""
        ci = c.get("effect_ci")
        span = f" [{fmt.format(scale * ci[0])}, {fmt.format(scale * ci[1])}]" if ci else ""
        return f" (effect {fmt.format(scale * c['effect'])}{span}{unit})"


    def bullet(c, scale=100.0, unit=" points"):
        return f"- {c['claim']}: **{c['verdict']}**{effect(c, scale, unit)}"


    def counts(found):
        n = Counter(c["verdict"] for c in found)
        return "; ".join(f"**{v}** in {n[v]}" for v in stats.VERDICTS if n[v])


    def family(found, text):
        """A summary bullet (counts per verdict), then the claims whose verdict is not the family's most common."""
        n = Counter(c["verdict"] for c in found)
        if len(n) == 1:
            return [f"- {text} ({len(found)} claims): **{next(iter(n))}** in every one"]
        common = max(stats.VERDICTS, key=lambda v: n[v])
        lines = [f"- {text} ({len(found)} claims): {counts(found)}; the exceptions to **{common}**:"]
        return lines + ["  " + bullet(c) for c in found if c["verdict"] != common]


    def names(methods):
        return ", ".join(A.METHOD_NAMES[m] for m in methods)


    def verb(methods, one, many):
        return one if len(methods) == 1 else many


    t41, t42, t43, t44, f46, f48 = (load(t) for t in ("table4.1", "table4.2", "table4.3", "table4.4", "fig4.6", "fig4.8"))
    results = {"table4.1": t41, "table4.2": t42, "table4.3": t43, "table4.4": t44, "fig4.6": f46, "fig4.8": f48}
    seg = json.loads((M / "segdepth.json").read_text())
    pol = [json.loads(Path(p).read_text()) for p in sorted(glob.glob(str(M / "s*-seed*.json")))]
    pol_s = sum(m["train_seconds"] for m in pol)
    trained = sorted({m.get("trained_commit", m["commit"])[:7] for m in pol})
    dirty = any(m["dirty"] for m in pol)
    seed_list = t41["provenance"]["seeds"]
    seeds = ", ".join(str(s) for s in seed_list)
    n_seeds = len(seed_list)
    held = t41["segdepth"]["held_out"]
    blocked = [m for m in pol if "blocked" in m["name"]]
    episodes = result_episodes(t41)

    out = []
    w = out.append
    w(f"`python -m vgpl_edu reproduce table4.1 --budget paper --ship` (policies trained at commit {', '.join(trained)}, "
      f"{'a dirty tree' if dirty else 'clean tree'}) trains the segmentation + depth network on "
      f"{t41['segdepth']['train_views']:,} views of {t41['scale']['seg_train_houses']} generated houses "
      f"({seg['train_seconds']:.0f} s), then methods b) to e) once per training seed {seeds} "
      f"in both settings, and tests all of them on the same fixed starts ({t41['scale']['tests']} per (house, target), "
      f"{t41['scale']['test_cap']}-step cap); `reproduce table4.3 --budget paper --ship` adds the {len(blocked)} "
      f"policies of b) with its target channel blocked. The {len(pol)} policies shipped took {pol_s:,.0f} s of training "
      f"in all, two at a time. On the {len(held['houses'])} held-out houses the network reaches mean IoU "
      f"{held['mIoU']:.3f} (dissertation {DISSERTATION_MIOU}) and depth RMSE {held['rmse_m']:.2f} m "
      f"({held['rmse_normalised']:.4f} of the 10 m range; `table4.1.json`, `segdepth.held_out`).\n")
    w("Where the models of each JSON came from (its `provenance.models`: `shipped`, the committed files only; `auto`, "
      "the shipped files where they match the code, else the local cache) and the commit it was tested at: "
      + "; ".join(f"`{t}` {d['provenance'].get('models', 'not recorded')} at {d['provenance']['commit'][:7]}"
                  for t, d in results.items()) + ".\n")
    w(f"Every table has {n_seeds} training seeds ({seeds}): means over them with 95% t intervals over the seeds "
      f"(`utils.stats.interval`; with {n_seeds} seeds an interval is wide and two methods separate only where they "
      "differ by several trainings' spread). Effects are differences of means in percentage points, with their 95% "
      "interval (`utils.stats.compare`).\n")
    w(f"Table 4.1, the drop in success from trained to new objects (s1) and houses (s2), in %, means over the "
      f"{n_seeds} seeds with 95% t intervals over the seeds (dissertation in brackets):\n")
    w("| method | 1x s1 | 1x s2 | 3x s1 | 3x s2 | 5x s1 | 5x s2 |")
    w("|---|---|---|---|---|---|---|")
    rows = {(r["method"], r["setting"]): r for r in t41["rows"]}
    for m in METHODS:
        cells = [cell(rows[m, s], f"drop_{k}x", diss(t41, m, s, f"drop_{k}x")) for k in (1, 3, 5) for s in ("s1", "s2")]
        w(f"| {rows[m, 's1']['name']} | " + " | ".join(cells) + " |")
    f46_rows = {(r["method"], r["setting"]): r for r in f46["rows"]}
    w(f"\nSuccess within 5x the minimal steps, trained / new (Figure 4.6's right-most bars, `fig4.6.json`), in %, "
      f"{n_seeds} seeds:\n")
    w("| method | s1 trained | s1 new | s2 trained | s2 new |")
    w("|---|---|---|---|---|")
    for m in METHODS:
        cells = [cell(f46_rows[m, s], f"{c}_5x") for s in ("s1", "s2") for c in ("trained", "new")]
        w(f"| {f46_rows[m, 's1']['name']} | " + " | ".join(cells) + " |")

    found41 = A.TABLE_4_1.claims(t41)
    w("\nJudged on the per-seed values (`experiments.approach.TABLE_4_1.claims`: Welch's t of the difference of means; "
      "a claim against a learned method says \"baseline did not learn\" where that method's success on its trained "
      "objects / houses is not above a) random's):\n")
    for st in ("s1", "s2"):
        drops = [c for c in found41 if c["id"].startswith("table4.1/drops_less/") and c["id"].split("/")[4] == st]
        w("\n".join(family(drops, f"{st}: d) drops less than b-gt and e) less than b-pred from trained to new {WHAT[st]}, "
                                  "within 1x, 3x and 5x")))
    for st in ("s1", "s2"):
        above = [c for c in found41 if c["id"].startswith("table4.1/trained_above/") and c["id"].split("/")[4] == st]
        w("\n".join(family(above, f"{st}: on trained {WHAT[st]}, b-gt above d, b-pred above e, c) above d) and d) above "
                                  "e), within 1x, 3x and 5x")))

    t42_rows = {(r["method"], r["setting"]): r for r in t42["rows"]}
    w(f"\nTable 4.2, the average steps of the successful approaches, {n_seeds} seeds (dissertation in brackets; the last "
      "row: the mean minimal steps of e)'s successful episodes, `minimal_*`, against the dissertation's minimal steps):\n")
    w("| method | s1 trained | s1 new | s2 trained | s2 new |")
    w("|---|---|---|---|---|")
    for m in METHODS:
        cells = [steps_cell(t42_rows[m, s], f"steps_{c}", diss(t42, m, s, f"steps_{c}")) for s in ("s1", "s2")
                 for c in ("trained", "new")]
        w(f"| {t42_rows[m, 's1']['name']} | " + " | ".join(cells) + " |")
    w("| minimal steps of e)'s successes | " + " | ".join(
        f"{t42_rows['e', s][f'minimal_{c}']:.2f} ({diss(t42, 'minimal', s, f'steps_{c}'):.2f})"
        for s in ("s1", "s2") for c in ("trained", "new")) + " |")

    w(f"\nTable 4.3, method b) on predicted inputs with its target channel blocked, within 5x, in % ({n_seeds} training "
      f"seeds {seeds}; dissertation in brackets):\n")
    w("| setting | trained | new | drop |")
    w("|---|---|---|---|")
    for r in t43["rows"]:
        if r["method"] != "b-pred-blocked":
            continue
        cells = [cell(r, f"{c}_5x", diss(t43, r["method"], r["setting"], f"{c}_5x")) for c in ("trained", "new", "drop")]
        w(f"| {r['setting']} | " + " | ".join(cells) + " |")
    w("")
    e_rows = t43.get("e_rows") or [r for r in t41["rows"] if r["method"] == "e"]
    for c in A.TABLE_4_3.claims(t43, e_rows=e_rows):
        w(bullet(c))
    w(f"\nTable 4.4's stand-in, method e)'s policies tested without retraining through another camera (palette, "
      f"stripe texture, sensor noise) and with 0.3 m moves: success within the {t44['scale']['test_cap']}-step cap and "
      f"within 5x the minimal steps, in %, {n_seeds} seeds (the dissertation's AVD SR in brackets):\n")
    w("| setting | camera | SR trained | SR new | 5x trained | 5x new |")
    w("|---|---|---|---|---|---|")
    for r in t44["rows"]:
        cells = [cell(r, "SR_trained", diss(t44, "e", r["setting"], "SR_trained")),
                 cell(r, "SR_new", diss(t44, "e", r["setting"], "SR_new")),
                 cell(r, "within_5x_trained"), cell(r, "within_5x_new")]
        w(f"| {r['setting']} | {r['domain']} | " + " | ".join(cells) + " |")
    w("\nJudged paired by seed (the same models tested in each camera; `TABLE_4_4.claims`):\n")
    for c in A.TABLE_4_4.claims(t44):
        w(bullet(c))
    c = find_claim(A.FIG_4_8.claims(f48), "fig4.8/grows_more/depth/pixel")
    w(f"\nFigure 4.8 (no policy, no seeds: paired by house over {len(f48['houses'])} houses): {c['claim']}: "
      f"**{c['verdict']}**{effect(c, 1.0, ' in relative growth', '{:+.2f}')} (relative growth 1 -> 9 steps: depth "
      f"{c['depth_growth']:+.2f}, pixel {c['pixel_growth']:+.2f}, means over the houses).\n")

    # ---------------------------------------------------------------- why ours differs, from the rows
    e42 = {s: t42_rows["e", s] for s in ("s1", "s2")}
    srs = [e42[s][f"SR_{c}"] for s in ("s1", "s2") for c in ("trained", "new")]
    theirs_min = [d[f"steps_{c}"] for d in t42["dissertation"] if d["method"] == "minimal" for c in ("trained", "new")]
    w(f"How ours differs from the dissertation's. Measured: the test episodes that e) solves (it solves "
      f"{100 * min(srs):.0f}-{100 * max(srs):.0f}% of them, `table4.2.json`, `SR_trained` / `SR_new`) start "
      f"{e42['s1']['minimal_trained']:.2f} (trained) and {e42['s1']['minimal_new']:.2f} (new) minimal steps from the "
      f"target in s1 and {e42['s2']['minimal_trained']:.2f} / {e42['s2']['minimal_new']:.2f} in s2 (`minimal_trained` / "
      f"`minimal_new`), the dissertation's {min(theirs_min):.2f}-{max(theirs_min):.2f}.")
    vs_theirs = []
    for m in LEARNED:
        for st in ("s1", "s2"):
            ref = diss(t41, m, st, "drop_5x")
            vs_theirs.append((m, st, stats.against_reference(rows[m, st]["drop_5x_seeds"], ref).verdict))
    n = Counter(v for _, _, v in vs_theirs)
    word = {stats.HOLDS: "above", stats.DOES_NOT_HOLD: "below", stats.NOT_SEPARATED: "not separated from"}
    w(f"Of the {len(vs_theirs)} learned (method, setting) drops within 5x, ours is "
      + ", ".join(f"{word[v]} the dissertation's in {n[v]}" for v in (stats.HOLDS, stats.DOES_NOT_HOLD, stats.NOT_SEPARATED)
                  if n[v])
      + " (our seeds' t interval against its number, `utils.stats.against_reference`)"
      + (": " + "; ".join(f"{word[v]}: " + ", ".join(f"{A.METHOD_NAMES[m]} {st}" for m, st, vv in vs_theirs if vv == v)
                          for v in (stats.HOLDS, stats.DOES_NOT_HOLD, stats.NOT_SEPARATED) if 0 < n[v] < len(vs_theirs))
         if len(n) > 1 else "") + ".")
    w(f"Hypothesis (not measured; the run that would test it: Table 4.1 on starts drawn at the dissertation's "
      f"{min(theirs_min):.0f}-{max(theirs_min):.0f} minimal steps, for which `reproduce table4.1` has no option yet): our "
      "farther starts are why our drops differ from the dissertation's.")
    for st in ("s1", "s2"):
        by = {}
        for m in LEARNED:
            r = rows[m, st]
            v = stats.compare(stats.defined(r["trained_5x_seeds"]), stats.defined(r["new_5x_seeds"]), paired=True,
                              trials=min(episodes[(st, "trained")], episodes[(st, "new")])).verdict
            by.setdefault(v, []).append(m)
        parts = []
        for v, text in ((stats.DOES_NOT_HOLD, f"more often on the new {WHAT[st]} than on the trained ones"),
                        (stats.HOLDS, f"less often on the new {WHAT[st]} than on the trained ones")):
            if by.get(v):
                parts.append(f"{names(by[v])} {verb(by[v], 'succeeds', 'succeed')} {text}")
        if by.get(stats.NOT_SEPARATED):
            parts.append(f"{names(by[stats.NOT_SEPARATED])} {verb(by[stats.NOT_SEPARATED], 'is', 'are')} not separated "
                         "between the two")
        most = max(LEARNED, key=lambda m: rows[m, st]["drop_5x"])
        w(f"In {st}, within 5x (each method's trained against its new success, paired by seed, `table4.1.json`): "
          + "; ".join(parts) + f". The largest mean drop is {A.METHOD_NAMES[most]}'s ({100 * rows[most, st]['drop_5x']:.1f} "
          f"points); e)'s solved starts are {e42[st]['minimal_new'] - e42[st]['minimal_trained']:+.2f} minimal steps "
          f"longer on new than on trained {WHAT[st]}.")
    similar = [c for c in found41 if c["id"].split("/")[1] == "trained_above" and c["id"].split("/")[2] in ("c", "d")]
    w(f"c), d) and e) differ only in whether segmentation and depth come from the camera or from the network, whose "
      f"held-out mean IoU is {held['mIoU']:.3f} (the dissertation's {DISSERTATION_MIOU}) and depth RMSE "
      f"{held['rmse_m']:.2f} m; on trained objects / houses \"c) above d)\" and \"d) above e)\" give {counts(similar)} of "
      f"their {len(similar)} claims. Table 4.4's shift is a simulated camera, not real images, and 30 degree turns are "
      f"not possible on the 0.2 m lattice.\n")

    if len(argv) > 2:
        walls, start = {}, {}
        repo = data.parent
        log = Path(argv[2]) if Path(argv[2]).is_absolute() else repo / argv[2]
        shown = log.resolve().relative_to(repo.resolve()) if log.resolve().is_relative_to(repo.resolve()) else log.name
        for line in log.read_text().splitlines():
            p = line.split()
            if p and p[0] == "===" and p[2] == "start":
                start[p[1]] = int(p[4])
            elif p and p[0] == "===" and p[2] == "end":
                walls[p[1]] = int(p[4]) - start[p[1]]
        total = seg["train_seconds"] + sum(walls.values())
        target = 90
        w(f"Time on the 2-core machine, the chain run alone in a clean clone (`reproduce <name> --budget paper`, two "
          f"workers; each command's start and end in `{shown}`, "
          f"the section printed by `.ci/readme/chapter4.py`): the network's training {seg['train_seconds']:.0f} s; "
          + ", ".join(f"`{k}` {v:,} s" for k, v in walls.items())
          + f". That is {total:,.0f} s, {total / 60:.0f} minutes for the chapter, "
          f"{'within' if total / 60 <= target else 'over'} the {target}-minute target of the `paper` budget.\n")
    w("`table4.3` re-uses e)'s test run for its claim and `table4.4` tests e) anew in each camera (their metrics are "
      "cached beside the models); `table4.2` and `fig4.6` re-use `table4.1`'s test run.")
    return "\n".join(out)
