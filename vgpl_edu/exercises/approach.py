"""Exercises of notebook 03 (the generalizable approach policy): Eq. 4.1, and GAPLE's state
built from a segmentation, a depth image and a target.

A checker never raises on a wrong answer: it prints the first case that fails and returns False;
it prints "correct" and returns True when every case matches the library. Where the answer is a
common mistake (Eq. 4.1 without its depth term or with lambda on the wrong term; the state's
streams in the wrong order, its target mask or its depth missing, the depth not scaled), it names
the part that is wrong: each mistake is a formula compared with the answer on every case
(`world_tour._diagnosis`; `LOSS_MISTAKES`, `STATE_MISTAKES`). A function that still raises
NotImplementedError gets a hint; a `student_fn` that is not callable is a TypeError.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from ..agents.gaple import attention_mask
from ..envs.observations import resize_area
from ..vision.segdepth import segdepth_loss
from ..world.catalog import label_of
from .world_tour import _call, _diagnosis, _float_matches, _require_callable


# ---------------------------------------------------------------------------- Eq. 4.1
def _loss_cases() -> list[tuple[str, tuple]]:
    """(name, (seg_logits, seg_target, depth_pred, depth_target, lam))."""
    cases = [("one pixel, right class, exact depth",
              (torch.tensor([[[[3.0]], [[0.0]]]]), torch.tensor([[[0]]]), torch.tensor([[[2.0]]]),
               torch.tensor([[[2.0]]]), 0.01)),
             ("two pixels, one wrong, depth off by 1 m",
              (torch.tensor([[[[2.0, 0.0]], [[0.0, 1.0]]]]), torch.tensor([[[0, 0]]]), torch.tensor([[[1.0, 3.0]]]),
               torch.tensor([[[2.0, 3.0]]]), 0.01)),
             ("lambda = 1", (torch.tensor([[[[0.5]], [[0.5]]]]), torch.tensor([[[1]]]), torch.tensor([[[0.0]]]),
                             torch.tensor([[[3.0]]]), 1.0))]
    rng = np.random.default_rng(41)
    for i in range(4):
        b, c, h, w = 2, int(rng.integers(2, 6)), int(rng.integers(2, 5)), int(rng.integers(2, 5))
        cases.append((f"random batch {i + 1} ({b} x {c} classes x {h} x {w})",
                      (torch.tensor(rng.normal(size=(b, c, h, w)), dtype=torch.float32),
                       torch.tensor(rng.integers(c, size=(b, h, w))),
                       torch.tensor(rng.uniform(0, 10, (b, h, w)), dtype=torch.float32),
                       torch.tensor(rng.uniform(0, 10, (b, h, w)), dtype=torch.float32), float(rng.choice([0.01, 0.1])))))
    return cases


def _ce(s, t):
    return F.cross_entropy(s, t.long())


def _mse(d, dt):
    return (d - dt).pow(2).mean()


LOSS_MISTAKES: dict[str, Callable] = {
    "the depth term is missing: your loss is Eq. 4.1's cross entropy alone (add lambda times the mean squared "
    "depth error)": lambda s, t, d, dt, lam: _ce(s, t),
    "the segmentation term is missing: your loss is lambda times the depth error alone (add the mean pixel cross "
    "entropy)": lambda s, t, d, dt, lam: lam * _mse(d, dt),
    "lambda is on the wrong term: your loss is lambda x cross entropy + the depth error; Eq. 4.1 weighs the depth "
    "term, L = CE + lambda MSE": lambda s, t, d, dt, lam: lam * _ce(s, t) + _mse(d, dt),
    "lambda is missing: your loss is cross entropy + the depth error (lambda = 1); multiply the depth term by lam":
        lambda s, t, d, dt, lam: _ce(s, t) + _mse(d, dt),
    "the depth error is absolute, not squared: Eq. 4.1 averages ||d_i - d*_i||^2":
        lambda s, t, d, dt, lam: _ce(s, t) + lam * (d - dt).abs().mean(),
    "the depth term is summed over the pixels, not averaged (its 1/N)":
        lambda s, t, d, dt, lam: _ce(s, t) + lam * (d - dt).pow(2).sum(),
    "the cross entropy is summed over the pixels, not averaged (its 1/N)":
        lambda s, t, d, dt, lam: F.cross_entropy(s, t.long(), reduction="sum") + lam * _mse(d, dt),
}
"""what is wrong -> Eq. 4.1 with that mistake (`check_segdepth_loss` names the first that is the answer)"""


def _fresh_tensors(args: tuple) -> tuple:
    return tuple(a.clone() if isinstance(a, torch.Tensor) else a for a in args)


def _same_value(got: Any, expected: Any) -> bool:
    return math.isclose(float(got), float(expected), rel_tol=1e-5, abs_tol=1e-7)


def check_segdepth_loss(student_fn: Callable) -> bool:
    """Check `student_fn(seg_logits, seg_target, depth_pred, depth_target, lam)` against Eq. 4.1:
    the mean pixel cross entropy plus lam times the mean squared depth error."""
    _require_callable(student_fn, "check_segdepth_loss")
    cases = _loss_cases()
    for case, args in cases:
        ok, got = _call(student_fn, _fresh_tensors(args), {}, case)
        got = got.detach() if isinstance(got, torch.Tensor) else got
        if not ok:
            return False
        expected = float(segdepth_loss(*args[:4], lam=args[4]))
        try:
            right = math.isclose(float(got), expected, rel_tol=1e-9, abs_tol=1e-12)
        except (TypeError, ValueError):
            right = False
        if not right:  # print the case, and the part that is wrong where a known mistake is the answer
            why = _diagnosis(student_fn, [a for _, a in cases], LOSS_MISTAKES, _same_value, _fresh_tensors)
            _float_matches(case, got, expected, detail=why)
            return False
    print(f"correct: Eq. 4.1 matches on {len(cases)} cases")
    return True


# ---------------------------------------------------------------------------- GAPLE's state
def reference_state(semantic_frames: np.ndarray, depth_frames: np.ndarray, target: str,
                    max_depth: float = 10.0) -> np.ndarray:
    """GAPLE's state of Figure 4.3 from H full-size frames: the attention masks and the depths, each
    area-resized to 10 x 10 (depth / max_depth), flattened and joined: (2 * H * 100,)."""
    masks = resize_area(attention_mask(semantic_frames, target))
    depth = resize_area(np.asarray(depth_frames, np.float32)) / np.float32(max_depth)
    return np.concatenate([masks.reshape(-1), depth.reshape(-1)])


def _stream(frames: np.ndarray) -> np.ndarray:
    """H frames area-resized to 10 x 10 and flattened (H * 100,)."""
    return resize_area(np.asarray(frames, np.float32)).reshape(-1)


STATE_MISTAKES: dict[str, Callable] = {
    "the streams are in the wrong order: GAPLE's state is the H attention masks first, then the H depths":
        lambda sem, d, t: np.concatenate([_stream(d) / 10.0, _stream(attention_mask(sem, t))]),
    "the frames are interleaved (mask, depth, mask, depth, ...): the state is all H masks, then all H depths":
        lambda sem, d, t: np.concatenate([reference_state(sem[i:i + 1], d[i:i + 1], t) for i in range(len(sem))]),
    "the attention mask, the target's channel, is missing: your state holds the depths only":
        lambda sem, d, t: _stream(d) / 10.0,
    "the depth channel is missing: your state holds the attention masks only":
        lambda sem, d, t: _stream(attention_mask(sem, t)),
    "the depths are not divided by the camera's 10 m range":
        lambda sem, d, t: np.concatenate([_stream(attention_mask(sem, t)), _stream(d)]),
    "the mask is not the target's: it is 1 wherever any object is (label > 0), where the attention mask is 1 only "
    "on the target's label": lambda sem, d, t: np.concatenate([_stream(np.asarray(sem) > 0), _stream(d) / 10.0]),
    "the mask is inverted: 1 where the target is not": lambda sem, d, t: np.concatenate(
        [_stream(1.0 - attention_mask(sem, t)), _stream(d) / 10.0]),
}
"""what is wrong -> GAPLE's state with that mistake (`check_attention_state` names the first that is the answer)"""


def _same_state(got: Any, expected: np.ndarray) -> bool:
    value = np.asarray(got, dtype=np.float64).reshape(-1)
    return value.shape == expected.shape and bool(np.allclose(value, expected, atol=1e-5))


def _fresh_arrays(args: tuple) -> tuple:
    return tuple(np.copy(a) if isinstance(a, np.ndarray) else a for a in args)


def check_attention_state(student_fn: Callable) -> bool:
    """Check `student_fn(semantic_frames, depth_frames, target)` ((H, 48, 64) labels, (H, 48, 64)
    metres, a category name) against GAPLE's state: 10 x 10 attention masks, then 10 x 10 depth / 10 m."""
    _require_callable(student_fn, "check_attention_state")
    rng = np.random.default_rng(43)
    cases = []
    for i, (h, target) in enumerate(((1, "tv"), (8, "sofa"), (8, "fridge"))):
        sem = rng.choice([0, 1, 2, label_of("tv"), label_of("sofa"), label_of("fridge")], size=(h, 48, 64)).astype(np.uint8)
        cases.append((f"{h} frame(s), target {target}", (sem, rng.uniform(0, 10, (h, 48, 64)).astype(np.float32), target)))
    why = lambda: _diagnosis(student_fn, [a for _, a in cases], STATE_MISTAKES, _same_state,  # noqa: E731
                             _fresh_arrays)
    for case, args in cases:
        ok, got = _call(student_fn, _fresh_arrays(args), {}, case)
        if not ok:
            return False
        expected = reference_state(*args)
        try:
            value = None if got is None else np.asarray(got, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            value = None
        if value is None or value.shape != expected.shape:
            print(f"wrong on case {case!r}: expected {expected.shape[0]} numbers (masks then depths), got "
                  f"{None if value is None else value.shape}{why()}")
            return False
        if not np.allclose(value, expected, atol=1e-5):
            half = expected.size // 2
            where = "the masks" if not np.allclose(value[:half], expected[:half], atol=1e-5) else "the depths"
            print(f"wrong on case {case!r}: {where} differ (first {half} numbers: masks, then depths){why()}")
            return False
    print(f"correct: GAPLE's state matches on {len(cases)} cases")
    return True
