"""Chapter 2's object-search policy: synchronous advantage actor-critic (A2C, the A3C stand-in).

N episodes run side by side in one vector env (`vgpl/ObjectSearch-v0` with the `search8`
actions, `gymnasium.make_vec`, tabulated: one step of all N is a few table lookups), and every
n steps one gradient step uses all N x n transitions.

What the policy sees at a pose (Figure 2.4) is computed once per scene, since the world is
static and the poses form a lattice: the frozen trunk's features of the pose's view, the
detector's 5 x 5 binary location map of the target, and the trunk's features of the target
image. A `SearchScene` holds these tables for one scene; the env serves them as extra
observation keys ("features", "location", "scene"), next to its one-hot "target", and the
rewards of `vgpl_edu.rewards` read the detector's box areas from the same scene.

Network (Figure 2.4, after Zhu et al. 2017): the view features and the target-image features
each pass through their own FC layer (not shared: the target image comes from another domain
than the view), are concatenated with the location map and fused by one FC layer; a
scene-specific layer then gives the policy pi(a | s, g) over the 8 actions and the value
V(s, g), one such head per scene.

Exploration: the entropy weight beta; "high" and "low" exploration (Table 2.1) are two values
of it (`A2CConfig.entropy_high` / `entropy_low`). The reward is chosen by name: "ours" (the
incremental area reward) and "RF2", computed from the detector's boxes; "RF1", +10 at the
task's goal states (the env's goal test, as the dissertation defines it); or its ablation
"RF1-detector", +10 where the detector's box reaches the goal size.

The training history records when each training episode ended, so `learning_curve` gives the
success rate and the average length of the training episodes against environment steps.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from ..budget import progress
from ..rewards import REWARD_NAMES, DetectorAreaTable, SparseGoalReward, make_reward
from ..utils import TorchThreads, seed_everything
from ..vision.search_scene import SearchScene
from ..world.catalog import CATEGORY_NAMES
from .common import a2c_loss, n_step_returns
from .nets import SearchPolicyNet

EXPLORATION = ("high", "low")
ENV_ID = "vgpl/ObjectSearch-v0"
ACTION_SET = "search8"  # the 8 actions of Table 2.1's robot: 6 moves and turns + camera tilt


@dataclass
class A2CConfig:
    """Hyperparameters of the A2C object-search agent (the trainer builds its env from them)."""

    reward: str = "ours"
    """reward function: "ours" (incremental area), "RF1" (at the task's goals), "RF2" or "RF1-detector"
    (RF1 where the detector's box reaches the goal size)"""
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
    """episodes stepped in parallel (the vector env's num_envs)"""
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
    proj_dim: int = 64
    """width of the view and target FC layers (512 in Zhu et al.; 64 keeps a shipped model near
    0.15 MB, and Table 2.1 ships five training seeds of 20 policies)"""
    fusion_dim: int = 64
    """width of the fusion layer"""
    head_dim: int = 32
    """width of each scene-specific layer"""
    seed: int = 0
    """seed of weights, episode starts (env seeds seed + i) and action sampling"""

    def __post_init__(self) -> None:
        if self.reward not in REWARD_NAMES:
            raise ValueError(f"reward must be one of {', '.join(map(repr, REWARD_NAMES))}; got {self.reward!r}")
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


# ---------------------------------------------------------------- the env of chapter 2
def search_reward(name: str, scenes: Sequence[SearchScene], k: float = 10.0):
    """Table 2.1's reward `name` ("ours", "RF1", "RF2", "RF1-detector" or "none") on the detector's
    box areas of the scenes (`vgpl_edu.rewards`); k per unit of image share."""
    if name == "none":
        return SparseGoalReward()
    # keyed by (house name, target): scenes may share a target category
    areas = DetectorAreaTable({(s.house.name, t): s.areas[j] for s in scenes for j, t in enumerate(s.targets)})
    goal = {(s.house.name, t): float(s.goal_area[j]) for s in scenes for j, t in enumerate(s.targets)}
    return make_reward(name, k=k / scenes[0].image_pixels, area_source=areas, goal_area=goal if name == "RF1-detector" else None)


def search_env(scenes: Sequence[SearchScene], num_envs: int, reward: str = "ours", k: float = 10.0,
               max_steps: int = 1000, autoreset_mode: str = "same_step", **kwargs: Any) -> gym.vector.VectorEnv:
    """The vector env of chapter 2: N episodes over the scenes' (scene, target) tasks, each drawn
    uniformly at reset; observations "features", "location" and "scene" (the scene's index, for
    its head) from the scenes' tables, and the one-hot "target"."""
    if not scenes:
        raise ValueError("scenes: give at least one SearchScene")
    extras = [{"features": s.view_features, "location": dict(zip(s.targets, s.location)),
               "scene": np.full(s.num_poses, i, np.int64)} for i, s in enumerate(scenes)]
    return gym.make_vec(ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point",
                        house=[s.house for s in scenes], target=[list(s.targets) for s in scenes],
                        action_set=ACTION_SET, backend="tabulated", observation=(), extra_observations=extras,
                        reward_fn=search_reward(reward, scenes, k), max_steps=max_steps,
                        autoreset_mode=autoreset_mode, **kwargs)


def target_table(scenes: Sequence[SearchScene]) -> np.ndarray:
    """(C, D): each catalog category's target-image features (zero for categories not searched)."""
    table = np.zeros((len(CATEGORY_NAMES), scenes[0].feature_dim), np.float32)
    for s in scenes:
        for j, t in enumerate(s.targets):
            table[CATEGORY_NAMES.index(t)] = s.target_features[j]
    return table


# ---------------------------------------------------------------- network (Figure 2.4: `nets.SearchPolicyNet`)
def make_net(cfg: A2CConfig, feature_dim: int, num_scenes: int, num_actions: int = 8,
             target_features: np.ndarray | None = None) -> SearchPolicyNet:
    net = SearchPolicyNet(feature_dim, num_scenes, num_actions, cfg.proj_dim, cfg.fusion_dim, cfg.head_dim)
    if target_features is not None:
        net.target_features.copy_(torch.as_tensor(target_features))
    return net


def as_tensors(obs: dict[str, np.ndarray]) -> dict[str, torch.Tensor]:
    """The env's batched observation as the network's inputs."""
    return {"features": torch.as_tensor(obs["features"], dtype=torch.float32),
            "location": torch.as_tensor(obs["location"], dtype=torch.float32),
            "scene": torch.as_tensor(obs["scene"], dtype=torch.int64),
            "target": torch.as_tensor(obs["target"], dtype=torch.float32)}


# ---------------------------------------------------------------- the update and training
# The update's n-step returns R_t and loss L = L_p + lambda L_v - beta H (Sec. 2.3.2) are the core's
# (`agents.common.n_step_returns`, `a2c_loss`): every actor-critic of the package trains with them.
@TorchThreads(1)  # small networks: one thread is the fastest on 2 cores (restored on return)
def train_a2c(cfg: A2CConfig, scenes: Sequence[SearchScene], quiet: bool | None = None,
              desc: str = "A2C", on_update: Callable[[int], None] | None = None
              ) -> tuple[SearchPolicyNet, dict[str, Any]]:
    """Train one policy on every (scene, target) of `scenes`; rewards from the detector's tables.

    The env is `search_env(scenes, cfg.num_envs, cfg.reward, cfg.k, cfg.max_steps)` with
    same-step autoreset: an episode that ends at step t (a true goal, or the training cap,
    counted as an end: no bootstrap across it, a common simplification) is replaced in the
    same step, and done_t cuts the n-step return there. Returns the network and a history: per
    finished training episode its "success", "length" and "end_step" (the environment steps
    of the whole training when it ended, for `learning_curve`); per update the losses and
    entropy; "train_seconds". `quiet`: no progress bar (None: `budget.is_quiet()`). `on_update`:
    called after each update with the number of updates done (a caller's progress bar over several
    trainings); it sees nothing and changes nothing the training computes.
    """
    seed_everything(cfg.seed)
    env = search_env(scenes, cfg.num_envs, cfg.reward, cfg.k, cfg.max_steps)
    net = make_net(cfg, scenes[0].feature_dim, len(scenes), env.single_action_space.n, target_table(scenes))
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    history: dict[str, Any] = {"success": [], "length": [], "end_step": [], "policy_loss": [], "value_loss": [],
                               "entropy": []}
    updates = max(1, cfg.total_steps // (cfg.num_envs * cfg.n_steps))
    start = time.perf_counter()
    obs, _ = env.reset(seed=cfg.seed)
    x = as_tensors(obs)
    for u in progress(range(updates), quiet=quiet, desc=desc, mininterval=2.0):
        if cfg.anneal_lr:
            for group in opt.param_groups:
                group["lr"] = cfg.lr * (1.0 - u / updates)
        # rollout: n steps of N envs with the current policy (no gradient)
        inputs, actions, rewards, dones = [], [], [], []
        for t in range(cfg.n_steps):
            with torch.no_grad():
                logits, _ = net(**x)
            a = torch.multinomial(torch.softmax(logits, dim=1), 1).squeeze(1)  # a ~ pi(. | s, g)
            obs, r, terminated, truncated, info = env.step(a.numpy())
            done = terminated | truncated
            inputs.append(x)
            actions.append(a)
            rewards.append(torch.from_numpy(r).float())
            dones.append(torch.from_numpy(done).float())
            if done.any():
                history["success"] += terminated[done].tolist()
                history["length"] += info["final_info"]["steps"][done].tolist()
                history["end_step"] += [(u * cfg.n_steps + t + 1) * cfg.num_envs] * int(done.sum())
            x = as_tensors(obs)  # where done: the new episode's first state
        with torch.no_grad():
            _, bootstrap = net(**x)
        returns = n_step_returns(torch.stack(rewards), torch.stack(dones), bootstrap, cfg.gamma)  # (n, N)
        # one update on all n x N transitions
        batch = {k: torch.cat([o[k] for o in inputs]) for k in inputs[0]}
        logits, values = net(**batch)
        loss, parts = a2c_loss(logits, values, torch.cat(actions), returns.reshape(-1), cfg.entropy_weight,
                               cfg.value_weight)
        opt.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(net.parameters(), cfg.max_grad_norm)
        opt.step()
        for k, v in parts.items():
            history[k].append(v)
        if on_update is not None:
            on_update(u + 1)
    env.close()
    history["train_seconds"] = time.perf_counter() - start
    return net.eval(), history


def learning_curve(history: dict[str, Any], total_steps: int, points: int = 20) -> dict[str, list]:
    """The training episodes' success rate and average length against environment steps: the
    training's steps cut into `points` equal windows, and per window the episodes that ended in
    it. Returns {"steps": the window ends, "SR": success rate, "AL": mean length of the
    successful ones (None where none succeeded), "episodes": how many ended}; None where no
    episode ended in a window."""
    if points < 1 or total_steps < 1:
        raise ValueError(f"points and total_steps must be positive; got {points}, {total_steps}")
    end = np.asarray(history["end_step"], dtype=np.int64)
    success = np.asarray(history["success"], dtype=bool)
    length = np.asarray(history["length"], dtype=np.float64)
    if not len(end) == len(success) == len(length):
        raise ValueError("history: 'end_step', 'success' and 'length' must have one entry per training episode")
    edges = np.linspace(0, total_steps, points + 1)
    window = np.clip(np.searchsorted(edges, end, side="left") - 1, 0, points - 1)
    out: dict[str, list] = {"steps": [int(round(e)) for e in edges[1:]], "SR": [], "AL": [], "episodes": []}
    for w in range(points):
        here = window == w
        won = here & success
        out["episodes"].append(int(here.sum()))
        out["SR"].append(round(float(success[here].mean()), 4) if here.any() else None)
        out["AL"].append(round(float(length[won].mean()), 1) if won.any() else None)
    return out


# ---------------------------------------------------------------- acting
class A2CPolicy:
    """The trained policy for `vgpl_edu.evaluation.evaluate`, on a `search_env` (a batch of
    observations) or on a single env with the same observation keys: samples a ~ pi(. | s, g)
    (as A3C acts; `greedy=True` takes the most probable action instead)."""

    def __init__(self, net: SearchPolicyNet, greedy: bool = False, seed: int = 0) -> None:
        self.net, self.greedy = net.eval(), greedy
        self.rng = np.random.default_rng(seed)

    @torch.no_grad()
    def __call__(self, obs: dict[str, np.ndarray], info: dict) -> np.ndarray | int:
        single = np.ndim(obs["scene"]) == 0
        batch = {k: np.asarray(v)[None] for k, v in obs.items()} if single else obs
        with TorchThreads(1):  # every torch op on one thread: a second thread waiting on a busy core costs ms
            logits, _ = self.net(**as_tensors(batch))
            if self.greedy:
                actions = logits.argmax(1).numpy()
            else:
                p = torch.softmax(logits.double(), 1).numpy()
                u = self.rng.random((len(p), 1))  # inverse-CDF sampling from the seeded numpy generator
                actions = np.minimum((p.cumsum(1) < u).sum(1), p.shape[1] - 1)
        return int(actions[0]) if single else actions
