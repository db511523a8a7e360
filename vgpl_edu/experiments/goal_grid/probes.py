"""The chapter's trainings as the model cache stores them, and their trainer families (validity by
behaviour, docs/ARCHITECTURE.md): one family per model kind ("goalgrid/low_level", a flat DQN
variant, a hierarchical method), whose probe runs the same training at its smallest."""
from __future__ import annotations

import functools

from ...agents import common, dqn
from ...agents.dqn import DQNConfig, train_dqn
from ...agents.hrl_grg import HRLConfig, train_hierarchical
from ...agents.nets import QNetwork
from ...utils.validity import Family
from .tasks import METHOD_KEYS


def training_curves(run: common.Rollout) -> dict:
    """A training's record: the return and the steps of each episode."""
    return {"returns": run.returns.tolist(), "steps": run.steps.tolist()}


def low_level_training(cfg: DQNConfig, desc: str) -> tuple[dict, dict]:
    """The low level's pre-training (reach a goal in view): ({"net"}, its curves)."""
    net, run = train_dqn(cfg, desc=desc)
    return {"net": net}, training_curves(run)


def flat_training(cfg: DQNConfig, low: QNetwork, desc: str) -> tuple[dict, dict]:
    """A flat DQN variant on the whole task, initialised from the low level: ({"net"}, its curves)."""
    net, run = train_dqn(cfg, init_state=low.state_dict(), desc=desc)
    return {"net": net}, training_curves(run)


def hierarchical_training(cfg: HRLConfig, low: QNetwork, desc: str) -> tuple[dict, dict]:
    """A hierarchical method on the frozen low level: ({"high"} where it has a high-level network,
    its curves and its GRG's state)."""
    agent, run = train_hierarchical(cfg, low, desc=desc)
    nets = {"high": agent.high} if agent.high is not None else {}
    return nets, {**training_curves(run), "grg": agent.grg.state_dict()}


PROBE_LOW = DQNConfig(variant="dqn", episodes=24, num_envs=4, max_steps=20, start_radius=3, gamma=0.9, batch_size=16,
                      update_every=2, target_update=20, learning_starts=32, eps_episodes=12, seed=0)
"""the probes' low level: the low level's pre-training at its smallest (docs/ARCHITECTURE.md, Validity)"""


def _probe_low() -> tuple[dict, dict]:
    return low_level_training(PROBE_LOW, "probe")


def _probe(key: str) -> tuple[dict, dict]:
    """A few hundred steps of a flat variant's or a hierarchical method's training, on the probe's
    low level (trained first, inside the probe: what the model's training starts from)."""
    low = low_level_training(PROBE_LOW, "probe")[0]["net"]
    small = dict(episodes=12, num_envs=4, batch_size=16, target_update=20, learning_starts=32, eps_episodes=6,
                 curriculum_episodes=6, seed=0)
    if key in dqn.VARIANTS:
        return flat_training(DQNConfig(variant=key, update_every=8, **small), low, "probe")
    return hierarchical_training(HRLConfig(method=key, update_every=4, **small), low, "probe")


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
    """The trainer family of a shipped model, from its manifest's config (`models.cache_key`: a
    low level's config is its run's; a model built on it keeps {"run", "low_level"})."""
    config = meta["config"]
    if "run" not in config:
        return family("low_level")
    run = config["run"]
    return family(run["variant"] if "variant" in run else run["method"])
