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


def test_the_reference_by_hand():
    u = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    beta, u_tilde = reference_subgoal(u, np.array([True, True, False]), np.array([1.0]), np.array([[3.0], [0.0]]))
    e = np.exp(3.0)
    np.testing.assert_allclose(beta, [e / (e + 1), 1 / (e + 1), 0.0], rtol=1e-5)
    np.testing.assert_allclose(u_tilde, [e / (e + 1), 1 / (e + 1)], rtol=1e-5)
