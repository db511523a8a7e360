"""Table 2.1 and its Table 2.2 stand-in (`SearchRewardTable` on the experiment base): one test job
per row (a method in a scenario, every training seed's policy on the fixed test list), the rows
(means over the training seeds with 95% intervals, the training curves), the ablation, the
detector's goal states and held-out scores, the printed report and the claims of Sec. 2.4.2."""
from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ...evaluation import SummaryTable
from ...utils.stats import (DOES_NOT_HOLD, HOLDS, NOT_SEPARATED, Comparison, against_learned, compare, defined,
                             interval_text, seed_fields)
from ...utils.training import training_fields
from ...vision.detector import roc_auc
from ...vision.search_scene import SearchScene
from ...world.catalog import label_of
from ..base import Table, claim
from .models import CHAPTER, a2c_config, detector, detector_configs, policy, train_missing
from .tasks import (ABLATION, METHODS, SCENARIOS, SHIFTED, SHIFTED_METHODS, TRAINED, Table21Scale, evaluate_method,
                    scene_context, scene_tables, summarize, test_tasks)


# ---------------------------------------------------------------- a row's numbers
@dataclass(frozen=True, eq=False)
class RowInputs:
    """What a row's test runs on: the scenario's scenes and, for a trained method, each training
    seed's network and training record. Hashed by identity: its test job is a key of the results
    (`Table.run`), and it carries the tables to the worker processes."""

    scenes: tuple[SearchScene, ...]
    nets: tuple | None = None
    records: tuple[dict, ...] = ()


def test_row(method: str, scenario: str, budget: str, seeds: tuple[int, ...], inputs: RowInputs) -> list[dict]:
    """One row's test, a job of the table: `summarize` of each training seed's policy (the random
    walk with each seed's actions) on the fixed test list of the scenario's scenes."""
    nets = inputs.nets or [None] * len(seeds)
    scenes = list(inputs.scenes)
    return [summarize(evaluate_method(method, net, scenes, budget, seed)) for net, seed in zip(nets, seeds)]


def seed_row(per_seed: list[dict]) -> dict:
    """A row's numbers from one `summarize` per training seed: AL and SR as the mean over the
    seeds, their 95% t intervals over them (`AL_ci`, `SR_ci`; SR's floored at the binomial spread of
    a seed's test episodes) and the per-seed values (`AL_seeds`, `SR_seeds`); AL over the seeds with
    a success (None for the others)."""
    episodes = per_seed[0]["episodes"]
    row = (seed_fields("AL", [r["AL"] for r in per_seed], digits=1)
           | seed_fields("SR", [r["SR"] for r in per_seed], trials=episodes))
    row["episodes"] = per_seed[0]["episodes"]  # per seed: the fixed test list
    row["n_seeds"] = len(per_seed)
    return row


def mean_curve(curves: list[dict], warmup: int) -> dict:
    """The training curves of the seeds as one: per window the mean SR and AL over the seeds
    that have a value there, plus each seed's SR (`SR_seeds`). Windows that start before
    `warmup` environment steps are left out: until every env has run one capped episode
    (num_envs x max_steps steps), only successes can have ended, so their success rate is 1 by
    construction."""
    def mean(values):
        values = [v for v in values if v is not None]
        return round(float(np.mean(values)), 4) if values else None

    steps = curves[0]["steps"]
    keep = [i for i in range(len(steps)) if (steps[i - 1] if i else 0) >= warmup]
    pick = lambda values: [values[i] for i in keep]  # noqa: E731
    return {"steps": pick(steps), "SR": pick([mean(v) for v in zip(*(c["SR"] for c in curves))]),
            "AL": pick([mean(v) for v in zip(*(c["AL"] for c in curves))]),
            "SR_seeds": [pick(c["SR"]) for c in curves], "warmup_steps": warmup}


def detector_auc(scenes: list[SearchScene], min_area: int = 30) -> float:
    """The detector's presence ROC AUC over every (target, pose) of the scenes: positives where the
    target's true visible area is at least `min_area` pixels, negatives where it is 0."""
    scores, truth = [], []
    for sc in scenes:
        ctx = scene_context(sc)
        for j, t in enumerate(sc.targets):
            area = ctx.table.areas[:, label_of(t)]
            keep = (area >= min_area) | (area == 0)
            scores.append(sc.presence[j][keep])
            truth.append(area[keep] > 0)
    return round(roc_auc(np.concatenate(scores), np.concatenate(truth)), 4)


def rf1_goals(scenes: list[SearchScene]) -> list[dict]:
    """Per target: its true goal poses, the RF1-detector ablation's goal states (the detector's
    box at least the goal size) and how many of those are true goals."""
    out = []
    for sc in scenes:
        ctx = scene_context(sc)
        for j, t in enumerate(sc.targets):
            detected, true = sc.detected_goal[j], ctx.goals(t)[1]
            out.append({"scene": sc.name, "target": t, "goal_area": float(sc.goal_area[j]),
                        "true_goals": int(true.sum()), "detected_goals": int(detected.sum()),
                        "detected_and_true": int((detected & true).sum())})
    return out


def detector_scores(report: dict, houses: tuple[str, ...]) -> dict:
    """The detector's scores for the JSON: per split ("train"; "held_out_houses", houses never
    rendered in training; "unseen_instances", target images of instances never rendered in
    training) presence AUC, accuracy, precision, recall, box IoU and area correlation, rounded;
    the sizes, seconds and training houses."""
    def rounded(d: dict) -> dict:
        return {k: (round(v, 4) if isinstance(v, float) and v == v else None if isinstance(v, float) else v)
                for k, v in d.items()}

    return {"splits": {k: rounded(v) for k, v in report["splits"].items()}, "sizes": report["sizes"],
            "crop_accuracy": round(float(report["crop_accuracy"]), 4),
            "seconds": {k: round(float(v), 1) for k, v in report["seconds"].items()}, "train_houses": list(houses)}


def _ordered(row: dict) -> dict:
    first = ("method", "scenario", "AL", "AL_ci", "SR", "SR_ci", "episodes", "n_seeds", "AL_seeds", "SR_seeds",
             "train_steps", "train_seconds", "detector_auc")
    return {k: row[k] for k in first if k in row} | {k: v for k, v in row.items() if k not in first}


def _cells() -> list[tuple[str, str]]:
    """The (method, scenario) of every row, in the table's order: the scenarios', then the shifted one's."""
    return [(m, s) for s in (*SCENARIOS, SHIFTED) for m in (SHIFTED_METHODS if s == SHIFTED else METHODS + ABLATION)]


# ---------------------------------------------------------------- the table
@dataclass(frozen=True)
class SearchRewardTable(Table):
    """Table 2.1 with its Table 2.2 stand-in and its ablation: the detector (once per budget), then
    every policy of each method, scenario and training seed, trained on `options`' executor; one
    test job per row, the largest first (the rows do not depend on where they run)."""

    CHAPTER = CHAPTER

    def default_seeds(self, budget: str) -> Sequence[int]:
        return Table21Scale.at(budget).train_seeds

    def train(self, budget: str, seeds: Sequence[int], options=None) -> int:
        """The budget's detector (trained if missing), every scenario's scene tables, then the policies
        the model cache lacks."""
        net, _, detector_key = detector(budget)
        tables = {scenario: scene_tables(net, scenario) for scenario in SCENARIOS}
        return train_missing(budget, tables, detector_key, seeds, options)

    def model_entries(self, budget: str, seeds: Sequence[int]) -> Iterable:
        net, _, detector_key = detector(budget)
        for scenario in SCENARIOS:
            scenes = scene_tables(net, scenario)
            for seed in seeds:
                for method in TRAINED:
                    yield policy(method, budget, scenario, scenes, detector_key, seed)

    def test_jobs(self, budget: str, seeds: Sequence[int]) -> list[tuple]:
        """A job per row (`test_row`), the policies loaded here: the most test episodes first. The
        shifted scenario tests the 1obj-1scene policies."""
        net, _, detector_key = detector(budget)
        jobs = []
        for method, scenario in _cells():
            loaded = []
            if method in TRAINED:
                trained_on = "1obj-1scene" if scenario == SHIFTED else scenario  # the shifted scene is only tested
                loaded = [policy(method, budget, trained_on, scene_tables(net, trained_on), detector_key, seed)
                          for seed in seeds]
            inputs = RowInputs(tuple(scene_tables(net, scenario)), tuple(n for n, _ in loaded) or None,
                               tuple(r for _, r in loaded))
            jobs.append((method, scenario, budget, tuple(seeds), inputs))
        return sorted(jobs, key=lambda job: -len(test_tasks(list(job[-1].scenes), 1)))

    test_job = staticmethod(test_row)

    def rows(self, budget: str, seeds: Sequence[int], results: dict[tuple, dict]) -> tuple[list[dict], dict]:
        """Rows (method, scenario, AL, SR with intervals over the training seeds, ...) of Table 2.1
        and of the shifted-sensor stand-in, and {"ablation": rows of the RF1-detector ablation,
        "rf1_goals": the detector's goal states per target, "detector": its held-out scores}."""
        tested = {(job[0], job[1]): (job[-1], out) for job, out in results.items()}
        rows, ablation, auc = [], [], {}
        for method, scenario in _cells():
            inputs, per_seed = tested[method, scenario]
            if scenario not in auc:
                auc[scenario] = detector_auc(list(inputs.scenes))
            row = {"method": method, "scenario": scenario} | seed_row(per_seed) | {"detector_auc": auc[scenario]}
            if inputs.records:
                row |= {"train_steps": inputs.records[0]["train_steps"],
                        "train_seconds": round(float(np.mean([r["train_seconds"] for r in inputs.records])), 1)}
                row |= training_fields(inputs.records)  # did it learn: success over training's first, last tenth
                if scenario != SHIFTED:
                    cfg = a2c_config(method, budget, scenario, seeds[0])
                    row["curve"] = mean_curve([r["curve"] for r in inputs.records], cfg.num_envs * cfg.max_steps)
            (ablation if method in ABLATION else rows).append(_ordered(row))
        net, report, _ = detector(budget)
        data, _, _ = detector_configs(budget)
        return rows, {"ablation": ablation, "rf1_goals": rf1_goals(scene_tables(net, "16obj-4scene")),
                      "detector": detector_scores(report, data.train_houses)}

    def claims(self, result: Mapping) -> list[dict]:
        """The chapter's claims (Sec. 2.4.2: ours beats the baselines with fewer steps and a higher
        SR; RF1 and RF2 no better than random walk; high exploration the longer AL) judged per
        scenario on the per-seed values of a table2.1 result (`compare`: Welch's t over the training
        seeds; SR's spread floored at the binomial one of a seed's test episodes): each {"id" (e.g.
        "table2.1/sr_above/RF1/random-walk/4obj-1scene"; "learns_faster" for the curves), "table",
        "claim", "verdict", "scenario", "dissertation" (its word on the claim; None where it says
        nothing), "effect" (mean of a minus mean of b, in the metric's units; None where AL is
        undefined) and "effect_ci" (its 95% t interval; None with fewer than two seeds a side)}.

        A claim that a method beats a trained one (RF1, RF1-detector) is gated (`against_learned`):
        where the trained method's test SR is not above the random walk's in that scenario, the
        verdict is "baseline did not learn", never "holds" ("baseline_vs_random" gives that
        comparison's verdict). SR decides whether a method learned, not AL: AL is a mean over the
        successful episodes alone, short wherever only the near starts succeed. A scenario missing
        a row gives no claim on it."""
        rows = {(r["method"], r["scenario"]): r for r in result["rows"] + result.get("ablation", [])}
        out = []
        for scenario in SCENARIOS:
            walk = rows.get(("random walk", scenario))
            for name, a, b, key, higher, theirs in CLAIMS:
                ra, rb = rows.get((a, scenario)), rows.get((b, scenario))
                if ra is None or rb is None:
                    continue
                if key == "curve":
                    if "curve" not in ra or "curve" not in rb:
                        continue
                    what, found = "learns_faster", compare(_curve_means(ra), _curve_means(rb))
                else:
                    what, found = f"{key.lower()}_{'above' if higher else 'below'}", row_compare(ra, rb, key, higher)
                fields = {}
                if b in GATED and walk is not None:
                    learned = row_compare(rb, walk, "SR", True)
                    found = against_learned(found, learned)
                    fields["baseline_vs_random"] = learned.verdict
                out.append(claim(claim_id(what, a, b, scenario), "table2.1", name, found.verdict, scenario=scenario,
                                 dissertation=theirs, **found.fields(), **fields))
        return out

    def full_estimate(self, result: dict | None = None, seeds: int = 5) -> dict:
        """Estimated cost of Table 2.1 at `full`: each trained policy's `paper` training time (the
        committed JSON's rows and ablation rows: the mean over their seeds) times the ratio of the
        training steps, for `seeds` training seeds (the detector's minutes left out). An estimate,
        not a measurement."""
        # read off the committed paper table's rows (a policy's time is its row's mean over the
        # seeds), not the shipped models one by one as the base does: the policies lie in a folder
        # per scenario, and the README quotes this estimate
        paper, full = Table21Scale.at("paper"), Table21Scale.at("full")
        if result is None or result["provenance"]["budget"] != "paper":
            got = None if result is None else result["provenance"]["budget"]
            raise ValueError(f"full_estimate needs the paper table (data/results/table2.1.json); got {got!r}")
        timed = [r for r in result["rows"] + result.get("ablation", [])  # "-shifted" reuses the models: left out
                 if r.get("train_seconds") is not None and r["scenario"] in paper.train_steps]
        seconds = sum(r["train_seconds"] * full.train_steps[r["scenario"]] / paper.train_steps[r["scenario"]]
                      for r in timed)
        ratio = full.train_steps["1obj-1scene"] / paper.train_steps["1obj-1scene"]
        return {"table": self.NAME, "trainings": len(timed) * seeds,
                "paper_core_hours": round(sum(r["train_seconds"] for r in timed) * seeds / 3600, 2),
                "full_core_hours": round(seconds * seeds / 3600, 1),
                "basis": f"paper training times x steps ratio ({ratio:.0f}x), {seeds} training seeds"}

    def format(self, result: dict) -> str:
        """Our table (means over the training seeds with 95% intervals) beside the dissertation's,
        the ablation, the detector's goal states and its held-out scores, and the claims."""
        note = ("(diss.) '-' for RF1 / RF2 beyond 1 obj in 1 scene: not tested there; for RF2 AL: never succeeded; "
                "1obj-multiroom is ours. "
                f"{SHIFTED}: ours in the shifted-palette, noisy scene beside Table 2.2 (a real robot). "
                "train s: seconds per training (mean over the seeds).")
        out = f"{summary_table(result)}\n{note}"
        if result.get("ablation"):
            out += ("\n\nAblation: RF1-detector = RF1 paid where the detector's box reaches the goal size (the 5th "
                    f"largest true box), not at the task's goal states\n{summary_table(result, 'ablation')}")
        if result.get("rf1_goals"):
            g = result["rf1_goals"]
            hit = sum(r["detected_and_true"] > 0 for r in g)
            out += (f"\nRF1-detector's goal test: {sum(r['detected_goals'] > 0 for r in g)} of {len(g)} targets of "
                    f"16obj-4scene have a detected goal state at all, {hit} of them one that is a true goal")
        det = result.get("detector", {}).get("splits")
        if det:
            out += "\nThe detector (presence AUC / accuracy): " + "; ".join(
                f"{name} {v['auc']:.2f} / {v['accuracy']:.2f} ({v['n']} pairs)" for name, v in det.items())
        found = self.claims(result)
        if found:
            out += ("\n\nClaims, on the 95% intervals of the differences over the training seeds (Welch's t; "
                    "paired for the shifted sensor; effect = a - b):\n" + format_claims(found))
        sensor = sensor_claims(result)
        if sensor:
            out += "\n" + format_claims(sensor)
        return out


# ---------------------------------------------------------------- the dissertation's numbers
def _diss(scenario: str, values: dict) -> list[dict]:
    return [{"method": m, "scenario": scenario, "AL": al, "SR": sr} for m, (al, sr) in values.items()]


TABLE_2_1 = SearchRewardTable(
    NAME="table2.1",
    DESCRIPTION=("Object search with rewards from the detector: random walk, RF1, RF2, ours (high / low exploration) "
                 "in 1 / 4 / 16 objects and 1 / 4 scenes and in a multi-room house (AL, SR, five training seeds); "
                 "'-shifted': Table 2.2 stand-in"),
    DISSERTATION=tuple(
        # Table 2.1; RF2 "-": did not converge / trapped; RF1, RF2 "~": not tested beyond 1 obj in 1 scene
        _diss("1obj-1scene", {"random walk": (2050.3, 0.600), "RF1": (2880.2, 0.500), "RF2": (None, 0.0),
                              "ours-high": (1957.6, 0.800), "ours-low": (52.9, 1.000)})
        + _diss("4obj-1scene", {"random walk": (1911.6, 0.725), "RF1": (None, None), "RF2": (None, None),
                                "ours-high": (1643.2, 0.925), "ours-low": (30.1, 0.750)})
        + _diss("16obj-4scene", {"random walk": (2057.6, 0.843), "RF1": (None, None), "RF2": (None, None),
                                 "ours-high": (1430.7, 0.875), "ours-low": (593.0, 0.750)})
        # Table 2.2 (the real turtle-bot in a conference room), beside our shifted-sensor stand-in
        + _diss(SHIFTED, {"random walk": (820.9, 0.990), "ours-high": (176.8, 1.000), "ours-low": (63.3, 1.000)})))


def interval(row: dict | None, key: str) -> str:
    """A row's `key` ("AL" or "SR") as text with its 95% t interval over the seeds, e.g. "0.93 [0.88,
    0.97]" (fewer than three seeds: their range, "0.93 (2 seeds: 0.90-0.96)"); "-" where it is
    undefined (AL with no success), the value alone where the interval is a point, "not run" for no
    row."""
    if row is None:
        return "not run"
    return interval_text(row.get(key), row.get(f"{key}_ci"), "{:.0f}" if key == "AL" else "{:.2f}",
                         seeds=row.get(f"{key}_seeds"))


def summary_table(result: dict, key: str = "rows") -> SummaryTable:
    """A result's rows (`key` "rows", or "ablation") as a table: AL and SR with their 95% t intervals
    over the training seeds beside the dissertation's, the seeds and the training seconds."""
    theirs = {(r["method"], r["scenario"]): r for r in result["dissertation"]}
    rows = []
    for r in result.get(key, []):
        d = theirs.get((r["method"], r["scenario"]), {})
        rows.append({"scenario": r["scenario"], "method": r["method"], "AL [95% CI]": interval(r, "AL"),
                     "AL (diss.)": d.get("AL"), "SR [95% CI]": interval(r, "SR"), "SR (diss.)": d.get("SR"),
                     "seeds": r.get("n_seeds"), "train s": r.get("train_seconds")})
    return SummaryTable(rows)


# ---------------------------------------------------------------- the claims of Sec. 2.4.2, read off a result
def _curve_means(row: dict) -> list[float]:
    """Per training seed: the mean success rate of its training episodes over the curve's windows."""
    return [float(np.mean([v for v in sr if v is not None] or [0.0])) for sr in row["curve"]["SR_seeds"]]


_UNDEFINED = float("nan")


def row_compare(a: dict, b: dict, key: str, higher: bool = True, paired: bool = False) -> Comparison:
    """`compare` of "a's `key` above b's" (below, with higher=False) on the rows' per-seed values
    (`key_seeds`; SR's with `trials` the test episodes of a seed, the row's `episodes`). A seed's AL
    is undefined where it never succeeded and is left out (`paired`: the seeds undefined on either
    side); where no seed of a row succeeded, that method is the longer (a verdict without an
    interval, its effect NaN)."""
    va, vb = a[f"{key}_seeds"], b[f"{key}_seeds"]
    if key == "AL" and not (defined(va) and defined(vb)):
        a_none, b_none = not defined(va), not defined(vb)
        word = NOT_SEPARATED if a_none and b_none else HOLDS if a_none == higher else DOES_NOT_HOLD
        return Comparison(word, _UNDEFINED, (_UNDEFINED, _UNDEFINED))
    if paired:
        pairs = [(x, y) for x, y in zip(va, vb) if len(defined([x, y])) == 2]
        if not pairs:
            return Comparison(NOT_SEPARATED, _UNDEFINED, (_UNDEFINED, _UNDEFINED))
        va, vb = [x for x, _ in pairs], [y for _, y in pairs]
    trials = a.get("episodes") if key == "SR" else None
    return compare(defined(va), defined(vb), higher_is_better=higher, paired=paired, trials=trials)


def row_verdict(a: dict | None, b: dict | None, key: str, higher: bool = True) -> str | None:
    """`row_compare`'s verdict on "a's `key` above b's" (unpaired); None where a row is missing."""
    if a is None or b is None:
        return None
    return row_compare(a, b, key, higher).verdict


# the claims: (name, method a, method b, metric, a above b?, the dissertation's word); AL "below" is shorter
CLAIMS = (
    ("ours-low: shorter AL than random walk", "ours-low", "random walk", "AL", False, HOLDS),
    ("ours-high: higher SR than random walk", "ours-high", "random walk", "SR", True, HOLDS),
    ("ours-low: shorter AL than RF1", "ours-low", "RF1", "AL", False, HOLDS),
    ("RF1: higher SR than random walk", "RF1", "random walk", "SR", True, DOES_NOT_HOLD),
    ("RF2: higher SR than random walk", "RF2", "random walk", "SR", True, DOES_NOT_HOLD),
    ("ours-high: longer AL than ours-low", "ours-high", "ours-low", "AL", True, HOLDS),
    ("RF1: higher SR than RF1-detector (the ablation)", "RF1", "RF1-detector", "SR", True, None),
    ("ours-low: learns faster than RF1 (mean success of the training episodes)", "ours-low", "RF1", "curve", True,
     None),
)
GATED = ("RF1", "RF1-detector")
"""the trained methods a claim says another beats: such a claim needs them above the random walk
(`against_learned`). "ours-high: longer AL than ours-low" says ours-high is the worse, not that it
beats ours-low: not gated."""


def claim_id(what: str, *operands: str) -> str:
    """A claim's id: "table2.1/<what>/<operands>" (a method's spaces as dashes), e.g.
    "table2.1/al_below/ours-low/random-walk/1obj-1scene"."""
    return "/".join(("table2.1", what, *(o.replace(" ", "-") for o in operands)))


def sensor_claims(result: Mapping) -> list[dict]:
    """Table 2.2's stand-in, judged on a table2.1 result: is each method's AL longer through the
    shifted sensor than through the training camera? The same models measured twice: paired
    (`compare` of the per-seed differences). Ids "table2.1/shifted_al_above/<method>"; "AL" and
    "SR": [training camera, shifted sensor]; "effect" (shifted minus training AL) and "effect_ci"."""
    rows = {(r["method"], r["scenario"]): r for r in result["rows"]}
    out = []
    for method in SHIFTED_METHODS:
        before, after = rows.get((method, "1obj-1scene")), rows.get((method, SHIFTED))
        if before and after:
            found = row_compare(after, before, "AL", True, paired=True)
            out.append(claim(claim_id("shifted_al_above", method), "table2.1",
                             f"{method}: longer AL through the shifted sensor", found.verdict,
                             method=method, AL=[before["AL"], after["AL"]], SR=[before["SR"], after["SR"]],
                             **found.fields()))
    return out


def format_claims(items: Iterable[Mapping]) -> str:
    """One line per claim: scenario, claim, our verdict, the dissertation's word (the base's
    `format_claims` without these two), then the effect (a - b) with its 95% interval."""
    lines = []
    for c in items:
        where = f"{c['scenario']}: " if "scenario" in c else ""
        theirs = "" if c.get("dissertation") is None else f" (dissertation: {c['dissertation']})"
        effect = c.get("effect")
        if effect is not None:
            fmt = "{:+.0f}" if abs(effect) >= 10 else "{:+.3f}"
            effect = f"; effect {interval_text(effect, c.get('effect_ci'), fmt)}"
        lines.append(f"{where}{c['claim']}: {c['verdict']}{theirs}{effect or ''}")
    return "\n".join(lines)
