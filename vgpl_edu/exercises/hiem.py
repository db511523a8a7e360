"""Exercises of notebook 02 (HIEM): the extrinsic 1-step return of Eq. 3.2, the termination loss
of Eq. 3.5, and alpha's schedule.

A checker never raises on a wrong answer: it prints the first case that fails (inputs,
expected, got) and returns False; it prints "correct" and returns True when every case matches
the library. A function that still raises NotImplementedError gets a hint. Only a `student_fn`
that is not callable is an error (TypeError).
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from ..agents.common import extrinsic_target, termination_loss
from ..agents.hiem import alpha_schedule
from .world_tour import _call, _float_matches, _require_callable


def _tensor_matches(case: str, got, expected: torch.Tensor) -> bool:
    try:
        value = torch.as_tensor(got, dtype=torch.float32)
    except (TypeError, ValueError, RuntimeError):
        print(f"wrong on case {case!r}: expected a tensor of shape {tuple(expected.shape)}, got {got!r}")
        return False
    if value.shape != expected.shape or not torch.allclose(value, expected, atol=1e-6):
        print(f"wrong on case {case!r}: expected {expected.tolist()}, got {value.tolist()}")
        return False
    return True


# ---------------------------------------------------------------------------- Eq. 3.2
def _target_cases() -> list[tuple[str, tuple]]:
    """(name, (reward, done, gamma, beta_next, q_next_option, q_next_best)), each a batch."""
    T = lambda *v: torch.tensor(v, dtype=torch.float32)  # noqa: E731
    cases = [
        ("the option goes on for sure (beta' = 0)", (T(0.0), T(0.0), 0.99, T(0.0), T(0.5), T(0.9))),
        ("the option ends for sure (beta' = 1): the best option's value",
         (T(0.0), T(0.0), 0.99, T(1.0), T(0.5), T(0.9))),
        ("half and half", (T(0.0), T(0.0), 0.9, T(0.5), T(0.2), T(0.6))),
        ("the goal reached: the reward alone", (T(1.0), T(1.0), 0.99, T(0.3), T(0.7), T(0.8))),
        ("a batch of three", (T(0.0, 1.0, 0.0), T(0.0, 1.0, 0.0), 0.95, T(0.1, 0.5, 0.9), T(0.4, 0.2, 0.3),
                              T(0.6, 0.9, 0.5))),
    ]
    rng = np.random.default_rng(32)
    for i in range(5):
        n = int(rng.integers(1, 9))
        done = torch.tensor(rng.random(n) < 0.3, dtype=torch.float32)
        cases.append((f"random batch {i + 1} (B = {n})", (done.clone(), done, float(rng.uniform(0.5, 1.0)),
                                                           torch.tensor(rng.random(n), dtype=torch.float32),
                                                           torch.tensor(rng.random(n), dtype=torch.float32),
                                                           torch.tensor(rng.random(n) + 0.5, dtype=torch.float32))))
    return cases


def check_extrinsic_target(student_fn: Callable) -> bool:
    """Check `student_fn(reward, done, gamma, beta_next, q_next_option, q_next_best)` against
    Eq. 3.2: r + gamma (1 - done) [(1 - beta') Q_h^e(s', sg) + beta' V_h^e(s')]."""
    _require_callable(student_fn, "check_extrinsic_target")
    for case, args in _target_cases():
        ok, got = _call(student_fn, tuple(a.clone() if isinstance(a, torch.Tensor) else a for a in args), {}, case)
        if not ok or not _tensor_matches(case, got, extrinsic_target(*args)):
            return False
    print(f"correct: Eq. 3.2's target matches on {len(_target_cases())} cases")
    return True


# ---------------------------------------------------------------------------- Eq. 3.5
def _termination_cases() -> list[tuple[str, tuple]]:
    T = lambda *v: torch.tensor(v, dtype=torch.float32)  # noqa: E731
    cases = [("the option is the best one", (T(0.5), T(1.0), T(1.0), 0.005)),
             ("the option is much worse", (T(0.5), T(0.2), T(1.0), 0.005)),
             ("worse by less than the margin", (T(0.3), T(0.998), T(1.0), 0.005)),
             ("a batch of three, margin 0.01", (T(0.1, 0.6, 0.9), T(0.4, 0.2, 0.3), T(0.6, 0.9, 0.3), 0.01))]
    rng = np.random.default_rng(35)
    for i in range(4):
        n = int(rng.integers(1, 9))
        q = rng.random(n)
        cases.append((f"random batch {i + 1} (B = {n})", (torch.tensor(rng.random(n), dtype=torch.float32),
                                                           torch.tensor(q, dtype=torch.float32),
                                                           torch.tensor(q + rng.random(n) * 0.3, dtype=torch.float32),
                                                           float(rng.choice([0.005, 0.01])))))
    return cases


def check_termination_loss(student_fn: Callable) -> bool:
    """Check `student_fn(term_next, q_next_option, v_next, margin)` against Eq. 3.5 with the public
    code's margin: its value, and its gradient (term only; none through the values)."""
    _require_callable(student_fn, "check_termination_loss")
    for case, (term, q, v, margin) in _termination_cases():
        mine = term.clone().requires_grad_(True)
        expected = termination_loss(mine, q, v, margin)
        expected.backward()
        theirs, q_in = term.clone().requires_grad_(True), q.clone().requires_grad_(True)
        ok, got = _call(student_fn, (theirs, q_in, v.clone(), margin), {}, case)
        if not ok or not _float_matches(case, got.detach() if isinstance(got, torch.Tensor) else got,
                                        float(expected.detach())):
            return False
        if not isinstance(got, torch.Tensor) or not got.requires_grad:
            print(f"wrong on case {case!r}: the loss must be a tensor with a gradient toward term_next")
            return False
        got.backward()
        if theirs.grad is None or not torch.allclose(theirs.grad, mine.grad, atol=1e-6):
            print(f"wrong on case {case!r}: d loss / d term_next should be {mine.grad.tolist()}, got "
                  f"{None if theirs.grad is None else theirs.grad.tolist()}")
            return False
        if q_in.grad is not None and q_in.grad.abs().sum() > 0:
            print(f"wrong on case {case!r}: no gradient may flow into the option values (stopgrad)")
            return False
    print(f"correct: Eq. 3.5's loss and its gradient match on {len(_termination_cases())} cases")
    return True


# ---------------------------------------------------------------------------- alpha
def check_alpha_schedule(student_fn: Callable) -> bool:
    """Check `student_fn(episode, decay_episodes, delay_episodes)` against the public code's
    alpha = max((decay - max(episode - delay, 0)) / decay, 0)."""
    _require_callable(student_fn, "check_alpha_schedule")
    cases = [(e, d, w) for d, w in ((10_000, 100), (300, 20), (4, 1), (1, 0)) for e in
             (0, 1, w, w + 1, w + d // 2, w + d - 1, w + d, w + d + 1, 10 * (w + d))]
    for e, d, w in cases:
        case = f"episode {e}, decay {d}, delay {w}"
        ok, got = _call(student_fn, (e, d, w), {}, case)
        if not ok or not _float_matches(case, got, alpha_schedule(e, d, w)):
            return False
    print(f"correct: alpha's schedule matches on {len(cases)} cases")
    return True
