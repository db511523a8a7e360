"""Exercise of notebook 05, section 6.1: the high level's attention over the instruction (Eq. 6.5).

The checker never raises on a wrong answer: it prints the first case that fails (expected, got)
and returns False, or prints "correct" and returns True. Only a `student_fn` that is not callable
is an error (TypeError).
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
from torch import nn

from ..agents.vln import attend
from .world_tour import _call, _require_callable


def reference_subgoal(u: np.ndarray, mask: np.ndarray, f: np.ndarray, W_U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 6.5 with the library's attention: beta_j = softmax_j(u_j^T W_U f) over the words with
    mask True, u~ = sum_j beta_j u_j. u (L, H), mask (L,), f (D,), W_U (H, D)."""
    W = nn.Linear(W_U.shape[1], W_U.shape[0], bias=False)
    with torch.no_grad():
        W.weight.copy_(torch.as_tensor(W_U, dtype=torch.float64).float())
        beta, u_tilde = attend(torch.as_tensor(f, dtype=torch.float32)[None], torch.as_tensor(u, dtype=torch.float32)[None],
                               W, torch.as_tensor(mask)[None])
    return beta[0].numpy().astype(np.float64), u_tilde[0].numpy().astype(np.float64)


def _cases() -> list[tuple[str, tuple]]:
    rng = np.random.default_rng(65)
    hand = (np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]), np.array([True, True, True]), np.array([2.0]),
            np.array([[1.0], [0.0]]))  # scores u_j^T W_U f = 2, 0, 2
    padded = (rng.normal(size=(5, 3)), np.array([True, True, True, False, False]), rng.normal(size=4),
              rng.normal(size=(3, 4)))
    out = [("by hand: three words, two tied", hand), ("two padding words at the end", padded)]
    for k in range(3):
        L, H, D = int(rng.integers(2, 9)), int(rng.integers(1, 6)), int(rng.integers(1, 6))
        mask = np.ones(L, dtype=bool)
        mask[int(rng.integers(1, L + 1)):] = False
        out.append((f"random {k + 1}", (rng.normal(size=(L, H)), mask, rng.normal(size=D), rng.normal(size=(H, D)))))
    return out


def check_subgoal_attention(student_fn: Callable) -> bool:
    """Check `student_fn(u, mask, f, W_U) -> (beta, u_tilde)` (numpy arrays: u (L, H) the encoded
    words, mask (L,) True on real words, f (D,) what the agent sees, W_U (H, D)) against Eq. 6.5."""
    _require_callable(student_fn, "check_subgoal_attention")
    for case, args in _cases():
        ok, got = _call(student_fn, tuple(np.copy(a) for a in args), {}, case)
        if not ok:
            return False
        try:
            beta, u_tilde = (np.asarray(x, dtype=np.float64) for x in got)
        except (TypeError, ValueError):
            print(f"wrong on case {case!r}: return (beta, u_tilde), two arrays; got {got!r}")
            return False
        want_beta, want_u = reference_subgoal(*args)
        if beta.shape != want_beta.shape or not np.allclose(beta, want_beta, atol=1e-5):
            hint = " (padding words must get weight 0)" if beta.shape == want_beta.shape and np.any(
                beta[~args[1]] > 1e-6) else ""
            print(f"wrong on case {case!r}: beta expected {np.round(want_beta, 4)}, got {np.round(beta, 4)}{hint}")
            return False
        if u_tilde.shape != want_u.shape or not np.allclose(u_tilde, want_u, atol=1e-5):
            print(f"wrong on case {case!r}: u_tilde expected {np.round(want_u, 4)}, got {np.round(u_tilde, 4)}")
            return False
    print(f"correct: the attention of Eq. 6.5 matches on {len(_cases())} cases")
    return True
