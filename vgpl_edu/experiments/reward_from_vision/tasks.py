"""Chapter 2's search tasks: the scenes and their targets, the four scenarios and the methods, what a
budget trains and tests (`Table21Scale`), a scenario's tables from the detector (`scene_tables`) and
the fixed test list every method and seed is tested on (Sec. 2.4.2)."""
from __future__ import annotations

from dataclasses import dataclass

from ...agents.a2c import A2CPolicy, search_env
from ...agents.baselines import RandomPolicy
from ...budget import Scale
from ...envs.object_search import ObjectSearchEnv
from ...evaluation import EvaluationResult, evaluate
from ...utils.seeding import DISSERTATION_SEEDS
from ...vision.dataset import house_from_key
from ...vision.detector import SiameseDetector
from ...vision.search_scene import SearchScene, build_search_scene
from ...world.sensor import SensorShift
from ..base import weights_id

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


_SCENES: dict = {"detector": None, "houses": {}}
"""the houses' tables built in this process, of one detector at a time ("detector": its `weights_id`):
{(house key, shifted): SearchScene with all the house's targets}"""


def scene_tables(net: SiameseDetector, scenario: str) -> list[SearchScene]:
    """The tables of a scenario's scenes and targets; the "-shifted" scenario's views are seen
    through the shifted sensor. Each house's tables (seconds to build) are built once per process
    and detector, with all the house's targets, and kept while `net`'s weights stay the same."""
    shifted = scenario == SHIFTED
    weights = weights_id(net)
    if _SCENES["detector"] != weights:
        _SCENES.update(detector=weights, houses={})
    houses = _SCENES["houses"]
    out = []
    for key, targets in SCENARIOS["1obj-1scene" if shifted else scenario].items():
        if (key, shifted) not in houses:
            houses[key, shifted] = build_search_scene(net, house_from_key(key), HOUSES[key], name=key,
                                                      view_transform=SENSOR if shifted else None)
        out.append(houses[key, shifted].select(targets))
    return out


def scene_context(scene: SearchScene):
    """The world context (lattice, true areas, goals) of a scene's house."""
    return ObjectSearchEnv(scene.house, target=scene.targets, action_set="search8", backend="tabulated",
                           observation=("depth10",)).ctx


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
