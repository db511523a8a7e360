"""HRL-GRG (section 5.3) for robotic object search (section 5.4.2), and HRL (H-DQN with the
actor-critic low level), on chapter 3's search task over one or several houses.

The same pieces as the grid world's `agents.hrl_grg`, on object sub-goals:

- **nodes**: the catalog's K categories (every category a possible goal, in every house) plus
  RANDOM (node K), so that a GRG and a high level learned in some houses apply in others; the GRG
  is `graphs.grg.GoalsRelationalGraph(K + 1, N_max^l, gamma)`, the grid world's module;
- **candidates** at a pose: the categories in view that have a goal pose in the house (chapter 3's
  sub-goals) plus RANDOM;
- **high level** (Double DQN over options): `hrl-grg` and its ablations score each candidate from
  its segmentation channel (4 frames) multiplied by C(tau*(sg, g)), and depth (chapter 3's
  `LowLevelNet` with one output; RANDOM's channel is all ones); `h-dqn` (HRL) is chapter 3's
  `HighLevelNet`, one Q per node from every channel and the target's one-hot;
- **low level**: a frozen actor-critic approach policy, chapter 4's GAPLE network trained to
  approach a visible object (`gaple.train_approach`), on the sub-goal's attention mask and depth
  with 8 frames; random under RANDOM;
- an option ends when its sub-goal is reached (one of the category's goal poses, chapter 3's
  intrinsic test), after `max_low_steps`, with termination when a goal on the plan tau*(sg, g)
  after sg appears (not in view when the option began), or when the episode ends;
- training starts episode k near its goal (section 5.4.1's curriculum: among the nearest
  (k + 10) / `curriculum_episodes` of the start poses).

The methods are flags of `GRGSearchConfig.method`, as in Table 5.4: "h-dqn", "hrl-grg",
"-relation", "-termination", "-high-level".
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ..budget import progress
from ..envs.records import EpisodeRecord
from ..graphs.grg import GoalsRelationalGraph
from ..utils import TorchThreads, seed_everything
from ..world.catalog import CATEGORY_NAMES
from .common import Learner, ReplayBuffer, double_dqn_targets, linear_epsilon
from .gaple import NUM_ACTIONS, ApproachConfig, ApproachInputs, ApproachTables, HouseViews
from .hiem import HighLevelNet, LowLevelNet
from .hrl_grg import METHODS, HRLConfig
from .search import HISTORY, MultiSearchTask, SearchInputs

NONE = -1  # no option running: the high level chooses at the next step


@dataclass
class GRGSearchConfig:
    """A hierarchical method of Tables 5.5 / 5.6 and its hyperparameters (Table 5.7 where it gives them)."""

    method: str = "hrl-grg"
    """one of METHODS"""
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
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(map(repr, METHODS))}; got {self.method!r}")
        for name in ("episodes", "num_envs", "max_low_steps", "curriculum_episodes", "batch_size", "replay_size",
                     "target_update", "eps_episodes"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be a positive int; got {getattr(self, name)!r}")
        if not 0 < self.gamma <= 1:
            raise ValueError(f"gamma must lie in (0, 1]; got {self.gamma}")

    @property
    def flags(self) -> HRLConfig:
        """What the method uses (`use_relation`, `use_termination`, `uses_grg`): the grid world's flags of
        the same method name (Table 5.4)."""
        return HRLConfig(method=self.method)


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


def build_high(cfg: GRGSearchConfig, task: MultiSearchTask) -> torch.nn.Module | None:
    """The method's high-level network (None for -high-level, which plans on the GRG alone)."""
    if cfg.method == "-high-level":
        return None
    K = len(CATEGORY_NAMES)
    if cfg.method == "h-dqn":
        return HighLevelNet(K, task.target_dim, K + 1, size=task.size)
    return LowLevelNet(1, size=task.size)  # Q_h(s, sg (.) C(tau*(sg, g))): one value per candidate


def _argmax_random(scores: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    best = scores == scores.max(axis=1, keepdims=True)
    return np.argmax(rng.random(scores.shape) * best, axis=1)


class GRGSearchAgent:
    """High level + frozen approach low level + the GRG, on one task's tables."""

    def __init__(self, cfg: GRGSearchConfig, task: MultiSearchTask, low_cfg: ApproachConfig, low_net: torch.nn.Module,
                 grg: GoalsRelationalGraph | None = None, high: torch.nn.Module | None = None,
                 low_inputs: ApproachTables | None = None) -> None:
        """`low_inputs`: the low level's `low_tables(task, low_cfg)`, if already built (they take a while)."""
        self.cfg, self.task, self.low_cfg = cfg, task, low_cfg
        self.tables, self.nodes = task.tables, NodeTables(task)
        K = len(self.nodes.categories)
        self.K, self.size = K, task.size
        self.low_tables = low_inputs if low_inputs is not None else low_tables(task, low_cfg)
        self.low = low_net.eval()
        for p in self.low.parameters():
            p.requires_grad_(False)
        self.grg = grg if grg is not None else GoalsRelationalGraph(K + 1, cfg.max_low_steps, cfg.gamma)
        if self.grg.num_goals != K + 1:
            raise ValueError(f"the GRG has {self.grg.num_goals} nodes; this task's categories need {K + 1}")
        self.high = high if high is not None else build_high(cfg, task)
        self.learner = Learner(self.high, cfg.lr, "adam", target_update=cfg.target_update) if self.high else None
        rows = ((HISTORY,), np.int64)
        self.replay = ReplayBuffer(cfg.replay_size, {
            "poses": rows, "target": ((task.target_dim,), np.float32), "subgoal": ((), np.int64),
            "weight": ((K + 1,), np.float32), "reward": ((), np.float32), "discount": ((), np.float32),
            "done": ((), np.float32), "poses2": rows, "mask2": ((K + 1,), bool)}) if self.high else None
        self._plans: dict[tuple[int, int], np.ndarray] = {}
        self._plans_counts = -1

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

    def q_values(self, net, poses: np.ndarray, target: torch.Tensor, weight: torch.Tensor, mask: torch.Tensor):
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
        return out.index_put((b, c), net(x, depth[b]).squeeze(1))

    def choose(self, poses: np.ndarray, target: np.ndarray, goal: np.ndarray, weight: np.ndarray,
               epsilon: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """A sub-goal node for each of k envs: greedy in Q_h (-high-level: in C), else explore."""
        mask = self.nodes.candidates[poses[:, -1]]
        if self.high is None:
            scores = np.where(mask, weight, -np.inf)
        else:
            with torch.inference_mode():
                scores = self.q_values(self.high, poses, torch.from_numpy(target), torch.from_numpy(weight),
                                       torch.from_numpy(mask)).numpy()
        choice = _argmax_random(scores, rng)
        explore = rng.random(len(poses)) < epsilon
        if explore.any():
            scale = 1.0 / self.cfg.softmax_temperature if self.cfg.flags.use_relation else 0.0  # uniform without C
            logits = np.where(mask, weight * scale, -np.inf)
            choice = np.where(explore, np.argmax(logits + rng.gumbel(size=logits.shape), axis=1), choice)
        return choice

    def relations(self, goal: np.ndarray) -> np.ndarray:
        """(n, K + 1) C(tau*(sg, g)) of every node sg for each goal node g (1 without the relation)."""
        if self.cfg.flags.uses_grg and self.cfg.flags.use_relation:
            return self.grg.relations()[:, goal].T.astype(np.float32)
        return np.ones((len(goal), self.K + 1), np.float32)

    def plan_mask(self, subgoal: int, goal: int) -> np.ndarray:
        """(K,) bool: the categories on tau*(sg, g) after sg (none where C(tau*) = 0)."""
        counts = int(self.grg.counts.sum())
        if counts != self._plans_counts:
            self._plans, self._plans_counts = {}, counts
        mask = self._plans.get((subgoal, goal))
        if mask is None:
            mask = self._plans[subgoal, goal] = np.zeros(self.K, bool)
            path, value = self.grg.plan(subgoal, goal)
            if value > 0:
                mask[[v for v in path[1:] if v < self.K]] = True
        return mask

    def update(self, rng: np.random.Generator) -> float:
        """One Double-DQN step (Eq. 5.2 over options): y = R + gamma^N_t (1 - done) Q'(s', argmax Q(s', .))."""
        b = self.replay.take(self.replay.sample_indices(self.cfg.batch_size, rng))
        poses, poses2, sg = b["poses"].numpy(), b["poses2"].numpy(), b["subgoal"]
        chosen = torch.nn.functional.one_hot(sg, self.K + 1).bool()
        q_taken = self.q_values(self.high, poses, b["target"], b["weight"], chosen).gather(1, sg[:, None]).squeeze(1)
        with torch.no_grad():
            online = self.q_values(self.high, poses2, b["target"], b["weight"], b["mask2"])
            target = self.q_values(self.learner.q_target, poses2, b["target"], b["weight"], b["mask2"])
        return self.learner.step(q_taken, double_dqn_targets(b["reward"], b["discount"], b["done"], online, target))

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


def _curriculum_start(task: MultiSearchTask, house: int, target: str, fraction: float, rng) -> int:
    """A start among the `fraction` of the target's random starts nearest to its goal (at least one)."""
    ctx = task.tasks[house].context
    starts = ctx.start_poses(target, "random")
    nearest = starts[np.argsort(ctx.goals(target)[2][starts], kind="stable")]
    return int(nearest[rng.integers(max(int(len(nearest) * min(fraction, 1.0)), 1))])


def run_episodes(agent: GRGSearchAgent, episodes: int, rng: np.random.Generator, *, learning: bool, epsilon,
                 tasks: list[dict] | None = None, seed: int = 0, desc: str | None = None,
                 subgoals: list | None = None) -> list[EpisodeRecord]:
    """The two-level loop of section 5.3.1 on `agent.task`, N envs at a time. learning=True trains (GRG
    counts, high-level replay and updates) with the curriculum; else `tasks[k]` (house, target,
    start) gives episode k. `epsilon`: the high level's exploration, a float or a function of the
    episode index. Returns one record per episode (chapter 3's metrics apply: SR, SPL, ...); a list
    given as `subgoals` is filled with each episode's sub-goal per step (a category or "random")."""
    cfg, task, K = agent.cfg, agent.task, agent.K
    flags = cfg.flags
    n = min(cfg.num_envs, episodes)
    env = task.env(n)
    pairs = [(h, c) for h, t in enumerate(task.tasks) for c in t.targets]

    def options_of(k: int) -> dict:
        if tasks is not None:
            return tasks[k]
        h, c = pairs[int(rng.integers(len(pairs)))]
        fraction = (k + 10) / cfg.curriculum_episodes
        return {"house": h, "target": c, "start": _curriculum_start(task, h, c, fraction, rng)}

    episode = np.arange(n)
    started = n

    def reset(mask: np.ndarray, seed_=None) -> bool:
        """Begin the episodes of the envs in `mask` that have one left (False: none had)."""
        nonlocal obs, info
        chosen = {int(i): options_of(int(episode[i])) for i in np.flatnonzero(mask) if episode[i] >= 0}
        if not chosen:
            return False
        fill = next(iter(chosen.values()))  # any valid values for the envs not reset
        opts = {key: [chosen.get(i, fill)[key] for i in range(n)] for key in ("house", "target", "start")}
        obs, info = env.reset(seed=seed_, options={**opts, "reset_mask": mask & (episode >= 0)})
        return True

    obs, info = {}, {}
    reset(np.ones(n, bool), seed)
    high_in = SearchInputs(n, agent.tables)
    high_in.start(np.arange(n), agent.tables.rows(info), obs["target"])
    low_in = ApproachInputs(n, agent.low_tables)
    generator = torch.Generator().manual_seed(int(rng.integers(2**31)))
    subgoal, steps_opt = np.full(n, NONE), np.zeros(n, np.int64)
    opt_reward, first_seen = np.zeros(n), np.zeros((n, K + 1), np.int64)
    better, planned = np.zeros((n, K), bool), {}
    goal = np.array([agent.nodes.node(t) for t in info["target"]])
    weight = agent.relations(goal)
    start_poses, start_target = high_in.state()["poses"].copy(), obs["target"].copy()
    start_min, ep_steps, paths = info["min_steps"].copy(), np.zeros(n, np.int64), [[int(p)] for p in info["pose_id"]]
    ep_return = np.zeros(n)
    labels = [[] for _ in range(n)]  # the sub-goal of each step (subgoals=[...])
    if subgoals is not None:
        subgoals[:] = [None] * episodes
    records: list[EpisodeRecord | None] = [None] * episodes
    bar = progress(None, total=episodes, desc=desc or cfg.method, unit="ep", **({} if learning else {"disable": True}))
    while (episode >= 0).any():
        live = episode >= 0
        # 1. the high level proposes a sub-goal wherever no option runs
        choose = np.flatnonzero(live & (subgoal == NONE))
        if choose.size:
            state = high_in.state()
            eps = epsilon(episode[choose]) if callable(epsilon) else np.full(choose.size, float(epsilon))
            sg = agent.choose(state["poses"][choose], state["target"][choose], goal[choose], weight[choose], eps, rng)
            subgoal[choose], steps_opt[choose], opt_reward[choose], first_seen[choose] = sg, 0, 0.0, 0
            start_poses[choose], start_target[choose] = state["poses"][choose], state["target"][choose]
            real = choose[sg < K]
            if real.size:
                low_in.start({"house": info["house"], "pose_id": info["pose_id"],
                              "target": np.array([agent.nodes.categories[s] if s < K else "" for s in subgoal])}, real)
            if flags.uses_grg and flags.use_termination:
                now = agent.nodes.visible[agent.tables.rows(info)[choose]]
                for j, (i, s) in enumerate(zip(choose.tolist(), sg.tolist())):
                    key = (i, s, int(episode[i]))
                    if key not in planned:
                        planned[key] = agent.plan_mask(s, int(goal[i]))
                    better[i] = planned[key] & ~now[j]
        # 2. the low level acts in every env; the envs step
        if subgoals is not None:
            for i in np.flatnonzero(live).tolist():
                labels[i].append(agent.nodes.categories[subgoal[i]] if subgoal[i] < K else "random")
        actions = agent.low_actions(low_in, subgoal, rng, generator)
        obs, reward, terminated, truncated, info = env.step(actions)
        ended = terminated | truncated
        nxt = high_in.step(obs, info)
        last = info["final_info"] if ended.any() else info  # an ended episode's last step
        now = {k: np.where(ended, last[k], info[k]) for k in ("house", "pose_id", "target")}
        rows_now = agent.tables.rows(now)
        low_in.push(now)
        ep_steps += live
        ep_return += np.where(live, reward, 0.0)
        for i in np.flatnonzero(live).tolist():
            paths[i].append(int(now["pose_id"][i]))
        # 3. the options' N_t, discounted reward and the categories that first appeared
        steps_opt += 1
        opt_reward += cfg.gamma ** (steps_opt - 1) * reward
        seen = agent.nodes.visible[rows_now]
        first_seen[:, :K] = np.where((first_seen[:, :K] == 0) & seen, steps_opt[:, None], first_seen[:, :K])
        # 4. which options end: sub-goal reached, N_max^l steps, a goal on the plan appeared, episode over
        reached = (subgoal >= 0) & (subgoal < K) & agent.nodes.reached[rows_now, np.clip(subgoal, 0, K - 1)]
        on_plan = (seen & better).any(axis=1) if flags.uses_grg and flags.use_termination else np.zeros(n, bool)
        over = live & (reached | on_plan | (steps_opt >= cfg.max_low_steps) | ended)
        if over.any():
            idx = np.flatnonzero(over)
            if learning and flags.uses_grg:
                agent.grg.record_many(subgoal[idx], np.minimum(first_seen[idx], cfg.max_low_steps))
            if learning and agent.high is not None:
                agent.replay.add_batch(poses=start_poses[idx], target=start_target[idx], subgoal=subgoal[idx],
                                       weight=weight[idx], reward=opt_reward[idx], discount=cfg.gamma ** steps_opt[idx],
                                       done=terminated[idx].astype(np.float32), poses2=nxt["poses"][idx],
                                       mask2=agent.nodes.candidates[nxt["poses"][idx, -1]])
                if len(agent.replay) >= cfg.learning_starts:
                    for _ in range(idx.size):
                        agent.update(rng)
            subgoal[idx] = NONE
        # 5. ended episodes: their records, then the next episodes begin
        if ended.any():
            done = np.flatnonzero(ended & live)
            for i in done.tolist():
                k = int(episode[i])
                records[k] = EpisodeRecord(episode=k, seed=seed + k, target=str(now["target"][i]),
                                           success=bool(terminated[i]), steps=int(ep_steps[i]),
                                           min_steps=int(start_min[i]), total_reward=float(ep_return[i]),
                                           discounted_reward=cfg.gamma ** int(ep_steps[i]) if terminated[i] else 0.0,
                                           path=paths[i], house=int(now["house"][i]))
                if subgoals is not None:
                    subgoals[k] = labels[i]
            bar.update(done.size)
            for i in np.flatnonzero(ended).tolist():
                episode[i], started = (started, started + 1) if started < episodes else (-1, started)
            if not reset(ended):
                continue
            fresh = np.flatnonzero(ended & (episode >= 0))
            high_in.start(fresh, agent.tables.rows(info), obs["target"])
            goal[fresh] = [agent.nodes.node(t) for t in info["target"][fresh]]
            weight[fresh] = agent.relations(goal[fresh])
            subgoal[fresh], ep_steps[fresh], ep_return[fresh] = NONE, 0, 0.0
            start_min[fresh] = info["min_steps"][fresh]
            for i in fresh.tolist():
                paths[i], labels[i] = [int(info["pose_id"][i])], []
    bar.close()
    env.close()
    return records


@TorchThreads(1)
def train_grg_search(cfg: GRGSearchConfig, task: MultiSearchTask, low_cfg: ApproachConfig, low_net: torch.nn.Module,
                     desc: str | None = None, low_inputs: ApproachTables | None = None
                     ) -> tuple[GRGSearchAgent, list[EpisodeRecord]]:
    """Train a hierarchical method on a task with the curriculum; returns the agent and its episodes."""
    rng = seed_everything(cfg.seed)
    agent = GRGSearchAgent(cfg, task, low_cfg, low_net, low_inputs=low_inputs)
    out = run_episodes(agent, cfg.episodes, rng, learning=True, seed=cfg.seed, desc=desc,
                       epsilon=lambda k: linear_epsilon(k, cfg.eps_start, cfg.eps_end, cfg.eps_episodes))
    return agent, out


@TorchThreads(1)
def evaluate_grg_search(agent: GRGSearchAgent, tasks: list[dict], seed: int, epsilon: float = 0.1,
                        subgoals: list | None = None) -> list[EpisodeRecord]:
    """Test an agent on fixed tasks (house, target, start) of its task, nothing learned (epsilon 0.1,
    the authors'); `subgoals`, a list, gets each episode's sub-goal per step (`run_episodes`)."""
    return run_episodes(agent, len(tasks), np.random.default_rng(seed), learning=False, epsilon=epsilon,
                        tasks=tasks, seed=seed, subgoals=subgoals)

