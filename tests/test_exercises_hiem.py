"""The checkers of notebook 02: they accept right answers (written differently from the library),
reject wrong ones without raising, and hint at an unwritten one."""
import pytest
import torch

from vgpl_edu.exercises import check_alpha_schedule, check_extrinsic_target, check_termination_loss


def target_right(reward, done, gamma, beta_next, q_next_option, q_next_best):
    u = q_next_option + beta_next * (q_next_best - q_next_option)
    return reward + gamma * (1 - done) * u


def target_swapped(reward, done, gamma, beta_next, q_next_option, q_next_best):  # beta weighs the wrong value
    return reward + gamma * (1 - done) * (beta_next * q_next_option + (1 - beta_next) * q_next_best)


def target_no_done(reward, done, gamma, beta_next, q_next_option, q_next_best):
    return reward + gamma * ((1 - beta_next) * q_next_option + beta_next * q_next_best)


def term_right(term_next, q_next_option, v_next, margin):
    return torch.mean(term_next * (q_next_option.detach() - v_next + margin))


def term_no_stopgrad(term_next, q_next_option, v_next, margin):
    return (term_next * (q_next_option - v_next + margin)).mean()


def term_no_margin(term_next, q_next_option, v_next, margin):
    return (term_next * (q_next_option - v_next).detach()).mean()


def alpha_right(episode, decay, delay):
    if episode <= delay:
        return 1.0
    return max(0.0, 1.0 - (episode - delay) / decay)


def alpha_no_delay(episode, decay, delay):
    return max(0.0, 1.0 - episode / decay)


def unwritten(*args):
    raise NotImplementedError


def test_the_checkers_accept_right_answers(capsys):
    assert check_extrinsic_target(target_right)
    assert check_termination_loss(term_right)
    assert check_alpha_schedule(alpha_right)
    assert capsys.readouterr().out.count("correct") == 3


def test_the_checkers_reject_wrong_answers_without_raising(capsys):
    assert not check_extrinsic_target(target_swapped)
    assert not check_extrinsic_target(target_no_done)
    assert not check_termination_loss(term_no_stopgrad)
    assert not check_termination_loss(term_no_margin)
    assert not check_alpha_schedule(alpha_no_delay)
    out = capsys.readouterr().out
    assert "wrong on case" in out and "stopgrad" in out
    assert not check_alpha_schedule(unwritten)
    assert "not implemented yet" in capsys.readouterr().out


# ---------------------------------------------------------------- the checkers name the part that is wrong
def target_no_mixing(reward, done, gamma, beta_next, q_next_option, q_next_best):  # the option always goes on
    return reward + gamma * (1 - done) * q_next_option


def target_gamma_squared(reward, done, gamma, beta_next, q_next_option, q_next_best):
    return reward + gamma ** 2 * (1 - done) * ((1 - beta_next) * q_next_option + beta_next * q_next_best)


def target_no_gamma(reward, done, gamma, beta_next, q_next_option, q_next_best):
    return reward + (1 - done) * ((1 - beta_next) * q_next_option + beta_next * q_next_best)


def term_margin_flipped(term_next, q_next_option, v_next, margin):
    return (term_next * ((q_next_option - v_next).detach() - margin)).mean()


def term_advantage_flipped(term_next, q_next_option, v_next, margin):
    return (term_next * ((v_next - q_next_option).detach() + margin)).mean()


def term_summed(term_next, q_next_option, v_next, margin):
    return (term_next * ((q_next_option - v_next).detach() + margin)).sum()


def alpha_unclipped(episode, decay, delay):
    return (decay - max(episode - delay, 0)) / decay


def alpha_late(episode, decay, delay):
    return 1.0 if episode <= delay + 1 else max(0.0, 1.0 - (episode - delay - 1) / decay)


def target_other(reward, done, gamma, beta_next, q_next_option, q_next_best):  # no common mistake
    return reward + 0.5


@pytest.mark.parametrize("checker, fn, words", [
    (check_extrinsic_target, target_no_mixing, "the termination mixing is missing"),
    (check_extrinsic_target, target_swapped, "beta' weighs the wrong value"),
    (check_extrinsic_target, target_no_done, "the done mask is missing"),
    (check_extrinsic_target, target_gamma_squared, "gamma's power is off"),
    (check_extrinsic_target, target_no_gamma, "gamma's power is off: a 1-step return discounts U once, by gamma; "
                                               "yours does not"),
    (check_termination_loss, term_no_margin, "the margin xi is missing"),
    (check_termination_loss, term_margin_flipped, "the margin's sign is flipped"),
    (check_termination_loss, term_advantage_flipped, "the advantage's sign is flipped"),
    (check_termination_loss, term_summed, "the sum over the batch instead of its mean"),
    (check_alpha_schedule, alpha_no_delay, "alpha's delay is ignored"),
    (check_alpha_schedule, alpha_unclipped, "alpha falls below 0"),
    (check_alpha_schedule, alpha_late, "the fall starts one episode late"),
])
def test_a_common_mistake_is_named(capsys, checker, fn, words):
    assert not checker(fn)
    out = capsys.readouterr().out
    assert "wrong on case" in out and f"what is wrong: {words}" in out
    assert out.count("what is wrong") == 1


def test_an_uncommon_mistake_gets_no_name(capsys):
    assert not check_extrinsic_target(target_other)
    out = capsys.readouterr().out
    assert "wrong on case" in out and "what is wrong" not in out
    assert not check_termination_loss(term_no_stopgrad)  # its value is right: only the gradient is wrong
    out = capsys.readouterr().out
    assert "stopgrad" in out and "what is wrong" not in out
