"""Tables 5.1, 5.3 and 5.4: the goal grid world of section 5.4.1.

Every learned method trains once per training seed (the dissertation's 1, 5, 13, 45, 99 at
`paper`) on the 100 training maps with the 12 training goals, and is tested on the 20 unseen
maps: fixed tasks (map, goal, start) per split (seen goals, unseen goals, all goals), the same
for every method and seed. A row's SR, SPL, AS and MS are means over the training seeds, with a
95% bootstrap interval over the seeds (`SR_ci`, ...) and the per-seed values (`SR_seeds`, ...);
Oracle and Random, which do not train, are run with the same seeds for their random streams.
Trained models live in the package's model cache (`vgpl_edu.utils.checkpoint.ModelCache`)
under `data/checkpoints/goalgrid/<budget>/`, keyed by their config (with the low level's, for
the models built on it) and by the source of the code that trains them, so the three tables
share the pre-trained low level, DQN and HRL-GRG, and a code change retrains. The `lesson` and
`paper` models are shipped in `data/models/goalgrid/<budget>/` and used first where they match
(`reproduce --models auto | shipped | train`).
"""
from __future__ import annotations

import dataclasses
import functools
import time
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import gymnasium as gym
import numpy as np

from ..agents import common, dqn, hrl_grg  # noqa: F401 - hrl_grg: the module the tables train (tests reach it as goal_grid.hrl_grg)
from ..agents.baselines import OraclePolicy, RandomPolicy
from ..agents.dqn import DQNConfig, DQNPolicy, QNetwork, check_variant, train_dqn
from ..agents.hrl_grg import HierarchicalAgent, HRLConfig, evaluate_hierarchical, train_hierarchical
from ..budget import Scale
from ..envs.goal_grid import NUM_ACTIONS
from ..evaluation import EpisodeRecord, EvaluationResult, evaluate
from ..graphs.grg import GoalsRelationalGraph
from ..utils import TorchThreads
from ..utils.checkpoint import SHIPPED_DIR, CacheEntry, ModelCache
from ..utils.validity import Family
from ..utils.executor import run_jobs
from ..utils.seeding import DISSERTATION_SEEDS
from ..utils.stats import DOES_NOT_HOLD, HOLDS, NOT_SEPARATED, bootstrap_ci, seed_fields, verdict
from ..playback import StepRecord, goal_name, grid_records
from ..world.gridworld import GRID_SIZE, NUM_GOALS, TEST_MAPS, TRAIN_GOALS, UNSEEN_GOALS, load_maps
from . import training_seeds

SEEDS = DISSERTATION_SEEDS  # the dissertation's training seeds (chapter 5 names them)
SPLITS = {"seen": TRAIN_GOALS, "unseen": UNSEEN_GOALS, "overall": tuple(range(NUM_GOALS))}
CHECKPOINTS = Path(__file__).resolve().parents[2] / "data" / "checkpoints" / "goalgrid"
SHIPPED = SHIPPED_DIR / "goalgrid"  # the committed models of the three tables (`reproduce ... --ship`)
TEST_EPSILON = 0.1  # the authors' code tests with epsilon 0.1
METRICS = ("SR", "SPL", "AS", "MS")
OPTION_KEYS = ("subgoal_reached", "ended_by_cap", "ended_early")  # hierarchical rows: why the options ended


@dataclass(frozen=True)
class GridScale(Scale):
    """How much chapter 5 trains and tests at a budget."""

    low_episodes: int
    """episodes of the low level's pre-training (reach a goal in view)"""
    flat_episodes: int
    """training episodes of each flat DQN"""
    hier_episodes: int
    """training episodes of each hierarchical method"""
    tasks: int
    """fixed test tasks per split (the dissertation: 100)"""
    train_seeds: tuple[int, ...]
    """training seeds: one model per (method, seed), its low level included (the dissertation: 1, 5, 13, 45, 99)"""
    num_envs: int
    """training episodes stepped together (one vector env)"""
    schedule_episodes: int | None = None
    """episodes of the epsilon anneal and of the curriculum (the dissertation: 10,000); None: a third
    and a half of each training"""

    BUDGETS = {
        "smoke": {"low_episodes": 40, "flat_episodes": 10, "hier_episodes": 10, "tasks": 4, "train_seeds": (1,),
                  "num_envs": 8},
        "lesson": {"low_episodes": 1000, "flat_episodes": 300, "hier_episodes": 300, "tasks": 30, "train_seeds": (1, 5),
                   "num_envs": 64},
        # five seeds of every model in about an hour for the three tables on 2 cores (the limit: 90 min):
        # at 1000 episodes per model, the 45 trainings took 2,835 s on one core each (about 24 min on
        # two) and the tests of 500 tasks per split about 10 min, so 2000 episodes take about an hour;
        # 500 tasks per split, so that the seeds, not the task draw, make the interval
        "paper": {"low_episodes": 2000, "flat_episodes": 2000, "hier_episodes": 2000, "tasks": 500, "train_seeds": SEEDS,
                  "num_envs": 64},
        # the dissertation's sizes (Table 5.2): 100,000 episodes per model, epsilon annealed and the
        # curriculum over the first 10,000; for a cluster (README: the estimated core-hours)
        "full": {"low_episodes": 100_000, "flat_episodes": 100_000, "hier_episodes": 100_000, "tasks": 500,
                 "train_seeds": SEEDS, "num_envs": 64, "schedule_episodes": 10_000},
    }


METHOD_NAMES = {"dqn": "DQN", "dqn_onehot": "DQN_ONEHOT", "dqn_full": "DQN_FULL", "h-dqn": "H-DQN",
                "hrl-grg": "HRL-GRG", "-relation": "-relation", "-termination": "-termination",
                "-high-level": "-high-level"}
METHOD_KEYS = {v: k for k, v in METHOD_NAMES.items()}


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


test_tasks.__test__ = False  # a task list, not a pytest test


# ---------------------------------------------------------------- the runs and their configs
def low_level_config(scale: GridScale, seed: int) -> DQNConfig:
    """The low level's pre-training: reach a goal in view, from at most 3 cells away, 20 steps.

    gamma 0.9 for this short task: with 0.99 the action gaps (about 2% of Q) were not resolved
    at our budget (greedy success 0.34 vs 0.76 with 0.9, 3,000 episodes)."""
    return DQNConfig(variant="dqn", episodes=scale.low_episodes, eps_episodes=_schedule(scale, scale.low_episodes, 3),
                     gamma=0.9, update_every=2, max_steps=20, start_radius=3, num_envs=scale.num_envs, seed=seed)


def _schedule(scale: GridScale, episodes: int, share: int) -> int:
    """The epsilon-anneal or curriculum length: the scale's `schedule_episodes`, else episodes // share."""
    return episodes // share if scale.schedule_episodes is None else min(scale.schedule_episodes, episodes)


def flat_config(variant: str, scale: GridScale, seed: int) -> DQNConfig:
    """DQN / DQN_ONEHOT / DQN_FULL on the whole task with the curriculum (init: the low level)."""
    n = scale.flat_episodes
    return DQNConfig(variant=variant, episodes=n, eps_episodes=_schedule(scale, n, 3),
                     curriculum_episodes=_schedule(scale, n, 2), update_every=8, num_envs=scale.num_envs, seed=seed)


def hierarchical_config(method: str, scale: GridScale, seed: int) -> HRLConfig:
    """H-DQN, HRL-GRG or an ablation with the curriculum, on the frozen low level."""
    n = scale.hier_episodes
    return HRLConfig(method=method, episodes=n, eps_episodes=_schedule(scale, n, 3),
                     curriculum_episodes=_schedule(scale, n, 2), update_every=4, num_envs=scale.num_envs, seed=seed)


def checkpoint_name(key: str, seed: int) -> str:
    """The cache name of a method's model for a training seed: "dqn-seed1", "relation-ablation-seed5"..."""
    return key.lstrip("-") + ("-ablation" if key.startswith("-") else "") + f"-seed{seed}"


def model_cache(budget: str) -> ModelCache:
    """The budget's model cache, with the shipped models of `data/models/goalgrid/<budget>/` first
    (`vgpl_edu.utils.checkpoint`: the models source)."""
    return ModelCache(CHECKPOINTS / budget, shipped=SHIPPED / budget)


def _key(cfg, scale: GridScale) -> dict:
    """The cache config of a model built on the low level: its own config and its seed's low level's."""
    return {"run": dataclasses.asdict(cfg), "low_level": dataclasses.asdict(low_level_config(scale, cfg.seed))}


def train_seeds(budget: str, options=None) -> tuple[int, ...]:
    """The training seeds of a run: `options.seeds` (`reproduce --seeds`) or the budget's."""
    return training_seeds(GridScale, budget, options)


def _seed(budget: str, seed: int | None) -> int:
    """`seed`, or the budget's first training seed (what a notebook shows by default)."""
    return GridScale.at(budget).train_seeds[0] if seed is None else int(seed)


def _curves(run: common.Rollout) -> dict:
    return {"returns": run.returns.tolist(), "steps": run.steps.tolist()}


def cache_key(key: str, budget: str, seed: int) -> tuple[str, DQNConfig | HRLConfig, object]:
    """A model's (cache name, run config, cache config): "low_level", a flat variant or a
    hierarchical method, for one training seed."""
    scale = GridScale.at(budget)
    if key == "low_level":
        cfg = low_level_config(scale, seed)
        return f"low_level-seed{seed}", cfg, cfg
    cfg = flat_config(key, scale, seed) if key in dqn.VARIANTS else hierarchical_config(key, scale, seed)
    return checkpoint_name(key, seed), cfg, _key(cfg, scale)


# ---------------------------------------------------------------- the trainer families (validity by behaviour)
PROBE_LOW = DQNConfig(variant="dqn", episodes=24, num_envs=4, max_steps=20, start_radius=3, gamma=0.9, batch_size=16,
                      update_every=2, target_update=20, learning_starts=32, eps_episodes=12, seed=0)
"""the probes' low level: the low level's pre-training at its smallest (docs/ARCHITECTURE.md, Validity)"""


def _probe_low() -> tuple[dict, dict]:
    net, run = train_dqn(PROBE_LOW, desc="probe")
    return {"net": net}, _curves(run)


def _probe(key: str) -> tuple[dict, dict]:
    """A few hundred steps of a flat variant's or a hierarchical method's training, on the probe's
    low level (trained first, inside the probe: what the model's training starts from)."""
    low, _ = train_dqn(PROBE_LOW, desc="probe")
    small = dict(episodes=12, num_envs=4, batch_size=16, target_update=20, learning_starts=32, eps_episodes=6,
                 curriculum_episodes=6, seed=0)
    if key in dqn.VARIANTS:
        net, run = train_dqn(DQNConfig(variant=key, update_every=8, **small), init_state=low.state_dict(), desc="probe")
        return {"net": net}, _curves(run)
    agent, run = train_hierarchical(HRLConfig(method=key, update_every=4, **small), low, desc="probe")
    return ({"high": agent.high} if agent.high is not None else {}), {**_curves(run), "grg": agent.grg.state_dict()}


def family(key: str) -> Family:
    """The trainer family of a model: "low_level", a flat variant or a hierarchical method."""
    if key == "low_level":
        return Family("goalgrid/low_level", _probe_low)
    if key not in dqn.VARIANTS and key not in METHOD_KEYS.values():
        raise ValueError(f"unknown goal-grid model {key!r}; known: low_level, {', '.join(METHOD_KEYS.values())}")
    return Family(f"goalgrid/{key}", functools.partial(_probe, key))


def families() -> list[Family]:
    """Every trainer family of the chapter (`python -m vgpl_edu validity` runs their probes)."""
    return [family("low_level"), *(family(k) for k in METHOD_KEYS.values())]


def manifest_family(meta: dict) -> Family:
    """The trainer family of a shipped model, from its manifest's config."""
    config = meta["config"]
    if "run" not in config:
        return family("low_level")
    run = config["run"]
    return family(run["variant"] if "variant" in run else run["method"])


def low_level_entry(budget: str, seed: int | None = None) -> CacheEntry:
    """A training seed's pre-trained low level (trained on the first call, then read back)."""
    name, cfg, _ = cache_key("low_level", budget, _seed(budget, seed))

    def train():
        net, run = train_dqn(cfg, desc="low level")
        return {"net": net}, _curves(run)

    return model_cache(budget).get_or_train(name, cfg, family("low_level"), train, seed=cfg.seed)


def low_level(budget: str, seed: int | None = None) -> QNetwork:
    return low_level_entry(budget, seed).load_into(QNetwork(2, NUM_ACTIONS), "net")


def flat_dqn_entry(variant: str, budget: str, seed: int | None = None) -> CacheEntry:
    name, cfg, key = cache_key(variant, budget, _seed(budget, seed))
    low = low_level(budget, cfg.seed)  # first, so that the low level's training is not timed as this model's

    def train():
        net, run = train_dqn(cfg, init_state=low.state_dict(), desc=METHOD_NAMES[variant])
        return {"net": net}, _curves(run)

    return model_cache(budget).get_or_train(name, key, family(variant), train, seed=cfg.seed)


def flat_dqn(variant: str, budget: str, seed: int | None = None) -> QNetwork:
    """DQN / DQN_ONEHOT / DQN_FULL on the whole task, initialised from its seed's low level."""
    channels, onehot = check_variant(variant)
    net = QNetwork(len(channels), NUM_ACTIONS, NUM_GOALS if onehot else 0)
    return flat_dqn_entry(variant, budget, seed).load_into(net, "net")


def hierarchical_entry(method: str, budget: str, seed: int | None = None) -> CacheEntry:
    name, cfg, key = cache_key(method, budget, _seed(budget, seed))
    low = low_level(budget, cfg.seed)  # first, so that the low level's training is not timed as this model's

    def train():
        agent, run = train_hierarchical(cfg, low, desc=METHOD_NAMES[method])
        nets = {"high": agent.high} if agent.high is not None else {}
        return nets, {**_curves(run), "grg": agent.grg.state_dict()}

    return model_cache(budget).get_or_train(name, key, family(method), train, seed=cfg.seed)


def hierarchical(method: str, budget: str, seed: int | None = None) -> HierarchicalAgent:
    """H-DQN, HRL-GRG or an ablation of a training seed, on top of that seed's pre-trained low level."""
    seed = _seed(budget, seed)
    entry = hierarchical_entry(method, budget, seed)
    agent = HierarchicalAgent(hierarchical_config(method, GridScale.at(budget), seed), low_level(budget, seed))
    if agent.high is not None:
        entry.load_into(agent.high, "high")
    agent.grg.load_state_dict(entry.extra["grg"])
    return agent


def train_model(key: str, budget: str, seed: int) -> None:
    """Train one model of a training seed into the cache, or find it there (an executor's job)."""
    if key == "low_level":
        low_level_entry(budget, seed)
    elif key in dqn.VARIANTS:
        flat_dqn_entry(key, budget, seed)
    else:
        hierarchical_entry(key, budget, seed)


def train_missing(methods: list[str], budget: str, options=None) -> int:
    """Train the models of `methods` that the cache lacks, one per training seed: each seed's
    low level first (its models start from it), then the others, each on `options`' executor
    (`vgpl_edu.utils.executor`). Returns how many were trained."""
    cache, seeds = model_cache(budget), train_seeds(budget, options)
    where = {} if options is None else {"executor": options.executor, "workers": options.workers}

    def missing(keys: list[str]) -> list[tuple[str, str, int]]:
        out = []
        for seed in seeds:
            for k in keys:
                name, _, config = cache_key(k, budget, seed)
                if cache.lookup(name, config, family(k)) is None:
                    out.append((k, budget, seed))
        return out

    keys = [METHOD_KEYS[m] for m in methods if m in METHOD_KEYS]
    first = missing(["low_level"]) if keys else []
    run_jobs(train_model, first, desc="low-level trainings", **where)
    rest = sorted(missing(keys), key=lambda job: job[0] == "-high-level")  # -high-level has no network: seconds
    run_jobs(train_model, rest, desc="trainings", **where)
    return len(first) + len(rest)


def training_seconds(method: str, budget: str, seed: int) -> float | None:
    """Training wall time recorded in the cache for a method's model of a seed (None for Oracle / Random)."""
    key = METHOD_KEYS.get(method)
    seconds = model_cache(budget).train_seconds(checkpoint_name(key, seed)) if key else None
    return None if seconds is None else round(seconds, 1)


# ---------------------------------------------------------------- evaluation
def evaluate_method(method: str, budget: str, tasks: list[dict], seed: int) -> EvaluationResult:
    """One method's model of training seed `seed` on fixed tasks (its test draws seeded with the
    same number; epsilon 0.1 for the learned methods), all tasks at once: Oracle, Random and the
    flat DQNs act on a vector env of one env per task (`vgpl_edu.evaluation.evaluate`), the
    hierarchical methods run their two-level loop."""
    key = METHOD_KEYS.get(method)
    if method in ("Oracle", "Random") or key in dqn.VARIANTS:
        env = gym.make_vec("vgpl/GoalGrid-v0", num_envs=len(tasks), maps="test")
        if method == "Oracle":
            policy = OraclePolicy(env, seed=seed)
        elif method == "Random":
            policy = RandomPolicy.for_env(env, seed=seed)
        else:
            policy = DQNPolicy(flat_dqn(key, budget, seed), key, epsilon=TEST_EPSILON, seed=seed)
        return evaluate(policy, env, episodes=len(tasks), seed=seed, tasks=tasks, method=method, progress=False)
    if key is None:
        raise ValueError(f"method must be one of Oracle, Random, {', '.join(METHOD_NAMES.values())}; got {method!r}")
    run = evaluate_hierarchical(hierarchical(key, budget, seed), tasks, seed, epsilon=TEST_EPSILON, records=True)
    records = [EpisodeRecord(episode=i, seed=seed + i, target=f"g{t['goal']}", success=bool(run.success[i]),
                             steps=int(run.steps[i]), min_steps=int(run.min_steps[i]),
                             total_reward=float(run.returns[i]),
                             discounted_reward=0.99 ** int(run.steps[i]) if run.success[i] else 0.0)
               for i, t in enumerate(tasks)]
    result = EvaluationResult(records, method=method)
    result.options = option_outcomes(run.traces)  # why the options ended (the rows' "subgoal_reached", ...)
    return result


# ---------------------------------------------------------------- episodes to watch (notebook 04)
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
    return evaluate_method(method, budget, [task], _seed(budget, seed)).records[0]


def flat_steps(record: EpisodeRecord, task: dict, max_steps: int | None = None) -> list[StepRecord]:
    """A flat method's episode (`flat_episode`) on its task as playback records, the first
    `max_steps` actions."""
    path = record.path if max_steps is None else record.path[:max_steps + 1]
    start = int(task["start"][0]) * GRID_SIZE + int(task["start"][1])
    if path[:1] != [start]:
        raise ValueError(f"the record's path starts at cell {path[:1]}, the task at {start}: not this task's episode")
    return grid_records(task["map"], task["goal"], path)


def option_outcomes(traces: list[dict]) -> dict[str, float]:
    """Why the options of recorded hierarchical test episodes ended: `subgoal_reached`, the share
    of options heading for a goal (not the random sub-goal) that reached it within N_max^l low-level
    steps; `ended_by_cap`, the share of all options that ran out of those steps; `ended_early`, the
    share that ended because a goal on the plan came into view (termination)."""
    options = [o for t in traces for o in t["options"] if "ended" in o]
    towards = [o for o in options if o["subgoal"] != hrl_grg.RANDOM]
    share = lambda xs, cond: round(float(np.mean([cond(o) for o in xs])), 4) if xs else None  # noqa: E731
    return {"subgoal_reached": share(towards, lambda o: o["ended"] in ("sub-goal reached", "goal reached")),
            "ended_by_cap": share(options, lambda o: o["ended"].endswith("low-level steps")),
            "ended_early": share(options, lambda o: o["ended"] == "a goal on its plan appeared")}


def failed_min_steps(result: EvaluationResult) -> float | None:
    """Mean shortest-path steps of the tasks a method failed (MS is the successful ones')."""
    failed = [r.min_steps for r in result.records if not r.success]
    return round(float(np.mean(failed)), 2) if failed else None


@TorchThreads(1)  # small networks: one thread is the fastest on a few cores
def evaluate_methods(methods: list[str], budget: str, seeds: tuple[int, ...] | None = None) -> list[dict]:
    """Rows (method, split) with each metric's mean over the training seeds, its 95% bootstrap
    interval over them (`SR_ci`, ...) and the per-seed values (`SR_seeds`, ...), and `n_seeds`.
    AS and MS are undefined for a seed without a success; their mean and interval use the seeds
    that have one (`AS_seeds` keeps None for the others). Also the means over the seeds of
    `MS_failed` (`failed_min_steps`) and, for the hierarchical methods, of `option_outcomes`."""
    s = GridScale.at(budget)
    seeds = tuple(seeds) if seeds else s.train_seeds
    rows = []
    for method in methods:
        for split in SPLITS:
            tasks = test_tasks(split, s.tasks)
            results = {seed: evaluate_method(method, budget, tasks, seed) for seed in seeds}
            per_seed = {seed: r.summary() | {"MS_failed": failed_min_steps(r)} | getattr(r, "options", {})
                        for seed, r in results.items()}
            row = {"method": method, "split": split}
            for k in METRICS:
                row |= seed_fields(k, [float(per_seed[seed][k]) for seed in seeds])
            row["n_seeds"] = len(seeds)
            for k in ("MS_failed", *OPTION_KEYS):  # what the failures were, where the options fell short (means)
                values = [per_seed[seed].get(k) for seed in seeds]
                if any(v is not None for v in values):
                    row[k] = round(float(np.mean([v for v in values if v is not None])), 4)
            rows.append(row)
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


CHANCE_CHAIN_FRACTION = (12 * 2 / 16 + 4 * 1 / 16) / 16  # strongest edges drawn at random: about 0.11


# ---------------------------------------------------------------- claims
def above(a, b) -> str:
    """Does "a above b" hold for two lists of per-seed values? `utils.stats.verdict` on their 95%
    bootstrap intervals: "holds", "not separated at this budget" or "does not hold"."""
    return verdict(bootstrap_ci(a), bootstrap_ci(b))


def _sr(rows: list[dict], method: str, split: str) -> list[float]:
    """A row's per-seed SR (`SR_seeds`; files written before the training seeds: `SR_per_seed`)."""
    for r in rows:
        if r["method"] == method and r["split"] == split:
            return r["SR_seeds"] if "SR_seeds" in r else r["SR_per_seed"]
    raise ValueError(f"no row for {method!r} on split {split!r}")


def claims(results: dict[str, dict]) -> list[dict]:
    """The dissertation's claims judged on our results: {table name: its result JSON}.

    Each claim: {"table", "claim", "verdict"} with verdict "holds", "not separated at this
    budget" or "does not hold" from the 95% bootstrap intervals over the training seeds of SR on the split named
    (`vgpl_edu.utils.stats.verdict`); the GRG claim compares
    `grg_chain_fraction` with chance (CHANCE_CHAIN_FRACTION) and with one half.
    """
    out = []
    if "table5.1" in results:
        rows = results["table5.1"]["rows"]
        for other in ("DQN_ONEHOT", "DQN_FULL"):
            out.append({"table": "table5.1", "claim": f"DQN above {other} on unseen goals (SR)",
                        "verdict": above(_sr(rows, "DQN", "unseen"), _sr(rows, other, "unseen"))})
    if "table5.3" in results:
        rows = results["table5.3"]["rows"]
        for other in ("H-DQN", "DQN"):
            out.append({"table": "table5.3", "claim": f"HRL-GRG above {other} on unseen goals (SR)",
                        "verdict": above(_sr(rows, "HRL-GRG", "unseen"), _sr(rows, other, "unseen"))})
        frac = next((r.get("grg_chain_fraction") for r in rows if r["method"] == "HRL-GRG" and
                     r.get("grg_chain_fraction") is not None), None)
        if frac is not None:
            word = HOLDS if frac > 0.5 else DOES_NOT_HOLD if frac <= CHANCE_CHAIN_FRACTION else NOT_SEPARATED
            out.append({"table": "table5.3", "claim": f"the GRG finds the goal chains (chain fraction {frac:.2f}; "
                                                      f"chance {CHANCE_CHAIN_FRACTION:.2f})", "verdict": word})
    if "table5.4" in results:
        rows = results["table5.4"]["rows"]
        verdicts = [above(_sr(rows, other, "unseen"), _sr(rows, "-relation", "unseen"))
                    for other in ("-termination", "-high-level")]
        word = (HOLDS if all(v == HOLDS for v in verdicts)
                else DOES_NOT_HOLD if DOES_NOT_HOLD in verdicts else NOT_SEPARATED)
        out.append({"table": "table5.4", "claim": "-relation is the most harmful ablation on unseen goals (SR)",
                    "verdict": word})
        for other in ("-relation", "-termination", "-high-level"):  # each role of the GRG and the high level helps
            out.append({"table": "table5.4", "claim": f"HRL-GRG above {other} on unseen goals (SR)",
                        "verdict": above(_sr(rows, "HRL-GRG", "unseen"), _sr(rows, other, "unseen"))})
    return out


# ---------------------------------------------------------------- the tables
@dataclass(frozen=True)
class GridTable:
    """One of the chapter's tables: its methods and the dissertation's rows."""

    TRAINING_SEEDS: ClassVar[bool] = True  # `reproduce --seeds` sets its training seeds

    NAME: str
    DESCRIPTION: str
    methods: tuple[str, ...]
    DISSERTATION: tuple

    def full_estimate(self, result: dict | None = None) -> dict:
        """Estimated cost of this table at `full`: each model's `paper` training time (its shipped
        manifest) times the ratio of the episodes, summed over the methods and seeds, the seeds'
        low levels included (Tables 5.1, 5.3 and 5.4 share them). Training time grows about linearly
        with the episodes at a fixed episode cap, so this is an estimate, not a measurement."""
        paper, full = GridScale.at("paper"), GridScale.at("full")
        ratio = {"low_level": full.low_episodes / paper.low_episodes, "flat": full.flat_episodes / paper.flat_episodes,
                 "hier": full.hier_episodes / paper.hier_episodes}
        cache, seconds, paper_seconds, trainings = model_cache("paper"), 0.0, 0.0, 0
        keys = ["low_level"] + [METHOD_KEYS[m] for m in self.methods if m in METHOD_KEYS]
        for seed in full.train_seeds:
            for key in keys:
                t = cache.train_seconds(cache_key(key, "paper", seed)[0])
                if t is None:
                    raise ValueError(f"no paper model {key!r} of seed {seed} to time: ship the paper models first "
                                     f"(`reproduce {self.NAME} --budget paper --ship`)")
                kind = "low_level" if key == "low_level" else "flat" if key in dqn.VARIANTS else "hier"
                seconds, paper_seconds, trainings = seconds + t * ratio[kind], paper_seconds + t, trainings + 1
        return {"table": self.NAME, "trainings": trainings, "paper_core_hours": round(paper_seconds / 3600, 2),
                "full_core_hours": round(seconds / 3600, 1),
                "basis": f"paper training times x episodes ratio ({full.hier_episodes:,} / {paper.hier_episodes:,} "
                         "per model)"}

    def run(self, budget: str, options=None) -> tuple[list[dict], list[int]]:
        """Our rows: the missing models trained on `options`' executor, then every method tested."""
        train_missing(list(self.methods), budget, options)
        seeds = list(train_seeds(budget, options))
        rows = evaluate_methods(list(self.methods), budget, seeds)
        for r in rows:  # training happened in this run or an earlier one; the cache says how long
            times = [training_seconds(r["method"], budget, seed) for seed in seeds]
            r["train_seconds"] = None if None in times else round(float(np.mean(times)), 1)  # per model
        if "HRL-GRG" in self.methods:  # the GRG of each seed's HRL-GRG, the share that finds the chains
            fracs = [round(chain_fraction(hierarchical("hrl-grg", budget, seed).grg), 4) for seed in seeds]
            for r in rows:
                if r["method"] == "HRL-GRG":
                    r["grg_chain_fraction"], r["grg_chain_fraction_seeds"] = round(float(np.mean(fracs)), 4), fracs
        return rows, seeds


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


# ---------------------------------------------------------------- speed
def training_throughput(kind: str, episodes: int | None = None, num_envs: int = 64) -> dict:
    """Env steps per second of one training run, for `python -m vgpl_edu bench`.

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
