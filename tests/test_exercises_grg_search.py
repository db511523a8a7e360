"""Notebook 04b's exercise checker: a correct graph convolution passes, the usual mistakes fail."""
import numpy as np

from vgpl_edu.agents.scene_priors import GCNLayer, normalized_adjacency
from vgpl_edu.exercises import check_gcn_layer


def test_a_correct_layer_passes_and_wrong_ones_fail(capsys):
    def right(a, h, w):
        a = a + np.eye(len(a))
        d = 1 / np.sqrt(a.sum(axis=1))
        return d[:, None] * a * d[None, :] @ h @ w

    def no_self_loops(a, h, w):
        d = 1 / np.sqrt(np.maximum(a.sum(axis=1), 1e-12))
        return d[:, None] * a * d[None, :] @ h @ w

    def unnormalised(a, h, w):
        return (a + np.eye(len(a))) @ h @ w

    def todo(a, h, w):
        raise NotImplementedError

    assert check_gcn_layer(right)
    assert not check_gcn_layer(no_self_loops) and "self-loops" in capsys.readouterr().out
    assert not check_gcn_layer(unnormalised)
    assert not check_gcn_layer(todo) and "not implemented yet" in capsys.readouterr().out


def test_the_reference_is_the_librarys_layer():
    import torch

    a = np.array([[0, 1], [1, 0]], float)
    layer = GCNLayer(normalized_adjacency(a), 3, 2)
    torch.nn.init.zeros_(layer.linear.bias)
    h = torch.randn(1, 2, 3)
    from vgpl_edu.exercises.grg_search import reference_gcn_layer

    expected = reference_gcn_layer(a, h[0].numpy().astype(float), layer.linear.weight.detach().numpy().T.astype(float))
    assert np.allclose(layer(h)[0].detach().numpy(), expected, atol=1e-5)


def test_the_checker_names_the_wrong_part(capsys):
    def right_adjacency(a):
        return a + np.eye(len(a))

    def no_self_loops(a, h, w):
        d = 1 / np.sqrt(np.maximum(a.sum(axis=1), 1e-12))
        return d[:, None] * a * d[None, :] @ h @ w

    def unnormalised(a, h, w):
        return right_adjacency(a) @ h @ w

    def row_normalised(a, h, w):
        a = right_adjacency(a)
        return a / a.sum(axis=1, keepdims=True) @ h @ w

    def degrees_of_a(a, h, w):
        d = a.sum(axis=1)
        inv = np.where(d > 0, 1 / np.sqrt(np.maximum(d, 1e-12)), 0.0)
        return inv[:, None] * right_adjacency(a) * inv[None, :] @ h @ w

    for fn, words in ((no_self_loops, "the self-loops are missing"), (unnormalised, "the normalisation is missing"),
                      (row_normalised, "the normalisation is one-sided"), (degrees_of_a, "the degrees are those of A")):
        assert not check_gcn_layer(fn)
        out = capsys.readouterr().out
        assert "what is wrong: " + words in out, (fn.__name__, out)
    assert not check_gcn_layer(lambda a, h, w: np.zeros((len(a), w.shape[1])) + 7.0)
    assert "what is wrong" not in capsys.readouterr().out
