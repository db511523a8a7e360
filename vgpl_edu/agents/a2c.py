"""Synchronous advantage actor-critic (A2C) for object search (chapter 2, Sec. 2.3.2).

The dissertation learns its policy with A3C (Mnih et al. 2016): asynchronous workers, n-step
returns, a value loss weighted by 0.5 and an entropy bonus. A2C is its synchronous twin and
the honest CPU stand-in: N episodes step together (`TableSearch`, through the per-pose tables
of `vgpl_edu.agents.search_tables`) and every n steps one gradient step uses all N x n
transitions.

Network (Figure 2.4, after Zhu et al. 2017): the frozen trunk's features of the view and of
the target image each pass through their own FC layer (not shared: the target image comes
from another domain than the view), are concatenated with the detector's 5 x 5 binary
location map and fused by one FC layer; a scene-specific layer then gives the policy
pi(a | s, g) over the 8 actions and the value V(s, g), one such head per scene.

Exploration: the entropy weight beta; "high" and "low" exploration (Table 2.1) are two values
of it (`A2CConfig.entropy_high` / `entropy_low`). The reward is chosen by name: "ours" (the
incremental area reward), "RF1" or "RF2", each computed from the detector's boxes, or
"RF1-true", RF1 at the simulator's goal poses (an ablation; `TableSearch`).
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import torch
from torch import nn

from ..budget import progress
from ..evaluation import EvaluationResult
from ..utils.seeding import seed_everything
from .common import load_checkpoint, read_checkpoint_config, save_checkpoint
from .search_tables import GRID, REWARDS, SceneTables, TableSearch, evaluate_tables

EXPLORATION = ("high", "low")
TRAINABLE = tuple(r for r in REWARDS if r != "none")  # the rewards a policy can train with


@dataclass
class A2CConfig:
    """Hyperparameters of the A2C object-search agent."""

    reward: str = "ours"
    """reward function: "ours" (incremental area), "RF1", "RF2" or "RF1-true" (RF1 at the true goals)"""
    exploration: str = "low"
    """"high" or "low": which entropy weight the training uses"""
    entropy_high: float = 0.1
    """entropy weight beta of high exploration"""
    entropy_low: float = 0.01
    """entropy weight beta of low exploration"""
    k: float = 10.0
    """reward scale k per unit of image share covered by the detected box"""
    gamma: float = 0.95
    """discount factor (0.99 left the policy slow: AL ~ 4x longer in the 1-object scene)"""
    n_steps: int = 20
    """steps per env between updates (the n of the n-step returns)"""
    num_envs: int = 16
    """episodes stepped in parallel"""
    total_steps: int = 1_000_000
    """environment steps of training, over all envs"""
    max_steps: int = 1000
    """episode cap during training (the test cap is 5000)"""
    lr: float = 7e-4
    """Adam learning rate"""
    anneal_lr: bool = True
    """decay the learning rate linearly to 0 over the training (as A3C does)"""
    value_weight: float = 0.5
    """lambda of L = L_p + lambda L_v (0.5 in the dissertation)"""
    max_grad_norm: float = 40.0
    """gradient clipping norm"""
    proj_dim: int = 256
    """width of the view and target FC layers (512 in Zhu et al.)"""
    fusion_dim: int = 256
    """width of the fusion layer"""
    head_dim: int = 128
    """width of each scene-specific layer"""
    seed: int = 0
    """seed of weights, starts and action sampling"""

    def __post_init__(self) -> None:
        if self.reward not in TRAINABLE:
            raise ValueError(f"reward must be one of {', '.join(map(repr, TRAINABLE))}; got {self.reward!r}")
        if self.exploration not in EXPLORATION:
            raise ValueError(f"exploration must be one of 'high', 'low'; got {self.exploration!r}")
        for name in ("n_steps", "num_envs", "total_steps", "max_steps", "proj_dim", "fusion_dim", "head_dim"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be a positive int; got {getattr(self, name)!r}")
        for name in ("entropy_high", "entropy_low", "k", "value_weight"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0; got {getattr(self, name)!r}")
        if not 0 < self.gamma <= 1:
            raise ValueError(f"gamma must lie in (0, 1]; got {self.gamma!r}")
        if self.lr <= 0:
            raise ValueError(f"lr must be positive; got {self.lr!r}")

    @property
    def entropy_weight(self) -> float:
        """beta of the configured exploration."""
        return self.entropy_high if self.exploration == "high" else self.entropy_low


# ---------------------------------------------------------------- network (Figure 2.4)
class SceneHead(nn.Module):
    """The scene-specific layer: FC + ReLU, then the policy logits and the value."""

    def __init__(self, in_dim: int, hidden: int, num_actions: int) -> None:
        super().__init__()
        self.fc = nn.Linear(in_dim, hidden)
        self.policy = nn.Linear(hidden, num_actions)
        self.value = nn.Linear(hidden, 1)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = torch.relu(self.fc(x))
        return self.policy(h), self.value(h).squeeze(1)


class SearchPolicyNet(nn.Module):
    """Figure 2.4: unshared view / target FC layers, fusion with the location map, one head per scene."""

    def __init__(self, feature_dim: int, num_scenes: int = 1, num_actions: int = 8, proj_dim: int = 256,
                 fusion_dim: int = 256, head_dim: int = 128, location_dim: int = GRID * GRID) -> None:
        super().__init__()
        self.view_fc = nn.Linear(feature_dim, proj_dim)
        self.target_fc = nn.Linear(feature_dim, proj_dim)  # not shared with view_fc
        self.fusion = nn.Linear(2 * proj_dim + location_dim, fusion_dim)
        self.heads = nn.ModuleList([SceneHead(fusion_dim, head_dim, num_actions) for _ in range(num_scenes)])
        self.num_actions = num_actions

    def forward(self, view: torch.Tensor, target: torch.Tensor, location: torch.Tensor,
                scene: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """view, target: (B, D) trunk features; location: (B, 25); scene: (B,) ints.
        Returns policy logits (B, A) and values (B,)."""
        fused = torch.relu(self.fusion(torch.cat(
            [torch.relu(self.view_fc(view)), torch.relu(self.target_fc(target)), location], dim=1)))  # (B, F)
        logits = fused.new_zeros(len(fused), self.num_actions)
        value = fused.new_zeros(len(fused))
        for s, head in enumerate(self.heads):  # each sample through its own scene's head
            rows = scene == s
            if rows.any():
                logits[rows], value[rows] = head(fused[rows])
        return logits, value


# ---------------------------------------------------------------- the update
def n_step_returns(rewards: torch.Tensor, dones: torch.Tensor, bootstrap: torch.Tensor, gamma: float) -> torch.Tensor:
    """R_t = r_t + gamma (1 - done_t) R_{t+1}, with R_n = V(s_n) (Sec. 2.3.2: R_t = sum_i gamma^i
    r_{t+i} + V(s_{T+1}, g)); a done_t (the episode ended at step t) cuts the sum there.
    rewards, dones: (n, N); bootstrap: (N,). Returns (n, N)."""
    returns = torch.zeros_like(rewards)
    running = bootstrap
    for t in range(len(rewards) - 1, -1, -1):
        running = rewards[t] + gamma * (1.0 - dones[t]) * running
        returns[t] = running
    return returns


def a2c_loss(logits: torch.Tensor, values: torch.Tensor, actions: torch.Tensor, returns: torch.Tensor,
             entropy_weight: float, value_weight: float = 0.5) -> tuple[torch.Tensor, dict[str, float]]:
    """L = L_p + lambda L_v - beta H (Sec. 2.3.2 with A3C's entropy bonus):
    L_p = -mean (R_t - V(s_t)) log pi(a_t | s_t) (the advantage held fixed), L_v = mean (R_t - V(s_t))^2."""
    log_pi = torch.log_softmax(logits, dim=1)  # (B, A)
    advantage = returns - values
    policy_loss = -(advantage.detach() * log_pi.gather(1, actions[:, None]).squeeze(1)).mean()
    value_loss = advantage.pow(2).mean()
    entropy = -(log_pi.exp() * log_pi).sum(1).mean()
    loss = policy_loss + value_weight * value_loss - entropy_weight * entropy
    return loss, {"policy_loss": policy_loss.item(), "value_loss": value_loss.item(), "entropy": entropy.item()}


# ---------------------------------------------------------------- training
def make_net(cfg: A2CConfig, feature_dim: int, num_scenes: int, num_actions: int = 8) -> SearchPolicyNet:
    return SearchPolicyNet(feature_dim, num_scenes, num_actions, cfg.proj_dim, cfg.fusion_dim, cfg.head_dim)


def train_a2c(cfg: A2CConfig, scenes: Sequence[SceneTables], budget: str | None = None,
              desc: str = "A2C") -> tuple[SearchPolicyNet, dict[str, Any]]:
    """Train one policy on every (scene, target) of `scenes`; rewards from the detector's tables.

    Returns the network and a history: per finished training episode its "success" and
    "length"; per update the losses and entropy; "train_seconds". An episode cut at the
    training cap `max_steps` counts as ended (no bootstrap across it), a common simplification.
    """
    seed_everything(cfg.seed)
    torch.set_num_threads(1)  # small networks: one thread is the fastest on 2 cores
    search = TableSearch(scenes, cfg.num_envs, reward=cfg.reward, k=cfg.k, max_steps=cfg.max_steps, seed=cfg.seed)
    net = make_net(cfg, scenes[0].feature_dim, len(scenes), search.num_actions)
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    history: dict[str, Any] = {"success": [], "length": [], "policy_loss": [], "value_loss": [], "entropy": []}
    updates = max(1, cfg.total_steps // (cfg.num_envs * cfg.n_steps))
    start = time.perf_counter()
    for u in progress(range(updates), budget, desc=desc, mininterval=2.0):
        if cfg.anneal_lr:
            for group in opt.param_groups:
                group["lr"] = cfg.lr * (1.0 - u / updates)
        # rollout: n steps of N envs with the current policy (no gradient)
        obs, actions, rewards, dones = [], [], [], []
        for _ in range(cfg.n_steps):
            o = search.observation()
            with torch.no_grad():
                logits, _ = net(**o)
            a = torch.multinomial(torch.softmax(logits, dim=1), 1).squeeze(1)  # a ~ pi(. | s, g)
            r, d, info = search.step(a.numpy())
            obs.append(o)
            actions.append(a)
            rewards.append(torch.from_numpy(r).float())
            dones.append(torch.from_numpy(d).float())
            history["success"] += info["success"].tolist()
            history["length"] += info["length"].tolist()
        with torch.no_grad():
            _, bootstrap = net(**search.observation())
        returns = n_step_returns(torch.stack(rewards), torch.stack(dones), bootstrap, cfg.gamma)  # (n, N)
        # one update on all n x N transitions
        batch = {k: torch.cat([o[k] for o in obs]) for k in obs[0]}
        logits, values = net(**batch)
        loss, parts = a2c_loss(logits, values, torch.cat(actions), returns.reshape(-1), cfg.entropy_weight,
                               cfg.value_weight)
        opt.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(net.parameters(), cfg.max_grad_norm)
        opt.step()
        for k, v in parts.items():
            history[k].append(v)
    history["train_seconds"] = time.perf_counter() - start
    return net.eval(), history


# ---------------------------------------------------------------- acting and evaluation
class A2CActor:
    """The trained policy as an `act(obs, rng)` for `evaluate_tables`: samples a ~ pi(. | s, g)
    (as A3C acts; `greedy=True` takes the most probable action instead)."""

    def __init__(self, net: SearchPolicyNet, greedy: bool = False) -> None:
        self.net, self.greedy = net.eval(), greedy

    @torch.no_grad()
    def __call__(self, obs: dict[str, torch.Tensor], rng: np.random.Generator) -> np.ndarray:
        logits, _ = self.net(**obs)
        if self.greedy:
            return logits.argmax(1).numpy()
        p = torch.softmax(logits.double(), 1).numpy()
        u = rng.random((len(p), 1))  # inverse-CDF sampling from the seeded numpy generator
        return np.minimum((p.cumsum(1) < u).sum(1), p.shape[1] - 1)


def evaluate_a2c(net: SearchPolicyNet, scenes: Sequence[SceneTables], episodes_per_target: int = 10,
                 max_steps: int = 5000, seed: int = 0, greedy: bool = False, method: str = "") -> EvaluationResult:
    """Table 2.1's test: `episodes_per_target` episodes per (scene, target) from random starts."""
    torch.set_num_threads(1)
    return evaluate_tables(A2CActor(net, greedy), scenes, episodes_per_target, max_steps, seed, method)


class A2CPolicy:
    """The trained policy on a real `ObjectSearchEnv` (action_set="search8") of one scene, for
    `vgpl_edu.evaluation.evaluate`: the features of the env's pose are looked up in the scene's
    tables, so `info["pose_id"]` and `info["target"]` are what it reads."""

    def __init__(self, net: SearchPolicyNet, tables: SceneTables, scene: int = 0, seed: int = 0,
                 greedy: bool = False) -> None:
        self.actor, self.tables, self.scene = A2CActor(net, greedy), tables, int(scene)
        self.rng = np.random.default_rng(seed)

    def __call__(self, obs, info) -> int:
        t, pid = self.tables.targets.index(info["target"]), int(info["pose_id"])
        x = {"view": torch.from_numpy(self.tables.view_features[pid:pid + 1]),
             "target": torch.from_numpy(self.tables.target_features[t:t + 1]),
             "location": torch.from_numpy(self.tables.location[t, pid:pid + 1]),
             "scene": torch.tensor([self.scene])}
        return int(self.actor(x, self.rng)[0])


# ---------------------------------------------------------------- checkpoints
def checkpoint_config(net: SearchPolicyNet, cfg: A2CConfig, meta: dict | None = None) -> dict:
    """The JSON config of a checkpoint: the A2C config, the sizes that rebuild the network, and
    whatever `meta` adds (e.g. what the policy was trained on)."""
    shape = {"feature_dim": net.view_fc.in_features, "num_scenes": len(net.heads), "num_actions": net.num_actions}
    return {"a2c": asdict(cfg), "shape": shape} | (meta or {})


def save_a2c(path: str | Path, net: SearchPolicyNet, cfg: A2CConfig, extra: dict | None = None,
             meta: dict | None = None) -> Path:
    """Save the network with `checkpoint_config(net, cfg, meta)` and `extra` (e.g. training time)."""
    return save_checkpoint(path, {"net": net}, checkpoint_config(net, cfg, meta), extra)


def load_a2c(path: str | Path) -> tuple[SearchPolicyNet, A2CConfig, dict]:
    """(network, config, extra) of a checkpoint written by `save_a2c` (weights_only load)."""
    state = load_checkpoint(path)
    try:
        config = read_checkpoint_config(path)["config"]
        cfg = A2CConfig(**config["a2c"])
        net = make_net(cfg, **config["shape"])
        net.load_state_dict(state["net"])
    except (KeyError, TypeError, RuntimeError, FileNotFoundError) as err:
        raise ValueError(f"checkpoint {path} is not an A2C checkpoint: {err}") from None
    return net.eval(), cfg, state.get("extra", {})
