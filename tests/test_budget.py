"""The budget convention: argument, then $VGPL_BUDGET, then "lesson"."""

from __future__ import annotations

import pytest

from vgpl_edu.budget import BUDGETS, get_budget, is_quiet, pick, progress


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
        "budget must be one of 'smoke', 'lesson', 'paper'; got 'xyz' (from VGPL_BUDGET)"
    )
    with pytest.raises(ValueError, match=r"got 'huge' \(from argument\)"):
        get_budget("huge")


def test_pick(monkeypatch):
    for name, value in zip(BUDGETS, [10, 100, 1000], strict=True):
        monkeypatch.setenv("VGPL_BUDGET", name)
        assert pick(10, 100, 1000) == value


def test_progress_is_silent_at_smoke(monkeypatch, capsys):
    monkeypatch.setenv("VGPL_BUDGET", "smoke")
    assert list(progress(range(3), desc="quiet")) == [0, 1, 2]
    assert "quiet" not in capsys.readouterr().err
    monkeypatch.setenv("VGPL_BUDGET", "lesson")
    assert list(progress(range(3), desc="loud")) == [0, 1, 2]
    assert "loud" in capsys.readouterr().err
