"""HRL-GRG (section 5.3) for robotic object search (section 5.4.2), and HRL (H-DQN with the
actor-critic low level), on chapter 3's search task over one or several houses.

The grid world's option loop (`agents.options`, as `agents.hrl_grg` uses it), on object sub-goals:

- **nodes**: the catalog's K categories (every category a possible goal, in every house) plus
  RANDOM (node K), so that a GRG and a high level learned in some houses apply in others; the GRG
  is `graphs.grg.GoalsRelationalGraph(K + 1, N_max^l, gamma)`, the grid world's module;
- **candidates** at a pose: the categories in view that have a goal pose in the house (chapter 3's
  sub-goals) plus RANDOM;
- **high level** (Double DQN over options, Eq. 5.2): `hrl-grg` and its ablations score each candidate
  from its segmentation channel (4 frames) multiplied by C(tau*(sg, g)), and depth (`CandidateNet`;
  RANDOM's channel is all ones); `h-dqn` (HRL) is chapter 3's `HighLevelNet`, one Q per node from
  every channel and the target's one-hot;
- **low level**: a frozen actor-critic approach policy, chapter 4's GAPLE network trained to
  approach a visible object (`gaple.train_approach`), on the sub-goal's attention mask and depth
  with 8 frames; random under RANDOM;
- a sub-goal is **reached** at one of the category's goal poses (chapter 3's intrinsic test); an
  option ends then, after `max_low_steps`, with termination when a goal on the plan tau*(sg, g)
  after sg appears (not in view when the option began), or when the episode ends;
- training starts episode k near its goal (section 5.4.1's curriculum: among the nearest
  (k + 10) / `curriculum_episodes` of the start poses).

The methods are flags of `GRGSearchConfig.method`, as in Table 5.4: "h-dqn", "hrl-grg",
"-relation", "-termination", "-high-level".
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from ..envs.observations import curriculum_count
from ..envs.records import EpisodeRecord
from ..graphs.grg import GoalsRelationalGraph
from ..utils import TorchThreads, seed_everything
from ..world.catalog import CATEGORY_NAMES
from .common import NUM_ACTIONS, linear_epsilon
from .gaple import ApproachConfig, ApproachInputs, ApproachTables, HouseViews
from .nets import HighLevelNet
from .options import HighInputs, MethodFlags, OptionAgent, OptionEpisodes, OptionState, check_method, run_options
from .search import HIDDEN, HISTORY, SIZE, MultiSearchTask, SearchInputs


@dataclass
class GRGSearchConfig(MethodFlags):
    """A hierarchical method of Tables 5.5 / 5.6 and its hyperparameters (Table 5.7 where it gives them)."""

    method: str = "hrl-grg"
    """one of `agents.options.METHODS`"""
    episodes: int = 2000
    """training episodes"""
    num_envs: int = 16
    max_low_steps: int = 10
    """N_max^l (Table 5.7: 10 in AI2-THOR, 50 in House3D)"""
    curriculum_episodes: int = 1000
    """episodes of the start-near-the-goal curriculum (the dissertation: 10,000)"""
    gamma: float = 0.99
    lr: float = 5e-4
    batch_size: int = 64
    replay_size: int = 10_000
    """options kept for the high level's replay"""
    target_update: int = 300
    """high-level updates between target-network copies"""
    learning_starts: int = 200
    """options stored before the first update"""
    eps_start: float = 1.0
    eps_end: float = 0.1
    eps_episodes: int = 1000
    softmax_temperature: float = 0.1
    """exploration samples a candidate from softmax(C / T) where the method uses the relation"""
    seed: int = 0

    def __post_init__(self) -> None:
        check_method(self.method)
        for name in ("episodes", "num_envs", "max_low_steps", "curriculum_episodes", "batch_size", "replay_size",
                     "target_update", "eps_episodes"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be a positive int; got {getattr(self, name)!r}")
        if not 0 < self.gamma <= 1:
            raise ValueError(f"gamma must lie in (0, 1]; got {self.gamma}")


class NodeTables:
    """Per table row (house, pose) of a `MultiSearchTask`, over the catalog's K categories: which are
    in view (`visible`, (R, K)), which are reached (`reached`, (R, K): a goal pose of the category in
    its house), which nodes are candidates (`candidates`, (R, K + 1)); `channel` (K,) each category's
    channel in the task's tables (-1: in none of its houses)."""

    def __init__(self, task: MultiSearchTask) -> None:
        tables = task.tables
        self.categories = CATEGORY_NAMES
        K, rows = len(self.categories), len(tables.depth)
        self.channel = np.array([tables.categories.index(c) if c in tables.categories else -1 for c in self.categories])
        present = self.channel >= 0
        self.visible = np.zeros((rows, K), bool)
        self.visible[:, present] = tables.visible[:, self.channel[present]]
        self.reached, searchable = np.zeros((rows, K), bool), np.zeros((rows, K), bool)
        for h, t in enumerate(task.tasks):
            ctx, first = t.context, tables.pose_offset[h]
            for c in ctx.searchable:
                k = self.categories.index(c)
                self.reached[first:first + len(ctx.lattice), k] = ctx.goals(c)[1]
                searchable[first:first + len(ctx.lattice), k] = True
        self.candidates = np.concatenate([self.visible & searchable, np.ones((rows, 1), bool)], axis=1)

    def node(self, category: str) -> int:
        return self.categories.index(category)


def low_tables(task: MultiSearchTask, cfg: ApproachConfig) -> ApproachTables:
    """The low level's tables on a task's houses: every category it may approach in each house."""
    views = []
    for t in task.tasks:
        predicted = t.segmenter(t.context) if t.images == "predicted" else None
        views.append(HouseViews(t.context, tuple(t.context.searchable), predicted))
    return ApproachTables(cfg, views)


class CandidateNet(nn.Module):
    """HRL-GRG's high level in the houses, Q_h(s, g, sg) of one candidate sg (the grid world's
    `QNetwork(2, 1)`): `candidate` (B, H, S, S), the candidate's segmentation channel over the H frames
    multiplied by C(tau*(sg, g)) (RANDOM: all ones), and `depth` (B, H, S, S), each through its own
    fully connected layer, concatenated, fused, then one value, (B,). The layers of chapter 3's
    `LowLevelNet` with one output, under the same names (the shipped models' state dicts)."""

    def __init__(self, history: int = HISTORY, size: int = SIZE, hidden: int = HIDDEN) -> None:
        super().__init__()
        self.mask_fc = nn.Sequential(nn.Flatten(), nn.Linear(history * size * size, hidden), nn.ReLU())
        self.depth_fc = nn.Sequential(nn.Flatten(), nn.Linear(history * size * size, hidden), nn.ReLU())
        self.fusion = nn.Sequential(nn.Linear(2 * hidden, hidden), nn.ReLU())
        self.q_head = nn.Linear(hidden, 1)

    def forward(self, candidate: torch.Tensor, depth: torch.Tensor) -> torch.Tensor:
        parts = torch.cat([self.mask_fc(candidate), self.depth_fc(depth)], dim=1)
        return self.q_head(self.fusion(parts)).squeeze(1)


def build_high(cfg: GRGSearchConfig, task: MultiSearchTask) -> nn.Module | None:
    """The method's high-level network (None for -high-level, which plans on the GRG alone)."""
    if cfg.method == "-high-level":
        return None
    K = len(CATEGORY_NAMES)
    if cfg.method == "h-dqn":
        return HighLevelNet(K, task.target_dim, K + 1, size=task.size)
    return CandidateNet(size=task.size)  # Q_h(s, sg (.) C(tau*(sg, g))): one value per candidate


class GRGSearchAgent(OptionAgent):
    """High level + frozen approach low level + the GRG, on one task's tables."""

    def __init__(self, cfg: GRGSearchConfig, task: MultiSearchTask, low_cfg: ApproachConfig, low_net: nn.Module,
                 grg: GoalsRelationalGraph | None = None, high: nn.Module | None = None,
                 low_inputs: ApproachTables | None = None) -> None:
        """`low_inputs`: the low level's `low_tables(task, low_cfg)`, if already built (they take a while)."""
        self.task, self.low_cfg = task, low_cfg
        self.tables, self.nodes = task.tables, NodeTables(task)
        K = len(self.nodes.categories)
        self.size = task.size
        self.low_tables = low_inputs if low_inputs is not None else low_tables(task, low_cfg)
        self.low = low_net.eval()
        for p in self.low.parameters():
            p.requires_grad_(False)
        rows = ((HISTORY,), np.int64)
        super().__init__(cfg, K, high if high is not None else build_high(cfg, task), grg,
                         state={"poses": rows, "target": ((task.target_dim,), np.float32)},
                         next_state={"poses2": rows})

    def on(self, task: MultiSearchTask, low_inputs: ApproachTables | None = None) -> GRGSearchAgent:
        """The same agent (networks, GRG) on another task's houses, e.g. unseen rooms for testing."""
        return GRGSearchAgent(self.cfg, task, self.low_cfg, self.low, grg=self.grg, high=self.high,
                              low_inputs=low_inputs)

    # ---------------------------------------------------------------- the high level
    def _channels(self, poses: np.ndarray, nodes: np.ndarray) -> np.ndarray:
        """(B, H, S, S) the segmentation channel of node `nodes[i]` over env i's frames (zeros: absent)."""
        ch = self.nodes.channel[nodes]
        out = self.tables.channels[poses, np.maximum(ch, 0)[:, None]]
        out[ch < 0] = 0.0
        return out

    def q_values(self, net: nn.Module, poses: np.ndarray, target: torch.Tensor, weight: torch.Tensor,
                 mask: torch.Tensor) -> torch.Tensor:
        """Q_h(s, g, sg) of the candidates in `mask` (B, K + 1), -inf elsewhere. poses (B, H) table rows."""
        depth = torch.from_numpy(self.tables.depth[poses])
        if self.cfg.method == "h-dqn":  # every category's channel, in catalog order (zeros: not in these houses)
            present = np.flatnonzero(self.nodes.channel >= 0)
            semantic = np.zeros((*poses.shape, self.K, self.size, self.size), np.float32)
            semantic[:, :, present] = self.tables.channels[poses][:, :, self.nodes.channel[present]]
            q, _ = net(torch.from_numpy(semantic), depth, target)
            return q.masked_fill(~mask, float("-inf"))
        b, c = mask.nonzero(as_tuple=True)
        maps = np.ones((len(b), poses.shape[1], self.size, self.size), np.float32)  # RANDOM: all ones
        real = (c < self.K).numpy()
        maps[real] = self._channels(poses[b.numpy()[real]], c.numpy()[real])
        x = torch.from_numpy(maps) * weight[b, c][:, None, None, None]
        out = torch.full(mask.shape, float("-inf"))
        return out.index_put((b, c), net(x, depth[b]))

    def replayed(self, b: dict[str, torch.Tensor]) -> tuple[tuple, tuple]:
        return (b["poses"].numpy(), b["target"]), (b["poses2"].numpy(), b["target"])

    def exploration_logits(self, mask: np.ndarray, weight: np.ndarray) -> np.ndarray:
        """softmax(C / T) as C * (1 / T), the form the houses' models were trained with (in float32 the two
        differ in the last bit for some C, which a Gumbel draw can tell); uniform (C * 0) without relation."""
        scale = 1.0 / self.cfg.softmax_temperature if self.cfg.use_relation else 0.0
        return np.where(mask, weight * scale, -np.inf)

    # ---------------------------------------------------------------- the low level
    def low_actions(self, inputs: ApproachInputs, subgoal: np.ndarray, rng: np.random.Generator,
                    generator: torch.Generator) -> np.ndarray:
        """One action per env: the approach policy samples a ~ pi(. | s, sg); random under RANDOM."""
        actions = rng.integers(NUM_ACTIONS, size=len(subgoal))
        act = np.flatnonzero((subgoal >= 0) & (subgoal < self.K))
        if act.size:
            with torch.inference_mode():
                logits, _ = self.low(**inputs.tensors(act))
            actions[act] = torch.multinomial(torch.softmax(logits, 1), 1, generator=generator).squeeze(1).numpy()
        return actions


def _curriculum_start(task: MultiSearchTask, house: int, target: str, episode: int, curriculum_episodes: int,
                      rng) -> int:
    """Episode `episode`'s start: among the target's random starts nearest to its goal, the share the
    curriculum allows (`envs.observations.curriculum_count`; at least one)."""
    nearest = task.tasks[house].context.nearest_starts(target, "random")
    return int(nearest[rng.integers(curriculum_count(len(nearest), episode, curriculum_episodes))])


class HouseEpisodes(OptionEpisodes):
    """The option loop's view of the houses: `episodes` episodes of `agent.task` on N envs, with the
    curriculum while learning (else `tasks[k]` gives episode k), the high level's and the low level's
    input histories, and one `EpisodeRecord` per episode (`records`; `subgoals`, a list, gets each
    episode's sub-goal per step, a category or "random")."""

    def __init__(self, agent: GRGSearchAgent, episodes: int, rng: np.random.Generator, learning: bool,
                 tasks: list[dict] | None, seed: int, subgoals: list | None) -> None:
        self.agent, self.total, self.rng, self.tasks, self.seed = agent, episodes, rng, tasks, seed
        self.learning, self.subgoals = learning, subgoals
        self.n = n = min(agent.cfg.num_envs, episodes)
        self.env = agent.task.env(n)
        self.pairs = [(h, c) for h, t in enumerate(agent.task.tasks) for c in t.targets]
        self.episode, self.started = np.arange(n), n
        self.records: list[EpisodeRecord | None] = [None] * episodes
        if subgoals is not None:
            subgoals[:] = [None] * episodes
        self.labels = [[] for _ in range(n)]  # the sub-goal of each step (subgoals=[...])
        self.obs, self.info = {}, {}

    def _options_of(self, k: int) -> dict:
        if self.tasks is not None:
            return self.tasks[k]
        task = self.agent.task
        h, c = self.pairs[int(self.rng.integers(len(self.pairs)))]
        start = _curriculum_start(task, h, c, k, self.agent.cfg.curriculum_episodes, self.rng)
        return {"house": h, "target": c, "start": start}

    def _reset(self, mask: np.ndarray, seed: int | None = None) -> bool:
        """Begin the episodes of the envs in `mask` that have one left (False: none had)."""
        chosen = {int(i): self._options_of(int(self.episode[i])) for i in np.flatnonzero(mask) if self.episode[i] >= 0}
        if not chosen:
            return False
        fill = next(iter(chosen.values()))  # any valid values for the envs not reset
        opts = {key: [chosen.get(i, fill)[key] for i in range(self.n)] for key in ("house", "target", "start")}
        self.obs, self.info = self.env.reset(seed=seed, options={**opts, "reset_mask": mask & (self.episode >= 0)})
        return True

    def _goals(self, idx: np.ndarray) -> np.ndarray:
        return np.array([self.agent.nodes.node(t) for t in self.info["target"][idx]], np.int64)

    def reset(self) -> np.ndarray:
        n, tables = self.n, self.agent.tables
        self._reset(np.ones(n, bool), self.seed)
        self.high_in = SearchInputs(n, tables)
        self.high_in.start(np.arange(n), tables.rows(self.info), self.obs["target"])
        self.low_in = ApproachInputs(n, self.agent.low_tables)
        self.generator = torch.Generator().manual_seed(int(self.rng.integers(2**31)))
        self.start_min, self.ep_steps = self.info["min_steps"].copy(), np.zeros(n, np.int64)
        self.paths, self.ep_return = [[int(p)] for p in self.info["pose_id"]], np.zeros(n)
        return self._goals(np.arange(n))

    def high_inputs(self, idx: np.ndarray) -> HighInputs:
        state, nodes = self.high_in.state(), self.agent.nodes
        poses, target = state["poses"][idx], state["target"][idx]
        return HighInputs(inputs=(poses, torch.from_numpy(target)), mask=nodes.candidates[poses[:, -1]],
                          in_view=nodes.visible[self.agent.tables.rows(self.info)[idx]],
                          start={"poses": poses, "target": target})

    def began(self, opt: OptionState, idx: np.ndarray) -> None:
        """The low level's histories of the options that approach a category begin at the current pose."""
        K, categories = self.agent.K, self.agent.nodes.categories
        real = idx[opt.subgoal[idx] < K]
        if real.size:
            self.low_in.start({"house": self.info["house"], "pose_id": self.info["pose_id"],
                               "target": np.array([categories[s] if s < K else "" for s in opt.subgoal])}, real)

    def step(self, subgoal: np.ndarray, live: np.ndarray, rng: np.random.Generator):
        agent = self.agent
        if self.subgoals is not None:
            for i in np.flatnonzero(live).tolist():
                self.labels[i].append(agent.nodes.categories[subgoal[i]] if subgoal[i] < agent.K else "random")
        actions = agent.low_actions(self.low_in, subgoal, rng, self.generator)
        self.obs, reward, terminated, truncated, self.info = self.env.step(actions)
        ended = terminated | truncated
        self.nxt = self.high_in.step(self.obs, self.info)
        last = self.info["final_info"] if ended.any() else self.info  # an ended episode's last step
        self.now = {k: np.where(ended, last[k], self.info[k]) for k in ("house", "pose_id", "target")}
        self.rows = agent.tables.rows(self.now)
        self.low_in.push(self.now)
        self.ep_steps += live
        self.ep_return += np.where(live, reward, 0.0)
        for i in np.flatnonzero(live).tolist():
            self.paths[i].append(int(self.now["pose_id"][i]))
        return reward, terminated, ended

    def in_view(self) -> np.ndarray:
        return self.agent.nodes.visible[self.rows]

    def at(self, nodes: np.ndarray) -> np.ndarray:
        """The pose is one of the category's goal poses in its house."""
        return self.agent.nodes.reached[self.rows, nodes]

    def next_state(self, idx: np.ndarray) -> dict[str, np.ndarray]:
        poses2 = self.nxt["poses"][idx]
        return {"poses2": poses2, "mask2": self.agent.nodes.candidates[poses2[:, -1]]}

    def next_episodes(self, ended, live, reward, terminated):
        gamma = self.agent.cfg.gamma
        for i in np.flatnonzero(ended & live).tolist():
            k = int(self.episode[i])
            self.records[k] = EpisodeRecord(episode=k, seed=self.seed + k, target=str(self.now["target"][i]),
                                            success=bool(terminated[i]), steps=int(self.ep_steps[i]),
                                            min_steps=int(self.start_min[i]), total_reward=float(self.ep_return[i]),
                                            discounted_reward=gamma ** int(self.ep_steps[i]) if terminated[i] else 0.0,
                                            path=self.paths[i], house=int(self.now["house"][i]))
            if self.subgoals is not None:
                self.subgoals[k] = self.labels[i]
        for i in np.flatnonzero(ended).tolist():
            self.episode[i], self.started = (self.started, self.started + 1) if self.started < self.total \
                else (-1, self.started)
        if not self._reset(ended):
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        fresh = np.flatnonzero(ended & (self.episode >= 0))
        self.high_in.start(fresh, self.agent.tables.rows(self.info), self.obs["target"])
        self.ep_steps[fresh], self.ep_return[fresh] = 0, 0.0
        self.start_min[fresh] = self.info["min_steps"][fresh]
        for i in fresh.tolist():
            self.paths[i], self.labels[i] = [int(self.info["pose_id"][i])], []
        return fresh, self._goals(fresh)


def run_episodes(agent: GRGSearchAgent, episodes: int, rng: np.random.Generator, *, learning: bool, epsilon,
                 tasks: list[dict] | None = None, seed: int = 0, desc: str | None = None,
                 subgoals: list | None = None, quiet: bool | None = None,
                 on_episodes: Callable[[int], None] | None = None) -> list[EpisodeRecord]:
    """The two-level loop of section 5.3.1 (`options.run_options`) on `agent.task`, N envs at a time.
    learning=True trains (GRG counts, high-level replay and updates) with the curriculum; else
    `tasks[k]` (house, target, start) gives episode k. `epsilon`: the high level's exploration, a float
    or a function of the episode index. Returns one record per episode (chapter 3's metrics apply: SR,
    SPL, ...); a list given as `subgoals` is filled with each episode's sub-goal per step (a category
    or "random")."""
    run = HouseEpisodes(agent, episodes, rng, learning, tasks, seed, subgoals)
    try:
        run_options(agent, run, rng, learning=learning, epsilon=epsilon, desc=desc, quiet=quiet,
                    on_episodes=on_episodes)
    finally:
        run.env.close()
    return run.records


@TorchThreads(1)
def train_grg_search(cfg: GRGSearchConfig, task: MultiSearchTask, low_cfg: ApproachConfig, low_net: nn.Module,
                     desc: str | None = None, low_inputs: ApproachTables | None = None, quiet: bool | None = None,
                     on_episodes: Callable[[GRGSearchAgent, int], None] | None = None
                     ) -> tuple[GRGSearchAgent, list[EpisodeRecord]]:
    """Train a hierarchical method on a task with the curriculum; returns the agent and its episodes.
    `quiet`: the progress bar (None: `budget.is_quiet()`); `on_episodes(agent, n)`, where given, is
    called whenever episodes end, n of them so far (a watch tests the agent there; `options.run_options`)."""
    rng = seed_everything(cfg.seed)
    agent = GRGSearchAgent(cfg, task, low_cfg, low_net, low_inputs=low_inputs)
    hook = None if on_episodes is None else (lambda n: on_episodes(agent, n))
    out = run_episodes(agent, cfg.episodes, rng, learning=True, seed=cfg.seed, desc=desc, quiet=quiet,
                       on_episodes=hook,
                       epsilon=lambda k: linear_epsilon(k, cfg.eps_start, cfg.eps_end, cfg.eps_episodes))
    return agent, out


@TorchThreads(1)
def evaluate_grg_search(agent: GRGSearchAgent, tasks: list[dict], seed: int, epsilon: float = 0.1,
                        subgoals: list | None = None) -> list[EpisodeRecord]:
    """Test an agent on fixed tasks (house, target, start) of its task, nothing learned (epsilon 0.1,
    the authors'); `subgoals`, a list, gets each episode's sub-goal per step (`run_episodes`)."""
    return run_episodes(agent, len(tasks), np.random.default_rng(seed), learning=False, epsilon=epsilon,
                        tasks=tasks, seed=seed, subgoals=subgoals)
