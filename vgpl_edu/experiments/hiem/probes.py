"""Chapter 3's trainer families (docs/ARCHITECTURE.md, Validity): what one model's training computes
(`train_method`, which the model cache's trainings and the probes both run), one family per method and
input variant ("hiem/HIEM", "hiem/proxy-predicted", ...), and each family's probe: a few hundred steps
on a small bedroom, the proxy it stands on trained inside; a `-predicted` family's probe sees a fixed
stand-in for chapter 4's network's predictions, and names the network's family upstream."""
from __future__ import annotations

import re

from ...agents import flat, hiem, option_critic
from ...agents.common import TrainConfig
from ...agents.hiem import HIEMConfig
from ...agents.hiem_proxy import train_proxy
from ...agents.nets import LowLevelNet
from ...agents.search import SearchTask
from ...envs import context
from ...utils.validity import ChapterFamilies, Family
from ...world.generate import generate_house
from ...world.layout import House
from .tasks import LEARNED, METHODS_PREDICTED, PREDICTED, VARIANT_OF, house_task, split, uses_proxy

FAMILY_KEYS = ("proxy", "proxy" + PREDICTED, *LEARNED, *METHODS_PREDICTED)
"""the models that train, one trainer family each ("hiem/HIEM", "hiem/proxy-predicted", ...)"""


def train_method(method: str, task: SearchTask, train_cfg: TrainConfig, cfg: HIEMConfig | None = None,
                 proxy: LowLevelNet | None = None) -> tuple[dict, dict]:
    """One model's training on `task` (its models and its family's probe train here): the proxy's
    pre-training, a HIEM variant's (`cfg`, on the frozen `proxy`), OC's, DQN's or A2C's.
    Returns ({network name: net}, the training record)."""
    base = split(method)[0]
    if base == "proxy":
        net, record = train_proxy(task, train_cfg)
        return {"net": net}, record
    if base in VARIANT_OF:
        return hiem.train_hiem(task, cfg, train_cfg, proxy)
    if base == "OC":
        return option_critic.train_option_critic(task, train_cfg)
    if base in ("DQN", "A2C"):
        return (flat.train_dqn if base == "DQN" else flat.train_a2c)(task, train_cfg)
    raise ValueError(f"{method!r} trains nothing; the trained models are {', '.join(FAMILY_KEYS)}")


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


def _probe_house() -> House:
    """The probes' house, generated anew and without a cached world context, so that every run of a
    probe builds (and records) the generator, the lattice and the pose tables."""
    h = generate_house(PROBE_HOUSE, room_types=("bedroom",))
    for key in [k for k in context._CACHE if k[0] == h.fingerprint()]:
        del context._CACHE[key]
    return h


def _probe_task(images: str) -> SearchTask:
    """The probes' search task (`house_task`, as `search_task` builds it), on the camera's images or on
    predicted ones: chapter 4's fixed stand-in for its network's predictions (`approach.probe_predictions`,
    through the same `segmenter` hook as the network's); the `-predicted` families name the network's
    family upstream (`_upstream`)."""
    from ..approach.models import probe_predictions

    h = _probe_house()
    return house_task(h, None if images == "ground_truth" else probe_predictions, PROBE_MAX_STEPS)


def _probe(method: str) -> tuple[dict, dict]:
    """A few hundred steps of a model's training (`train_method`, `PROBE_TRAIN`) on the probe's house; a
    method that acts with the proxy trains the proxy's probe first, on the same images (what its model
    stands on), and a `-predicted` one sees the stand-in for the segmentation network's predictions."""
    task = _probe_task(split(method)[1])
    nets, record = {}, {}
    proxy = None
    if uses_proxy(method):
        proxy_nets, record["proxy"] = train_method("proxy", task, PROBE_TRAIN)
        proxy = nets["proxy"] = proxy_nets["net"]
    base = split(method)[0]
    cfg = HIEMConfig(variant=VARIANT_OF[base], **PROBE_ALPHA) if base in VARIANT_OF else None
    trained, record["model"] = train_method(method, task, PROBE_TRAIN, cfg, proxy)
    return nets | trained, record


def _upstream(method: str) -> tuple[Family, ...]:
    """A `-predicted` model's upstream family: chapter 4's segmentation network, whose predictions it sees."""
    from ..approach.models import segdepth_family

    return () if split(method)[1] == "ground_truth" else (segdepth_family(),)


family = ChapterFamilies("hiem", FAMILY_KEYS, _probe, _upstream)
"""The trainer family of a method's models (every house and seed): ``family("HIEM-predicted")`` is
"hiem/HIEM-predicted"; ``families()`` every one, in the order of `FAMILY_KEYS`."""
families = family.all


def manifest_family(meta: dict) -> Family:
    """The trainer family of a shipped model, from its manifest's name (`model_key`: "house2-HIEM-predicted-seed13")."""
    found = re.fullmatch(r"house(\d+)-(.+)-seed(\d+)", str(meta.get("name")))
    if found is None or found[2] not in FAMILY_KEYS:
        raise ValueError(f"manifest {meta.get('name')!r}: not a model of hiem's methods ({', '.join(FAMILY_KEYS)})")
    return family(found[2])
