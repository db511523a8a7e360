"""Chapter 3's object-search setting, written once for HIEM and every baseline of Table 3.1.

- `SearchTask`: one house, its targets, the 500-step cap and the `nav6` actions (section 3.4.2);
  `SearchTask.env` the vector env every method trains and tests in, `SearchTask.test_tasks` the
  fixed (target, start) list common to all methods;
- `FrameHistory`, `semantic_channels`: the inputs of section 3.3.4, the last 4 frames of the 10 x 10
  semantic segmentation (one channel per category) and depth, with the target's one-hot;
- `SearchTables`: those images at every pose of the house (the world is a lattice of poses), and
  `SearchInputs`: each env's last 4 pose ids and target, turned into the images by lookup;
- `SearchTrunk`: the high-level network's trunk of Figure 3.2 (the segmentation's channels reduced
  to one by a 1 x 1 convolution; segmentation, depth and target each through a fully connected
  layer; concatenated and fused), which DQN, A2C and Option-Critic share with HIEM's high level.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import torch
from torch import nn

from ..envs.observations import resize_area
from ..world.catalog import label_of
from ..world.layout import House

HISTORY = 4  # observations fed to the networks: the current one and the 3 before it
SIZE = 10  # the 10 x 10 images of section 3.4.2
HIDDEN = 64  # units of each fully connected layer (the dissertation does not give them; 64 trains fast on a CPU)
MAX_DEPTH = 10.0  # depth10 is in metres, clipped at the camera's 10 m; the networks see depth / 10


@dataclass(frozen=True)
class SearchTask:
    """Object search in one house from random starts (section 3.4.2)."""

    house: House
    targets: tuple[str, ...]
    """the final goals g (searchable categories of the house)"""
    max_steps: int = 500
    """atomic actions before an episode fails"""
    images: str = "ground_truth"
    """where the segmentation and depth come from: "ground_truth" (the camera's); chapter 4's
    predicted ones ("predicted") plug in here once its network exists (issue 13)"""

    def __post_init__(self) -> None:
        if self.images != "ground_truth":
            raise ValueError(f"images must be 'ground_truth' (chapter 4's predicted images are not built yet); "
                             f"got {self.images!r}")
        if not self.targets:
            raise ValueError("targets: give at least one target category")
        missing = [t for t in self.targets if t not in self.house.categories]
        if missing:
            raise ValueError(f"targets {missing} are not in house {self.house.name}; it has "
                             f"{', '.join(self.house.categories)}")
        if self.max_steps < 1:
            raise ValueError(f"max_steps must be positive; got {self.max_steps}")

    def env(self, num_envs: int, max_steps: int | None = None, start: str = "random"):
        """The vector env (same-step autoreset: an ended episode's last view is in info["final_obs"])."""
        import gymnasium as gym

        return gym.make_vec("vgpl/ObjectSearch-v0", num_envs=num_envs, house=self.house, target=list(self.targets),
                            backend="tabulated", action_set="nav6", observation=("depth10",),
                            max_steps=max_steps or self.max_steps, start=start, autoreset_mode="same_step")

    @cached_property
    def context(self):
        """The house's `WorldContext` (lattice, pose tables, goal poses)."""
        return self.env(1).unwrapped.templates[0].ctx

    @cached_property
    def target_dim(self) -> int:
        """The length of the env's one-hot target (over the catalog's categories)."""
        return int(self.env(1).single_observation_space["target"].shape[0])

    def test_tasks(self, episodes: int, seed: int) -> list[dict]:
        """The fixed test list: `episodes` (target, start pose) pairs, each target in turn, each
        start drawn (with `seed`) among the target's random starts. The same for every method."""
        ctx, rng = self.context, np.random.default_rng(seed)
        tasks = []
        for i in range(episodes):
            target = self.targets[i % len(self.targets)]
            starts = ctx.start_poses(target, "random")
            tasks.append({"target": target, "start": int(starts[rng.integers(starts.size)])})
        return tasks


class FrameHistory:
    """The last `history` 10 x 10 frames of each of `num_envs` envs, oldest first (an episode
    starts with its first frame repeated, as the public code does)."""

    def __init__(self, num_envs: int, history: int = HISTORY, size: int | None = SIZE, dtype=np.float32) -> None:
        if num_envs < 1 or history < 1:
            raise ValueError(f"num_envs and history must be positive; got {num_envs}, {history}")
        frame = () if size is None else (size, size)  # size None: one number per frame (a pose id)
        self.frames = np.zeros((num_envs, history, *frame), dtype=dtype)

    def reset(self, envs, frames: np.ndarray) -> None:
        """Start the episodes of `envs` (indices) with their first frames (len(envs), size, size)."""
        self.frames[np.asarray(envs)] = np.asarray(frames)[:, None]

    def push(self, frames: np.ndarray) -> np.ndarray:
        """Append every env's new frame (num_envs, size, size); returns the history (num_envs, H, size, size)."""
        self.frames[:, :-1] = self.frames[:, 1:]
        self.frames[:, -1] = frames
        return self.frames


def semantic_channels(labels10: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """(..., 10, 10) semantic labels -> (..., K, 10, 10) float32: one mask per category label in
    `labels` (the high level's segmentation input, whose K channels its 1 x 1 convolution reduces)."""
    return (np.asarray(labels10)[..., None, :, :] == np.asarray(labels)[:, None, None]).astype(np.float32)


class SearchTables:
    """What the networks see at every pose of a task's house, looked up by pose id (the lattice
    makes the world a table): `channels` (P, K, 10, 10), the share of each 10 x 10 cell that each
    of the K categories of the house covers (the segmentation resized to 10 x 10, one channel per
    category), and `depth` (P, 10, 10), the depth resized, divided by 10 m."""

    def __init__(self, task: SearchTask) -> None:
        ctx = task.context
        self.categories = tuple(task.house.categories)
        self.labels = np.array([label_of(c) for c in self.categories], dtype=np.int64)
        semantic = ctx.table.semantic  # (P, H, W) labels
        self.channels = np.stack([resize_area((semantic == lab).astype(np.float32)) for lab in self.labels], axis=1)
        self.depth = ctx.image_table("depth10") / np.float32(MAX_DEPTH)

    def channel(self, category: str) -> int:
        if category not in self.categories:
            raise ValueError(f"unknown category {category!r}; the house has {', '.join(self.categories)}")
        return self.categories.index(category)


class SearchInputs:
    """The inputs of every env of a vector env: the pose ids of the last 4 frames and the target.

    `start(envs, pose_ids, targets)` begins episodes (the first pose repeated), `step(info)`
    appends a step's poses and returns the next states s' (an ended episode's last pose from
    info["final_info"], while the history moves on to the new episode's first view); `state()`
    is what the networks see, `tensors(state)` its images (`to_tensors`).
    """

    def __init__(self, num_envs: int, tables: SearchTables, history: int = HISTORY) -> None:
        self.tables = tables
        self.poses = FrameHistory(num_envs, history, size=None, dtype=np.int64)
        self.target = np.zeros((num_envs, 0), np.float32)

    def start(self, envs, pose_ids, targets: np.ndarray) -> None:
        envs = np.asarray(envs)
        self.poses.reset(envs, np.asarray(pose_ids)[envs])
        if self.target.shape[1] != targets.shape[1]:
            self.target = np.zeros((len(self.poses.frames), targets.shape[1]), np.float32)
        self.target[envs] = targets[envs]

    def state(self) -> dict[str, np.ndarray]:
        """{"poses": (N, H) pose ids, oldest first; "target": (N, T) one-hot} (copies)."""
        return {"poses": self.poses.frames.copy(), "target": self.target.copy()}

    def step(self, obs: dict, info: dict) -> dict[str, np.ndarray]:
        """Append the step's poses; returns the next states s' of the step (for an episode that
        ended, its last pose); the histories then hold the new episodes' first views."""
        ended = np.asarray(info.get("_final_info", np.zeros(len(self.target), bool)), bool)
        last = np.where(ended, info["final_info"]["pose_id"], info["pose_id"]) if ended.any() else info["pose_id"]
        self.poses.push(np.asarray(last))
        nxt = self.state()
        if ended.any():
            self.start(np.flatnonzero(ended), info["pose_id"], obs["target"])
        return nxt

    def tensors(self, state: dict) -> tuple[torch.Tensor, ...]:
        return to_tensors(state, self.tables)


def to_tensors(state: dict, tables: SearchTables) -> tuple[torch.Tensor, ...]:
    """A state's (or a replay batch's) pose ids as the trunk's inputs: (semantic channels
    (B, H, K, 10, 10), depth (B, H, 10, 10), target (B, T))."""
    poses = np.asarray(state["poses"])
    target = state["target"]
    target = target if isinstance(target, torch.Tensor) else torch.from_numpy(np.ascontiguousarray(target))
    return torch.from_numpy(tables.channels[poses]), torch.from_numpy(tables.depth[poses]), target


def subgoal_inputs(state: dict, tables: SearchTables, channels) -> tuple[torch.Tensor, torch.Tensor]:
    """The low levels' inputs: each env's sub-goal channel of the segmentation history (B, H, 10, 10)
    (`channels[i]` the channel of env i's sub-goal; -1, the RANDOM sub-goal: all zeros) and depth."""
    poses, channels = np.asarray(state["poses"]), np.asarray(channels)
    masks = tables.channels[poses, np.maximum(channels, 0)[:, None]]  # (B, H, 10, 10)
    masks[channels < 0] = 0.0
    return torch.from_numpy(masks), torch.from_numpy(tables.depth[poses])


def state_spec(num_targets: int, history: int = HISTORY) -> dict[str, tuple[tuple[int, ...], type]]:
    """The replay buffer's fields for one state (`ReplayBuffer` spec), prefix-free."""
    return {"poses": ((history,), np.int64), "target": ((num_targets,), np.float32)}


def _fc(n_in: int, n_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Flatten(), nn.Linear(n_in, n_out), nn.ReLU())


class SearchTrunk(nn.Module):
    """The high-level network's trunk of Figure 3.2 -> the embedding fusion (B, hidden).

    Inputs: `semantic` (B, H, K, 10, 10), H frames of K per-category masks, each frame's K channels
    reduced to one by a 1 x 1 convolution; `depth` (B, H, 10, 10); `target` (B, T) one-hot. Each
    goes through its own fully connected layer; the three are concatenated and fused by another.
    """

    def __init__(self, n_classes: int, n_targets: int, history: int = HISTORY, size: int = SIZE,
                 hidden: int = HIDDEN) -> None:
        super().__init__()
        self.hidden = hidden
        self.reduce = nn.Conv2d(n_classes, 1, kernel_size=1)  # the segmentation's channels -> 1
        self.semantic_fc = _fc(history * size * size, hidden)
        self.depth_fc = _fc(history * size * size, hidden)
        self.target_fc = _fc(n_targets, hidden)
        self.fusion = nn.Sequential(nn.Linear(3 * hidden, hidden), nn.ReLU())

    def forward(self, semantic: torch.Tensor, depth: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        # the 1 x 1 convolution K -> 1 channel, as one contraction (the same numbers, several times faster here)
        reduced = torch.einsum("bhkyx,k->bhyx", semantic, self.reduce.weight[0, :, 0, 0]) + self.reduce.bias[0]
        return self.fusion(torch.cat([self.semantic_fc(reduced), self.depth_fc(depth), self.target_fc(target)], dim=1))
