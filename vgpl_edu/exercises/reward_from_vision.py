"""Exercises of notebook 01 (rewards from visual understanding): our reward, the Eq. 2.1 loss and
the n-step returns of the A2C update.

A checker never raises on a wrong answer: it prints the first case that fails (inputs,
expected, got) and returns False; it prints "correct" and returns True when every case
matches the library. Where the answer is a common mistake (our reward without its record, Eq.
2.1 without its box term or with a sign flipped, n-step returns not cut at an episode's end or
off by one power of gamma, ...), it names the part that is wrong: each mistake is a formula
compared with the answer on every case (`world_tour._diagnosis`; the `*_MISTAKES` tables). A
function that still raises NotImplementedError gets a hint. Only a `student_fn` that is not
callable is an error (TypeError).
"""
from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import torch

from ..rewards import reward_sequence
from ..vision.detector import detection_loss
from .world_tour import _call, _diagnosis, _require_callable

NAN = float("nan")


# ---------------------------------------------------------------------------- our reward
def _reward_cases() -> list[tuple[str, Any, float]]:
    """(name, areas, k): areas are box sizes per step, None or NaN where nothing is detected."""
    cases = [
        ("a growing box earns k a_t at every step", [0.1, 0.2, 0.3, 0.5], 1.0),
        ("the dissertation's example: only new records are rewarded", [0.02, 0.05, 0.03, 0.04, 0.08, 0.06, 0.08], 1.0),
        ("a shrinking box earns only its first step", [0.4, 0.3, 0.2, 0.1], 1.0),
        ("ties: an area equal to the record earns nothing", [0.2, 0.2, 0.3, 0.3, 0.3], 1.0),
        ("a first area of 0 earns 0 (the record starts at 0)", [0.0, 0.0, 0.1, 0.0, 0.2], 1.0),
        ("None = no detection: area 0", [None, 0.1, None, 0.05, 0.15, None], 1.0),
        ("NaN = no detection: area 0", [NAN, 0.3, NAN, 0.4], 1.0),
        ("no detection anywhere", [None, NAN, 0.0, None], 1.0),
        ("a box lost from view and seen again smaller", [0.3, None, None, 0.2, 0.31], 1.0),
        ("k scales every reward", [0.1, 0.05, 0.2, 0.2, 0.25], 10.0),
        ("k = 1 / (W H) on areas in pixels (64 x 48 image)", [0.0, 12.0, 40.0, 36.0, 120.0, 96.0, 400.0], 1 / (64 * 48)),
        ("k = 0: nothing is rewarded", [0.1, 0.2, 0.3], 0.0),
        ("a single step", [0.7], 2.0),
        ("an empty episode", [], 1.0),
        ("a numpy array of areas (NaN where not detected)", np.array([0.05, NAN, 0.1, 0.08, 0.12]), 1.0),
    ]
    rng = np.random.default_rng(21)
    for i in range(8):
        n = int(rng.integers(5, 60))
        areas = np.round(rng.random(n) * rng.random(), 3)
        areas[rng.random(n) < 0.3] = 0.0
        if i % 2 == 0:  # a few repeats of the same value: ties
            areas[rng.integers(n, size=n // 4)] = areas[rng.integers(n)]
        seq: list = areas.tolist()
        for t in np.flatnonzero(rng.random(n) < 0.15):
            seq[t] = None if rng.random() < 0.5 else NAN
        cases.append((f"random {i + 1} ({n} steps)", seq, float(rng.choice([1.0, 0.5, 3.0]))))
    return cases


def _show_areas(areas) -> str:
    return "[" + ", ".join("None" if a is None else ("nan" if a != a else f"{a:g}") for a in list(areas)) + "]"


def _show_rewards(values) -> str:
    return "[" + ", ".join(f"{v:.4g}" for v in values) + "]"


def _areas(areas) -> list[float]:
    """Box sizes per step, 0.0 where nothing is detected (None or NaN)."""
    return [0.0 if a is None or a != a else float(a) for a in list(areas)]


def _paid_where(areas, k: float, beats: Callable[[float, float, float], bool], record_at_start: bool = False,
                pay: Callable[[float, float], float] = lambda a, record: a) -> list[float]:
    """Rewards k pay(a_t, record) where beats(a_t, record, a_{t-1}), 0 elsewhere; the record (the
    largest earlier area) starts at 0, or at a_0 with `record_at_start` (a_0 then earns 0)."""
    a = _areas(areas)
    out, record, previous = [], 0.0, 0.0
    for t, x in enumerate(a):
        if record_at_start and t == 0:
            out.append(0.0)
            record = previous = x
            continue
        out.append(k * pay(x, record) if beats(x, record, previous) else 0.0)
        record, previous = max(record, x), x
    return out


REWARD_MISTAKES: dict[str, Callable] = {
    "the record part is missing: you pay k a_t at every step, as reward function 2 does; ours pays k a_t only "
    "where a_t is above the record, max(a_0, ..., a_{t-1}) (0 before the first step)":
        lambda areas, k: [k * a for a in _areas(areas)],
    "a tie with the record is paid: the test is strict, a_t > max(a_0, ..., a_{t-1}), so an area equal to the "
    "record earns 0":
        lambda areas, k: _paid_where(areas, k, lambda a, rec, prev: a >= rec and a > 0),
    "you compare a_t with the previous step's area a_{t-1} only; the record is the largest of every earlier "
    "area, max(a_0, ..., a_{t-1})":
        lambda areas, k: _paid_where(areas, k, lambda a, rec, prev: a > prev),
    "you pay the gain k (a_t - record); ours pays the whole area, k a_t, where a_t beats the record":
        lambda areas, k: _paid_where(areas, k, lambda a, rec, prev: a > rec, pay=lambda a, rec: a - rec),
    "the record starts at a_0, so your first step earns nothing; it starts at 0, so a first area above 0 earns "
    "k a_0":
        lambda areas, k: _paid_where(areas, k, lambda a, rec, prev: a > rec, record_at_start=True),
    "k is missing: r_t = k a_t, not a_t":
        lambda areas, k: reward_sequence("ours", areas, 1.0),
}
"""the common mistakes in our reward, named by what is wrong (`check_incremental_reward`)"""


def _same_rewards(got, expected) -> bool:
    values = [float(v) for v in got]
    return len(values) == len(expected) and all(math.isclose(v, e, rel_tol=1e-9, abs_tol=1e-12)
                                                for v, e in zip(values, expected))


def _fresh_areas(args: tuple) -> tuple:
    areas, k = args
    return (areas.copy() if isinstance(areas, np.ndarray) else list(areas)), k


def check_incremental_reward(student_fn: Callable) -> bool:
    """Check `student_fn(areas, k) -> list of rewards` against the library's reward,
    `vgpl_edu.rewards.incremental_area_reward` applied step by step (`reward_sequence("ours", areas, k)`).

    areas: the size a_t of the detected target box at each step of an episode, a list (or a
    numpy array) of floats >= 0, with None or NaN where nothing is detected (area 0). Return
    one reward per step: r_t = k a_t if a_t > a_{t-1}, ..., a_0 (strictly larger than every
    earlier area), else 0 (Sec. 2.3.2). The record starts at 0, so a first area of 0 earns 0.
    """
    _require_callable(student_fn, "check_incremental_reward")
    cases = _reward_cases()
    for name, areas, k in cases:
        given = areas.copy() if isinstance(areas, np.ndarray) else list(areas)
        ok, got = _call(student_fn, (given, k), {}, repr(name))
        if not ok:
            return False
        expected = reward_sequence("ours", areas, k)
        shown = f"\n  areas = {_show_areas(areas)}, k = {k:g}" if len(areas) <= 12 else ""
        try:
            values = [float(v) for v in got]
        except (TypeError, ValueError):
            print(f"wrong on case {name!r}: expected a list of {len(expected)} floats, got {got!r}{shown}")
            return False
        if len(values) != len(expected):
            print(f"wrong on case {name!r}: expected {len(expected)} rewards (one per step), got {len(values)}{shown}")
            return False
        bad = [t for t, (v, e) in enumerate(zip(values, expected))
               if not math.isclose(v, e, rel_tol=1e-9, abs_tol=1e-12)]
        if bad:
            t = bad[0]
            record = max([0.0] + [0.0 if a is None or a != a else float(a) for a in list(areas)[:t]])
            why = _diagnosis(student_fn, [(a, k) for _, a, k in cases], REWARD_MISTAKES, _same_rewards, _fresh_areas)
            print(f"wrong on case {name!r}: at step t = {t} expected r_t = {expected[t]:.6g}, got {values[t]:.6g} "
                  f"(a_t = {_show_areas([list(areas)[t]])[1:-1]}, the record before it: {record:g}){shown}"
                  + (f"\n  expected {_show_rewards(expected)}\n  got      {_show_rewards(values)}" if shown else "")
                  + why)
            return False
    print(f"correct: your reward matches vgpl_edu.rewards.incremental_area_reward on all {len(cases)} cases")
    return True


# ---------------------------------------------------------------------------- Eq. 2.1
def _t(rows) -> torch.Tensor:
    return torch.tensor(rows, dtype=torch.float64)


def _loss_cases() -> list[tuple[str, torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]]:
    """(name, logits (B,), boxes_pred (B, 4), labels (B,), boxes_true (B, 4)), float64."""
    cases = [
        ("one positive and one negative (the unit test's pair)", _t([0.0, math.log(3.0)]),
         _t([[0.5, 0.5, 0.2, 0.2], [0.9, 0.9, 0.9, 0.9]]), _t([1.0, 0.0]),
         _t([[0.4, 0.5, 0.2, 0.4], [0.0, 0.0, 0.0, 0.0]])),
        ("a single positive", _t([1.5]), _t([[0.3, 0.6, 0.1, 0.2]]), _t([1.0]), _t([[0.35, 0.55, 0.15, 0.1]])),
        ("a single negative: no box term", _t([-0.7]), _t([[0.3, 0.6, 0.1, 0.2]]), _t([0.0]), _t([[0.0, 0.0, 0.0, 0.0]])),
        ("an all-negative batch: BCE only, whatever the predicted boxes", _t([0.2, -1.0, 2.5, -3.0]),
         _t([[0.9, 0.1, 0.8, 0.7], [0.5, 0.5, 0.5, 0.5], [0.1, 0.9, 0.3, 0.6], [0.2, 0.2, 0.9, 0.9]]),
         _t([0.0, 0.0, 0.0, 0.0]), torch.zeros(4, 4, dtype=torch.float64)),
        ("an all-positive batch", _t([0.5, -0.5, 3.0]),
         _t([[0.5, 0.5, 0.3, 0.3], [0.2, 0.7, 0.1, 0.1], [0.6, 0.4, 0.5, 0.6]]), _t([1.0, 1.0, 1.0]),
         _t([[0.45, 0.5, 0.3, 0.2], [0.3, 0.6, 0.2, 0.15], [0.6, 0.4, 0.5, 0.6]])),
        ("perfect boxes: the box term is 0", _t([0.3, -0.2, 1.0]),
         _t([[0.5, 0.5, 0.3, 0.3], [0.7, 0.1, 0.9, 0.2], [0.2, 0.7, 0.1, 0.1]]), _t([1.0, 0.0, 1.0]),
         _t([[0.5, 0.5, 0.3, 0.3], [0.0, 0.0, 0.0, 0.0], [0.2, 0.7, 0.1, 0.1]])),
        ("confident logits, right and wrong", _t([15.0, -15.0, 15.0, -15.0]),
         _t([[0.5, 0.5, 0.2, 0.2], [0.4, 0.4, 0.1, 0.1], [0.1, 0.1, 0.1, 0.1], [0.3, 0.3, 0.3, 0.3]]),
         _t([1.0, 0.0, 0.0, 1.0]), _t([[0.5, 0.5, 0.25, 0.2], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0],
                                       [0.6, 0.2, 0.1, 0.4]])),
        ("a far-off box on a positive", _t([0.0]), _t([[0.0, 0.0, 0.0, 0.0]]), _t([1.0]), _t([[1.0, 1.0, 1.0, 1.0]])),
    ]
    g = torch.Generator().manual_seed(21)
    for i, n in enumerate((2, 5, 8, 16, 32, 64, 7)):
        logits = torch.randn(n, generator=g, dtype=torch.float64) * 2
        pred = torch.rand(n, 4, generator=g, dtype=torch.float64)
        labels = (torch.rand(n, generator=g, dtype=torch.float64) < 0.5).double()
        if i == len((2, 5, 8, 16, 32, 64, 7)) - 1:
            labels = torch.zeros(n, dtype=torch.float64)  # a random all-negative batch
        true = torch.rand(n, 4, generator=g, dtype=torch.float64) * labels[:, None]  # zeros for negatives
        cases.append((f"random {i + 1} ({n} pairs, {int(labels.sum())} positive)", logits, pred, labels, true))
    return cases


def _reference_loss(logits, pred, labels, true) -> tuple[float, torch.Tensor, torch.Tensor]:
    """Eq. 2.1 as written (a sum over the batch, lambda = 0.5) and its gradients."""
    lg, bp = logits.clone().requires_grad_(True), pred.clone().requires_grad_(True)
    loss = detection_loss(lg, bp, labels.clone(), true.clone(), box_weight=0.5, reduction="sum")
    loss.backward()
    return float(loss.detach()), lg.grad, bp.grad


def _eq21_variant(combine: Callable) -> Callable:
    """A variant of Eq. 2.1 called like the student's loss: combine(bce, squared, box, labels) of Eq. 2.1's
    pieces summed over the batch, the cross-entropy, each pair's squared box error (B,) and the box term's
    sum over the positives (before lambda)."""
    def loss(logits, pred, labels, true):
        bce = torch.nn.functional.binary_cross_entropy_with_logits(logits, labels, reduction="sum")
        squared = ((pred - true) ** 2).sum(1)
        return combine(bce, squared, (labels * squared).sum(), labels)
    return loss


LOSS_MISTAKES: dict[str, Callable] = {
    "your L is the sum divided by the batch size B: Eq. 2.1 sums over the batch (the training divides by B; "
    "the exercise asks for Eq. 2.1 as written)":
        _eq21_variant(lambda bce, sq, box, labels: (bce + 0.5 * box) / len(labels)),
    "the box term is missing: your L is the cross-entropy alone; Eq. 2.1 adds "
    "lambda sum_i 1_i^obj ||b_i - b*_i||^2":
        _eq21_variant(lambda bce, sq, box, labels: bce),
    "the box term has the wrong sign: Eq. 2.1 adds lambda sum_i 1_i^obj ||b_i - b*_i||^2 to the cross-entropy; "
    "you subtract it":
        _eq21_variant(lambda bce, sq, box, labels: bce - 0.5 * box),
    "the cross-entropy has the wrong sign: -[p* log p + (1 - p*) log(1 - p)] is the loss (>= 0, to minimise); "
    "you add its negative":
        _eq21_variant(lambda bce, sq, box, labels: -bce + 0.5 * box),
    "the cross-entropy term is missing: your L is the box term alone":
        _eq21_variant(lambda bce, sq, box, labels: 0.5 * box),
    "the indicator 1_i^obj is missing: your box term sums over every pair; only a positive (p*_i = 1) has a "
    "box to regress":
        _eq21_variant(lambda bce, sq, box, labels: bce + 0.5 * sq.sum()),
    "lambda is off: Eq. 2.1 weighs the box term by lambda = 0.5; yours weighs it by 1":
        _eq21_variant(lambda bce, sq, box, labels: bce + box),
    "the box error is not squared: Eq. 2.1 takes ||b_i - b*_i||_2^2, the squared norm":
        _eq21_variant(lambda bce, sq, box, labels: bce + 0.5 * (labels * sq.sqrt()).sum()),
    "your box term is averaged over the positives; Eq. 2.1 sums it over them":
        _eq21_variant(lambda bce, sq, box, labels: bce + 0.5 * box / labels.sum().clamp(min=1)),
}
"""the common mistakes in Eq. 2.1, named by what is wrong (`check_detection_loss`)"""


def _same_value(got, expected) -> bool:
    value = float(got.detach()) if isinstance(got, torch.Tensor) else float(got)
    return math.isclose(value, float(expected), rel_tol=1e-6, abs_tol=1e-8)


def _fresh_tensors(args: tuple) -> tuple:
    return tuple(a.clone() if isinstance(a, torch.Tensor) else a for a in args)


def _show_loss_case(logits, pred, labels, true) -> str:
    if len(logits) > 4:
        return ""
    fmt = lambda x: np.array2string(x.numpy(), precision=3, separator=", ", prefix="    ")  # noqa: E731
    return (f"\n  logits = {fmt(logits)}, labels = {fmt(labels)}"
            f"\n  boxes_pred = {fmt(pred)}\n  boxes_true = {fmt(true)}")


def check_detection_loss(student_fn: Callable) -> bool:
    """Check `student_fn(logits, boxes_pred, labels, boxes_true) -> loss` against
    `vgpl_edu.vision.detector.detection_loss` (Eq. 2.1 as written: a sum over the batch).

    logits: (B,) presence logits, p_i = sigmoid(logit_i); boxes_pred, boxes_true: (B, 4) boxes
    (x, y, w, h); labels: (B,) p*_i in {0., 1.}. Return a scalar torch tensor

        L = sum_i -[p*_i log p_i + (1 - p*_i) log(1 - p_i)] + lambda sum_i 1_i^obj ||b_i - b*_i||^2,

    lambda = 0.5, the box term on the positives (p*_i = 1) only. The loss must carry the
    gradient back to logits and boxes_pred (it trains the network), and the checker compares
    those gradients too. The tensors are float64.
    """
    _require_callable(student_fn, "check_detection_loss")
    cases = _loss_cases()
    for name, logits, pred, labels, true in cases:
        expected, grad_logits, grad_boxes = _reference_loss(logits, pred, labels, true)
        lg, bp = logits.clone().requires_grad_(True), pred.clone().requires_grad_(True)
        ok, got = _call(student_fn, (lg, bp, labels.clone(), true.clone()), {}, repr(name))
        if not ok:
            return False
        shown = _show_loss_case(logits, pred, labels, true)
        if not isinstance(got, torch.Tensor) or got.numel() != 1:
            what = f"a tensor of shape {tuple(got.shape)}" if isinstance(got, torch.Tensor) else f"{got!r}"
            print(f"wrong on case {name!r}: expected a scalar torch tensor (one number for the whole batch, "
                  f"that loss.backward() can train with), got {what}")
            return False
        value = float(got.detach())
        if not math.isclose(value, expected, rel_tol=1e-6, abs_tol=1e-8):
            why = _diagnosis(student_fn, [args for _, *args in cases], LOSS_MISTAKES, _same_value, _fresh_tensors)
            print(f"wrong on case {name!r}: expected L = {expected:.6f}, got {value:.6f}{shown}{why}")
            return False
        if not got.requires_grad:
            print(f"wrong on case {name!r}: the value {value:.6f} is right, but it carries no gradient; "
                  "compute it with torch operations on the given tensors (no .item(), .detach() or numpy)")
            return False
        try:
            grads = torch.autograd.grad(got.sum(), (lg, bp), allow_unused=True)
        except RuntimeError as err:
            print(f"wrong on case {name!r}: the value is right, but its gradient could not be computed: {err}")
            return False
        grads = [torch.zeros_like(x) if gr is None else gr for gr, x in zip(grads, (lg, bp))]
        for what, mine, ref in (("logits", grads[0], grad_logits), ("boxes_pred", grads[1], grad_boxes)):
            if not torch.allclose(mine.to(ref.dtype), ref, rtol=1e-5, atol=1e-8):
                print(f"wrong on case {name!r}: the value {value:.6f} is right, but the gradient with respect to "
                      f"{what} is not:\n  expected {ref.numpy().round(4).tolist()}\n  got      "
                      f"{mine.detach().numpy().round(4).tolist()}{shown}")
                return False
    print(f"correct: your loss matches vgpl_edu.vision.detector.detection_loss (Eq. 2.1) and its gradients "
          f"on all {len(cases)} cases")
    return True


# ---------------------------------------------------------------------------- the n-step returns of A2C
def _return_cases() -> list[tuple[str, list, list, list, float]]:
    """(name, rewards (n, N), dones (n, N), bootstrap (N,), gamma)."""
    cases = [
        ("one env, no episode end: r + gamma r' + ... + gamma^n V", [[1.0], [0.0], [2.0]], [[0.0], [0.0], [0.0]],
         [10.0], 0.5),
        ("one env, the episode ends at the last step: no bootstrap", [[1.0], [0.0], [2.0]], [[0.0], [0.0], [1.0]],
         [10.0], 0.5),
        ("one env, the episode ends at the first step: later rewards belong to the next episode",
         [[1.0], [3.0], [2.0]], [[1.0], [0.0], [0.0]], [10.0], 0.9),
        ("gamma = 1: plain sums", [[1.0, -1.0], [1.0, 0.0]], [[0.0, 0.0], [0.0, 1.0]], [5.0, 7.0], 1.0),
        ("RF1's -0.01 steps and a +10 at the goal", [[-0.01], [-0.01], [10.0], [-0.01]],
         [[0.0], [0.0], [1.0], [0.0]], [2.0], 0.95),
        ("a single step", [[0.3, 0.0]], [[0.0, 1.0]], [1.0, 1.0], 0.95),
    ]
    rng = np.random.default_rng(20)
    for i, (n, N) in enumerate(((5, 3), (20, 16), (8, 1), (20, 4))):
        rewards = np.round(rng.normal(size=(n, N)), 3).tolist()
        dones = (rng.random((n, N)) < 0.15).astype(float).tolist()
        cases.append((f"random {i + 1} (n = {n} steps of N = {N} envs)", rewards, dones,
                      np.round(rng.normal(size=N), 3).tolist(), float(rng.choice([0.9, 0.95, 0.99]))))
    return cases


def _backwards(rewards, dones, start, step: Callable) -> torch.Tensor:
    """R_t from t = n - 1 down to 0: R_t = step(r_t, done_t, R_{t+1}), R_n = start."""
    out, running = torch.zeros_like(rewards), start
    for t in range(len(rewards) - 1, -1, -1):
        running = step(rewards[t], dones[t], running)
        out[t] = running
    return out


def _forwards(rewards, dones, bootstrap, gamma) -> torch.Tensor:
    """The sum run forward in time (from step 0 on, starting at 0)."""
    out, running = torch.zeros_like(rewards), torch.zeros_like(bootstrap)
    for t in range(len(rewards)):
        running = rewards[t] + gamma * (1 - dones[t]) * running
        out[t] = running
    return out


def _bootstrap_undiscounted(rewards, dones, bootstrap, gamma) -> torch.Tensor:
    """R_{n-1} = r_{n-1} + (1 - done_{n-1}) V(s_n), without gamma; the earlier steps as they should be."""
    last = len(rewards) - 1
    out, running = torch.zeros_like(rewards), bootstrap
    for t in range(last, -1, -1):
        running = rewards[t] + (1.0 if t == last else gamma) * (1 - dones[t]) * running
        out[t] = running
    return out


RETURN_MISTAKES: dict[str, Callable] = {
    "an episode's end does not cut your sum: where done_t = 1 the return is r_t alone (what follows belongs to "
    "the next episode); multiply gamma R_{t+1} by (1 - done_t)":
        lambda r, d, v, g: _backwards(r, d, v, lambda rt, dt, R: rt + g * R),
    "the critic's bootstrap is missing: after the last step R_n = V(s_n), not 0":
        lambda r, d, v, g: _backwards(r, d, torch.zeros_like(v), lambda rt, dt, R: rt + g * (1 - dt) * R),
    "your done mask cuts the step's own reward too: where done_t = 1, R_t = r_t; (1 - done_t) multiplies only "
    "gamma R_{t+1}":
        lambda r, d, v, g: _backwards(r, d, v, lambda rt, dt, R: (1 - dt) * (rt + g * R)),
    "gamma's power is off by one: each reward of your sum carries one gamma too many (it starts at gamma r_t); "
    "the step's own reward is not discounted, R_t = r_t + gamma r_{t+1} + ... + gamma^(n-t) V(s_n)":
        lambda r, d, v, g: _backwards(r, d, v, lambda rt, dt, R: g * (rt + (1 - dt) * R)),
    "gamma's power on V(s_n) is off by one: yours discounts it once more, R_{n-1} = r_{n-1} + gamma^2 V(s_n); "
    "it is r_{n-1} + gamma V(s_n)":
        lambda r, d, v, g: _backwards(r, d, g * v, lambda rt, dt, R: rt + g * (1 - dt) * R),
    "gamma's power on V(s_n) is off by one: yours adds it undiscounted, R_{n-1} = r_{n-1} + V(s_n); it is "
    "r_{n-1} + gamma V(s_n)":
        lambda r, d, v, g: _bootstrap_undiscounted(r, d, v, g),
    "you accumulate forward in time: R_t sums the rewards from step t on, so run t from n - 1 down to 0":
        _forwards,
}
"""the common mistakes in the n-step returns, named by what is wrong (`check_n_step_returns`)"""


def _same_tensor(got, expected) -> bool:
    x = torch.as_tensor(got, dtype=torch.float64)
    return x.shape == expected.shape and bool(torch.allclose(x, expected, rtol=1e-9, atol=1e-9))


def check_n_step_returns(student_fn: Callable) -> bool:
    """Check `student_fn(rewards, dones, bootstrap, gamma) -> returns` against
    `vgpl_edu.agents.a2c.n_step_returns`, the targets R_t of the A2C update (Sec. 2.3.2).

    rewards, dones: float64 torch tensors (n, N), n steps of N envs, done_t = 1.0 where the
    episode ended at step t; bootstrap: (N,), V(s_n) of the state after the last step. Return
    (n, N): R_t = r_t + gamma (1 - done_t) R_{t+1}, with R_n = bootstrap, so an episode's end
    cuts the sum there.
    """
    from ..agents.common import n_step_returns

    _require_callable(student_fn, "check_n_step_returns")
    cases = _return_cases()
    for name, rewards, dones, bootstrap, gamma in cases:
        r, d, v = (torch.tensor(x, dtype=torch.float64) for x in (rewards, dones, bootstrap))
        expected = n_step_returns(r, d, v, gamma)
        ok, got = _call(student_fn, (r.clone(), d.clone(), v.clone(), gamma), {}, repr(name))
        if not ok:
            return False
        try:
            got_t = torch.as_tensor(got, dtype=torch.float64)
        except (TypeError, ValueError, RuntimeError):
            print(f"wrong on case {name!r}: expected a tensor of shape {tuple(expected.shape)}, got {got!r}")
            return False
        if got_t.shape != expected.shape:
            print(f"wrong on case {name!r}: expected shape {tuple(expected.shape)} (n steps, N envs), "
                  f"got {tuple(got_t.shape)}")
            return False
        bad = torch.nonzero(~torch.isclose(got_t, expected, rtol=1e-9, atol=1e-9))
        if len(bad):
            t, j = (int(x) for x in bad[0])
            small = r.numel() <= 8
            shown = (f"\n  rewards = {rewards}, dones = {dones}, bootstrap = {bootstrap}, gamma = {gamma}"
                     f"\n  expected {np.round(expected.numpy(), 5).tolist()}\n  got      "
                     f"{np.round(got_t.numpy(), 5).tolist()}") if small else ""
            why = _diagnosis(student_fn, [tuple(torch.tensor(x, dtype=torch.float64) for x in c[1:4]) + (c[4],)
                                          for c in cases], RETURN_MISTAKES, _same_tensor, _fresh_tensors)
            hint = " (does done_t cut the sum at step t?)" if bool(d[t:, j].any()) and not why else ""
            print(f"wrong on case {name!r}: R at step t = {t} of env {j}: expected {float(expected[t, j]):.6g}, "
                  f"got {float(got_t[t, j]):.6g}{hint}{shown}{why}")
            return False
    print(f"correct: your returns match vgpl_edu.agents.a2c.n_step_returns on all {len(cases)} cases")
    return True
