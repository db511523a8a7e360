"""Tables 5.1, 5.3 and 5.4: the goal grid world of section 5.4.1.

Every method trains on the 100 training maps with the 12 training goals and is tested on the
20 unseen maps: 100 fixed tasks (map, goal, start) per split (seen goals, unseen goals, all
goals), each run with the seeds 1, 5, 13, 45, 99; SR, SPL, AS and MS are means over seeds.
Trained models are cached per budget under `data/checkpoints/goalgrid/<budget>/` (they are
made by this module only, and retrained when their config changes), so the three tables share
the pre-trained low level, DQN and HRL-GRG.
"""
from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
from ..agents.baselines import OraclePolicy, RandomPolicy
from ..agents.common import load_checkpoint, save_checkpoint
from ..agents.dqn import DQNConfig, DQNPolicy, QNetwork, check_variant, train_dqn
from ..agents.hrl_grg import HierarchicalAgent, HierarchicalPolicy, HRLConfig, train_hierarchical
from ..evaluation import evaluate
from ..graphs.grg import GoalsRelationalGraph
from ..world.gridworld import NUM_GOALS, TEST_MAPS, TRAIN_GOALS, UNSEEN_GOALS, load_maps

SEEDS = (1, 5, 13, 45, 99)
SPLITS = {"seen": TRAIN_GOALS, "unseen": UNSEEN_GOALS, "overall": tuple(range(NUM_GOALS))}
CHECKPOINTS = Path(__file__).resolve().parents[2] / "data" / "checkpoints" / "goalgrid"
TEST_EPSILON = 0.1  # the authors' code tests with epsilon 0.1


@dataclass(frozen=True)
class Scale:
    """How much to train and test at a budget."""

    low_episodes: int
    flat_episodes: int
    hier_episodes: int
    tasks: int
    seeds: tuple[int, ...]


SCALES = {
    "smoke": Scale(low_episodes=40, flat_episodes=10, hier_episodes=10, tasks=4, seeds=(1,)),
    "lesson": Scale(low_episodes=1000, flat_episodes=300, hier_episodes=300, tasks=30, seeds=(1, 5)),
    "paper": Scale(low_episodes=5000, flat_episodes=3000, hier_episodes=3000, tasks=100, seeds=SEEDS),
}

METHOD_NAMES = {"dqn": "DQN", "dqn_onehot": "DQN_ONEHOT", "dqn_full": "DQN_FULL", "h-dqn": "H-DQN",
                "hrl-grg": "HRL-GRG", "-relation": "-relation", "-termination": "-termination",
                "-high-level": "-high-level"}


def make_env(maps: str, curriculum_episodes: int = 1000, max_steps: int = 100) -> gym.Env:
    import torch

    import vgpl_edu.envs  # noqa: F401 - registers the envs

    torch.set_num_threads(1)  # these networks are small: one thread is ~20x faster here than two

    return gym.make("vgpl/GoalGrid-v0", maps=maps, max_steps=max_steps, curriculum_episodes=curriculum_episodes)


def test_tasks(split: str, n: int, seed: int = 541) -> list[dict]:
    """n fixed tasks (map, goal, start) on the test maps for a split, the same for every method."""
    rng = np.random.default_rng(seed + list(SPLITS).index(split))
    maps, goals, tasks = load_maps(), SPLITS[split], []
    for _ in range(n):
        m = int(rng.choice(TEST_MAPS))
        g = int(rng.choice(goals))
        grid = maps[m]
        goal_cell = tuple(int(v) for v in grid.goals[g])
        dist = grid.distances_from(goal_cell)
        free = [tuple(int(v) for v in c) for c in grid.free_cells() if dist[c[0], c[1]] > 0]
        tasks.append({"map": m, "goal": g, "start": free[int(rng.integers(len(free)))]})
    return tasks


# ---------------------------------------------------------------- training with a cache
def _cached(name: str, budget: str, config: dict):
    path = CHECKPOINTS / budget / f"{name}.pt"
    meta = path.with_suffix(".json")
    if path.exists() and meta.exists():
        try:
            if json.loads(meta.read_text())["config"] == json.loads(json.dumps(config)):
                return load_checkpoint(path), path
        except (ValueError, KeyError, json.JSONDecodeError):
            pass
    return None, path


def low_level(budget: str) -> QNetwork:
    """The pre-trained low level: reach a goal that is visible (within the 7x7 window)."""
    s = SCALES[budget]
    # gamma 0.9 for the short low-level task: with 0.99 the action gaps (about 2% of Q) were
    # not resolved at our budget (greedy success 0.34 vs 0.76 with 0.9, 3,000 episodes)
    cfg = DQNConfig(variant="dqn", episodes=s.low_episodes, eps_episodes=s.low_episodes // 3, gamma=0.9,
                    update_every=2, seed=0)
    state, path = _cached("low_level", budget, asdict(cfg))
    net = QNetwork(2, 4)
    if state is not None:
        net.load_state_dict(state["net"])
        return net.eval()
    env, start = make_env("train", max_steps=20), time.perf_counter()
    net, curve = train_dqn(cfg, env, start_near_goal=3, desc="low level")
    save_checkpoint(path, {"net": net}, cfg, {"returns": curve, "train_seconds": time.perf_counter() - start})
    return net


def flat_dqn(variant: str, budget: str) -> QNetwork:
    """DQN / DQN_ONEHOT / DQN_FULL on the whole task, initialised from the low level."""
    s = SCALES[budget]
    cfg = DQNConfig(variant=variant, episodes=s.flat_episodes, eps_episodes=s.flat_episodes // 3,
                    curriculum_episodes=s.flat_episodes // 2, update_every=8, seed=0)
    channels, onehot = check_variant(variant)
    state, path = _cached(variant, budget, asdict(cfg))
    net = QNetwork(len(channels), 4, NUM_GOALS if onehot else 0)
    if state is not None:
        net.load_state_dict(state["net"])
        return net.eval()
    low = low_level(budget)
    env, start = make_env("train", curriculum_episodes=cfg.curriculum_episodes), time.perf_counter()
    net, curve = train_dqn(cfg, env, init_state=low.state_dict(), desc=METHOD_NAMES[variant])
    save_checkpoint(path, {"net": net}, cfg, {"returns": curve, "train_seconds": time.perf_counter() - start})
    return net


def checkpoint_name(key: str) -> str:
    """File name (without suffix) of a method's checkpoint: "dqn", "hrl-grg", "relation-ablation"..."""
    return key.lstrip("-") + ("-ablation" if key.startswith("-") else "")


def training_seconds(method: str, budget: str) -> float | None:
    """Training wall time recorded in a method's checkpoint (None for Oracle / Random or older files)."""
    key = {v: k for k, v in METHOD_NAMES.items()}.get(method)
    path = CHECKPOINTS / budget / f"{checkpoint_name(key)}.pt" if key else None
    if path is None or not path.exists():
        return None
    seconds = load_checkpoint(path).get("extra", {}).get("train_seconds")
    return None if seconds is None else round(float(seconds), 1)


def hierarchical(method: str, budget: str) -> HierarchicalAgent:
    """H-DQN, HRL-GRG or an ablation, on top of the shared pre-trained low level."""
    s = SCALES[budget]
    cfg = HRLConfig(method=method, episodes=s.hier_episodes, eps_episodes=s.hier_episodes // 3,
                    curriculum_episodes=s.hier_episodes // 2, update_every=4, seed=0)
    state, path = _cached(checkpoint_name(method), budget, asdict(cfg))
    low = low_level(budget)
    if state is not None:
        agent = HierarchicalAgent(cfg, low)
        if agent.high is not None:
            agent.high.load_state_dict(state["high"])
        agent.grg.load_state_dict(state["extra"]["grg"])
        return agent
    env, start = make_env("train", curriculum_episodes=cfg.curriculum_episodes), time.perf_counter()
    agent, curve = train_hierarchical(cfg, env, low, desc=METHOD_NAMES[method])
    nets = {"high": agent.high} if agent.high is not None else {}
    save_checkpoint(path, nets, cfg, {"returns": curve, "grg": agent.grg.state_dict(),
                                      "train_seconds": time.perf_counter() - start})
    return agent


# ---------------------------------------------------------------- evaluation
def policy_for(method: str, budget: str, env: gym.Env, seed: int):
    if method == "Oracle":
        return OraclePolicy(env, seed=seed)
    if method == "Random":
        return RandomPolicy(4, seed=seed)
    key = {v: k for k, v in METHOD_NAMES.items()}[method]
    if key in ("dqn", "dqn_onehot", "dqn_full"):
        return DQNPolicy(flat_dqn(key, budget), key, epsilon=TEST_EPSILON, seed=seed)
    agent = hierarchical(key, budget)
    agent.rng = np.random.default_rng(seed)
    return HierarchicalPolicy(agent, epsilon=TEST_EPSILON)


def evaluate_methods(methods: list[str], budget: str) -> list[dict]:
    """Rows (method, split, SR, SPL, AS, MS) averaged over the seeds."""
    s = SCALES[budget]
    env = make_env("test")
    rows = []
    for method in methods:
        for split in SPLITS:
            tasks = test_tasks(split, s.tasks)
            per_seed = []
            for seed in s.seeds:
                policy = policy_for(method, budget, env, seed)
                r = evaluate(policy, env, episodes=len(tasks), seed=seed, tasks=tasks, method=method, progress=False)
                per_seed.append(r.summary())
            row = {"method": method, "split": split}
            for k in ("SR", "SPL", "AS", "MS"):
                vals = [p[k] for p in per_seed if p[k] == p[k]]
                row[k] = round(float(np.mean(vals)), 4) if vals else None
            row["SR_per_seed"] = [round(float(p["SR"]), 4) for p in per_seed]
            rows.append(row)
    env.close()
    return rows


def chain_fraction(grg: GoalsRelationalGraph) -> float:
    """Share of goals whose strongest outgoing GRG edge points to a neighbour in its own chain."""
    strongest = grg.strongest_edges()
    hits = []
    for i in range(NUM_GOALS):
        if i in strongest:
            chain = range(0, 8) if i < 8 else range(8, 16)
            hits.append(strongest[i] in {i - 1, i + 1} and strongest[i] in chain)
    return float(np.mean(hits)) if hits else 0.0


@dataclass(frozen=True)
class GridTable:
    """One of the chapter's tables: its methods and the dissertation's rows."""

    NAME: str
    DESCRIPTION: str
    methods: tuple[str, ...]
    DISSERTATION: tuple

    def run(self, budget: str) -> tuple[list[dict], list[int]]:
        rows = evaluate_methods(list(self.methods), budget)
        for r in rows:  # training happened in this run or an earlier one; its checkpoint says how long
            r["train_seconds"] = training_seconds(r["method"], budget)
        if "HRL-GRG" in self.methods:
            frac = chain_fraction(hierarchical("hrl-grg", budget).grg)
            for r in rows:
                if r["method"] == "HRL-GRG":
                    r["grg_chain_fraction"] = round(frac, 4)
        return rows, list(SCALES[budget].seeds)


def _diss(method, values):
    """Dissertation rows from (SR, SPL, AS, MS) per split."""
    return [{"method": method, "split": split, **dict(zip(("SR", "SPL", "AS", "MS"), v))}
            for split, v in zip(SPLITS, values)]


TABLE_5_1 = GridTable(
    "table5.1", "DQN vs DQN_ONEHOT vs DQN_FULL on unseen grid maps (SR, SPL)", ("DQN", "DQN_ONEHOT", "DQN_FULL"),
    tuple(_diss("DQN", [(0.20, 0.13, None, None), (0.20, 0.15, None, None), (0.32, 0.23, None, None)])
          + _diss("DQN_ONEHOT", [(0.03, 0.00, None, None), (0.05, 0.02, None, None), (0.03, 0.01, None, None)])
          + _diss("DQN_FULL", [(0.01, 0.00, None, None), (0.05, 0.03, None, None), (0.05, 0.03, None, None)])))

TABLE_5_3 = GridTable(
    "table5.3", "Oracle, Random, DQN, H-DQN, HRL-GRG on unseen grid maps (SR, SPL, AS / MS)",
    ("Oracle", "Random", "DQN", "H-DQN", "HRL-GRG"),
    tuple(_diss("Oracle", [(1.00, 1.00, 11.81, 11.81), (1.00, 1.00, 11.28, 11.28), (1.00, 1.00, 10.38, 10.38)])
          + _diss("Random", [(0.16, 0.03, 42.15, 5.47), (0.15, 0.04, 42.38, 4.81), (0.18, 0.05, 36.62, 4.69)])
          + _diss("DQN", [(0.20, 0.13, 20.28, 5.47), (0.20, 0.15, 11.90, 4.10), (0.32, 0.23, 16.23, 5.71)])
          + _diss("H-DQN", [(0.43, 0.28, 20.25, 7.95), (0.19, 0.08, 26.09, 6.38), (0.45, 0.26, 20.84, 7.16)])
          + _diss("HRL-GRG", [(0.57, 0.33, 28.71, 9.03), (0.70, 0.45, 24.19, 8.73), (0.74, 0.46, 24.02, 8.65)])))

TABLE_5_4 = GridTable(
    "table5.4", "HRL-GRG ablations on unseen grid maps (SR, SPL, AS / MS)",
    ("HRL-GRG", "-relation", "-termination", "-high-level"),
    tuple(_diss("HRL-GRG", [(0.57, 0.33, 28.71, 9.03), (0.70, 0.45, 24.19, 8.73), (0.74, 0.46, 24.02, 8.65)])
          + _diss("-relation", [(0.26, 0.10, 33.20, 6.16), (0.35, 0.14, 31.93, 6.84), (0.40, 0.18, 29.39, 6.14)])
          + _diss("-termination", [(0.55, 0.27, 31.36, 8.81), (0.58, 0.32, 27.91, 8.11), (0.64, 0.37, 25.56, 7.88)])
          + _diss("-high-level", [(0.56, 0.31, 29.97, 9.03), (0.65, 0.42, 23.63, 8.65), (0.66, 0.41, 22.86, 7.86)])))
