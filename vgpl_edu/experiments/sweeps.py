"""A baseline's small sweep, written once for every chapter (issue 33: a baseline learns before it is beaten):
the grid of learning rates (and, for an actor-critic, entropy weights), how long a sweep run trains, and which
run is chosen. A chapter trains the runs through its model cache (`grg_search.models.sweep_entry`), so that they
are models like any other, shipped with the table and re-read from the shipped files; the table's JSON keeps every
run (`sweeps`) and its `format` prints them.

The choice is made on training success, never on the test list: the run with the highest success over the last
tenth of its training (`utils.training.training_success`), the first in the grid's order on a tie; a run in which
no training episode ended counts below every other.
"""
from __future__ import annotations

import re
from collections.abc import Sequence

LEARNING_RATES = (3e-4, 1e-3, 3e-3)
"""Adam's learning rates a sweep tries: TrainConfig's 1e-3 and a factor of about 3 either side"""
ENTROPY_WEIGHTS = (0.01, 0.05)
"""an actor-critic's entropy weights: chapter 2's 0.01 and more exploration"""
SHARE = 4
"""a sweep run trains a quarter of the baseline's steps (its curriculum, where it has one, a quarter as long) on
the table's first training seed"""


def unswept(method_part: str) -> str:
    """A model name's method part without a sweep run's index (`sweep_entry`'s names): "SCENE_PRIORS-sweep3" ->
    "SCENE_PRIORS"; a table's own model's part unchanged. A sweep run trains with its method's trainer, so it is
    of its method's trainer family (`validity`)."""
    return re.sub(r"-sweep\d+$", "", method_part)


def grid(actor_critic: bool) -> tuple[dict, ...]:
    """The runs of a sweep: every learning rate, times every entropy weight for an actor-critic."""
    if actor_critic:
        return tuple({"lr": lr, "entropy_weight": w} for lr in LEARNING_RATES for w in ENTROPY_WEIGHTS)
    return tuple({"lr": lr} for lr in LEARNING_RATES)


def best_run(scores: Sequence[float | None]) -> int:
    """The index of the chosen run: the highest training success over the last tenth (None: no episode ended,
    below every score), the first on a tie."""
    if not scores:
        raise ValueError("a sweep needs at least one run")
    ranked = [-1.0 if s is None else float(s) for s in scores]
    return ranked.index(max(ranked))


def mark_chosen(runs: Sequence[dict], choice: dict) -> list[dict]:
    """The runs of one baseline's sweep, each with "chosen": whether its parameters are `choice`'s."""
    return [dict(r) | {"chosen": all(r.get(k) == v for k, v in choice.items())} for r in runs]


def sweep_text(runs: Sequence[dict]) -> str:
    """A table's sweeps as its `format` prints them (the runs of its JSON's "sweeps"): each run's parameters,
    steps and training success over the last tenth, the chosen one marked; "" where there were none."""
    if not runs:
        return ""
    lines = []
    for r in runs:
        where = f" in {r['setting']}" if r.get("setting") else ""
        params = f"lr {r['lr']:g}" + (f", entropy weight {r['entropy_weight']:g}" if "entropy_weight" in r else "")
        score = ("no training episode ended" if r["train_SR_last"] is None
                 else f"training success over the last tenth {r['train_SR_last']:.2f}")
        lines.append(f"  {'*' if r.get('chosen') else ' '} {r['method']}{where}: {params} ({r['steps']:,} steps): {score}")
    seeds = sorted({r["seed"] for r in runs})
    return (f"Sweep (each run a quarter of its baseline's steps, training seed {', '.join(map(str, seeds))}; * the "
            "run chosen, the highest training success):\n" + "\n".join(lines))
