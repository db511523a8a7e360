"""Intervals over training seeds, and the words a claim may use.

Each learned method is trained once per training seed and tested on the same fixed task list;
a row reports the mean over seeds, a 95% bootstrap interval that resamples the *seeds* (the
spread between trainings, which is what a reader wants to know about a method), and the
per-seed values. "A beats B" holds only where A's interval lies above B's.

A short numpy bootstrap instead of rliable (the field's tool for such intervals): rliable
imports here only with pandas < 3 and brings about 400 MB of dependencies, for the same
percentile interval over a handful of seeds.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

HOLDS, NOT_SEPARATED, DOES_NOT_HOLD = "holds", "not separated at this budget", "does not hold"


def bootstrap_ci(values: Sequence[float], confidence: float = 0.95, resamples: int = 10_000,
                 seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean of `values` (one per training seed).

    Draws `resamples` samples of len(values) values with replacement, takes each one's mean and
    returns the (1 - confidence) / 2 and (1 + confidence) / 2 quantiles. Deterministic for a
    given `seed`. One value gives the degenerate interval (v, v): one training says nothing about
    the spread between trainings, which is why the experiments train five.
    """
    x = np.asarray(values, dtype=float)
    if x.ndim != 1 or x.size == 0:
        raise ValueError(f"bootstrap_ci needs a non-empty 1-d sequence of per-seed values; got shape {x.shape}")
    if not np.isfinite(x).all():
        raise ValueError(f"bootstrap_ci got a non-finite value: {x.tolist()}")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must lie in (0, 1); got {confidence}")
    if resamples < 1:
        raise ValueError(f"resamples must be positive; got {resamples}")
    rng = np.random.default_rng(seed)
    means = x[rng.integers(x.size, size=(resamples, x.size))].mean(axis=1)
    low, high = np.quantile(means, [(1 - confidence) / 2, (1 + confidence) / 2])
    return float(low), float(high)


def seed_summary(per_seed: Mapping[int, Mapping[str, float]], metrics: Sequence[str],
                 confidence: float = 0.95) -> dict:
    """One table row's numbers from its per-seed results {seed: {metric: value}}.

    For each metric m: `m` the mean over seeds, `m_ci` [low, high], `m_seeds` the per-seed values
    in seed order; plus `seeds` and `n_seeds`.
    """
    if not per_seed:
        raise ValueError("seed_summary needs the results of at least one training seed")
    seeds = sorted(per_seed)
    row: dict = {"seeds": seeds, "n_seeds": len(seeds)}
    for m in metrics:
        missing = [s for s in seeds if m not in per_seed[s]]
        if missing:
            raise KeyError(f"metric {m!r} is missing for seed(s) {missing}")
        values = [float(per_seed[s][m]) for s in seeds]
        row[m] = float(np.mean(values))
        row[f"{m}_ci"] = list(bootstrap_ci(values, confidence))
        row[f"{m}_seeds"] = values
    return row


def seed_fields(name: str, values: Sequence[float | None], digits: int = 4) -> dict:
    """A metric's row fields from its per-seed values, rounded to `digits`: `name` the mean over
    the seeds, `name_ci` its 95% bootstrap interval and `name_seeds` the values. A value that is
    undefined for a seed (None or NaN, e.g. an average length with no success) is left out of the
    mean and the interval and kept as None; with no defined value, mean and interval are None."""
    defined = [float(v) for v in values if v is not None and v == v]
    return {name: round(float(np.mean(defined)), digits) if defined else None,
            f"{name}_ci": [round(v, digits) for v in bootstrap_ci(defined)] if defined else None,
            f"{name}_seeds": [round(float(v), digits) if v is not None and v == v else None for v in values]}


def verdict(a_ci: Sequence[float], b_ci: Sequence[float], higher_is_better: bool = True) -> str:
    """Does "A beats B" hold? `holds` where A's interval lies entirely on the better side of B's,
    `does not hold` where B's lies entirely on the better side of A's, otherwise `not separated
    at this budget` (overlapping intervals, which more seeds or a larger budget might separate).
    """
    (a_low, a_high), (b_low, b_high) = a_ci, b_ci
    if not higher_is_better:
        (a_low, a_high), (b_low, b_high) = (-a_high, -a_low), (-b_high, -b_low)
    if a_low > b_high:
        return HOLDS
    if a_high < b_low:
        return DOES_NOT_HOLD
    return NOT_SEPARATED


def interval_text(value: float | None, ci: Sequence[float] | None, fmt: str = "{:.2f}") -> str:
    """A mean and its 95% interval as text, e.g. "0.93 [0.88, 0.97]": the value alone where the
    interval is missing or a point (one seed, or all seeds equal), "-" where the value is undefined."""
    if value is None:
        return "-"
    text = fmt.format(value)
    return text if not ci or ci[0] == ci[1] else f"{text} [{fmt.format(ci[0])}, {fmt.format(ci[1])}]"
