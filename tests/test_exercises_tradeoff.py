"""The checker of notebook 06 (Spearman's rho by hand): it accepts right answers, rejects wrong ones
without raising, and names the common mistakes."""
from __future__ import annotations

import numpy as np
import pytest

from vgpl_edu.exercises import check_spearman
from vgpl_edu.exercises.tradeoff import SPEARMAN_MISTAKES, _spearman_cases
from vgpl_edu.experiments.tradeoff import spearman


def ranks(v):  # ties share their average rank: a written-out loop, not the library's broadcast
    v = list(map(float, v))
    order = sorted(range(len(v)), key=lambda i: v[i])
    out, i = [0.0] * len(v), 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and v[order[j + 1]] == v[order[i]]:
            j += 1
        for k in range(i, j + 1):
            out[order[k]] = (i + j) / 2 + 1
        i = j + 1
    return np.array(out)


def rho(x, y):
    return float(np.corrcoef(ranks(x), ranks(y))[0, 1])


def rho_argsort(x, y):  # wrong: tied values get consecutive ranks
    r = lambda v: np.argsort(np.argsort(v, kind="stable"), kind="stable")
    return float(np.corrcoef(r(x), r(y))[0, 1])


def rho_no_ties_formula(x, y):  # wrong with ties: the textbook shortcut
    d = ranks(x) - ranks(y)
    n = len(d)
    return 1 - 6 * float((d ** 2).sum()) / (n * (n * n - 1))


def rho_values(x, y):  # wrong: no ranks at all
    return float(np.corrcoef(x, y)[0, 1])


def test_a_right_answer_passes(capsys):
    assert check_spearman(rho) is True
    assert "correct" in capsys.readouterr().out


@pytest.mark.parametrize("wrong, part", [(rho_argsort, "ties are not averaged"),
                                         (rho_no_ties_formula, "only without ties"),
                                         (rho_values, "values themselves")])
def test_a_common_mistake_fails_and_is_named(wrong, part, capsys):
    assert check_spearman(wrong) is False
    out = capsys.readouterr().out
    assert "wrong on case" in out and "expected rho" in out and part in out


def test_a_wrong_answer_of_no_known_kind_fails_without_a_diagnosis(capsys):
    assert check_spearman(lambda x, y: rho(x, y) + 0.01) is False
    out = capsys.readouterr().out
    assert "wrong on case" in out and "what is wrong" not in out


def test_unwritten_raising_and_non_float_answers_are_reported_not_raised(capsys):
    def unwritten(x, y):
        raise NotImplementedError
    assert check_spearman(unwritten) is False
    assert "not implemented yet" in capsys.readouterr().out
    assert check_spearman(lambda x, y: 1 / 0) is False
    assert "ZeroDivisionError" in capsys.readouterr().out
    assert check_spearman(lambda x, y: "high") is False
    assert "expected a float" in capsys.readouterr().out
    with pytest.raises(TypeError, match="expects a function"):
        check_spearman(0.5)


def test_every_mistake_differs_from_the_right_answer_on_some_case_and_the_cases_have_ties():
    cases = _spearman_cases()
    assert any(len(set(x)) < len(x) for _, x, _ in cases) and any(len(set(y)) < len(y) for _, _, y in cases)
    for what, wrong in SPEARMAN_MISTAKES.items():
        assert any(not np.isclose(wrong(x, y), spearman(x, y)) for _, x, y in cases), what
