"""Exercises of notebook 06 (optimality against generalizability): Spearman's rho by hand.

A checker never raises on a wrong answer: it prints the first case that fails (inputs,
expected, got) and returns False; it prints "correct" and returns True when every case
matches the library. Where the wrong answer is a common mistake (`SPEARMAN_MISTAKES`: ties
not averaged, the no-ties formula, the values instead of their ranks), the message names it.
A function that still raises NotImplementedError gets a hint. Only a `student_fn` that is not
callable is an error (TypeError).
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..experiments.tradeoff import average_ranks, spearman
from .world_tour import _call, _diagnosis, _float_matches, _require_callable


def _spearman_cases() -> list[tuple[str, list[float], list[float]]]:
    """(name, x, y): hand-made cases, then random agents with ties in x."""
    cases = [("one tie in x", [1, 2, 2, 3], [1, 3, 2, 4]),
             ("perfectly opposed orders", [1, 2, 3, 4, 5], [10, 8, 6, 4, 2]),
             ("ties on both sides", [0.2, 0.2, 0.5, 0.1], [3, 1, 1, 2]),
             ("no ties, unordered", [0.9, 0.1, 0.5, 0.3, 0.7], [2.0, 1.0, 5.0, 3.0, 4.0])]
    rng = np.random.default_rng(7)
    for k in range(5):  # twelve agents, x on 5 levels: ties in x
        cases.append((f"random agents {k}", [float(v) for v in rng.integers(0, 5, 12)],
                      [round(float(v), 3) for v in rng.random(12)]))
    return cases


def _order_ranks(v) -> np.ndarray:
    """Ranks 1..n by position in the sorted order: tied values get consecutive ranks (argsort's order)."""
    return np.argsort(np.argsort(np.asarray(v, dtype=float), kind="stable"), kind="stable") + 1.0


def _min_ranks(v) -> np.ndarray:
    """Ranks where tied values share the lowest rank of their group (1 + the number of smaller values)."""
    v = np.asarray(v, dtype=float)
    return (v[None, :] < v[:, None]).sum(-1) + 1.0


def _pearson(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    a, b = a - a.mean(), b - b.mean()
    return float((a * b).sum() / np.sqrt((a ** 2).sum() * (b ** 2).sum()))


def _no_ties_formula(x, y) -> float:
    """1 - 6 sum d^2 / (n (n^2 - 1)) on the average ranks: Spearman's rho only where there are no ties."""
    d = average_ranks(x) - average_ranks(y)
    n = len(d)
    return float(1 - 6 * (d ** 2).sum() / (n * (n ** 2 - 1)))


SPEARMAN_MISTAKES: dict[str, Callable[[list[float], list[float]], float]] = {
    "the ties are not averaged: tied values get consecutive ranks (the order argsort happens to give them); "
    "a group of tied values shares the AVERAGE of the ranks it spans":
        lambda x, y: _pearson(_order_ranks(x), _order_ranks(y)),
    "tied values get the lowest rank of their group; they share the AVERAGE of the ranks they span "
    "(number smaller + (number equal + 1) / 2)": lambda x, y: _pearson(_min_ranks(x), _min_ranks(y)),
    "1 - 6 sum d^2 / (n (n^2 - 1)) is Spearman's rho only without ties: with tied ranks it is not Pearson's "
    "correlation of the ranks; take Pearson's correlation of the average ranks": _no_ties_formula,
    "Pearson's correlation of the values themselves: rank each side first": _pearson,
}
"""what is wrong -> Spearman's rho with that mistake (named where a wrong answer equals one of them on
every case)"""


def check_spearman(student_fn: Callable) -> bool:
    """Check `student_fn(x, y) -> float` against `vgpl_edu.experiments.tradeoff.spearman`: Pearson's
    correlation of the two sides' ranks, tied values sharing their average rank."""
    _require_callable(student_fn, "check_spearman")
    cases = _spearman_cases()
    for name, x, y in cases:
        ok, got = _call(student_fn, (list(x), list(y)), {}, repr(name))
        if not ok:
            return False
        if not _float_matches(name, got, spearman(x, y), "rho ", f"\n  x = {x}\n  y = {y}"):
            why = _diagnosis(student_fn, [(x, y) for _, x, y in cases], SPEARMAN_MISTAKES,
                             lambda got, wrong: np.isclose(float(got), wrong, rtol=1e-9, atol=1e-12),
                             copy=lambda args: (list(args[0]), list(args[1])))
            if why:
                print(why.lstrip("\n"))
            return False
    print(f"correct: your rho matches tradeoff.spearman on all {len(cases)} cases (ties included)")
    return True
