"""Chapter 5.4.2's trainer families and their probes (docs/ARCHITECTURE.md, Validity): one family per
trained method ("grg/low", "grg/HRL", "grg/HRL-GRG", "grg/SCENE PRIORS", "grg/DQN", "grg/A2C"), each
probed by a few hundred steps of its training on one small room, through the trainers the models use."""
from __future__ import annotations


from ...agents import flat, gaple, scene_priors
from ...agents import grg_search as grg_agent
from ...agents.common import TrainConfig
from ...agents.gaple import ApproachConfig
from ...agents.grg_search import GRGSearchConfig
from ...agents.search import MultiSearchTask
from ...utils.validity import ChapterFamilies, Family
from ..sweeps import unswept
from .methods import HIERARCHICAL, corpus_of, flat_net
from .tasks import ROOM_SEED_BASE, room, search_task

METHOD_KEYS = ("low", "HRL", "HRL-GRG", "SCENE PRIORS", "DQN", "A2C")  # every trained model's method
PROBE_ROOM = (ROOM_SEED_BASE, "kitchen", ("fridge", "dining_table"))
"""the probes' task: the first training kitchen (seed, kind), two of its goals (docs/ARCHITECTURE.md, Validity)"""
PROBE_LIMITS = {"size": 10, "max_steps": 20, "max_low_steps": 5, "low_hidden": 32}
"""the probes' images, episode cap and N_max^l: a setting's `limits` at their smallest"""
PROBE_LOW = ApproachConfig(size=PROBE_LIMITS["size"], hidden=PROBE_LIMITS["low_hidden"], total_steps=160, num_envs=4,
                           n_steps=5, train_cap=12, seed=0)
"""the probes' low level: the approach policy's pre-training (`low_config`) at its smallest: 8 A2C updates"""
PROBE_HIER = {"episodes": 12, "num_envs": 4, "max_low_steps": PROBE_LIMITS["max_low_steps"], "curriculum_episodes": 40,
              "eps_episodes": 4, "batch_size": 8, "replay_size": 500, "target_update": 4, "learning_starts": 8,
              "seed": 0}
"""HRL's and HRL-GRG's training (`hier_config`) at its smallest: the curriculum below its end (fraction < 1),
epsilon annealed, several high-level updates and target copies"""
PROBE_HRL_GRG = {**PROBE_HIER, "eps_start": 2.0, "eps_episodes": 8}
"""HRL-GRG's: the same, but every choice explored (epsilon >= 1) in episodes 0..4, which include the first
`num_envs`, whose relations C(tau*) are read from the empty GRG; then annealed to `eps_end` by episode 8. With
every C = 0 each candidate's input to Q_h is zeros, so the candidates tie exactly in exact arithmetic, and in
float32 whether they still tie depends on each one's row in the batch (a GEMM's tail rows sum in another
order): another CPU's kernels broke such a tie and the run diverged. Its greedy choices stay 5e-3 (relative)
or more from a tie."""
PROBE_FLAT = TrainConfig(steps=1_600, num_envs=16, batch_size=16, buffer=2_000, learning_starts=64, target_update=20,
                         seed=0)
"""DQN's, A2C's and SCENE PRIORS' training (`flat_config`) at its smallest that reaches a goal (the sparse reward
is 0 otherwise): 80 episodes, epsilon annealed, 96 DQN updates with 4 target copies, 10 A2C updates"""
PROBE_CORPUS = scene_priors.CorpusConfig(rooms=8)
PROBE_BASELINE = {"entropy_weight": 0.05, "curriculum_episodes": 40}
"""SCENE PRIORS' trainer arguments in an `EQUAL_BUDGET` setting (`baseline_setup`): an entropy weight of the sweep's
grid and HRL-GRG's curriculum, below its end over the probe's 80 episodes (so the env's curriculum draws run)"""
"""SCENE PRIORS' external corpus at its smallest (two rooms of each kind)"""


def probe_task() -> MultiSearchTask:
    """The probes' search task, built as a setting's (`search_task`, `room`): one room, two targets. The room
    is generated anew (not `room`'s cache), so that every run of a probe runs, and records, the generator."""
    seed, kind, goals = PROBE_ROOM
    return MultiSearchTask((search_task(room.__wrapped__(seed, kind), goals, PROBE_LIMITS, "ground_truth", None),))


def _probe_low_level(task: MultiSearchTask):
    """The probe's low level, trained as `model_entry` trains "low": its tables and the trained network."""
    tables = grg_agent.low_tables(task, PROBE_LOW)
    net, record = gaple.train_approach(PROBE_LOW, tables, desc="probe")
    record = {k: v for k, v in record.items() if k != "train_seconds"}  # a time, not what it computed
    return tables, net, record


def _probe(method: str) -> tuple[dict, dict]:
    """A few hundred steps of a method's training on the probe's room, through `model_entry`'s trainers; HRL
    and HRL-GRG on the probe's low level, trained first inside the probe (what their training stands on)."""
    task = probe_task()
    if method == "low":
        _, net, record = _probe_low_level(task)
        return {"net": net}, record
    if method in HIERARCHICAL:
        tables, low, _ = _probe_low_level(task)
        cfg = GRGSearchConfig(method=HIERARCHICAL[method], **(PROBE_HRL_GRG if method == "HRL-GRG" else PROBE_HIER))
        agent, episodes = grg_agent.train_grg_search(cfg, task, PROBE_LOW, low, desc="probe", low_inputs=tables)
        nets = {} if agent.high is None else {"high": agent.high}
        return nets, {"grg": agent.grg.state_dict(), "success": [bool(r.success) for r in episodes],
                      "steps": [r.steps for r in episodes]}
    if method == "SCENE PRIORS":
        nets, record = scene_priors.train_scene_priors(task, PROBE_FLAT, *corpus_of(PROBE_CORPUS), desc="probe",
                                                       **PROBE_BASELINE)
        return nets, record
    net = flat_net(method, task)
    _, record = (flat.train_dqn if method == "DQN" else flat.train_a2c)(task, PROBE_FLAT, desc="probe", net=net)
    return {"net": net.net}, record


family = ChapterFamilies("grg", tuple(METHOD_KEYS), _probe)
"""the trainer families, one per model that trains: ``family("HRL-GRG")`` is "grg/HRL-GRG", ``families()``
every one (`python -m vgpl_edu validity` runs their probes)"""
families = family.all


def manifest_family(meta: dict) -> Family:
    """The trainer family of a shipped model, from its manifest's name (`model_name`: setting, method, seed; a
    sweep run's, `sweep_entry`'s, is its method's)."""
    name, setting = meta["name"], meta["config"]["setting"]
    by_name = {m.replace(" ", "_"): m for m in METHOD_KEYS}
    middle = unswept(name[len(setting) + 1:name.rfind("-seed")]) if name.startswith(f"{setting}-") else None
    if middle not in by_name:
        raise ValueError(f"manifest {name!r}: not a model of grg_search's methods ({', '.join(METHOD_KEYS)})")
    return family(by_name[middle])
