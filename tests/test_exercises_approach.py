"""The checkers of notebook 03 accept the library's answers and reject wrong ones."""
import math
import re

import numpy as np
import pytest
import torch.nn.functional as F

from vgpl_edu.exercises import check_attention_state, check_segdepth_loss
from vgpl_edu.envs.observations import resize_area
from vgpl_edu.exercises.approach import reference_state
from vgpl_edu.world.catalog import label_of


def approx(x):
    return pytest.approx(x, abs=2e-6)  # the message has 6 decimals of a float32 loss


def reported(out):
    """(case, expected, got, what is wrong or None) of a checker's message."""
    first, _, rest = out.strip().partition("\n")
    m = re.fullmatch(r"wrong on case '(.+)': expected (-?[0-9.]+), got (-?[0-9.]+)", first)
    assert m, out
    why = re.fullmatch(r"\s*what is wrong: (.+)", rest)
    assert rest == "" or why, out
    return m[1], float(m[2]), float(m[3]), why[1] if why else None


def test_segdepth_loss_checker(capsys):
    assert check_segdepth_loss(lambda s, t, d, dt, lam: F.cross_entropy(s, t) + lam * ((d - dt) ** 2).mean())
    assert "correct: Eq. 4.1 matches on 7 cases" in capsys.readouterr().out
    # Hand values of the checker's cases. "two pixels": CE = (log(1 + e^-2) + log(1 + e)) / 2 = 0.720095,
    # depth errors (1, 0) m, lam 0.01; "lambda = 1": CE = log 2, depth error 3 m, lam 1.
    ce2 = (math.log1p(math.exp(-2)) + math.log1p(math.e)) / 2

    # the absolute error: equal to the squared one on the first two cases (errors 0 and 1 m), not on the third
    assert not check_segdepth_loss(lambda s, t, d, dt, lam: F.cross_entropy(s, t) + lam * (d - dt).abs().mean())
    case, expected, got, why = reported(capsys.readouterr().out)
    assert (case, expected, got) == ("lambda = 1", approx(math.log(2) + 9), approx(math.log(2) + 3))
    assert why.startswith("the depth error is absolute, not squared")
    # the squared error summed, not averaged: right on every one-pixel case, wrong on the two pixels
    assert not check_segdepth_loss(lambda s, t, d, dt, lam: F.cross_entropy(s, t) + lam * ((d - dt) ** 2).sum())
    case, expected, got, why = reported(capsys.readouterr().out)
    assert (case, expected, got) == ("two pixels, one wrong, depth off by 1 m", approx(ce2 + 0.005), approx(ce2 + 0.01))
    assert why == "the depth term is summed over the pixels, not averaged (its 1/N)"

    def todo(*args):
        raise NotImplementedError
    assert not check_segdepth_loss(todo)
    assert "not implemented yet" in capsys.readouterr().out


@pytest.mark.parametrize("wrong, first_case, part", [
    (lambda s, t, d, dt, lam: F.cross_entropy(s, t), "two pixels, one wrong, depth off by 1 m",
     "the depth term is missing"),
    (lambda s, t, d, dt, lam: lam * ((d - dt) ** 2).mean(), "one pixel, right class, exact depth",
     "the segmentation term is missing"),
    (lambda s, t, d, dt, lam: lam * F.cross_entropy(s, t) + ((d - dt) ** 2).mean(),
     "one pixel, right class, exact depth", "lambda is on the wrong term"),
    (lambda s, t, d, dt, lam: F.cross_entropy(s, t) + ((d - dt) ** 2).mean(), "two pixels, one wrong, depth off by 1 m",
     "lambda is missing"),
    (lambda s, t, d, dt, lam: F.cross_entropy(s, t, reduction="sum") + lam * ((d - dt) ** 2).mean(),
     "two pixels, one wrong, depth off by 1 m", "the cross entropy is summed over the pixels"),
])
def test_segdepth_loss_checker_names_the_wrong_part(capsys, wrong, first_case, part):
    assert not check_segdepth_loss(wrong)
    case, _, _, why = reported(capsys.readouterr().out)
    assert case == first_case and why.startswith(part), why


def test_segdepth_loss_checker_without_a_known_mistake(capsys):
    """An answer that is none of the known mistakes gets the failing case alone, no guess."""
    assert not check_segdepth_loss(lambda s, t, d, dt, lam: F.cross_entropy(s, t) + lam * ((d - dt) ** 2).mean() + 0.1)
    assert reported(capsys.readouterr().out)[3] is None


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
    assert capsys.readouterr().out.strip() == ("wrong on case '1 frame(s), target tv': the depths differ "
                                               "(first 100 numbers: masks, then depths)\n"
                                               "  what is wrong: the depths are not divided by the camera's 10 m range")
    assert not check_attention_state(lambda s, d, t: np.zeros(2 * len(s) * 100))  # no known mistake: no guess
    assert capsys.readouterr().out.strip() == ("wrong on case '1 frame(s), target tv': the masks differ "
                                               "(first 100 numbers: masks, then depths)")
    # the mask sampled at the cell centres instead of area-averaged
    def centres(s, d, t):
        mask = s[:, 2::5, 3::6][:, :10, :10] == label_of(t)
        return np.concatenate([mask.astype(float).ravel(), reference_state(s, d, t)[len(s) * 100:]])

    assert not check_attention_state(centres)
    assert "wrong on case '1 frame(s), target tv': the masks differ" in capsys.readouterr().out


def _any_object(s, d, t):
    mask = resize_area((s > 0).astype(np.float32)).ravel()
    return np.concatenate([mask, reference_state(s, d, t)[len(s) * 100:]])


@pytest.mark.parametrize("wrong, message", [
    # depths first, then masks
    (lambda s, d, t: np.concatenate(np.split(reference_state(s, d, t), 2)[::-1]),
     "wrong on case '1 frame(s), target tv': the masks differ (first 100 numbers: masks, then depths)\n"
     "  what is wrong: the streams are in the wrong order: GAPLE's state is the H attention masks first, then the H "
     "depths"),
    # frame by frame (mask, depth, mask, depth, ...): the same as the state on one frame, wrong on eight
    (lambda s, d, t: np.concatenate([reference_state(s[i:i + 1], d[i:i + 1], t) for i in range(len(s))]),
     "wrong on case '8 frame(s), target sofa': the masks differ (first 800 numbers: masks, then depths)\n"
     "  what is wrong: the frames are interleaved (mask, depth, mask, depth, ...): the state is all H masks, then "
     "all H depths"),
    # the target's mask left out: the depths alone
    (lambda s, d, t: reference_state(s, d, t)[len(s) * 100:],
     "wrong on case '1 frame(s), target tv': expected 200 numbers (masks then depths), got (100,)\n"
     "  what is wrong: the attention mask, the target's channel, is missing: your state holds the depths only"),
    (lambda s, d, t: reference_state(s, d, t)[:len(s) * 100],
     "wrong on case '1 frame(s), target tv': expected 200 numbers (masks then depths), got (100,)\n"
     "  what is wrong: the depth channel is missing: your state holds the attention masks only"),
    (_any_object,
     "wrong on case '1 frame(s), target tv': the masks differ (first 100 numbers: masks, then depths)\n"
     "  what is wrong: the mask is not the target's: it is 1 wherever any object is (label > 0), where the "
     "attention mask is 1 only on the target's label"),
])
def test_attention_state_checker_names_the_wrong_part(capsys, wrong, message):
    assert not check_attention_state(wrong)
    assert capsys.readouterr().out.strip() == message
