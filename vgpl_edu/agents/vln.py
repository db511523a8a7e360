"""Section 6.1: vision-and-language navigation, the EnvDrop-style follower against the hierarchical
attentive-instruction model.

Both read an instruction of L words and, at every step, a panorama of 36 views f_{t,i} and the
navigable candidates a_{t,k} (Eq. 6.1, built by `vgpl_edu.envs.vln_batch.VLNBatch`; candidate 0 is STOP).

- The follower (EnvDrop without its augmentation, Tan et al. 2019) matches vision and language at
  every step: a Bi-LSTM encodes the words (Eq. 6.2), an attentive LSTM decoder attends to the views
  with its previous state and to the words with its new one (Eq. 6.3), and scores the candidates
  (Eq. 6.4).
- The hierarchical model decouples the two. Its high level attends over the words, queried by what
  the agent sees, to give an attentive instruction, the sub-goal (Eq. 6.5). Its low level is an
  LSTM on the views attended by that sub-goal, and it scores the candidates from its own state
  (Eq. 6.6). It never reads the words directly, so it can also be trained on the extra data of
  section 6.1: a visible object's label as a pseudo-instruction, with the shortest path to the
  viewpoint that sees the object largest (`extra_low_level`).

Training is imitation learning, teacher forcing (the expert's action is taken) then student
forcing (the agent's sampled action is taken, the expert's next hop from wherever it stands is the
target), with A2C fine-tuning after it as a flag (`a2c_iterations`), mixed with the imitation loss
as EnvDrop does. Each equation is one named method.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from ..budget import progress
from ..utils.seeding import seed_everything
from ..utils.checks import Dims, check_labels, check_range, check_shape

MODELS = ("follower", "hierarchical")


@dataclass
class VLNConfig:
    """How one VLN agent is built and trained."""

    model: str = "follower"
    """"follower" (Eq. 6.2-6.4) or "hierarchical" (Eq. 6.2, 6.5, 6.6)"""
    embedding: int = 64
    """word embedding size"""
    hidden: int = 128
    """LSTM size (the Bi-LSTM has hidden / 2 per direction, so each u_j has `hidden` numbers)"""
    dropout: float = 0.1
    """dropout on the word embeddings and the visual features"""
    teacher_iterations: int = 400
    """batches of imitation with teacher forcing"""
    student_iterations: int = 400
    """batches of imitation with student forcing, after teacher forcing"""
    a2c_iterations: int = 0
    """batches of A2C fine-tuning after imitation (0: none), mixed with the imitation loss"""
    il_weight: float = 0.2
    """weight of the imitation loss during A2C fine-tuning (EnvDrop's mix)"""
    batch: int = 32
    """episodes per batch"""
    lr: float = 1e-3
    """Adam learning rate"""
    subgoal_memory: bool = False
    """hierarchical model: False, the high level's query is what the agent sees (Eq. 6.5 as
    printed); True, it is joined with the low level's previous state h_{t-1}, so the high level can
    tell how far along the instruction it is"""
    extra_low_level: bool = False
    """section 6.1's extra data: every other batch is object routes (a visible object's label as
    the instruction, the shortest path to where it looks largest); hierarchical model only"""
    gamma: float = 0.9
    """A2C's discount"""
    seed: int = 1

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ValueError(f"model must be one of {MODELS}; got {self.model!r}")
        if self.extra_low_level and self.model != "hierarchical":
            raise ValueError("extra_low_level trains the hierarchical model's low level; the follower has none")
        for name in ("teacher_iterations", "student_iterations", "a2c_iterations"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0; got {getattr(self, name)}")
        if self.hidden % 2 or self.hidden < 2 or self.batch < 1:
            raise ValueError(f"hidden must be even and positive, batch positive; got {self.hidden}, {self.batch}")


def attend(query: torch.Tensor, keys: torch.Tensor, W: nn.Linear, mask: torch.Tensor | None = None):
    """Soft attention softmax_i(key_i^T W query) over keys (B, N, d_k) for a query (B, d_q), W mapping
    d_q to d_k (no bias). Masked keys (mask False) get weight 0. Returns (weights (B, N), the
    weighted sum of the keys (B, d_k)). mask: (B, N) bool, or None."""
    dims = check_shape("query", query, ("B", "d_q"), numpy=False)
    check_shape("keys", keys, ("B", "N", "d_k"), dims, numpy=False)
    if mask is not None:
        check_shape("mask", mask, ("B", "N"), dims, kind="bool", numpy=False)
    if (W.in_features, W.out_features) != (dims["d_q"][0], dims["d_k"][0]):
        raise ValueError(f"W must map the query's d_q = {dims['d_q'][0]} numbers to the keys' d_k = {dims['d_k'][0]}, "
                         f"got a Linear({W.in_features}, {W.out_features})")
    scores = torch.bmm(keys, W(query).unsqueeze(2)).squeeze(2)  # (B, N)
    if mask is not None:
        scores = scores.masked_fill(~mask, float("-inf"))
    weights = torch.softmax(scores, dim=1)
    return weights, torch.bmm(weights.unsqueeze(1), keys).squeeze(1)


class VLNAgent(nn.Module):
    """The follower or the hierarchical model (`VLNConfig.model`) on features of size `feature_dim`
    (a view's or a candidate's: F + 4 orientation numbers) and a vocabulary of `vocab_size` words."""

    def __init__(self, vocab_size: int, feature_dim: int, cfg: VLNConfig) -> None:
        super().__init__()
        self.cfg, H, D = cfg, cfg.hidden, feature_dim
        self.embed = nn.Embedding(vocab_size, cfg.embedding, padding_idx=0)
        self.encoder = nn.LSTM(cfg.embedding, H // 2, batch_first=True, bidirectional=True)
        self.drop = nn.Dropout(cfg.dropout)
        self.lstm = nn.LSTMCell(2 * D, H)  # input [f~_t; a~_{t-1}]
        self.W_A = nn.Linear(H, D, bias=False)  # Eq. 6.4 / 6.6: a_{t,k}^T W_A h
        self.critic = nn.Linear(H, 1)  # A2C's value, from the state that scores the candidates
        if cfg.model == "follower":
            self.W_F = nn.Linear(H, D, bias=False)  # views attended by h~_{t-1}
            self.W_U = nn.Linear(H, H, bias=False)  # words attended by h_t
            self.W = nn.Linear(2 * H, H, bias=False)  # h~_t = tanh(W [u~_t; h_t])
        else:
            query = D + H if cfg.subgoal_memory else D  # Eq. 6.5: words attended by what the agent sees
            self.W_U = nn.Linear(query, H, bias=False)
            self.W_F = nn.Linear(H, D, bias=False)  # Eq. 6.6: views attended by the sub-goal u~_t

    # ---------------------------------------------------------------- Eq. 6.2
    def encode_instruction(self, tokens: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """u_1..u_L = Bi-LSTM(embedding(w_1..w_L)) (Eq. 6.2). tokens (B, L) with 0 = padding.
        Returns (u (B, L, H), mask (B, L), True on words). tokens: integer word ids in 0..vocab_size - 1."""
        check_shape("tokens", tokens, ("B", "L"), numpy=False)
        check_labels("tokens", tokens, self.embed.num_embeddings)
        mask = tokens != 0
        mask[:, 0] = True  # an empty instruction still has one (padding) word to attend to
        u, _ = self.encoder(self.drop(self.embed(tokens)))
        return u, mask

    def _check_words_and_views(self, u, u_mask, views) -> Dims:
        """u (B, L, H) encoded words, u_mask (B, L) bool, views (B, V, D): the shapes every step reads."""
        dims = check_shape("u", u, ("B", "L", self.cfg.hidden), numpy=False)
        check_shape("u_mask", u_mask, ("B", "L"), dims, kind="bool", numpy=False)
        check_shape("views", views, ("B", "V", self.W_A.out_features), dims, numpy=False)
        return dims

    def initial_state(self, batch: int) -> dict[str, torch.Tensor]:
        H, D = self.cfg.hidden, self.W_A.out_features
        zeros = torch.zeros(batch, H)
        return {"h": zeros, "c": zeros.clone(), "h_tilde": zeros.clone(), "a_prev": torch.zeros(batch, D)}

    # ---------------------------------------------------------------- Eq. 6.3 and 6.4: the follower
    def follower_step(self, u, u_mask, views, state):
        """Eq. 6.3: alpha = softmax_i(f_{t,i}^T W_F h~_{t-1}), f~_t = sum alpha f;
        h_t = LSTM([f~_t; a~_{t-1}], h~_{t-1}); beta = softmax_j(u_j^T W_U h_t), u~_t = sum beta u;
        h~_t = tanh(W [u~_t; h_t]). Returns (the state that scores the candidates, h~_t, new state,
        alpha, beta). u (B, L, H), u_mask (B, L) bool, views (B, V, D); state's h_tilde and c (B, H), a_prev (B, D)."""
        dims = self._check_words_and_views(u, u_mask, views)
        check_shape("state['h_tilde']", state["h_tilde"], ("B", self.cfg.hidden), dims, numpy=False)
        alpha, f_tilde = attend(state["h_tilde"], views, self.W_F)
        h, c = self.lstm(torch.cat([f_tilde, state["a_prev"]], 1), (state["h_tilde"], state["c"]))
        beta, u_tilde = attend(h, u, self.W_U, u_mask)
        h_tilde = torch.tanh(self.W(torch.cat([u_tilde, h], 1)))
        return h_tilde, {**state, "h": h, "c": c, "h_tilde": h_tilde}, alpha, beta

    def score_candidates(self, candidates, candidate_mask, h) -> torch.Tensor:
        """Eq. 6.4 / the last line of Eq. 6.6: logits a_{t,k}^T W_A h, padded candidates at -inf
        (their softmax over k is p_{t,k}). candidates (B, K, D), candidate_mask (B, K) bool, h (B, H)."""
        dims = check_shape("candidates", candidates, ("B", "K", self.W_A.out_features), numpy=False)
        check_shape("candidate_mask", candidate_mask, ("B", "K"), dims, kind="bool", numpy=False)
        check_shape("h", h, ("B", self.cfg.hidden), dims, numpy=False)
        logits = torch.bmm(candidates, self.W_A(h).unsqueeze(2)).squeeze(2)
        return logits.masked_fill(~candidate_mask, float("-inf"))

    # ---------------------------------------------------------------- Eq. 6.5 and 6.6: the hierarchy
    def subgoal(self, u, u_mask, views, h_prev) -> tuple[torch.Tensor, torch.Tensor]:
        """Eq. 6.5, the high level: beta_j = softmax_j(u_j^T W_U q_t), u~_t = sum beta u, the
        attentive instruction. The dissertation writes the query as f_{t,i} without saying which
        view; we use the mean of the panorama's views f_t (what the agent sees all around), with
        `subgoal_memory` joined with the low level's previous state h_{t-1} (without it the high
        level cannot tell a sofa it should walk past from the one it should stop at).
        u (B, L, H), u_mask (B, L) bool, views (B, V, D), h_prev (B, H). Returns (beta (B, L), u~_t (B, H))."""
        dims = self._check_words_and_views(u, u_mask, views)
        check_shape("h_prev", h_prev, ("B", self.cfg.hidden), dims, numpy=False)
        query = views.mean(1)
        if self.cfg.subgoal_memory:
            query = torch.cat([query, h_prev], 1)
        return attend(query, u, self.W_U, u_mask)

    def low_level_step(self, u_tilde, views, state):
        """Eq. 6.6, the low level: alpha = softmax_i(f_{t,i}^T W_F u~_t), f~_t = sum alpha f;
        h_t = LSTM([f~_t; a~_{t-1}], h_{t-1}). Returns (h_t, new state, alpha). u_tilde (B, H),
        views (B, V, D); state's h and c (B, H), a_prev (B, D)."""
        dims = check_shape("u_tilde", u_tilde, ("B", self.cfg.hidden), numpy=False)
        check_shape("views", views, ("B", "V", self.W_A.out_features), dims, numpy=False)
        alpha, f_tilde = attend(u_tilde, views, self.W_F)
        h, c = self.lstm(torch.cat([f_tilde, state["a_prev"]], 1), (state["h"], state["c"]))
        return h, {**state, "h": h, "c": c}, alpha

    # ---------------------------------------------------------------- one step of either model
    def step(self, u, u_mask, obs: dict[str, torch.Tensor], state):
        """One decision: (logits over the candidates (B, K), the scoring state, new state, attention
        {"views": alpha (B, 36), "words": beta (B, L)})."""
        views = self.drop(obs["views"])
        if self.cfg.model == "follower":
            h, state, alpha, beta = self.follower_step(u, u_mask, views, state)
        else:
            beta, u_tilde = self.subgoal(u, u_mask, views, state["h"])
            h, state, alpha = self.low_level_step(u_tilde, views, state)
        return self.score_candidates(obs["candidates"], obs["candidate_mask"], h), h, state, \
            {"views": alpha, "words": beta}


def _tensors(obs: dict[str, np.ndarray]) -> dict[str, torch.Tensor]:
    return {k: torch.from_numpy(np.ascontiguousarray(v)) for k, v in obs.items()}


TRAINING_MODES = ("teacher", "student")  # the rollouts that imitate the expert (its actions, the loss)


def rollout(agent: VLNAgent, batch, mode: str = "greedy", record: bool = False) -> dict:
    """Run one batch of episodes (`envs.vln_batch.VLNBatch`, reset here) to the end.

    mode: "teacher" (take the expert's action), "student" (sample from the policy, with torch's
    generator), "greedy" (the policy's most likely action; how agents are tested). Only the training
    modes (`TRAINING_MODES`) ask the expert (`batch.teacher_actions`): a test never does. Returns
    {"loss": the imitation loss (mean cross-entropy against the expert's action over the live steps;
    None in a greedy test), "log_probs", "values", "entropies", "rewards" (lists over steps of (B,)
    tensors / arrays, for A2C), "alive" (B, T) mask, and with `record` the "trace": per step the
    attention ("views", "words"), the "action" taken, "alive", the policy's "probs" over the candidates
    and, in a training mode, the "expert"'s action (the imitation target)}.
    """
    if mode not in (*TRAINING_MODES, "greedy"):
        raise ValueError(f"mode must be 'teacher', 'student' or 'greedy'; got {mode!r}")
    imitate = mode in TRAINING_MODES
    obs = batch.reset()
    u, u_mask = agent.encode_instruction(torch.from_numpy(obs["instruction"]))
    B = u.shape[0]
    state = agent.initial_state(B)
    done = np.zeros(B, dtype=bool)
    losses, log_probs, values, entropies, rewards, alive, trace = [], [], [], [], [], [], []
    distance = batch.distance_to_goal()  # metres to the goal, for A2C's reward
    while not done.all():
        t_obs = _tensors(obs)
        logits, h, state, attention = agent.step(u, u_mask, t_obs, state)
        live = torch.from_numpy(~done)
        if imitate:
            teacher = torch.from_numpy(batch.teacher_actions())
            losses.append(F.cross_entropy(logits, teacher, reduction="none") * live)
        probs = torch.softmax(logits, 1)
        if mode == "teacher":
            action = teacher
        elif mode == "student":
            action = torch.multinomial(probs.detach(), 1).squeeze(1)
        else:
            action = logits.argmax(1)
        dist = torch.distributions.Categorical(probs=probs)
        log_probs.append(dist.log_prob(action) * live)
        entropies.append(dist.entropy() * live)
        values.append(agent.critic(h).squeeze(1) * live)
        chosen = action.view(B, 1, 1).expand(-1, 1, t_obs["candidates"].shape[2])
        state["a_prev"] = torch.gather(t_obs["candidates"], 1, chosen).squeeze(1)  # a~_{t-1} of the next step
        acted = action.numpy().copy()
        acted[done] = 0
        if record:
            trace.append({"views": attention["views"].detach().numpy(), "words": attention["words"].detach().numpy(),
                          "action": acted.copy(), "alive": ~done, "probs": probs.detach().numpy(),
                          **({"expert": teacher.numpy().copy()} if imitate else {})})
        alive.append(~done)
        obs, now_done = batch.step(acted)
        after = batch.distance_to_goal()
        rewards.append(np.where(done, 0.0, distance - after))
        distance = after
        done = done | now_done
    steps = np.stack(alive, 1)
    loss = torch.stack(losses, 1).sum() / max(int(steps.sum()), 1) if imitate else None
    out = {"loss": loss, "log_probs": log_probs, "values": values, "entropies": entropies, "rewards": rewards,
           "alive": steps}
    if record:
        out["trace"] = trace
    return out


def a2c_loss(out: dict, metrics: list[dict], gamma: float) -> torch.Tensor:
    """A2C on one rolled-out batch: the reward of a step is the metres it brought the agent closer
    to the goal, plus +2 / -2 for a success / failure when the episode ends; n-step returns to the
    episode's end; advantage = return - V(s). Policy loss, half the squared advantage, minus 0.01 of
    the entropy, averaged over the live steps.

    out: `rollout`'s, its "alive" (B, T) bool and T entries of (B,) in each of "rewards", "values",
    "log_probs" and "entropies"; metrics: B dicts (each with "success"); gamma in [0, 1]."""
    dims = check_shape("out['alive']", out["alive"], ("B", "T"), kind="bool")
    for key in ("rewards", "values", "log_probs", "entropies"):
        if len(out[key]) != dims["T"][0]:
            raise ValueError(f"out[{key!r}] must hold T = {dims['T'][0]} steps (from out['alive']), "
                             f"got {len(out[key])}")
        for t, x in enumerate(out[key]):
            check_shape(f"out[{key!r}][{t}]", x, ("B",), dims)
    if len(metrics) != dims["B"][0]:
        raise ValueError(f"metrics must hold B = {dims['B'][0]} episodes' dicts (from out['alive']), got {len(metrics)}")
    check_range("gamma", gamma, 0.0, 1.0, what=" (the discount)")
    alive = torch.from_numpy(out["alive"]).float()  # (B, T)
    B, T = alive.shape
    rewards = torch.zeros(B, T)
    for t, r in enumerate(out["rewards"]):
        rewards[:, t] = torch.as_tensor(r, dtype=torch.float32)
    last = alive.sum(1).long() - 1
    final = torch.tensor([2.0 if m["success"] else -2.0 for m in metrics])
    rewards[torch.arange(B), last.clamp(min=0)] += final
    returns, running = torch.zeros(B, T), torch.zeros(B)
    for t in reversed(range(T)):
        running = rewards[:, t] + gamma * running * alive[:, t]
        returns[:, t] = running
    values, log_probs = torch.stack(out["values"], 1), torch.stack(out["log_probs"], 1)
    advantage = (returns - values) * alive
    policy = -(log_probs * advantage.detach()).sum()
    entropy = torch.stack(out["entropies"], 1).sum()
    return (policy + 0.5 * advantage.pow(2).sum() - 0.01 * entropy) / alive.sum().clamp(min=1)


def train(cfg: VLNConfig, make_batch, vocab_size: int, feature_dim: int, quiet: bool | None = None,
          make_extra_batch=None, on_update: Callable[[int, VLNAgent], None] | None = None) -> tuple[VLNAgent, dict]:
    """Train one agent. make_batch(rng) -> a `VLNBatch` of training episodes (`cfg.batch` routes,
    one instruction each); make_extra_batch(rng) -> one of object routes (with `cfg.extra_low_level`).
    Returns (agent, record: "loss" per batch, "phase" per batch, "train_seconds"). `quiet`: no progress
    bar (None: `budget.is_quiet()`). on_update(updates so far, agent), if given, is called before the
    first update (0) and after every update (a watcher: `experiments.vln.watch_it_learn` tests the
    agent there), and the agent is put back into training mode after it; a watcher that draws no
    random number (a greedy test draws none) leaves every trained number as it is."""
    if cfg.extra_low_level and make_extra_batch is None:
        raise ValueError("extra_low_level needs make_extra_batch (the object routes)")
    rng = seed_everything(cfg.seed)
    agent = VLNAgent(vocab_size, feature_dim, cfg)
    optimiser = torch.optim.Adam(agent.parameters(), lr=cfg.lr)
    phases = (["teacher"] * cfg.teacher_iterations + ["student"] * cfg.student_iterations
              + ["a2c"] * cfg.a2c_iterations)
    record: dict = {"loss": [], "phase": []}
    start = time.perf_counter()
    agent.train()

    def watch(updates: int) -> None:  # the watcher's look, the agent back in training mode after it
        if on_update is not None:
            on_update(updates, agent)
            agent.train()

    watch(0)
    for i, phase in enumerate(progress(phases, quiet=quiet, desc=f"VLN {cfg.model}")):
        extra = cfg.extra_low_level and i % 2 == 1 and phase != "a2c"
        batch = make_extra_batch(rng) if extra else make_batch(rng)
        out = rollout(agent, batch, "teacher" if phase == "teacher" else "student")
        loss = out["loss"]
        if phase == "a2c":
            loss = cfg.il_weight * loss + a2c_loss(out, batch.metrics(), cfg.gamma)
        optimiser.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(agent.parameters(), 40.0)
        optimiser.step()
        record["loss"].append(round(float(out["loss"].detach()), 4))
        record["phase"].append(phase + ("-extra" if extra else ""))
        watch(i + 1)
    record["train_seconds"] = time.perf_counter() - start
    agent.eval()
    return agent, record


@torch.no_grad()
def evaluate_routes(agent: VLNAgent, batch) -> list[dict]:
    """Test an agent: greedy episodes on a batch of routes (`VLNBatch`), the expert never asked; the
    batch's per-episode metrics (success, oracle success, nav error, path length, shortest, spl)."""
    agent.eval()
    rollout(agent, batch, "greedy")
    return batch.metrics()


def summarize(metrics: list[dict]) -> dict[str, float]:
    """Table 6.1's columns from per-episode metrics: SR, SPL, NE (metres) and OSR."""
    if not metrics:
        raise ValueError("no episodes to summarize")
    mean = lambda k: float(np.mean([m[k] for m in metrics]))  # noqa: E731
    return {"SR": mean("success"), "SPL": mean("spl"), "NE": mean("nav_error"), "OSR": mean("oracle_success")}
