"""Seed intervals, comparisons and claim words (vgpl_edu.utils.stats): the simulations that show
an interval covers what its label says and a comparison says "holds" falsely at most 5% of the time."""
import numpy as np
import pytest

from vgpl_edu.utils.stats import (BASELINE_DID_NOT_LEARN, DOES_NOT_HOLD, HOLDS, NOT_SEPARATED, against_learned,
                                  compare, interval, interval_text, seed_fields, seed_summary, t_quantile, verdict)

REPS = 1500  # simulated experiments per case: a coverage of 0.95 is then measured within +-0.011 (2 SE)
SEED_COUNTS = (3, 5, 10)


def _rates(rng, n, p, sd, trials):
    """n seeds' success rates over `trials` test episodes each, a seed's true rate drawn around p."""
    return rng.binomial(trials, np.clip(p + sd * rng.standard_normal(n), 0, 1)) / trials


RATE_CASES = [(0.02, 0.0, 50), (0.05, 0.02, 100), (0.5, 0.05, 100), (0.9, 0.03, 50)]
"""(rate, between-seed spread, test episodes): rare, low, even and high success rates"""


def test_t_quantiles_are_the_tables():
    for q, df, t in [(0.975, 1, 12.706), (0.975, 2, 4.303), (0.975, 4, 2.776), (0.975, 9, 2.262), (0.95, 30, 1.697)]:
        assert t_quantile(q, df) == pytest.approx(t, abs=2e-3)
    assert t_quantile(0.025, 2) == pytest.approx(-4.303, abs=2e-3)
    with pytest.raises(ValueError, match="df > 0"):
        t_quantile(0.9, 0)


@pytest.mark.parametrize("n", SEED_COUNTS)
def test_the_interval_covers_the_true_mean_as_labelled(n):
    """Coverage >= 0.93 at 3, 5 and 10 seeds, for normal values and for success rates (the issue's
    bar); a percentile bootstrap over the seeds covered about 0.75 at 3 seeds."""
    rng = np.random.default_rng(n)
    hits = [(lambda lo_hi: lo_hi[0] <= 0.3 <= lo_hi[1])(interval(0.3 + 0.1 * rng.standard_normal(n)))
            for _ in range(REPS)]
    assert np.mean(hits) >= 0.93, ("normal", n, np.mean(hits))
    for p, sd, trials in RATE_CASES:
        true = float(np.mean(np.clip(p + sd * np.random.default_rng(0).standard_normal(400_000), 0, 1)))
        hits = []
        for _ in range(REPS):
            low, high = interval(_rates(rng, n, p, sd, trials), trials=trials)
            hits.append(low <= true <= high)
        assert np.mean(hits) >= 0.93, ("rates", n, p, np.mean(hits))


@pytest.mark.parametrize("n", SEED_COUNTS)
def test_a_comparison_says_holds_falsely_at_most_5_percent_of_the_time(n):
    """Two methods with no true difference: "holds" at most 5% of the time at 3, 5 and 10 seeds,
    unpaired (equal and unequal spreads) and paired, for normal values and for success rates."""
    rng = np.random.default_rng(100 + n)
    for paired in (False, True):
        for spread in (1.0, 3.0):
            said = [compare(rng.standard_normal(n), spread * rng.standard_normal(n), paired=paired).verdict
                    for _ in range(REPS)]
            assert said.count(HOLDS) / REPS <= 0.05, ("normal", n, paired, spread)
        for p, sd, trials in RATE_CASES:
            said = [compare(_rates(rng, n, p, sd, trials), _rates(rng, n, p, sd, trials), paired=paired,
                            trials=trials).verdict for _ in range(REPS)]
            assert said.count(HOLDS) / REPS <= 0.05, ("rates", n, paired, p)


def test_a_true_difference_is_found_and_its_direction_kept():
    rng = np.random.default_rng(7)
    a, b = 1.0 + 0.1 * rng.standard_normal(5), 0.1 * rng.standard_normal(5)
    c = compare(a, b)
    assert c.verdict == HOLDS and c.effect_ci[0] > 0 and c.effect == pytest.approx(a.mean() - b.mean())
    assert compare(b, a).verdict == DOES_NOT_HOLD
    assert compare(b, a, higher_is_better=False).verdict == HOLDS  # a path length: lower is better
    assert compare([0.5, 0.6], [0.55]).verdict == NOT_SEPARATED  # one seed on a side: no interval
    with pytest.raises(ValueError, match="paired comparison needs one value per seed"):
        compare([1, 2, 3], [1, 2], paired=True)


def test_seeds_that_all_score_zero_still_get_the_width_their_test_episodes_allow():
    """Without `trials`, three seeds at 0.0 give the point [0, 0]; with 50 test episodes each, the
    binomial floor gives an interval that contains the small rates such seeds are consistent with."""
    assert interval([0.0, 0.0, 0.0]) == (0.0, 0.0)
    low, high = interval([0.0, 0.0, 0.0], trials=50)
    assert low == 0.0 and 0.02 < high < 0.2  # a success rate's interval stays in [0, 1]
    assert interval([1.0, 1.0, 1.0], trials=50)[1] == 1.0
    assert compare([0.0, 0.0, 0.0], [0.02, 0.0, 0.02], trials=50).verdict == NOT_SEPARATED
    assert compare([0.0, 0.0, 0.0], [0.02, 0.0, 0.02]).verdict == NOT_SEPARATED


def test_a_baseline_that_did_not_learn_is_never_beaten():
    beaten = compare([0.9, 0.92, 0.91], [0.08, 0.08, 0.08])
    assert beaten.verdict == HOLDS
    not_learned = compare([0.08, 0.08, 0.08], [0.13, 0.13, 0.13], trials=200)  # the baseline against Random
    assert not_learned.verdict != HOLDS
    gated = against_learned(beaten, not_learned)
    assert gated.verdict == BASELINE_DID_NOT_LEARN and gated.effect == beaten.effect
    learned = compare([0.3, 0.32, 0.31], [0.13, 0.13, 0.13], trials=200)
    assert against_learned(beaten, learned) is beaten


def test_interval_is_students_t_and_rejects_bad_input():
    low, high = interval([1.0, 2.0, 3.0])
    assert (low, high) == pytest.approx((2 - 4.303 / np.sqrt(3), 2 + 4.303 / np.sqrt(3)), abs=1e-3)
    assert all(np.isnan(interval([0.7])))
    for bad, match in [([], "non-empty"), ([[0.1, 0.2]], "1-d"), ([0.1, float("nan")], "non-finite")]:
        with pytest.raises(ValueError, match=match):
            interval(bad)
    with pytest.raises(ValueError, match="confidence must lie in"):
        interval([1, 2], confidence=1.5)


def test_seed_summary_row():
    row = seed_summary({5: {"SR": 0.5, "SPL": 0.2}, 1: {"SR": 0.3, "SPL": 0.1}}, ["SR", "SPL"])
    assert row["seeds"] == [1, 5] and row["n_seeds"] == 2
    assert row["SR"] == pytest.approx(0.4) and row["SR_seeds"] == [0.3, 0.5]
    assert row["SR_ci"] == pytest.approx(list(interval([0.3, 0.5])))
    assert seed_summary({1: {"SR": 0.3}}, ["SR"])["SR_ci"] is None
    with pytest.raises(KeyError, match="'AS' is missing for seed"):
        seed_summary({1: {"SR": 0.3}}, ["AS"])


def test_verdict_words():
    assert verdict([0.5, 0.6], [0.2, 0.4]) == HOLDS
    assert verdict([0.2, 0.4], [0.5, 0.6]) == DOES_NOT_HOLD
    assert verdict([0.3, 0.5], [0.4, 0.6]) == NOT_SEPARATED
    assert verdict([10, 20], [30, 40], higher_is_better=False) == HOLDS
    assert verdict([30, 40], [10, 20], higher_is_better=False) == DOES_NOT_HOLD


def test_seed_fields_leave_undefined_seeds_out():
    row = seed_fields("AL", [10.0, None, float("nan"), 20.0], digits=1)
    assert row["AL"] == 15.0 and row["AL_seeds"] == [10.0, None, None, 20.0]
    assert row["AL_ci"] == [round(v, 1) for v in interval([10.0, 20.0])]
    assert seed_fields("SR", [None, None]) == {"SR": None, "SR_ci": None, "SR_seeds": [None, None]}
    assert seed_fields("SR", [0.123456]) == {"SR": 0.1235, "SR_ci": None, "SR_seeds": [0.1235]}
    assert seed_fields("SR", [0.0, 0.0, 0.0], trials=50)["SR_ci"][1] > 0


def test_interval_text_shows_two_seeds_as_their_range():
    assert interval_text(0.93, [0.88, 0.97]) == "0.93 [0.88, 0.97]"
    assert interval_text(0.93, [0.5, 1.4], seeds=[0.9, 0.96]) == "0.93 (2 seeds: 0.90-0.96)"
    assert interval_text(0.93, None, seeds=[0.93]) == "0.93 (1 seed)"
    assert interval_text(0.93, [0.88, 0.97], seeds=[0.9, 0.93, 0.96]) == "0.93 [0.88, 0.97]"
    assert interval_text(None, None) == "-"
