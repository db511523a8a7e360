"""The checkers of notebook 03 accept the library's answers and reject wrong ones."""
import numpy as np
import torch
import torch.nn.functional as F

from vgpl_edu.exercises import check_attention_state, check_segdepth_loss
from vgpl_edu.exercises.approach import reference_state


def test_segdepth_loss_checker(capsys):
    assert check_segdepth_loss(lambda s, t, d, dt, lam: F.cross_entropy(s, t) + lam * ((d - dt) ** 2).mean())
    assert not check_segdepth_loss(lambda s, t, d, dt, lam: F.cross_entropy(s, t) + lam * (d - dt).abs().mean())
    assert not check_segdepth_loss(lambda s, t, d, dt, lam: F.cross_entropy(s, t))  # no depth term
    def todo(*args):
        raise NotImplementedError
    assert not check_segdepth_loss(todo)
    assert "not implemented yet" in capsys.readouterr().out


def test_attention_state_checker():
    assert check_attention_state(reference_state)
    assert not check_attention_state(lambda s, d, t: reference_state(s, d, t, max_depth=1.0))  # depth not scaled
    assert not check_attention_state(lambda s, d, t: np.zeros(2 * len(s) * 100))
    flipped = lambda s, d, t: np.concatenate(np.split(reference_state(s, d, t), 2)[::-1])  # noqa: E731
    assert not check_attention_state(flipped)
    assert torch.is_tensor(torch.as_tensor(reference_state(np.zeros((1, 48, 64), np.uint8), np.ones((1, 48, 64)), "tv")))
