"""Learning you can watch: the curves of a small agent trained live in a notebook cell, over a few
quick seeds, beside Random's, and the sentence that says what they do (written from the curves,
never typed).

Every chapter that trains an agent has a "Watch it learn" cell: its experiment module's
`watch_it_learn(size, seeds)` trains a small agent per seed and returns a `LiveCurves`;
`vgpl_edu.plotting.plot_live_curves` draws it (the mean over the seeds and their range) and
`LiveCurves.describe()` prints what it shows. `tests/test_watch_it_learn.py` trains each chapter's
agent at its ``"test"`` size and checks that the success over the last tenth of every seed's curve is
above its first tenth's (`LiveCurves.rises`).

A curve is a sequence of points in training order: each point is a success rate in [0, 1] (the
current policy's greedy success on fixed test tasks, or the share of successes among a window of
training episodes, as the chapter's `x_label` and `y_label` say), at a training step or episode `x`.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ..budget import BUDGETS, is_quiet
from .training import SHARE, _ends

__all__ = ["LiveCurves", "tenths", "WatchSizes", "watch_start"]


class WatchSizes:
    """A chapter's "Watch it learn" sizes, a frozen dataclass that subclasses this: `SIZES` holds the
    fields of "smoke", "test" and "lesson"; `at(size)` gives a size ("paper" and "full" are "lesson": the
    cell's limit of two minutes is the same at every budget)."""

    SIZES: ClassVar[dict[str, dict]]

    @classmethod
    def at(cls, size: str):
        name = "lesson" if size in ("paper", "full") else size
        if name not in cls.SIZES:
            raise ValueError(f"size must be one of 'smoke', 'lesson', 'paper', 'full', 'test'; got {size!r}")
        return cls(**cls.SIZES[name])


def watch_start(size: str, seeds: Sequence[int], progress: bool | None) -> tuple[tuple[int, ...], bool]:
    """A `watch_it_learn`'s seeds as ints (at least one) and whether it shows its one progress bar
    (`progress`; None: unless `budget.is_quiet(size)`, i.e. at smoke)."""
    seeds = tuple(int(x) for x in seeds)
    if not seeds:
        raise ValueError("seeds: give at least one training seed")
    return seeds, (not is_quiet(size if size in BUDGETS else None) if progress is None else bool(progress))


def tenths(values: Sequence[float], share: float = SHARE) -> tuple[float, float]:
    """The means of the first and the last tenth (`share`) of a curve's points, at least one point each."""
    first, last = _ends(list(values), share)
    if first is None:
        raise ValueError("a curve needs at least one point")
    return first, last


@dataclass
class LiveCurves:
    """The curves of one agent trained live over a few seeds, beside Random's on the same tasks.

    method: the agent's name as the dissertation writes it ("A2C with our reward", "HIEM", ...).
    x: the points' training steps or episodes, shared by every seed (`x_label` says which).
    success: seed -> the success rate at each point of `x` (training order).
    random: seed -> Random's success rate on the same tasks, one value per point of `x`, or a single
    value (Random does not learn: its rate is flat by construction).
    size: the size it was trained at (a budget name, or "test"); seconds: the wall time of the training
    of all the seeds; note: what one point is, for the printed sentence (e.g. "greedy success on 20
    fixed test starts"). meta: anything else the chapter keeps (sizes, steps per seed).
    """

    method: str
    x: np.ndarray
    success: dict[int, np.ndarray]
    random: dict[int, np.ndarray]
    size: str
    seconds: float
    x_label: str = "training episodes"
    y_label: str = "success rate"
    note: str = ""
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.x = np.asarray(self.x, dtype=float)
        if self.x.ndim != 1 or len(self.x) < 2:
            raise ValueError(f"x must hold at least two points; got shape {self.x.shape}")
        if not self.success:
            raise ValueError("success must hold at least one seed's curve")
        self.success = {int(s): np.asarray(v, dtype=float) for s, v in self.success.items()}
        for s, v in self.success.items():
            if v.shape != self.x.shape:
                raise ValueError(f"seed {s}'s curve has {v.shape} points; x has {self.x.shape}")
        if set(self.random) != set(self.success):
            raise ValueError(f"random must hold the same seeds as success ({sorted(self.success)}); "
                             f"got {sorted(self.random)}")
        self.random = {int(s): np.broadcast_to(np.asarray(v, dtype=float), self.x.shape).copy()
                       for s, v in self.random.items()}

    @property
    def seeds(self) -> list[int]:
        return sorted(self.success)

    def ends(self) -> dict[int, tuple[float, float]]:
        """seed -> (success over the first tenth of its curve, over the last tenth)."""
        return {s: tenths(self.success[s]) for s in self.seeds}

    def rises(self) -> dict[int, bool]:
        """seed -> whether its last tenth's success is above its first tenth's."""
        return {s: last > first for s, (first, last) in self.ends().items()}

    def random_rate(self) -> float:
        """Random's mean success over every seed and point."""
        return float(np.mean([self.random[s].mean() for s in self.seeds]))

    def describe(self) -> str:
        """What the curves show, in a sentence printed from them: the first and last tenth's success
        (mean over the seeds), in which seeds it rose, and Random's rate beside it."""
        ends = self.ends()
        rose = [s for s, up in self.rises().items() if up]
        first = float(np.mean([f for f, _ in ends.values()]))
        last = float(np.mean([l for _, l in ends.values()]))
        n = len(self.seeds)
        seeds = ", ".join(map(str, self.seeds))
        span = f"{int(self.x[-1]):,} {self.x_label}"
        head = (f"{self.method}, trained now at `{self.size}` ({span} per seed, seeds {seeds}, "
                f"{self.seconds:.0f} s in all): ")
        per_seed = "; ".join(f"seed {s} {f:.2f} -> {l:.2f}" for s, (f, l) in ends.items())
        if len(rose) == n:
            verb = f"its success rose in every one of the {n} seeds"
        elif rose:
            verb = (f"its success rose in {len(rose)} of the {n} seeds (seed{'s' if len(rose) > 1 else ''} "
                    f"{', '.join(map(str, rose))}), not in the others")
        else:
            verb = f"its success did not rise in any of the {n} seeds"
        what = f" ({self.note})" if self.note else ""
        return (head + f"{verb}, from {first:.2f} over the first tenth of training to {last:.2f} over the last "
                f"tenth{what}; per seed: {per_seed}. Random on the same tasks: {self.random_rate():.2f}.")

    def to_json(self) -> dict:
        """A JSON-ready dict (numbers as lists)."""
        return {"method": self.method, "x": self.x.tolist(), "size": self.size, "seconds": self.seconds,
                "x_label": self.x_label, "y_label": self.y_label, "note": self.note, "meta": self.meta,
                "success": {str(s): v.tolist() for s, v in self.success.items()},
                "random": {str(s): v.tolist() for s, v in self.random.items()}}

    @classmethod
    def from_json(cls, data: Mapping) -> "LiveCurves":
        return cls(method=data["method"], x=np.asarray(data["x"]), size=data["size"], seconds=data["seconds"],
                   x_label=data.get("x_label", "training episodes"), y_label=data.get("y_label", "success rate"),
                   note=data.get("note", ""), meta=dict(data.get("meta", {})),
                   success={int(s): np.asarray(v) for s, v in data["success"].items()},
                   random={int(s): np.asarray(v) for s, v in data["random"].items()})
