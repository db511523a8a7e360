"""Chapter 4's generalizable approach policy (GAPLE) and the pixel-feature baseline it is measured against.

The task (section 4.3.1): the robot starts where the target is in view and must reach it in few
steps (`vgpl/ObjectApproach-v0`: a goal pose is one whose target area is at least the 5th largest
over the house; 6 moves and turns, 0.2 m and 90 degrees).

The state of GAPLE (section 4.3.3, Figure 4.3): the attention mask, segmentation == the target's
label, and the depth map, each resized to 10 x 10; 8 history frames of each stream (800 + 800);
1600 -> 512 -> two branches of 20 -> {6 action logits, the value}. The reward is the incremental
area reward of chapter 2 (`vgpl_edu.rewards.IncrementalAreaReward`) on the attention mask: k times
the mask's share of the image whenever it beats the episode's record. Training is chapter 2's A2C
core (its n-step returns and loss, `vgpl_edu.agents.common`), RMSProp at 1e-4, and each finished
episode is replaced by the least-trained (house, target) pair (`least_trained`, section 4.3.3).

One module for every method of section 4.4.3; where the inputs come from is a flag
(`ApproachConfig`): `segmentation` and `depth` are "ground_truth" (the camera's) or "predicted"
(`vgpl_edu.vision.segdepth`'s network on the RGB view): c) both true, d) true segmentation and
predicted depth, e) both predicted. `pixel=True` is method b) (Ye et al. 2018, chapter 2's policy
network `nets.SearchPolicyNet` with one head shared by all scenes): the frozen pixel trunk's
features of the view and of the target image, plus the binary attention mask (from the true or the
predicted segmentation); `block_target` zeroes the target-image channel (Table 4.3).

The world is a lattice, so every input is a table over poses (`ApproachTables`), built once per
house; the vector env serves pose ids, and `ApproachInputs` keeps each env's last 8.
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
from ..envs.observations import resize_area
from ..rewards import IncrementalAreaReward, _per_target
from ..utils import TorchThreads, seed_everything
from ..world.catalog import CATEGORY_NAMES, label_of
from ..utils.checks import check_kind
from .common import NUM_ACTIONS, a2c_loss, n_step_returns
from .nets import SearchPolicyNet  # method b)'s network is chapter 2's policy network
from .search import FrameHistory

HISTORY = 8  # frames of each stream (Figure 4.3)
SIZE = 10  # the 10 x 10 attention mask and depth
SOURCES = ("ground_truth", "predicted")
ENV_ID = "vgpl/ObjectApproach-v0"


@dataclass
class ApproachConfig:
    """One approach method's inputs and its A2C training."""

    segmentation: str = "ground_truth"
    """where the attention mask comes from: "ground_truth" or "predicted" segmentation"""
    depth: str | None = "ground_truth"
    """where the depth comes from: "ground_truth", "predicted", or None (method b sees no depth)"""
    pixel: bool = False
    """method b): the frozen pixel trunk's features of the view and of the target image + the binary mask"""
    block_target: bool = False
    """method b) with the target-image channel blocked (all zeros; Table 4.3)"""
    k: float = 10.0
    """reward per unit of image share that the attention mask covers when it beats the episode's record"""
    gamma: float = 0.95
    """discount (0.99 learned about half as fast at our budget; chapter 2 found the same)"""
    n_steps: int = 10
    """steps per env between updates (the n of the n-step returns)"""
    num_envs: int = 16
    total_steps: int = 200_000
    """environment steps of training, over all envs"""
    train_cap: int = 200
    """episode cap during training (the test cap is 1000)"""
    lr: float = 7e-4
    """RMSProp learning rate (section 4.3.3 uses 1e-4 over 20-40 GPU-hours; at our budget 1e-4 left the
    policy near random after 600,000 steps, 7e-4, A3C's, learns in 300,000)"""
    entropy_weight: float = 0.01
    value_weight: float = 0.5
    max_grad_norm: float = 40.0
    hidden: int = 512
    """the embedding fusion (Figure 4.3: 512)"""
    branch: int = 20
    """each branch's projection (Figure 4.3: 20)"""
    size: int = SIZE
    """the side of the attention mask and depth images (10 in chapter 4; chapter 5.4.2's rooms: 30)"""
    seed: int = 0

    def __post_init__(self) -> None:
        if self.segmentation not in SOURCES:
            raise ValueError(f"segmentation must be one of {SOURCES}; got {self.segmentation!r}")
        if self.depth not in (*SOURCES, None):
            raise ValueError(f"depth must be one of {SOURCES} or None; got {self.depth!r}")
        if self.pixel != (self.depth is None):
            raise ValueError("method b) (pixel=True) sees no depth (depth=None); GAPLE (pixel=False) needs a depth source")
        if self.block_target and not self.pixel:
            raise ValueError("block_target blocks method b)'s target-image channel: it needs pixel=True")
        for name in ("n_steps", "num_envs", "total_steps", "train_cap", "hidden", "branch", "size"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be a positive int; got {getattr(self, name)!r}")
        if not 0 < self.gamma <= 1 or self.lr <= 0 or self.k <= 0:
            raise ValueError(f"gamma must lie in (0, 1], lr and k be positive; got {self.gamma}, {self.lr}, {self.k}")

    @property
    def needs_prediction(self) -> bool:
        return "predicted" in (self.segmentation, self.depth)


# ---------------------------------------------------------------- the inputs, tabulated per pose
def attention_mask(semantic: np.ndarray, target: str) -> np.ndarray:
    """The attention mask (section 4.3.3): 1 where the segmentation shows the target's label.
    semantic: integer labels (..., H, W) (a numpy array or anything `np.asarray` takes); the mask has
    its shape, float32."""
    semantic = np.asarray(semantic)
    if semantic.ndim < 2:
        raise ValueError(f"semantic must be a label image (H, W) or a stack of them (..., H, W), got shape "
                         f"{semantic.shape}")
    check_kind("semantic", semantic, "integer")
    return (semantic == label_of(target)).astype(np.float32)


@dataclass
class HouseViews:
    """What a method may see of one house at every lattice pose: the camera's semantic and depth
    images, the network's predicted ones (None if not needed) and the pixel trunk's features of
    each view (None if not needed)."""

    ctx: Any  # the house's WorldContext
    targets: tuple[str, ...]
    predicted: tuple[np.ndarray, np.ndarray] | None = None  # (semantic labels (P, H, W), depth (P, H, W) metres)
    features: np.ndarray | None = None  # (P, D) frozen trunk features


class ApproachTables:
    """Every input of a method at every (house, target, pose), concatenated over the tasks.

    - `mask` (sum over tasks of P_h, S, S; S = `cfg.size`, 10): the attention mask resized (area-averaged);
    - `share` (same rows): the mask's share of the full-resolution image (the reward's a_t);
    - `depth` (sum over houses of P_h, S, S): depth resized, divided by the 10 m range;
    - `features` (sum of P_h, D) and `target_features` (catalog, D) for method b).
    Rows of task k start at `task_offset[k]`, rows of house h at `pose_offset[h]`.
    """

    def __init__(self, cfg: ApproachConfig, houses: Sequence[HouseViews], target_features: np.ndarray | None = None):
        if not houses:
            raise ValueError("houses: give at least one house")
        self.cfg, self.houses = cfg, list(houses)
        self.tasks = [(h, t) for h, v in enumerate(houses) for t in v.targets]
        self.task_index = {task: k for k, task in enumerate(self.tasks)}
        self.task_category = np.array([CATEGORY_NAMES.index(t) for _, t in self.tasks], np.int64)  # catalog index
        masks, shares, depths, feats = [], [], [], []
        for hv in houses:
            if cfg.needs_prediction and hv.predicted is None:
                raise ValueError(f"house {hv.ctx.house.name}: the method needs predicted images; none given")
            semantic = hv.predicted[0] if cfg.segmentation == "predicted" else hv.ctx.table.semantic
            for t in hv.targets:
                full = attention_mask(semantic, t)
                masks.append(resize_area(full, cfg.size))
                shares.append(full.mean(axis=(1, 2)).astype(np.float64))
            if cfg.depth is not None:
                depth = hv.predicted[1] if cfg.depth == "predicted" else hv.ctx.table.depth
                depths.append(resize_area(depth, cfg.size) / np.float32(hv.ctx.camera.max_depth))
            if cfg.pixel:
                if hv.features is None:
                    raise ValueError(f"house {hv.ctx.house.name}: method b) needs the pixel trunk's features")
                feats.append(np.asarray(hv.features, np.float32))
        sizes = [len(hv.ctx.lattice) for hv in houses]
        self.pose_offset = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        self.task_offset = np.concatenate([[0], np.cumsum([sizes[h] for h, _ in self.tasks])[:-1]]).astype(np.int64)
        self.mask, self.share = np.concatenate(masks), np.concatenate(shares)
        self.depth = np.concatenate(depths) if depths else None
        self.features = np.concatenate(feats) if feats else None
        if cfg.pixel and target_features is None:
            raise ValueError("method b) needs target_features, the trunk's features of each catalog category's target image")
        self.target_features = None if target_features is None else np.asarray(target_features, np.float32)

    def reward(self) -> IncrementalAreaReward:
        """The incremental area reward on this method's attention mask (its share of the image)."""
        return IncrementalAreaReward(self.cfg.k, area_source=MaskShare(self))

    def env(self, num_envs: int, max_steps: int = 1000, **kwargs):
        """The vector env of these tasks (same-step autoreset), rewarded on this method's mask."""
        return gym.make_vec(ENV_ID, num_envs=num_envs, house=[hv.ctx.house for hv in self.houses],
                            target=[list(hv.targets) for hv in self.houses], backend="tabulated",
                            observation=("depth10",), max_steps=max_steps, reward_fn=self.reward(),
                            autoreset_mode="same_step", **kwargs)

    def task_of(self, info: dict) -> np.ndarray:
        """Each env's task index from the env's info (its house index and target)."""
        return np.array([self.task_index[(int(h), str(t))] for h, t in zip(info["house"], info["target"])], np.int64)


class MaskShare:
    """The reward's area source: the attention mask's image share at every pose (`ApproachTables`)."""

    def __init__(self, tables: ApproachTables) -> None:
        self.by_task = {(tables.houses[h].ctx.house.name, t): tables.share[o:o + len(tables.houses[h].ctx.lattice)]
                        for (h, t), o in zip(tables.tasks, tables.task_offset)}

    def per_pose(self, ctx: Any, target: str) -> np.ndarray:
        return _per_target(self.by_task, ctx, target, "MaskShare")


class ApproachInputs:
    """Each env's last 8 poses as rows of the tables: `mask_rows` (task rows) and `pose_rows` (house
    rows), oldest first; an episode starts with its first pose repeated."""

    def __init__(self, num_envs: int, tables: ApproachTables, history: int = HISTORY) -> None:
        self.tables = tables
        self.mask_rows = FrameHistory(num_envs, history, size=None, dtype=np.int64)
        self.pose_rows = FrameHistory(num_envs, history, size=None, dtype=np.int64)
        self.task = np.zeros(num_envs, np.int64)

    def _rows(self, info: dict, envs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pose = np.asarray(info["pose_id"])[envs]
        return self.tables.task_offset[self.task[envs]] + pose, self.tables.pose_offset[np.asarray(info["house"])[envs]] + pose

    def start(self, info: dict, envs: np.ndarray | None = None) -> None:
        """Begin the episodes of `envs` (all by default) at their poses in `info`."""
        envs = np.arange(len(self.task)) if envs is None else np.asarray(envs)
        self.task[envs] = self.tables.task_of({k: np.asarray(info[k])[envs] for k in ("house", "target")})
        mask_rows, pose_rows = self._rows(info, envs)
        self.mask_rows.reset(envs, mask_rows)
        self.pose_rows.reset(envs, pose_rows)

    def push(self, info: dict) -> None:
        """Append every env's new pose (its episode goes on)."""
        mask_rows, pose_rows = self._rows(info, np.arange(len(self.task)))
        self.mask_rows.push(mask_rows)
        self.pose_rows.push(pose_rows)

    def tensors(self, envs: np.ndarray | None = None) -> dict[str, torch.Tensor]:
        """The network's inputs of `envs` (all by default), n of them: GAPLE's "mask" and "depth"
        (n, 8, 10, 10); method b)'s "features" (n, D) of the current view, "location" (n, 100) its
        binary attention mask and "target"."""
        t = self.tables
        rows = slice(None) if envs is None else np.asarray(envs)
        mask_rows, pose_rows, task = self.mask_rows.frames[rows], self.pose_rows.frames[rows], self.task[rows]
        if not t.cfg.pixel:
            return {"mask": torch.from_numpy(t.mask[mask_rows]), "depth": torch.from_numpy(t.depth[pose_rows])}
        n = len(task)
        target = np.zeros((n, len(CATEGORY_NAMES)), np.float32)
        if not t.cfg.block_target:
            target[np.arange(n), t.task_category[task]] = 1.0
        return {"features": torch.from_numpy(t.features[pose_rows[:, -1]]),
                "location": torch.from_numpy((t.mask[mask_rows[:, -1]] > 0).reshape(n, -1).astype(np.float32)),
                "scene": torch.zeros(n, dtype=torch.int64), "target": torch.from_numpy(target)}


# ---------------------------------------------------------------- the networks
class GAPLENet(nn.Module):
    """Figure 4.3: the two streams of 8 frames (800 + 800) -> 1600 -> 512 (the embedding fusion) ->
    two branches of 20 -> {the 6 action logits, the state value}."""

    def __init__(self, history: int = HISTORY, size: int = SIZE, hidden: int = 512, branch: int = 20,
                 num_actions: int = NUM_ACTIONS) -> None:
        super().__init__()
        self.fusion = nn.Sequential(nn.Linear(2 * history * size * size, hidden), nn.ReLU())
        self.policy = nn.Sequential(nn.Linear(hidden, branch), nn.ReLU(), nn.Linear(branch, num_actions))
        self.value = nn.Sequential(nn.Linear(hidden, branch), nn.ReLU(), nn.Linear(branch, 1))

    def forward(self, mask: torch.Tensor, depth: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        z = self.fusion(torch.cat([mask.flatten(1), depth.flatten(1)], dim=1))  # (B, 1600) -> (B, 512)
        return self.policy(z), self.value(z).squeeze(1)


def build_net(cfg: ApproachConfig, tables: ApproachTables | None = None, feature_dim: int | None = None) -> nn.Module:
    """GAPLE's network, or method b)'s: chapter 2's `SearchPolicyNet` with one head shared by all
    scenes, the 10 x 10 binary mask in place of the 5 x 5 location map."""
    if not cfg.pixel:
        return GAPLENet(size=cfg.size, hidden=cfg.hidden, branch=cfg.branch)
    dim = feature_dim if feature_dim is not None else tables.features.shape[1]
    net = SearchPolicyNet(dim, num_scenes=1, num_actions=NUM_ACTIONS, proj_dim=cfg.hidden // 2, fusion_dim=cfg.hidden,
                          head_dim=cfg.branch, location_dim=cfg.size * cfg.size)
    if tables is not None:
        net.target_features.copy_(torch.from_numpy(tables.target_features))
    return net


# ---------------------------------------------------------------- the schedule (section 4.3.3)
def least_trained(steps: np.ndarray, running: np.ndarray, rng: np.random.Generator) -> int:
    """The (house, target) pair to train next: the fewest training steps so far; among those, the
    fewest episodes running now; a remaining tie broken at random (seeded)."""
    steps, running = np.asarray(steps), np.asarray(running)
    if steps.ndim != 1 or steps.shape != running.shape or steps.size == 0:
        raise ValueError(f"steps and running must be 1-d arrays of one count per pair; got {steps.shape}, {running.shape}")
    fewest = np.flatnonzero(steps == steps.min())
    fewest = fewest[running[fewest] == running[fewest].min()]
    return int(fewest[rng.integers(fewest.size)])


def _place(env, tables: ApproachTables, envs: np.ndarray, steps: np.ndarray, running: np.ndarray,
           rng: np.random.Generator) -> tuple[dict, dict]:
    """Start the episodes of `envs` on the least-trained pairs (one after another, each counted as
    running before the next is chosen); returns the env's observation and info after the reset."""
    houses, targets = [0] * env.num_envs, [tables.tasks[0][1]] * env.num_envs
    for i in envs.tolist():
        k = least_trained(steps, running, rng)
        running[k] += 1
        houses[i], targets[i] = tables.tasks[k]
    mask = np.zeros(env.num_envs, bool)
    mask[envs] = True
    return env.reset(options={"house": houses, "target": targets, "reset_mask": mask})


# ---------------------------------------------------------------- training
@TorchThreads(1)
def train_approach(cfg: ApproachConfig, tables: ApproachTables, quiet: bool | None = None,
                   desc: str = "approach", after_update: Callable[[nn.Module, int], None] | None = None
                   ) -> tuple[nn.Module, dict]:
    """A2C on every (house, target) of `tables`, the least-trained pair started next.

    Returns the network and a record: per finished training episode "success", "length" and
    "end_step"; "pair_steps", the training steps each pair got; "train_seconds". `quiet`: no
    progress bar (None: `budget.is_quiet()`). `after_update(net, steps)`, where given, is called
    once before the first update (steps 0) and after every update, with the environment steps done
    so far (notebook 03's live curve tests the policy there, `experiments.approach.watch`); it must
    leave the network's weights and the global random generators as it found them, so that the
    training computes what it computes without it."""
    seed_everything(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    env = tables.env(cfg.num_envs, max_steps=cfg.train_cap)
    net = build_net(cfg, tables)
    opt = torch.optim.RMSprop(net.parameters(), lr=cfg.lr)
    K = len(tables.tasks)
    steps, running = np.zeros(K, np.int64), np.zeros(K, np.int64)
    env.reset(seed=cfg.seed)
    obs, info = _place(env, tables, np.arange(cfg.num_envs), steps, running, rng)
    inputs = ApproachInputs(cfg.num_envs, tables)
    inputs.start(info)
    record: dict[str, Any] = {"success": [], "length": [], "end_step": []}
    start, done_steps = time.perf_counter(), 0
    bar = progress(None, quiet=quiet, total=cfg.total_steps, desc=desc, unit="step", mininterval=2.0)
    if after_update is not None:
        after_update(net, 0)
    while done_steps < cfg.total_steps:
        xs, actions, rewards, dones = [], [], [], []
        for _ in range(cfg.n_steps):
            x = inputs.tensors()
            with torch.no_grad():
                logits, _ = net(**x)
            a = torch.distributions.Categorical(logits=logits).sample()  # a ~ pi(. | s)
            obs, r, terminated, truncated, info = env.step(a.numpy())
            np.add.at(steps, inputs.task, 1)
            done = terminated | truncated
            inputs.push(info if not done.any() else _last_info(info, done))
            xs.append(x), actions.append(a)
            rewards.append(torch.as_tensor(r, dtype=torch.float32))
            dones.append(torch.as_tensor(done, dtype=torch.float32))
            done_steps += cfg.num_envs
            if done.any():
                ended = np.flatnonzero(done)
                record["success"] += terminated[ended].tolist()
                record["length"] += info["final_info"]["steps"][ended].tolist()
                record["end_step"] += [done_steps] * ended.size
                np.subtract.at(running, inputs.task[ended], 1)
                obs, info = _place(env, tables, ended, steps, running, rng)
                inputs.start(info, ended)
        with torch.no_grad():
            _, bootstrap = net(**inputs.tensors())
        returns = n_step_returns(torch.stack(rewards), torch.stack(dones), bootstrap, cfg.gamma).reshape(-1)
        logits, values = net(**{k: torch.cat([x[k] for x in xs]) for k in xs[0]})
        loss, _ = a2c_loss(logits, values, torch.cat(actions), returns, cfg.entropy_weight, cfg.value_weight)
        opt.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(net.parameters(), cfg.max_grad_norm)
        opt.step()
        bar.update(cfg.num_envs * cfg.n_steps)
        if after_update is not None:
            after_update(net, done_steps)
    bar.close()
    env.close()
    record["pair_steps"] = {f"{tables.houses[h].ctx.house.name}:{t}": int(s) for (h, t), s in zip(tables.tasks, steps)}
    record["train_seconds"] = time.perf_counter() - start
    return net.eval(), record


def _last_info(info: dict, done: np.ndarray) -> dict:
    """The info of each env's step: an ended episode's last pose from info["final_info"]."""
    last = info["final_info"]
    return {"pose_id": np.where(done, last["pose_id"], info["pose_id"]), "house": np.where(done, last["house"], info["house"]),
            "target": info["target"]}


# ---------------------------------------------------------------- acting
class ApproachPolicy:
    """A trained approach network as a test policy for `vgpl_edu.evaluation.evaluate` on
    `tables.env(N)`: samples a ~ pi(. | s) from a seeded generator (as A3C acts). Only the envs
    of `info["running"]` (all, without it) go through the network; the others, whose counted
    episode has ended, take action 0: a test batch runs until its longest episode ends, and most
    of its envs have long finished by then."""

    def __init__(self, tables: ApproachTables, net: nn.Module, seed: int = 0) -> None:
        self.tables, self.net = tables, net.eval()
        self.generator = torch.Generator().manual_seed(seed)

    def reset(self, obs: dict, info: dict) -> None:
        self.inputs = ApproachInputs(len(info["pose_id"]), self.tables)
        self.inputs.start(info)
        self.first = True

    @torch.no_grad()
    def __call__(self, obs: dict, info: dict) -> np.ndarray:
        if not self.first:  # an env whose episode ended has moved on; its actions are not counted
            ended = np.asarray(info.get("_final_info", np.zeros(len(info["pose_id"]), bool)), bool)
            self.inputs.push(info)
            if ended.any():
                self.inputs.start(info, np.flatnonzero(ended))
        self.first = False
        N = len(info["pose_id"])
        envs = np.flatnonzero(np.asarray(info.get("running", np.ones(N, bool)), bool))
        actions = np.zeros(N, np.int64)
        if envs.size:
            with TorchThreads(1):
                logits, _ = self.net(**self.inputs.tensors(envs))
            actions[envs] = torch.multinomial(torch.softmax(logits, dim=1), 1, generator=self.generator).squeeze(1).numpy()
        return actions
