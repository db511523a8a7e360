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

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..agents.a2c import A2CConfig, A2CPolicy, make_net, search_env, train_a2c
from ..agents.baselines import RandomPolicy
from ..budget import Scale, get_budget
from ..envs.object_search import ObjectSearchEnv
from ..evaluation import EvaluationResult, SummaryTable, evaluate
from ..utils.checkpoint import SHIPPED_DIR, ModelCache
from ..utils.executor import run_jobs
from ..vision.dataset import DatasetConfig, house_from_key
from ..vision.detector import DetectorConfig, SiameseDetector, Trunk, TrunkConfig, fit_detector, roc_auc
from ..vision.search_scene import SearchScene, build_search_scene
from ..world.camera import CameraConfig
from ..world.catalog import label_of
from ..world.sensor import SensorShift

NAME = "table2.1"
DESCRIPTION = ("Object search with rewards from the detector: random walk, RF1, RF2, ours (high / low "
               "exploration) in 1 / 4 / 16 objects and 1 / 4 scenes (AL, SR); '-shifted': Table 2.2 stand-in")
CHECKPOINTS = Path(__file__).resolve().parents[2] / "data" / "checkpoints" / "reward_from_vision"
SHIPPED = SHIPPED_DIR / "reward_from_vision"  # the committed models (`reproduce table2.1 --ship`)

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
EVAL_SEED = 2024  # test episode i starts from the env seeded EVAL_SEED + i: the same starts for every method
# the modules whose source trains a model: an edit to any of them retrains it (the model cache's key)
DETECTOR_CODE = ("vgpl_edu.vision.detector", "vgpl_edu.vision.dataset", "vgpl_edu.world.camera",
                 "vgpl_edu.world.generate")
POLICY_CODE = ("vgpl_edu.agents.a2c", "vgpl_edu.rewards", "vgpl_edu.vision.search_scene", "vgpl_edu.envs.vector.house",
               "vgpl_edu.envs.object_search", "vgpl_edu.envs.context", "vgpl_edu.envs.observations")


@dataclass(frozen=True)
class Table21Scale(Scale):
    """How much Table 2.1 trains and tests at a budget."""

    train_steps: dict
    """scenario -> environment steps of A2C training of each policy"""
    episodes_per_target: int
    """test episodes per target, from random starts (10 in the dissertation)"""
    max_steps: int
    """test episode cap (5000 in the dissertation)"""

    BUDGETS = {
        "smoke": {"train_steps": {"1obj-1scene": 2_000, "4obj-1scene": 2_000, "16obj-4scene": 4_000},
                  "episodes_per_target": 2, "max_steps": 200},
        "lesson": {"train_steps": {"1obj-1scene": 200_000, "4obj-1scene": 300_000, "16obj-4scene": 500_000},
                   "episodes_per_target": 10, "max_steps": 5000},
        "paper": {"train_steps": {"1obj-1scene": 1_000_000, "4obj-1scene": 1_500_000, "16obj-4scene": 3_000_000},
                  "episodes_per_target": 10, "max_steps": 5000},
        # the dissertation gives no training length for chapter 2: ten times paper, for a cluster
        "full": {"train_steps": {"1obj-1scene": 10_000_000, "4obj-1scene": 15_000_000, "16obj-4scene": 30_000_000},
                 "episodes_per_target": 10, "max_steps": 5000},
    }


def full_estimate(result: dict, seeds: int = 5) -> dict:
    """Estimated cost of Table 2.1 at `full`: each trained policy's `paper` training time (the
    committed JSON's rows and ablation rows) times the ratio of the training steps, for `seeds`
    training seeds (the detector's minutes left out). An estimate, not a measurement."""
    paper, full = Table21Scale.at("paper"), Table21Scale.at("full")
    if result["provenance"]["budget"] != "paper":
        raise ValueError(f"full_estimate needs the paper table; got a {result['provenance']['budget']!r} one")
    timed = [r for r in result["rows"] + result.get("ablation", [])
             if r.get("train_seconds") is not None and r["scenario"] in paper.train_steps]  # "-shifted" reuses models
    seconds = sum(r["train_seconds"] * full.train_steps[r["scenario"]] / paper.train_steps[r["scenario"]]
                  for r in timed)
    return {"table": NAME, "trainings": len(timed) * seeds,
            "paper_core_hours": round(sum(r["train_seconds"] for r in timed) * seeds / 3600, 2),
            "full_core_hours": round(seconds * seeds / 3600, 1),
            "basis": f"paper training times x steps ratio (10x), {seeds} training seeds"}


def a2c_config(method: str, budget: str, scenario: str) -> A2CConfig:
    """The A2C configuration of a trained method (the same hyperparameters for every reward)."""
    return A2CConfig(**TRAINED[method], total_steps=Table21Scale.at(budget).train_steps[scenario], seed=0)


# ---------------------------------------------------------------- the detector, once per budget
def detector_configs(budget: str) -> tuple[DatasetConfig, TrunkConfig, DetectorConfig]:
    """The detector's data (the budget's houses plus the four scenes), trunk and training."""
    base = DatasetConfig.at_budget(budget)
    houses = tuple(dict.fromkeys(base.train_houses + tuple(SCENES)))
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

    def train():
        net, report = fit_detector(budget, data=data, trunk_cfg=trunk_cfg, cfg=cfg)
        return {"detector": net}, {"report": report}

    cache = model_cache(budget)
    entry = cache.get_or_train("detector", config, DETECTOR_CODE, train, seed=cfg.seed)
    net = SiameseDetector(Trunk(trunk_cfg.channels), (cam.height, cam.width), cfg)
    entry.load_into(net, "detector")
    net.trunk.freeze()
    return net.eval(), entry.extra["report"], cache.key(config, DETECTOR_CODE)


# ---------------------------------------------------------------- scenes and policies
def scene_tables(net: SiameseDetector, scenario: str, cache: dict | None = None) -> list[SearchScene]:
    """The tables of a scenario's scenes and targets; the "-shifted" scenario's views are seen
    through the shifted sensor. Each scene is built once per `cache` (with all its targets)."""
    shifted = scenario == SHIFTED
    cache = {} if cache is None else cache
    out = []
    for key, targets in SCENARIOS["1obj-1scene" if shifted else scenario].items():
        if (key, shifted) not in cache:
            cache[key, shifted] = build_search_scene(net, house_from_key(key), SCENES[key], name=key,
                                                     view_transform=SENSOR if shifted else None)
        out.append(cache[key, shifted].select(targets))
    return out


def policy_config(method: str, budget: str, scenario: str, scenes: list[SearchScene], detector_key: dict) -> dict:
    """What a trained policy is keyed by in the model cache (with `POLICY_CODE`): its A2C config,
    the scenes and targets it trains on, and the detector whose outputs it sees."""
    return {"a2c": asdict(a2c_config(method, budget, scenario)), "scenes": {s.name: list(s.targets) for s in scenes},
            "detector": detector_key}


def model_cache(budget: str, scenario: str | None = None) -> ModelCache:
    """The model cache of a budget (the detector) or of a scenario's policies, with the shipped
    models of `data/models/reward_from_vision/` first (`vgpl_edu.utils.checkpoint`)."""
    sub = Path(budget) / (scenario or "")
    return ModelCache(CHECKPOINTS / sub, shipped=SHIPPED / sub)


def _train_policy(folders: tuple[Path, Path], method: str, config: dict, scenes: list[SearchScene], budget: str,
                  desc: str) -> dict:
    """Train one policy into the model cache of `folders` (its local and shipped folders), or find
    it there; runs in a worker process too (so the folders are given, not looked up)."""
    cfg = A2CConfig(**config["a2c"])

    def train():
        net, history = train_a2c(cfg, scenes, budget, desc=desc)
        return {"net": net}, {"train_steps": cfg.total_steps, "train_episodes": len(history["success"]),
                              "train_success_last": round(float(np.mean(history["success"][-500:] or [0.0])), 4)}

    return ModelCache(*folders).get_or_train(method, config, POLICY_CODE, train, seed=cfg.seed).extra


def policy(method: str, budget: str, scenario: str, scenes: list[SearchScene], detector_key: dict):
    """A trained method's network and its training record (with "train_seconds"): from the model
    cache if this config, these scenes, this detector and this code made it, else trained now."""
    config = policy_config(method, budget, scenario, scenes, detector_key)
    cache = model_cache(budget, scenario)
    if cache.lookup(method, config, POLICY_CODE) is None:
        _train_policy((cache.root, cache.shipped), method, config, scenes, budget, f"{scenario} {method}")
    entry = cache.lookup(method, config, POLICY_CODE)
    cfg = A2CConfig(**config["a2c"])
    net = entry.load_into(make_net(cfg, scenes[0].feature_dim, len(scenes)))
    return net, entry.extra | {"train_seconds": round(entry.meta["train_seconds"], 1)}


def train_missing(budget: str, tables: dict[str, list[SearchScene]], detector_key: dict,
                  workers: int | None = None, executor: str = "local") -> int:
    """Train every policy of the table that the model cache lacks, on `executor`
    (`vgpl_edu.utils.executor.run_jobs`: `workers` processes, by default one per core, at most
    2, each training on one thread; or Ray tasks), the longest first. Returns how many were
    trained."""
    jobs = []
    for scenario, scenes in tables.items():
        cache = model_cache(budget, scenario)
        for method in TRAINED:
            config = policy_config(method, budget, scenario, scenes, detector_key)
            if cache.lookup(method, config, POLICY_CODE) is None:
                jobs.append((config["a2c"]["total_steps"] * len(scenes),
                             ((cache.root, cache.shipped), method, config, scenes, budget, f"{scenario} {method}")))
    jobs = [args for _, args in sorted(jobs, key=lambda j: -j[0])]
    run_jobs(_train_policy, jobs, executor, workers, desc="policy trainings")
    return len(jobs)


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


def evaluate_method(method: str, net, scenes: list[SearchScene], budget: str, seed: int = EVAL_SEED) -> EvaluationResult:
    """One method on the fixed test list, all episodes at once in one vector env (`evaluate`)."""
    s = Table21Scale.at(budget)
    tasks = test_tasks(scenes, s.episodes_per_target)
    env = search_env(scenes, num_envs=len(tasks), reward="none", max_steps=s.max_steps, autoreset_mode="next_step")
    actor = RandomPolicy.for_env(env, seed=seed) if method == "random walk" else A2CPolicy(net, seed=seed)
    result = evaluate(actor, env, episodes=len(tasks), seed=seed, tasks=tasks, method=method, progress=False)
    env.close()
    return result


def summarize(result: EvaluationResult) -> dict:
    """AL (average length of the successful episodes) and SR of an evaluation, rounded."""
    s = result.summary()
    al = s["AS"]
    return {"AL": None if al != al else round(float(al), 1), "SR": round(float(s["SR"]), 4),
            "episodes": int(s["episodes"])}


def run(budget: str | None = None, options=None) -> tuple[list[dict], list[int], dict]:
    """Rows (method, scenario, AL, SR, ...) of Table 2.1 and of the shifted-sensor stand-in, and
    {"ablation": rows of the RF1-true ablation, "rf1_goals": RF1's goal states per target,
    "detector": the detector's report}. The policies train on `options`' executor."""
    budget = get_budget(budget)
    net, report, detector_key = detector(budget)
    rows, ablation, agents, cache = [], [], {}, {}
    where = {} if options is None else {"executor": options.executor, "workers": options.workers}
    train_missing(budget, {scenario: scene_tables(net, scenario, cache) for scenario in SCENARIOS}, detector_key,
                  **where)
    for scenario in (*SCENARIOS, SHIFTED):
        shifted = scenario == SHIFTED
        scenes = scene_tables(net, scenario, cache)
        auc = detector_auc(scenes)
        for method in SHIFTED_METHODS if shifted else METHODS + ABLATION:
            row, agent = {"method": method, "scenario": scenario}, None
            if method in TRAINED:
                trained_on = "1obj-1scene" if shifted else scenario  # the shifted scene is only tested
                if (trained_on, method) not in agents:
                    agents[trained_on, method] = policy(method, budget, trained_on, scenes, detector_key)
                agent, extra = agents[trained_on, method]
                row |= {"train_steps": extra.get("train_steps"), "train_seconds": extra.get("train_seconds")}
            (ablation if method in ABLATION else rows).append(
                _ordered(summarize(evaluate_method(method, agent, scenes, budget)) | row | {"detector_auc": auc}))
    return rows, [0], {"ablation": ablation, "rf1_goals": rf1_goals(scene_tables(net, "16obj-4scene", cache)),
                       "detector": report}


def rf1_goals(scenes: list[SearchScene]) -> list[dict]:
    """Per target: its true goal poses, RF1's goal states as the detector sees them (box at least
    the goal size) and how many of those are true goals."""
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


# ---------------------------------------------------------------- the claims of Sec. 2.4.2, read off a result
def _al(row: dict | None) -> float:
    """AL of a row, infinite where it never succeeded (or was not run)."""
    return float("inf") if row is None or row["AL"] is None else row["AL"]


def _show(row: dict | None) -> str:
    if row is None:
        return "not run"
    al = "-" if row["AL"] is None else f"{row['AL']:.1f}"
    return f"AL {al}, SR {row['SR']:.0%}"


def claims(result: dict) -> list[str]:
    """The chapter's claims, judged on a table2.1 result (so they are true of whatever run it is):
    ours-low far shorter AL than random walk at no lower SR; RF1 no better than random walk; RF2
    trapped; RF1-true (the ablation) learns; high exploration the longer AL. One line each."""
    rows = {(r["method"], r["scenario"]): r for r in result["rows"]}
    ablation = {(r["method"], r["scenario"]): r for r in result.get("ablation", [])}
    theirs = {(r["method"], r["scenario"]): r for r in result["dissertation"]}
    lines = []
    for scenario in SCENARIOS:
        rw, low, high = (rows.get((m, scenario)) for m in ("random walk", "ours-low", "ours-high"))
        if rw is None or low is None or high is None:
            lines.append(f"{scenario}: not in this result")
            continue
        lines.append(f"{scenario}: random walk {_show(rw)} (dissertation {_show(theirs.get(('random walk', scenario)))}); "
                     f"ours-high {_show(high)}; ours-low {_show(low)}")
        if low["SR"] == 0:
            lines.append("  ours-low never reached the target: the claim 'far shorter AL than random walk' is not shown here")
        else:
            ratio = _al(rw) / _al(low)
            shorter = ("far shorter" if ratio >= 3 else "shorter" if ratio >= 1.1 else
                       "about as long as" if ratio > 1 / 1.1 else "longer")
            sr = "no lower" if low["SR"] >= rw["SR"] else "a LOWER"
            than = "that of" if shorter == "about as long as" else "than"
            lines.append(f"  ours-low: AL {shorter} {than} random walk ({_al(rw):.0f} / {_al(low):.0f} = {ratio:.1f}x) "
                         f"at {sr} SR ({low['SR']:.0%} vs {rw['SR']:.0%})")
        for method in ("RF1", "RF2"):
            row = rows.get((method, scenario))
            if row is None:
                continue
            better = row["SR"] > rw["SR"] and _al(row) < _al(rw)
            if method == "RF1":
                verdict = ("better than random walk (unlike the dissertation)" if better else
                           "no better than random walk (as in the dissertation)")
            elif row["SR"] == 0:
                verdict = "never reached the target: trapped (as in the dissertation, SR 0%)"
            else:
                trapped = row["SR"] < rw["SR"] or _al(row) > _al(rw)
                verdict = ("trapped: lower SR or longer AL than random walk (as in the dissertation)" if trapped else
                           "not trapped here: SR and AL at least as good as random walk (unlike the dissertation)")
            lines.append(f"  {method}: {_show(row)}; {verdict}")
        true_goal = ablation.get(("RF1-true", scenario))
        if true_goal is not None:
            learns = true_goal["SR"] >= rw["SR"] + 0.2 and _al(true_goal) < _al(rw)
            lines.append(f"  RF1-true (paid at the true goals): {_show(true_goal)}; "
                         + ("it learns: with a goal test it can trust, RF1's sparse reward is enough here" if learns else
                            "it does not learn either: RF1's sparse reward is the trouble here"))
        if high["SR"] > 0 and low["SR"] > 0:
            lines.append(f"  high vs low exploration: AL {_al(high):.0f} vs {_al(low):.0f}, SR {high['SR']:.0%} vs "
                         f"{low['SR']:.0%} (dissertation: high exploration always the longer AL)")
    return lines


def sensor_claims(result: dict) -> list[str]:
    """Table 2.2's stand-in, judged on a table2.1 result: is each method hurt by the shifted sensor?"""
    rows = {(r["method"], r["scenario"]): r for r in result["rows"]}
    lines = []
    for method in SHIFTED_METHODS:
        before, after = rows.get((method, "1obj-1scene")), rows.get((method, SHIFTED))
        if before and after:
            hurt = after["SR"] < before["SR"] or _al(after) > 1.2 * _al(before)
            verdict = ("it does not look at the images" if method == "random walk" else
                       "no success with either camera" if before["SR"] == after["SR"] == 0 else
                       "worse through the shifted sensor" if hurt else "not hurt by the shifted sensor")
            lines.append(f"{method}: {_show(before)} with the training camera, {_show(after)} with the shifted one: "
                         f"{verdict}")
    auc = [rows.get(("random walk", sc), {}).get("detector_auc") for sc in ("1obj-1scene", SHIFTED)]
    if None not in auc:
        lines.append(f"the experiment's detector in this scene: presence AUC {auc[0]:.2f} with the training camera, "
                     f"{auc[1]:.2f} with the shifted one")
    return lines
