"""Chapter 3's object-search setting, written once for HIEM and every baseline of Table 3.1.

- `SearchTask`: one house, its targets, the 500-step cap and the `nav6` actions (section 3.4.2);
  `SearchTask.env` the vector env every method trains and tests in, `SearchTask.test_tasks` the
  fixed (target, start) list common to all methods; `MultiSearchTask`: several such houses in one
  vector env, an episode in one of them (chapter 5.4.2's training rooms and multiple houses);
- `FrameHistory`, `semantic_channels`: the inputs of section 3.3.4, the last 4 frames of the 10 x 10
  semantic segmentation (one channel per category) and depth, with the target's one-hot;
- `SearchTables`: those images at every pose of the house (the world is a lattice of poses), the
  camera's (`images="ground_truth"`) or a network's predictions (`images="predicted"`, chapter 4's
  segmentation + depth network, as the dissertation feeds HIEM and its baselines), one row per
  (house, pose), and `SearchInputs`: each env's last 4 rows and target, turned into the images by lookup;
- `HISTORY`, `SIZE`, `HIDDEN`: the networks' input and layer sizes (the networks themselves, the
  trunk of Figure 3.2 that DQN, A2C and Option-Critic share with HIEM's high level included, are
  in `agents.nets`);
- a one-level learner on the task: `start_training` (seed, envs, inputs), the actor-critic loop
  `train_actor_critic` that the flat A2C baseline and SCENE PRIORS share (chapter 2's update), and
  `FlatPolicy`, any one-level network of the trunk's inputs (DQN's, A2C's, SCENE PRIORS') as a test policy.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import torch
from torch import nn

from .. import budget as _budget
from ..envs.observations import resize_area
from ..utils.seeding import seed_everything
from ..world.catalog import label_of
from ..world.layout import House
from .common import TrainConfig, a2c_loss, epsilon_greedy_choices, n_step_returns

HISTORY = 4  # observations fed to the networks: the current one and the 3 before it
SIZE = 10  # the 10 x 10 images of section 3.4.2
HIDDEN = 64  # units of each fully connected layer (the dissertation does not give them; 64 trains fast on a CPU)
MAX_DEPTH = 10.0  # depth10 is in metres, clipped at the camera's 10 m; the networks see depth / 10
IMAGES = ("ground_truth", "predicted")  # `SearchTask.images`


@dataclass(frozen=True)
class SearchTask:
    """Object search in one house from random starts (section 3.4.2)."""

    house: House
    targets: tuple[str, ...]
    """the final goals g (searchable categories of the house)"""
    max_steps: int = 500
    """atomic actions before an episode fails"""
    images: str = "ground_truth"
    """where the networks' segmentation and depth come from: "ground_truth" (the camera's) or
    "predicted" (`segmenter`'s); the env's rewards and goal tests always use the true scene"""
    segmenter: Callable | None = field(default=None, compare=False, repr=False)
    """images="predicted": ctx -> (semantic labels (P, H, W), depth (P, H, W) metres) at every pose of
    a `WorldContext`, e.g. chapter 4's `segdepth.predict_views` with its trained network"""
    size: int = SIZE
    """the side of the networks' square images: 10 in chapter 3's houses, 30 in chapter 5.4.2's rooms"""

    def __post_init__(self) -> None:
        if self.images not in IMAGES:
            raise ValueError(f"images must be one of {IMAGES}; got {self.images!r}")
        if (self.images == "predicted") != (self.segmenter is not None):
            raise ValueError("images='predicted' needs a segmenter (ctx -> predicted semantic labels and depth), "
                             f"and only it takes one; got images={self.images!r}, segmenter={self.segmenter!r}")
        if not self.targets:
            raise ValueError("targets: give at least one target category")
        missing = [t for t in self.targets if t not in self.house.categories]
        if missing:
            raise ValueError(f"targets {missing} are not in house {self.house.name}; it has "
                             f"{', '.join(self.house.categories)}")
        if self.max_steps < 1:
            raise ValueError(f"max_steps must be positive; got {self.max_steps}")
        if not isinstance(self.size, int) or self.size < 1:
            raise ValueError(f"size must be a positive int (the images' side in cells); got {self.size!r}")

    def env(self, num_envs: int, max_steps: int | None = None, start: str = "random",
            curriculum_episodes: int | None = None):
        """The vector env (same-step autoreset: an ended episode's last view is in info["final_obs"]);
        `curriculum_episodes`: section 5.4.1's start-near-the-goal curriculum over its autoresets."""
        import gymnasium as gym

        return gym.make_vec("vgpl/ObjectSearch-v0", num_envs=num_envs, house=self.house, target=list(self.targets),
                            backend="tabulated", action_set="nav6", observation=("depth10",),
                            max_steps=max_steps or self.max_steps, start=start, autoreset_mode="same_step",
                            **_curriculum(curriculum_episodes))

    @cached_property
    def context(self):
        """The house's `WorldContext` (lattice, pose tables, goal poses)."""
        return self.env(1).unwrapped.templates[0].ctx

    @cached_property
    def tables(self) -> SearchTables:
        """What the networks see at every pose (`SearchTables`), built once per task: the predicted
        images run the segmenter over every pose of the house. Read-only, shared by every user."""
        return SearchTables(self)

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


@dataclass(frozen=True)
class MultiSearchTask:
    """Object search over several houses at once: each house's `SearchTask` (its targets, images and
    segmenter), one vector env whose episodes each draw a (house, target) pair, and one table of
    what the networks see with a channel for every category of any of the houses."""

    tasks: tuple[SearchTask, ...]

    def __post_init__(self) -> None:
        if not self.tasks or not all(isinstance(t, SearchTask) for t in self.tasks):
            raise ValueError(f"tasks: give one SearchTask per house; got {self.tasks!r}")
        for name in ("max_steps", "size", "images"):
            values = {getattr(t, name) for t in self.tasks}
            if len(values) > 1:
                raise ValueError(f"the houses' tasks must share {name}; got {sorted(map(str, values))}")
        names = [t.house.name for t in self.tasks]
        if len(set(names)) < len(names):
            raise ValueError(f"a house appears twice: {names}")

    @property
    def max_steps(self) -> int:
        return self.tasks[0].max_steps

    @property
    def size(self) -> int:
        return self.tasks[0].size

    def env(self, num_envs: int, max_steps: int | None = None, start: str = "random",
            curriculum_episodes: int | None = None):
        """The vector env over the houses (info["house"]: an episode's index in `tasks`);
        `curriculum_episodes` as `SearchTask.env`'s."""
        import gymnasium as gym

        return gym.make_vec("vgpl/ObjectSearch-v0", num_envs=num_envs, house=[t.house for t in self.tasks],
                            target=[list(t.targets) for t in self.tasks], backend="tabulated", action_set="nav6",
                            observation=("depth10",), max_steps=max_steps or self.max_steps, start=start,
                            autoreset_mode="same_step", **_curriculum(curriculum_episodes))

    @cached_property
    def tables(self) -> SearchTables:
        """The houses' tables stacked, house after house, over the union of their categories."""
        return SearchTables.stack([t.tables for t in self.tasks])

    @cached_property
    def target_dim(self) -> int:
        return self.tasks[0].target_dim

    def test_tasks(self, episodes: int, seed: int) -> list[dict]:
        """`episodes` per house: each house's own fixed list (`SearchTask.test_tasks`, seeded with
        `seed + house index`), with its "house" index, house after house."""
        return [{"house": h, **t} for h, task in enumerate(self.tasks) for t in task.test_tasks(episodes, seed + h)]


def _curriculum(curriculum_episodes: int | None) -> dict:
    """The vector env's curriculum argument, left out where there is none (the env as it always was)."""
    return {} if curriculum_episodes is None else {"curriculum_episodes": curriculum_episodes}


AnySearchTask = SearchTask | MultiSearchTask  # what the agents train and test on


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
    makes the world a table): `channels` (P, K, S, S), the share of each cell of an S x S grid
    (S = `task.size`, 10 in chapter 3) that each of the K categories of the house covers (the
    segmentation resized, one channel per category), `depth` (P, S, S), the depth resized, divided
    by 10 m, and `visible` (P, K), where each category is in view. The camera's images, or the
    task's segmenter's (`task.images`)."""

    def __init__(self, task: SearchTask) -> None:
        ctx = task.context
        self.categories = tuple(task.house.categories)
        self.labels = np.array([label_of(c) for c in self.categories], dtype=np.int64)
        if task.images == "predicted":
            semantic, depth = task.segmenter(ctx)
            if semantic.shape != ctx.table.semantic.shape or depth.shape != semantic.shape:
                raise ValueError(f"the segmenter gave semantic {semantic.shape} and depth {depth.shape}; the house's "
                                 f"poses need {ctx.table.semantic.shape} each")
            small = resize_area(np.asarray(depth, np.float32), task.size)
        else:
            semantic = ctx.table.semantic
            small = ctx.image_table("depth10") if task.size == SIZE else resize_area(ctx.table.depth, task.size)
        masks = [semantic == lab for lab in self.labels]
        self.size = task.size
        self.channels = np.stack([resize_area(m.astype(np.float32), task.size) for m in masks], axis=1)
        self.depth = small / np.float32(MAX_DEPTH)
        self.visible = np.stack([m.any(axis=(1, 2)) for m in masks], axis=1)
        self.pose_offset = np.zeros(1, np.int64)  # the first row of each house (one house here)
        self._freeze()

    def _freeze(self) -> None:
        for a in (self.channels, self.depth, self.visible, self.pose_offset):
            a.setflags(write=False)

    @classmethod
    def stack(cls, tables: Sequence[SearchTables]) -> SearchTables:
        """Several houses' tables as one: their rows house after house (`pose_offset`), a channel for
        every category of any of them (in catalog order; zero where a house has none of it). The
        channels stay each house's own (`StackedChannels`): a lookup gathers them, no zeros are stored."""
        if not tables or len({t.size for t in tables}) > 1:
            raise ValueError("stack: give one or more tables of one image size")
        out = cls.__new__(cls)
        out.categories = tuple(sorted({c for t in tables for c in t.categories}, key=label_of))
        out.labels = np.array([label_of(c) for c in out.categories], dtype=np.int64)
        out.size = tables[0].size
        out.pose_offset = np.cumsum([0] + [len(t.depth) for t in tables[:-1]]).astype(np.int64)
        index = [np.array([out.categories.index(c) for c in t.categories], np.int64) for t in tables]
        out.channels = StackedChannels([t.channels for t in tables], index, out.pose_offset, len(out.categories))
        visible = []
        for t, k in zip(tables, index):
            v = np.zeros((len(t.visible), len(out.categories)), bool)
            v[:, k] = t.visible
            visible.append(v)
        out.visible, out.depth = np.concatenate(visible), np.concatenate([t.depth for t in tables])
        for a in (out.depth, out.visible, out.pose_offset):
            a.setflags(write=False)
        return out

    def rows(self, info: dict) -> np.ndarray:
        """The table rows of the envs' poses in a (vector) env's info: its house's first row plus its pose id."""
        return self.pose_offset[np.asarray(info.get("house", 0))] + np.asarray(info["pose_id"], np.int64)

    def channel(self, category: str) -> int:
        if category not in self.categories:
            raise ValueError(f"unknown category {category!r}; the house has {', '.join(self.categories)}")
        return self.categories.index(category)


class StackedChannels:
    """Several houses' category channels as one read-only (R, K, S, S) table over the union of their K
    categories, kept as each house's own (P_h, K_h, S, S) array: `[rows]` and `[rows, channels]`
    (integer arrays that broadcast, or a slice of rows) gather the same numbers as the dense table,
    with zeros where a house has no such category."""

    def __init__(self, parts: Sequence[np.ndarray], index: Sequence[np.ndarray], offsets: np.ndarray, K: int) -> None:
        self.parts, self.index, self.offsets, self.K = list(parts), list(index), np.asarray(offsets), int(K)
        self.local = []  # per house: the union channel -> its own channel (-1: none)
        for k in self.index:
            local = np.full(self.K, -1, np.int64)
            local[k] = np.arange(len(k))
            self.local.append(local)
        size = self.parts[0].shape[-1]
        self.shape = (int(sum(len(p) for p in self.parts)), self.K, size, size)
        self.dtype = self.parts[0].dtype

    def __len__(self) -> int:
        return self.shape[0]

    def __array__(self, dtype=None, copy=None):
        return np.asarray(self[np.arange(self.shape[0])], dtype=dtype)

    def __getitem__(self, key):
        rows, cols = key if isinstance(key, tuple) else (key, None)
        rows = np.arange(self.shape[0])[rows] if isinstance(rows, slice) else np.asarray(rows, np.int64)
        if cols is not None:
            rows, cols = np.broadcast_arrays(rows, np.asarray(cols, np.int64))
        house = np.searchsorted(self.offsets, rows, side="right") - 1
        local_rows = rows - self.offsets[house]
        size = self.shape[-1]
        out = np.zeros(rows.shape + ((self.K,) if cols is None else ()) + (size, size), self.dtype)
        for h in np.unique(house).tolist():
            sel = house == h
            if cols is None:
                block = np.zeros((int(sel.sum()), self.K, size, size), self.dtype)
                block[:, self.index[h]] = self.parts[h][local_rows[sel]]
            else:
                own = self.local[h][cols[sel]]
                block = self.parts[h][local_rows[sel], np.maximum(own, 0)]
                block[own < 0] = 0.0
            out[sel] = block
        return out


class SearchInputs:
    """The inputs of every env of a vector env: the table rows of the last 4 frames and the target.

    `start(envs, rows, targets)` begins episodes (the first row repeated; `tables.rows(info)`
    gives the envs' rows, their pose ids in a single house), `step(info)` appends a step's poses
    and returns the next states s' (an ended episode's last pose from info["final_info"], while
    the history moves on to the new episode's first view); `state()` is what the networks see,
    `tensors(state)` its images (`to_tensors`).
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
        """{"poses": (N, H) table rows (a single house: pose ids), oldest first; "target": (N, T) one-hot}."""
        return {"poses": self.poses.frames.copy(), "target": self.target.copy()}

    def step(self, obs: dict, info: dict) -> dict[str, np.ndarray]:
        """Append the step's poses; returns the next states s' of the step (for an episode that
        ended, its last pose); the histories then hold the new episodes' first views."""
        ended = np.asarray(info.get("_final_info", np.zeros(len(self.target), bool)), bool)
        now = self.tables.rows(info)
        last = np.where(ended, self.tables.rows(info["final_info"]), now) if ended.any() else now
        self.poses.push(last)
        nxt = self.state()
        if ended.any():
            self.start(np.flatnonzero(ended), now, obs["target"])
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


# ---------------------------------------------------------------- a one-level learner's loop and test policy
# Chapter 3's flat A2C baseline (`agents.flat`) and chapter 5.4.2's SCENE PRIORS (`agents.scene_priors`,
# trained with A3C by its authors) train with the same actor-critic loop; both, and DQN, test with `FlatPolicy`.
def start_training(task: AnySearchTask, train: TrainConfig, curriculum_episodes: int | None = None
                   ) -> tuple[Any, SearchInputs, int]:
    """Seed the training (`train.seed`), build the task's N envs (with section 5.4.1's curriculum over
    `curriculum_episodes` episodes where given), reset them and start their inputs: (env, inputs, the
    number of targets T)."""
    seed_everything(train.seed)
    env = task.env(train.num_envs, curriculum_episodes=curriculum_episodes)
    inputs = SearchInputs(train.num_envs, task.tables)
    obs, info = env.reset(seed=train.seed)
    inputs.start(np.arange(train.num_envs), task.tables.rows(info), obs["target"])
    return env, inputs, obs["target"].shape[1]


def train_actor_critic(task: AnySearchTask, train: TrainConfig, make_net: Callable[[int], nn.Module],
                       n_steps: int = 10, entropy_weight: float = 0.01, desc: str = "A2C",
                       curriculum_episodes: int | None = None) -> tuple[dict[str, nn.Module], dict]:
    """A2C, our stand-in for A3C: `n_steps`-step rollouts of the N envs, chapter 2's n-step returns
    and loss (`common.n_step_returns`, `a2c_loss`). `make_net(T)` gives the actor-critic, (policy
    logits, value) from the trunk's inputs for T targets; it is called once the training is seeded
    and its envs started, so a network it builds starts from the training seed's weights (the flat
    baseline's `FlatNet`; SCENE PRIORS brings its own). `curriculum_episodes`: section 5.4.1's
    curriculum (`start_training`; None: none). Returns ({"net": it}, {"curve", "episodes"})."""
    env, inputs, T = start_training(task, train, curriculum_episodes)
    net = make_net(T)
    opt = torch.optim.Adam(net.parameters(), lr=train.lr)
    successes: list[bool] = []
    curve: list[tuple[int, float]] = []
    bar = _budget.progress(None, total=train.steps, desc=desc, unit="step")
    step = 0
    while step < train.steps:
        xs, actions, rewards, dones = [], [], [], []
        for _ in range(n_steps):
            x = inputs.tensors(inputs.state())
            with torch.no_grad():
                logits, _ = net(*x)
            a = torch.distributions.Categorical(logits=logits).sample()
            obs, reward, terminated, truncated, info = env.step(a.numpy())
            inputs.step(obs, info)
            xs.append(x), actions.append(a)
            rewards.append(torch.as_tensor(reward, dtype=torch.float32))
            dones.append(torch.as_tensor(terminated | truncated, dtype=torch.float32))
            successes.extend(terminated[terminated | truncated].tolist())
            step += train.num_envs
            bar.update(train.num_envs)
        with torch.no_grad():
            _, bootstrap = net(*inputs.tensors(inputs.state()))
        returns = n_step_returns(torch.stack(rewards), torch.stack(dones), bootstrap, 0.99).reshape(-1)
        logits, values = net(*(torch.cat(parts) for parts in zip(*xs)))
        loss, _ = a2c_loss(logits, values, torch.cat(actions), returns, entropy_weight)
        opt.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(net.parameters(), 10.0)
        opt.step()
        if successes and (step // train.num_envs) % 100 < n_steps:
            curve.append((step, float(np.mean(successes[-100:]))))
    bar.close()
    env.close()
    return {"net": net}, {"curve": curve, "episodes": len(successes)}


class FlatPolicy:
    """A trained one-level network of the trunk's inputs as a test policy for `evaluate` on
    `task.env(N)`: a Q network (its `value` None: DQN, epsilon-greedy with `epsilon`) or an
    actor-critic (a `value` head: A2C, SCENE PRIORS; sampling pi)."""

    def __init__(self, task: AnySearchTask, net: nn.Module, epsilon: float = 0.05, seed: int = 0) -> None:
        self.task, self.net, self.epsilon = task, net.eval(), float(epsilon)
        self.tables = task.tables
        self.rng = np.random.default_rng(seed)
        self.generator = torch.Generator().manual_seed(seed)

    def reset(self, obs: dict, info: dict) -> None:
        self.inputs = SearchInputs(len(info["pose_id"]), self.tables)
        self.inputs.start(np.arange(len(info["pose_id"])), self.tables.rows(info), obs["target"])
        self.first = True

    def __call__(self, obs: dict, info: dict) -> np.ndarray:
        if not self.first:
            self.inputs.step(obs, info)
        self.first = False
        with torch.no_grad():
            out = self.net(*self.inputs.tensors(self.inputs.state()))
        if self.net.value is None:
            return epsilon_greedy_choices(out, self.epsilon, self.rng, draws="coins_first")
        return torch.multinomial(torch.softmax(out[0], dim=1), 1, generator=self.generator).squeeze(1).numpy()
