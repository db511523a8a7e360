"""The checkers of notebook 04: they accept right answers, reject wrong ones without raising,
and their references agree with Eq. 5.1 and brute force."""
from __future__ import annotations

import heapq
import itertools

import numpy as np
import pytest

import vgpl_edu.exercises as exercises
from vgpl_edu.exercises import check_option_target, check_planner, check_posterior_weight
from vgpl_edu.exercises.grg import _plan_cases, _reference_weight, _target_cases, _weight_cases, brute_force_plan
from vgpl_edu.graphs.grg import GoalsRelationalGraph


# ---------------------------------------------------------------------------- Eq. 5.1
def weight(counts, prior, gamma):
    n = len(counts) - 1
    x = np.r_[gamma ** np.arange(n), 0.0]
    a = prior + counts
    return float(a @ x / a.sum())


def weight_loop(counts, prior, gamma):
    n = len(counts) - 1
    total = sum(prior[k] + counts[k] for k in range(n + 1))
    return sum(gamma ** k * (prior[k] + counts[k]) / total for k in range(n))


def weight_no_prior(counts, prior, gamma):
    n = len(counts) - 1
    s = counts.sum()
    return float(counts[:n] @ gamma ** np.arange(n) / s) if s else 0.0


def weight_gamma_k(counts, prior, gamma):  # x_k = gamma^k instead of gamma^(k-1)
    n = len(counts) - 1
    a = prior + counts
    return float(a[:n] @ gamma ** np.arange(1, n + 1) / a.sum())


def weight_not_seen_valued(counts, prior, gamma):  # x_{N+1} = gamma^N instead of 0
    n = len(counts) - 1
    a = prior + counts
    return float(a @ gamma ** np.arange(n + 1) / a.sum())


def weight_returns_list(counts, prior, gamma):
    return [weight(counts, prior, gamma)]


def not_implemented(*args):
    raise NotImplementedError


def test_reference_weight_is_eq_5_1_by_hand():
    # (1 + 1 + 0 + 0 prior, counts at steps 1 and 2): P = (1/3, 1/3, 0, 1/3), w = (1 + 0.9) / 3
    assert _reference_weight(np.array([1, 1, 0, 0]), np.array([0.0, 0, 0, 1]), 0.9) == pytest.approx(1.9 / 3)
    assert _reference_weight(np.array([0, 0, 0, 0]), np.array([0.0, 0, 0, 1]), 0.9) == 0.0
    assert _reference_weight(np.array([0, 0, 1, 0]), np.array([1.0, 1, 1, 1]), 0.5) == pytest.approx(
        (1 + 0.5 + 2 * 0.25) / 5)


def test_reference_weight_matches_a_recorded_graph():
    grg = GoalsRelationalGraph(3, 4, gamma=0.8)
    grg.record(0, {1: 2, 2: 4})
    grg.record(0, {1: 1})
    grg.record(0, {})
    for j in (1, 2):
        assert _reference_weight(grg.counts[0, j].copy(), grg.prior, 0.8) == pytest.approx(grg.weight(0, j))


@pytest.mark.parametrize("fn", [weight, weight_loop])
def test_check_posterior_weight_accepts_correct(fn, capsys):
    assert check_posterior_weight(fn) is True
    assert "correct" in capsys.readouterr().out


@pytest.mark.parametrize("fn", [weight_no_prior, weight_gamma_k, weight_not_seen_valued, weight_returns_list])
def test_check_posterior_weight_rejects_wrong_without_raising(fn, capsys):
    assert check_posterior_weight(fn) is False
    assert "wrong on case" in capsys.readouterr().out


def test_check_posterior_weight_reports_expected_and_got(capsys):
    assert check_posterior_weight(weight_gamma_k) is False
    out = capsys.readouterr().out
    assert "expected w = " in out and "got" in out and "counts = " in out


def test_weight_cases_are_valid():
    for name, counts, prior, gamma in _weight_cases():
        assert counts.shape == prior.shape and len(counts) >= 2, name
        assert (prior + counts).sum() > 0 and 0 < gamma <= 1, name


# ---------------------------------------------------------------------------- planning
def plan_dijkstra(weights, i, j):
    """Dijkstra on -log w (the library's method, written again)."""
    n = len(weights)
    heap, done = [(0.0, [i])], set()
    while heap:
        cost, path = heapq.heappop(heap)
        u = path[-1]
        if u in done:
            continue
        done.add(u)
        if u == j:
            return path, float(np.exp(-cost))
        for v in range(n):
            if v not in done and weights[u, v] > 0:
                heapq.heappush(heap, (cost - np.log(weights[u, v]), path + [v]))
    return [i, j], 0.0


def plan_brute_force(weights, i, j):
    if i == j:
        return [i], 1.0
    inner = [v for v in range(len(weights)) if v not in (i, j)]
    paths = ([i, *mid, j] for r in range(len(inner) + 1) for mid in itertools.permutations(inner, r))
    best = max(paths, key=lambda p: np.prod(weights[p[:-1], p[1:]]))
    return tuple(best), np.prod(weights[best[:-1], best[1:]])


def plan_direct_edge(weights, i, j):
    return ([i] if i == j else [i, j]), float(weights[i, j])


def plan_wrong_path(weights, i, j):  # the right value, but always the direct edge as the path
    return ([i] if i == j else [i, j]), plan_dijkstra(weights, i, j)[1]


def plan_reversed_path(weights, i, j):
    path, value = plan_dijkstra(weights, i, j)
    return path[::-1], value


def plan_min_sum(weights, i, j):  # maximises the sum of weights over simple paths instead of the product
    if i == j:
        return [i], 1.0
    inner = [v for v in range(len(weights)) if v not in (i, j)]
    paths = [[i, *mid, j] for r in range(len(inner) + 1) for mid in itertools.permutations(inner, r)]
    best = max(paths, key=lambda p: (weights[p[:-1], p[1:]] > 0).all() * weights[p[:-1], p[1:]].sum())
    return best, float(np.prod(weights[best[:-1], best[1:]]))


def plan_value_only(weights, i, j):
    return plan_dijkstra(weights, i, j)[1]


def test_brute_force_matches_the_library_planner_and_relations():
    rng = np.random.default_rng(0)
    for _ in range(20):
        n, steps = int(rng.integers(2, 7)), int(rng.integers(1, 5))
        grg = GoalsRelationalGraph(n, steps, float(rng.uniform(0.5, 1.0)))
        for _ in range(int(rng.integers(1, 15))):
            sub = int(rng.integers(n))
            grg.record(sub, {g: int(rng.integers(1, steps + 1)) for g in range(n) if g != sub and rng.random() < 0.4})
        w, rel = grg.weights(), grg.relations()
        for i in range(n):
            for j in range(n):
                assert brute_force_plan(w, i, j) == pytest.approx(grg.plan(i, j)[1], rel=1e-9, abs=1e-12)
                assert brute_force_plan(w, i, j) == pytest.approx(rel[i, j], rel=1e-9, abs=1e-12)


def test_plan_cases_include_the_hard_ones():
    cases = _plan_cases()
    values = [c[4] for c in cases]
    assert 0.0 in values and 1.0 in values  # an unreachable goal and the one-node plan
    for name, w, i, j, expected in cases:
        assert np.all(np.diag(w) == 1) and np.all((w >= 0) & (w <= 1)), name
        assert expected == pytest.approx(brute_force_plan(w, i, j)), name
    two_hops = next(c for c in cases if c[0].startswith("two hops"))
    assert two_hops[4] > two_hops[1][two_hops[2], two_hops[3]]  # the best plan is not the direct edge


@pytest.mark.parametrize("fn", [plan_dijkstra, plan_brute_force])
def test_check_planner_accepts_correct(fn, capsys):
    assert check_planner(fn) is True
    assert "correct" in capsys.readouterr().out


@pytest.mark.parametrize("fn", [plan_direct_edge, plan_wrong_path, plan_reversed_path, plan_min_sum,
                                plan_value_only])
def test_check_planner_rejects_wrong_without_raising(fn, capsys):
    assert check_planner(fn) is False
    assert "wrong on case" in capsys.readouterr().out


def test_check_planner_names_the_path_problem(capsys):
    assert check_planner(plan_wrong_path) is False
    assert "product of the weights along your path" in capsys.readouterr().out
    assert check_planner(plan_reversed_path) is False
    assert "must start at" in capsys.readouterr().out


# ---------------------------------------------------------------------------- Eq. 5.2's target
def target(reward, discount, done, online, target_q):
    best = np.argmax(online, axis=1)
    return reward + discount * (1 - done) * target_q[np.arange(len(best)), best]


def target_loop(reward, discount, done, online, target_q):
    out = []
    for r, d, e, q, qt in zip(reward, discount, done, online, target_q):
        best = max(range(len(q)), key=lambda a: q[a])
        out.append(r if e else r + d * qt[best])
    return out


def target_vanilla_dqn(reward, discount, done, online, target_q):  # max over the target net: not Double DQN
    return reward + discount * (1 - done) * np.where(np.isfinite(online), target_q, -np.inf).max(axis=1)


def target_ignores_done(reward, discount, done, online, target_q):
    return reward + discount * target_q[np.arange(len(reward)), np.argmax(online, axis=1)]


def target_online_values(reward, discount, done, online, target_q):  # values with the online net
    return reward + discount * (1 - done) * online.max(axis=1)


def target_one_step_gamma(reward, discount, done, online, target_q):  # gamma instead of gamma^N_t
    return reward + 0.99 * (1 - done) * target_q[np.arange(len(reward)), np.argmax(online, axis=1)]


def test_target_cases_hold_a_candidate_each():
    for name, reward, discount, done, online, target_q in _target_cases():
        assert np.isfinite(online).any(axis=1).all(), name
        assert reward.shape == discount.shape == done.shape == (len(online),), name


@pytest.mark.parametrize("fn", [target, target_loop])
def test_check_option_target_accepts_correct(fn, capsys):
    assert check_option_target(fn) is True
    assert "correct" in capsys.readouterr().out


@pytest.mark.parametrize("fn", [target_vanilla_dqn, target_ignores_done, target_online_values, target_one_step_gamma])
def test_check_option_target_rejects_wrong_without_raising(fn, capsys):
    assert check_option_target(fn) is False
    assert "wrong on case" in capsys.readouterr().out


# ---------------------------------------------------------------------------- all
def test_checkers_handle_not_implemented(capsys):
    assert check_option_target(not_implemented) is False
    assert "not implemented yet" in capsys.readouterr().out
    assert check_posterior_weight(not_implemented) is False
    assert "not implemented yet" in capsys.readouterr().out
    assert check_planner(not_implemented) is False
    assert "not implemented yet" in capsys.readouterr().out


def test_checkers_report_an_exception_without_raising(capsys):
    assert check_planner(lambda w, i, j: 1 / 0) is False
    assert "ZeroDivisionError" in capsys.readouterr().out


def test_checkers_need_a_callable():
    with pytest.raises(TypeError, match="check_posterior_weight expects a function"):
        check_posterior_weight(0.5)
    with pytest.raises(TypeError, match="check_planner expects a function"):
        check_planner(np.eye(3))


def test_exported():
    assert {"check_posterior_weight", "check_planner", "check_option_target", "check_spl",
            "check_goal_poses"} <= set(exercises.__all__)


# ---------------------------------------------------------------------------- the checkers name the wrong part
def weight_values_missing(counts, prior, gamma):  # sums P(X = x_k) over k <= N: the share of runs that saw j
    a = prior + counts
    return float(a[:-1].sum() / a.sum())


def weight_nan_no_prior(counts, prior, gamma):  # counts alone, 0 / 0 when nothing is recorded
    n = len(counts) - 1
    with np.errstate(invalid="ignore", divide="ignore"):
        return float(counts[:n] @ gamma ** np.arange(n) / counts.sum())


@pytest.mark.parametrize("fn, words", [
    (weight_no_prior, "the prior term is missing"),
    (weight_nan_no_prior, "the prior term is missing"),
    (weight_gamma_k, "the exponent of gamma is off by one"),
    (weight_not_seen_valued, "x_(N+1) = 0"),
    (weight_values_missing, "the values x_k are missing"),
])
def test_check_posterior_weight_names_the_wrong_part(fn, words, capsys):
    assert check_posterior_weight(fn) is False
    out = capsys.readouterr().out
    assert "what is wrong: " + words.split(":")[0] in out or words in out, out


def test_check_posterior_weight_names_nothing_it_cannot_tell(capsys):
    assert check_posterior_weight(lambda c, p, g: 0.123) is False
    assert "what is wrong" not in capsys.readouterr().out


@pytest.mark.parametrize("fn, words", [
    (plan_reversed_path, "is reversed"),
    (plan_direct_edge, "your value is the direct edge"),
])
def test_check_planner_names_the_wrong_part(fn, words, capsys):
    assert check_planner(fn) is False
    assert words in capsys.readouterr().out


@pytest.mark.parametrize("fn, words", [
    (target_vanilla_dqn, "without Double DQN's online argmax"),
    (target_ignores_done, "the done mask is missing"),
    (target_online_values, "valued by the online network"),
    (target_one_step_gamma, "gamma^N_t"),
])
def test_check_option_target_names_the_wrong_part(fn, words, capsys):
    assert check_option_target(fn) is False
    out = capsys.readouterr().out
    assert "what is wrong: " in out and words in out, out


def test_check_option_target_names_nothing_it_cannot_tell(capsys):
    assert check_option_target(lambda r, d, e, q, qt: r + 1.0) is False
    assert "what is wrong" not in capsys.readouterr().out
