"""The checkers of notebook 01: they accept right answers, reject wrong ones without raising, name
the part that is wrong where a common mistake explains the answer, and their references agree with
Sec. 2.3.2 and Eq. 2.1 by hand."""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch

import vgpl_edu.exercises as exercises
from vgpl_edu.exercises import check_detection_loss, check_incremental_reward, check_n_step_returns
from vgpl_edu.exercises.reward_from_vision import (LOSS_MISTAKES, RETURN_MISTAKES, REWARD_MISTAKES, _loss_cases,
                                                   _reference_loss, _return_cases, _reward_cases)
from vgpl_edu.rewards import reward_sequence


def _area(a):
    return 0.0 if a is None or a != a else float(a)


# ---------------------------------------------------------------------------- our reward
def incremental(areas, k):
    rewards, best = [], 0.0
    for a in areas:
        a = _area(a)
        rewards.append(k * a if a > best else 0.0)
        best = max(best, a)
    return rewards


def incremental_numpy(areas, k):
    a = np.array([_area(x) for x in areas], dtype=float)
    before = np.maximum.accumulate(np.r_[0.0, a])[:-1]  # the record before each step
    return np.where(a > before, k * a, 0.0)


def ties_rewarded(areas, k):  # >= instead of >
    rewards, best = [], 0.0
    for a in areas:
        a = _area(a)
        rewards.append(k * a if a >= best and a > 0 else 0.0)
        best = max(best, a)
    return rewards


def previous_only(areas, k):  # a_t > a_{t-1} instead of every earlier a
    rewards, prev = [], 0.0
    for a in areas:
        a = _area(a)
        rewards.append(k * a if a > prev else 0.0)
        prev = a
    return rewards


def rf2(areas, k):  # reward function 2: k a_t at every step
    return [k * _area(a) for a in areas]


def increment_only(areas, k):  # k (a_t - record) instead of k a_t
    rewards, best = [], 0.0
    for a in areas:
        a = _area(a)
        rewards.append(k * (a - best) if a > best else 0.0)
        best = max(best, a)
    return rewards


def record_from_first_step(areas, k):  # the record starts at a_0, so a_0 earns nothing
    areas = [_area(a) for a in areas]
    if not areas:
        return []
    rewards, best = [0.0], areas[0]
    for a in areas[1:]:
        rewards.append(k * a if a > best else 0.0)
        best = max(best, a)
    return rewards


def forgets_k(areas, k):
    return incremental(areas, 1.0)


def no_none(areas, k):  # None not handled: raises TypeError on the first None
    rewards, best = [], 0.0
    for a in areas:
        rewards.append(k * a if a > best else 0.0)
        best = max(best, a)
    return rewards


def one_short(areas, k):
    return incremental(areas, k)[1:]


def not_implemented(*args):
    raise NotImplementedError


def test_reward_cases_by_hand():
    cases = {name: (areas, k) for name, areas, k in _reward_cases()}
    areas, k = cases["the dissertation's example: only new records are rewarded"]
    assert incremental(areas, k) == pytest.approx([0.02, 0.05, 0, 0, 0.08, 0, 0])  # the tie at 0.08 earns 0
    areas, k = cases["a first area of 0 earns 0 (the record starts at 0)"]
    assert incremental(areas, k) == pytest.approx([0, 0, 0.1, 0, 0.2])
    areas, k = cases["None = no detection: area 0"]
    assert incremental(areas, k) == pytest.approx([0, 0.1, 0, 0, 0.15, 0])
    names = " ".join(cases)
    for word in ("ties", "None", "NaN", "shrinking", "first area of 0", "numpy"):
        assert word in names


@pytest.mark.parametrize("fn", [incremental, incremental_numpy])
def test_check_incremental_reward_accepts_correct(fn, capsys):
    assert check_incremental_reward(fn) is True
    assert "correct" in capsys.readouterr().out


@pytest.mark.parametrize("fn", [ties_rewarded, previous_only, rf2, increment_only, record_from_first_step, forgets_k,
                                no_none, one_short])
def test_check_incremental_reward_rejects_wrong_without_raising(fn, capsys):
    assert check_incremental_reward(fn) is False
    assert "wrong on case" in capsys.readouterr().out


def test_check_incremental_reward_reports_the_step(capsys):
    assert check_incremental_reward(ties_rewarded) is False
    out = capsys.readouterr().out
    assert "at step t = 6 expected r_t = 0, got 0.08" in out and "areas = " in out  # the tie with the record 0.08
    assert check_incremental_reward(no_none) is False
    assert "TypeError" in capsys.readouterr().out
    assert check_incremental_reward(lambda areas, k: 0.0) is False
    assert "expected a list" in capsys.readouterr().out


@pytest.mark.parametrize("fn, what", [
    (rf2, "the record part is missing: you pay k a_t at every step, as reward function 2 does"),
    (ties_rewarded, "a tie with the record is paid"),
    (previous_only, "you compare a_t with the previous step's area a_{t-1} only"),
    (increment_only, "you pay the gain k (a_t - record)"),
    (record_from_first_step, "the record starts at a_0"),
    (forgets_k, "k is missing"),
])
def test_check_incremental_reward_names_the_mistake(fn, what, capsys):
    assert check_incremental_reward(fn) is False
    out = capsys.readouterr().out
    assert "wrong on case" in out and f"what is wrong: {what}" in out, out


def test_no_mistake_is_named_where_none_explains_the_answer(capsys):
    assert check_incremental_reward(one_short) is False  # one reward short: no formula of the table
    assert "what is wrong" not in capsys.readouterr().out
    assert check_incremental_reward(no_none) is False  # it raises: the exception is the message
    assert "what is wrong" not in capsys.readouterr().out


def test_every_reward_mistake_differs_from_ours_somewhere():
    cases = _reward_cases()
    for what, wrong in REWARD_MISTAKES.items():
        assert any(not np.allclose(wrong(areas, k), reward_sequence("ours", areas, k)) for _, areas, k in cases), what


# ---------------------------------------------------------------------------- Eq. 2.1
def loss(logits, boxes_pred, labels, boxes_true):
    bce = torch.nn.functional.binary_cross_entropy_with_logits(logits, labels, reduction="sum")
    return bce + 0.5 * (labels * ((boxes_pred - boxes_true) ** 2).sum(1)).sum()


def loss_by_the_letter(logits, boxes_pred, labels, boxes_true):  # sigmoid, log, an indicator mask
    p = torch.sigmoid(logits)
    bce = -(labels * torch.log(p) + (1 - labels) * torch.log(1 - p)).sum()
    pos = labels == 1
    return bce + 0.5 * ((boxes_pred[pos] - boxes_true[pos]) ** 2).sum()


def loss_mean(logits, boxes_pred, labels, boxes_true):
    return loss(logits, boxes_pred, labels, boxes_true) / len(labels)


def loss_box_on_all(logits, boxes_pred, labels, boxes_true):  # no 1^obj
    bce = torch.nn.functional.binary_cross_entropy_with_logits(logits, labels, reduction="sum")
    return bce + 0.5 * ((boxes_pred - boxes_true) ** 2).sum()


def loss_lambda_1(logits, boxes_pred, labels, boxes_true):
    bce = torch.nn.functional.binary_cross_entropy_with_logits(logits, labels, reduction="sum")
    return bce + (labels * ((boxes_pred - boxes_true) ** 2).sum(1)).sum()


def loss_norm_not_squared(logits, boxes_pred, labels, boxes_true):
    bce = torch.nn.functional.binary_cross_entropy_with_logits(logits, labels, reduction="sum")
    return bce + 0.5 * (labels * (boxes_pred - boxes_true).norm(dim=1)).sum()


def loss_mean_over_positives(logits, boxes_pred, labels, boxes_true):
    bce = torch.nn.functional.binary_cross_entropy_with_logits(logits, labels, reduction="sum")
    return bce + 0.5 * (labels * ((boxes_pred - boxes_true) ** 2).sum(1)).sum() / labels.sum().clamp(min=1)


def loss_probabilities_as_logits(logits, boxes_pred, labels, boxes_true):  # BCE on logits taken as p
    bce = torch.nn.functional.binary_cross_entropy(logits.clamp(1e-6, 1 - 1e-6), labels, reduction="sum")
    return bce + 0.5 * (labels * ((boxes_pred - boxes_true) ** 2).sum(1)).sum()


def loss_item(logits, boxes_pred, labels, boxes_true):
    return loss(logits, boxes_pred, labels, boxes_true).item()


def loss_detached(logits, boxes_pred, labels, boxes_true):
    return loss(logits.detach(), boxes_pred, labels, boxes_true).detach().clone().requires_grad_(True)


def loss_detached_boxes(logits, boxes_pred, labels, boxes_true):  # right value, no gradient to the boxes
    return loss(logits, boxes_pred.detach(), labels, boxes_true)


def loss_per_pair(logits, boxes_pred, labels, boxes_true):  # forgot to sum: one loss per pair
    bce = torch.nn.functional.binary_cross_entropy_with_logits(logits, labels, reduction="none")
    return bce + 0.5 * labels * ((boxes_pred - boxes_true) ** 2).sum(1)


def loss_no_box_term(logits, boxes_pred, labels, boxes_true):  # the cross-entropy alone
    return torch.nn.functional.binary_cross_entropy_with_logits(logits, labels, reduction="sum")


def loss_box_term_subtracted(logits, boxes_pred, labels, boxes_true):
    bce = torch.nn.functional.binary_cross_entropy_with_logits(logits, labels, reduction="sum")
    return bce - 0.5 * (labels * ((boxes_pred - boxes_true) ** 2).sum(1)).sum()


def loss_bce_sign_flipped(logits, boxes_pred, labels, boxes_true):  # the log-likelihood, not its negative
    p = torch.sigmoid(logits)
    log_likelihood = (labels * torch.log(p) + (1 - labels) * torch.log(1 - p)).sum()
    return log_likelihood + 0.5 * (labels * ((boxes_pred - boxes_true) ** 2).sum(1)).sum()


def loss_box_term_only(logits, boxes_pred, labels, boxes_true):
    return 0.5 * (labels * ((boxes_pred - boxes_true) ** 2).sum(1)).sum() + 0 * logits.sum()


def test_reference_loss_by_hand():
    name, logits, pred, labels, true = _loss_cases()[0]
    value, grad_logits, grad_boxes = _reference_loss(logits, pred, labels, true)
    assert value == pytest.approx(3 * math.log(2) + 0.025)  # -ln 1/2 - ln 1/4 + 0.5 * 0.05
    assert grad_logits.tolist() == pytest.approx([0.5 - 1.0, 0.75 - 0.0])  # sigmoid(logit) - p*
    assert torch.all(grad_boxes[1] == 0)  # no box gradient on a negative


def test_loss_cases_cover_all_negative_batches():
    cases = _loss_cases()
    assert sum(float(labels.sum()) == 0 and len(labels) > 1 for _, _, _, labels, _ in cases) >= 2
    for name, logits, pred, labels, true in cases:
        assert logits.dtype == torch.float64 and pred.shape == true.shape == (len(labels), 4), name
        assert torch.all(true[labels == 0] == 0), name


@pytest.mark.parametrize("fn", [loss, loss_by_the_letter])
def test_check_detection_loss_accepts_correct(fn, capsys):
    assert check_detection_loss(fn) is True
    assert "correct" in capsys.readouterr().out


@pytest.mark.parametrize("fn", [loss_mean, loss_box_on_all, loss_lambda_1, loss_norm_not_squared,
                                loss_mean_over_positives, loss_probabilities_as_logits, loss_item, loss_detached,
                                loss_detached_boxes, loss_per_pair])
def test_check_detection_loss_rejects_wrong_without_raising(fn, capsys):
    assert check_detection_loss(fn) is False
    assert "wrong on case" in capsys.readouterr().out


def test_check_detection_loss_explains(capsys):
    assert check_detection_loss(loss_mean) is False
    assert "divided by the batch size" in capsys.readouterr().out
    assert check_detection_loss(loss_item) is False
    assert "scalar torch tensor" in capsys.readouterr().out
    assert check_detection_loss(loss_detached) is False
    assert "gradient with respect to logits" in capsys.readouterr().out
    assert check_detection_loss(loss_detached_boxes) is False
    assert "gradient with respect to boxes_pred" in capsys.readouterr().out
    assert check_detection_loss(loss_box_on_all) is False
    assert "expected L = " in capsys.readouterr().out


@pytest.mark.parametrize("fn, what", [
    (loss_mean, "your L is the sum divided by the batch size B"),
    (loss_no_box_term, "the box term is missing"),
    (loss_box_term_subtracted, "the box term has the wrong sign"),
    (loss_bce_sign_flipped, "the cross-entropy has the wrong sign"),
    (loss_box_term_only, "the cross-entropy term is missing"),
    (loss_box_on_all, "the indicator 1_i^obj is missing"),
    (loss_lambda_1, "lambda is off"),
    (loss_norm_not_squared, "the box error is not squared"),
    (loss_mean_over_positives, "your box term is averaged over the positives"),
])
def test_check_detection_loss_names_the_mistake(fn, what, capsys):
    assert check_detection_loss(fn) is False
    out = capsys.readouterr().out
    assert "expected L = " in out and f"what is wrong: {what}" in out, out


def test_every_loss_mistake_differs_from_eq_2_1_somewhere():
    cases = _loss_cases()
    for what, wrong in LOSS_MISTAKES.items():
        assert any(not math.isclose(float(wrong(lg, bp, lb, bt)), _reference_loss(lg, bp, lb, bt)[0], rel_tol=1e-6)
                   for _, lg, bp, lb, bt in cases), what


# ---------------------------------------------------------------------------- n-step returns
def returns_loop(rewards, dones, bootstrap, gamma):
    out, running = torch.zeros_like(rewards), bootstrap
    for t in reversed(range(len(rewards))):
        running = rewards[t] + gamma * (1 - dones[t]) * running
        out[t] = running
    return out


def returns_by_the_sum(rewards, dones, bootstrap, gamma):
    """R_t = sum_i gamma^i r_{t+i} up to the first end, + gamma^(n-t) V(s_n) if no end: numpy, per env."""
    r, d, v = rewards.numpy(), dones.numpy(), bootstrap.numpy()
    n, N = r.shape
    out = np.zeros((n, N))
    for j in range(N):
        for t in range(n):
            total, ended = 0.0, False
            for i in range(t, n):
                total += gamma ** (i - t) * r[i, j]
                if d[i, j]:
                    ended = True
                    break
            out[t, j] = total if ended else total + gamma ** (n - t) * v[j]
    return out.tolist()  # a list is accepted too


def returns_ignoring_dones(rewards, dones, bootstrap, gamma):
    return returns_loop(rewards, torch.zeros_like(dones), bootstrap, gamma)


def returns_no_bootstrap(rewards, dones, bootstrap, gamma):
    return returns_loop(rewards, dones, torch.zeros_like(bootstrap), gamma)


def returns_forward(rewards, dones, bootstrap, gamma):  # accumulates in the wrong direction
    out, running = torch.zeros_like(rewards), torch.zeros_like(bootstrap)
    for t in range(len(rewards)):
        running = rewards[t] + gamma * (1 - dones[t]) * running
        out[t] = running
    return out


def returns_transposed(rewards, dones, bootstrap, gamma):
    return returns_loop(rewards, dones, bootstrap, gamma).T


def returns_done_cuts_the_reward(rewards, dones, bootstrap, gamma):  # (1 - done) on the whole step
    out, running = torch.zeros_like(rewards), bootstrap
    for t in reversed(range(len(rewards))):
        running = (1 - dones[t]) * (rewards[t] + gamma * running)
        out[t] = running
    return out


def returns_gamma_on_every_term(rewards, dones, bootstrap, gamma):  # R_t = gamma r_t + gamma^2 r_{t+1} + ...
    out, running = torch.zeros_like(rewards), bootstrap
    for t in reversed(range(len(rewards))):
        running = gamma * (rewards[t] + (1 - dones[t]) * running)
        out[t] = running
    return out


def returns_bootstrap_gamma_squared(rewards, dones, bootstrap, gamma):  # V(s_n) discounted once more
    return returns_loop(rewards, dones, gamma * bootstrap, gamma)


def returns_bootstrap_undiscounted(rewards, dones, bootstrap, gamma):  # R_{n-1} = r_{n-1} + V(s_n)
    return returns_loop(rewards, dones, bootstrap / gamma, gamma)


def test_return_cases_by_hand():
    name, r, d, v, gamma = _return_cases()[0]
    assert returns_loop(torch.tensor(r), torch.tensor(d), torch.tensor(v), gamma)[:, 0].tolist() == [
        1 + 0.5 ** 2 * 2 + 0.5 ** 3 * 10, 0.5 * 2 + 0.25 * 10, 2 + 0.5 * 10]
    name, r, d, v, gamma = _return_cases()[1]  # the end at the last step: no bootstrap
    assert returns_loop(torch.tensor(r), torch.tensor(d), torch.tensor(v), gamma)[:, 0].tolist() == [1.5, 1.0, 2.0]


@pytest.mark.parametrize("fn", [returns_loop, returns_by_the_sum])
def test_check_n_step_returns_accepts_correct(fn, capsys):
    assert check_n_step_returns(fn) is True
    assert "correct" in capsys.readouterr().out


@pytest.mark.parametrize("fn", [returns_ignoring_dones, returns_no_bootstrap, returns_forward, returns_transposed])
def test_check_n_step_returns_rejects_wrong_without_raising(fn, capsys):
    assert check_n_step_returns(fn) is False
    assert "wrong on case" in capsys.readouterr().out


@pytest.mark.parametrize("fn, what", [
    (returns_ignoring_dones, "an episode's end does not cut your sum"),
    (returns_no_bootstrap, "the critic's bootstrap is missing"),
    (returns_done_cuts_the_reward, "your done mask cuts the step's own reward too"),
    (returns_gamma_on_every_term, "gamma's power is off by one: each reward of your sum carries one gamma too many"),
    (returns_bootstrap_gamma_squared, "gamma's power on V(s_n) is off by one: yours discounts it once more"),
    (returns_bootstrap_undiscounted, "gamma's power on V(s_n) is off by one: yours adds it undiscounted"),
    (returns_forward, "you accumulate forward in time"),
])
def test_check_n_step_returns_names_the_mistake(fn, what, capsys):
    assert check_n_step_returns(fn) is False
    out = capsys.readouterr().out
    assert "wrong on case" in out and f"what is wrong: {what}" in out, out


def test_every_return_mistake_differs_from_the_library_somewhere():
    from vgpl_edu.agents.common import n_step_returns

    for what, wrong in RETURN_MISTAKES.items():
        differs = False
        for _, r, d, v, gamma in _return_cases():
            r, d, v = (torch.tensor(x, dtype=torch.float64) for x in (r, d, v))
            differs |= not torch.allclose(wrong(r, d, v, gamma), n_step_returns(r, d, v, gamma))
        assert differs, what


def returns_cut_one_step_early(rewards, dones, bootstrap, gamma):  # done_{t+1} cuts after t: in no formula
    out, running = torch.zeros_like(rewards), bootstrap
    for t in reversed(range(len(rewards))):
        after = dones[t + 1] if t + 1 < len(rewards) else torch.zeros_like(dones[t])
        running = rewards[t] + gamma * (1 - after) * running
        out[t] = running
    return out


def test_check_n_step_returns_explains(capsys):
    assert check_n_step_returns(returns_cut_one_step_early) is False
    out = capsys.readouterr().out
    assert "does done_t cut the sum at step t?" in out and "what is wrong" not in out, out
    assert check_n_step_returns(returns_transposed) is False
    assert "expected shape" in capsys.readouterr().out
    assert check_n_step_returns(not_implemented) is False
    assert "not implemented yet" in capsys.readouterr().out
    with pytest.raises(TypeError, match="check_n_step_returns expects a function"):
        check_n_step_returns(1.0)


# ---------------------------------------------------------------------------- both
def test_checkers_handle_not_implemented(capsys):
    assert check_incremental_reward(not_implemented) is False
    assert "not implemented yet" in capsys.readouterr().out
    assert check_detection_loss(not_implemented) is False
    assert "not implemented yet" in capsys.readouterr().out


def test_checkers_report_an_exception_without_raising(capsys):
    assert check_detection_loss(lambda *args: 1 / 0) is False
    assert "ZeroDivisionError" in capsys.readouterr().out


def test_checkers_need_a_callable():
    with pytest.raises(TypeError, match="check_incremental_reward expects a function"):
        check_incremental_reward([0.1, 0.2])
    with pytest.raises(TypeError, match="check_detection_loss expects a function"):
        check_detection_loss(0.5)


def test_exported():
    assert {"check_incremental_reward", "check_detection_loss", "check_n_step_returns"} <= set(exercises.__all__)
