"""Chapter 2's trainer families (docs/ARCHITECTURE.md, Validity): what the detector's and a policy's
trainings compute (`train_detector`, `training_record`: the model cache's trainings and the probes
run them both), one family per model kind ("rfv/detector") and per trained method ("rfv/ours-low",
...), and each family's probe: the detector trained on a few views of one room, a policy on that
detector's tables of two small hand-made scenes."""
from __future__ import annotations

from dataclasses import asdict

from ...agents.a2c import A2CConfig, learning_curve, train_a2c
from ...budget import is_quiet
from ...utils.validity import ChapterFamilies, Family
from ...vision.dataset import DatasetConfig
from ...vision.detector import DetectorConfig, TrunkConfig, fit_detector
from ...vision.search_scene import build_search_scene
from ...world.layout import Box, House, PlacedObject, RobotStart, Room, Wall
from .tasks import CURVE_POINTS, TRAINED


def train_detector(budget: str, data: DatasetConfig, trunk_cfg: TrunkConfig, cfg: DetectorConfig
                   ) -> tuple[dict, dict]:
    """The detector's training (`fit_detector`: render, pre-train the trunk, train, evaluate) as
    the model cache stores it: ({"detector": net}, {"report": its report})."""
    net, report = fit_detector(data, trunk_cfg, cfg, quiet=is_quiet(budget))
    return {"detector": net}, {"report": report}


def training_record(cfg: A2CConfig, history: dict) -> dict:
    """What the model cache keeps of a policy's training history: its steps, how many training
    episodes ended, and the learning curve (`learning_curve`), not every episode."""
    return {"train_steps": cfg.total_steps, "train_episodes": len(history["success"]),
            "curve": learning_curve(history, cfg.total_steps, CURVE_POINTS)}


# ---------------------------------------------------------------- the probes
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
    policy_net, history = train_a2c(cfg, scenes, is_quiet(PROBE_BUDGET), desc="probe")
    losses = {k: history[k] for k in ("policy_loss", "value_loss", "entropy")}
    return {"net": policy_net}, training_record(cfg, history) | {"losses": losses}


def _probe(key: str) -> tuple[dict, dict]:
    """The probe of model kind `key`: the detector's, or a trained method's."""
    return _probe_detector() if key == "detector" else _probe_policy(key)


family = ChapterFamilies("rfv", ("detector", *TRAINED), _probe)
"""The trainer family of a model: ``family("detector")`` (chapter 2's object recognition module) or
``family(method)`` of a trained method of `TRAINED` (one per reward and exploration), e.g.
"rfv/ours-low"; ``families()`` every one."""
families = family.all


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
