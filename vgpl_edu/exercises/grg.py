"""Exercises of notebook 04 (the Goals Relational Graph): Eq. 5.1 for one edge, the planner, and the
high level's Double-DQN target (Eq. 5.2).

A checker never raises on a wrong answer: it prints the first case that fails (inputs,
expected, got) and returns False; it prints "correct" and returns True when every case
matches the library. A function that still raises NotImplementedError gets a hint. Only a
`student_fn` that is not callable is an error (TypeError).
"""
from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np

from ..graphs.grg import GoalsRelationalGraph
from .world_tour import _call, _float_matches, _require_callable


# ---------------------------------------------------------------------------- Eq. 5.1
def _weight_cases() -> list[tuple[str, np.ndarray, np.ndarray, float]]:
    """(name, counts c_ij, prior alpha, gamma); counts and prior have length N + 1."""
    I = lambda *v: np.array(v, dtype=np.int64)  # noqa: E731
    F = lambda *v: np.array(v, dtype=float)  # noqa: E731
    cases = [
        ("nothing recorded yet, prior (0, 0, 0, 1)", I(0, 0, 0, 0), F(0, 0, 0, 1), 0.9),
        ("seen once at step 1", I(1, 0, 0, 0), F(0, 0, 0, 1), 0.9),
        ("seen at steps 1 and 2, once each", I(1, 1, 0, 0), F(0, 0, 0, 1), 0.9),
        ("seen once at the last step N = 3", I(0, 0, 1, 0), F(0, 0, 0, 1), 0.9),
        ("never seen in 5 runs", I(0, 0, 0, 5), F(0, 0, 0, 1), 0.9),
        ("gamma = 1: w is the share of runs that saw j", I(2, 1, 3, 4), F(0, 0, 0, 1), 1.0),
        ("a uniform prior (1, 1, 1, 1), nothing recorded", I(0, 0, 0, 0), F(1, 1, 1, 1), 0.5),
        ("a uniform prior and some counts", I(3, 0, 1, 2), F(1, 1, 1, 1), 0.8),
        ("N = 1: seen or not", I(3, 1), F(0, 1), 0.99),
        ("N = 10, the dissertation's prior (Table 5.2)", I(0, 4, 2, 0, 0, 1, 0, 0, 0, 3, 7),
         np.r_[np.zeros(10), 1.0], 0.99),
        ("a fractional prior", I(1, 0, 2, 0, 1), F(0.5, 0.25, 0, 0, 2.5), 0.7),
    ]
    rng = np.random.default_rng(51)
    for i in range(8):
        n = int(rng.integers(1, 12))
        counts = rng.integers(0, 20, size=n + 1) * (rng.random(n + 1) < 0.6)
        prior = np.r_[np.zeros(n), 1.0] if i % 2 == 0 else rng.random(n + 1) * 2
        cases.append((f"random {i + 1} (N = {n})", counts.astype(np.int64), prior, float(rng.uniform(0.5, 1.0))))
    return cases


def _reference_weight(counts: np.ndarray, prior: np.ndarray, gamma: float) -> float:
    """w_01 of a two-node GoalsRelationalGraph holding `counts` on the edge 0 -> 1."""
    n = len(counts) - 1
    grg = GoalsRelationalGraph(2, n, gamma, prior)
    state = grg.state_dict()
    c = np.zeros((2, 2, n + 1), dtype=np.int64)
    c[0, 1] = counts
    state["counts"] = c.tolist()
    grg.load_state_dict(state)
    return grg.weight(0, 1)


def _weight_variants(counts: np.ndarray, prior: np.ndarray, gamma: float) -> dict[str, float]:
    """Common wrong versions of Eq. 5.1 on one case: {what is wrong: the weight it gives}."""
    n = len(counts) - 1
    c, a = counts.astype(float), prior.astype(float) + counts.astype(float)
    x = np.r_[gamma ** np.arange(n), 0.0]  # the right values x_k
    out = {}
    if c.sum() > 0:
        out["the prior term is missing: your weight is Eq. 5.1 with the counts c_ij alone, without alpha_ij "
            "(P(X_ij = x_k | D) = (alpha_k + c_k) / sum_k' (alpha_k' + c_k'))"] = float(c @ x / c.sum())
    off_by_one = float(a[:n] @ gamma ** np.arange(1, n + 1) / a.sum())  # x_k = gamma^k
    out["the exponent of gamma is off by one: your weight values event k at gamma^k; Eq. 5.1's events are "
        "x_k = gamma^(k-1), so a goal seen after 1 step counts 1"] = off_by_one
    out["the last event is valued: 'g_j does not appear' (event N + 1) must count x_(N+1) = 0, yours counts "
        "gamma^N"] = float(a @ gamma ** np.arange(n + 1) / a.sum())
    out["the values x_k are missing: your weight is the share of runs in which g_j appeared, "
        "sum_(k <= N) P(X_ij = x_k | D), as if gamma were 1"] = float(a[:n].sum() / a.sum())
    return out


def _diagnosis(got: float, expected: float, variants: dict[str, float]) -> str:
    """The first wrong version that `got` equals (and the right answer does not), as "\n  why: ...", else ""."""
    for why, value in variants.items():
        if math.isclose(got, value, rel_tol=1e-9, abs_tol=1e-12) and not math.isclose(
                expected, value, rel_tol=1e-9, abs_tol=1e-12):
            return f"\n  what is wrong: {why}"
    return ""


def check_posterior_weight(student_fn: Callable) -> bool:
    """Check `student_fn(counts, prior, gamma) -> float` against `GoalsRelationalGraph.weight`.

    For one edge (i, j): counts c_ij and prior alpha_ij are arrays of length N + 1 (events
    k = 1..N, "j first appears after k low-level steps", then event N + 1, "j does not
    appear"); the value of event k is x_k = gamma^(k-1) for k <= N and x_{N+1} = 0. Return
    w_ij = E[X_ij | D] = sum_k x_k (alpha_k + c_k) / sum_k' (alpha_k' + c_k')   (Eq. 5.1).
    """
    _require_callable(student_fn, "check_posterior_weight")
    cases = _weight_cases()
    for name, counts, prior, gamma in cases:
        ok, got = _call(student_fn, (counts.copy(), prior.copy(), gamma), {}, repr(name))
        if not ok:
            return False
        detail = f"\n  counts = {counts.tolist()}, prior = {np.round(prior, 4).tolist()}, gamma = {gamma:g}"
        expected = _reference_weight(counts, prior, gamma)
        try:
            value = float(got)
        except (TypeError, ValueError):
            value = None
        if value is not None and math.isnan(value) and counts.sum() == 0:
            detail += ("\n  what is wrong: the prior term is missing: with nothing recorded the counts alone sum to 0 "
                       "(0 / 0); Eq. 5.1 divides by sum_k (alpha_k + c_k), which the prior keeps positive")
        elif value is not None:
            detail += _diagnosis(value, expected, _weight_variants(counts, prior, gamma))
        if not _float_matches(name, got, expected, "w = ", detail):
            return False
    print(f"correct: your weight matches GoalsRelationalGraph.weight (Eq. 5.1) on all {len(cases)} cases")
    return True


# ---------------------------------------------------------------------------- planning
def brute_force_plan(weights: np.ndarray, i: int, j: int) -> float:
    """C(tau*_ij) = the largest product of weights over the simple paths from i to j (every
    order of every subset of the other nodes; small graphs only)."""
    w = np.asarray(weights, dtype=float)
    if i == j:
        return 1.0
    inner = [v for v in range(len(w)) if v not in (i, j)]
    best = 0.0
    for r in range(len(inner) + 1):
        for mid in itertools.permutations(inner, r):
            path = [i, *mid, j]
            best = max(best, float(np.prod(w[path[:-1], path[1:]])))
    return best


def _matrix(rows) -> np.ndarray:
    w = np.array(rows, dtype=float)
    np.fill_diagonal(w, 1.0)
    return w


def _plan_cases() -> list[tuple[str, np.ndarray, int, int, float]]:
    """(name, weights, i, j, expected C(tau*_ij))."""
    example = _matrix([[1, .633, .27, .27], [0, 1, .5, .45], [0, 0, 1, .5], [0, 0, 0, 1]])
    hand = [
        ("from a goal to itself: the one-node plan, value 1", example, 2, 2),
        ("a direct edge is the best plan", _matrix([[1, .9, .1], [.1, 1, .1], [.1, .1, 1]]), 0, 1),
        ("two hops beat the direct edge (0.633 * 0.45 > 0.27)", example, 0, 3),
        ("the only way is round: 0 -> 1 -> 2 -> 3", _matrix([[1, .8, 0, 0], [0, 1, .7, 0], [0, 0, 1, .6],
                                                              [0, 0, 0, 1]]), 0, 3),
        ("no path at all: every plan has value 0", _matrix([[1, .5, 0], [.5, 1, 0], [0, 0, 1]]), 0, 2),
        ("edges are directed: w_ij is not w_ji", _matrix([[1, 0, 0], [.9, 1, 0], [0, .9, 1]]), 0, 2),
        ("a long chain of strong edges beats two weak ones",
         _matrix([[1, .95, 0, 0, 0, .3], [0, 1, .95, 0, 0, .3], [0, 0, 1, .95, 0, 0], [0, 0, 0, 1, .95, 0],
                  [0, 0, 0, 0, 1, .95], [0, 0, 0, 0, 0, 1]]), 0, 5),
    ]
    cases = [(name, w, i, j, brute_force_plan(w, i, j)) for name, w, i, j in hand]
    rng = np.random.default_rng(53)
    for k in range(6):  # random matrices, about half the edges missing
        n = int(rng.integers(3, 7))
        w = _matrix(rng.random((n, n)) * (rng.random((n, n)) < 0.5))
        i, j = (int(v) for v in rng.choice(n, size=2, replace=False))
        cases.append((f"random matrix {k + 1} ({n} nodes), {i} -> {j}", w, i, j, brute_force_plan(w, i, j)))
    for k in range(6):  # random GRGs: the weights of Eq. 5.1 from random counts, planned by the library
        n, steps = int(rng.integers(3, 7)), int(rng.integers(2, 6))
        grg = GoalsRelationalGraph(n, steps, float(rng.uniform(0.6, 1.0)))
        for _ in range(int(rng.integers(3, 12))):
            sub = int(rng.integers(n))
            seen = {int(g): int(rng.integers(1, steps + 1)) for g in range(n) if g != sub and rng.random() < 0.35}
            grg.record(sub, seen)
        i, j = (int(v) for v in rng.choice(n, size=2, replace=False))
        cases.append((f"random GRG {k + 1} ({n} goals, N = {steps}), {i} -> {j}", grg.weights(), i, j,
                      grg.plan(i, j)[1]))
    return cases


def _path_problem(path, w: np.ndarray, i: int, j: int) -> str | None:
    """Why `path` is not a plan from i to j over w, or None."""
    if len(path) == 0:
        return "the path is empty"
    if any(not 0 <= v < len(w) for v in path):
        return f"the path {path} has node ids outside 0..{len(w) - 1}"
    if path[0] != i or path[-1] != j:
        return f"the path {path} must start at {i} and end at {j}"
    if i != j and len(path) < 2:
        return f"the path {path} is a single node, but {i} != {j}"
    return None


def check_planner(student_fn: Callable) -> bool:
    """Check `student_fn(weights, i, j) -> (path, value)` against `GoalsRelationalGraph.plan`.

    weights: a (n, n) numpy matrix of w_uv in [0, 1] with w_ii = 1 (w_uv = 0: no edge). Return
    a path [i, ..., j] (node ids) that maximises the product of the weights along it, and that
    product, C(tau*_ij) (GRG planning, section 5.3.2). From i to i the plan is [i], value 1.
    When every path has product 0, any path from i to j with value 0 is accepted.
    """
    _require_callable(student_fn, "check_planner")
    cases = _plan_cases()
    for name, w, i, j, expected in cases:
        ok, got = _call(student_fn, (w.copy(), i, j), {}, repr(name))
        if not ok:
            return False
        shown = f"\n  weights =\n{np.array2string(w, precision=3, prefix='  ')}" if len(w) <= 6 else ""
        try:
            path, value = got
            path = [int(v) for v in path]
            value = float(value)
        except (TypeError, ValueError):
            print(f"wrong on case {name!r}: expected a (path, value) pair, got {got!r}")
            return False
        if not np.isclose(value, expected, rtol=1e-9, atol=1e-12):
            why = ""
            if i != j and np.isclose(value, w[i, j], rtol=1e-9, atol=1e-12):
                why = (f"\n  what is wrong: your value is the direct edge w_{i}{j}; the best plan may pass through "
                       "other goals, and its value is the largest product of the weights along any path")
            elif value > expected:
                why = ("\n  what is wrong: your value is above the best product of weights along any path from "
                       f"{i} to {j}: C(tau*) is a product of weights in [0, 1] along one path")
            print(f"wrong on case {name!r}: expected the value C = {expected:.6f}, got {value:.6f} "
                  f"(your path {path}){why}{shown}")
            return False
        if len(path) >= 2 and path[0] == j and path[-1] == i and _path_problem(path[::-1], w, i, j) is None:
            print(f"wrong on case {name!r}: the value {value:.6f} is right, but your path {path} is reversed\n"
                  f"  what is wrong: your path runs from j = {j} to i = {i}; a plan tau*_ij must start at i = {i} "
                  f"(the sub-goal) and end at j = {j} (the goal){shown}")
            return False
        problem = _path_problem(path, w, i, j)
        if problem is not None:
            print(f"wrong on case {name!r}: the value {value:.6f} is right, but {problem}{shown}")
            return False
        product = float(np.prod(w[path[:-1], path[1:]]))
        if not np.isclose(product, value, rtol=1e-9, atol=1e-12):
            print(f"wrong on case {name!r}: the value {value:.6f} is right, but the product of the weights "
                  f"along your path {path} is {product:.6f}{shown}")
            return False
    print(f"correct: your planner matches GoalsRelationalGraph.plan / brute force on all {len(cases)} cases")
    return True


# ---------------------------------------------------------------------------- Eq. 5.2's target
def _target_cases() -> list[tuple[str, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """(name, reward, discount, done, next_online, next_target); -inf marks a sub-goal not in view."""
    inf = -np.inf
    F = lambda *rows: np.array(rows, dtype=float)  # noqa: E731
    cases = [
        ("one option, two candidates: the online net picks, the target net values",
         F(0.0), F(0.9), F(0.0), F([1.0, 2.0]), F([5.0, 3.0])),
        ("the option reached the goal: done, no bootstrap", F(1.0), F(0.9), F(1.0), F([1.0, 2.0]), F([5.0, 3.0])),
        ("a 4-step option: discount gamma^4", F(0.5), F(0.99 ** 4), F(0.0), F([0.2, 0.7, 0.1]), F([1.0, 0.4, 2.0])),
        ("sub-goals out of view are -inf in next_online: never chosen",
         F(0.0), F(0.9), F(0.0), F([inf, 0.3, inf]), F([9.0, 0.5, 9.0])),
        ("a batch of three options", F(0.0, 1.0, 0.2), F(0.9, 0.81, 0.729), F(0.0, 1.0, 0.0),
         F([0.1, 0.9], [0.5, 0.4], [2.0, 1.0]), F([1.0, 2.0], [3.0, 4.0], [0.5, 0.25])),
        ("only the random sub-goal left (node 16)", F(0.0), F(0.95), F(0.0), F([inf, inf, 0.4]), F([7.0, 7.0, 0.6])),
    ]
    rng = np.random.default_rng(57)
    for k in range(6):
        b, a = int(rng.integers(1, 6)), int(rng.integers(2, 18))
        online = rng.normal(size=(b, a))
        hidden = rng.random((b, a)) < 0.4
        hidden[np.arange(b), rng.integers(a, size=b)] = False  # one candidate at least
        online[hidden] = inf
        steps = rng.integers(1, 11, size=b)
        cases.append((f"random batch {k + 1} ({b} options, {a} nodes)", rng.random(b) * (rng.random(b) < 0.3),
                      0.99 ** steps, (rng.random(b) < 0.3).astype(float), online, rng.normal(size=(b, a))))
    return cases


def _target_variants(reward, discount, done, online, target) -> dict[str, np.ndarray]:
    """Common wrong versions of the Double-DQN target on one case: {what is wrong: the targets it gives}."""
    rows = np.arange(len(reward))
    best = np.argmax(online, axis=1)
    chosen = target[rows, best]
    masked = np.where(np.isfinite(online), target, -np.inf).max(axis=1)
    return {
        "without Double DQN's online argmax: your target bootstraps from max_sg' Q'(s', g, sg') of the target "
        "network (plain DQN); Double DQN lets the online network choose sg' = argmax next_online and the target "
        "network value it (next_target at that sg')": reward + discount * (1 - done) * masked,
        "the done mask is missing: where the episode ended (done = 1) the target is the reward alone, "
        "y = r, with no bootstrap; multiply the bootstrap by (1 - done)": reward + discount * chosen,
        "the next sub-goal is valued by the online network (max next_online); Double DQN values the online "
        "network's choice with the target network, next_target": reward + discount * (1 - done) * online.max(axis=1),
        "the discount is one step's gamma (0.99); an option that ran N_t low-level steps is discounted by "
        "gamma^N_t, the `discount` argument": reward + 0.99 * (1 - done) * chosen,
    }


def check_option_target(student_fn: Callable) -> bool:
    """Check `student_fn(reward, discount, done, next_online, next_target) -> y` against
    `vgpl_edu.agents.common.double_dqn_targets`, the target R_1^e of Eq. 5.2 for one option each.

    reward, discount, done: (B,) numpy arrays (the option's discounted extrinsic reward, gamma^N_t
    for an option of N_t low-level steps, 1.0 where the episode ended); next_online, next_target:
    (B, A) Q values of the next state from the online and the target networks, -inf in next_online
    where a sub-goal is not a candidate. Return (B,) y = reward + discount * (1 - done) *
    next_target[argmax next_online] (Double DQN: one network chooses, the other values).
    """
    import torch

    from ..agents.common import double_dqn_targets

    _require_callable(student_fn, "check_option_target")
    cases = _target_cases()
    for name, reward, discount, done, online, target in cases:
        args = tuple(x.copy() for x in (reward, discount, done, online, target))
        ok, got = _call(student_fn, args, {}, repr(name))
        if not ok:
            return False
        expected = double_dqn_targets(*(torch.as_tensor(x, dtype=torch.float64)
                                        for x in (reward, discount, done, online, target))).numpy()
        try:
            got = np.asarray(got, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            print(f"wrong on case {name!r}: expected an array of {len(reward)} targets, got {got!r}")
            return False
        if got.shape != expected.shape or not np.allclose(got, expected, rtol=1e-6, atol=1e-9):
            why = ""
            if got.shape == expected.shape:
                for what, value in _target_variants(reward, discount, done, online, target).items():
                    if np.allclose(got, value, rtol=1e-6, atol=1e-9) and not np.allclose(expected, value, rtol=1e-6,
                                                                                         atol=1e-9):
                        why = f"\n  what is wrong: {what}"
                        break
            print(f"wrong on case {name!r}: expected y = {np.round(expected, 6).tolist()}, got "
                  f"{np.round(got, 6).tolist()}\n  reward = {reward.tolist()}, discount = {np.round(discount, 4).tolist()}, "
                  f"done = {done.tolist()}\n  next_online = {np.round(online, 3).tolist()}\n"
                  f"  next_target = {np.round(target, 3).tolist()}{why}")
            return False
    print(f"correct: your targets match double_dqn_targets (Eq. 5.2's R_1^e, Double DQN) on all {len(cases)} cases")
    return True
