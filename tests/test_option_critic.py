"""Option-Critic (`vgpl_edu.agents.option_critic`): its three gradients on a two-state chain, by hand."""
import torch

from vgpl_edu.agents.option_critic import OCConfig, OptionCriticNet, option_critic_losses


def test_option_critic_gradients_on_a_two_state_chain():
    # s0 -> s1 under option 0 with action 1, reward 0, the episode goes on; gamma 0.5, no entropy bonus
    cfg = OCConfig(gamma=0.5, entropy_weight=0.0, termination_margin=0.01)
    q = torch.tensor([[1.0, 0.5]], requires_grad=True)  # Q_Omega(s0, .)
    logits = torch.zeros(1, 2, 2, requires_grad=True)  # pi_w(. | s0) uniform for both options
    term_next = torch.tensor([[0.25, 0.5]], requires_grad=True)  # beta(s1, .): evaluated at s', not s
    q_next = torch.tensor([[2.0, 3.0]], requires_grad=True)  # online Q_Omega(s1, .)
    q_next_target = torch.tensor([[2.0, 4.0]])  # target net Q'(s1, .)
    losses = option_critic_losses(q, logits, term_next, q_next, q_next_target, torch.tensor([0]), torch.tensor([1]),
                                  torch.tensor([0.0]), torch.tensor([0.0]), cfg)
    # U = r + gamma [(1 - beta(s1, 0)) Q'(s1, 0) + beta(s1, 0) max Q'(s1)] = 0.5 (0.75 * 2 + 0.25 * 4) = 1.25
    assert torch.isclose(losses["critic"], torch.tensor((1.0 - 1.25) ** 2))
    sum(losses.values()).backward()
    assert torch.allclose(q.grad, torch.tensor([[2 * (1.0 - 1.25), 0.0]]))  # the critic: only Q(s0, w0)
    # intra-option policy gradient: -(U - Q(s0, w0)) (onehot(a) - pi) on option 0's logits only
    assert torch.allclose(logits.grad, torch.tensor([[[0.125, -0.125], [0.0, 0.0]]]))
    # termination gradient at s1: Q(s1, w0) - V(s1) + xi = 2 - 3 + 0.01; beta of w0 only
    assert torch.allclose(term_next.grad, torch.tensor([[-0.99, 0.0]]))
    assert q_next.grad is None or not q_next.grad.any()  # no gradient through the advantage or the target


def test_an_ended_episode_trains_no_termination_and_bootstraps_nothing():
    cfg = OCConfig(gamma=0.5, entropy_weight=0.0)
    q = torch.tensor([[0.2, 0.1]], requires_grad=True)
    term_next = torch.tensor([[0.5, 0.5]], requires_grad=True)
    losses = option_critic_losses(q, torch.zeros(1, 2, 3, requires_grad=True), term_next, torch.tensor([[5.0, 5.0]]),
                                  torch.tensor([[5.0, 5.0]]), torch.tensor([1]), torch.tensor([2]),
                                  torch.tensor([1.0]), torch.tensor([1.0]), cfg)
    assert torch.isclose(losses["critic"], torch.tensor((0.1 - 1.0) ** 2))  # U = r: the goal ends the episode
    assert float(losses["termination"]) == 0.0


def test_the_network_heads():
    net = OptionCriticNet(n_classes=5, n_targets=7, num_options=4)
    q, beta, logits = net(torch.rand(3, 4, 5, 10, 10), torch.rand(3, 4, 10, 10), torch.eye(7)[:3])
    assert q.shape == beta.shape == (3, 4) and logits.shape == (3, 4, 6) and bool(((beta > 0) & (beta < 1)).all())
