"""Notebook 05's section 6.1 exercise checker: a correct Eq. 6.5 attention passes, the usual mistakes fail."""
import numpy as np
import pytest

from vgpl_edu.exercises import check_subgoal_attention
from vgpl_edu.exercises.vln import reference_subgoal


def right(u, mask, f, W_U):
    scores = np.where(mask, u @ (W_U @ f), -np.inf)
    beta = np.exp(scores - scores.max())
    beta /= beta.sum()
    return beta, beta @ u


def test_a_correct_attention_passes_and_wrong_ones_fail(capsys):
    def padding_attended(u, mask, f, W_U):
        return right(u, np.ones_like(mask), f, W_U)

    def no_softmax(u, mask, f, W_U):
        scores = np.where(mask, u @ (W_U @ f), 0.0)
        return scores, scores @ u

    def todo(u, mask, f, W_U):
        raise NotImplementedError

    assert check_subgoal_attention(right)
    assert not check_subgoal_attention(padding_attended) and "padding words" in capsys.readouterr().out
    assert not check_subgoal_attention(no_softmax)
    assert not check_subgoal_attention(todo) and "not implemented yet" in capsys.readouterr().out
    with pytest.raises(TypeError):
        check_subgoal_attention("beta")


def no_mask(u, mask, f, W_U):
    return right(u, np.ones_like(mask), f, W_U)


def mask_after_softmax(u, mask, f, W_U):
    beta, _ = no_mask(u, mask, f, W_U)
    beta = np.where(mask, beta, 0.0)
    return beta, beta @ u


def raw_scores(u, mask, f, W_U):
    scores = np.where(mask, u @ (W_U @ f), 0.0)
    return scores, scores @ u


def divided_by_sum(u, mask, f, W_U):
    scores = np.where(mask, u @ (W_U @ f), 0.0)
    beta = scores / scores.sum()
    return beta, beta @ u


def unweighted_mean(u, mask, f, W_U):
    beta, _ = right(u, mask, f, W_U)
    return beta, u[mask].mean(0)


@pytest.mark.parametrize("fn, part", [
    (no_mask, "the mask is left out"),
    (mask_after_softmax, "the mask is applied after the softmax"),
    (raw_scores, "the softmax is left out"),
    (divided_by_sum, "the scores are divided by their sum instead of a softmax"),
    (unweighted_mean, "u_tilde is the plain mean of the real words"),
])
def test_the_checker_names_the_wrong_part(fn, part, capsys):
    assert not check_subgoal_attention(fn)
    out = capsys.readouterr().out
    assert f"what is wrong: {part}" in out, out
    assert out.count("what is wrong") == 1


def test_an_unrecognised_mistake_is_shown_without_a_guess(capsys):
    def doubled(u, mask, f, W_U):
        beta, u_tilde = right(u, mask, f, W_U)
        return beta, 2 * u_tilde

    assert not check_subgoal_attention(doubled)
    out = capsys.readouterr().out
    assert "u_tilde expected" in out and "what is wrong" not in out


def test_the_reference_by_hand():
    u = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    beta, u_tilde = reference_subgoal(u, np.array([True, True, False]), np.array([1.0]), np.array([[3.0], [0.0]]))
    e = np.exp(3.0)
    np.testing.assert_allclose(beta, [e / (e + 1), 1 / (e + 1), 0.0], rtol=1e-5)
    np.testing.assert_allclose(u_tilde, [e / (e + 1), 1 / (e + 1)], rtol=1e-5)
