"""Table 2.1 (and a stand-in for Table 2.2): rewards from visual understanding, chapter 2.

Scenes are single-room houses, two living rooms and two kitchens (the dissertation's
AI2-THOR scenes are kitchens and living rooms), each with four targets. Three scenarios:

- 1obj-1scene: the first target of the first scene;
- 4obj-1scene: the four targets of the first scene, one model;
- 16obj-4scene: the 16 targets of the four scenes, one model with four scene-specific heads.

Five methods: random walk; A2C with reward function 1 (+10 at a goal, -0.01 elsewhere);
with reward function 2 (k a_t every step); with ours (k a_t when a_t beats the episode's
record) at high and at low exploration (two entropy weights). Every reward comes from the
detector (the object recognition module): a_t is its box area, and RF1's goal is where its
box is at least the goal size (the 5th largest true box of the target, Sec. 2.3.2). The
detector is trained once per budget on rendered houses that include these scenes (as the
dissertation trained its detector on its scenes' images) and cached under
data/checkpoints/reward_from_vision/<budget>/ with the policies. Success, and the end of a
training episode, is the ground-truth goal test (the target's visible area at least the 5th
largest).

Ablation ("ablation" in the JSON): "RF1-true", RF1 paid at the true goal poses (the
simulator's goal test, which a real robot does not have), in the three scenarios: whether
RF1's trouble is its sparsity or the detector's goal test.

Test (Sec. 2.4.2): 10 episodes per target from random starts (the same starts for every
method), an episode ends at a goal pose or after 5000 steps; AL = average length of the
successful episodes, SR = success rate. The smoke budget cuts the cap to 200 steps and the
episodes to 2 per target; lesson and paper keep 10 episodes and the 5000-step cap.

Table 2.2 stand-in ("1obj-1scene-shifted"): the 1obj-1scene models tested in the same scene
seen through a camera with a shifted palette and pixel noise (`vgpl_edu.world.sensor`),
never seen in training: view features, detector maps recomputed on the shifted views.
"""
from __future__ import annotations

import json
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..agents.a2c import A2CConfig, evaluate_a2c, load_a2c, save_a2c, train_a2c
from ..agents.common import read_checkpoint_config, save_checkpoint
from ..agents.search_tables import SceneTables, build_scene_tables, evaluate_tables, random_walk, summarize
from ..budget import get_budget
from ..envs.object_search import ObjectSearchEnv
from ..evaluation import SummaryTable
from ..utils.io import atomic_write_json
from ..vision.dataset import DatasetConfig, house_from_key
from ..vision.detector import DetectorConfig, SiameseDetector, TrunkConfig, fit_detector, load_detector, roc_auc
from ..world.camera import CameraConfig
from ..world.catalog import label_of
from ..world.sensor import SensorShift

NAME = "table2.1"
DESCRIPTION = ("Object search with rewards from the detector: random walk, RF1, RF2, ours (high / low "
               "exploration) in 1 / 4 / 16 objects and 1 / 4 scenes (AL, SR); '-shifted': Table 2.2 stand-in")
CHECKPOINTS = Path(__file__).resolve().parents[2] / "data" / "checkpoints" / "reward_from_vision"

SCENES: dict[str, tuple[str, ...]] = {  # house key -> its four targets
    "single_room-11": ("tv", "sofa", "coffee_table", "houseplant"),  # living room
    "single_room-14": ("tv", "sofa", "floor_lamp", "bookshelf"),  # living room
    "single_room-1": ("fridge", "stove", "microwave", "toaster"),  # kitchen
    "single_room-6": ("fridge", "stove", "kitchen_sink", "microwave"),  # kitchen
}
_FIRST = next(iter(SCENES))
SCENARIOS: dict[str, dict[str, tuple[str, ...]]] = {
    "1obj-1scene": {_FIRST: SCENES[_FIRST][:1]},
    "4obj-1scene": {_FIRST: SCENES[_FIRST]},
    "16obj-4scene": dict(SCENES),
}
SHIFTED = "1obj-1scene-shifted"
METHODS = ("random walk", "RF1", "RF2", "ours-high", "ours-low")
TRAINED = {"RF1": dict(reward="RF1"), "RF2": dict(reward="RF2"),
           "ours-high": dict(reward="ours", exploration="high"), "ours-low": dict(reward="ours", exploration="low"),
           "RF1-true": dict(reward="RF1-true")}
ABLATION = ("RF1-true",)  # RF1 at the simulator's goal poses, beside the table
SHIFTED_METHODS = ("random walk", "ours-high", "ours-low")  # Table 2.2's methods
SENSOR = SensorShift(hue_deg=40.0, saturation=0.7, brightness=0.85, noise_std=10.0, seed=0)
EVAL_SEED = 2024  # test starts, the same for every method
WORKERS = int(os.environ.get("VGPL_WORKERS", min(2, os.cpu_count() or 1)))  # policies trained at once


@dataclass(frozen=True)
class Scale:
    """How much to train and test at a budget."""

    train_steps: dict  # scenario -> environment steps of A2C training
    episodes_per_target: int  # test episodes per target
    max_steps: int  # test episode cap (5000 in the dissertation)


SCALES = {
    "smoke": Scale({"1obj-1scene": 2_000, "4obj-1scene": 2_000, "16obj-4scene": 4_000}, 2, 200),
    "lesson": Scale({"1obj-1scene": 200_000, "4obj-1scene": 300_000, "16obj-4scene": 500_000}, 10, 5000),
    "paper": Scale({"1obj-1scene": 1_000_000, "4obj-1scene": 1_500_000, "16obj-4scene": 3_000_000}, 10, 5000),
}


def a2c_config(method: str, budget: str, scenario: str) -> A2CConfig:
    """The A2C configuration of a trained method (the same hyperparameters for every reward)."""
    return A2CConfig(**TRAINED[method], total_steps=SCALES[budget].train_steps[scenario], seed=0)


# ---------------------------------------------------------------- the detector, once per budget
def detector_configs(budget: str) -> tuple[DatasetConfig, TrunkConfig, DetectorConfig]:
    """The detector's data (the budget's houses plus the four scenes), trunk and training."""
    base = DatasetConfig.at_budget(budget)
    houses = tuple(dict.fromkeys(base.train_houses + tuple(SCENES)))
    return (DatasetConfig.at_budget(budget, train_houses=houses), TrunkConfig.at_budget(budget),
            DetectorConfig.at_budget(budget))


def _matches(path: Path, config: dict) -> bool:
    """A checkpoint exists and was made with this config."""
    if not path.exists() or not path.with_suffix(".json").exists():
        return False
    try:
        return read_checkpoint_config(path)["config"] == json.loads(json.dumps(config))
    except (ValueError, KeyError, json.JSONDecodeError):
        return False


def detector(budget: str) -> tuple[SiameseDetector, dict]:
    """The budget's detector (trained on first use and cached) and its report (`fit_detector`)."""
    data, trunk_cfg, cfg = detector_configs(budget)
    path = CHECKPOINTS / budget / "detector.pt"
    cam = CameraConfig()
    config = {"detector": asdict(cfg), "trunk": asdict(trunk_cfg), "image_shape": [cam.height, cam.width],
              "data": asdict(data)}
    report_path = path.with_name("detector_report.json")
    if _matches(path, config) and report_path.exists():
        return load_detector(path), json.loads(report_path.read_text())
    net, report = fit_detector(budget, data=data, trunk_cfg=trunk_cfg, cfg=cfg)
    save_checkpoint(path, {"detector": net}, config)  # the layout `load_detector` reads
    atomic_write_json(report_path, report)
    return net, report


# ---------------------------------------------------------------- scenes and policies
def scene_tables(net: SiameseDetector, scenario: str, cache: dict | None = None) -> list[SceneTables]:
    """The tables of a scenario's scenes and targets; the "-shifted" scenario's views are seen
    through the shifted sensor. Each scene is built once per `cache` (with all its targets)."""
    shifted = scenario == SHIFTED
    cache = {} if cache is None else cache
    out = []
    for key, targets in SCENARIOS["1obj-1scene" if shifted else scenario].items():
        if (key, shifted) not in cache:
            cache[key, shifted] = build_scene_tables(net, house_from_key(key), SCENES[key], name=key,
                                                     view_transform=SENSOR if shifted else None)
        out.append(cache[key, shifted].select(targets))
    return out


def _policy_job(method: str, budget: str, scenario: str, scenes: list[SceneTables],
                detector_config: dict) -> tuple[Path, A2CConfig, dict, bool]:
    """Where a trained method's checkpoint lives, its config and meta, and whether the cache
    already holds it (made with the same config, scenes and detector)."""
    cfg = a2c_config(method, budget, scenario)
    path = CHECKPOINTS / budget / scenario / f"{method}.pt"
    meta = {"scenes": {s.name: list(s.targets) for s in scenes}, "detector": detector_config}
    shape = {"feature_dim": scenes[0].feature_dim, "num_scenes": len(scenes), "num_actions": scenes[0].num_actions}
    return path, cfg, meta, _matches(path, {"a2c": asdict(cfg), "shape": shape} | meta)


def _train_and_save(path: Path, cfg: A2CConfig, scenes: list[SceneTables], meta: dict, budget: str,
                    desc: str) -> dict:
    """Train one policy and save it with its training record (`extra`); runs in a worker process too."""
    start = time.perf_counter()
    net, history = train_a2c(cfg, scenes, budget, desc=desc)
    extra = {"train_seconds": round(time.perf_counter() - start, 1), "train_steps": cfg.total_steps,
             "train_episodes": len(history["success"]),
             "train_success_last": round(float(np.mean(history["success"][-500:] or [0.0])), 4)}
    save_a2c(path, net, cfg, extra, meta)
    return extra


def policy(method: str, budget: str, scenario: str, scenes: list[SceneTables], detector_config: dict):
    """A trained method's network and its training record: loaded from the cache if it was made
    with the same config, scenes and detector, else trained now and saved."""
    path, cfg, meta, cached = _policy_job(method, budget, scenario, scenes, detector_config)
    if not cached:
        _train_and_save(path, cfg, scenes, meta, budget, f"{scenario} {method}")
    net, _, extra = load_a2c(path)
    return net, extra


def train_missing(budget: str, tables: dict[str, list[SceneTables]], detector_config: dict,
                  workers: int | None = None) -> int:
    """Train every policy of the table that the cache lacks, `workers` at a time in separate
    processes (default `WORKERS`: one per core, at most 2; each training uses one thread), the
    longest first. Returns how many were trained."""
    jobs = []
    for scenario, scenes in tables.items():
        for method in TRAINED:
            path, cfg, meta, cached = _policy_job(method, budget, scenario, scenes, detector_config)
            if not cached:
                jobs.append((cfg.total_steps * len(scenes), (path, cfg, scenes, meta, budget, f"{scenario} {method}")))
    jobs = [args for _, args in sorted(jobs, key=lambda j: -j[0])]
    workers = max(1, min(WORKERS if workers is None else int(workers), len(jobs)))
    if workers == 1:
        for args in jobs:
            _train_and_save(*args)
        return len(jobs)
    print(f"training {len(jobs)} policies, {workers} at a time in worker processes", flush=True)
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        for future in [pool.submit(_train_and_save, *args) for args in jobs]:
            future.result()  # re-raises a worker's error here
    return len(jobs)


def detector_auc(scenes: list[SceneTables], min_area: int = 30) -> float:
    """The detector's presence ROC AUC over every (target, pose) of the scenes: positives where the
    target's true visible area is at least `min_area` pixels, negatives where it is 0."""
    scores, truth = [], []
    for sc in scenes:
        env = ObjectSearchEnv(house_from_key(sc.name), target=sc.targets, action_set="search8", backend="tabulated",
                              observation=("depth10",))
        for j, t in enumerate(sc.targets):
            area = env.ctx.table.areas[:, label_of(t)]
            keep = (area >= min_area) | (area == 0)
            scores.append(sc.presence[j][keep])
            truth.append(area[keep] > 0)
    return round(roc_auc(np.concatenate(scores), np.concatenate(truth)), 4)


# ---------------------------------------------------------------- the table
def evaluate_method(method: str, agent, scenes: list[SceneTables], budget: str):
    s = SCALES[budget]
    if method == "random walk":
        return evaluate_tables(random_walk, scenes, s.episodes_per_target, s.max_steps, EVAL_SEED, method)
    return evaluate_a2c(agent, scenes, s.episodes_per_target, s.max_steps, EVAL_SEED, method=method)


def run(budget: str | None = None) -> tuple[list[dict], list[int], dict]:
    """Rows (method, scenario, AL, SR, ...) of Table 2.1 and of the shifted-sensor stand-in, and
    {"ablation": rows of the RF1-true ablation, "rf1_goals": RF1's goal states per target}."""
    budget = get_budget(budget)
    net, _ = detector(budget)
    detector_config = read_checkpoint_config(CHECKPOINTS / budget / "detector.pt")["config"]
    rows, ablation, agents, cache = [], [], {}, {}
    train_missing(budget, {scenario: scene_tables(net, scenario, cache) for scenario in SCENARIOS}, detector_config)
    for scenario in (*SCENARIOS, SHIFTED):
        shifted = scenario == SHIFTED
        scenes = scene_tables(net, scenario, cache)
        auc = detector_auc(scenes)
        for method in SHIFTED_METHODS if shifted else METHODS + ABLATION:
            row, agent = {"method": method, "scenario": scenario}, None
            if method in TRAINED:
                trained_on = "1obj-1scene" if shifted else scenario  # the shifted scene is only tested
                if (trained_on, method) not in agents:
                    agents[trained_on, method] = policy(method, budget, trained_on, scenes, detector_config)
                agent, extra = agents[trained_on, method]
                row |= {"train_steps": extra.get("train_steps"), "train_seconds": extra.get("train_seconds")}
            (ablation if method in ABLATION else rows).append(
                _ordered(summarize(evaluate_method(method, agent, scenes, budget)) | row | {"detector_auc": auc}))
    return rows, [0], {"ablation": ablation, "rf1_goals": rf1_goals(scene_tables(net, "16obj-4scene", cache))}


def rf1_goals(scenes: list[SceneTables]) -> list[dict]:
    """Per target: its true goal poses, RF1's goal states as the detector sees them (box at least
    the goal size) and how many of those are true goals."""
    out = []
    for sc in scenes:
        for j, t in enumerate(sc.targets):
            detected, true = sc.detected_goal[j], sc.is_goal[j]
            out.append({"scene": sc.name, "target": t, "goal_area": float(sc.goal_area[j]),
                        "true_goals": int(true.sum()), "detected_goals": int(detected.sum()),
                        "detected_and_true": int((detected & true).sum())})
    return out


def _ordered(row: dict) -> dict:
    keys = ("method", "scenario", "AL", "SR", "episodes", "train_steps", "train_seconds", "detector_auc")
    return {k: row[k] for k in keys if k in row}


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


def format(result: dict) -> str:
    """Our table beside the dissertation's, one block per scenario."""
    theirs = {(r["method"], r["scenario"]): r for r in result["dissertation"]}
    rows = []
    for r in result["rows"]:
        d = theirs.get((r["method"], r["scenario"]), {})
        rows.append({"scenario": r["scenario"], "method": r["method"], "AL": r["AL"], "AL (diss.)": d.get("AL"),
                     "SR": r["SR"], "SR (diss.)": d.get("SR"), "train steps": r.get("train_steps"),
                     "train s": r.get("train_seconds"), "detector AUC": r.get("detector_auc")})
    note = ("(diss.) '-' for RF1 / RF2 beyond 1 obj in 1 scene: not tested there; for RF2 AL: never succeeded. "
            f"{SHIFTED}: ours in the shifted-palette, noisy scene beside Table 2.2 (a real robot).")
    out = f"{SummaryTable(rows)}\n{note}"
    if result.get("ablation"):
        abl = [{"scenario": r["scenario"], "method": r["method"], "AL": r["AL"], "SR": r["SR"],
                "train steps": r.get("train_steps"), "train s": r.get("train_seconds")} for r in result["ablation"]]
        out += ("\n\nAblation: RF1-true = RF1 paid at the true goal poses (the simulator's goal test), not where "
                f"the detector's box reaches the goal size\n{SummaryTable(abl)}")
    if result.get("rf1_goals"):
        g = result["rf1_goals"]
        hit = sum(r["detected_and_true"] > 0 for r in g)
        out += (f"\nRF1's goal test through the detector: {sum(r['detected_goals'] > 0 for r in g)} of {len(g)} "
                f"targets have a detected goal state at all, {hit} of them one that is a true goal")
    return out
