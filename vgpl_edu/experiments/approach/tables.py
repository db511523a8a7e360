"""Chapter 4's tables: the rows (per method and setting, means over the training seeds with 95% t
intervals over the seeds and the per-seed values), the dissertation's rows, the claims judged by
`utils.stats.compare` on the per-seed values, the printed report, and Tables 4.1-4.4 and Figures
4.6 and 4.8 on `experiments.base.Table`.

A success rate (success within 1x, 3x, 5x the minimal steps, within the cap) is a mean over a
condition's fixed test episodes (`test_episodes`: the tests per (house, target) times its (house,
target) pairs), which its interval and comparisons are told (`trials=`); a drop (trained minus
new) is a difference of two rates and a step count no rate, so theirs are the seeds' spread alone.
Table 4.1's and Figure 4.6's rows include a) random: a claim that a method is above a learned one
(Table 4.1's "trained_above") or drops less than it ("drops_less") says "baseline did not learn"
where the learned one's success on its trained objects / houses is not above a) random's
(`stats.against_learned`). Tables 4.3 and 4.4 have no random row: their claims are not gated.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ...utils.stats import Comparison, against_learned, compare, defined, interval_text, seed_fields
from ...utils.training import training_fields
from ..base import Table, claim, format_claims
from .models import pixel_trunk, segdepth_entry, segdepth_scores
from .policies import approach_config, model_entry, train_missing
from .tasks import (BLOCKED, CHAPTER, CONDITIONS, DOMAINS, KS, LEARNED, METHOD_NAMES, METHODS, S1_HOUSE, S2_NEW,
                    S2_TRAIN, SETTINGS, ApproachScale, setting_tasks)
from .testing import feature_distances, growth, test_method

RANDOM = "a"
"""a) random: the reference a learned method must be above before a claim may beat it"""


# ---------------------------------------------------------------- the rows
def seed_values(results, method, setting, condition, seeds, metric, domain="rendered") -> list:
    """A metric of each training seed's tests, `results` keyed (method, setting, condition, seed, domain)."""
    return [results[(method, setting, condition, s, domain)][metric] for s in seeds]


def by_seed(results: Mapping[tuple, dict]) -> dict[tuple, dict]:
    """`test_method`'s results keyed by its jobs (method, setting, condition, budget, seed, domain),
    keyed (method, setting, condition, seed, domain) instead."""
    return {(m, st, c, s, d): out for (m, st, c, _, s, d), out in results.items()}


def test_episodes(settings: Mapping, tests: int) -> dict[tuple[str, str], int]:
    """The test episodes behind each seed's success rate, per (setting, condition): `tests` fixed
    starts per (house, target) of the condition's tasks (`settings`: `run_settings`' "settings",
    {setting: {condition: [(house, targets)]}}; every camera domain tests the same number)."""
    return {(st, c): tests * sum(len(targets) for _, targets in tasks)
            for st, conditions in settings.items() for c, tasks in conditions.items()}


def budget_episodes(budget: str) -> dict[tuple[str, str], int]:
    """`test_episodes` of a budget's settings."""
    return test_episodes(run_settings(budget)["settings"], ApproachScale.at(budget).tests)


def result_episodes(result: Mapping) -> dict[tuple[str, str], int]:
    """`test_episodes` of a result (its "settings" and "scale", as every chapter 4 JSON keeps them)."""
    if "settings" not in result or "scale" not in result:
        raise ValueError("chapter 4's claims need the result's test lists (its \"settings\" and \"scale\"): the "
                         "success rates' test episodes")
    return test_episodes(result["settings"], result["scale"]["tests"])


def approach_rows(results: dict, methods, seeds, episodes: Mapping[tuple[str, str], int]) -> list[dict]:
    """Table 4.1's (and Figure 4.6's) rows: per method and setting, success within 1x, 3x and 5x on
    trained and new objects / houses and the drop between them (per seed, then mean and interval;
    a success rate's interval knows its `episodes`, `test_episodes`); Table 4.2's average steps of
    the successes and the minimal steps."""
    rows = []
    for m in methods:
        for st in SETTINGS:
            row = {"method": m, "setting": st, "name": METHOD_NAMES[m]}
            n = {c: episodes[(st, c)] for c in CONDITIONS}
            for k in KS:
                tr = seed_values(results, m, st, "trained", seeds, f"within_{k}x")
                nw = seed_values(results, m, st, "new", seeds, f"within_{k}x")
                row |= seed_fields(f"trained_{k}x", tr, trials=n["trained"])
                row |= seed_fields(f"new_{k}x", nw, trials=n["new"])
                row |= seed_fields(f"drop_{k}x", [a - b for a, b in zip(tr, nw)])
            for c in CONDITIONS:
                row |= seed_fields(f"steps_{c}", seed_values(results, m, st, c, seeds, "AS"))
                row[f"minimal_{c}"] = round(float(np.mean(seed_values(results, m, st, c, seeds, "MS"))), 2)
                row |= seed_fields(f"SR_{c}", seed_values(results, m, st, c, seeds, "SR"), trials=n[c])
            row["n_seeds"] = len(seeds)
            rows.append(row)
    return rows


def with_training(rows: list[dict], budget: str, seeds: Sequence[int]) -> list[dict]:
    """The rows with each learned method's training success over the first and last tenth of its
    training (`training_fields`, per seed from its model of the row's setting): did it learn?"""
    for row in rows:
        if row["method"] in LEARNED:
            row |= training_fields([model_entry(row["method"], row["setting"], budget, s).extra for s in seeds])
    return rows


def shift_rows(results: dict, seeds, episodes: Mapping[tuple[str, str], int]) -> list[dict]:
    """Table 4.4's rows: method e) per domain and setting, its success (within the cap and within
    5x; intervals knowing their `episodes`) and average steps on trained and new objects / houses."""
    rows = []
    for d in DOMAINS:
        for st in SETTINGS:
            row = {"method": "e", "setting": st, "domain": d}
            for c in CONDITIONS:
                n = episodes[(st, c)]
                row |= seed_fields(f"SR_{c}", seed_values(results, "e", st, c, seeds, "SR", d), trials=n)
                row |= seed_fields(f"within_5x_{c}", seed_values(results, "e", st, c, seeds, "within_5x", d), trials=n)
                row |= seed_fields(f"steps_{c}", seed_values(results, "e", st, c, seeds, "AS", d))
            row["n_seeds"] = len(seeds)
            rows.append(row)
    return rows


def _diss41(method, *values):
    out = {"method": method}
    for (k, st), v in zip([(k, st) for k in KS for st in SETTINGS], values):
        out.setdefault(st, {})[f"drop_{k}x"] = round(v / 100, 4)
    return [{"method": method, "setting": st, **vals} for st, vals in out.items() if st != "method"]


DISSERTATION_4_1 = sum([_diss41("a", 0.50, -1.70, 1.00, -3.30, 0.10, -5.00),
                        _diss41("b-gt", 25.20, 1.00, 51.80, 9.20, 44.80, 9.80),
                        _diss41("c", 30.70, 1.10, 33.10, 2.10, 23.10, 1.30),
                        _diss41("d", 20.90, 0.10, 17.60, 1.20, 16.80, 1.40),
                        _diss41("b-pred", 24.00, 1.00, 25.90, 3.70, 21.70, 7.30),
                        _diss41("e", 19.40, -0.50, 5.50, 2.00, 0.60, 2.40)], [])
DISSERTATION_4_2 = [{"method": m, "setting": st, "steps_trained": a, "steps_new": b}
                    for m, (s1, s2) in {"minimal": ((3.88, 3.89), (2.58, 2.06)), "a": ((213.71, 202.15), (166.62, 109.85)),
                                        "b-gt": ((5.88, 7.85), (4.34, 3.64)), "b-pred": ((4.70, 5.82), (6.15, 5.94)),
                                        "c": ((5.85, 13.99), (6.14, 5.14)), "d": ((8.45, 13.43), (7.96, 5.96)),
                                        "e": ((10.31, 16.44), (3.77, 4.22))}.items()
                    for st, (a, b) in (("s1", s1), ("s2", s2))]
DISSERTATION_4_3 = [{"method": BLOCKED, "setting": "s1", "trained_5x": 0.638, "new_5x": 0.254, "drop_5x": 0.384},
                    {"method": BLOCKED, "setting": "s2", "trained_5x": 0.4236, "new_5x": 0.276, "drop_5x": 0.1476}]
DISSERTATION_4_4 = [{"method": "e", "setting": "s1", "SR_trained": 0.68, "SR_new": 0.584, "steps_trained": 37.86,
                     "steps_new": 45.23},
                    {"method": "e", "setting": "s2", "SR_trained": 0.726, "SR_new": 0.62, "steps_trained": 33.19,
                     "steps_new": 44.39}]


# ---------------------------------------------------------------- the claims
def _row(rows, method, setting, domain="rendered") -> dict | None:
    for r in rows:
        if r["method"] == method and r["setting"] == setting and r.get("domain", "rendered") == domain:
            return r
    return None


def _seeds(rows, method, setting, field, domain="rendered") -> list[float]:
    """A row's defined per-seed values of `field` (`stats.defined`)."""
    r = _row(rows, method, setting, domain)
    if r is None:
        raise ValueError(f"no row for {method!r} in {setting!r} ({domain})")
    return defined(r[f"{field}_seeds"])


def _judged(claim_id: str, table: str, text: str, comparison: Comparison, **fields) -> dict:
    """A claim with its comparison's verdict, effect and effect's interval (None where undefined:
    fewer than two seeds on a side, so that a claim equals itself recomputed)."""
    return claim(claim_id, table, text, comparison.verdict, **comparison.fields(), **fields)


def _gated(rows, comparison: Comparison, baseline: str, setting: str, k: int, episodes) -> Comparison:
    """`comparison` against the learned `baseline`, gated on its success within `k`x on its trained
    objects / houses being above a) random's (`stats.against_learned`); as it is where the rows have
    no a) random row in the setting."""
    if _row(rows, RANDOM, setting) is None:
        return comparison
    n = episodes[(setting, "trained")]
    learned = compare(_seeds(rows, baseline, setting, f"trained_{k}x"), _seeds(rows, RANDOM, setting, f"trained_{k}x"),
                      trials=n)
    return against_learned(comparison, learned)


def drop_claims(rows: list[dict], episodes: Mapping[tuple[str, str], int]) -> list[dict]:
    """Chapter 4's claims on Table 4.1's rows, each judged by `compare` on the per-seed values
    (unpaired: two methods' trainings; success rates over their `episodes`, `test_episodes`), and,
    against a learned method, gated on its being above a) random (`_gated`). Ids
    "table4.1/drops_less/<ours>/<theirs>/<setting>/<k>x", "table4.1/trained_above/<a>/<b>/<setting>/<k>x"."""
    out = []
    for st in SETTINGS:
        have = {r["method"] for r in rows if r["setting"] == st}
        for k in KS:
            for ours, theirs in (("d", "b-gt"), ("e", "b-pred")):
                if {ours, theirs} <= have:
                    found = compare(_seeds(rows, ours, st, f"drop_{k}x"), _seeds(rows, theirs, st, f"drop_{k}x"),
                                    higher_is_better=False)
                    out.append(_judged(f"table4.1/drops_less/{ours}/{theirs}/{st}/{k}x", "table4.1",
                                       f"{st}: {ours}) drops less than {theirs} from trained to new (within {k}x)",
                                       _gated(rows, found, theirs, st, k, episodes)))
        n = episodes[(st, "trained")]
        for k in KS:
            for a, b, text in (("b-gt", "d", "{st}: on trained objects {a} above {b} (within {k}x; it may overfit)"),
                               ("b-pred", "e", "{st}: on trained objects {a} above {b} (within {k}x; it may overfit)"),
                               ("c", "d", "{st}: on trained objects {a}) above {b}) (within {k}x)"),
                               ("d", "e", "{st}: on trained objects {a}) above {b}) (within {k}x)")):
                if {a, b} <= have:
                    found = compare(_seeds(rows, a, st, f"trained_{k}x"), _seeds(rows, b, st, f"trained_{k}x"),
                                    trials=n)
                    out.append(_judged(f"table4.1/trained_above/{a}/{b}/{st}/{k}x", "table4.1",
                                       text.format(st=st, a=a, b=b, k=k), _gated(rows, found, b, st, k, episodes)))
    return out


def blocked_claims(rows: list[dict], e_rows: list[dict]) -> list[dict]:
    """Table 4.3's claim (4.4.4): b) with its target channel blocked still generalizes worse than e),
    so its overfitting is not the target image's doing: its drop from trained to new (within 5x)
    above e)'s, in each setting (e's rows from the same tests as Table 4.1's; `compare` of the
    per-seed drops, unpaired; not gated: Table 4.3 has no a) random row). Ids
    "table4.3/drops_more/b-pred-blocked/e/<setting>/5x"."""
    out = []
    for st in SETTINGS:
        if _row(rows, BLOCKED, st) is not None and _row(e_rows, "e", st) is not None:
            out.append(_judged(f"table4.3/drops_more/{BLOCKED}/e/{st}/5x", "table4.3",
                               f"{st}: b) with its target channel blocked still drops more than e) from trained to new "
                               "(within 5x)",
                               compare(_seeds(rows, BLOCKED, st, "drop_5x"), _seeds(e_rows, "e", st, "drop_5x"))))
    return out


def shift_claims(rows: list[dict], episodes: Mapping[tuple[str, str], int]) -> list[dict]:
    """Table 4.4's claims, per setting and shifted domain (another camera; with 0.3 m moves): what
    the shift costs e) on new objects / houses (within 5x), and whether e) still succeeds less
    often on new than on trained ones there (the dissertation: it generalizes on real images). The
    same models are tested twice (rendered and shifted; trained and new), so each comparison is
    paired by seed; success rates over their `episodes` (the fewer of the two sides'). Ids
    "table4.4/shift_costs/e/<setting>/<domain>/5x", "table4.4/new_below_trained/e/<setting>/<domain>/5x"."""
    out = []
    for st in [st for st in SETTINGS if any(r["setting"] == st for r in rows)]:
        n_new = episodes[(st, "new")]
        n_both = min(episodes[(st, "trained")], n_new)
        for d in [d for d in DOMAINS if d != "rendered"]:
            out.append(_judged(f"table4.4/shift_costs/e/{st}/{d}/5x", "table4.4",
                               f"{st}: the {d} camera costs e) success on new objects / houses (within 5x)",
                               compare(_seeds(rows, "e", st, "within_5x_new"),
                                       _seeds(rows, "e", st, "within_5x_new", d), paired=True, trials=n_new)))
            out.append(_judged(f"table4.4/new_below_trained/e/{st}/{d}/5x", "table4.4",
                               f"{st} [{d}]: e) succeeds less often on new than on trained (within 5x)",
                               compare(_seeds(rows, "e", st, "within_5x_trained", d),
                                       _seeds(rows, "e", st, "within_5x_new", d), paired=True, trials=n_both)))
    return out


def distance_claim(result: dict) -> dict:
    """Figure 4.8's claim ("fig4.8/grows_more/depth/pixel"): depth distance grows with physical
    distance over 1-9 steps while the pixel features' stays nearly flat: depth's relative growth
    above the pixel features', over houses (`compare`, paired by house: both features of the same
    poses; no policy, so no seeds and no random reference)."""
    houses = result["houses"]
    depth = [growth(h["depth"]) for h in houses.values()]
    pixel = [growth(h["pixel"]) for h in houses.values()]
    return _judged("fig4.8/grows_more/depth/pixel", "fig4.8",
                   "depth-feature distance grows more from 1 to 9 steps than pixel-feature distance",
                   compare(depth, pixel, paired=True),
                   depth_growth=seed_fields("g", depth)["g"], pixel_growth=seed_fields("g", pixel)["g"])


# ---------------------------------------------------------------- the printed report
def _cell(row: dict, field: str, pct: bool = True) -> str:
    """A row's mean with its interval (fewer than three seeds: their range, `interval_text`)."""
    v, ci, seeds = row.get(field), row.get(f"{field}_ci"), row.get(f"{field}_seeds")
    if pct and v is not None:
        return interval_text(100 * v, None if ci is None else [100 * ci[0], 100 * ci[1]], "{:.1f}",
                             seeds=None if seeds is None else [None if x is None else 100 * x for x in seeds])
    return interval_text(v, ci, "{:.1f}", seeds=seeds)


def _theirs(result: dict, row: dict, field: str, pct: bool = True) -> str:
    for r in result["dissertation"]:
        if r["method"] == row["method"] and r["setting"] == row["setting"] and field in r:
            return f"{100 * r[field]:.1f}" if pct else f"{r[field]:.2f}"
    return "-"


def format_result(result: dict, claims: bool = True) -> str:
    """The printed report: our rows with intervals beside the dissertation's, then (`claims`) the claims."""
    name, rows = result["table"], result["rows"]
    if name == "fig4.8":
        lines = [f"{h}: depth {c['depth'][:9]}\n{' ' * len(h)}  pixel {c['pixel'][:9]}" for h, c in result["houses"].items()]
        return "\n".join(lines + ([format_claims(FIG_4_8.claims(result), table=False)] if claims else []))
    fields = {"table4.1": [f"drop_{k}x" for k in KS], "fig4.6": [f"{c}_{k}x" for c in CONDITIONS for k in KS],
              "table4.2": ["steps_trained", "steps_new"], "table4.3": ["trained_5x", "new_5x", "drop_5x"],
              "table4.4": ["SR_trained", "SR_new", "steps_trained", "steps_new"]}[name]
    lines = []
    for r in rows:
        label = f"{r['setting']} {METHOD_NAMES.get(r['method'], r['method'])}" + (f" [{r['domain']}]" if "domain" in r else "")
        cells = []
        for f in fields:
            pct = not f.startswith("steps")
            cells.append(f"{f} {_cell(r, f, pct)} (diss. {_theirs(result, r, f, pct)})")
        lines.append(f"{label}: " + "; ".join(cells))
    out = ("Means over the training seeds %s, 95%% t intervals over the seeds (success in %%):\n"
           % result["provenance"]["seeds"])
    out += "\n".join(lines)
    if not claims:
        return out
    how = ("from the per-seed values (`stats.compare`: Welch's t, paired where the same models are tested twice; "
           "against a learned method, gated on its being above a) random)")
    if name == "table4.3" and "e_rows" not in result:  # written before the result kept e)'s rows: its own claims
        found, how = result.get("claims", []), "as this JSON stored them (written before it kept e)'s rows)"
    else:
        found = TABLES[name].claims(result)
    if found:
        out += f"\n\nClaims, {how}:\n" + format_claims(found, table=False)
    return out


# ---------------------------------------------------------------- the tables
def run_settings(budget: str) -> dict:
    """The JSON's record of a run's sizes and of every setting's tasks."""
    return {"scale": dataclasses.asdict(ApproachScale.at(budget)),
            "settings": {st: {c: setting_tasks(st, c, budget) for c in CONDITIONS} for st in SETTINGS}}


@dataclass(frozen=True)
class ApproachTable(Table):
    """One of chapter 4's results on the approach policies' tests: which methods its rows show (each
    tested in both settings and conditions, on every training seed), and how its rows are cut."""

    CHAPTER = CHAPTER

    methods: tuple[str, ...] = ()
    domains: tuple[str, ...] = ("rendered",)
    """the camera domains each model is tested in (`DOMAINS`)"""

    def tested(self) -> tuple[str, ...]:
        """The methods whose tests the table reads (its rows' methods; Table 4.3 adds e))."""
        return self.methods

    def default_seeds(self, budget: str) -> Sequence[int]:
        return ApproachScale.at(budget).train_seeds

    def train(self, budget: str, seeds: Sequence[int], options=None) -> int:
        return train_missing(self.tested(), budget, seeds, options)

    def model_entries(self, budget: str, seeds: Sequence[int]) -> Iterable:
        learned = [m for m in self.tested() if m in LEARNED]
        if any(approach_config(m, "s1", budget, 0).needs_prediction for m in learned):
            yield segdepth_entry(budget)
        for m in learned:
            for st in SETTINGS:
                for s in seeds:
                    yield model_entry(m, st, budget, s)

    def test_jobs(self, budget: str, seeds: Sequence[int]) -> list[tuple]:
        return [(m, st, c, budget, s, d) for d in self.domains for m in self.tested() for st in SETTINGS
                for c in CONDITIONS for s in seeds]

    test_job = staticmethod(test_method)

    def rows(self, budget: str, seeds: Sequence[int], results: dict[tuple, dict]) -> tuple[list[dict], dict]:
        """`approach_rows` of the table's methods, and the run's sizes, tasks and network scores."""
        rows = approach_rows(by_seed(results), self.methods, seeds, budget_episodes(budget))
        return (with_training(rows, budget, seeds), run_settings(budget) | {"segdepth": segdepth_scores(budget)})

    def paper_trainings(self) -> Iterable[tuple[str, float]]:
        # chapter 4 has no full-budget estimate yet (`reproduce --estimate` refuses it, as before the base)
        raise ValueError(f"{self.NAME} has no full-budget estimate yet")

    def format(self, result: dict) -> str:
        return format_result(result)


@dataclass(frozen=True)
class DropTable(ApproachTable):
    """Table 4.1: the drops from trained to new, with chapter 4's claims on them (`drop_claims`)."""

    def rows(self, budget: str, seeds: Sequence[int], results: dict[tuple, dict]) -> tuple[list[dict], dict]:
        rows, extra = super().rows(budget, seeds, results)
        return rows, extra | {"claims": drop_claims(rows, budget_episodes(budget))}

    def claims(self, result: Mapping) -> list[dict]:
        return drop_claims(result["rows"], result_episodes(result))


@dataclass(frozen=True)
class BlockedTable(ApproachTable):
    """Table 4.3: method b) with its target channel blocked, its drops against e)'s from the same
    tests as Table 4.1's (kept in the JSON as "e_rows", `blocked_claims`)."""

    def tested(self) -> tuple[str, ...]:
        return (*self.methods, "e")

    def rows(self, budget: str, seeds: Sequence[int], results: dict[tuple, dict]) -> tuple[list[dict], dict]:
        rows, extra = super().rows(budget, seeds, results)
        e_rows = with_training(approach_rows(by_seed(results), ("e",), seeds, budget_episodes(budget)), budget, seeds)
        return rows, extra | {"e_rows": e_rows, "claims": blocked_claims(rows, e_rows)}

    def claims(self, result: Mapping, e_rows: list[dict] | None = None) -> list[dict]:
        """`blocked_claims` against e)'s rows: `e_rows` (e.g. Table 4.1's of the same run), else the result's."""
        if e_rows is None and "e_rows" not in result:
            raise ValueError("Table 4.3's claims compare with e)'s rows: this result does not hold them (it was "
                             "written before they were kept); pass Table 4.1's rows of the same run as e_rows")
        return blocked_claims(result["rows"], result["e_rows"] if e_rows is None else e_rows)


@dataclass(frozen=True)
class ShiftTable(ApproachTable):
    """Table 4.4: method e)'s models tested in every camera domain, without retraining (`shift_claims`)."""

    def rows(self, budget: str, seeds: Sequence[int], results: dict[tuple, dict]) -> tuple[list[dict], dict]:
        return (with_training(shift_rows(by_seed(results), seeds, budget_episodes(budget)), budget, seeds),
                run_settings(budget) | {"segdepth": segdepth_scores(budget)})

    def claims(self, result: Mapping) -> list[dict]:
        return shift_claims(result["rows"], result_episodes(result))


@dataclass(frozen=True)
class DistanceFigure(Table):
    """Figure 4.8: the feature distances of each policy house (its test jobs, `feature_distances`),
    from the pixel trunk (chapter 2's, trained or found first) and the depth images; no policy."""

    CHAPTER = CHAPTER

    def default_seeds(self, budget: str) -> Sequence[int]:
        return ApproachScale.at(budget).train_seeds

    def train(self, budget: str, seeds: Sequence[int], options=None) -> int:
        pixel_trunk(budget)  # chapter 2's detector, looked up (so that `--ship` ships it) or trained here
        return 0

    def test_jobs(self, budget: str, seeds: Sequence[int]) -> list[tuple]:
        s = ApproachScale.at(budget)
        return [(h, budget, s.distance_pairs) for h in (S1_HOUSE, *S2_TRAIN[:s.s2_houses], *S2_NEW[:s.s2_houses])]

    test_job = staticmethod(feature_distances)

    def rows(self, budget: str, seeds: Sequence[int], results: dict[tuple, dict]) -> tuple[list[dict], dict]:
        result = {"houses": {f"house{h}": out for (h, _, _), out in results.items()}}
        found = distance_claim(result)
        rows = [{"method": "depth vs pixel", "setting": "all", "depth_growth": found["depth_growth"],
                 "pixel_growth": found["pixel_growth"]}]
        return rows, run_settings(budget) | result | {"claim": found}

    def claims(self, result: Mapping) -> list[dict]:
        return [distance_claim(result)]

    def paper_trainings(self) -> Iterable[tuple[str, float]]:
        # Figure 4.8 trains no model of its own (chapter 2's detector is Table 2.1's)
        raise ValueError(f"{self.NAME} trains no model of its own: it has no full-budget estimate")

    def format(self, result: dict) -> str:
        return format_result(result)


TABLE_4_1 = DropTable("table4.1", "Success-rate drop from trained to new objects (s1) and houses (s2), within 1x, 3x "
                      "and 5x the minimal steps", tuple(DISSERTATION_4_1), METHODS)
TABLE_4_2 = ApproachTable("table4.2", "Average steps of the successful approaches, trained and new objects / houses",
                          tuple(DISSERTATION_4_2), METHODS)
TABLE_4_3 = BlockedTable("table4.3", "Method b) with predicted inputs and the target channel blocked (within 5x)",
                         tuple(DISSERTATION_4_3), (BLOCKED,))
TABLE_4_4 = ShiftTable("table4.4", "Method e) seen through another camera (palette, texture, noise) and with 0.3 m "
                       "moves, without retraining (the stand-in for the Active Vision Dataset)",
                       tuple(DISSERTATION_4_4), ("e",), tuple(DOMAINS))
FIG_4_6 = ApproachTable("fig4.6", "Success within 1x, 3x and 5x the minimal steps on trained and new objects / houses "
                        "(the bars of Figure 4.6)", (), METHODS)
FIG_4_8 = DistanceFigure("fig4.8", "Feature distance against physical distance (steps): depth and pixel-trunk features",
                         ())
TABLES = {t.NAME: t for t in (TABLE_4_1, TABLE_4_2, TABLE_4_3, TABLE_4_4, FIG_4_6, FIG_4_8)}
