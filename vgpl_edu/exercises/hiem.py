"""Exercises of notebook 02 (HIEM): the extrinsic 1-step return of Eq. 3.2, the termination loss
of Eq. 3.5, and alpha's schedule.

A checker never raises on a wrong answer: it prints the first case that fails (inputs,
expected, got) and returns False; it prints "correct" and returns True when every case matches
the library. Where the answer is a common mistake (the termination mixing left out, the done mask
missing, gamma's power off, the margin's sign flipped, alpha's delay ignored, ...), it names the
part that is wrong: each mistake is computed as a formula and compared with the answer on every
case (`world_tour._diagnosis`). A function that still raises NotImplementedError gets a hint. Only a
`student_fn` that is not callable is an error (TypeError).
"""
from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import torch

from ..agents.common import extrinsic_target, termination_loss
from ..agents.hiem import alpha_schedule
from .world_tour import _call, _diagnosis, _float_matches, _require_callable


def _tensor_matches(case: str, got, expected: torch.Tensor, why: Callable[[], str] = lambda: "") -> bool:
    """True if `got` is a tensor (or array) equal to `expected`; else print the case (and `why()`, the
    part found wrong) and return False."""
    try:
        value = torch.as_tensor(got, dtype=torch.float32)
    except (TypeError, ValueError, RuntimeError):
        print(f"wrong on case {case!r}: expected a tensor of shape {tuple(expected.shape)}, got {got!r}")
        return False
    if value.shape != expected.shape or not torch.allclose(value, expected, atol=1e-6):
        print(f"wrong on case {case!r}: expected {expected.tolist()}, got {value.tolist()}" + why())
        return False
    return True


def _number_matches(case: str, got, expected: float, why: Callable[[], str]) -> bool:
    """`_float_matches` with the part found wrong (`why()`, computed only for a wrong answer)."""
    try:
        if math.isclose(float(got), expected, rel_tol=1e-9, abs_tol=1e-12):
            return True
    except (TypeError, ValueError):
        return _float_matches(case, got, expected)
    return _float_matches(case, got, expected, detail=why())


def _same(a, b) -> bool:
    """Whether two answers are equal numbers or tensors (a failed conversion: not equal)."""
    try:
        x, y = torch.as_tensor(a, dtype=torch.float64), torch.as_tensor(b, dtype=torch.float64)
    except (TypeError, ValueError, RuntimeError):
        return False
    return x.shape == y.shape and bool(torch.allclose(x, y, rtol=1e-5, atol=1e-6))


def _fresh(args: tuple) -> tuple:
    return tuple(a.clone() if isinstance(a, torch.Tensor) else a for a in args)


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


TARGET_MISTAKES: dict[str, Callable] = {
    "the termination mixing is missing: your target bootstraps from Q_h^e(s', g, sg) alone, as if the option "
    "always went on; U = (1 - beta') Q_h^e(s', g, sg) + beta' V_h^e(s', g)":
        lambda r, d, g, b, qo, qb: r + g * (1 - d) * qo,
    "the termination mixing is missing: your target bootstraps from V_h^e(s', g) alone, as if the option "
    "always ended; U = (1 - beta') Q_h^e(s', g, sg) + beta' V_h^e(s', g)":
        lambda r, d, g, b, qo, qb: r + g * (1 - d) * qb,
    "beta' weighs the wrong value: the option goes on (1 - beta') with its own value Q_h^e(s', g, sg) and ends "
    "(beta') with the best one's, V_h^e(s', g)":
        lambda r, d, g, b, qo, qb: r + g * (1 - d) * (b * qo + (1 - b) * qb),
    "the done mask is missing: where the episode ended (done = 1) nothing follows s', and the target is the "
    "reward alone; multiply the bootstrapped value by (1 - done)":
        lambda r, d, g, b, qo, qb: r + g * ((1 - b) * qo + b * qb),
    "the done mask covers the reward too: (1 - done) multiplies only gamma U, the value after s'":
        lambda r, d, g, b, qo, qb: (1 - d) * (r + g * ((1 - b) * qo + b * qb)),
    "gamma's power is off: a 1-step return discounts U once, by gamma; yours does not discount it":
        lambda r, d, g, b, qo, qb: r + (1 - d) * ((1 - b) * qo + b * qb),
    "gamma's power is off: a 1-step return discounts U once, by gamma; yours discounts it by gamma squared":
        lambda r, d, g, b, qo, qb: r + g ** 2 * (1 - d) * ((1 - b) * qo + b * qb),
    "the reward is missing: R_1^e starts with r^e(s', g)":
        lambda r, d, g, b, qo, qb: g * (1 - d) * ((1 - b) * qo + b * qb),
}
"""the common mistakes in Eq. 3.2's target, named by what is wrong (`check_extrinsic_target`)"""


def check_extrinsic_target(student_fn: Callable) -> bool:
    """Check `student_fn(reward, done, gamma, beta_next, q_next_option, q_next_best)` against
    Eq. 3.2: r + gamma (1 - done) [(1 - beta') Q_h^e(s', sg) + beta' V_h^e(s')]; a wrong answer that
    is one of `TARGET_MISTAKES` is named."""
    _require_callable(student_fn, "check_extrinsic_target")
    cases = _target_cases()
    why = lambda: _diagnosis(student_fn, [a for _, a in cases], TARGET_MISTAKES, _same, _fresh)  # noqa: E731
    for case, args in cases:
        ok, got = _call(student_fn, _fresh(args), {}, case)
        if not ok or not _tensor_matches(case, got, extrinsic_target(*args), why):
            return False
    print(f"correct: Eq. 3.2's target matches on {len(cases)} cases")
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


TERMINATION_MISTAKES: dict[str, Callable] = {
    "the margin xi is missing: the advantage is stopgrad(Q_h^e(s', g, sg) - V_h^e(s', g)) + xi":
        lambda t, q, v, m: (t * (q - v)).mean(),
    "the margin's sign is flipped: Eq. 3.5's advantage is stopgrad(Q_h^e - V_h^e) + xi, so that an option "
    "within xi of the best one is pushed to go on (term lowered); yours subtracts xi":
        lambda t, q, v, m: (t * (q - v - m)).mean(),
    "the advantage's sign is flipped: it is Q_h^e(s', g, sg) - V_h^e(s', g) (the option's value minus the "
    "best one's, at most 0), not V_h^e - Q_h^e":
        lambda t, q, v, m: (t * (v - q + m)).mean(),
    "the sum over the batch instead of its mean":
        lambda t, q, v, m: (t * (q - v + m)).sum(),
}
"""the common mistakes in Eq. 3.5's loss, named by what is wrong (`check_termination_loss`)"""


def check_termination_loss(student_fn: Callable) -> bool:
    """Check `student_fn(term_next, q_next_option, v_next, margin)` against Eq. 3.5 with the public
    code's margin: its value (a wrong one that is one of `TERMINATION_MISTAKES` is named), and its
    gradient (term only; none through the values)."""
    _require_callable(student_fn, "check_termination_loss")
    cases = _termination_cases()
    why = lambda: _diagnosis(student_fn, [a for _, a in cases], TERMINATION_MISTAKES, _same, _fresh)  # noqa: E731
    for case, (term, q, v, margin) in cases:
        mine = term.clone().requires_grad_(True)
        expected = termination_loss(mine, q, v, margin)
        expected.backward()
        theirs, q_in = term.clone().requires_grad_(True), q.clone().requires_grad_(True)
        ok, got = _call(student_fn, (theirs, q_in, v.clone(), margin), {}, case)
        if not ok or not _number_matches(case, got.detach() if isinstance(got, torch.Tensor) else got,
                                        float(expected.detach()), why):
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
ALPHA_MISTAKES: dict[str, Callable] = {
    "alpha's delay is ignored: alpha stays 1 for the first delay_episodes episodes and only then falls, "
    "over decay_episodes":
        lambda e, d, w: max((d - e) / d, 0.0),
    "the fall is counted from episode 0, not from the end of the delay: after the delay, alpha falls from 1 "
    "over the next decay_episodes episodes":
        lambda e, d, w: 1.0 if e <= w else max((d - e) / d, 0.0),
    "alpha falls below 0: it stops at 0 (max(..., 0)) once decay_episodes have passed after the delay":
        lambda e, d, w: (d - max(e - w, 0)) / d,
    "the fall starts one episode late: alpha is below 1 from episode delay_episodes + 1 on":
        lambda e, d, w: alpha_schedule(max(e - 1, 0), d, w),
    "the fall starts one episode early: alpha is 1 up to episode delay_episodes, included":
        lambda e, d, w: alpha_schedule(e + 1, d, w),
    "you return 1 - alpha, the extrinsic low level's probability; alpha is the proxy's (1 at first)":
        lambda e, d, w: 1.0 - alpha_schedule(e, d, w),
}
"""the common mistakes in alpha's schedule, named by what is wrong (`check_alpha_schedule`)"""


def check_alpha_schedule(student_fn: Callable) -> bool:
    """Check `student_fn(episode, decay_episodes, delay_episodes)` against the public code's
    alpha = max((decay - max(episode - delay, 0)) / decay, 0); a wrong answer that is one of
    `ALPHA_MISTAKES` is named."""
    _require_callable(student_fn, "check_alpha_schedule")
    cases = [(e, d, w) for d, w in ((10_000, 100), (300, 20), (4, 1), (1, 0)) for e in
             (0, 1, w, w + 1, w + d // 2, w + d - 1, w + d, w + d + 1, 10 * (w + d))]
    why = lambda: _diagnosis(student_fn, cases, ALPHA_MISTAKES, _same)  # noqa: E731
    for args in cases:
        case = "episode {}, decay {}, delay {}".format(*args)
        ok, got = _call(student_fn, args, {}, case)
        if not ok or not _number_matches(case, got, alpha_schedule(*args), why):
            return False
    print(f"correct: alpha's schedule matches on {len(cases)} cases")
    return True
