"""Tables 5.5 and 5.6: every (method, training seed) tested on the same fixed tasks of each cell, our
rows (means over the seeds with 95% intervals; Table 5.5 as the improvement over the same seed's
Random), the dissertation's, and its claims judged on the per-seed differences."""
from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from ...agents import grg_search as grg_agent
from ...evaluation import evaluate, spl, success_rate
from ...utils import TorchThreads
from ...utils.stats import NOT_SEPARATED, bootstrap_ci, interval_text, seed_fields, verdict
from .. import side_by_side
from ..base import Table, claim, format_claims
from .methods import HIERARCHICAL, METHODS_5_5, METHODS_5_6
from .models import CHAPTER, learned, model_entry, model_name, policy_on, train_missing
from .tasks import SETTINGS, TEST_EPSILON, RoomScale, fixed_tests


@TorchThreads(1)
def test_cell(method: str, setting: str, cell: tuple[str, str], budget: str, seed: int) -> dict:
    """A method's model of a training seed on one test cell's fixed tasks: {"SR", "SPL", "episodes"}."""
    spec = SETTINGS[setting]["cells"][cell]
    task, tests = fixed_tests(spec, budget)
    actor = policy_on(method, setting, spec, budget, seed)
    if method in HIERARCHICAL:
        records = grg_agent.evaluate_grg_search(actor, tests, seed=seed, epsilon=TEST_EPSILON)
    else:
        env = task.env(len(tests))
        records = evaluate(actor, env, len(tests), seed=seed, tasks=tests, progress=False).records
        env.close()
    return {"SR": success_rate(records), "SPL": spl(records), "episodes": len(records)}


test_cell.__test__ = False  # a test run, not a pytest test


@dataclass(frozen=True)
class GRGSearchTable(Table):
    """Table 5.5 (rooms: improvement over Random) or 5.6 (a house, and several): methods, settings."""

    CHAPTER = CHAPTER

    methods: tuple[str, ...]
    """the table's methods, Random among them"""
    settings: tuple[str, ...]
    """its settings (`SETTINGS`), each trained on its training task and tested on its cells"""
    gains: bool = False
    """the rows give each method's improvement over the same seed's Random (Table 5.5) beside SR and SPL"""

    test_job = staticmethod(test_cell)

    def default_seeds(self, budget: str) -> Sequence[int]:
        return RoomScale.at(budget).train_seeds

    def train(self, budget: str, seeds: Sequence[int], options=None) -> int:
        return train_missing(self.methods, self.settings, budget, seeds, options)

    def model_entries(self, budget: str, seeds: Sequence[int]) -> Iterable:
        return (model_entry(m, st, budget, s) for st in self.settings for s in seeds for m in learned(self.methods))

    def test_jobs(self, budget: str, seeds: Sequence[int]) -> list[tuple]:
        return [(m, st, cell, budget, s) for st in self.settings for cell in SETTINGS[st]["cells"]
                for m in self.methods for s in seeds]

    def rows(self, budget: str, seeds: Sequence[int], results: dict[tuple, dict]) -> tuple[list[dict], dict]:
        rows = []
        for st in self.settings:
            for cell in SETTINGS[st]["cells"]:
                per_seed = {m: [results[(m, st, cell, budget, s)] for s in seeds] for m in self.methods}
                for m in self.methods:
                    row = {"method": m, "scenario": cell[0], "split": cell[1], "setting": st}
                    for k in ("SR", "SPL"):
                        row |= seed_fields(k, [r[k] for r in per_seed[m]])
                        if self.gains and m != "Random":  # the improvement over Random, per seed
                            row |= seed_fields(f"{k}_gain", [r[k] - rnd[k] for r, rnd in zip(per_seed[m],
                                                                                               per_seed["Random"])])
                    row["n_seeds"], row["episodes"] = len(seeds), per_seed[m][0]["episodes"]
                    rows.append(row)
        return rows, {"scale": dataclasses.asdict(RoomScale.at(budget)), "claims": self.claims({"rows": rows})}

    def claims(self, result: Mapping) -> list[dict]:
        return CLAIMS[self.NAME](self.NAME, result["rows"])

    def paper_trainings(self) -> Iterable[tuple[str, float]]:
        """Every paper model of the table, its ratio the full budget's training length over paper's (atomic
        steps of the low level and the flat methods, episodes of HRL and HRL-GRG) times the full budget's
        seeds over paper's: the full budget trains each model of more seeds."""
        paper, full = RoomScale.at("paper"), RoomScale.at("full")
        per_seed = len(full.train_seeds) / len(self.seeds("paper"))
        for st in self.settings:
            for seed in self.seeds("paper"):
                for m in learned(self.methods):
                    field = "low_steps" if m == "low" else "hier_episodes" if m in HIERARCHICAL else "flat_steps"
                    yield model_name(m, st, seed), getattr(full, field) / getattr(paper, field) * per_seed

    def full_estimate(self, result: dict | None = None) -> dict:
        """The base's estimate (each paper model's time times `paper_trainings`' ratio), with the trainings
        counted at the full budget's seeds and the basis of the estimate: the step's cost does not grow
        with the number of rooms, so this is an estimate."""
        # the base's, plus what differs here: the full budget trains more seeds than paper, and says its basis
        full = RoomScale.at("full")
        n_full, n_paper = len(full.train_seeds), len(self.seeds("paper"))
        est = super().full_estimate(result)
        return est | {"trainings": est["trainings"] * n_full // n_paper,
                      "basis": f"paper training times x the ratio of the training lengths ({full.low_steps:,} "
                               f"low-level and {full.flat_steps:,} flat atomic steps, {full.hier_episodes:,} "
                               f"hierarchical episodes at full), {n_full} seeds"}

    def format(self, result: dict) -> str:
        metrics = ("SR_gain", "SPL_gain") if self.gains else ("SR", "SPL")
        lines = [f"{r['method']:<13} {r['scenario']:<16} {r['split']:<13} "
                 + "  ".join(f"{k} {interval_text(r.get(k), r.get(k + '_ci'))}" for k in metrics)
                 for r in result["rows"]
                 if r.get(metrics[0]) is not None]
        return "\n\n".join([str(side_by_side(result, metrics)),
                            f"Means over the training seeds {result['provenance']['seeds']} with 95% intervals:\n"
                            + "\n".join(lines), "Claims:\n" + format_claims(self.claims(result), table=False)])


# ---------------------------------------------------------------- the claims
def _row(rows: list[dict], method: str, scenario: str, split: str) -> dict:
    for r in rows:
        if (r["method"], r["scenario"], r["split"]) == (method, scenario, split):
            return r
    raise ValueError(f"no row for {method!r} in {scenario} / {split}")


def _paired(a: dict, b: dict, key: str, c: dict | None = None, d: dict | None = None) -> list[float]:
    """Per-seed a - b (or (a - b) - (c - d)) of a metric, over the seeds defined in all of them."""
    rows = [x for x in (a, b, c, d) if x is not None]
    values = zip(*(r[f"{key}_seeds"] for r in rows))
    out = []
    for v in values:
        if None not in v:
            out.append(v[0] - v[1] if len(v) == 2 else (v[0] - v[1]) - (v[2] - v[3]))
    return out


def positive(diffs: list[float]) -> str:
    """"the difference is above 0", from its 95% bootstrap interval over the seeds."""
    return verdict(bootstrap_ci(diffs), (0.0, 0.0)) if diffs else NOT_SEPARATED


def id_part(*names: str) -> str:
    """A claim id's part from the rows' words: "seen rooms" -> "seen_rooms", "SCENE PRIORS" -> "SCENE_PRIORS"."""
    return "/".join(n.replace(" ", "_") for n in names)


def _claims_5_5(table: str, rows: list[dict]) -> list[dict]:
    """Table 5.5: HRL-GRG's improvement over Random against SCENE PRIORS', per cell and on unseen goals."""
    out = []
    for scenario in ("seen rooms", "unseen rooms"):
        for split in ("seen goals", "unseen goals"):
            ours, theirs = _row(rows, "HRL-GRG", scenario, split), _row(rows, "SCENE PRIORS", scenario, split)
            for k in ("SR", "SPL"):
                out.append(claim(f"{table}/{k.lower()}_gain_above/HRL-GRG/SCENE_PRIORS/{id_part(scenario, split)}",
                                 table, f"{scenario}, {split}: HRL-GRG improves {k} over Random more than SCENE PRIORS",
                                 positive(_paired(ours, theirs, k))))
        cell = {(m, sp): _row(rows, m, scenario, sp) for m in ("HRL-GRG", "SCENE PRIORS")
                for sp in ("seen goals", "unseen goals")}
        gap = _paired(cell["HRL-GRG", "unseen goals"], cell["SCENE PRIORS", "unseen goals"], "SR",
                      cell["HRL-GRG", "seen goals"], cell["SCENE PRIORS", "seen goals"])
        out.append(claim(f"{table}/unseen_sr_lead_larger/HRL-GRG/SCENE_PRIORS/{id_part(scenario)}", table,
                         f"{scenario}: HRL-GRG's SR lead over SCENE PRIORS is larger on unseen goals than on seen",
                         positive(gap)))
        drop = _paired(cell["SCENE PRIORS", "seen goals"], cell["SCENE PRIORS", "unseen goals"], "SR")
        out.append(claim(f"{table}/sr_drops_unseen/SCENE_PRIORS/{id_part(scenario)}", table,
                         f"{scenario}: SCENE PRIORS' SR drops from seen to unseen goals", positive(drop)))
    return out


def _claims_5_6(table: str, rows: list[dict]) -> list[dict]:
    """Table 5.6: HRL-GRG's SR above every other method's where the goals or houses are unseen, and the
    learned baselines' drop from seen to unseen goals in the single house."""
    out = []
    for scenario, split in (("single house", "unseen goals"), ("multiple houses", "unseen houses")):
        ours = _row(rows, "HRL-GRG", scenario, split)
        for other in [m for m in METHODS_5_6 if m != "HRL-GRG"]:
            out.append(claim(f"{table}/sr_above/HRL-GRG/{id_part(other, scenario, split)}", table,
                             f"{scenario}, {split}: HRL-GRG's SR above {other}'s",
                             positive(_paired(ours, _row(rows, other, scenario, split), "SR"))))
    for m in ("DQN", "A2C", "HRL"):
        drop = _paired(_row(rows, m, "single house", "seen goals"), _row(rows, m, "single house", "unseen goals"), "SR")
        out.append(claim(f"{table}/sr_drops_unseen/{id_part(m)}/single_house", table,
                         f"single house: {m}'s SR drops from seen to unseen goals", positive(drop)))
    return out


CLAIMS = {"table5.5": _claims_5_5, "table5.6": _claims_5_6}


# ---------------------------------------------------------------- the tables
def _diss(method, scenario, split, **values):
    return {"method": method, "scenario": scenario, "split": split, **values}


TABLE_5_5 = GRGSearchTable(
    "table5.5", "HRL-GRG and SCENE PRIORS in single rooms: improvement over Random in SR and SPL, seen / unseen rooms "
                "x seen / unseen goals",
    tuple(_diss(m, sc, sp, SR_gain=g[0], SPL_gain=g[1]) for m, gains in (
        ("SCENE PRIORS", ((0.25, 0.16), (0.08, 0.07), (0.18, 0.11), (0.12, 0.06))),
        ("HRL-GRG", ((0.37, 0.24), (0.33, 0.23), (0.33, 0.21), (0.38, 0.23))))
        for (sc, sp), g in zip(SETTINGS["rooms"]["cells"], gains)),
    methods=METHODS_5_5, settings=("rooms",), gains=True)

TABLE_5_6 = GRGSearchTable(
    "table5.6", "Every method in one house (seen / unseen goals) and in several (seen / unseen houses): SR and SPL",
    tuple(_diss(m, sc, sp, SR=v[0], SPL=v[1]) for m, values in (
        ("Random", ((0.20, 0.05), (0.23, 0.04), (0.39, 0.03), (0.60, 0.05))),
        ("DQN", ((0.58, 0.27), (0.18, 0.05), (0.42, 0.06), (0.39, 0.04))),
        ("A2C", ((0.53, 0.18), (0.27, 0.09), (0.48, 0.03), (0.47, 0.03))),  # the dissertation's A3C
        ("HRL", ((0.77, 0.15), (0.05, 0.00), (0.43, 0.05), (0.28, 0.02))),
        ("HRL-GRG", ((0.88, 0.33), (0.79, 0.21), (0.76, 0.20), (0.62, 0.10))))
        for (sc, sp), v in zip([*SETTINGS["house"]["cells"], *SETTINGS["houses"]["cells"]], values)),
    methods=METHODS_5_6, settings=("house", "houses"))
