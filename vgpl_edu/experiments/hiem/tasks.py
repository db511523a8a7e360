"""Chapter 3's search tasks: the houses of Tables 3.1 and 3.2, the methods and the images they see, the
search task of a house (every searchable category a target, `SearchTask.test_tasks` its fixed test list)
and what a budget trains and tests (`SearchScale`)."""
from __future__ import annotations

import functools
from dataclasses import dataclass

from ...agents.search import IMAGES, SearchTask
from ...budget import Scale
from ...utils.seeding import DISSERTATION_SEEDS
from ...vision import segdepth
from ...world.generate import generate_house
from ...world.layout import House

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
    from ..approach import segdepth_net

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
