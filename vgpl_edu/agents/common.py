"""The core of the agents: every piece that more than one method uses, written once.

In reading order: replay, the episodes that N vector envs share, exploration (epsilon's schedule and
epsilon-greedy, `epsilon_greedy_choices`), the Double-DQN target and its learner (chapter 5), the
option's 1-step target and termination loss (chapter 3: HIEM and Option-Critic), the n-step returns
and the A2C loss (chapter 2: every actor-critic), and the training sizes of the house-search
learners (`TrainConfig`, over the `NUM_ACTIONS` nav6 actions). A method module imports these and
never another method module. (Checkpoints: `vgpl_edu.utils.checkpoint`.)
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import torch
from torch import nn

from ..utils.checks import check_labels, check_range, check_shape, check_values_in


class ReplayBuffer:
    """A ring buffer of transitions, one preallocated numpy array per field.

    spec: {field: (shape, dtype)}; `add(**fields)` stores one transition, `add_batch(**fields)`
    several (each field with a leading batch dimension, e.g. one transition per vector env),
    `sample(n, rng)` returns a dict of torch tensors of n transitions drawn uniformly.
    """

    def __init__(self, capacity: int, spec: dict[str, tuple[tuple[int, ...], Any]]) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be positive; got {capacity}")
        self.capacity = int(capacity)
        self.data = {k: np.zeros((self.capacity, *shape), dtype=dtype) for k, (shape, dtype) in spec.items()}
        self.size = 0
        self._next = 0

    def __len__(self) -> int:
        return self.size

    def add(self, **fields) -> None:
        i = self._next
        for k, arr in self.data.items():
            arr[i] = fields[k]
        self._next = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def add_batch(self, **fields) -> None:
        """Store k transitions at once: every field an array of k rows (k may be 0)."""
        k = len(next(iter(fields.values())))
        if k == 0:
            return
        if k > self.capacity:  # only the last `capacity` would survive
            fields = {name: np.asarray(v)[-self.capacity:] for name, v in fields.items()}
            k = self.capacity
        idx = (self._next + np.arange(k)) % self.capacity
        for name, arr in self.data.items():
            arr[idx] = fields[name]
        self._next = int((self._next + k) % self.capacity)
        self.size = min(self.size + k, self.capacity)

    def sample_indices(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n slots drawn uniformly (with replacement) among the stored transitions."""
        return rng.integers(self.size, size=n)

    def take(self, idx: np.ndarray) -> dict[str, torch.Tensor]:
        """The transitions in slots `idx` as torch tensors, one per field."""
        return {k: torch.from_numpy(arr[idx]) for k, arr in self.data.items()}

    def sample(self, n: int, rng: np.random.Generator) -> dict[str, torch.Tensor]:
        return self.take(self.sample_indices(n, rng))


@dataclass
class Rollout:
    """What a run of episodes did, one entry per episode (in episode order)."""

    returns: np.ndarray
    """the sum of each episode's rewards"""
    success: np.ndarray
    """bool: the episode terminated at its goal"""
    steps: np.ndarray
    """env steps the episode took"""
    min_steps: np.ndarray
    """shortest path length from its start to its goal"""
    traces: list[dict] | None = None
    """per episode what it did step by step, where the loop records it"""

    @classmethod
    def empty(cls, episodes: int, records: bool = False) -> Rollout:
        return cls(np.zeros(episodes), np.zeros(episodes, bool), np.zeros(episodes, np.int64),
                   np.zeros(episodes, np.int64), [None] * episodes if records else None)


class VectorEpisodes:
    """`total` episodes shared by the N envs of a vector env whose autoreset is disabled.

    Env i runs episode `episode[i]`; when it ends, `next` resets it with `options(k)` for the
    next episode k not yet started, so each episode's index can drive its epsilon and its
    curriculum. Once every episode has started, an env that ends turns idle (`episode[i] ==
    -1`, `active[i]` False): it is reset anyway (an env without autoreset must be before it
    steps again), and its steps count for nothing.
    """

    def __init__(self, env: Any, total: int, options: Callable[[int], dict] | None = None) -> None:
        if isinstance(total, bool) or not isinstance(total, (int, np.integer)) or total < 1:
            raise ValueError(f"episodes must be a positive int; got {total!r}")
        self.env, self.total, self.options = env, int(total), options or (lambda k: {})
        n = env.num_envs
        self.episode = np.where(np.arange(n) < total, np.arange(n), -1)
        self.started = min(n, self.total)

    @property
    def active(self) -> np.ndarray:
        """(N,) bool: the envs running one of the `total` episodes."""
        return self.episode >= 0

    def _reset(self, mask: np.ndarray, seed: int | None = None) -> tuple[dict, dict]:
        per_env = [self.options(int(k)) if m and k >= 0 else {} for k, m in zip(self.episode, mask)]
        keys = sorted({key for d in per_env for key in d})
        options = {key: [d.get(key) for d in per_env] for key in keys}  # one value (or None) per env
        return self.env.reset(seed=seed, options={**options, "reset_mask": mask})

    def reset(self, seed: int | None = None) -> tuple[dict, dict]:
        """Begin the first N episodes (env i gets seed + i)."""
        return self._reset(np.ones(self.env.num_envs, bool), seed)

    def next(self, ended: np.ndarray) -> tuple[dict, dict]:
        """Reset the `ended` envs, each into the next episode not yet started (or idle)."""
        for i in np.flatnonzero(ended).tolist():
            if self.started < self.total:
                self.episode[i], self.started = self.started, self.started + 1
            else:
                self.episode[i] = -1
        return self._reset(np.asarray(ended, bool))


def linear_epsilon(step, start: float, end: float, duration: int):
    """Epsilon annealed linearly from `start` to `end` over `duration` steps (or episodes);
    `step` an int or an array of them (one per env: each env's episode index)."""
    if duration <= 0:
        return end + 0.0 * np.asarray(step, dtype=float)
    return end + (start - end) * np.clip(1.0 - np.asarray(step, dtype=float) / duration, 0.0, 1.0)


def rollout_steps(total: int, num_envs: int, n_steps: int = 1) -> int:
    """The atomic env steps a training loop takes that steps `num_envs` envs in rollouts of `n_steps`
    until `total` steps are reached (A2C's, the approach policy's: `while done < total`, `n_steps`
    vector steps at a time; DQN's one vector step at a time, `n_steps` 1): `total` rounded up to
    whole rollouts."""
    chunk = num_envs * n_steps
    return -(-int(total) // chunk) * chunk


DrawOrder = Literal["coins_first", "choices_first"]


def epsilon_greedy_choices(q: torch.Tensor | np.ndarray | Callable[[np.ndarray], torch.Tensor], epsilon,
                           rng: np.random.Generator, allowed: np.ndarray | None = None, *, draws: DrawOrder,
                           shape: tuple[int, int] | None = None, may_exploit: np.ndarray | None = None) -> np.ndarray:
    """Epsilon-greedy choices for a batch of B rows, (B,) ints: with probability `epsilon` (a float or
    (B,)) a uniform choice, else the argmax of the row's values (among `allowed` (B, K) bool where given:
    the sub-goals in view).

    q: (B, K) values (a tensor, gradient or not, or an array), or a function of the rows' indices that
    returns their (n, K) values (a batched net's forward pass, run under inference mode); then `shape`
    is (B, K). A trained model depends on the order of the random draws, so each caller names its own:
    - "coins_first" (chapter 3 and its baselines): every row's values, then a coin per row,
      `rng.random(B) < epsilon`, then one `rng.integers(allowed count)` per exploring row, in row order;
    - "choices_first" (chapter 5's goal grid): a uniform choice for every row, `rng.integers(K, size=B)`,
      then the coins, `rng.random(B) >= epsilon` greedy (and `may_exploit` (B,) bool where given), and
      the values of the greedy rows alone (one forward pass); no `allowed` mask.
    """
    lazy = callable(q)
    if lazy and shape is None:
        raise ValueError("shape=(B, K) is needed where q is a function of the rows")
    dims = {"B": (shape[0], "shape"), "K": (shape[1], "shape")} if lazy else check_shape("q", q, ("B", "K"))
    rows, k = dims["B"][0], dims["K"][0]
    _check_epsilon(epsilon, dims)
    if allowed is not None:
        check_shape("allowed", allowed, ("B", "K"), dims, kind="bool")
    if may_exploit is not None:
        check_shape("may_exploit", may_exploit, ("B",), dims)
    if draws == "coins_first":
        if may_exploit is not None:
            raise ValueError("may_exploit goes with draws='choices_first'")
        values = _values(q, np.arange(rows)) if lazy else q
        values = values.detach().numpy().copy() if torch.is_tensor(values) else np.array(values)
        if allowed is not None:
            values[~allowed] = -np.inf
        choice = values.argmax(axis=1)
        for i in np.flatnonzero(rng.random(rows) < epsilon).tolist():
            options = np.flatnonzero(allowed[i]) if allowed is not None else np.arange(k)
            choice[i] = options[rng.integers(options.size)]
        return choice
    if draws != "choices_first":
        raise ValueError(f"draws must be 'coins_first' or 'choices_first'; got {draws!r}")
    if allowed is not None:
        raise ValueError("an allowed mask goes with draws='coins_first' (its uniform draw counts each row's choices)")
    choice = rng.integers(k, size=rows)
    greedy = rng.random(rows) >= epsilon
    if may_exploit is not None:
        greedy &= np.asarray(may_exploit, bool)
    idx = np.flatnonzero(greedy)
    if idx.size:
        values = _values(q, idx) if lazy else q[idx]
        choice[idx] = torch.as_tensor(values).argmax(1).numpy()
    return choice


def _check_epsilon(epsilon, dims) -> None:
    """epsilon: a probability, one for every row (a number) or one per row ((B,) array or tensor)."""
    if isinstance(epsilon, (np.ndarray, torch.Tensor)):
        check_shape("epsilon", epsilon, ("B",), dims)
    else:
        check_range("epsilon", epsilon, 0.0, 1.0, what=" (the probability of a uniform choice)")


def _values(q: Callable[[np.ndarray], torch.Tensor], rows: np.ndarray) -> torch.Tensor:
    with torch.inference_mode():
        return q(rows)


def double_dqn_targets(reward: torch.Tensor, discount: torch.Tensor, done: torch.Tensor,
                       next_online: torch.Tensor, next_target: torch.Tensor) -> torch.Tensor:
    """Double DQN (van Hasselt et al. 2016): y = r + discount (1 - done) Q'(s', argmax_a Q(s', a)).

    reward, discount, done: (B,) tensors; next_online, next_target: (B, A) Q values of s' from the online
    and target networks, with invalid choices already set to -inf in next_online. `discount` is gamma^k
    (in [0, 1]) for a k-step transition (an option that ran k low-level steps). Returns (B,).
    """
    dims = check_shape("reward", reward, ("B",), numpy=False)
    check_shape("discount", discount, ("B",), dims, numpy=False)
    check_shape("done", done, ("B",), dims, numpy=False)
    check_shape("next_online", next_online, ("B", "A"), dims, numpy=False)
    check_shape("next_target", next_target, ("B", "A"), dims, numpy=False)
    check_values_in("discount", discount, 0.0, 1.0, " (gamma^k of a k-step transition)")
    best = next_online.argmax(dim=1, keepdim=True)
    bootstrap = next_target.gather(1, best).squeeze(1)
    bootstrap = torch.where(torch.isfinite(bootstrap), bootstrap, torch.zeros_like(bootstrap))
    return reward + discount * (1.0 - done) * bootstrap


class Learner:
    """Online and target networks, optimiser, gradient clipping and target syncs."""

    def __init__(self, net: nn.Module, lr: float, optimizer: str = "rmsprop", clip: float = 40.0,
                 target_update: int = 1000) -> None:
        if optimizer not in ("rmsprop", "adam"):
            raise ValueError(f"optimizer must be one of 'rmsprop', 'adam'; got {optimizer!r}")
        self.q = net
        self.q_target = _copy_net(net)
        if optimizer == "adam":  # fused: one kernel for every parameter, ~3x faster on these small nets
            self.opt = torch.optim.Adam(self.q.parameters(), lr=lr, fused=True)
        else:
            self.opt = torch.optim.RMSprop(self.q.parameters(), lr=lr)
        self.clip, self.target_update, self.updates = clip, target_update, 0

    def step(self, q_taken: torch.Tensor, target: torch.Tensor) -> float:
        """One gradient step on the squared TD error (Eq. 5.2's form), then maybe sync the target.
        q_taken (with gradient), target: (B,) tensors."""
        dims = check_shape("q_taken", q_taken, ("B",), numpy=False)
        check_shape("target", target, ("B",), dims, numpy=False)
        loss = nn.functional.mse_loss(q_taken, target.detach())
        self.opt.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(self.q.parameters(), self.clip)
        self.opt.step()
        self.updates += 1
        if self.updates % self.target_update == 0:
            self.q_target.load_state_dict(self.q.state_dict())
        return float(loss.detach())


def _copy_net(net: nn.Module) -> nn.Module:
    import copy

    clone = copy.deepcopy(net)
    for p in clone.parameters():
        p.requires_grad_(False)
    return clone


def load_matching(net: nn.Module, state: dict[str, torch.Tensor]) -> list[str]:
    """Copy every parameter whose name and shape match (pre-trained initialisation); returns them."""
    own = net.state_dict()
    taken = [k for k, v in state.items() if k in own and own[k].shape == v.shape]
    own.update({k: state[k] for k in taken})
    net.load_state_dict(own)
    return taken


# ---------------------------------------------------------------- an option's target and termination (chapter 3)
def extrinsic_target(reward: torch.Tensor, done: torch.Tensor, gamma: float, beta_next: torch.Tensor,
                     q_next_option: torch.Tensor, q_next_best: torch.Tensor) -> torch.Tensor:
    """R_1^e of Eq. 3.2 with the greedy high level: r^e + gamma (1 - done) U(g, sg, s'), where
    U = (1 - term(s')) Q_h^e(s', g, sg) + term(s') V_h^e(s', g), the option continuing with
    probability 1 - beta_next. Eq. 3.3 regresses Q_h^e(s, g, sg) and Eq. 3.4 Q_l^e(s, g, sg, a) to it;
    Option-Critic's critic target U is the same equation.

    reward, done, beta_next (each in [0, 1]), q_next_option, q_next_best: (B,) tensors (or numpy arrays);
    gamma in [0, 1]. Returns (B,)."""
    dims = check_shape("reward", reward, ("B",))
    check_shape("done", done, ("B",), dims)
    check_shape("beta_next", beta_next, ("B",), dims)
    check_shape("q_next_option", q_next_option, ("B",), dims)
    check_shape("q_next_best", q_next_best, ("B",), dims)
    check_range("gamma", gamma, 0.0, 1.0, what=" (the discount)")
    check_values_in("beta_next", beta_next, 0.0, 1.0, " (the probability that the option ends at s')")
    return reward + gamma * (1.0 - done) * ((1.0 - beta_next) * q_next_option + beta_next * q_next_best)


def termination_loss(term_next: torch.Tensor, q_next_option: torch.Tensor, v_next: torch.Tensor,
                     margin: float = 0.005) -> torch.Tensor:
    """Eq. 3.5 (Bacon et al.'s termination gradient), as the public code writes it: the mean of
    term(s', g, sg) * (stopgrad(Q_h^e(s', g, sg) - V_h^e(s', g)) + margin). Its gradient raises
    term where the option is worse than the best one by more than the margin, and lowers it
    elsewhere; only term's parameters get a gradient.

    term_next (probabilities in [0, 1], with gradient), q_next_option, v_next: (B,) tensors; margin >= 0.
    Returns a scalar tensor."""
    dims = check_shape("term_next", term_next, ("B",), numpy=False)
    check_shape("q_next_option", q_next_option, ("B",), dims, numpy=False)
    check_shape("v_next", v_next, ("B",), dims, numpy=False)
    check_range("margin", margin, 0.0, what=" (xi: how much worse than the best option an option may be)")
    check_values_in("term_next", term_next, 0.0, 1.0, " (the probability that the option ends at s')")
    advantage = (q_next_option - v_next).detach() + margin
    return (term_next * advantage).mean()


# ---------------------------------------------------------------- the A2C update (chapter 2, section 2.3.2)
def n_step_returns(rewards: torch.Tensor, dones: torch.Tensor, bootstrap: torch.Tensor, gamma: float) -> torch.Tensor:
    """R_t = r_t + gamma (1 - done_t) R_{t+1}, with R_n = V(s_n) (Sec. 2.3.2, unnumbered: R_t = sum_i
    gamma^i r_{t+i} + V(s_{T+1}, g)); a done_t (the episode ended at step t) cuts the sum there.
    rewards, dones: (n, N); bootstrap: (N,) (tensors or numpy arrays); gamma in [0, 1]. Returns (n, N)."""
    dims = check_shape("rewards", rewards, ("n", "N"))
    check_shape("dones", dones, ("n", "N"), dims)
    check_shape("bootstrap", bootstrap, ("N",), dims)
    check_range("gamma", gamma, 0.0, 1.0, what=" (the discount)")
    returns = torch.zeros_like(rewards)
    running = bootstrap
    for t in range(len(rewards) - 1, -1, -1):
        running = rewards[t] + gamma * (1.0 - dones[t]) * running
        returns[t] = running
    return returns


def a2c_loss(logits: torch.Tensor, values: torch.Tensor, actions: torch.Tensor, returns: torch.Tensor,
             entropy_weight: float, value_weight: float = 0.5) -> tuple[torch.Tensor, dict[str, float]]:
    """L = L_p + lambda L_v - beta H (Sec. 2.3.2, unnumbered, with A3C's entropy bonus):
    L_p = -mean (R_t - V(s_t)) log pi(a_t | s_t) (the advantage held fixed), L_v = mean (R_t - V(s_t))^2.
    (`agents.vln.a2c_loss` is another function: the VLN agent's loss on its rollout.)

    logits: (B, A); values, returns: (B,); actions: (B,) integer ids in 0..A-1; entropy_weight (beta) and
    value_weight (lambda) >= 0."""
    dims = check_shape("logits", logits, ("B", "A"), numpy=False)
    check_shape("values", values, ("B",), dims, numpy=False)
    check_shape("actions", actions, ("B",), dims, numpy=False)
    check_shape("returns", returns, ("B",), dims, numpy=False)
    check_labels("actions", actions, dims["A"][0])
    check_range("entropy_weight", entropy_weight, 0.0, what=" (beta of the entropy bonus)")
    check_range("value_weight", value_weight, 0.0, what=" (lambda of the value loss)")
    log_pi = torch.log_softmax(logits, dim=1)  # (B, A)
    advantage = returns - values
    policy_loss = -(advantage.detach() * log_pi.gather(1, actions[:, None]).squeeze(1)).mean()
    value_loss = advantage.pow(2).mean()
    entropy = -(log_pi.exp() * log_pi).sum(1).mean()
    loss = policy_loss + value_weight * value_loss - entropy_weight * entropy
    return loss, {"policy_loss": policy_loss.item(), "value_loss": value_loss.item(), "entropy": entropy.item()}


# ---------------------------------------------------------------- the house-search learners' sizes (chapters 3, 5.4.2)
NUM_ACTIONS = 6  # nav6: forward, backward, left, right (0.2 m), rotate left, right (90 degrees)


@dataclass(frozen=True)
class TrainConfig:
    """How long and how fast a house-search learner trains (HIEM, the proxy, every baseline): our laptop scale."""

    steps: int = 100_000
    """atomic env steps of training (all envs together)"""
    num_envs: int = 16
    """episodes stepped side by side (one vector env)"""
    lr: float = 1e-3
    """Adam (the dissertation: RMSProp 1e-4 over 2 days)"""
    batch_size: int = 64
    """transitions per gradient step of a replay learner"""
    buffer: int = 100_000
    """replay capacity, in transitions"""
    learning_starts: int = 1_000
    """transitions in the replay before the first gradient step"""
    updates_per_step: int = 1
    """gradient steps per vector step of num_envs transitions (the dissertation: one every 100 steps)"""
    target_update: int = 500
    """gradient steps between target-network syncs"""
    epsilon_fraction: float = 0.3
    """epsilon falls from 1 to `epsilon_end` over this share of the steps (the dissertation: 10,000 steps)"""
    epsilon_end: float = 0.1
    """epsilon after its fall"""
    proxy_epsilon: float = 0.1
    """the frozen proxy's share of random actions (the public code: 0.1)"""
    seed: int = 0
    """seeds the weights, the draws and the envs' resets"""

    def __post_init__(self) -> None:
        for name in ("steps", "num_envs", "batch_size", "buffer", "updates_per_step", "target_update"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be positive; got {getattr(self, name)}")

    def epsilon(self, step: int) -> float:
        """Epsilon at env step `step`: linear from 1 to `epsilon_end` over `epsilon_fraction` of the steps."""
        return float(linear_epsilon(step, 1.0, self.epsilon_end, int(self.epsilon_fraction * self.steps)))
