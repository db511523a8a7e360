"""Tables 3.1 and 3.2 (`SearchTable` on the experiment base): every (method, house, training seed) on
the house's fixed test list, the rows (means over the training seeds with 95% t intervals over the
seeds), the dissertation's claims on them (section 3.4.3, `compare` on the per-seed values) and the
printed report."""
from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ...evaluation import EvaluationResult, evaluate
from ...utils import TorchThreads
from ...utils.stats import Comparison, against_learned, compare, defined, interval_text, seed_fields
from ...utils.training import training_fields
from ..base import Table, claim, format_claims
from .models import CHAPTER, mean_train_seconds, model_entry, model_key, test_policy, train_config, train_missing
from .tasks import (HOUSE_3_1, HOUSES_3_2, LEARNED, METHODS_3_1, METHODS_3_2, METHODS_PREDICTED, METRICS, TEST_SEED,
                    SearchScale, is_learned, proxies, search_task, split)


# ---------------------------------------------------------------- testing
@TorchThreads(1)
def test_method(method: str, house_seed: int, budget: str, seed: int) -> EvaluationResult:
    """One method's model of a training seed on the house's fixed test list, every episode at once."""
    task = search_task(house_seed)
    tests = task.test_tasks(SearchScale.at(budget).tests, TEST_SEED)
    env = task.env(len(tests))
    policy = test_policy(method, house_seed, budget, seed, env)
    result = evaluate(policy, env, episodes=len(tests), seed=seed, tasks=tests, method=method, progress=False)
    env.close()
    return result


def test_summary(method: str, house_seed: int, budget: str, seed: int) -> dict:
    """A test job of the tables: `test_method`'s summary (SR, AS, MS, SPL, AR, ...)."""
    return test_method(method, house_seed, budget, seed).summary()


# ---------------------------------------------------------------- the tables
@dataclass(frozen=True)
class SearchTable(Table):
    """Table 3.1 or 3.2: its methods, houses and the dissertation's rows. One test job per (method,
    house, training seed); Table 3.1's rows hold every metric, Table 3.2's the SPL averaged over its
    houses per seed (and per house over the seeds)."""

    CHAPTER = CHAPTER

    methods: tuple[str, ...]
    houses: tuple[int, ...]

    def default_seeds(self, budget: str) -> Sequence[int]:
        s = SearchScale.at(budget)
        return s.train_seeds if len(self.houses) == 1 else s.other_house_seeds

    def _trained_keys(self) -> list[str]:
        """The models the table trains per (house, seed): the proxies its methods need, then the methods'."""
        learned = [m for m in self.methods if is_learned(m)]
        return proxies(learned) + learned

    def train(self, budget: str, seeds: Sequence[int], options=None) -> int:
        return train_missing(self.methods, self.houses, budget, seeds, options)

    def model_entries(self, budget: str, seeds: Sequence[int]) -> Iterable:
        for h in self.houses:
            for s in seeds:
                for m in self._trained_keys():
                    yield model_entry(m, h, budget, s)

    def test_jobs(self, budget: str, seeds: Sequence[int]) -> list[tuple]:
        return [(m, h, budget, s) for m in self.methods for h in self.houses for s in seeds]

    test_job = staticmethod(test_summary)

    def rows(self, budget: str, seeds: Sequence[int], results: dict[tuple, dict]) -> tuple[list[dict], dict]:
        got = lambda m, h, s: results[(m, h, budget, s)]  # noqa: E731
        scale = SearchScale.at(budget)
        rows = []
        for m in self.methods:
            row = {"method": m}
            if len(self.houses) == 1:  # SR's interval floored at the binomial spread of `tests` episodes
                for k in METRICS:
                    row |= seed_fields(k, [got(m, self.houses[0], s)[k] for s in seeds],
                                       trials=scale.tests if k in RATES else None)
            else:  # Table 3.2: per seed, the SPL averaged over the houses
                row |= seed_fields("SPL", [np.mean([got(m, h, s)["SPL"] for h in self.houses]) for s in seeds])
                row["SPL_houses"] = {str(h): round(float(np.mean([got(m, h, s)["SPL"] for s in seeds])), 4)
                                     for h in self.houses}
                row["SR"] = round(float(np.mean([got(m, h, s)["SR"] for h in self.houses for s in seeds])), 4)
            row["n_seeds"] = len(seeds)
            row["train_seconds"] = mean_train_seconds(m, self.houses, budget, seeds)
            if is_learned(m):  # did it learn: its training success over the first and last tenth (per seed, over houses)
                row |= training_fields([[model_entry(m, h, budget, s).extra for h in self.houses] for s in seeds])
            rows.append(row)
        return rows, {"houses": list(self.houses), "tests_per_house": scale.tests, "scale": dataclasses.asdict(scale)}

    def claims(self, result: Mapping) -> list[dict]:
        return (table_3_1_claims if self.NAME == "table3.1" else table_3_2_claims)(result["rows"],
                                                                                   result.get("tests_per_house"))

    def paper_trainings(self) -> Iterable[tuple[str, float]]:
        """Every shipped `paper` model of the table, the ratio of its atomic steps at `full` to those at
        `paper` (the proxies' and the learners' apart) times that of the seeds (`full` trains more of
        them for Table 3.2): the cost grows about linearly with both."""
        n_full, n_paper = self._seed_counts()
        for h in self.houses:
            for seed in self.seeds("paper"):
                for key in self._trained_keys():
                    is_proxy = split(key)[0] == "proxy"
                    full, paper = (train_config(b, seed, is_proxy, h).steps for b in ("full", "paper"))
                    yield model_key(key, h, "paper", seed)[0], full / paper * n_full / n_paper

    def _seed_counts(self) -> tuple[int, int]:
        """How many training seeds the table has at `full` and at `paper`."""
        return len(self.default_seeds("full")), len(self.seeds("paper"))

    def full_estimate(self, result: dict | None = None) -> dict:
        # the base's estimate over the `paper` models, whose ratios scale to `full`'s seeds too
        # (`paper_trainings`): so the trainings are counted at `full`'s seeds, and the basis said
        n_full, n_paper = self._seed_counts()
        full = SearchScale.at("full")
        est = super().full_estimate(result)
        return est | {"trainings": est["trainings"] * n_full // n_paper,
                      "basis": f"paper training times x the ratio of the atomic steps ({full.steps:,} per learner and "
                               f"{full.proxy_steps:,} per proxy at full), {n_full} seeds"}

    def format(self, result: dict) -> str:
        """The printed report of `reproduce table3.1 | table3.2`: ours beside the dissertation's, the claims."""
        from .. import side_by_side

        metrics = METRICS if result["table"] == "table3.1" else ("SPL",)
        intervals = [f"{r['method']}: " + ", ".join(
            f"{k} {interval_text(r.get(k), r.get(k + '_ci'), seeds=r.get(k + '_seeds'))}" for k in metrics)
            for r in result["rows"]]
        found = self.claims(result)
        effects = [f"{line}; effect {interval_text(c['effect'], c.get('effect_ci'), '{:+.3f}')}"
                   for line, c in zip(format_claims(found).splitlines(), found)]
        return "\n\n".join([str(side_by_side(result, metrics)),
                            f"Means over the training seeds {result['provenance']['seeds']} with 95% t intervals "
                            "over the seeds (fewer than three seeds: their range):\n" + "\n".join(intervals),
                            "Claims, on the 95% t intervals of the differences over the training seeds (Welch's t; "
                            "effect = a - b; a learned method not above Random: 'baseline did not learn'):\n"
                            + "\n".join(effects)])


def _diss31(method, sr, as_, ms, spl, ar):
    return {"method": method, "SR": sr, "AS": as_, "MS": ms, "SPL": spl, "AR": ar}


TABLE_3_1 = SearchTable(
    NAME="table3.1",
    DESCRIPTION="HIEM, its ablations and the baselines: object search in one relational house (SR, AS / MS, SPL, AR)",
    methods=METHODS_3_1, houses=(HOUSE_3_1,),
    DISSERTATION=(
        _diss31("Oracle", 1.00, 25.63, 25.63, 1.00, 0.79), _diss31("Random", 0.19, 188.11, 7.05, 0.03, 0.08),
        _diss31("A2C", 0.13, 93.23, 4.00, 0.03, 0.08), _diss31("DQN", 0.47, 120.74, 16.09, 0.20, 0.26),
        _diss31("OC", 0.14, 99.29, 5.14, 0.06, 0.09), _diss31("H-DQN", 0.74, 182.15, 23.62, 0.17, 0.23),
        _diss31("HIEM-proxy", 0.40, 95.08, 15.03, 0.12, 0.22), _diss31("HIEM-low", 0.99, 76.81, 25.55, 0.47, 0.56),
        _diss31("HIEM-term", 1.00, 49.42, 25.63, 0.65, 0.66), _diss31("HIEM", 1.00, 41.18, 25.63, 0.72, 0.70),
        # the dissertation's agents saw its network's predictions: its DQN, H-DQN and HIEM rows again
        _diss31("DQN-predicted", 0.47, 120.74, 16.09, 0.20, 0.26),
        _diss31("H-DQN-predicted", 0.74, 182.15, 23.62, 0.17, 0.23),
        _diss31("HIEM-predicted", 1.00, 41.18, 25.63, 0.72, 0.70)))

TABLE_3_2 = SearchTable(
    NAME="table3.2", DESCRIPTION="Average SPL over 4 other generated living rooms (Random, A2C, DQN, OC, H-DQN, HIEM)",
    methods=METHODS_3_2, houses=HOUSES_3_2,
    DISSERTATION=tuple({"method": m, "SPL": v} for m, v in (("Random", 0.03), ("A2C", 0.03), ("DQN", 0.35),
                                                            ("OC", 0.03), ("H-DQN", 0.11), ("HIEM", 0.54))))


# ---------------------------------------------------------------- claims
INTRINSIC = ("H-DQN", "HIEM-low", "HIEM-term", "HIEM")
NO_INTRINSIC = ("DQN", "OC", "A2C", "HIEM-proxy")


RATES = ("SR",)
"""the metrics that are success rates over a test list (`trials`: its length); SPL, AS, MS and AR are not"""


def _row(rows: list[dict], method: str) -> dict:
    for r in rows:
        if r["method"] == method:
            return r
    raise ValueError(f"no row for {method!r}")


def _seeds(rows: list[dict], method: str, metric: str) -> list[float]:
    return defined(_row(rows, method)[f"{metric}_seeds"])


def _gate(rows: list[dict], b: str, metric: str, trials: int | None) -> Comparison | None:
    """Where b is a learned method and the rows have a Random row: `compare` of b's metric with
    Random's (the gate of `against_learned`); else None."""
    if not is_learned(b) or not any(r["method"] == "Random" for r in rows):
        return None
    return compare(_seeds(rows, b, metric), _seeds(rows, "Random", metric), trials=trials)


def above(rows: list[dict], a: str, b: str, metric: str, trials: int | None = None, gated: bool = True) -> Comparison:
    """"a above b" on a metric (`compare`, unpaired: two methods' trainings share nothing; `trials`:
    the test episodes behind a seed's value, used for the success rates, `RATES`), gated where b is
    a learned method and the rows have a Random row: b's metric not above Random's gives "baseline
    did not learn", never "holds" (`against_learned`). `gated=False`: where b is no baseline to beat
    (the same agent on other images: what the images cost)."""
    trials = trials if metric in RATES else None
    found = compare(_seeds(rows, a, metric), _seeds(rows, b, metric), trials=trials)
    gate = _gate(rows, b, metric, trials) if gated else None
    return found if gate is None else against_learned(found, gate)


def _judged(claim_id: str, table: str, text: str, rows: list[dict], a: str, b: str, metric: str,
            trials: int | None, gated: bool = True) -> dict:
    """A claim on "a above b" (`above`) with its "effect" (mean a - mean b), the effect's 95% interval
    ("effect_ci"; None with fewer than two seeds a side) and, where gated, "baseline_vs_random" (the
    verdict on "b above Random")."""
    found = above(rows, a, b, metric, trials, gated)
    gate = _gate(rows, b, metric, trials if metric in RATES else None) if gated else None
    fields = {} if gate is None else {"baseline_vs_random": gate.verdict}
    return claim(claim_id, table, text, found.verdict, **found.fields(), **fields)


def table_3_1_claims(rows: list[dict], trials: int | None = None) -> list[dict]:
    """Section 3.4.3's claims on Table 3.1's rows, ids "table3.1/<what>/<a>/<b>" ("a above b"): HIEM's
    SPL above every other learner's (spl_above), intrinsic rewards raise the SR (intrinsic_helps),
    termination raises the SPL (termination_helps) and, where the rows on chapter 4's predicted images
    are there, what the predictions cost (predicted_costs, not gated: the same agent on other images)
    and HIEM's SPL above the others' on them too (predicted_spl_above). Each by `above` (unpaired; gated
    against a learned b that is not above Random), with "effect" and "effect_ci"; `trials`: the test episodes per seed (`tests_per_house`)."""
    def judged(what: str, a: str, b: str, metric: str, text: str, gated: bool = True) -> dict:
        return _judged(f"table3.1/{what}/{a}/{b}", "table3.1", text, rows, a, b, metric, trials, gated)

    out = [judged("spl_above", "HIEM", other, "SPL", f"HIEM's SPL above {other}'s")
           for other in LEARNED if other != "HIEM"]
    out += [judged("intrinsic_helps", a, b, "SR", f"intrinsic rewards help: {a}'s SR above {b}'s")
            for a in INTRINSIC for b in NO_INTRINSIC]
    out += [judged("termination_helps", a, b, "SPL", f"termination helps: {a}'s SPL above {b}'s")
            for a, b in (("HIEM", "HIEM-term"), ("HIEM-low", "H-DQN"))]
    if any(r["method"] in METHODS_PREDICTED for r in rows):  # the rows on chapter 4's predicted images
        out += [judged("predicted_costs", split(m)[0], m, "SPL", f"predicted images cost {split(m)[0]} SPL: on "
                       f"ground truth above {m}", gated=False) for m in METHODS_PREDICTED]
        out += [judged("predicted_spl_above", "HIEM-predicted", other, "SPL",
                       f"on predicted images too, HIEM's SPL above {split(other)[0]}'s")
                for other in ("DQN-predicted", "H-DQN-predicted")]
    return out


def table_3_2_claims(rows: list[dict], trials: int | None = None) -> list[dict]:
    """Table 3.2's claims, ids "table3.2/spl_above/HIEM/<other>": HIEM's average SPL above every other
    method's (`above`: gated against a learned method not above Random; SPL, so `trials` unused)."""
    return [_judged(f"table3.2/spl_above/HIEM/{other}", "table3.2", f"HIEM's average SPL above {other}'s", rows,
                    "HIEM", other, "SPL", trials) for other in METHODS_3_2 if other != "HIEM"]
