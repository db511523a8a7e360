"""Exercise of notebook 05, section 6.1: the high level's attention over the instruction (Eq. 6.5).

The checker never raises on a wrong answer: it prints the first case that fails (expected, got)
and returns False, or prints "correct" and returns True. Where the wrong answer is a common mistake
(`ATTENTION_MISTAKES`: the mask or the softmax left out, ...), the message names it. Only a
`student_fn` that is not callable is an error (TypeError).
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
from torch import nn

from ..agents.vln import attend
from .world_tour import _call, _diagnosis, _require_callable


def reference_subgoal(u: np.ndarray, mask: np.ndarray, f: np.ndarray, W_U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 6.5 with the library's attention: beta_j = softmax_j(u_j^T W_U f) over the words with
    mask True, u~ = sum_j beta_j u_j. u (L, H), mask (L,), f (D,), W_U (H, D)."""
    W = nn.Linear(W_U.shape[1], W_U.shape[0], bias=False)
    with torch.no_grad():
        W.weight.copy_(torch.as_tensor(W_U, dtype=torch.float64).float())
        beta, u_tilde = attend(torch.as_tensor(f, dtype=torch.float32)[None], torch.as_tensor(u, dtype=torch.float32)[None],
                               W, torch.as_tensor(mask)[None])
    return beta[0].numpy().astype(np.float64), u_tilde[0].numpy().astype(np.float64)


def _scores(u: np.ndarray, f: np.ndarray, W_U: np.ndarray) -> np.ndarray:
    """u_j^T W_U f for every word j: (L,)."""
    return np.asarray(u, dtype=np.float64) @ (np.asarray(W_U, dtype=np.float64) @ np.asarray(f, dtype=np.float64))


def _softmax(x: np.ndarray) -> np.ndarray:
    e = np.exp(x - x.max())
    return e / e.sum()


def _sum_normalised(scores: np.ndarray, mask: np.ndarray) -> np.ndarray:
    masked = np.where(mask, scores, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):  # a zero sum: no such answer, nothing to warn about
        return masked / masked.sum()


def _weighted(beta: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return beta, beta @ np.asarray(u, dtype=np.float64)


ATTENTION_MISTAKES: dict[str, Callable] = {
    "the mask is left out: the padding words get weight. Set their scores to -inf before the softmax, so that "
    "beta is 0 on them and sums to 1 over the real words": lambda u, m, f, W: _weighted(_softmax(_scores(u, f, W)), u),
    "the mask is applied after the softmax: the padding words' weights are zeroed but beta no longer sums to 1. "
    "Mask the scores (-inf) before the softmax":
        lambda u, m, f, W: _weighted(np.where(m, _softmax(_scores(u, f, W)), 0.0), u),
    "the softmax is left out: beta is the raw scores u_j^T W_U f. beta_j = softmax_j of the scores "
    "(exp, then divided by their sum): positive, summing to 1":
        lambda u, m, f, W: _weighted(np.where(m, _scores(u, f, W), 0.0), u),
    "the scores are divided by their sum instead of a softmax: take exp of the scores first (softmax), "
    "else a negative score gives a negative weight":
        lambda u, m, f, W: _weighted(_sum_normalised(_scores(u, f, W), m), u),
    "u_tilde is the plain mean of the real words: it must be the beta-weighted sum sum_j beta_j u_j":
        lambda u, m, f, W: (_softmax(np.where(m, _scores(u, f, W), -np.inf)), np.asarray(u, float)[m].mean(0)),
}
"""what is wrong -> Eq. 6.5 with that mistake (the message `check_subgoal_attention` prints where a wrong
answer equals one of them on every case)"""


def _same_answer(got, wrong) -> bool:
    beta, u_tilde = (np.asarray(x, dtype=np.float64) for x in got)
    return all(a.shape == b.shape and np.allclose(a, b, atol=1e-5) for a, b in ((beta, wrong[0]), (u_tilde, wrong[1])))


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
    cases = _cases()
    for case, args in cases:
        ok, got = _call(student_fn, tuple(np.copy(a) for a in args), {}, case)
        if not ok:
            return False
        try:
            beta, u_tilde = (np.asarray(x, dtype=np.float64) for x in got)
        except (TypeError, ValueError):
            print(f"wrong on case {case!r}: return (beta, u_tilde), two arrays; got {got!r}")
            return False
        want_beta, want_u = reference_subgoal(*args)
        for name, value, want in (("beta", beta, want_beta), ("u_tilde", u_tilde, want_u)):
            if value.shape != want.shape or not np.allclose(value, want, atol=1e-5):
                why = _diagnosis(student_fn, [a for _, a in cases], ATTENTION_MISTAKES, _same_answer,
                                 copy=lambda a: tuple(np.copy(x) for x in a))
                weighs_padding = name == "beta" and value.shape == want.shape and np.any(np.abs(value[~args[1]]) > 1e-6)
                padded = " (padding words must get weight 0)" if weighs_padding else ""
                print(f"wrong on case {case!r}: {name} expected {np.round(want, 4)}, got {np.round(value, 4)}"
                      f"{padded}{why}")
                return False
    print(f"correct: the attention of Eq. 6.5 matches on {len(cases)} cases")
    return True
