"""Tables 3.1 and 3.2: object search with HIEM, its ablations and the baselines (chapter 3).

Table 3.1: one relational house (a generated living room whose placement follows real-world
relations: the sofa faces the tv, so the low tv hides behind it from the room's far side), its 6
searchable targets, random starts, a 500-step cap and at most 25 low-level steps per option
(section 3.4.2). Every learned method trains once per training seed; all are tested on the same
fixed list of (target, start) pairs (`SearchTask.test_tasks`), epsilon 0.05 for the value-based
choices, A2C and OC sampling their policies. A row's SR, AS, MS, SPL and AR (gamma 0.99, Eq. 3.7)
are means over the training seeds with 95% bootstrap intervals (`SR_ci`, ...) and the per-seed
values (`SR_seeds`, ...). Oracle and Random do not train; they run with the seeds as their random
streams.

Three more rows of Table 3.1, `DQN-predicted`, `H-DQN-predicted` and `HIEM-predicted`, train and test
the same agents on chapter 4's predicted segmentation and depth (`SearchTask.images`), as the
dissertation feeds them; the rows without the suffix see the camera's ground truth. The env's
rewards and goal tests, and the intrinsic reward's goal poses, stay the true scene's.

Table 3.2: the average SPL of Random, A2C, DQN, OC, H-DQN and HIEM over 4 other generated
living rooms, each method trained anew in each house.

Each HIEM variant and H-DQN acts with the proxy low level of its training seed, pre-trained once
per (house, seed) and frozen (`hiem.train_proxy`). Models live in the model cache under
`data/checkpoints/hiem/<budget>/`, keyed by their config and valid while their trainer family
computes the same thing (`family`: one per method, the proxies and the `-predicted` rows apart;
docs/ARCHITECTURE.md, Validity); the `lesson` and `paper` models are shipped in
`data/models/hiem/<budget>/`.
"""
from __future__ import annotations

import dataclasses
import functools
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from ..agents import flat, hiem, option_critic
from ..agents.baselines import OraclePolicy, RandomPolicy
from ..agents.flat import FlatNet, FlatPolicy
from ..agents.hiem import HIEMConfig, HIEMPolicy, LowLevelNet, TrainConfig
from ..agents.option_critic import OCConfig, OptionCriticNet, OptionCriticPolicy
from ..agents.search import IMAGES, SearchTask
from ..budget import Scale
from ..envs import context
from ..evaluation import EvaluationResult, evaluate
from ..playback import StepRecord, house_records
from ..utils import TorchThreads
from ..utils.checkpoint import SHIPPED_DIR, CacheEntry, ModelCache
from ..utils.executor import run_jobs
from ..utils.seeding import DISSERTATION_SEEDS
from ..utils.stats import bootstrap_ci, interval_text, seed_fields, verdict
from ..utils.validity import Family
from ..vision import segdepth
from ..vision.segdepth import SegDepthConfig
from ..world.generate import generate_house
from ..world.layout import House

CHECKPOINTS = Path(__file__).resolve().parents[2] / "data" / "checkpoints" / "hiem"
SHIPPED = SHIPPED_DIR / "hiem"  # the committed models (`reproduce table3.1 --ship`)
TEST_EPSILON = 0.05  # the value-based choices at test time (high level, low levels, DQN, OC's options)
TEST_SEED = 331  # draws the fixed test list (target, start) of a house
METRICS = ("SR", "AS", "MS", "SPL", "AR")

HOUSE_3_1 = 2  # generate_house(2, "single_room", ("living_room",)): 6 searchable targets, the sofa facing the tv
HOUSES_3_2 = (3, 6, 9, 11)  # 4 other generated living rooms, 5-6 targets each (Table 3.2's "4 random environments")

# method -> the HIEM variant it is (None: not HIEM's agent)
VARIANT_OF = {"H-DQN": "h-DQN", "HIEM-proxy": "HIEM-proxy", "HIEM-low": "HIEM-low", "HIEM-term": "HIEM-term",
              "HIEM": "HIEM"}
LEARNED = ("A2C", "DQN", "OC", *VARIANT_OF)
PREDICTED = "-predicted"  # a method's suffix for its row on chapter 4's predicted images
METHODS_PREDICTED = ("DQN-predicted", "H-DQN-predicted", "HIEM-predicted")
SEGMENTER_BUDGET = {"smoke": "smoke", "lesson": "paper", "paper": "paper", "full": "full"}
"""which of chapter 4's networks predicts the images at a budget (`lesson` uses the shipped `paper` one)"""
METHODS_3_1 = ("Oracle", "Random", "A2C", "DQN", "OC", "H-DQN", "HIEM-proxy", "HIEM-low", "HIEM-term", "HIEM",
               *METHODS_PREDICTED)
METHODS_3_2 = ("Random", "A2C", "DQN", "OC", "H-DQN", "HIEM")


def house(seed: int):
    """A generated relational living room (`vgpl_edu.world.generate`)."""
    return generate_house(seed, preset="single_room", room_types=("living_room",))


def split(method: str) -> tuple[str, str]:
    """(the agent, where its images come from): "HIEM-predicted" -> ("HIEM", "predicted")."""
    if method.endswith(PREDICTED):
        return method[:-len(PREDICTED)], "predicted"
    return method, "ground_truth"


def is_learned(method: str) -> bool:
    return split(method)[0] in LEARNED


def uses_proxy(method: str) -> bool:
    """HIEM's variants (but HIEM-proxy) and H-DQN act with a pre-trained proxy low level."""
    return split(method)[0] in VARIANT_OF and split(method)[0] != "HIEM-proxy"


def proxy_of(method: str) -> str:
    """The proxy a method acts with: "proxy", or "proxy-predicted" on predicted images."""
    return "proxy" + (PREDICTED if split(method)[1] == "predicted" else "")


def proxies(methods) -> list[str]:
    """The proxies that `methods` need, in a fixed order."""
    return [p for p in ("proxy", "proxy" + PREDICTED) if any(uses_proxy(m) and proxy_of(m) == p for m in methods)]


def house_task(h: House, segmenter=None, max_steps: int = SearchTask.max_steps) -> SearchTask:
    """Object search in house `h`, every searchable category a target: on the camera's images, or
    (`segmenter`: ctx -> predicted labels and depth at every pose) on a network's predictions."""
    targets = tuple(SearchTask(h, tuple(h.categories)).context.searchable)
    if segmenter is None:
        return SearchTask(h, targets, max_steps)
    return SearchTask(h, targets, max_steps, images="predicted", segmenter=segmenter)


@functools.lru_cache(maxsize=8)
def search_task(house_seed: int, images: str = "ground_truth", budget: str = "paper") -> SearchTask:
    """Object search in a living room: every searchable category is a target (6 in Table 3.1's),
    on the camera's images or on chapter 4's network's predictions (`SEGMENTER_BUDGET[budget]`'s).
    One per house, images and budget in a process: its world context and tables are built once."""
    if images not in IMAGES:
        raise ValueError(f"images must be one of {IMAGES}; got {images!r}")
    if images == "ground_truth":
        return house_task(house(house_seed))
    from .approach import segdepth_net

    return house_task(house(house_seed), functools.partial(segdepth.predict_views, segdepth_net(SEGMENTER_BUDGET[budget])))


@dataclass(frozen=True)
class SearchScale(Scale):
    """How much chapter 3 trains and tests at a budget."""

    proxy_steps: int
    """atomic steps of each proxy's pre-training (approach a visible object within 25 steps)"""
    steps: int
    """atomic steps of each learner's training on the search task"""
    tests: int
    """fixed test episodes (target, start) per house (the dissertation: 100)"""
    train_seeds: tuple[int, ...]
    """Table 3.1's training seeds: one model per (method, seed), the proxy included"""
    other_house_seeds: tuple[int, ...]
    """Table 3.2's training seeds, in each of its 4 houses (fewer at `paper`: 4 houses x 6 models each)"""
    other_house_steps: int
    """Table 3.2's atomic steps per learner (fewer at `paper`, to keep the table within 90 minutes)"""
    other_house_proxy_steps: int
    """Table 3.2's atomic steps per proxy"""
    alpha_decay_episodes: int
    """HIEM's alpha falls from 1 to 0 over these episodes (the public code: 10,000)"""
    alpha_delay_episodes: int
    """episodes before alpha starts to fall (the public code: 100)"""
    num_envs: int = 16

    BUDGETS = {
        "smoke": {"proxy_steps": 1_000, "steps": 1_000, "tests": 12, "train_seeds": (1,), "other_house_seeds": (1,),
                  "other_house_steps": 1_000, "other_house_proxy_steps": 1_000,
                  "alpha_decay_episodes": 4,
                  "alpha_delay_episodes": 1, "num_envs": 8},
        "lesson": {"proxy_steps": 100_000, "steps": 40_000, "tests": 100, "train_seeds": (1, 5),
                   "other_house_seeds": (1, 5), "other_house_steps": 40_000, "other_house_proxy_steps": 100_000,
                   "alpha_decay_episodes": 100, "alpha_delay_episodes": 10},
        # about 50 minutes of training for Table 3.1 on 2 cores (5 proxies, 40 learners), 45 for Table 3.2's
        # 12 proxies and 60 learners at half the steps
        "paper": {"proxy_steps": 500_000, "steps": 300_000, "tests": 100, "train_seeds": DISSERTATION_SEEDS,
                  "other_house_seeds": DISSERTATION_SEEDS[:3], "other_house_steps": 150_000,
                  "other_house_proxy_steps": 300_000, "alpha_decay_episodes": 1_000, "alpha_delay_episodes": 50},
        # the dissertation's schedule (alpha over 10,000 episodes after 100), for a cluster
        "full": {"proxy_steps": 2_000_000, "steps": 5_000_000, "tests": 100, "train_seeds": DISSERTATION_SEEDS,
                 "other_house_seeds": DISSERTATION_SEEDS, "other_house_steps": 5_000_000,
                 "other_house_proxy_steps": 2_000_000, "alpha_decay_episodes": 10_000, "alpha_delay_episodes": 100},
    }


# ---------------------------------------------------------------- the models
def model_cache(budget: str) -> ModelCache:
    return ModelCache(CHECKPOINTS / budget, SHIPPED / budget)


def train_config(budget: str, seed: int, proxy: bool = False, house_seed: int = HOUSE_3_1) -> TrainConfig:
    """A training's schedule: Table 3.1's house trains longer than Table 3.2's at `paper`."""
    s = SearchScale.at(budget)
    main = house_seed == HOUSE_3_1
    steps = (s.proxy_steps if main else s.other_house_proxy_steps) if proxy else (s.steps if main else s.other_house_steps)
    return TrainConfig(steps=steps, num_envs=s.num_envs, seed=seed, learning_starts=min(1_000, max(64, steps // 4)))


def hiem_config(method: str, budget: str, house_seed: int = HOUSE_3_1) -> HIEMConfig:
    """A HIEM variant's flags and alpha's schedule, scaled with the house's training steps."""
    s = SearchScale.at(budget)
    share = train_config(budget, 0, False, house_seed).steps / s.steps  # Table 3.2's houses train shorter at paper
    return HIEMConfig(variant=VARIANT_OF[split(method)[0]], alpha_decay_episodes=max(1, round(s.alpha_decay_episodes * share)),
                      alpha_delay_episodes=round(s.alpha_delay_episodes * share))


def _key(method: str, house_seed: int, budget: str, seed: int) -> tuple[str, dict]:
    """A model's cache name and config (what it is trained with)."""
    base, images = split(method)
    cfg = {"house": house_seed, "train": dataclasses.asdict(train_config(budget, seed, base == "proxy", house_seed))}
    if images == "predicted":
        from .approach import segdepth_key

        cfg["images"] = {"segdepth": segdepth_key(SEGMENTER_BUDGET[budget])}
    if base in VARIANT_OF:
        cfg["hiem"] = dataclasses.asdict(hiem_config(method, budget, house_seed))
        cfg["proxy"] = _key(proxy_of(method), house_seed, budget, seed)[1]
    if base == "OC":
        cfg["oc"] = dataclasses.asdict(OCConfig())
    return f"house{house_seed}-{method}-seed{seed}", cfg


def model_entry(method: str, house_seed: int, budget: str, seed: int) -> CacheEntry:
    """The cached model of (method, house, training seed), trained on the first call."""
    name, cfg = _key(method, house_seed, budget, seed)
    base, images = split(method)
    task = search_task(house_seed, images, budget)
    proxy = trained_proxy(house_seed, budget, seed, images) if uses_proxy(method) else None
    train_cfg = train_config(budget, seed, base == "proxy", house_seed)
    cfg_hiem = hiem_config(method, budget, house_seed) if base in VARIANT_OF else None

    @TorchThreads(1)
    def train():
        return train_method(method, task, train_cfg, cfg_hiem, proxy)

    return model_cache(budget).get_or_train(name, cfg, family(method), train, seed=seed)


def train_method(method: str, task: SearchTask, train_cfg: TrainConfig, cfg: HIEMConfig | None = None,
                 proxy: LowLevelNet | None = None) -> tuple[dict, dict]:
    """One model's training on `task` (its models and its family's probe train here): the proxy's
    pre-training, a HIEM variant's (`cfg`, on the frozen `proxy`), OC's, DQN's or A2C's.
    Returns ({network name: net}, the training record)."""
    base = split(method)[0]
    if base == "proxy":
        net, record = hiem.train_proxy(task, train_cfg)
        return {"net": net}, record
    if base in VARIANT_OF:
        return hiem.train_hiem(task, cfg, train_cfg, proxy)
    if base == "OC":
        return option_critic.train_option_critic(task, train_cfg)
    if base in ("DQN", "A2C"):
        return (flat.train_dqn if base == "DQN" else flat.train_a2c)(task, train_cfg)
    raise ValueError(f"{method!r} trains nothing; the trained models are {', '.join(FAMILY_KEYS)}")


def trained_proxy(house_seed: int, budget: str, seed: int, images: str = "ground_truth") -> LowLevelNet:
    """The frozen proxy low level of (house, training seed), on the camera's or the predicted images."""
    method = "proxy" + (PREDICTED if images == "predicted" else "")
    return model_entry(method, house_seed, budget, seed).load_into(LowLevelNet(hiem.NUM_ACTIONS), "net")


def test_policy(method: str, house_seed: int, budget: str, seed: int, env):
    """The test policy of a method's model of a training seed (Oracle / Random: nothing trained)."""
    base, images = split(method)
    task = search_task(house_seed, images, budget)
    if method == "Oracle":
        return OraclePolicy(env, seed=seed)
    if method == "Random":
        return RandomPolicy(hiem.NUM_ACTIONS, seed=seed)
    entry = model_entry(method, house_seed, budget, seed)
    if base in VARIANT_OF:
        cfg = hiem_config(method, budget, house_seed)
        high, low = hiem.build_nets(task, cfg)
        entry.load_into(high, "high")
        if low is not None:
            entry.load_into(low, "low")
        proxy = trained_proxy(house_seed, budget, seed, images) if uses_proxy(method) else None
        return HIEMPolicy(task, cfg, high, low, proxy, alpha=entry.extra["alpha_end"], epsilon=TEST_EPSILON, seed=seed)
    if base == "OC":
        net = OptionCriticNet(len(task.house.categories), task.target_dim, OCConfig().num_options, size=task.size)
        return OptionCriticPolicy(task, entry.load_into(net, "net"), epsilon=TEST_EPSILON, seed=seed)
    net = FlatNet(len(task.house.categories), task.target_dim, value=base == "A2C", size=task.size)
    return FlatPolicy(task, entry.load_into(net, "net"), epsilon=TEST_EPSILON, seed=seed)


def train_model(method: str, house_seed: int, budget: str, seed: int) -> None:
    """Train one model into the cache, or find it there (an executor's job)."""
    model_entry(method, house_seed, budget, seed)


def train_missing(methods, houses, budget: str, seeds, options=None) -> int:
    """Train what the cache lacks: chapter 4's segmentation network first, here, where a
    `-predicted` model needs it (once, not by every worker), then each (house, seed)'s proxy,
    then the methods' models, on `options`' executor. Returns how many were trained (the
    segmentation network not counted: it is chapter 4's model)."""
    cache = model_cache(budget)
    where = {} if options is None else {"executor": options.executor, "workers": options.workers}
    learned = [m for m in methods if is_learned(m)]

    def missing(keys) -> list[tuple]:
        return [(k, h, budget, s) for h in houses for s in seeds for k in keys
                if cache.lookup(*_key(k, h, budget, s), family(k)) is None]

    first = missing(proxies(learned))
    if any(split(job[0])[1] == "predicted" for job in first + missing(learned)):
        from .approach import segdepth_entry

        segdepth_entry(SEGMENTER_BUDGET[budget])  # trained here if missing, before the workers read it
    run_jobs(train_model, first, desc="proxy pre-trainings", **where)
    rest = missing(learned)
    run_jobs(train_model, rest, desc="trainings", **where)
    return len(first) + len(rest)


# ---------------------------------------------------------------- the trainer families (validity by behaviour)
FAMILY_KEYS = ("proxy", "proxy" + PREDICTED, *LEARNED, *METHODS_PREDICTED)
"""the models that train, one trainer family each ("hiem/HIEM", "hiem/proxy-predicted", ...)"""
PROBE_HOUSE = 4
"""the probes' house: `generate_house(4, room_types=("bedroom",))`, one small bedroom with 3 searchable
categories and 96 poses, the smallest house a search task takes (its tables and predicted views cost little)"""
PROBE_MAX_STEPS = 30
"""the probes' episode cap: episodes end often, by success and by the cap (alpha's schedule counts episodes)"""
PROBE_TRAIN = TrainConfig(steps=320, num_envs=4, batch_size=16, buffer=1_000, learning_starts=32, target_update=20,
                          seed=0)
"""every learner's training (`train_config`) at its smallest: 80 vector steps, epsilon annealed over the first 96
steps, 73 updates with 3 target copies (OC: a copy every 5 steps; A2C: 8 updates of 10-step rollouts)"""
PROBE_ALPHA = {"alpha_delay_episodes": 2, "alpha_decay_episodes": 6}
"""HIEM's alpha (`hiem_config`) in the probe: 1 for 2 episodes, then down to 0 within the probe's episodes"""
PROBE_SEGDEPTH = SegDepthConfig(channels=(8, 16, 16), aspp_channels=16, skip_channels=8, epochs=1, batch_size=8, seed=1)
"""the segmentation network behind the probes' predicted images: `approach.SMOKE_NET`'s widths, two SGD steps of
Eq. 4.1 on `PROBE_SEG_VIEWS` views of the probe's house (seed 1: its predictions show the bed, one of the house's
searchable categories, so the sub-goals and the low levels act on predicted images too)"""
PROBE_SEG_VIEWS = 16  # views of the probe's house (at most 80% background, as chapter 4's data set) it trains on


def _probe_house() -> House:
    """The probes' house, generated anew and without a cached world context, so that every run of a
    probe builds (and records) the generator, the lattice and the pose tables."""
    h = generate_house(PROBE_HOUSE, room_types=("bedroom",))
    for key in [k for k in context._CACHE if k[0] == h.fingerprint()]:
        del context._CACHE[key]
    return h


def _probe_task(images: str) -> tuple[SearchTask, dict, dict]:
    """The probes' search task (`house_task`, as `search_task` builds it), on the camera's images or on
    the predictions of a segmentation network trained inside the probe (`PROBE_SEGDEPTH`), used through
    `segdepth.predict_views` as `search_task` uses chapter 4's: (task, its networks, their records)."""
    h = _probe_house()
    if images == "ground_truth":
        return house_task(h, max_steps=PROBE_MAX_STEPS), {}, {}
    data = segdepth.build_segdepth_data([SearchTask(h, tuple(h.categories)).context], 0.8, PROBE_SEG_VIEWS,
                                        seed=PROBE_SEGDEPTH.seed)
    net, record = segdepth.train_segdepth(data, PROBE_SEGDEPTH, desc="probe")
    record = {k: v for k, v in record.items() if k != "train_seconds"}  # a time, not what it computed
    task = house_task(h, functools.partial(segdepth.predict_views, net), PROBE_MAX_STEPS)
    return task, {"segdepth": net}, {"segdepth": record}


def _probe(method: str) -> tuple[dict, dict]:
    """A few hundred steps of a model's training (`train_method`, `PROBE_TRAIN`) on the probe's house; a
    method that acts with the proxy trains the proxy's probe first, on the same images (what its model
    stands on), and a `-predicted` one sees the predictions of a segmentation network trained first."""
    task, nets, record = _probe_task(split(method)[1])
    proxy = None
    if uses_proxy(method):
        proxy_nets, record["proxy"] = train_method("proxy", task, PROBE_TRAIN)
        proxy = nets["proxy"] = proxy_nets["net"]
    base = split(method)[0]
    cfg = HIEMConfig(variant=VARIANT_OF[base], **PROBE_ALPHA) if base in VARIANT_OF else None
    trained, record["model"] = train_method(method, task, PROBE_TRAIN, cfg, proxy)
    return nets | trained, record


def family(method: str) -> Family:
    """The trainer family of a method's models (every house and seed): "hiem/proxy", "hiem/HIEM-predicted", ...
    (docs/ARCHITECTURE.md, Validity)."""
    if method not in FAMILY_KEYS:
        raise ValueError(f"unknown hiem model {method!r}; known: {', '.join(FAMILY_KEYS)}")
    return Family(f"hiem/{method}", functools.partial(_probe, method))


def families() -> list[Family]:
    """Every trainer family of the chapter (`python -m vgpl_edu validity` runs their probes)."""
    return [family(m) for m in FAMILY_KEYS]


def manifest_family(meta: dict) -> Family:
    """The trainer family of a shipped model, from its manifest's name (`_key`: "house2-HIEM-predicted-seed13")."""
    found = re.fullmatch(r"house(\d+)-(.+)-seed(\d+)", str(meta.get("name")))
    if found is None or found[2] not in FAMILY_KEYS:
        raise ValueError(f"manifest {meta.get('name')!r}: not a model of hiem's methods ({', '.join(FAMILY_KEYS)})")
    return family(found[2])


# ---------------------------------------------------------------- testing
@TorchThreads(1)
def test_method(method: str, house_seed: int, budget: str, seed: int) -> EvaluationResult:
    """One method's model of a training seed on the house's fixed test list, every episode at once."""
    task = search_task(house_seed)
    tests = task.test_tasks(SearchScale.at(budget).tests, TEST_SEED)
    env = task.env(len(tests))
    policy = test_policy(method, house_seed, budget, seed, env)
    result = evaluate(policy, env, episodes=len(tests), seed=seed, tasks=tests, method=method, progress=False)
    env.close()
    return result


def _test_job(method: str, house_seed: int, budget: str, seed: int) -> dict:
    return test_method(method, house_seed, budget, seed).summary()


def test_rows(methods, houses, budget: str, seeds, options=None) -> dict[tuple[str, int, int], dict]:
    """{(method, house, seed): summary} of every test, run on `options`' executor."""
    where = {} if options is None else {"executor": options.executor, "workers": options.workers}
    jobs = [(m, h, budget, s) for m in methods for h in houses for s in seeds]
    return {job[:2] + (job[3],): out for job, out in zip(jobs, run_jobs(_test_job, jobs, desc="tests", **where))}


def _train_seconds(method: str, houses, budget: str, seeds) -> float | None:
    """A method's mean training time per model over the houses and seeds (None: it trains nothing)."""
    if not is_learned(method):
        return None
    times = [model_cache(budget).train_seconds(_key(method, h, budget, s)[0]) for h in houses for s in seeds]
    return None if None in times else round(float(np.mean(times)), 1)


def figure_3_3(budget: str, seed: int, methods=("DQN", "H-DQN", "HIEM-low", "HIEM"), target: str = "tv") -> dict:
    """Figure 3.3's episodes: each method's model of training seed `seed` from one start. The start
    is a qualitative sample, as the dissertation's: the first test task of Table 3.1 whose target is
    `target` and on which the last method (HIEM) succeeds, else the first with that target. Returns
    {"task", "runs": {method: (path, option labels or None)}, "records": {method: EpisodeRecord}}."""
    task = search_task(HOUSE_3_1)
    tests = task.test_tasks(SearchScale.at(budget).tests, TEST_SEED)
    candidates = [t for t in tests if t["target"] == target] or tests[:1]
    env = task.env(len(candidates))
    tried = evaluate(test_policy(methods[-1], HOUSE_3_1, budget, seed, env), env, episodes=len(candidates), seed=seed,
                     tasks=candidates, progress=False).records
    env.close()
    chosen = next((t for t, r in zip(candidates, tried) if r.success), candidates[0])
    runs, records = {}, {}
    for m in methods:
        env = task.env(1)
        policy = test_policy(m, HOUSE_3_1, budget, seed, env)
        record = evaluate(policy, env, episodes=1, seed=seed, tasks=[chosen], method=m, progress=False).records[0]
        options = None
        if isinstance(policy, HIEMPolicy):
            line = policy.timeline(0, record.steps)
            options = [f"{'random' if sg == hiem.RANDOM else 'approach ' + sg} ({who})"
                       for sg, who in zip(line["subgoals"], line["actors"])]
        runs[m], records[m] = (record.path, options), record
        env.close()
    return {"task": chosen, "runs": runs, "records": records}


def episode_records(path: Sequence[int], options: Sequence[str] | None, target: str, house_seed: int = HOUSE_3_1,
                    max_steps: int | None = None) -> list[StepRecord]:
    """One run of `figure_3_3` (its pose ids, start included, and the option label of each action,
    or None for a flat policy) as `vgpl_edu.playback` records, for `plotting.animate_episode`.

    The map shows the house with the target outlined and its goal poses; the views are the camera's;
    Phi is the target's share of the view; the reward is the env's extrinsic one (1 at a goal pose,
    `rewards.SparseGoalReward`) and the goal test the env's. Record t >= 1 carries the option that
    chose action t, the one that led to it (e.g. "approach sofa (proxy)": the sub-goal and who acted
    for it); the start the first option (proposed there), as the other chapters' playbacks show it. max_steps keeps the first max_steps actions.
    """
    path = [int(p) for p in path]
    if not path:
        raise ValueError("path: an empty path; give at least the start")
    if options is not None and len(options) != len(path) - 1:
        raise ValueError(f"options: one label per action ({len(path) - 1}); got {len(options)}")
    if max_steps is not None and max_steps < 0:
        raise ValueError(f"max_steps must be >= 0 or None; got {max_steps!r}")
    task = search_task(house_seed)
    ctx = task.context
    goals, is_goal, _ = ctx.goals(target)
    opts = None if options is None else [options[0] if options else None, *options]  # the start: the first option
    rewards = [1.0 if is_goal[p] else 0.0 for p in path[1:]]
    return house_records(task.house, ctx.lattice, path, target, goals=goals, is_goal=is_goal, camera=ctx.camera,
                         options=opts, rewards=rewards, max_steps=max_steps)


def learning_curves(budget: str, seed: int, methods=LEARNED, house_seed: int = HOUSE_3_1) -> dict[str, list]:
    """Each method's training curve of seed `seed` (from its model's training record): rows of
    (atomic step, success rate of the last 100 training episodes[, HIEM's alpha])."""
    return {m: model_entry(m, house_seed, budget, seed).extra["curve"] for m in ("proxy", *methods)}


# ---------------------------------------------------------------- the tables
@dataclass(frozen=True)
class SearchTable:
    """Table 3.1 or 3.2: its methods, houses and the dissertation's rows."""

    TRAINING_SEEDS: ClassVar[bool] = True

    NAME: str
    DESCRIPTION: str
    methods: tuple[str, ...]
    houses: tuple[int, ...]
    DISSERTATION: tuple

    def format(self, result: dict) -> str:
        return format_result(result)

    def full_estimate(self, result: dict | None = None) -> dict:
        """Estimated cost at `full`: each shipped `paper` model's training time times the ratio of
        the atomic steps (the proxies' and the learners' apart), over the methods, houses and
        seeds. Training time grows about linearly with the steps, so this is an estimate."""
        full = SearchScale.at("full")
        cache, seconds, paper_seconds, trainings = model_cache("paper"), 0.0, 0.0, 0
        learned = [m for m in self.methods if is_learned(m)]
        keys = proxies(learned) + learned
        for h in self.houses:
            for seed in self.seeds("paper"):
                for key in keys:
                    t = cache.train_seconds(_key(key, h, "paper", seed)[0])
                    if t is None:
                        raise ValueError(f"no paper model {key!r} of house {h}, seed {seed} to time: ship the paper "
                                         f"models first (`reproduce {self.NAME} --budget paper --ship`)")
                    is_proxy = split(key)[0] == "proxy"
                    ratio = (train_config("full", seed, is_proxy, h).steps / train_config("paper", seed, is_proxy, h).steps)
                    seconds, paper_seconds, trainings = seconds + t * ratio, paper_seconds + t, trainings + 1
        n_full = len(full.train_seeds if len(self.houses) == 1 else full.other_house_seeds)
        n_paper = len(self.seeds("paper"))
        return {"table": self.NAME, "trainings": trainings * n_full // n_paper,
                "paper_core_hours": round(paper_seconds / 3600, 2),
                "full_core_hours": round(seconds * n_full / n_paper / 3600, 1),
                "basis": f"paper training times x the ratio of the atomic steps ({full.steps:,} per learner and "
                         f"{full.proxy_steps:,} per proxy at full), {n_full} seeds"}

    def seeds(self, budget: str, options=None) -> list[int]:
        """The run's training seeds: `reproduce --seeds`, else the budget's for this table."""
        given = getattr(options, "seeds", None)
        s = SearchScale.at(budget)
        return list(given or (s.train_seeds if len(self.houses) == 1 else s.other_house_seeds))

    def train_models(self, budget: str, options=None) -> int:
        """Train (or find) every model of the table, each then looked up here so that `reproduce
        --ship` ships them all (the proxies too); nothing is tested. Returns how many trained."""
        seeds = self.seeds(budget, options)
        trained = train_missing(self.methods, self.houses, budget, seeds, options)
        learned = [m for m in self.methods if is_learned(m)]
        for h in self.houses:
            for s in seeds:
                for m in proxies(learned) + learned:
                    model_entry(m, h, budget, s)
        return trained

    def run(self, budget: str, options=None) -> tuple[list[dict], list[int], dict]:
        seeds = self.seeds(budget, options)
        train_missing(self.methods, self.houses, budget, seeds, options)
        results = test_rows(self.methods, self.houses, budget, seeds, options)
        rows = []
        for m in self.methods:
            row = {"method": m}
            if len(self.houses) == 1:
                for k in METRICS:
                    row |= seed_fields(k, [results[(m, self.houses[0], s)][k] for s in seeds])
            else:  # Table 3.2: per seed, the SPL averaged over the houses
                row |= seed_fields("SPL", [np.mean([results[(m, h, s)]["SPL"] for h in self.houses]) for s in seeds])
                row["SPL_houses"] = {str(h): round(float(np.mean([results[(m, h, s)]["SPL"] for s in seeds])), 4)
                                     for h in self.houses}
                row["SR"] = round(float(np.mean([results[(m, h, s)]["SR"] for h in self.houses for s in seeds])), 4)
            row["n_seeds"] = len(seeds)
            row["train_seconds"] = _train_seconds(m, self.houses, budget, seeds)
            rows.append(row)
        scale = SearchScale.at(budget)
        return rows, seeds, {"houses": list(self.houses), "tests_per_house": scale.tests,
                             "scale": dataclasses.asdict(scale)}


def _diss31(method, sr, as_, ms, spl, ar):
    return {"method": method, "SR": sr, "AS": as_, "MS": ms, "SPL": spl, "AR": ar}


TABLE_3_1 = SearchTable(
    "table3.1", "HIEM, its ablations and the baselines: object search in one relational house (SR, AS / MS, SPL, AR)",
    METHODS_3_1, (HOUSE_3_1,),
    (_diss31("Oracle", 1.00, 25.63, 25.63, 1.00, 0.79), _diss31("Random", 0.19, 188.11, 7.05, 0.03, 0.08),
     _diss31("A2C", 0.13, 93.23, 4.00, 0.03, 0.08), _diss31("DQN", 0.47, 120.74, 16.09, 0.20, 0.26),
     _diss31("OC", 0.14, 99.29, 5.14, 0.06, 0.09), _diss31("H-DQN", 0.74, 182.15, 23.62, 0.17, 0.23),
     _diss31("HIEM-proxy", 0.40, 95.08, 15.03, 0.12, 0.22), _diss31("HIEM-low", 0.99, 76.81, 25.55, 0.47, 0.56),
     _diss31("HIEM-term", 1.00, 49.42, 25.63, 0.65, 0.66), _diss31("HIEM", 1.00, 41.18, 25.63, 0.72, 0.70),
     # the dissertation's agents saw its network's predictions: its DQN, H-DQN and HIEM rows again
     _diss31("DQN-predicted", 0.47, 120.74, 16.09, 0.20, 0.26), _diss31("H-DQN-predicted", 0.74, 182.15, 23.62, 0.17, 0.23),
     _diss31("HIEM-predicted", 1.00, 41.18, 25.63, 0.72, 0.70)))

TABLE_3_2 = SearchTable(
    "table3.2", "Average SPL over 4 other generated living rooms (Random, A2C, DQN, OC, H-DQN, HIEM)",
    METHODS_3_2, HOUSES_3_2,
    tuple({"method": m, "SPL": v} for m, v in (("Random", 0.03), ("A2C", 0.03), ("DQN", 0.35), ("OC", 0.03),
                                                ("H-DQN", 0.11), ("HIEM", 0.54))))


# ---------------------------------------------------------------- claims
INTRINSIC = ("H-DQN", "HIEM-low", "HIEM-term", "HIEM")
NO_INTRINSIC = ("DQN", "OC", "A2C", "HIEM-proxy")


def _seeds(rows: list[dict], method: str, metric: str) -> list[float]:
    for r in rows:
        if r["method"] == method:
            return [v for v in r[f"{metric}_seeds"] if v is not None]
    raise ValueError(f"no row for {method!r}")


def above(rows: list[dict], a: str, b: str, metric: str) -> str:
    """"a above b" on a metric, from the 95% bootstrap intervals over the training seeds."""
    return verdict(bootstrap_ci(_seeds(rows, a, metric)), bootstrap_ci(_seeds(rows, b, metric)))


def claims(results: dict[str, dict]) -> list[dict]:
    """The dissertation's claims on our results ({table name: result JSON}), each with its verdict."""
    out = []
    if "table3.1" in results:
        rows = results["table3.1"]["rows"]
        for other in [m for m in LEARNED if m != "HIEM"]:
            out.append({"table": "table3.1", "claim": f"HIEM's SPL above {other}'s",
                        "verdict": above(rows, "HIEM", other, "SPL")})
        for a in INTRINSIC:
            for b in NO_INTRINSIC:
                out.append({"table": "table3.1", "claim": f"intrinsic rewards help: {a}'s SR above {b}'s",
                            "verdict": above(rows, a, b, "SR")})
        for a, b in (("HIEM", "HIEM-term"), ("HIEM-low", "H-DQN")):
            out.append({"table": "table3.1", "claim": f"termination helps: {a}'s SPL above {b}'s",
                        "verdict": above(rows, a, b, "SPL")})
        if any(r["method"] in METHODS_PREDICTED for r in rows):  # the rows on chapter 4's predicted images
            for m in METHODS_PREDICTED:
                gt = split(m)[0]
                out.append({"table": "table3.1", "claim": f"predicted images cost {gt} SPL: on ground truth above {m}",
                            "verdict": above(rows, gt, m, "SPL")})
            for other in ("DQN-predicted", "H-DQN-predicted"):
                out.append({"table": "table3.1", "claim": f"on predicted images too, HIEM's SPL above {split(other)[0]}'s",
                            "verdict": above(rows, "HIEM-predicted", other, "SPL")})
    if "table3.2" in results:
        rows = results["table3.2"]["rows"]
        for other in [m for m in METHODS_3_2 if m != "HIEM"]:
            out.append({"table": "table3.2", "claim": f"HIEM's average SPL above {other}'s",
                        "verdict": above(rows, "HIEM", other, "SPL")})
    return out


def format_claims(claim_list: list[dict]) -> str:
    return "\n".join(f"[{c['table']}] {c['claim']}: {c['verdict']}" for c in claim_list)


def format_result(result: dict) -> str:
    """The printed report of `reproduce table3.1 | table3.2`: ours beside the dissertation's, the claims."""
    from . import side_by_side

    metrics = METRICS if result["table"] == "table3.1" else ("SPL",)
    intervals = [f"{r['method']}: " + ", ".join(f"{k} {interval_text(r.get(k), r.get(k + '_ci'))}" for k in metrics)
                 for r in result["rows"]]
    found = claims({result["table"]: result})
    return "\n\n".join([str(side_by_side(result, metrics)),
                        f"Means over the training seeds {result['provenance']['seeds']} with 95% bootstrap intervals:\n"
                        + "\n".join(intervals),
                        "Claims, on the intervals over the training seeds:\n" + format_claims(found)])
