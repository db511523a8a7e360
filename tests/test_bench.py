"""`python -m vgpl_edu bench`: its yardsticks and its report."""
import json

from vgpl_edu import bench


def test_yardsticks_are_rates():
    assert bench.yardstick(steps=500, repeats=2) > 100
    assert bench.conv_yardstick(repeats=1) > 1


def test_report_shows_speed_up_and_its_bound():
    rows = [{"name": "CartPole-v1", "value": 30_000.0, "unit": "steps/s", "x CartPole": 1.0},
            {"name": "training HRL-GRG (16 envs)", "value": 700.0, "unit": "env-steps/s", "x CartPole": 700 / 30_000,
             "x conv": 7.0, "x conv before": 3.5, "speed-up": 2.0, "updates per 1000 env steps": 25.0,
             "share of time in updates": 0.75, "speed-up bound": 2.5}]
    text = bench.format_rows(rows)
    assert "2.0x" in text
    assert "25.0 high-level updates per 1000 env steps, 75% of the time in them" in text
    assert "at most 2.5x" in text


def test_before_engine_record_matches_the_bench_rows():
    """The committed pre-engine figures carry the ratio the bench divides by, for every training that
    existed before the engine (HIEM and GAPLE, chapters 3 and 4, came after it: no speed-up to report)."""
    before = json.loads(bench.BEFORE.read_text())
    assert set(before["x_conv"]) == set(bench.TRAININGS) - {"HIEM", "GAPLE"}
    for name, ratio in before["x_conv"].items():
        assert abs(ratio - before["steps_per_s"][name] / before["conv_calls_per_s"][name]) < 0.01 * ratio
