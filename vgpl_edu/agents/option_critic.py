"""Option-Critic (Bacon, Harb and Precup 2017) with 4 options: the OC row of Table 3.1.

The options are learned from the extrinsic reward alone; only their number is set by hand. On the
high level's trunk (`SearchTrunk`), three heads: the option values Q_Omega(s, w), the terminations
beta(s, w) (sigmoid) and the intra-option policies pi_w(a | s) (softmax over the atomic actions).

Acting: an option w is picked epsilon-greedily on Q_Omega where the last one ended; its policy
draws the actions; after each step the option ends at s' with probability beta(s', w).

Learning, online on the N envs' transitions (s, w, a, r, s'), as the paper's Algorithm 1:
- critic: Q_Omega(s, w) regresses to U = r + gamma (1 - done) [(1 - beta(s', w)) Q'(s', w) +
  beta(s', w) max_w' Q'(s', w')] (Eq. 3.2's `extrinsic_target`, the same equation; Q' the target net);
- intra-option policy gradient: -log pi_w(a | s) (U - Q_Omega(s, w)), plus an entropy bonus;
- termination gradient: beta(s', w) (Q_Omega(s', w) - V(s') + xi) with xi = 0.01 (Eq. 3.5's `termination_loss`).
Two pitfalls of public ports are avoided: the termination is evaluated at s' (not s), and no
gradient flows through U (it is computed under no_grad).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from .. import budget as _budget
from ..utils.checks import check_labels, check_shape
from .common import NUM_ACTIONS, TrainConfig, _copy_net, epsilon_greedy_choices, extrinsic_target, termination_loss
from .nets import SearchTrunk
from .search import HIDDEN, SIZE, AnySearchTask, SearchInputs


@dataclass(frozen=True)
class OCConfig:
    """Option-Critic's own constants."""

    num_options: int = 4
    termination_margin: float = 0.01
    """xi, the termination regulariser of Bacon et al."""
    entropy_weight: float = 0.01
    gamma: float = 0.99


class OptionCriticNet(nn.Module):
    """Q_Omega(s, w) (B, W), beta(s, w) (B, W) and the intra-option logits (B, W, A) on one trunk."""

    def __init__(self, n_classes: int, n_targets: int, num_options: int = 4, hidden: int = HIDDEN,
                 size: int = SIZE) -> None:
        super().__init__()
        self.num_options = num_options
        self.trunk = SearchTrunk(n_classes, n_targets, size=size, hidden=hidden)
        self.q_head = nn.Linear(hidden, num_options)
        self.term_head = nn.Linear(hidden, num_options)
        self.policy_head = nn.Linear(hidden, num_options * NUM_ACTIONS)

    def forward(self, semantic: torch.Tensor, depth: torch.Tensor, target: torch.Tensor):
        z = self.trunk(semantic, depth, target)
        logits = self.policy_head(z).reshape(len(z), self.num_options, NUM_ACTIONS)
        return self.q_head(z), torch.sigmoid(self.term_head(z)), logits


def option_critic_losses(q: torch.Tensor, logits: torch.Tensor, term_next: torch.Tensor, q_next: torch.Tensor,
                         q_next_target: torch.Tensor, option: torch.Tensor, action: torch.Tensor,
                         reward: torch.Tensor, done: torch.Tensor, cfg: OCConfig) -> dict[str, torch.Tensor]:
    """The three losses of one batch of transitions (s, w, a, r, s'), each named by what it trains.

    q, logits: Q_Omega(s, .) and the policies' logits at s (with gradient); term_next, q_next:
    beta(s', .) and Q_Omega(s', .) of the online net at s' (term_next with gradient); q_next_target:
    Q'(s', .) of the target net. Returns {"critic", "policy", "termination"}. Shapes: q, term_next, q_next,
    q_next_target (B, W); logits (B, W, A); option (B,) ids in 0..W-1, action (B,) ids in 0..A-1; reward, done (B,)."""
    dims = check_shape("q", q, ("B", "W"), numpy=False)
    check_shape("logits", logits, ("B", "W", "A"), dims, numpy=False)
    for name, x in (("term_next", term_next), ("q_next", q_next), ("q_next_target", q_next_target)):
        check_shape(name, x, ("B", "W"), dims, numpy=False)
    for name, x in (("option", option), ("action", action), ("reward", reward), ("done", done)):
        check_shape(name, x, ("B",), dims, numpy=False)
    check_labels("option", option, dims["W"][0])
    check_labels("action", action, dims["A"][0])
    rows = torch.arange(len(option))
    with torch.no_grad():  # U: no gradient through the target (a pitfall of public ports)
        beta = term_next.detach()[rows, option]
        u = extrinsic_target(reward, done, cfg.gamma, beta, q_next_target[rows, option], q_next_target.max(dim=1).values)
    q_taken = q[rows, option]
    critic = (q_taken - u).pow(2).mean()
    log_pi = torch.log_softmax(logits[rows, option], dim=1)
    entropy = -(log_pi.exp() * log_pi).sum(dim=1).mean()
    policy = -(log_pi[rows, action] * (u - q_taken.detach())).mean() - cfg.entropy_weight * entropy
    alive = done == 0  # where the episode went on, beta(s', w) decided whether w continues
    termination = termination_loss(term_next[rows, option][alive], q_next.detach()[rows, option][alive],
                                   q_next.detach().max(dim=1).values[alive], cfg.termination_margin) if alive.any() \
        else torch.zeros(())
    return {"critic": critic, "policy": policy, "termination": termination}


def train_option_critic(task: AnySearchTask, train: TrainConfig, cfg: OCConfig = OCConfig(),
                        desc: str = "OC") -> tuple[dict[str, nn.Module], dict]:
    """Option-Critic, online on `train.num_envs` envs; the target net synced every `target_update` steps."""
    from ..utils.seeding import seed_everything

    seed_everything(train.seed)
    rng = np.random.default_rng(train.seed)
    N = train.num_envs
    env = task.env(N)
    inputs = SearchInputs(N, task.tables)
    obs, info = env.reset(seed=train.seed)
    inputs.start(np.arange(N), task.tables.rows(info), obs["target"])
    net = OptionCriticNet(len(task.tables.categories), obs["target"].shape[1], cfg.num_options, size=task.size)
    target_net = _copy_net(net)
    opt = torch.optim.Adam(net.parameters(), lr=train.lr)
    option, needs = np.zeros(N, np.int64), np.ones(N, bool)
    successes: list[bool] = []
    curve: list[tuple[int, float]] = []
    bar = _budget.progress(None, total=train.steps, desc=desc, unit="step")
    for k, step in enumerate(range(0, train.steps, N)):
        x = inputs.tensors(inputs.state())
        q, _, logits = net(*x)
        if needs.any():
            option[needs] = epsilon_greedy_choices(q[needs], train.epsilon(step), rng, draws="coins_first")
            needs[:] = False
        opt_t = torch.from_numpy(option)
        action = torch.distributions.Categorical(logits=logits.detach()[torch.arange(N), opt_t]).sample()
        obs, reward, terminated, truncated, info = env.step(action.numpy())
        ended = terminated | truncated
        x_next = inputs.tensors(inputs.step(obs, info))
        q_next, term_next, _ = net(*x_next)
        with torch.no_grad():
            q_next_target, _, _ = target_net(*x_next)
        losses = option_critic_losses(q, logits, term_next, q_next, q_next_target, opt_t, action,
                                      torch.as_tensor(reward, dtype=torch.float32),
                                      torch.as_tensor(terminated, dtype=torch.float32), cfg)
        opt.zero_grad()
        sum(losses.values()).backward()
        nn.utils.clip_grad_norm_(net.parameters(), 10.0)
        opt.step()
        if (k + 1) % max(1, train.target_update // 4) == 0:
            target_net.load_state_dict(net.state_dict())
        beta = term_next.detach()[torch.arange(N), opt_t].numpy()
        needs = ended | (rng.random(N) < beta)  # beta evaluated at s'
        successes.extend(terminated[ended].tolist())
        if successes and k % 100 == 0:
            curve.append((step, float(np.mean(successes[-100:]))))
        bar.update(N)
    bar.close()
    env.close()
    return {"net": net}, {"curve": curve, "episodes": len(successes)}


class OptionCriticPolicy:
    """A trained Option-Critic as a test policy for `evaluate`: options epsilon-greedy with
    `epsilon`, actions drawn from the option's policy, terminations drawn from beta."""

    def __init__(self, task: AnySearchTask, net: OptionCriticNet, epsilon: float = 0.05, seed: int = 0) -> None:
        self.task, self.net, self.epsilon = task, net.eval(), float(epsilon)
        self.tables = task.tables
        self.rng = np.random.default_rng(seed)
        self.generator = torch.Generator().manual_seed(seed)

    def reset(self, obs: dict, info: dict) -> None:
        n = len(info["pose_id"])
        self.inputs = SearchInputs(n, self.tables)
        self.inputs.start(np.arange(n), self.tables.rows(info), obs["target"])
        self.option, self.needs, self.first = np.zeros(n, np.int64), np.ones(n, bool), True
        self.log: list[np.ndarray] = []

    def __call__(self, obs: dict, info: dict) -> np.ndarray:
        if not self.first:
            self.inputs.step(obs, info)
        with torch.no_grad():
            q, term, logits = self.net(*self.inputs.tensors(self.inputs.state()))
        if not self.first:  # the option ends at s' (this state) with probability beta(s', w)
            self.needs |= self.rng.random(len(self.option)) < term.numpy()[np.arange(len(self.option)), self.option]
        self.first = False
        if self.needs.any():
            self.option[self.needs] = epsilon_greedy_choices(q[self.needs], self.epsilon, self.rng, draws="coins_first")
            self.needs[:] = False
        self.log.append(self.option.copy())
        probs = torch.softmax(logits[torch.arange(len(self.option)), torch.from_numpy(self.option)], dim=1)
        return torch.multinomial(probs, 1, generator=self.generator).squeeze(1).numpy()
