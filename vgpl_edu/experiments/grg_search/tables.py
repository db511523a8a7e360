"""Tables 5.5 and 5.6: every (method, training seed) tested on the same fixed tasks of each cell, our
rows (means over the seeds with 95% t intervals over the seeds, `utils.stats`; Table 5.5 also as the
improvement over the same seed's Random), the dissertation's, and its claims judged on the rows'
per-seed values (`utils.stats.compare`: unpaired between two methods, paired where the same models
are tested twice, on seen and on unseen goals). A claim against a learned baseline (SCENE PRIORS,
DQN, A2C, HRL) holds only where that baseline's score in the cell is above Random's
(`utils.stats.against_learned`: else "baseline did not learn")."""
from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from ...agents import grg_search as grg_agent
from ...evaluation import evaluate, spl, success_rate
from ...utils import TorchThreads
from ...utils.stats import Comparison, against_learned, compare, defined, interval_text, seed_fields
from ...utils.training import training_fields
from .. import side_by_side, sweeps
from ..base import Table, claim, format_claims
from .methods import HIERARCHICAL, METHODS_5_5, METHODS_5_6
from .models import (CHAPTER, EQUAL_BUDGET, SWEEP, chosen_params, env_steps, hierarchical_bound, learned,
                     model_entry, model_name, policy_on, sweep_entry, sweep_results, train_missing)
from .tasks import HOUSE_SEEDS, SETTINGS, TEST_EPSILON, RoomScale, fixed_tests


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
    seed_count: int | None = None
    """train only the first this many of `RoomScale.train_seeds` (None: all of them; Table 5.6: `HOUSE_SEEDS`)"""

    test_job = staticmethod(test_cell)

    def default_seeds(self, budget: str) -> Sequence[int]:
        return RoomScale.at(budget).train_seeds[:self.seed_count]

    def train(self, budget: str, seeds: Sequence[int], options=None) -> int:
        return train_missing(self.methods, self.settings, budget, seeds, options)

    def model_entries(self, budget: str, seeds: Sequence[int]) -> Iterable:
        yield from (sweep_entry(m, st, budget, i) for st in self.settings if st in EQUAL_BUDGET
                    for m in learned(self.methods) if m in SWEEP for i in range(len(SWEEP[m])))
        yield from (model_entry(m, st, budget, s) for st in self.settings for s in seeds for m in learned(self.methods))

    def sweeps(self, budget: str) -> list[dict]:
        """Every sweep run of the table's flat baselines (`models.sweep_results`), with the choice marked."""
        out = []
        for st in self.settings:
            for m in (m for m in learned(self.methods) if st in EQUAL_BUDGET and m in SWEEP):
                out += sweeps.mark_chosen(sweep_results(m, st, budget), chosen_params(m, st, budget))
        return out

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
                    episodes = min(r["episodes"] for r in per_seed[m])
                    for k in ("SR", "SPL"):  # SR: a success rate over the cell's `episodes` tests per seed
                        row |= seed_fields(k, [r[k] for r in per_seed[m]], trials=episodes if k == "SR" else None)
                        if self.gains and m != "Random":  # the improvement over Random, per seed
                            row |= seed_fields(f"{k}_gain", [r[k] - rnd[k] for r, rnd in zip(per_seed[m],
                                                                                               per_seed["Random"])])
                    row["n_seeds"], row["episodes"] = len(seeds), episodes
                    if m in learned(self.methods):  # did it learn: its training success, first and last tenth
                        row |= training_fields([model_entry(m, st, budget, s).extra for s in seeds])
                        steps = [env_steps(m, st, budget, s) for s in seeds]  # pre-training included
                        row["total_env_steps_seeds"] = steps
                        row["total_env_steps"] = None if None in steps else int(max(steps))
                    rows.append(row)
        return rows, {"scale": dataclasses.asdict(RoomScale.at(budget)), "claims": self.claims({"rows": rows}),
                      "sweeps": self.sweeps(budget), "equal_budget": [st for st in self.settings if st in EQUAL_BUDGET]}

    def claims(self, result: Mapping) -> list[dict]:
        return CLAIMS[self.NAME](self.NAME, result["rows"])

    def lead(self, result: Mapping) -> str:
        """What the table shows where the dissertation makes its point, in a sentence printed from the rows:
        Table 5.5's improvements over Random in unseen rooms on unseen goals, Table 5.6's SR on the unseen goals
        of the single house and in the unseen houses; each learned method's training success over the last tenth
        of its training beside it (did it learn at this budget)."""
        rows = result["rows"]

        def value(r: dict, k: str) -> str:
            return interval_text(r.get(k), r.get(f"{k}_ci"), seeds=r.get(f"{k}_seeds"))

        def trained(r: dict) -> str:
            last = r.get("train_SR_last")
            return "" if last is None else f" (its training success over the last tenth: {last:.2f})"

        if self.gains:
            cell = ("unseen rooms", "unseen goals")
            ours, theirs, rnd = (_row(rows, m, *cell) for m in ("HRL-GRG", "SCENE PRIORS", "Random"))
            return (f"In {cell[0]}, on {cell[1]}: HRL-GRG improves SR over Random by {value(ours, 'SR_gain')}"
                    f"{trained(ours)}, SCENE PRIORS by {value(theirs, 'SR_gain')}{trained(theirs)}; Random's SR there "
                    f"is {value(rnd, 'SR')} (budget {result['provenance']['budget']}).")
        parts = []
        for cell in (("single house", "unseen goals"), ("multiple houses", "unseen houses")):
            best = max((m for m in METHODS_5_6 if m != "HRL-GRG"), key=lambda m: _row(rows, m, *cell)["SR"])
            ours, other = _row(rows, "HRL-GRG", *cell), _row(rows, best, *cell)
            parts.append(f"{cell[0]}, {cell[1]}: HRL-GRG's SR {value(ours, 'SR')}{trained(ours)}, the best other "
                         f"method's ({best}) {value(other, 'SR')}{trained(other)}")
        return "; ".join(parts) + f" (budget {result['provenance']['budget']})."

    def paper_trainings(self) -> Iterable[tuple[str, float]]:
        """Every paper model of the table, its ratio the full budget's training length over paper's (atomic
        steps of the low level and the flat methods, episodes of HRL and HRL-GRG) times the full budget's
        seeds over paper's: the full budget trains each model of more seeds."""
        paper, full = RoomScale.at("paper"), RoomScale.at("full")
        per_seed = len(full.train_seeds) / len(self.seeds("paper"))
        for st in self.settings:
            for seed in self.seeds("paper"):
                for m in learned(self.methods):
                    if m not in HIERARCHICAL and m != "low" and st in EQUAL_BUDGET:  # the hierarchical methods' bound
                        ratio = hierarchical_bound(st, "full") / hierarchical_bound(st, "paper")
                    else:
                        field = "low_steps" if m == "low" else "hier_episodes" if m in HIERARCHICAL else "flat_steps"
                        ratio = getattr(full, field) / getattr(paper, field)
                    yield model_name(m, st, seed), ratio * per_seed

    def full_estimate(self, result: dict | None = None) -> dict:
        """The base's estimate (each paper model's time times `paper_trainings`' ratio), with the trainings
        counted at the full budget's seeds and the basis of the estimate: the step's cost does not grow
        with the number of rooms, so this is an estimate."""
        # the base's, plus what differs here: the full budget trains more seeds than paper, and says its basis
        full = RoomScale.at("full")
        n_full, n_paper = len(full.train_seeds), len(self.seeds("paper"))
        est = super().full_estimate(result)
        equal = [st for st in self.settings if st in EQUAL_BUDGET]
        flat = ("the flat baselines at HRL-GRG's bound, " + ", ".join(
            f"{hierarchical_bound(st, 'full'):,} atomic steps in {st}" for st in equal)
            + " (the sweep's runs not counted)") if equal else f"{full.flat_steps:,} flat atomic steps"
        return est | {"trainings": est["trainings"] * n_full // n_paper,
                      "basis": f"paper training times x the ratio of the training lengths ({full.low_steps:,} "
                               f"low-level atomic steps, {flat}, {full.hier_episodes:,} hierarchical episodes at "
                               f"full), {n_full} seeds"}

    def format(self, result: dict) -> str:
        metrics = ("SR_gain", "SPL_gain") if self.gains else ("SR", "SPL")
        lines = [f"{r['method']:<13} {r['scenario']:<16} {r['split']:<13} "
                 + "  ".join(f"{k} {interval_text(r.get(k), r.get(k + '_ci'), seeds=r.get(k + '_seeds'))}"
                             for k in metrics)
                 for r in result["rows"]
                 if r.get(metrics[0]) is not None]
        parts = [str(side_by_side(result, metrics)),
                 f"Means over the training seeds {result['provenance']['seeds']} with 95% t intervals "
                 f"over the seeds (fewer than 3 seeds: their range):\n" + "\n".join(lines)]
        parts += [text for text in (budget_text(result), sweep_text(result)) if text]
        return "\n\n".join(parts + ["Claims:\n" + format_claims(self.claims(result), table=False)])


def budget_text(result: Mapping) -> str:
    """Each learned method's training budget per setting, in atomic env steps with its pre-training (the
    rows' `total_env_steps`: the most over the seeds), and whether every baseline's fewest over its seeds was
    at least HRL-GRG's most; "" where the rows do not record it (models trained before it was)."""
    lines = []
    for setting in dict.fromkeys(r["setting"] for r in result["rows"]):
        steps = {r["method"]: r["total_env_steps_seeds"] for r in result["rows"]
                 if r["setting"] == setting and r.get("total_env_steps_seeds")}
        if not steps or any(None in v for v in steps.values()):
            continue
        ours = max(steps.get("HRL-GRG", [0]))
        line = f"  {setting}: " + "; ".join(f"{m} {max(v):,}" + (f" (its seeds {min(v):,} to {max(v):,})"
                                                                  if min(v) != max(v) else "")
                                            for m, v in steps.items())
        short = [m for m, v in steps.items() if m != "HRL-GRG" and min(v) < ours]
        lines.append(line + (f"; every baseline's seeds at least HRL-GRG's most, {ours:,}" if not short else
                             f"; below HRL-GRG's most, {ours:,}: {', '.join(short)} (an unequal budget)"))
    return ("Training budgets, atomic env steps with the pre-training (the low level's for HRL and HRL-GRG):\n"
            + "\n".join(lines)) if lines else ""


def sweep_text(result: Mapping) -> str:
    """The flat baselines' sweep (`models.SWEEP`), as `experiments.sweeps.sweep_text` prints it; "" where the
    table had none."""
    return sweeps.sweep_text(result.get("sweeps") or [])


# ---------------------------------------------------------------- the claims
def _row(rows: list[dict], method: str, scenario: str, split: str) -> dict:
    for r in rows:
        if (r["method"], r["scenario"], r["split"]) == (method, scenario, split):
            return r
    raise ValueError(f"no row for {method!r} in {scenario} / {split}")


def _seeds(row: dict, key: str) -> list[float]:
    """A row's defined per-seed values of a metric (`utils.stats.defined`)."""
    return defined(row[f"{key}_seeds"])


def _trials(key: str, *rows: dict) -> int | None:
    """The test episodes behind each seed's value where `key` is a success rate (SR): the rows' fewest
    `episodes`; None for SPL (not a rate over episodes)."""
    if key != "SR":
        return None
    found = [r["episodes"] for r in rows if r.get("episodes")]
    return min(found) if found else None


def _unseen_minus_seen(seen: dict, unseen: dict, key: str) -> list[float]:
    """Per seed, a method's unseen minus seen value of a metric (the same models tested twice), over
    the seeds defined in both."""
    return [u - s for s, u in zip(seen[f"{key}_seeds"], unseen[f"{key}_seeds"]) if s is not None and u is not None]


def above_random(method_row: dict, random_row: dict, key: str) -> Comparison:
    """Did a learned method's row score above the same cell's Random (`compare`, unpaired)? Its verdict
    gates every claim against that method (`utils.stats.against_learned`)."""
    return compare(_seeds(method_row, key), _seeds(random_row, key), trials=_trials(key, method_row, random_row))


def above(a: dict, b: dict, key: str, random_row: dict | None = None) -> Comparison:
    """Row `a`'s metric above row `b`'s (two methods: `compare`, unpaired); with `random_row` (b is a
    learned baseline) gated on b above Random (`above_random`, `against_learned`)."""
    comparison = compare(_seeds(a, key), _seeds(b, key), trials=_trials(key, a, b))
    return comparison if random_row is None else against_learned(comparison, above_random(b, random_row, key))


def drops(seen: dict, unseen: dict, random_seen: dict, key: str = "SR") -> Comparison:
    """A learned method's metric drops from seen to unseen goals: the same models tested twice
    (`compare`, paired), gated on its seen-goals score above Random's there (a method that did not
    learn the seen goals has nothing to lose on the unseen ones)."""
    pairs = [(s, u) for s, u in zip(seen[f"{key}_seeds"], unseen[f"{key}_seeds"]) if s is not None and u is not None]
    comparison = compare([s for s, _ in pairs], [u for _, u in pairs], paired=True, trials=_trials(key, seen, unseen))
    return against_learned(comparison, above_random(seen, random_seen, key))


def _claim(claim_id: str, table: str, text: str, comparison: Comparison) -> dict:
    return claim(claim_id, table, text, comparison.verdict, **comparison.fields())


def id_part(*names: str) -> str:
    """A claim id's part from the rows' words: "seen rooms" -> "seen_rooms", "SCENE PRIORS" -> "SCENE_PRIORS"."""
    return "/".join(n.replace(" ", "_") for n in names)


def _claims_5_5(table: str, rows: list[dict]) -> list[dict]:
    """Table 5.5: HRL-GRG's improvement over Random against SCENE PRIORS', per cell and on unseen goals.
    Both improve over the same seed's Random, so "improves more" is HRL-GRG's value above SCENE PRIORS'
    (`above`: the effect is the difference of the improvements), gated on SCENE PRIORS above Random."""
    out = []
    for scenario in ("seen rooms", "unseen rooms"):
        cell = {(m, sp): _row(rows, m, scenario, sp) for m in ("Random", "HRL-GRG", "SCENE PRIORS")
                for sp in ("seen goals", "unseen goals")}
        for split in ("seen goals", "unseen goals"):
            ours, theirs, random = (cell[m, split] for m in ("HRL-GRG", "SCENE PRIORS", "Random"))
            for k in ("SR", "SPL"):
                text = f"{scenario}, {split}: HRL-GRG improves {k} over Random more than SCENE PRIORS"
                out.append(_claim(f"{table}/{k.lower()}_gain_above/HRL-GRG/SCENE_PRIORS/{id_part(scenario, split)}",
                                  table, text, above(ours, theirs, k, random)))
        # the lead on unseen goals minus the lead on seen = HRL-GRG's unseen-minus-seen SR minus SCENE
        # PRIORS' (per seed within a method: the same models), the two methods compared unpaired; gated
        # on SCENE PRIORS above Random on the seen goals it trained on
        ours = _unseen_minus_seen(cell["HRL-GRG", "seen goals"], cell["HRL-GRG", "unseen goals"], "SR")
        theirs = _unseen_minus_seen(cell["SCENE PRIORS", "seen goals"], cell["SCENE PRIORS", "unseen goals"], "SR")
        gap = against_learned(compare(ours, theirs),
                              above_random(cell["SCENE PRIORS", "seen goals"], cell["Random", "seen goals"], "SR"))
        out.append(_claim(f"{table}/unseen_sr_lead_larger/HRL-GRG/SCENE_PRIORS/{id_part(scenario)}", table,
                          f"{scenario}: HRL-GRG's SR lead over SCENE PRIORS is larger on unseen goals than on seen",
                          gap))
        out.append(_claim(f"{table}/sr_drops_unseen/SCENE_PRIORS/{id_part(scenario)}", table,
                          f"{scenario}: SCENE PRIORS' SR drops from seen to unseen goals",
                          drops(cell["SCENE PRIORS", "seen goals"], cell["SCENE PRIORS", "unseen goals"],
                                cell["Random", "seen goals"])))
    return out


def _claims_5_6(table: str, rows: list[dict]) -> list[dict]:
    """Table 5.6: HRL-GRG's SR above every other method's where the goals or houses are unseen (against a
    learned method: gated on its SR above Random's there), and the learned baselines' drop from seen to
    unseen goals in the single house (paired; gated on their seen-goals SR above Random's)."""
    out = []
    for scenario, split in (("single house", "unseen goals"), ("multiple houses", "unseen houses")):
        ours, random = _row(rows, "HRL-GRG", scenario, split), _row(rows, "Random", scenario, split)
        for other in [m for m in METHODS_5_6 if m != "HRL-GRG"]:
            theirs = _row(rows, other, scenario, split)
            out.append(_claim(f"{table}/sr_above/HRL-GRG/{id_part(other, scenario, split)}", table,
                              f"{scenario}, {split}: HRL-GRG's SR above {other}'s",
                              above(ours, theirs, "SR", None if other == "Random" else random)))
    for m in ("DQN", "A2C", "HRL"):
        seen, unseen = (_row(rows, m, "single house", sp) for sp in ("seen goals", "unseen goals"))
        out.append(_claim(f"{table}/sr_drops_unseen/{id_part(m)}/single_house", table,
                          f"single house: {m}'s SR drops from seen to unseen goals",
                          drops(seen, unseen, _row(rows, "Random", "single house", "seen goals"))))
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
    methods=METHODS_5_6, settings=("house", "houses"), seed_count=HOUSE_SEEDS)
