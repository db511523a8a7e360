"""Figure 5.6, what HRL-GRG's GRG learned (its strong edges against the generator's placement
relations), and the random-walk check of Random's SR in Table 5.6 (`random_walk_table`)."""
from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ...graphs.grg import GoalsRelationalGraph
from ...utils.stats import compare, defined, interval_text, seed_fields
from ...utils.validity import source_hash
from ...world import generate
from ...world.catalog import CATALOG, CATEGORY_NAMES, label_of
from ...world.lattice import goal_poses
from ..base import Table, claim, format_claims
from .models import CHAPTER, learned, model_entry, train_missing
from .tasks import HOUSE_SEEDS, SETTINGS, RoomScale, fixed_tests

STRONG = 0.5  # Figure 5.6 draws the edges with weight >= 0.5
FIGURE_MODELS = (("HRL-GRG",), ("houses",))
"""the methods and settings whose models Figure 5.6 reads: HRL-GRG in Table 5.6's training houses"""


def true_relations() -> set[frozenset]:
    """The generator's placement relations (`world.generate.RELATIONS`) as unordered category pairs."""
    return {frozenset((dependent, anchor)) for dependent, (anchor, _) in generate.RELATIONS.items()}


def same_room_pairs() -> set[frozenset]:
    """The category pairs that can stand in one room: they share a room type in the catalog
    (`Category.rooms`). Every placement relation is one of them; most of them are not relations."""
    return {frozenset((a.name, b.name)) for i, a in enumerate(CATALOG) for b in CATALOG[i + 1:]
            if set(a.rooms) & set(b.rooms)}


def chances() -> tuple[float, float]:
    """The shares of all category pairs that are true relations and that can stand in one room: what a
    GRG's strong edges would reach by chance."""
    K = len(CATEGORY_NAMES)
    pairs = K * (K - 1) / 2
    return len(true_relations()) / pairs, len(same_room_pairs()) / pairs


def strong_edges(grg: GoalsRelationalGraph, threshold: float = STRONG) -> list[tuple[str, str, float]]:
    """The learned edges i -> j (two categories, i != j) with w_ij >= threshold, strongest first."""
    w, K = grg.weights(), len(CATEGORY_NAMES)
    edges = [(CATEGORY_NAMES[i], CATEGORY_NAMES[j], round(float(w[i, j]), 3)) for i in range(K) for j in range(K)
             if i != j and w[i, j] >= threshold]
    return sorted(edges, key=lambda e: -e[2])


def compare_relations(edges, relations) -> dict[str, list[tuple[str, str]]]:
    """Learned edges (a, b, w) against true relations (pairs), both taken as unordered pairs:
    `found` (learned and true), `spurious` (learned, not true) and `missed` (true, not learned),
    each sorted, a pair written in alphabetical order."""
    learned_pairs = {frozenset(e[:2]) for e in edges}
    truth = {frozenset(p) for p in relations}
    as_list = lambda pairs: sorted(tuple(sorted(p)) for p in pairs)  # noqa: E731
    return {"found": as_list(learned_pairs & truth), "spurious": as_list(learned_pairs - truth),
            "missed": as_list(truth - learned_pairs)}


def _share(edges, pairs: set[frozenset]) -> float | None:
    return sum(frozenset(e[:2]) in pairs for e in edges) / len(edges) if edges else None


@dataclass(frozen=True)
class Figure56(Table):
    """Figure 5.6: the object relations HRL-GRG's GRG learned in the training houses (Table 5.6's
    multiple houses), beside the relations the generator placed objects by. Two shares of the
    strong edges, each against chance (its share of all category pairs): true placement relations,
    and pairs that can stand in one room (a weaker relation a house search can also use). It tests
    nothing: its row reads the trained GRGs (no test jobs)."""

    CHAPTER = CHAPTER

    def default_seeds(self, budget: str) -> Sequence[int]:
        return RoomScale.at(budget).train_seeds[:HOUSE_SEEDS]  # Table 5.6's models

    def train(self, budget: str, seeds: Sequence[int], options=None) -> int:
        return train_missing(*FIGURE_MODELS, budget, seeds, options)

    def model_entries(self, budget: str, seeds: Sequence[int]) -> Iterable:
        methods, settings = FIGURE_MODELS
        return (model_entry(m, st, budget, s) for st in settings for s in seeds for m in learned(methods))

    def test_jobs(self, budget: str, seeds: Sequence[int]) -> list[tuple]:
        return []

    def rows(self, budget: str, seeds: Sequence[int], results: dict[tuple, dict]) -> tuple[list[dict], dict]:
        truth, rooms = true_relations(), same_room_pairs()
        per_seed = {}
        for s in seeds:
            grg = GoalsRelationalGraph.from_state_dict(model_entry("HRL-GRG", "houses", budget, s).extra["grg"])
            per_seed[str(s)] = strong_edges(grg)
        chance, room_chance = chances()
        shares = [_share(per_seed[str(s)], truth) for s in seeds]
        room_shares = [_share(per_seed[str(s)], rooms) for s in seeds]
        row = {"method": "HRL-GRG", "setting": "houses", "chance": round(chance, 4), "room_chance": round(room_chance, 4),
               "strong_edges": [len(per_seed[str(s)]) for s in seeds]}
        row |= seed_fields("true_share", shares) | seed_fields("room_share", room_shares)
        return [row], {"edges": per_seed, "relations": sorted(sorted(p) for p in truth),
                       "claims": self.claims({"rows": [row]})}

    def claims(self, result: Mapping) -> list[dict]:
        """The strong edges' shares above chance, from the row's per-seed shares: Student's t of the
        seeds' shares minus chance (`compare`, paired with the constant). The shares are read from
        the trained GRGs, not from test episodes, so no binomial floor (`trials`) applies: the
        training seeds are the only sample."""
        row = result["rows"][0]
        chance, room_chance = chances()

        def above(share: str, chance_share: float) -> dict:
            values = defined(row[f"{share}_seeds"])
            c = compare(values, [chance_share] * len(values), paired=True)
            return c.as_dict()

        return [claim(f"{self.NAME}/true_share_above_chance/HRL-GRG", self.NAME,
                      f"the GRG's strong edges (w >= {STRONG}) are true relations more often than chance ({chance:.3f})",
                      **above("true_share", chance)),
                claim(f"{self.NAME}/room_share_above_chance/HRL-GRG", self.NAME,
                      f"the GRG's strong edges join categories that share a room type more often than chance "
                      f"({room_chance:.3f})", **above("room_share", room_chance))]

    def paper_trainings(self) -> Iterable[tuple[str, float]]:
        raise ValueError(f"{self.NAME} trains no model of its own: its HRL-GRG models are Table 5.6's "
                         f"(`reproduce table5.6 --budget full --estimate`)")

    def format(self, result: dict, claims: bool = True) -> str:
        """The shares of the strong edges with their intervals, the claims (where `claims`) and each seed's
        strongest edges."""
        row = result["rows"][0]
        text = lambda k: interval_text(row[k], row[f"{k}_ci"], seeds=row.get(f"{k}_seeds"))  # noqa: E731
        lines = [f"true share of the strong edges {text('true_share')} "
                 f"(chance {row['chance']:.3f}), strong edges per seed {row['strong_edges']}"]
        lines.append(f"same-room share {text('room_share')} "
                     f"(chance {row['room_chance']:.3f})")
        if claims:
            lines.append(format_claims(self.claims(result), table=False))
        for seed, edges in result["edges"].items():
            lines.append(f"seed {seed}: " + ", ".join(f"{a} -> {b} {w}" for a, b, w in edges[:12]))
        return "\n".join(lines)


FIG_5_6 = Figure56("fig5.6", "The GRG's learned object relations (edges w >= 0.5) against the generator's relations",
                   ())


# ---------------------------------------------------------------- Random's success and the goal region
RANDOM_WALK_CODE = ("vgpl_edu.world.generate", "vgpl_edu.world.layout", "vgpl_edu.world.catalog", "vgpl_edu.world.lattice",
                    "vgpl_edu.world.camera", "vgpl_edu.envs.context", "vgpl_edu.experiments.grg_search.tasks", __name__)
"""the source a random walk's result depends on (its houses, their lattices and rendered areas, the fixed
tests, the walk): part of the key it is kept under"""


def random_walk_success(spec: tuple, budget: str, goal_k: int = 5, seed: int = 0, walks: int = 20) -> dict:
    """How often a uniformly random walk solves a setting's fixed test tasks within its cap, when the
    goal poses are the views with at least the `goal_k`-th largest target area
    (`world.lattice.goal_poses`; the tables use 5). The walk runs on each house's transition table
    with the env's success test (standing on a goal pose), so goal_k=5 is the tables' Random, up to
    the draw of the actions; each test is walked `walks` times, so SR is close to its expectation.
    Returns {"SR", "goal_poses" (mean per test), "poses" (mean per house)}, kept on disk
    (`CHAPTER.cached_json`, keyed by its arguments and `RANDOM_WALK_CODE`'s source): the houses' pose
    tables take most of a minute to render at `paper`."""
    if goal_k < 1 or walks < 1:
        raise ValueError(f"goal_k and walks must be at least 1; got {goal_k}, {walks}")
    key = {"spec": repr(spec), "budget": budget, "goal_k": goal_k, "seed": seed, "walks": walks,
           "code": source_hash(RANDOM_WALK_CODE)}
    return CHAPTER.cached_json(f"{budget}/random_walk", f"goal_k{goal_k}", key,
                               lambda: _random_walk_success(spec, budget, goal_k, seed, walks))


def _random_walk_success(spec: tuple, budget: str, goal_k: int, seed: int, walks: int) -> dict:
    """`random_walk_success`, computed."""
    task, tests = fixed_tests(spec, budget)
    cap = task.max_steps
    rng = np.random.default_rng(seed)
    solved, goal_counts = [], []
    for h, house_task_ in enumerate(task.tasks):
        ctx = house_task_.context
        mine = [t for t in tests if t["house"] == h]
        if not mine:
            continue
        goals = np.zeros((len(mine), len(ctx.lattice)), dtype=bool)
        for i, t in enumerate(mine):
            ids = goal_poses(ctx.table.areas[:, label_of(t["target"])], goal_k)
            goals[i, ids] = True
            goal_counts.append(ids.size)
        goals = np.repeat(goals, walks, axis=0)  # each test's walks side by side
        pose = np.repeat([t["start"] for t in mine], walks)
        done = np.zeros(pose.size, dtype=bool)
        rows = np.arange(pose.size)
        for _ in range(cap):
            pose = ctx.lattice.next_pose[pose, rng.integers(ctx.lattice.next_pose.shape[1], size=pose.size)]
            done |= goals[rows, pose]
        solved += done.tolist()
    return {"SR": round(float(np.mean(solved)), 4), "goal_poses": round(float(np.mean(goal_counts)), 2),
            "poses": round(float(np.mean([len(t.context.lattice) for t in task.tasks])), 1)}


RANDOM_WALK_GOAL_K = (5, 20, 100)  # 5: the tables' goal region; larger: looser ones


def random_walk_table(budget: str, goal_ks=RANDOM_WALK_GOAL_K, table: dict | None = None, seed: int = 0,
                      walks: int = 20) -> str:
    """A markdown table of `random_walk_success` in Table 5.6's four cells, one column per goal_k.
    With `table` (a Table 5.6 result at the same budget) also its Random SR and the dissertation's."""
    head = ["setting", "goals / houses", "poses per house"] + [f"SR, goal_k={k} (goal poses)" for k in goal_ks]
    if table is not None:
        head += ["Random SR in the table", "Random SR dissertation"]
        ours = {(r["scenario"], r["split"]): r for r in table["rows"] if r["method"] == "Random"}
        theirs = {(r["scenario"], r["split"]): r for r in table["dissertation"] if r["method"] == "Random"}
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for setting in ("house", "houses"):
        for cell, spec in SETTINGS[setting]["cells"].items():
            runs = [random_walk_success(spec, budget, k, seed, walks) for k in goal_ks]
            row = [*cell, f"{runs[0]['poses']:,.0f}"] + [f"{r['SR']:.2f} ({r['goal_poses']:.0f})" for r in runs]
            if table is not None:
                row += [interval_text(ours[cell]["SR"], ours[cell]["SR_ci"], seeds=ours[cell].get("SR_seeds")),
                        f"{theirs[cell]['SR']:.2f}"]
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)
