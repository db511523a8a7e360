"""The checkers of notebook 02: they accept right answers (written differently from the library),
reject wrong ones without raising, and hint at an unwritten one."""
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
