"""Exercises of notebook 03 (the generalizable approach policy): Eq. 4.1, and GAPLE's state
built from a segmentation, a depth image and a target.

A checker never raises on a wrong answer: it prints the first case that fails and returns False;
it prints "correct" and returns True when every case matches the library. A function that still
raises NotImplementedError gets a hint; a `student_fn` that is not callable is a TypeError.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from ..agents.gaple import attention_mask
from ..envs.observations import resize_area
from ..vision.segdepth import segdepth_loss
from ..world.catalog import label_of
from .world_tour import _call, _float_matches, _require_callable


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


def check_segdepth_loss(student_fn: Callable) -> bool:
    """Check `student_fn(seg_logits, seg_target, depth_pred, depth_target, lam)` against Eq. 4.1:
    the mean pixel cross entropy plus lam times the mean squared depth error."""
    _require_callable(student_fn, "check_segdepth_loss")
    for case, args in _loss_cases():
        ok, got = _call(student_fn, tuple(a.clone() if isinstance(a, torch.Tensor) else a for a in args), {}, case)
        got = got.detach() if isinstance(got, torch.Tensor) else got
        if not ok or not _float_matches(case, got, float(segdepth_loss(*args[:4], lam=args[4])), detail=""):
            return False
    print(f"correct: Eq. 4.1 matches on {len(_loss_cases())} cases")
    return True


# ---------------------------------------------------------------------------- GAPLE's state
def reference_state(semantic_frames: np.ndarray, depth_frames: np.ndarray, target: str,
                    max_depth: float = 10.0) -> np.ndarray:
    """GAPLE's state of Figure 4.3 from H full-size frames: the attention masks and the depths, each
    area-resized to 10 x 10 (depth / max_depth), flattened and joined: (2 * H * 100,)."""
    masks = resize_area(attention_mask(semantic_frames, target))
    depth = resize_area(np.asarray(depth_frames, np.float32)) / np.float32(max_depth)
    return np.concatenate([masks.reshape(-1), depth.reshape(-1)])


def check_attention_state(student_fn: Callable) -> bool:
    """Check `student_fn(semantic_frames, depth_frames, target)` ((H, 48, 64) labels, (H, 48, 64)
    metres, a category name) against GAPLE's state: 10 x 10 attention masks, then 10 x 10 depth / 10 m."""
    _require_callable(student_fn, "check_attention_state")
    rng = np.random.default_rng(43)
    cases = []
    for i, (h, target) in enumerate(((1, "tv"), (8, "sofa"), (8, "fridge"))):
        sem = rng.choice([0, 1, 2, label_of("tv"), label_of("sofa"), label_of("fridge")], size=(h, 48, 64)).astype(np.uint8)
        cases.append((f"{h} frame(s), target {target}", (sem, rng.uniform(0, 10, (h, 48, 64)).astype(np.float32), target)))
    for case, args in cases:
        ok, got = _call(student_fn, tuple(np.copy(a) if isinstance(a, np.ndarray) else a for a in args), {}, case)
        if not ok:
            return False
        expected = reference_state(*args)
        value = np.asarray(got, dtype=np.float64).reshape(-1) if got is not None else None
        if value is None or value.shape != expected.shape:
            print(f"wrong on case {case!r}: expected {expected.shape[0]} numbers (masks then depths), got "
                  f"{None if value is None else value.shape}")
            return False
        if not np.allclose(value, expected, atol=1e-5):
            where = "the masks" if not np.allclose(value[:expected.size // 2], expected[:expected.size // 2], atol=1e-5) \
                else "the depths"
            print(f"wrong on case {case!r}: {where} differ (first {expected.size // 2} numbers: masks, then depths)")
            return False
    print(f"correct: GAPLE's state matches on {len(cases)} cases")
    return True
