"""Metrics against hand-computed values, and evaluate() on a tiny corridor env."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from vgpl_edu.evaluation import (
    EpisodeRecord,
    EvaluationResult,
    SummaryTable,
    average_discounted_reward,
    average_minimal_steps,
    average_steps,
    compare,
    evaluate,
    spl,
    success_rate,
    success_within,
)


class Corridor(gym.Env):
    """Cells 0..length-1; action 1 moves right, 0 moves left; the goal is the right end."""

    def __init__(self, length: int = 6, max_steps: int = 15) -> None:
        self.length, self.max_steps = length, max_steps
        self.observation_space = spaces.Discrete(length)
        self.action_space = spaces.Discrete(2)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.pos = int(self.np_random.integers(0, self.length - 1))
        self.t = 0
        target = (options or {}).get("target", "goal")
        return self.pos, {"min_steps": self.length - 1 - self.pos, "pose_id": self.pos, "target": target}

    def step(self, action):
        self.pos = int(np.clip(self.pos + (1 if action == 1 else -1), 0, self.length - 1))
        self.t += 1
        success = self.pos == self.length - 1
        truncated = not success and self.t >= self.max_steps
        info = {"is_success": success, "pose_id": self.pos}
        return self.pos, float(success), success, truncated, info


def record(success: bool, steps: int, min_steps: int) -> EpisodeRecord:
    return EpisodeRecord(0, 0, "cup", success, steps, min_steps, 0.0, 0.0)


# S: 1, 1, 0, 1; p: 4, 3, 10, 0; l: 2, 3, 5, 0
RECORDS = [record(True, 4, 2), record(True, 3, 3), record(False, 10, 5), record(True, 0, 0)]


def test_metrics_by_hand():
    assert success_rate(RECORDS) == pytest.approx(0.75)
    assert average_steps(RECORDS) == pytest.approx(7 / 3)
    assert average_minimal_steps(RECORDS) == pytest.approx(5 / 3)
    # 2/4 + 3/3 + 0 + (0/0 counts S = 1), over 4
    assert spl(RECORDS) == pytest.approx((0.5 + 1 + 0 + 1) / 4)
    assert average_discounted_reward(RECORDS, gamma=0.9) == pytest.approx((0.9**4 + 0.9**3 + 1) / 4)
    assert success_within(RECORDS, 1) == pytest.approx(0.5)
    assert success_within(RECORDS, 2) == pytest.approx(0.75)
    assert success_within(RECORDS, 5) == pytest.approx(0.75)


def test_metrics_no_success():
    failures = [record(False, 7, 3), record(False, 9, 4)]
    assert success_rate(failures) == 0.0
    assert math.isnan(average_steps(failures))
    assert math.isnan(average_minimal_steps(failures))
    assert spl(failures) == 0.0
    assert average_discounted_reward(failures) == 0.0
    assert success_within(failures, 3) == 0.0


def test_metrics_reject_empty_and_bad_gamma():
    with pytest.raises(ValueError, match="records"):
        success_rate([])
    with pytest.raises(ValueError, match="gamma"):
        average_discounted_reward(RECORDS, gamma=0.0)


def oracle(obs, info):
    return 1


def always_left(obs, info):
    return 0


def test_evaluate_oracle_and_always_left():
    env = Corridor()
    best = evaluate(oracle, env, episodes=10, seed=3, gamma=0.9)
    summary = best.summary()
    assert summary["SR"] == 1.0 and summary["SPL"] == 1.0 and summary["episodes"] == 10
    assert summary["AS"] == summary["MS"]
    for i, r in enumerate(best.records):
        assert r.episode == i and r.seed == 3 + i and r.target == "goal"
        assert r.steps == r.min_steps == len(r.path) - 1
        assert r.path == list(range(r.path[0], env.length))
        assert r.discounted_reward == pytest.approx(0.9**r.steps)
        assert r.total_reward == 1.0

    worst = evaluate(always_left, env, episodes=5, seed=3).summary()
    assert worst["SR"] == 0.0 and worst["SPL"] == 0.0 and worst["AR"] == 0.0
    assert math.isnan(worst["AS"])


def test_evaluate_passes_target_and_resets_policy():
    class Counting:
        def __init__(self):
            self.resets = 0

        def reset(self, obs, info):
            self.resets += 1

        def __call__(self, obs, info):
            return 1

    policy = Counting()
    result = evaluate(policy, Corridor(), episodes=4, seed=0, target="mug")
    assert policy.resets == 4
    assert {r.target for r in result.records} == {"mug"}


def test_evaluate_is_deterministic():
    def coin(obs, info):  # random, but seeded by the episode's start pose
        return int(np.random.default_rng(obs).integers(2))

    a = evaluate(coin, Corridor(), episodes=6, seed=11)
    b = evaluate(coin, Corridor(), episodes=6, seed=11)
    assert a.records == b.records
    # episode i resets with seed + i: shifting the seed by one shifts the episodes by one
    c = evaluate(coin, Corridor(), episodes=6, seed=12)
    assert [r.path[0] for r in c.records[:-1]] == [r.path[0] for r in a.records[1:]]


def test_tables_show_methods_and_numbers():
    table = compare({"oracle": oracle, "left<": always_left}, Corridor(), episodes=3, seed=0)
    text = str(table)
    assert "oracle" in text and "left<" in text and "1.00" in text and "-" in text
    assert text.splitlines()[0].split() == ["method", "SR", "AS", "MS", "SPL", "AR", "episodes"]
    page = table._repr_html_()
    assert "<table>" in page and "oracle" in page and "left&lt;" in page and "1.00" in page
    rows = table.to_rows()
    assert [r["method"] for r in rows] == ["oracle", "left<"] and rows[0]["SR"] == 1.0

    extra = table.with_column("dissertation SPL", {"oracle": 0.5})
    assert "dissertation SPL" in str(extra) and "0.50" in str(extra)
    custom = SummaryTable([{"method": "x", "SR": 0.123}], columns=["method", "SR"])
    assert "0.12" in str(custom)


def test_result_table_has_one_row():
    result = EvaluationResult(RECORDS, method="hand")
    assert [r["method"] for r in result.table().to_rows()] == ["hand"]


@pytest.mark.parametrize("episodes", [0, -1, 2.5, "3", True])
def test_bad_episodes(episodes):
    with pytest.raises(ValueError, match="episodes"):
        evaluate(oracle, Corridor(), episodes=episodes, seed=0)


@pytest.mark.parametrize("gamma", [0.0, -0.5, 1.01])
def test_bad_gamma(gamma):
    with pytest.raises(ValueError, match="gamma"):
        evaluate(oracle, Corridor(), episodes=1, seed=0, gamma=gamma)
