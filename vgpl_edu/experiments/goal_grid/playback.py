"""Episodes to watch (notebooks 04 and 06): recorded test episodes as playback records, and the
trainers' speed for `python -m vgpl_edu bench`-style measurements (`training_throughput`)."""
from __future__ import annotations

import time

import numpy as np

from ...agents import dqn
from ...agents.dqn import DQNConfig, train_dqn
from ...agents.hrl_grg import HRLConfig, train_hierarchical
from ...agents.nets import QNetwork
from ...envs.goal_grid import NUM_ACTIONS
from ...evaluation import EpisodeRecord, representative_episode
from ...playback import StepRecord, goal_name, grid_records
from ...utils import TorchThreads
from ...world.gridworld import GRID_SIZE
from .tables import evaluate_method
from .tasks import METHOD_KEYS, METHOD_NAMES, first_seed


def trace_spl(trace: dict) -> float:
    """A recorded test episode's SPL term: S * l / max(l, p) (l the shortest path, p the steps taken)."""
    return trace["min_steps"] / max(trace["min_steps"], trace["steps"]) if trace["success"] else 0.0


def pick_episode(traces: list[dict], rule: str = "typical success", label: str = "test episodes") -> tuple[int, str]:
    """The episode a notebook shows of recorded test episodes (`evaluate_hierarchical(..., records=True)`'s
    traces, in test order), by `evaluation.representative_episode`'s rule, and the rule's text; a rule
    that needs a success where there is none falls back to the typical failure, and says so."""
    success = [bool(t["success"]) for t in traces]
    if rule != "typical failure" and not any(success):
        k, text = representative_episode(success, [0.0] * len(traces), "typical failure", label)
        return k, f"no success among the {len(traces)} {label}, so the {text}"
    return representative_episode(success, [trace_spl(t) for t in traces], rule, label)


def trace_steps(trace: dict, max_steps: int | None = None) -> list[StepRecord]:
    """A recorded hierarchical test episode (a trace of `evaluate_hierarchical(..., records=True)`)
    as playback records (`vgpl_edu.playback.grid_records`), the first `max_steps` actions: at step
    t >= 1 the sub-goal whose option chose the action that led there and that option's plan
    tau*(sg, g) over the GRG; at t = 0 the first option's (proposed at the start). A method without
    a GRG (H-DQN) has no plan. Names as `goal_name`."""
    cells = [int(r) * GRID_SIZE + int(c) for r, c in trace["cells"]]
    options = trace["options"]
    if len(trace["subgoals"]) != len(cells) - 1:
        raise ValueError(f"a trace holds one sub-goal per action: {len(trace['subgoals'])} for {len(cells) - 1} actions")
    owner = [0] * len(cells)  # the option that chose the action of step t (the first at t = 0)
    for k, o in enumerate(options):
        last = o.get("last", len(cells) - 1)  # an option still running when the episode ended
        for t in range(o["first"] + 1, last + 1):
            owner[t] = k

    def plan(k: int) -> tuple[str, ...] | None:
        o = options[k]
        return None if np.isnan(o["plan_value"]) else tuple(goal_name(v) for v in o["plan"])

    subgoals = [goal_name(options[0]["subgoal"]) if options else None] + [goal_name(g) for g in trace["subgoals"]]
    grg_paths = [plan(owner[t]) if options else None for t in range(len(cells))]
    n = len(cells) if max_steps is None else max_steps + 1
    return grid_records(trace["map"], trace["goal"], cells[:n], subgoals=subgoals[:n], grg_paths=grg_paths[:n])


def flat_episode(method: str, budget: str, task: dict, seed: int | None = None) -> EpisodeRecord:
    """A flat method (Oracle, Random, DQN, DQN_ONEHOT, DQN_FULL) on one task (map, goal, start),
    tested as `evaluate_method` tests it (its model of training seed `seed`, the budget's first by
    default, epsilon 0.1): the episode's record, its cells (`path`, row * 16 + col) included."""
    if method not in ("Oracle", "Random") and METHOD_KEYS.get(method) not in dqn.VARIANTS:
        raise ValueError(f"method must be Oracle, Random or a flat DQN ({', '.join(METHOD_NAMES[v] for v in dqn.VARIANTS)}); "
                         f"got {method!r}")
    task = {"map": int(task["map"]), "goal": int(task["goal"]), "start": tuple(int(v) for v in task["start"])}
    return evaluate_method(method, budget, [task], first_seed(budget, seed)).records[0]


def flat_steps(record: EpisodeRecord, task: dict, max_steps: int | None = None) -> list[StepRecord]:
    """A flat method's episode (`flat_episode`) on its task as playback records, the first
    `max_steps` actions."""
    path = record.path if max_steps is None else record.path[:max_steps + 1]
    start = int(task["start"][0]) * GRID_SIZE + int(task["start"][1])
    if path[:1] != [start]:
        raise ValueError(f"the record's path starts at cell {path[:1]}, the task at {start}: not this task's episode")
    return grid_records(task["map"], task["goal"], path)


# ---------------------------------------------------------------- speed
def training_throughput(kind: str, episodes: int | None = None, num_envs: int = 64) -> dict:
    """Env steps per second of one training run.

    kind: "hrl-grg" or "h-dqn" (the hierarchical trainer on an untrained low level, the high
    level's updates every 4 options) or "dqn" (the flat trainer, updates every 8 env steps);
    the settings of the measurement of the previous engine (150 episodes, 100 for "dqn", the
    curriculum over half of them). Returns {"kind", "num_envs", "episodes", "env_steps",
    "updates", "seconds", "steps_per_s"}.
    """
    import torch

    episodes = episodes or (100 if kind == "dqn" else 150)
    with TorchThreads(1):
        torch.optim.Adam(QNetwork(2, 1).parameters())  # torch's optimiser module loads on first use: not timed
        torch.manual_seed(0)
        low = QNetwork(2, NUM_ACTIONS)
        start = time.perf_counter()
        if kind in ("hrl-grg", "h-dqn"):
            cfg = HRLConfig(method=kind, episodes=episodes, eps_episodes=episodes // 3,
                            curriculum_episodes=episodes // 2, update_every=4, seed=0, num_envs=num_envs)
            agent, run = train_hierarchical(cfg, low, desc=kind)
            updates = agent.learner.updates
        elif kind == "dqn":
            cfg = DQNConfig(variant="dqn", episodes=episodes, eps_episodes=episodes // 3,
                            curriculum_episodes=episodes // 2, update_every=8, seed=0, num_envs=num_envs)
            _, run = train_dqn(cfg, desc=kind)
            updates = None
        else:
            raise ValueError(f"kind must be one of 'hrl-grg', 'h-dqn', 'dqn'; got {kind!r}")
        seconds = time.perf_counter() - start
    steps = int(run.steps.sum())
    return {"kind": kind, "num_envs": num_envs, "episodes": episodes, "env_steps": steps, "updates": updates,
            "seconds": round(seconds, 3), "steps_per_s": steps / seconds}
