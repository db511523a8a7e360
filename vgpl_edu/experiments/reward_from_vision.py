"""Table 2.1 (and a stand-in for Table 2.2): rewards from visual understanding, chapter 2.

Scenes are single-room houses, two living rooms and two kitchens (the dissertation's
AI2-THOR scenes are kitchens and living rooms), each with four targets, and one multi-room
house. Four scenarios:

- 1obj-1scene: the first target of the first scene;
- 4obj-1scene: the four targets of the first scene, one model;
- 16obj-4scene: the 16 targets of the four scenes, one model with four scene-specific heads;
- 1obj-multiroom (ours, not the dissertation's): the armchair of a four-room house, where a
  random walk meets a goal in about 2 of 100 training episodes (1000 steps), so the claim
  "RF1 is too sparse to beat a random walk" is tested by the world, not by the detector.

Five methods: random walk; A2C with reward function 1 (+10 at the task's goal states, -0.01
elsewhere, as the dissertation defines it); with reward function 2 (k a_t every step); with
ours (k a_t when a_t beats the episode's record) at high and at low exploration (two entropy
weights). a_t is the detector's box area (the object recognition module's). The detector is
trained once per budget on rendered houses that include these scenes (as the dissertation
trained its detector on its scenes' images); its held-out scores (houses never rendered in
training; target images of instances never rendered in training) are in the JSON
("detector"). Success, and the end of a training episode, is the task's goal test (the
target's visible area at least the 5th largest over the house).

Training seeds (Table21Scale.train_seeds, `reproduce --seeds`): one policy per (method,
scenario, seed); a row has each metric's mean over the seeds, its 95% bootstrap interval over
them (`SR_ci`, `AL_ci`) and the per-seed values (`SR_seeds`, `AL_seeds`), and the training
curve (`curve`: the training episodes' success rate and AL against environment steps, the mean
over seeds and `SR_seeds`). The models are cached under data/checkpoints/reward_from_vision/
and shipped under data/models/reward_from_vision/ (`reproduce table2.1 --ship`), each valid
while its trainer family's probe computes what it did (`family`; docs/ARCHITECTURE.md, Validity).

Ablation ("ablation" in the JSON): "RF1-detector", RF1 paid where the detector's box is at
least the goal size (the 5th largest true box, Sec. 2.3.2) instead of at the task's goal
states, in every scenario: whether a goal test from the detector is enough for RF1.

Test (Sec. 2.4.2): `episodes_per_target` episodes per target from random starts (the same
starts for every method and seed: episode i starts where the env seeded EVAL_SEED + i draws
it), an episode ends at a goal pose or after 5000 steps; AL = average length of the successful
episodes, SR = success rate. The smoke budget cuts the cap to 200 steps.

Table 2.2 stand-in ("1obj-1scene-shifted"): the 1obj-1scene models tested in the same scene
seen through a camera with a shifted palette and pixel noise (`vgpl_edu.world.sensor`),
never seen in training: view features, detector maps recomputed on the shifted views.
"""
from __future__ import annotations

import functools
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..agents.a2c import A2CConfig, A2CPolicy, learning_curve, make_net, search_env, target_table, train_a2c
from ..agents.baselines import RandomPolicy
from ..budget import Scale, get_budget
from ..envs.object_search import ObjectSearchEnv
from ..envs.records import EpisodeRecord
from ..evaluation import EvaluationResult, SummaryTable, evaluate
from ..playback import StepRecord, house_records
from ..rewards import reward_sequence
from ..utils.checkpoint import SHIPPED_DIR, ModelCache
from ..utils.executor import run_jobs
from ..utils.seeding import DISSERTATION_SEEDS
from ..utils.stats import DOES_NOT_HOLD, HOLDS, NOT_SEPARATED, bootstrap_ci, interval_text, seed_fields, verdict
from ..utils.validity import Family
from ..vision.dataset import DatasetConfig, house_from_key
from ..vision.detector import DetectorConfig, SiameseDetector, Trunk, TrunkConfig, fit_detector, roc_auc
from ..vision.search_scene import SearchScene, build_search_scene
from ..world.camera import CameraConfig
from ..world.catalog import label_of
from ..world.layout import Box, House, PlacedObject, RobotStart, Room, Wall
from ..world.sensor import SensorShift
from . import training_seeds

NAME = "table2.1"
DESCRIPTION = ("Object search with rewards from the detector: random walk, RF1, RF2, ours (high / low "
               "exploration) in 1 / 4 / 16 objects and 1 / 4 scenes and in a multi-room house (AL, SR, five "
               "training seeds); '-shifted': Table 2.2 stand-in")
TRAINING_SEEDS = True  # `reproduce table2.1 --seeds` sets the training seeds
CHECKPOINTS = Path(__file__).resolve().parents[2] / "data" / "checkpoints" / "reward_from_vision"
SHIPPED = SHIPPED_DIR / "reward_from_vision"  # the committed models (`reproduce table2.1 --ship`)

SCENES: dict[str, tuple[str, ...]] = {  # house key -> its four targets
    "single_room-11": ("tv", "sofa", "coffee_table", "houseplant"),  # living room
    "single_room-14": ("tv", "sofa", "floor_lamp", "bookshelf"),  # living room
    "single_room-1": ("fridge", "stove", "microwave", "toaster"),  # kitchen
    "single_room-6": ("fridge", "stove", "kitchen_sink", "microwave"),  # kitchen
}
MULTIROOM = "multi_room-0"  # four rooms, 10,572 lattice poses (the single rooms: 6,540-7,056), the goal behind doors
HOUSES: dict[str, tuple[str, ...]] = SCENES | {MULTIROOM: ("armchair",)}  # every house searched, its targets
_FIRST = next(iter(SCENES))
SCENARIOS: dict[str, dict[str, tuple[str, ...]]] = {
    "1obj-1scene": {_FIRST: SCENES[_FIRST][:1]},
    "4obj-1scene": {_FIRST: SCENES[_FIRST]},
    "16obj-4scene": dict(SCENES),
    # the armchair: a random walk's SR within 1000 steps is about 0.02 (100 walks), the goal 29 steps away
    "1obj-multiroom": {MULTIROOM: HOUSES[MULTIROOM]},
}
SHIFTED = "1obj-1scene-shifted"
METHODS = ("random walk", "RF1", "RF2", "ours-high", "ours-low")
TRAINED = {"RF1": dict(reward="RF1"), "RF2": dict(reward="RF2"),
           "ours-high": dict(reward="ours", exploration="high"), "ours-low": dict(reward="ours", exploration="low"),
           "RF1-detector": dict(reward="RF1-detector")}
ABLATION = ("RF1-detector",)  # RF1 with the detector's goal test, beside the table
SHIFTED_METHODS = ("random walk", "ours-high", "ours-low")  # Table 2.2's methods
SENSOR = SensorShift(hue_deg=40.0, saturation=0.7, brightness=0.85, noise_std=10.0, seed=0)
EVAL_SEED = 2024  # test episode i starts from the env seeded EVAL_SEED + i: the same starts for every method
SEEDS = DISSERTATION_SEEDS  # the dissertation's training seeds (chapter 5 names them)
CURVE_POINTS = 20  # windows of a training curve


@dataclass(frozen=True)
class Table21Scale(Scale):
    """How much Table 2.1 trains and tests at a budget."""

    train_steps: dict
    """scenario -> environment steps of A2C training of each policy"""
    episodes_per_target: int
    """test episodes per target, from random starts (10 in the dissertation)"""
    max_steps: int
    """test episode cap (5000 in the dissertation)"""
    train_seeds: tuple[int, ...]
    """training seeds: one policy per (method, scenario, seed)"""

    BUDGETS = {
        "smoke": {"train_steps": {"1obj-1scene": 2_000, "4obj-1scene": 2_000, "16obj-4scene": 4_000,
                                  "1obj-multiroom": 2_000},
                  "episodes_per_target": 2, "max_steps": 200, "train_seeds": (1,)},
        "lesson": {"train_steps": {"1obj-1scene": 100_000, "4obj-1scene": 150_000, "16obj-4scene": 300_000,
                                   "1obj-multiroom": 200_000},
                   "episodes_per_target": 10, "max_steps": 5000, "train_seeds": (1, 5)},
        # five seeds of the 20 policies (100 trainings) in about an hour on 2 cores
        "paper": {"train_steps": {"1obj-1scene": 500_000, "4obj-1scene": 750_000, "16obj-4scene": 1_500_000,
                                  "1obj-multiroom": 1_000_000},
                  "episodes_per_target": 30, "max_steps": 5000, "train_seeds": SEEDS},
        # the dissertation gives no training length for chapter 2: twenty times paper, for a cluster
        "full": {"train_steps": {"1obj-1scene": 10_000_000, "4obj-1scene": 15_000_000, "16obj-4scene": 30_000_000,
                                 "1obj-multiroom": 20_000_000},
                 "episodes_per_target": 30, "max_steps": 5000, "train_seeds": SEEDS},
    }


def train_seeds(budget: str, options=None) -> tuple[int, ...]:
    """The training seeds of a run: `options.seeds` (`reproduce --seeds`) or the budget's."""
    return training_seeds(Table21Scale, budget, options)


def full_estimate(result: dict, seeds: int = 5) -> dict:
    """Estimated cost of Table 2.1 at `full`: each trained policy's `paper` training time (the
    committed JSON's rows and ablation rows: the mean over their seeds) times the ratio of the
    training steps, for `seeds` training seeds (the detector's minutes left out). An estimate,
    not a measurement."""
    paper, full = Table21Scale.at("paper"), Table21Scale.at("full")
    if result is None or result["provenance"]["budget"] != "paper":
        got = None if result is None else result["provenance"]["budget"]
        raise ValueError(f"full_estimate needs the paper table (data/results/table2.1.json); got {got!r}")
    timed = [r for r in result["rows"] + result.get("ablation", [])
             if r.get("train_seconds") is not None and r["scenario"] in paper.train_steps]  # "-shifted" reuses models
    seconds = sum(r["train_seconds"] * full.train_steps[r["scenario"]] / paper.train_steps[r["scenario"]]
                  for r in timed)
    ratio = full.train_steps["1obj-1scene"] / paper.train_steps["1obj-1scene"]
    return {"table": NAME, "trainings": len(timed) * seeds,
            "paper_core_hours": round(sum(r["train_seconds"] for r in timed) * seeds / 3600, 2),
            "full_core_hours": round(seconds * seeds / 3600, 1),
            "basis": f"paper training times x steps ratio ({ratio:.0f}x), {seeds} training seeds"}


def a2c_config(method: str, budget: str, scenario: str, seed: int) -> A2CConfig:
    """The A2C configuration of a trained method (the same hyperparameters for every reward)."""
    return A2CConfig(**TRAINED[method], total_steps=Table21Scale.at(budget).train_steps[scenario], seed=seed)


def checkpoint_name(method: str, seed: int) -> str:
    """A policy's file name in the model cache, e.g. "ours-low-seed5"."""
    return f"{method}-seed{seed}"


# ---------------------------------------------------------------- the detector, once per budget
def detector_configs(budget: str) -> tuple[DatasetConfig, TrunkConfig, DetectorConfig]:
    """The detector's data (the budget's houses plus the searched ones), trunk and training."""
    base = DatasetConfig.at_budget(budget)
    houses = tuple(dict.fromkeys(base.train_houses + tuple(HOUSES)))
    return (DatasetConfig.at_budget(budget, train_houses=houses), TrunkConfig.at_budget(budget),
            DetectorConfig.at_budget(budget))


def detector(budget: str) -> tuple[SiameseDetector, dict, dict]:
    """The budget's detector (trained on first use, then loaded from the model cache), its
    report (`fit_detector`: held-out scores, sizes, seconds) and its cache key (what a policy
    trained on its outputs depends on)."""
    data, trunk_cfg, cfg = detector_configs(budget)
    cam = CameraConfig()
    config = {"detector": asdict(cfg), "trunk": asdict(trunk_cfg), "image_shape": [cam.height, cam.width],
              "data": asdict(data)}

    cache = model_cache(budget)
    entry = cache.get_or_train("detector", config, family("detector"),
                               lambda: train_detector(budget, data, trunk_cfg, cfg), seed=cfg.seed)
    net = SiameseDetector(Trunk(trunk_cfg.channels), (cam.height, cam.width), cfg)
    entry.load_into(net, "detector")
    net.trunk.freeze()
    return net.eval(), entry.extra["report"], cache.key(config, family("detector"))


def train_detector(budget: str, data: DatasetConfig, trunk_cfg: TrunkConfig, cfg: DetectorConfig
                   ) -> tuple[dict, dict]:
    """The detector's training (`fit_detector`: render, pre-train the trunk, train, evaluate) as
    the model cache stores it: ({"detector": net}, {"report": its report})."""
    net, report = fit_detector(budget, data=data, trunk_cfg=trunk_cfg, cfg=cfg)
    return {"detector": net}, {"report": report}


def detector_scores(report: dict, houses: tuple[str, ...]) -> dict:
    """The detector's scores for the JSON: per split ("train"; "held_out_houses", houses never
    rendered in training; "unseen_instances", target images of instances never rendered in
    training) presence AUC, accuracy, precision, recall, box IoU and area correlation, rounded;
    the sizes, seconds and training houses."""
    def rounded(d: dict) -> dict:
        return {k: (round(v, 4) if isinstance(v, float) and v == v else None if isinstance(v, float) else v)
                for k, v in d.items()}

    return {"splits": {k: rounded(v) for k, v in report["splits"].items()}, "sizes": report["sizes"],
            "crop_accuracy": round(float(report["crop_accuracy"]), 4),
            "seconds": {k: round(float(v), 1) for k, v in report["seconds"].items()}, "train_houses": list(houses)}


# ---------------------------------------------------------------- scenes and policies
def scene_tables(net: SiameseDetector, scenario: str, cache: dict | None = None) -> list[SearchScene]:
    """The tables of a scenario's scenes and targets; the "-shifted" scenario's views are seen
    through the shifted sensor. Each house is built once per `cache` (with all its targets)."""
    shifted = scenario == SHIFTED
    cache = {} if cache is None else cache
    out = []
    for key, targets in SCENARIOS["1obj-1scene" if shifted else scenario].items():
        if (key, shifted) not in cache:
            cache[key, shifted] = build_search_scene(net, house_from_key(key), HOUSES[key], name=key,
                                                     view_transform=SENSOR if shifted else None)
        out.append(cache[key, shifted].select(targets))
    return out


def policy_config(method: str, budget: str, scenario: str, scenes: list[SearchScene], detector_key: dict,
                  seed: int) -> dict:
    """What a trained policy is keyed by in the model cache (with its method's `family`): its A2C
    config (its training seed included), the scenes and targets it trains on, and the detector
    whose outputs it sees (its config and family: `detector`'s key)."""
    return {"a2c": asdict(a2c_config(method, budget, scenario, seed)),
            "scenes": {s.name: list(s.targets) for s in scenes}, "detector": detector_key}


def model_cache(budget: str, scenario: str | None = None) -> ModelCache:
    """The model cache of a budget (the detector) or of a scenario's policies, with the shipped
    models of `data/models/reward_from_vision/` first (`vgpl_edu.utils.checkpoint`)."""
    sub = Path(budget) / (scenario or "")
    return ModelCache(CHECKPOINTS / sub, shipped=SHIPPED / sub)


def _train_policy(folders: tuple[Path, Path], method: str, config: dict, scenes: list[SearchScene], budget: str,
                  desc: str) -> dict:
    """Train one policy into the model cache of `folders` (its local and shipped folders), or find
    it there; runs in a worker process too (so the folders are given, not looked up). The
    training record keeps the learning curve (`learning_curve`), not every episode."""
    cfg = A2CConfig(**config["a2c"])

    def train():
        net, history = train_a2c(cfg, scenes, budget, desc=desc)
        return {"net": net}, training_record(cfg, history)

    name = checkpoint_name(method, cfg.seed)
    return ModelCache(*folders).get_or_train(name, config, family(method), train, seed=cfg.seed).extra


def training_record(cfg: A2CConfig, history: dict) -> dict:
    """What the model cache keeps of a policy's training history: its steps, how many training
    episodes ended, and the learning curve (`learning_curve`), not every episode."""
    return {"train_steps": cfg.total_steps, "train_episodes": len(history["success"]),
            "curve": learning_curve(history, cfg.total_steps, CURVE_POINTS)}


def policy(method: str, budget: str, scenario: str, scenes: list[SearchScene], detector_key: dict, seed: int):
    """A trained method's network of one training seed and its training record (with
    "train_seconds"): from the model cache if this config, these scenes, this detector and this
    code made it, else trained now."""
    config = policy_config(method, budget, scenario, scenes, detector_key, seed)
    cache, name = model_cache(budget, scenario), checkpoint_name(method, seed)
    if cache.lookup(name, config, family(method)) is None:
        _train_policy((cache.root, cache.shipped), method, config, scenes, budget, f"{scenario} {name}")
    entry = cache.lookup(name, config, family(method))
    cfg = A2CConfig(**config["a2c"])
    net = entry.load_into(make_net(cfg, scenes[0].feature_dim, len(scenes), target_features=target_table(scenes)))
    return net, entry.extra | {"train_seconds": round(entry.meta["train_seconds"], 1)}


def train_missing(budget: str, tables: dict[str, list[SearchScene]], detector_key: dict,
                  seeds: tuple[int, ...] | None = None, workers: int | None = None, executor: str = "local") -> int:
    """Train every policy of the table (each method, scenario and training seed) that the model
    cache lacks, on `executor` (`vgpl_edu.utils.executor.run_jobs`: `workers` processes, by
    default one per core, at most 2, each training on one thread; or Ray tasks), the longest
    first. Returns how many were trained."""
    seeds = tuple(seeds) if seeds else Table21Scale.at(budget).train_seeds
    jobs = []
    for scenario, scenes in tables.items():
        cache = model_cache(budget, scenario)
        for seed in seeds:
            for method in TRAINED:
                config = policy_config(method, budget, scenario, scenes, detector_key, seed)
                if cache.lookup(checkpoint_name(method, seed), config, family(method)) is None:
                    jobs.append((config["a2c"]["total_steps"] * len(scenes),
                                 ((cache.root, cache.shipped), method, config, scenes, budget,
                                  f"{scenario} {checkpoint_name(method, seed)}")))
    jobs = [args for _, args in sorted(jobs, key=lambda j: -j[0])]
    run_jobs(_train_policy, jobs, executor, workers, desc="policy trainings")
    return len(jobs)


# ---------------------------------------------------------------- the trainer families (validity by behaviour)
PROBE_BUDGET = "smoke"  # the probes' progress bars stay silent (their sizes are all given below)
PROBE_DATA = DatasetConfig(train_houses=("single_room-11",), test_houses=("single_room-100",), views_per_house=60)
"""the detector probe's renders: one living room of the table's (its tv and houseplant) and one held-out room"""
PROBE_TRUNK = TrunkConfig(epochs=2, batch_size=32)
PROBE_DETECTOR = DetectorConfig(epochs=10, batch_size=32)
PROBE_A2C = dict(total_steps=2000, num_envs=4, n_steps=10, max_steps=40, seed=0)
"""the policy probes' A2C at its smallest: 50 updates of 4 x 10 steps, episodes capped at 40 steps"""
PROBE_SCENES = (("probe-corridor", 2.8, ("houseplant", "tv")), ("probe-short", 2.2, ("houseplant",)))
"""(name, length in metres, targets) of the policy probes' two scenes (two scene heads, as 16obj-4scene has four)"""


def probe_house(name: str = "probe-corridor", length: float = 2.8) -> House:
    """A policy probe's scene: a 1.1 m wide corridor of a living room (about 200 poses, a tenth of
    a second to tabulate, where a generated room's 6,500 take seconds), a houseplant at its far
    end behind a coffee table that keeps the robot away (so its goal size, the 5th largest true
    box, is small enough for a tiny detector's boxes to reach: RF1-detector pays there), a tv
    along the west wall."""
    width, t = 1.1, 0.06
    walls = [Wall(Box(0.0, 0.0, width, t), "living_room"), Wall(Box(0.0, length - t, width, length), "living_room"),
             Wall(Box(0.0, t, t, length - t), "living_room"), Wall(Box(width - t, t, width, length - t), "living_room")]
    objects = [PlacedObject("houseplant", width / 2, length - 0.27, 270),
               PlacedObject("coffee_table", width / 2, length - 0.73, 270), PlacedObject("tv", 0.22, 0.7, 0)]
    return House(width, length, [Room("room", "living_room", Box(0.0, 0.0, width, length))], walls, objects,
                 RobotStart(width / 2 + 0.1, 0.35, 1), name=name).validate()


def _probe_detector() -> tuple[dict, dict]:
    """The detector's training (`train_detector`) at its smallest: 60 views of a training and of a
    held-out room, two trunk epochs, ten of the heads (docs/ARCHITECTURE.md, Validity). Its report
    without the wall times."""
    nets, record = train_detector(PROBE_BUDGET, PROBE_DATA, PROBE_TRUNK, PROBE_DETECTOR)
    return nets, {"report": {k: v for k, v in record["report"].items() if k != "seconds"}}


def _probe_policy(method: str) -> tuple[dict, dict]:
    """2,000 steps of a method's A2C training (`train_a2c`, `training_record`) on the tables that
    the probe's detector (trained first, inside the probe: what the policy sees) gives of two small
    scenes (`build_search_scene`); the record keeps the losses too (docs/ARCHITECTURE.md, Validity)."""
    net = _probe_detector()[0]["detector"]
    scenes = [build_search_scene(net, probe_house(name, length), targets, name=name)
              for name, length, targets in PROBE_SCENES]
    cfg = A2CConfig(**TRAINED[method], **PROBE_A2C)
    policy_net, history = train_a2c(cfg, scenes, PROBE_BUDGET, desc="probe")
    losses = {k: history[k] for k in ("policy_loss", "value_loss", "entropy")}
    return {"net": policy_net}, training_record(cfg, history) | {"losses": losses}


def family(key: str) -> Family:
    """The trainer family of a model: "detector" (chapter 2's object recognition module) or a
    trained method of `TRAINED` (one per reward and exploration)."""
    if key == "detector":
        return Family("rfv/detector", _probe_detector)
    if key not in TRAINED:
        raise ValueError(f"unknown Table 2.1 model {key!r}; known: detector, {', '.join(TRAINED)}")
    return Family(f"rfv/{key}", functools.partial(_probe_policy, key))


def families() -> list[Family]:
    """Every trainer family of the chapter (`python -m vgpl_edu validity` runs their probes)."""
    return [family("detector"), *(family(m) for m in TRAINED)]


def manifest_family(meta: dict) -> Family:
    """The family of a shipped model from its manifest: "detector", or the method of a policy's
    name ("<method>-seed<N>"), checked against its A2C config's reward and exploration."""
    name = meta.get("name")
    if name == "detector":
        return family("detector")
    method, _, seed = str(name).rpartition("-seed")
    if method not in TRAINED or not seed.isdigit():
        raise ValueError(f"shipped model {name!r} is neither the detector nor '<method>-seed<N>' of a method of "
                         f"{', '.join(TRAINED)}")
    a2c = (meta.get("config") or {}).get("a2c", {})
    wanted = asdict(A2CConfig(**TRAINED[method]))
    if (a2c.get("reward"), a2c.get("exploration")) != (wanted["reward"], wanted["exploration"]):
        raise ValueError(f"shipped model {name!r}: its config's reward / exploration ({a2c.get('reward')!r}, "
                         f"{a2c.get('exploration')!r}) are not those of method {method!r}")
    return family(method)


def _context(scene: SearchScene):
    """The world context (lattice, true areas, goals) of a scene's house."""
    return ObjectSearchEnv(scene.house, target=scene.targets, action_set="search8", backend="tabulated",
                           observation=("depth10",)).ctx


def detector_auc(scenes: list[SearchScene], min_area: int = 30) -> float:
    """The detector's presence ROC AUC over every (target, pose) of the scenes: positives where the
    target's true visible area is at least `min_area` pixels, negatives where it is 0."""
    scores, truth = [], []
    for sc in scenes:
        ctx = _context(sc)
        for j, t in enumerate(sc.targets):
            area = ctx.table.areas[:, label_of(t)]
            keep = (area >= min_area) | (area == 0)
            scores.append(sc.presence[j][keep])
            truth.append(area[keep] > 0)
    return round(roc_auc(np.concatenate(scores), np.concatenate(truth)), 4)


# ---------------------------------------------------------------- the table
def test_tasks(scenes: list[SearchScene], episodes_per_target: int) -> list[dict]:
    """The fixed test list (Sec. 2.4.2): `episodes_per_target` episodes of every (scene, target);
    episode i starts where the env seeded EVAL_SEED + i draws it, the same for every method."""
    return [{"house": h, "target": t} for h, sc in enumerate(scenes) for t in sc.targets
            for _ in range(episodes_per_target)]


def evaluate_method(method: str, net, scenes: list[SearchScene], budget: str, seed: int = 0) -> EvaluationResult:
    """One method (the policy of one training seed, or the random walk) on the fixed test list,
    all episodes at once in one vector env (`evaluate`): the starts are the same for every
    method and seed (EVAL_SEED), the actions are sampled with the training seed."""
    s = Table21Scale.at(budget)
    tasks = test_tasks(scenes, s.episodes_per_target)
    env = search_env(scenes, num_envs=len(tasks), reward="none", max_steps=s.max_steps, autoreset_mode="next_step")
    actor = RandomPolicy.for_env(env, seed=seed) if method == "random walk" else A2CPolicy(net, seed=seed)
    result = evaluate(actor, env, episodes=len(tasks), seed=EVAL_SEED, tasks=tasks, method=method, progress=False)
    env.close()
    return result


def summarize(result: EvaluationResult) -> dict:
    """AL (average length of the successful episodes, None if none succeeded) and SR of an evaluation."""
    s = result.summary()
    al = s["AS"]
    return {"AL": None if al != al else float(al), "SR": float(s["SR"]), "episodes": int(s["episodes"])}


# ---------------------------------------------------------------- playback (the notebook's animation)
def shown_episode(result: EvaluationResult) -> int:
    """The test episode a notebook shows of a method: the first of the fixed list that `result`
    solves (0 if it solves none). Episode i starts from the same pose for every method and seed
    (`evaluate_method`), so the other methods' episode i is their run from the same start."""
    return next((r.episode for r in result.records if r.success), 0)


def episode_records(scenes: list[SearchScene], record: EpisodeRecord, max_steps: int | None = None,
                    reward: str | None = "ours", k: float = A2CConfig.k) -> list[StepRecord]:
    """One test episode of `evaluate_method` on `scenes` as `vgpl_edu.playback` records (one per
    step, the start included), for `plotting.animate_episode`.

    The map shows the episode's scene with the target outlined and its goal poses; the views are
    the camera's; Phi is the target's true share of the view; the goal test is the env's. The test
    env pays no reward, so `reward` ("ours", "RF2" or "RF1") gives the rewards that reward function
    would pay along this path, as training paid them: "ours" and "RF2" on the detector's box areas
    of the scene, k per unit of image share (the A2C default, `A2CConfig.k`), the record of "ours"
    starting with the view at the start; None gives no reward (the captions then show none).
    max_steps keeps the first max_steps actions.
    """
    if not 0 <= record.house < len(scenes):
        raise ValueError(f"record.house {record.house} is not a scene index; there are {len(scenes)} scenes")
    scene = scenes[record.house]
    if record.target not in scene.targets:
        raise ValueError(f"record.target {record.target!r} is not a target of scene {scene.name!r}")
    if max_steps is not None and max_steps < 0:
        raise ValueError(f"max_steps must be >= 0 or None; got {max_steps!r}")
    path = [int(p) for p in record.path]
    env = ObjectSearchEnv(scene.house, target=record.target, action_set="search8", backend="tabulated",
                          observation=("depth10",))
    goals, is_goal, _ = env.ctx.goals(record.target)
    rewards = None
    if reward is not None:
        areas = scene.areas[scene.targets.index(record.target)][path]
        rewards = reward_sequence(reward, areas, k / scene.image_pixels, at_goal=is_goal[path])[1:]
    return house_records(scene.house, env.lattice, path, record.target, goals=goals, is_goal=is_goal,
                         camera=env.camera, rewards=rewards, max_steps=max_steps)


def seed_row(per_seed: list[dict]) -> dict:
    """A row's numbers from one `summarize` per training seed: AL and SR as the mean over the
    seeds, their 95% bootstrap intervals over them (`AL_ci`, `SR_ci`) and the per-seed values
    (`AL_seeds`, `SR_seeds`); AL over the seeds with a success (None for the others)."""
    row = seed_fields("AL", [r["AL"] for r in per_seed], digits=1) | seed_fields("SR", [r["SR"] for r in per_seed])
    row["episodes"] = per_seed[0]["episodes"]  # per seed: the fixed test list
    row["n_seeds"] = len(per_seed)
    return row


def mean_curve(curves: list[dict], warmup: int) -> dict:
    """The training curves of the seeds as one: per window the mean SR and AL over the seeds
    that have a value there, plus each seed's SR (`SR_seeds`). Windows that start before
    `warmup` environment steps are left out: until every env has run one capped episode
    (num_envs x max_steps steps), only successes can have ended, so their success rate is 1 by
    construction."""
    def mean(values):
        values = [v for v in values if v is not None]
        return round(float(np.mean(values)), 4) if values else None

    steps = curves[0]["steps"]
    keep = [i for i in range(len(steps)) if (steps[i - 1] if i else 0) >= warmup]
    pick = lambda values: [values[i] for i in keep]  # noqa: E731
    return {"steps": pick(steps), "SR": pick([mean(v) for v in zip(*(c["SR"] for c in curves))]),
            "AL": pick([mean(v) for v in zip(*(c["AL"] for c in curves))]),
            "SR_seeds": [pick(c["SR"]) for c in curves], "warmup_steps": warmup}


def _trained(budget: str, options, cache: dict) -> tuple:
    """What `train_models` and `run` share: the training seeds, the budget's detector (its
    network, report and cache key), every scenario's scene tables (built into `cache`), and the
    policies the model cache lacked trained on `options`' executor (how many: the last item)."""
    seeds = train_seeds(budget, options)
    net, report, detector_key = detector(budget)
    where = {} if options is None else {"executor": options.executor, "workers": options.workers}
    tables = {scenario: scene_tables(net, scenario, cache) for scenario in SCENARIOS}
    return seeds, net, report, detector_key, tables, train_missing(budget, tables, detector_key, seeds, **where)


def train_models(budget: str | None = None, options=None) -> int:
    """Train (or find in the model cache) the detector and every policy of the table, each looked
    up once so that `reproduce --ship` ships them all; nothing is tested. Returns how many trained."""
    budget = get_budget(budget)
    seeds, _, _, detector_key, tables, trained = _trained(budget, options, {})
    for scenario, scenes in tables.items():
        for seed in seeds:
            for method in TRAINED:
                policy(method, budget, scenario, scenes, detector_key, seed)
    return trained


def _test_seeds(method: str, nets: list | None, scenes: list[SearchScene], budget: str, seeds: tuple[int, ...]
                ) -> list[dict]:
    """One row's test, a job of `run`: `summarize` of each training seed's policy (`nets`, None for
    the random walk) on the fixed test list of `scenes`."""
    nets = nets or [None] * len(seeds)
    return [summarize(evaluate_method(method, net, scenes, budget, seed)) for net, seed in zip(nets, seeds)]


def run(budget: str | None = None, options=None) -> tuple[list[dict], list[int], dict]:
    """Rows (method, scenario, AL, SR with intervals over the training seeds, ...) of Table 2.1
    and of the shifted-sensor stand-in, and {"ablation": rows of the RF1-detector ablation,
    "rf1_goals": the detector's goal states per target, "detector": its held-out scores}. The
    policies train, and the rows are tested (a job per row, the largest first), on `options'`
    executor; the rows do not depend on where."""
    budget = get_budget(budget)
    rows, ablation, cache = [], [], {}
    seeds, net, report, detector_key, tables, _ = _trained(budget, options, cache)
    where = {} if options is None else {"executor": options.executor, "workers": options.workers}
    todo = []  # (row, records, job arguments)
    for scenario in (*SCENARIOS, SHIFTED):
        shifted = scenario == SHIFTED
        scenes = scene_tables(net, scenario, cache)
        auc = detector_auc(scenes)
        for method in SHIFTED_METHODS if shifted else METHODS + ABLATION:
            nets, records = None, []
            if method in TRAINED:
                trained_on = "1obj-1scene" if shifted else scenario  # the shifted scene is only tested
                nets = []
                for seed in seeds:
                    agent, extra = policy(method, budget, trained_on, tables[trained_on], detector_key, seed)
                    nets.append(agent)
                    records.append(extra)
            todo.append(({"method": method, "scenario": scenario, "detector_auc": auc}, records,
                         (method, nets, scenes, budget, seeds)))
    size = lambda i: -len(test_tasks(todo[i][2][2], 1))  # noqa: E731  (the most test episodes first)
    order = sorted(range(len(todo)), key=size)
    results = dict(zip(order, run_jobs(_test_seeds, [todo[i][2] for i in order], desc="row tests", **where)))
    for i, (head, records, _) in enumerate(todo):
        method, scenario = head["method"], head["scenario"]
        row = {"method": method, "scenario": scenario} | seed_row(results[i]) | {"detector_auc": head["detector_auc"]}
        if records:
            row |= {"train_steps": records[0]["train_steps"],
                    "train_seconds": round(float(np.mean([r["train_seconds"] for r in records])), 1)}
            if scenario != SHIFTED:
                cfg = a2c_config(method, budget, scenario, seeds[0])
                row["curve"] = mean_curve([r["curve"] for r in records], cfg.num_envs * cfg.max_steps)
        (ablation if method in ABLATION else rows).append(_ordered(row))
    data, _, _ = detector_configs(budget)
    return rows, list(seeds), {"ablation": ablation,
                               "rf1_goals": rf1_goals(scene_tables(net, "16obj-4scene", cache)),
                               "detector": detector_scores(report, data.train_houses)}


def rf1_goals(scenes: list[SearchScene]) -> list[dict]:
    """Per target: its true goal poses, the RF1-detector ablation's goal states (the detector's
    box at least the goal size) and how many of those are true goals."""
    out = []
    for sc in scenes:
        ctx = _context(sc)
        for j, t in enumerate(sc.targets):
            detected, true = sc.detected_goal[j], ctx.goals(t)[1]
            out.append({"scene": sc.name, "target": t, "goal_area": float(sc.goal_area[j]),
                        "true_goals": int(true.sum()), "detected_goals": int(detected.sum()),
                        "detected_and_true": int((detected & true).sum())})
    return out


def _ordered(row: dict) -> dict:
    first = ("method", "scenario", "AL", "AL_ci", "SR", "SR_ci", "episodes", "n_seeds", "AL_seeds", "SR_seeds",
             "train_steps", "train_seconds", "detector_auc")
    return {k: row[k] for k in first if k in row} | {k: v for k, v in row.items() if k not in first}


# ---------------------------------------------------------------- the dissertation's numbers
def _diss(scenario: str, values: dict) -> list[dict]:
    return [{"method": m, "scenario": scenario, "AL": al, "SR": sr} for m, (al, sr) in values.items()]


DISSERTATION = tuple(
    # Table 2.1; RF2 "-": did not converge / trapped; RF1, RF2 "~": not tested beyond 1 obj in 1 scene
    _diss("1obj-1scene", {"random walk": (2050.3, 0.600), "RF1": (2880.2, 0.500), "RF2": (None, 0.0),
                          "ours-high": (1957.6, 0.800), "ours-low": (52.9, 1.000)})
    + _diss("4obj-1scene", {"random walk": (1911.6, 0.725), "RF1": (None, None), "RF2": (None, None),
                            "ours-high": (1643.2, 0.925), "ours-low": (30.1, 0.750)})
    + _diss("16obj-4scene", {"random walk": (2057.6, 0.843), "RF1": (None, None), "RF2": (None, None),
                             "ours-high": (1430.7, 0.875), "ours-low": (593.0, 0.750)})
    # Table 2.2 (the real turtle-bot in a conference room), beside our shifted-sensor stand-in
    + _diss(SHIFTED, {"random walk": (820.9, 0.990), "ours-high": (176.8, 1.000), "ours-low": (63.3, 1.000)}))


def interval(row: dict | None, key: str) -> str:
    """A row's `key` ("AL" or "SR") as text with its 95% interval over the seeds, e.g. "0.93 [0.88,
    0.97]"; "-" where it is undefined (AL with no success), the value alone where the interval is
    a point, "not run" for no row."""
    if row is None:
        return "not run"
    return interval_text(row.get(key), row.get(f"{key}_ci"), "{:.0f}" if key == "AL" else "{:.2f}")


def summary_table(result: dict, key: str = "rows") -> SummaryTable:
    """A result's rows (`key` "rows", or "ablation") as a table: AL and SR with their 95% intervals
    over the training seeds beside the dissertation's, the seeds and the training seconds."""
    theirs = {(r["method"], r["scenario"]): r for r in result["dissertation"]}
    rows = []
    for r in result.get(key, []):
        d = theirs.get((r["method"], r["scenario"]), {})
        rows.append({"scenario": r["scenario"], "method": r["method"], "AL [95% CI]": interval(r, "AL"),
                     "AL (diss.)": d.get("AL"), "SR [95% CI]": interval(r, "SR"), "SR (diss.)": d.get("SR"),
                     "seeds": r.get("n_seeds"), "train s": r.get("train_seconds")})
    return SummaryTable(rows)


def format(result: dict) -> str:
    """Our table (means over the training seeds with 95% intervals) beside the dissertation's,
    the ablation, the detector's goal states and its held-out scores, and the claims."""
    note = ("(diss.) '-' for RF1 / RF2 beyond 1 obj in 1 scene: not tested there; for RF2 AL: never succeeded; "
            "1obj-multiroom is ours. "
            f"{SHIFTED}: ours in the shifted-palette, noisy scene beside Table 2.2 (a real robot). "
            "train s: seconds per training (mean over the seeds).")
    out = f"{summary_table(result)}\n{note}"
    if result.get("ablation"):
        out += ("\n\nAblation: RF1-detector = RF1 paid where the detector's box reaches the goal size (the 5th "
                f"largest true box), not at the task's goal states\n{summary_table(result, 'ablation')}")
    if result.get("rf1_goals"):
        g = result["rf1_goals"]
        hit = sum(r["detected_and_true"] > 0 for r in g)
        out += (f"\nRF1-detector's goal test: {sum(r['detected_goals'] > 0 for r in g)} of {len(g)} targets of "
                f"16obj-4scene have a detected goal state at all, {hit} of them one that is a true goal")
    det = result.get("detector", {}).get("splits")
    if det:
        out += "\nThe detector (presence AUC / accuracy): " + "; ".join(
            f"{name} {v['auc']:.2f} / {v['accuracy']:.2f} ({v['n']} pairs)" for name, v in det.items())
    found = claims(result)
    if found:
        out += "\n\nClaims, on the 95% intervals over the training seeds:\n" + format_claims(found)
    sensor = sensor_claims(result)
    if sensor:
        out += "\n" + format_claims(sensor)
    return out


# ---------------------------------------------------------------- the claims of Sec. 2.4.2, read off a result
def _ci_of(row: dict | None, key: str) -> list[float] | None:
    """A row's 95% interval of `key` (the value twice for a row without one), None if undefined."""
    if row is None or row.get(key) is None:
        return None
    return row.get(f"{key}_ci") or [row[key], row[key]]


def _curve_means(row: dict) -> list[float]:
    """Per training seed: the mean success rate of its training episodes over the curve's windows."""
    return [float(np.mean([v for v in sr if v is not None] or [0.0])) for sr in row["curve"]["SR_seeds"]]


def _compare(a: dict | None, b: dict | None, key: str, higher: bool = True) -> str | None:
    """`verdict` of "a's `key` above b's" (below, with higher=False) on the rows' intervals. AL is
    undefined where nothing succeeded: a method that never succeeds is the longer."""
    if a is None or b is None:
        return None
    ca, cb = _ci_of(a, key), _ci_of(b, key)
    if key == "AL" and (ca is None or cb is None):
        if ca is None and cb is None:
            return NOT_SEPARATED
        a_longer = ca is None
        return HOLDS if a_longer == higher else DOES_NOT_HOLD
    return verdict(ca, cb, higher_is_better=higher)


# the claims: (name, method a, method b, metric, a above b?, the dissertation's word); AL "below" is shorter
CLAIMS = (
    ("ours-low: shorter AL than random walk", "ours-low", "random walk", "AL", False, HOLDS),
    ("ours-high: higher SR than random walk", "ours-high", "random walk", "SR", True, HOLDS),
    ("ours-low: shorter AL than RF1", "ours-low", "RF1", "AL", False, HOLDS),
    ("RF1: higher SR than random walk", "RF1", "random walk", "SR", True, DOES_NOT_HOLD),
    ("RF2: higher SR than random walk", "RF2", "random walk", "SR", True, DOES_NOT_HOLD),
    ("ours-high: longer AL than ours-low", "ours-high", "ours-low", "AL", True, HOLDS),
    ("RF1: higher SR than RF1-detector (the ablation)", "RF1", "RF1-detector", "SR", True, None),
    ("ours-low: learns faster than RF1 (mean success of the training episodes)", "ours-low", "RF1", "curve", True,
     None),
)


def claims(result: dict) -> list[dict]:
    """The chapter's claims (Sec. 2.4.2: ours beats the baselines with fewer steps and a higher
    SR; RF1 and RF2 no better than random walk; high exploration the longer AL) judged per
    scenario on the intervals over the training seeds of a table2.1 result: each {"scenario",
    "claim", "verdict" ("holds", "not separated at this budget", "does not hold"),
    "dissertation" (its word on the claim; None where it says nothing)}. A scenario missing a
    row gives no claim on it."""
    rows = {(r["method"], r["scenario"]): r for r in result["rows"] + result.get("ablation", [])}
    out = []
    for scenario in SCENARIOS:
        for name, a, b, key, higher, theirs in CLAIMS:
            ra, rb = rows.get((a, scenario)), rows.get((b, scenario))
            if ra is None or rb is None:
                continue
            if key == "curve":
                if "curve" not in ra or "curve" not in rb:
                    continue
                word = verdict(bootstrap_ci(_curve_means(ra)), bootstrap_ci(_curve_means(rb)))
            else:
                word = _compare(ra, rb, key, higher)
            out.append({"scenario": scenario, "claim": name, "verdict": word, "dissertation": theirs})
    return out


def sensor_claims(result: dict) -> list[dict]:
    """Table 2.2's stand-in, judged on a table2.1 result: is each method's AL longer through the
    shifted sensor than through the training camera, on the intervals over the seeds?"""
    rows = {(r["method"], r["scenario"]): r for r in result["rows"]}
    out = []
    for method in SHIFTED_METHODS:
        before, after = rows.get((method, "1obj-1scene")), rows.get((method, SHIFTED))
        if before and after:
            out.append({"method": method, "claim": f"{method}: longer AL through the shifted sensor",
                        "verdict": _compare(after, before, "AL", True),
                        "AL": [before["AL"], after["AL"]], "SR": [before["SR"], after["SR"]]})
    return out


def format_claims(items: list[dict]) -> str:
    """One line per claim: scenario, claim, our verdict, the dissertation's word."""
    lines = []
    for c in items:
        where = f"{c['scenario']}: " if "scenario" in c else ""
        theirs = "" if c.get("dissertation") is None else f" (dissertation: {c['dissertation']})"
        lines.append(f"{where}{c['claim']}: {c['verdict']}{theirs}")
    return "\n".join(lines)
