"""Seed intervals and claim words (vgpl_edu.utils.stats)."""
import itertools

import numpy as np
import pytest

from vgpl_edu.utils.stats import DOES_NOT_HOLD, HOLDS, NOT_SEPARATED, bootstrap_ci, seed_fields, seed_summary, verdict


def test_bootstrap_of_equal_values_is_that_value():
    assert bootstrap_ci([0.3, 0.3, 0.3]) == pytest.approx((0.3, 0.3))
    assert bootstrap_ci([0.7]) == (0.7, 0.7)


def test_bootstrap_matches_the_exact_resampling_distribution():
    """Four seeds: the 256 equally likely resamples give the exact distribution of the mean; the
    bootstrap quantiles converge to its 2.5% and 97.5% quantiles."""
    values = [0.0, 0.25, 0.5, 1.0]
    exact = np.sort([np.mean(c) for c in itertools.product(values, repeat=4)])
    low, high = bootstrap_ci(values, resamples=200_000)
    assert low == pytest.approx(np.quantile(exact, 0.025, method="inverted_cdf"), abs=0.02)
    assert high == pytest.approx(np.quantile(exact, 0.975, method="inverted_cdf"), abs=0.02)
    assert min(values) < low and high < max(values)
    assert low < np.mean(values) < high


def test_bootstrap_is_deterministic_and_narrows_with_confidence():
    values = [0.1, 0.4, 0.2, 0.6, 0.3]
    assert bootstrap_ci(values, seed=3) == bootstrap_ci(values, seed=3)
    wide, narrow = bootstrap_ci(values, 0.95), bootstrap_ci(values, 0.5)
    assert wide[0] < narrow[0] < narrow[1] < wide[1]
    assert min(values) <= wide[0] and wide[1] <= max(values)


@pytest.mark.parametrize("bad, match", [([], "non-empty"), ([[0.1, 0.2]], "1-d"), ([0.1, float("nan")], "non-finite")])
def test_bootstrap_rejects_bad_input(bad, match):
    with pytest.raises(ValueError, match=match):
        bootstrap_ci(bad)


def test_seed_summary_row():
    row = seed_summary({5: {"SR": 0.5, "SPL": 0.2}, 1: {"SR": 0.3, "SPL": 0.1}}, ["SR", "SPL"])
    assert row["seeds"] == [1, 5] and row["n_seeds"] == 2
    assert row["SR"] == pytest.approx(0.4) and row["SR_seeds"] == [0.3, 0.5]
    assert row["SR_ci"][0] >= 0.3 and row["SR_ci"][1] <= 0.5
    with pytest.raises(KeyError, match="'AS' is missing for seed"):
        seed_summary({1: {"SR": 0.3}}, ["AS"])


def test_verdict_words():
    assert verdict([0.5, 0.6], [0.2, 0.4]) == HOLDS
    assert verdict([0.2, 0.4], [0.5, 0.6]) == DOES_NOT_HOLD
    assert verdict([0.3, 0.5], [0.4, 0.6]) == NOT_SEPARATED
    # lower is better (a path length): A's interval below B's is a win
    assert verdict([10, 20], [30, 40], higher_is_better=False) == HOLDS
    assert verdict([30, 40], [10, 20], higher_is_better=False) == DOES_NOT_HOLD


def test_seed_fields_leave_undefined_seeds_out():
    row = seed_fields("AL", [10.0, None, float("nan"), 20.0], digits=1)
    assert row["AL"] == 15.0 and row["AL_seeds"] == [10.0, None, None, 20.0]
    assert 10.0 <= row["AL_ci"][0] <= row["AL_ci"][1] <= 20.0
    assert seed_fields("SR", [None, None]) == {"SR": None, "SR_ci": None, "SR_seeds": [None, None]}
    assert seed_fields("SR", [0.123456])["SR"] == 0.1235
