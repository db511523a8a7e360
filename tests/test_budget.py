"""The budget convention: argument, then $VGPL_BUDGET, then "lesson"."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import pytest

from vgpl_edu.budget import BUDGETS, Scale, get_budget, is_quiet, pick, progress


def test_default_is_lesson(monkeypatch):
    monkeypatch.delenv("VGPL_BUDGET", raising=False)
    assert get_budget() == "lesson"
    assert not is_quiet()


def test_env_var(monkeypatch):
    monkeypatch.setenv("VGPL_BUDGET", " Smoke\n")
    assert get_budget() == "smoke"
    assert is_quiet()


def test_explicit_argument_wins(monkeypatch):
    monkeypatch.setenv("VGPL_BUDGET", "smoke")
    assert get_budget("PAPER") == "paper"
    assert pick(1, 2, 3, budget="lesson") == 2


def test_bad_value_names_allowed_values_and_source(monkeypatch):
    monkeypatch.setenv("VGPL_BUDGET", "xyz")
    with pytest.raises(ValueError) as err:
        get_budget()
    assert str(err.value) == (
        "budget must be one of 'smoke', 'lesson', 'paper', 'full'; got 'xyz' (from VGPL_BUDGET)"
    )
    with pytest.raises(ValueError, match=r"got 'huge' \(from argument\)"):
        get_budget("huge")


def test_pick(monkeypatch):
    for name, value in zip(BUDGETS, [10, 100, 1000, 1000], strict=True):  # full: paper's unless given
        monkeypatch.setenv("VGPL_BUDGET", name)
        assert pick(10, 100, 1000) == value
        assert pick(10, 100, 1000, full=5000) == (5000 if name == "full" else value)


def test_progress_is_silent_at_smoke(monkeypatch, capsys):
    monkeypatch.setenv("VGPL_BUDGET", "smoke")
    assert list(progress(range(3), desc="quiet")) == [0, 1, 2]
    assert "quiet" not in capsys.readouterr().err
    monkeypatch.setenv("VGPL_BUDGET", "lesson")
    assert list(progress(range(3), desc="loud")) == [0, 1, 2]
    assert "loud" in capsys.readouterr().err


def test_a_trainers_quiet_overrides_the_budget(monkeypatch, capsys):
    """A library trainer's `quiet` (what an experiment passes as `is_quiet(budget)`) decides; None
    falls back on the budget in force."""
    monkeypatch.setenv("VGPL_BUDGET", "lesson")
    assert list(progress(range(2), quiet=True, desc="hushed")) == [0, 1]
    assert "hushed" not in capsys.readouterr().err
    monkeypatch.setenv("VGPL_BUDGET", "smoke")
    assert list(progress(range(2), quiet=False, desc="asked")) == [0, 1]
    assert "asked" in capsys.readouterr().err
    assert list(progress(range(2), quiet=None, desc="default")) == [0, 1]
    assert "default" not in capsys.readouterr().err


@dataclass(frozen=True)
class GridScale(Scale):
    episodes: int
    "Training episodes of each method."

    seeds: int = 5
    """Training seeds per method,
    each one trained once."""

    tasks: int = 100  # a comment is not a docstring

    BUDGETS = {
        "smoke": {"episodes": 20, "seeds": 1, "tasks": 4},
        "lesson": {"episodes": 3000},
        "paper": {"episodes": 20000, "tasks": 500},
    }


@dataclass(frozen=True)
class WithHorizon(GridScale):
    horizon: int = 50
    "Steps per episode."

    BUDGETS = {b: v | {"horizon": 10} for b, v in GridScale.BUDGETS.items()}


def test_scale_at_each_budget(monkeypatch):
    assert GridScale.at("smoke") == GridScale(episodes=20, seeds=1, tasks=4)
    assert GridScale.at("lesson") == GridScale(episodes=3000, seeds=5, tasks=100)  # defaults fill in
    assert GridScale.at("PAPER").tasks == 500
    monkeypatch.setenv("VGPL_BUDGET", "smoke")
    assert GridScale.at().episodes == 20  # $VGPL_BUDGET, as get_budget
    with pytest.raises(dataclasses.FrozenInstanceError):
        GridScale.at().episodes = 3  # type: ignore[misc]


def test_scale_overrides():
    assert GridScale.at("smoke", episodes=7) == GridScale(episodes=7, seeds=1, tasks=4)
    with pytest.raises(ValueError, match=r"overrides: unknown fields \['episode'\]; GridScale has"):
        GridScale.at("smoke", episode=7)


def test_scale_bad_budget_and_bad_tables():
    with pytest.raises(ValueError, match="budget must be one of"):
        GridScale.at("huge")

    @dataclass(frozen=True)
    class NoPaper(Scale):
        steps: int
        "Steps."

        BUDGETS = {"smoke": {"steps": 1}, "lesson": {"steps": 2}}

    assert NoPaper.at("lesson").steps == 2
    with pytest.raises(ValueError, match=r"NoPaper.BUDGETS has no 'paper' budget \(it has \['smoke', 'lesson'\]\)"):
        NoPaper.at("paper")

    @dataclass(frozen=True)
    class Typo(Scale):
        steps: int

        BUDGETS = {"smoke": {"steps": 1}, "lesosn": {"steps": 2}, "paper": {"step": 3}}

    with pytest.raises(ValueError, match=r"unknown budgets \['lesosn'\]"):
        Typo.at("smoke")

    @dataclass(frozen=True)
    class Gaps(Scale):
        steps: int
        width: int

        BUDGETS = {"smoke": {"steps": 1}, "lesson": {"steps": 1, "widht": 2}, "paper": {}}

    with pytest.raises(ValueError, match=r"Gaps.BUDGETS\['smoke'\] lacks fields \['width'\]"):
        Gaps.at("smoke")
    with pytest.raises(ValueError, match=r"Gaps.BUDGETS\['lesson'\]: unknown fields \['widht'\]"):
        Gaps.at("lesson")


def test_scale_fields_doc():
    assert GridScale.fields_doc() == {
        "episodes": "Training episodes of each method.",
        "seeds": "Training seeds per method,\neach one trained once.",
        "tasks": "",
    }
    assert "BUDGETS" not in GridScale.fields_doc()
    assert WithHorizon.fields_doc() == GridScale.fields_doc() | {"horizon": "Steps per episode."}
    assert WithHorizon.at("smoke").horizon == 10
    assert Scale.fields_doc() == {} and Scale.at.__doc__


def test_vgpl_quiet_silences_progress_at_any_budget(monkeypatch):
    from vgpl_edu.budget import is_quiet

    monkeypatch.delenv("VGPL_QUIET", raising=False)
    assert is_quiet("smoke") and not is_quiet("paper")
    monkeypatch.setenv("VGPL_QUIET", "1")
    assert is_quiet("paper") and is_quiet("lesson")
    monkeypatch.setenv("VGPL_QUIET", "0")
    assert not is_quiet("paper")
