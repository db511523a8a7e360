"""Intervals over training seeds, comparisons of two methods, and the words a claim may use.

Each learned method is trained once per training seed and tested on the same fixed task list; a
row reports the mean over seeds, a 95% interval of that mean and the per-seed values. The spread
between trainings is what a reader wants to know about a method, so the seeds are the sample.

**The interval** (`interval`) is Student's t over the seeds: mean +- t_{n-1} s / sqrt(n). Its
coverage is what its label says for normal per-seed values at any n >= 2, and, measured by
simulation (`tests/test_stats.py`), at least 0.93 at 3, 5 and 10 seeds for success rates (a
binomial mean per seed). A percentile bootstrap over 3 to 5 seeds does not keep its word: with 3
seeds it returns about [min, max] and covers the true mean about 75% of the time at 3 seeds and
85% at 5. Where a value is a success rate over `trials` test episodes, the seeds' standard
deviation is floored at one seed's binomial spread at the pooled rate (Agresti-Coull: two successes
and two failures added), so seeds that all score 0 or 1 still get an interval of the width their
test episodes allow, not a point.

**A comparison** (`compare`) is Welch's t interval of the difference of means (unpaired: two
methods' trainings share nothing), or Student's t of the per-seed differences (paired: the same
models measured twice, e.g. on seen and on unseen goals). "holds" where the interval of the effect
lies on the better side of 0, "does not hold" where it lies on the worse side, else "not separated
at this budget". Under no true difference a false "holds" is at most 2.5% for normal values and at
most 5% for success rates at 3, 5 and 10 seeds (simulated in the tests).

**What n seeds can show.** With 3 seeds the t quantile is 4.30 (5 seeds: 2.78; 10: 2.26), so an
interval is about 2.5 standard deviations of one training wide at 3 seeds, and two methods are
separated only where they differ by several trainings' spread; "not separated at this budget" is
then the common and honest verdict, not a failure. Two seeds (`lesson`) give t = 12.7: a row shows
their range instead (`interval_text` with ``n_seeds``), and a claim from two seeds rarely holds.
One seed has no interval at all.

A short numpy implementation (the t quantile by bisection on its CDF) instead of scipy: it is the
one function of scipy this would use.
"""
from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

HOLDS, NOT_SEPARATED, DOES_NOT_HOLD = "holds", "not separated at this budget", "does not hold"
BASELINE_DID_NOT_LEARN = "baseline did not learn"
"""the verdict of a comparison against a method whose test score is not above Random's (`against_learned`)"""
VERDICTS = (HOLDS, NOT_SEPARATED, DOES_NOT_HOLD, BASELINE_DID_NOT_LEARN)


# ---------------------------------------------------------------- Student's t
def _t_pdf(t: float, df: float) -> float:
    """The density of Student's t with `df` degrees of freedom at `t`."""
    log_c = math.lgamma((df + 1) / 2) - math.lgamma(df / 2) - 0.5 * math.log(df * math.pi)
    return math.exp(log_c - (df + 1) / 2 * math.log1p(t * t / df))


def _beta_fraction(a: float, b: float, x: float) -> float:
    """The continued fraction of the regularized incomplete beta function I_x(a, b) (modified Lentz;
    Numerical Recipes' betacf), converged to double precision."""
    tiny = 1e-300
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1.0)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 400):
        for aa in (m * (b - m) * x / ((a - 1.0 + 2 * m) * (a + 2 * m)),
                   -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 1.0 + 2 * m))):
            d = 1.0 + aa * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + aa / c
            c = c if abs(c) > tiny else tiny
            h *= d * c
        if abs(d * c - 1.0) < 1e-16:
            break
    return h


def _beta_inc(a: float, b: float, x: float) -> float:
    """The regularized incomplete beta function I_x(a, b), x in [0, 1]."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    front = math.exp(math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x))
    if x < (a + 1.0) / (a + b + 2.0):
        return front * _beta_fraction(a, b, x) / a
    return 1.0 - front * _beta_fraction(b, a, 1.0 - x) / b


def _t_cdf(t: float, df: float) -> float:
    """P(T <= t) for Student's t with `df` degrees of freedom: 1 - I_x(df/2, 1/2) / 2 at
    x = df / (df + t^2) for t >= 0 (the incomplete beta function; within 1e-12 of a 40-digit
    evaluation over df 0.5 to 1000 and |t| up to 200, in about 20 us)."""
    if t < 0:
        return 1.0 - _t_cdf(-t, df)
    return 1.0 - 0.5 * _beta_inc(df / 2.0, 0.5, df / (df + t * t))


@functools.lru_cache(maxsize=256)
def t_quantile(q: float, df: float) -> float:
    """The `q` quantile of Student's t with `df` > 0 degrees of freedom (e.g. 4.303 for q = 0.975, df = 2)."""
    if not 0 < q < 1:
        raise ValueError(f"a quantile's q lies in (0, 1); got {q}")
    if not df > 0:
        raise ValueError(f"Student's t needs df > 0; got {df}")
    if q < 0.5:
        return -t_quantile(1 - q, df)
    low, high = 0.0, 1.0
    while _t_cdf(high, df) < q:
        low, high = high, high * 2
    # Newton's steps on the root of _t_cdf(x) - q, kept inside the bracket [low, high] (a bisection
    # step where one would leave it): the bisection's root to within the CDF's rounding noise
    # (relative 1e-13), in a tenth of its CDF evaluations (Welch's df differ per comparison)
    x = (low + high) / 2
    for _ in range(200):
        f = _t_cdf(x, df) - q
        if f == 0:
            return x
        low, high = (x, high) if f < 0 else (low, x)
        step = x - f / _t_pdf(x, df)
        nxt = step if low < step < high else (low + high) / 2
        if abs(nxt - x) <= 4e-16 * max(1.0, abs(x)) or high - low <= 4e-16 * max(1.0, high):
            return nxt
        x = nxt
    return x


# ---------------------------------------------------------------- one method's interval
def _values(values: Sequence[float], what: str) -> np.ndarray:
    x = np.asarray(values, dtype=float)
    if x.ndim != 1 or x.size == 0:
        raise ValueError(f"{what} needs a non-empty 1-d sequence of per-seed values; got shape {x.shape}")
    if not np.isfinite(x).all():
        raise ValueError(f"{what} got a non-finite value: {x.tolist()}")
    return x


def _confidence(confidence: float) -> None:
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must lie in (0, 1); got {confidence}")


def _binomial_variance(x: np.ndarray, trials: int | None) -> float:
    """One seed's binomial variance of a success rate over `trials` episodes at the seeds' pooled
    Agresti-Coull rate (0 without `trials`)."""
    if not trials:
        return 0.0
    if trials < 1:
        raise ValueError(f"trials must be a positive number of test episodes; got {trials}")
    p = (x.sum() * trials + 2) / (x.size * trials + 4)
    return float(p * (1 - p) / trials)


def _variance(x: np.ndarray, trials: int | None) -> float:
    """The seeds' sample variance, floored (success rates over `trials` episodes) at one seed's
    binomial variance (`_binomial_variance`)."""
    return max(float(x.var(ddof=1)) if x.size > 1 else 0.0, _binomial_variance(x, trials))


def interval(values: Sequence[float], confidence: float = 0.95, trials: int | None = None) -> tuple[float, float]:
    """Student's t interval of the mean of `values` (one per training seed): mean +- t s / sqrt(n).

    `trials`: each value is a success rate over that many test episodes; the standard deviation is
    then floored at one seed's binomial spread (module docstring) and the interval clipped to [0, 1].
    One value gives no interval: (nan, nan)."""
    x = _values(values, "interval")
    _confidence(confidence)
    if x.size == 1:
        return float("nan"), float("nan")
    half = t_quantile((1 + confidence) / 2, x.size - 1) * math.sqrt(_variance(x, trials) / x.size)
    mean = float(x.mean())
    if trials:  # a success rate lies in [0, 1], and so does its mean
        return max(mean - half, 0.0), min(mean + half, 1.0)
    return mean - half, mean + half


# ---------------------------------------------------------------- two methods compared
@dataclass(frozen=True)
class Comparison:
    """A comparison of A with B: the verdict on "A is better than B" and the effect, mean(A) - mean(B)."""

    verdict: str
    """`HOLDS`, `NOT_SEPARATED`, `DOES_NOT_HOLD` (or `BASELINE_DID_NOT_LEARN`, `against_learned`)"""
    effect: float
    """mean(A) - mean(B), in the metric's units (negative is better where lower is better)"""
    effect_ci: tuple[float, float]
    """its interval (Welch's t; paired: Student's t of the per-seed differences)"""

    def fields(self, digits: int = 4) -> dict:
        """A claim's fields from it: ``{"effect", "effect_ci"}``, rounded, None where undefined (fewer
        than two seeds on a side: NaN would neither write as JSON nor compare equal after a reload)."""
        effect = None if math.isnan(self.effect) else round(self.effect, digits)
        ci = None if any(math.isnan(v) for v in self.effect_ci) else [round(v, digits) for v in self.effect_ci]
        return {"effect": effect, "effect_ci": ci}

    def as_dict(self, digits: int = 4) -> dict:
        """``{"verdict", "effect", "effect_ci"}`` (`fields`)."""
        return {"verdict": self.verdict, **self.fields(digits)}


def compare(a_values: Sequence[float], b_values: Sequence[float], higher_is_better: bool = True,
            paired: bool = False, confidence: float = 0.95, trials: int | None = None) -> Comparison:
    """Does "A beats B" hold, from their per-seed values? The interval of mean(A) - mean(B)
    (Welch's t; `paired`: the same models measured twice, Student's t of the per-seed differences,
    which need equal lengths); "holds" where it lies on the better side of 0, "does not hold" on the
    worse side, else "not separated at this budget". `trials`: the values are success rates over
    that many test episodes (each side's variance floored as in `interval`). With fewer than two
    values on a side no interval exists, and the verdict is "not separated at this budget"."""
    a, b = _values(a_values, "compare"), _values(b_values, "compare")
    _confidence(confidence)
    q = (1 + confidence) / 2
    if paired:
        if a.size != b.size:
            raise ValueError(f"a paired comparison needs one value per seed on both sides; got {a.size} and {b.size}")
        d = a - b
        effect = float(d.mean())
        if d.size < 2:
            return Comparison(NOT_SEPARATED, effect, (float("nan"), float("nan")))
        # the difference of two success rates over independent test episodes: at least both binomial spreads
        var = max(float(d.var(ddof=1)), _binomial_variance(a, trials) + _binomial_variance(b, trials))
        half = t_quantile(q, d.size - 1) * math.sqrt(var / d.size)
    else:
        effect = float(a.mean() - b.mean())
        if a.size < 2 or b.size < 2:
            return Comparison(NOT_SEPARATED, effect, (float("nan"), float("nan")))
        va, vb = _variance(a, trials) / a.size, _variance(b, trials) / b.size
        se2 = va + vb
        if se2 == 0:
            df = float(a.size + b.size - 2)
        else:  # Welch-Satterthwaite
            df = se2 ** 2 / (va ** 2 / (a.size - 1) + vb ** 2 / (b.size - 1))
        half = t_quantile(q, max(df, 1.0)) * math.sqrt(se2)
    low, high = effect - half, effect + half
    better_low, better_high = (low, high) if higher_is_better else (-high, -low)
    verdict = HOLDS if better_low > 0 else DOES_NOT_HOLD if better_high < 0 else NOT_SEPARATED
    return Comparison(verdict, effect, (low, high))


def against_reference(values: Sequence[float | None], reference: float, higher_is_better: bool = True,
                      trials: int | None = None) -> Comparison:
    """"The seeds' mean beats `reference`", where the reference is one run without seeds (a baseline
    that learns nothing: a random walk, a replay), so that `compare` cannot take it: the seeds'
    `interval` (`trials`: success rates over that many episodes) minus the reference is the effect's
    interval, with the reference's own test draw taken as fixed. Fewer than two defined seeds: "not
    separated at this budget"."""
    got = defined(values)
    effect = float(np.mean(got)) - reference if got else float("nan")
    if len(got) < 2:
        return Comparison(NOT_SEPARATED, effect, (float("nan"), float("nan")))
    low, high = (v - reference for v in interval(got, trials=trials))
    better_low, better_high = (low, high) if higher_is_better else (-high, -low)
    word = HOLDS if better_low > 0 else DOES_NOT_HOLD if better_high < 0 else NOT_SEPARATED
    return Comparison(word, effect, (low, high))


def against_learned(comparison: Comparison, baseline_vs_random: Comparison) -> Comparison:
    """A comparison of a method with a learned baseline, gated: where the baseline's test score is
    not above Random's (``baseline_vs_random.verdict`` is not "holds"), beating it shows nothing, and
    the verdict is "baseline did not learn" (never "holds"); else the comparison as it is."""
    if baseline_vs_random.verdict == HOLDS:
        return comparison
    return Comparison(BASELINE_DID_NOT_LEARN, comparison.effect, comparison.effect_ci)


# ---------------------------------------------------------------- table rows
def seed_summary(per_seed: Mapping[int, Mapping[str, float]], metrics: Sequence[str],
                 confidence: float = 0.95) -> dict:
    """One table row's numbers from its per-seed results {seed: {metric: value}}.

    For each metric m: `m` the mean over seeds, `m_ci` [low, high] (`interval`; None for one
    seed), `m_seeds` the per-seed values in seed order; plus `seeds` and `n_seeds`.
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
        row[f"{m}_ci"] = list(interval(values, confidence)) if len(values) > 1 else None
        row[f"{m}_seeds"] = values
    return row


def seed_fields(name: str, values: Sequence[float | None], digits: int = 4, trials: int | None = None) -> dict:
    """A metric's row fields from its per-seed values, rounded to `digits`: `name` the mean over
    the seeds, `name_ci` its 95% interval (`interval`; `trials`: the values are success rates over
    that many test episodes) and `name_seeds` the values. A value that is undefined for a seed (None
    or NaN, e.g. an average length with no success) is left out of the mean and the interval and
    kept as None; with no defined value, mean and interval are None; with one, the interval is None."""
    defined = [float(v) for v in values if v is not None and v == v]
    ci = [round(v, digits) for v in interval(defined, trials=trials)] if len(defined) > 1 else None
    return {name: round(float(np.mean(defined)), digits) if defined else None,
            f"{name}_ci": ci,
            f"{name}_seeds": [round(float(v), digits) if v is not None and v == v else None for v in values]}


def defined(values: Sequence[float | None]) -> list[float]:
    """The per-seed values that are defined (not None, not NaN): what `compare` takes from a row's `_seeds`."""
    return [float(v) for v in values if v is not None and v == v]


def verdict(a_ci: Sequence[float], b_ci: Sequence[float], higher_is_better: bool = True) -> str:
    """The verdict of two intervals alone, where the per-seed values are not at hand: "holds" where
    A's interval lies entirely on the better side of B's, "does not hold" where B's lies entirely on
    the better side of A's, otherwise "not separated at this budget". Conservative (two 95% intervals
    that do not overlap are a stricter test than `compare`'s); prefer `compare`."""
    (a_low, a_high), (b_low, b_high) = a_ci, b_ci
    if not higher_is_better:
        (a_low, a_high), (b_low, b_high) = (-a_high, -a_low), (-b_high, -b_low)
    if a_low > b_high:
        return HOLDS
    if a_high < b_low:
        return DOES_NOT_HOLD
    return NOT_SEPARATED


def interval_text(value: float | None, ci: Sequence[float] | None, fmt: str = "{:.2f}",
                  seeds: Sequence[float | None] | None = None) -> str:
    """A mean and its 95% interval as text, e.g. "0.93 [0.88, 0.97]": the value alone where the
    interval is missing or a point, "-" where the value is undefined. With the per-seed values
    (`seeds`) of fewer than three seeds, their range instead, labelled so: "0.93 (2 seeds: 0.90-0.96)"."""
    if value is None:
        return "-"
    text = fmt.format(value)
    if seeds is not None:
        got = defined(seeds)
        if len(got) < 3:
            if len(got) < 2 or min(got) == max(got):
                return f"{text} ({len(got)} seed{'s' if len(got) != 1 else ''})"
            return f"{text} ({len(got)} seeds: {fmt.format(min(got))}-{fmt.format(max(got))})"
    return text if not ci or ci[0] == ci[1] else f"{text} [{fmt.format(ci[0])}, {fmt.format(ci[1])}]"
