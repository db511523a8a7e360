"""The checkers of notebook 03 accept the library's answers and reject wrong ones."""
import math
import re

import numpy as np
import pytest
import torch.nn.functional as F

from vgpl_edu.exercises import check_attention_state, check_segdepth_loss
from vgpl_edu.exercises.approach import reference_state
from vgpl_edu.world.catalog import label_of


def approx(x):
    return pytest.approx(x, abs=2e-6)  # the message has 6 decimals of a float32 loss


def test_segdepth_loss_checker(capsys):
    assert check_segdepth_loss(lambda s, t, d, dt, lam: F.cross_entropy(s, t) + lam * ((d - dt) ** 2).mean())
    assert "correct: Eq. 4.1 matches on 7 cases" in capsys.readouterr().out
    # Hand values of the checker's cases. "two pixels": CE = (log(1 + e^-2) + log(1 + e)) / 2 = 0.720095,
    # depth errors (1, 0) m, lam 0.01; "lambda = 1": CE = log 2, depth error 3 m, lam 1.
    ce2 = (math.log1p(math.exp(-2)) + math.log1p(math.e)) / 2

    def reported(out):  # (case, expected, got) of the checker's message
        m = re.fullmatch(r"wrong on case '(.+)': expected (-?[0-9.]+), got (-?[0-9.]+)", out.strip())
        assert m, out
        return m[1], float(m[2]), float(m[3])

    # the absolute error: equal to the squared one on the first two cases (errors 0 and 1 m), not on the third
    assert not check_segdepth_loss(lambda s, t, d, dt, lam: F.cross_entropy(s, t) + lam * (d - dt).abs().mean())
    assert reported(capsys.readouterr().out) == ("lambda = 1", approx(math.log(2) + 9), approx(math.log(2) + 3))
    # the squared error summed, not averaged: right on every one-pixel case, wrong on the two pixels
    assert not check_segdepth_loss(lambda s, t, d, dt, lam: F.cross_entropy(s, t) + lam * ((d - dt) ** 2).sum())
    assert reported(capsys.readouterr().out) == ("two pixels, one wrong, depth off by 1 m", approx(ce2 + 0.005),
                                                 approx(ce2 + 0.01))
    assert not check_segdepth_loss(lambda s, t, d, dt, lam: F.cross_entropy(s, t))  # no depth term
    assert reported(capsys.readouterr().out) == ("two pixels, one wrong, depth off by 1 m", approx(ce2 + 0.005),
                                                 approx(ce2))

    def todo(*args):
        raise NotImplementedError
    assert not check_segdepth_loss(todo)
    assert "not implemented yet" in capsys.readouterr().out


def test_reference_state_by_hand():
    """Two 48 x 64 frames: the 16 left columns of frame 0 show a tv (a sofa beside it), all of frame 1 does;
    depth 2 m left, 8 m right in frame 0, 10 m in frame 1. Area-averaged to 10 x 10, an output column
    covers 6.4 input columns: columns 0-1 all tv, column 2 half tv (12.8..19.2), 3-9 none."""
    sem = np.zeros((2, 48, 64), np.uint8)
    sem[0, :, :16], sem[0, :, 16:40], sem[1] = label_of("tv"), label_of("sofa"), label_of("tv")
    depth = np.full((2, 48, 64), 10.0, np.float32)
    depth[0, :, :32], depth[0, :, 32:] = 2.0, 8.0
    state = reference_state(sem, depth, "tv")
    mask0 = np.tile([1, 1, 0.5, 0, 0, 0, 0, 0, 0, 0], (10, 1))
    depth0 = np.tile([0.2] * 5 + [0.8] * 5, (10, 1))
    expected = np.concatenate([mask0.ravel(), np.ones(100), depth0.ravel(), np.ones(100)])  # masks, then depths
    assert state.shape == (400,) and np.allclose(state, expected, atol=1e-6)
    assert np.allclose(reference_state(sem, depth, "sofa")[:10], [0, 0, 0.5, 1, 1, 1, 0.25, 0, 0, 0], atol=1e-6)


def test_attention_state_checker(capsys):
    assert check_attention_state(reference_state)
    assert "correct: GAPLE's state matches on 3 cases" in capsys.readouterr().out
    assert not check_attention_state(lambda s, d, t: reference_state(s, d, t, max_depth=1.0))  # depth not scaled
    assert capsys.readouterr().out.strip() == "wrong on case '1 frame(s), target tv': the depths differ " \
        "(first 100 numbers: masks, then depths)"
    assert not check_attention_state(lambda s, d, t: np.zeros(2 * len(s) * 100))
    assert "wrong on case '1 frame(s), target tv': the masks differ" in capsys.readouterr().out
    flipped = lambda s, d, t: np.concatenate(np.split(reference_state(s, d, t), 2)[::-1])  # noqa: E731
    assert not check_attention_state(flipped)
    assert "wrong on case '1 frame(s), target tv': the masks differ" in capsys.readouterr().out
    # frame by frame (mask, depth, mask, depth, ...): the same as the state on one frame, wrong on eight
    interleaved = lambda s, d, t: np.concatenate([reference_state(s[i:i + 1], d[i:i + 1], t)  # noqa: E731
                                                  for i in range(len(s))])
    assert not check_attention_state(interleaved)
    assert "wrong on case '8 frame(s), target sofa': the masks differ" in capsys.readouterr().out
    # the mask sampled at the cell centres instead of area-averaged
    def centres(s, d, t):
        mask = s[:, 2::5, 3::6][:, :10, :10] == label_of(t)
        return np.concatenate([mask.astype(float).ravel(), reference_state(s, d, t)[len(s) * 100:]])

    assert not check_attention_state(centres)
    assert "wrong on case '1 frame(s), target tv': the masks differ" in capsys.readouterr().out
    assert not check_attention_state(lambda s, d, t: reference_state(s, d, t)[:100])
    assert "expected 200 numbers (masks then depths), got (100,)" in capsys.readouterr().out
