"""Chapter 5.4.2's models: each method's config at a budget, its cache name and key, its training (the
low level first: HRL and HRL-GRG stand on chapter 4's approach policy), and a trained method acting on a
test task (`policy_on`). Models lie in `CHAPTER`'s cache (data/checkpoints/grg_search/<budget>/) and
ship to data/models/grg_search/<budget>/."""
from __future__ import annotations

import dataclasses
import functools
from collections.abc import Iterable, Sequence

import torch

from ...agents import flat, gaple, scene_priors
from ...agents import grg_search as grg_agent
from ...agents.baselines import RandomPolicy
from ...agents.common import TrainConfig, rollout_steps
from ...agents.gaple import ApproachConfig
from ...agents.grg_search import GRGSearchConfig
from ...agents.search import FlatPolicy
from ...budget import is_quiet
from ...graphs.grg import GoalsRelationalGraph
from ...utils import TorchThreads
from ...utils.checkpoint import CacheEntry
from ...utils.training import training_success, training_tenths
from .. import sweeps
from ..base import Chapter
from .methods import EMBEDDINGS, HIERARCHICAL, corpus, flat_net
from .probes import family
from .tasks import SETTINGS, RoomScale, limits, setting_task

CHAPTER = Chapter("grg_search")


def low_config(setting: str, budget: str, seed: int) -> ApproachConfig:
    s = RoomScale.at(budget)
    lim = limits(setting)
    return ApproachConfig(size=lim["size"], hidden=lim["low_hidden"], total_steps=s.low_steps, num_envs=s.num_envs,
                          seed=seed)


def hier_config(method: str, setting: str, budget: str, seed: int) -> GRGSearchConfig:
    s = RoomScale.at(budget)
    half = max(1, s.hier_episodes // 2)
    return GRGSearchConfig(method=HIERARCHICAL[method], episodes=s.hier_episodes, num_envs=s.num_envs,
                           max_low_steps=limits(setting, budget)["max_low_steps"], curriculum_episodes=half,
                           eps_episodes=half,
                           learning_starts=min(200, 4 * s.num_envs), seed=seed)


def flat_config(budget: str, seed: int, steps: int | None = None, lr: float | None = None) -> TrainConfig:
    """A flat learner's training (DQN, A2C, SCENE PRIORS): `RoomScale.flat_steps` atomic steps unless
    `steps` says otherwise, TrainConfig's learning rate unless `lr` does."""
    s = RoomScale.at(budget)
    steps = s.flat_steps if steps is None else steps
    return TrainConfig(steps=steps, num_envs=s.num_envs, seed=seed, learning_starts=min(1_000, max(64, steps // 4)),
                       **({} if lr is None else {"lr": lr}))


EQUAL_BUDGET = ("rooms",)
"""The settings whose flat baselines get at least HRL-GRG's whole budget, pre-training included (`method_budget`),
HRL-GRG's curriculum, and a learning rate (and entropy weight) from a sweep (`sweep_results`): Table 5.5 (issue 33;
Table 5.6's house settings keep `RoomScale.flat_steps` and no curriculum until they are retrained the same way)."""
N_STEPS = {"A2C": 10, "SCENE PRIORS": 10, "DQN": 1}
"""vector steps per update of each flat learner's loop (`rollout_steps`): A2C's n-step rollouts; DQN one"""


def hierarchical_bound(setting: str, budget: str) -> int:
    """The most atomic steps HRL or HRL-GRG could take in `setting`, pre-training included: the low level's
    pre-training (whole rollouts, `rollout_steps`) plus every one of its `hier_episodes` run to the episode cap
    (an upper bound of `method_budget`; the full budget's estimate scales by it)."""
    lc = low_config(setting, budget, 0)
    return (rollout_steps(lc.total_steps, lc.num_envs, lc.n_steps)
            + RoomScale.at(budget).hier_episodes * limits(setting, budget)["max_steps"])


def method_budget(setting: str, budget: str) -> int:
    """The atomic steps the flat baselines train in an `EQUAL_BUDGET` setting: the most that HRL-GRG took in any
    of the budget's training seeds (`RoomScale.train_seeds`, whatever seeds a run tests), its low level's
    pre-training included (`env_steps`: measured, not bounded). HRL-GRG's models train first where missing
    (`train_missing` trains them before the flat methods)."""
    steps = {seed: env_steps("HRL-GRG", setting, budget, seed) for seed in RoomScale.at(budget).train_seeds}
    unknown = [seed for seed, n in steps.items() if n is None]
    if unknown:
        raise ValueError(f"HRL-GRG's {setting} models of seeds {unknown} at {budget} recorded no steps (trained "
                         "before they were recorded): delete them from the cache and the shipped models and retrain")
    return max(steps.values())


def baseline_setup(method: str, setting: str, budget: str, seed: int,
                   params: dict | None = None, share: int = 1) -> tuple[TrainConfig, dict]:
    """A flat baseline's training config and its trainer's other arguments (`train_flat`). In an `EQUAL_BUDGET`
    setting: `method_budget` steps (divided by `share`, a sweep's shorter run), HRL-GRG's curriculum (its
    length divided by `share`), the learning rate and, for the actor-critics, the entropy weight of `params`
    (None: the sweep's choice, `chosen_params`). Elsewhere `flat_config` and no extra argument."""
    if setting not in EQUAL_BUDGET:
        return flat_config(budget, seed), {}
    params = chosen_params(method, setting, budget) if params is None else params
    train = flat_config(budget, seed, steps=-(-method_budget(setting, budget) // share), lr=params["lr"])
    extra = {"curriculum_episodes": max(1, hier_config("HRL-GRG", setting, budget, seed).curriculum_episodes // share)}
    if method != "DQN":
        extra["entropy_weight"] = params["entropy_weight"]
    return train, extra


def train_flat(method: str, task, train: TrainConfig, extra: dict, desc: str | None = None) -> tuple[dict, dict]:
    """Train a flat learner (DQN, A2C, SCENE PRIORS) on a task: ({"net": its network}, its record)."""
    if method == "SCENE PRIORS":
        return scene_priors.train_scene_priors(task, train, *corpus(), desc=desc or method, **extra)
    net = flat_net(method, task)
    trainer = flat.train_dqn if method == "DQN" else flat.train_a2c
    _, record = trainer(task, train, desc=desc or method, net=net, **extra)
    return {"net": net.net}, record


def task_key(setting: str, budget: str) -> dict:
    """What a setting's models train on (the first part of every model's config)."""
    task = setting_task(SETTINGS[setting]["train"], budget)
    return {"setting": setting, "houses": [t.house.name for t in task.tasks],
            "targets": [list(t.targets) for t in task.tasks], "size": task.size, "max_steps": task.max_steps}


def model_key(method: str, setting: str, budget: str, seed: int) -> tuple[str, dict]:
    """A model's cache name and config: what it trains on and with."""
    cfg = task_key(setting, budget)
    if method == "low":
        cfg["approach"] = dataclasses.asdict(low_config(setting, budget, seed))
    elif method in HIERARCHICAL:
        cfg["grg"] = dataclasses.asdict(hier_config(method, setting, budget, seed))
        cfg["low"] = model_key("low", setting, budget, seed)[1]
    else:
        train, extra = baseline_setup(method, setting, budget, seed)
        cfg["train"] = dataclasses.asdict(train)
        cfg |= extra  # an EQUAL_BUDGET setting's curriculum and entropy weight (none elsewhere: the keys as before)
        if method == "SCENE PRIORS":
            cfg["corpus"], cfg["embeddings"] = dataclasses.asdict(scene_priors.CorpusConfig()), EMBEDDINGS
    return model_name(method, setting, seed), cfg


def model_name(method: str, setting: str, seed: int) -> str:
    """A model's file name in the cache and under data/models/grg_search/: "rooms-SCENE_PRIORS-seed5"."""
    return f"{setting}-{method.replace(' ', '_')}-seed{seed}"


def shipped_record(method: str, setting: str, seed: int, budget: str = "paper") -> dict:
    """A shipped model's training record (`CacheEntry.extra`), read from its file alone."""
    path = CHAPTER.shipped_file(budget, model_name(method, setting, seed))
    if not path.exists():
        raise FileNotFoundError(f"no shipped {budget} model {path.name} "
                                f"(ship it: reproduce <table> --budget {budget} --ship)")
    return torch.load(path, weights_only=True)["extra"]


def final_training_success(method: str, setting: str, seed: int, budget: str = "paper", share: float = 0.1) -> float:
    """The success rate over the last `share` of a shipped model's training (its per-episode successes,
    or the points of its learning curve for SCENE PRIORS, DQN and A2C): did the method learn at this budget?"""
    return training_success(shipped_record(method, setting, seed, budget), share)[1]


def training_curve(method: str, setting: str, seed: int, budget: str = "paper") -> list[float | None]:
    """A shipped model's training success at each tenth of its training (`utils.training.training_tenths`)."""
    return training_tenths(shipped_record(method, setting, seed, budget))


def model_entry(method: str, setting: str, budget: str, seed: int) -> CacheEntry:
    """The cached model of (method, setting, training seed), trained on the first call."""
    name, cfg = model_key(method, setting, budget, seed)
    train_spec = SETTINGS[setting]["train"]
    task = setting_task(train_spec, budget)
    low = low_net(setting, budget, seed) if method in HIERARCHICAL else None

    @TorchThreads(1)
    def train():
        if method == "low":
            lc = low_config(setting, budget, seed)
            net, record = gaple.train_approach(lc, low_inputs(train_spec, setting, budget), quiet=is_quiet(budget))
            return {"net": net}, record
        if method in HIERARCHICAL:
            agent, episodes = grg_agent.train_grg_search(hier_config(method, setting, budget, seed), task,
                                                         low_config(setting, budget, seed), low, desc=method,
                                                         low_inputs=low_inputs(train_spec, setting, budget))
            nets = {} if agent.high is None else {"high": agent.high}
            return nets, {"grg": agent.grg.state_dict(), "success": [bool(r.success) for r in episodes],
                          "steps": [int(r.steps) for r in episodes]}
        return train_flat(method, task, *baseline_setup(method, setting, budget, seed))

    return CHAPTER.model_cache(budget).get_or_train(name, cfg, family(method), train, seed=seed)


@functools.lru_cache(maxsize=8)
def low_inputs(spec: tuple, setting: str, budget: str):
    """The low level's tables (`agents.grg_search.low_tables`) on a `SETTINGS` task, built once per process."""
    return grg_agent.low_tables(setting_task(spec, budget), low_config(setting, budget, 0))


def low_net(setting: str, budget: str, seed: int):
    entry = model_entry("low", setting, budget, seed)
    return entry.load_into(gaple.build_net(low_config(setting, budget, seed)), "net")


def env_steps(method: str, setting: str, budget: str, seed: int) -> int | None:
    """The atomic env steps a model's training took, pre-training included (`total_env_steps` in the tables):
    the flat learners' loops take whole rollouts (`rollout_steps`); HRL and HRL-GRG the low level's pre-training
    plus their episodes' steps (their record's "steps"; None for a model trained before it was recorded)."""
    if method == "Random":
        return 0
    if method == "low":
        lc = low_config(setting, budget, seed)
        return rollout_steps(lc.total_steps, lc.num_envs, lc.n_steps)
    if method in HIERARCHICAL:
        steps = model_entry(method, setting, budget, seed).extra.get("steps")
        return None if steps is None else env_steps("low", setting, budget, seed) + int(sum(steps))
    train, _ = baseline_setup(method, setting, budget, seed)
    return rollout_steps(train.steps, train.num_envs, N_STEPS[method])


# ---------------------------------------------------------------- the baselines' sweep (EQUAL_BUDGET settings)
SWEEP = {"SCENE PRIORS": sweeps.grid(actor_critic=True), "A2C": sweeps.grid(actor_critic=True),
         "DQN": sweeps.grid(actor_critic=False)}
"""Each flat baseline's grid (`experiments.sweeps`: three learning rates; two entropy weights for the actor-critics)"""
SWEEP_SHARE = sweeps.SHARE
"""a sweep run trains a quarter of the baseline's steps, with its curriculum a quarter as long, on the first
training seed, and is scored by its training success over the last tenth (`training_success`)"""


def sweep_key(method: str, setting: str, budget: str, index: int) -> tuple[str, dict]:
    """A sweep run's cache name and config: "rooms-SCENE_PRIORS-sweep3-seed1" for `SWEEP[method][3]`."""
    seed = RoomScale.at(budget).train_seeds[0]
    train, extra = baseline_setup(method, setting, budget, seed, SWEEP[method][index], SWEEP_SHARE)
    cfg = task_key(setting, budget) | {"train": dataclasses.asdict(train), **extra, "sweep": dict(SWEEP[method][index])}
    if method == "SCENE PRIORS":
        cfg["corpus"], cfg["embeddings"] = dataclasses.asdict(scene_priors.CorpusConfig()), EMBEDDINGS
    return f"{setting}-{method.replace(' ', '_')}-sweep{index}-seed{seed}", cfg


def sweep_entry(method: str, setting: str, budget: str, index: int) -> CacheEntry:
    """The cached sweep run of `SWEEP[method][index]`, trained on the first call."""
    name, cfg = sweep_key(method, setting, budget, index)
    seed = cfg["train"]["seed"]
    task = setting_task(SETTINGS[setting]["train"], budget)
    train, extra = baseline_setup(method, setting, budget, seed, SWEEP[method][index], SWEEP_SHARE)

    @TorchThreads(1)
    def train_run():
        return train_flat(method, task, train, extra, desc=f"{method} sweep {index}")

    return CHAPTER.model_cache(budget).get_or_train(name, cfg, family(method), train_run, seed=seed)


def sweep_results(method: str, setting: str, budget: str) -> list[dict]:
    """Every sweep run of a baseline (trained where the cache lacks it): its parameters, steps, seed and
    training success over the first and the last tenth (`training_success`; the first is None for a
    curve record, whose early points are biased: `utils.training`)."""
    out = []
    for index, params in enumerate(SWEEP[method]):
        train = sweep_key(method, setting, budget, index)[1]["train"]
        first, last = training_success(sweep_entry(method, setting, budget, index).extra)
        out.append({"method": method, "setting": setting, "index": index, **params, "steps": train["steps"],
                    "seed": train["seed"], "train_SR_first": first, "train_SR_last": last})
    return out


def chosen_params(method: str, setting: str, budget: str) -> dict:
    """The sweep's choice for a baseline: the parameters of its run with the highest training success over
    the last tenth (the first in `SWEEP` order on a tie)."""
    runs = sweep_results(method, setting, budget)
    return dict(SWEEP[method][runs[sweeps.best_run([r["train_SR_last"] for r in runs])]["index"]])


# ---------------------------------------------------------------- training what a run needs
def train_job(method: str, setting: str, budget: str, seed: int) -> None:
    """Train one model into the cache, or find it there (an executor's job)."""
    model_entry(method, setting, budget, seed)


def learned(methods: Iterable[str]) -> list[str]:
    """The models `methods` need, the low levels first (each hierarchical method stands on one)."""
    methods = list(methods)
    return (["low"] if any(m in HIERARCHICAL for m in methods) else []) + [m for m in methods if m != "Random"]


def sweep_job(method: str, setting: str, budget: str, index: int) -> None:
    """Train one sweep run into the cache, or find it there (an executor's job)."""
    sweep_entry(method, setting, budget, index)


def train_missing(methods, settings, budget: str, seeds: Sequence[int], options=None) -> int:
    """Train what the cache lacks on `options`' executor, in order: the low levels; the hierarchical methods;
    where a flat baseline trains in an `EQUAL_BUDGET` setting, HRL-GRG of every default seed (its budget,
    `method_budget`) and the baseline's sweep; then the flat methods. Each list is made once the one before is
    trained (a flat baseline's config reads HRL-GRG's records and the sweep's)."""
    cache = CHAPTER.model_cache(budget)
    keys = learned(methods)
    flat_keys = [k for k in keys if k not in HIERARCHICAL and k != "low"]
    equal = [st for st in settings if st in EQUAL_BUDGET] if flat_keys else []

    def missing(method: str, setting: str, seed: int) -> bool:
        return cache.lookup(*model_key(method, setting, budget, seed), family(method)) is None

    stages = (
        ("low-level pre-trainings", train_job, lambda: [
            ("low", st, budget, s) for st in settings for s in seeds if "low" in keys and missing("low", st, s)]),
        ("hierarchical trainings", train_job, lambda: [
            (m, st, budget, s) for st in settings for s in seeds for m in keys if m in HIERARCHICAL
            and missing(m, st, s)]),
        ("HRL-GRG (the baselines' budget)", train_job, lambda: [
            ("HRL-GRG", st, budget, s) for st in equal for s in RoomScale.at(budget).train_seeds
            if missing("HRL-GRG", st, s)]),
        ("baseline sweeps", sweep_job, lambda: [
            (m, st, budget, i) for st in equal for m in flat_keys if m in SWEEP for i in range(len(SWEEP[m]))
            if cache.lookup(*sweep_key(m, st, budget, i), family(m)) is None]),
        ("flat trainings", train_job, lambda: [
            (m, st, budget, s) for st in settings for s in seeds for m in flat_keys if missing(m, st, s)]),
    )
    count = 0
    for desc, job, jobs_now in stages:
        jobs = jobs_now()
        CHAPTER.run_jobs(job, jobs, desc, options)
        count += len(jobs)
    return count


def policy_on(method: str, setting: str, spec: tuple, budget: str, seed: int):
    """A trained method acting on another task of its setting (`SETTINGS` spec): a policy for
    `evaluate`, or (HRL, HRL-GRG) the agent for `evaluate_grg_search`."""
    task = setting_task(spec, budget)
    if method == "Random":
        return RandomPolicy(gaple.NUM_ACTIONS, seed=seed)
    entry = model_entry(method, setting, budget, seed)
    if method in HIERARCHICAL:
        cfg = hier_config(method, setting, budget, seed)
        high = grg_agent.build_high(cfg, task)
        if high is not None:
            entry.load_into(high, "high")
        grg = GoalsRelationalGraph.from_state_dict(entry.extra["grg"])
        return grg_agent.GRGSearchAgent(cfg, task, low_config(setting, budget, seed), low_net(setting, budget, seed),
                                        grg=grg, high=high, low_inputs=low_inputs(spec, setting, budget))
    if method == "SCENE PRIORS":
        graph, emb = corpus()
        net = scene_priors.ScenePriorsNet(graph, emb, gaple.NUM_ACTIONS, size=task.size)
        return scene_priors.scene_priors_policy(task, entry.load_into(net, "net"), seed=seed)
    wrapped = flat_net(method, task)
    entry.load_into(wrapped.net, "net")
    return FlatPolicy(task, wrapped.eval(), epsilon=0.05, seed=seed)
