"""The object recognition module's data set (Sec. 2.3.1), rendered from generated houses.

A sample is a pair (current view, target image) with a presence label p* (is the target's
category in the view) and, for positives, the target's box b* = (x, y, w, h): the box centre
and size, each divided by the image width or height, so every number lies in [0, 1] (the
dissertation's box parameters: "the center coordinate (x, y), the width w and the height h").

- Houses are generated ones, named by their key: "multi_room-3" is `generate_house(3)`,
  "single_room-3" is `generate_house(3, preset="single_room")` (an int 3 means "multi_room-3").
- Views are the robot's RGB camera at random lattice poses of a house, with the camera pitch
  drawn from the 8-action set's tilt levels.
- Target images show the object alone on a plain background (`world.camera.target_image`),
  rendered from a *different instance* than the house's: a house numbers its objects'
  instances 0, 1, 2, ...; target images use instances from 1000 up (and the envs' default
  target image, instance 9999), so their colour tint and texture phase differ from the scene's.
- Positives: a category whose visible area in the view is at least `min_area` pixels.
  Negatives: a category with area 0 in the view. Categories with a sliver in view
  (0 < area < min_area) are used as neither. Each positive is matched by a negative with the
  same target category in another view of the same house, so positives and negatives are
  balanced and neither the target alone nor the house alone gives the answer away.

Splits (`make_splits`): "train" (training houses, training instances), "held_out_houses"
(houses never seen, training instances) and "unseen_instances" (training houses, new views,
target images of instances never seen).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from ..world.camera import TARGET_INSTANCE, CameraConfig, Scene, category_areas, render, target_image
from ..world.catalog import label_of
from ..world.generate import generate_house
from ..world.lattice import Lattice, all_bounding_boxes
from ..world.layout import House
from ..world.physics import MotionConfig

TRAIN_INSTANCES = (TARGET_INSTANCE, *range(1000, 1007))  # target-image instances seen in training
UNSEEN_INSTANCES = tuple(range(2000, 2008))  # target-image instances held out
PITCH_PROBS = (0.25, 0.5, 0.25)  # camera pitch down / level / up of a sampled view
PRESETS = ("multi_room", "single_room")


def house_key(key: int | str) -> str:
    """The canonical key of a generated house: "multi_room-<seed>" or "single_room-<seed>"."""
    if isinstance(key, (int, np.integer)) and not isinstance(key, bool):
        return f"multi_room-{int(key)}"
    if isinstance(key, str):
        preset, _, seed = key.rpartition("-")
        if preset in PRESETS and seed.isdigit():
            return key
    raise ValueError(f"a house key is an int seed or 'multi_room-<seed>' / 'single_room-<seed>'; got {key!r}")


def house_from_key(key: int | str) -> House:
    """The generated house of a key (see `house_key`)."""
    preset, _, seed = house_key(key).rpartition("-")
    return generate_house(int(seed), preset=preset)


def house_keys(preset: str, seeds) -> tuple[str, ...]:
    """The keys of the generated houses of a preset and seeds: ("multi_room-0", "multi_room-1", ...)."""
    return tuple(f"{preset}-{s}" for s in seeds)


@dataclass
class DatasetConfig:
    """What to render: houses, views, target-image instances."""

    # keys of the training houses (an int seed means "multi_room-<seed>")
    train_houses: tuple[str, ...] = house_keys("multi_room", range(4)) + house_keys("single_room", range(4))
    # keys of the held-out houses, never seen in training
    test_houses: tuple[str, ...] = house_keys("multi_room", (100,)) + house_keys("single_room", (100,))
    views_per_house: int = 200  # random views rendered per house and split
    train_instances: tuple[int, ...] = TRAIN_INSTANCES  # target-image instances of training
    unseen_instances: tuple[int, ...] = UNSEEN_INSTANCES  # target-image instances never trained on
    min_area: int = 30  # pixels: smallest visible area that counts as "in view"
    seed: int = 0  # seed of poses, pairs and instances

    def __post_init__(self) -> None:
        for name in ("train_houses", "test_houses", "train_instances", "unseen_instances"):
            values = getattr(self, name)
            values = (values,) if isinstance(values, (str, int)) else tuple(values)
            try:
                values = tuple(house_key(v) if name.endswith("houses") else int(v) for v in values)
            except ValueError as err:
                raise ValueError(f"{name}: {err}") from None
            if not values:
                raise ValueError(f"{name} must not be empty")
            setattr(self, name, values)
        both = sorted(set(self.train_houses) & set(self.test_houses))
        if both:
            raise ValueError(f"train_houses and test_houses overlap: {both}")
        if set(self.train_instances) & set(self.unseen_instances):
            raise ValueError("train_instances and unseen_instances overlap")
        if min(self.train_instances + self.unseen_instances) < 1000:
            raise ValueError("target-image instances must be >= 1000, never a house's own instance (0, 1, 2, ...)")
        if self.views_per_house < 1:
            raise ValueError(f"views_per_house must be positive; got {self.views_per_house}")
        if self.min_area < 1:
            raise ValueError(f"min_area must be a positive pixel count; got {self.min_area}")


@dataclass
class DetectionDataset:
    """(view, target image) pairs; images stored once, pairs index them."""

    views: np.ndarray  # (V, H, W, 3) uint8 RGB views
    semantic: np.ndarray  # (V, H, W) uint8 ground-truth labels of the views
    view_house: np.ndarray  # (V,) house key of each view ("multi_room-0", ...)
    view_pose: np.ndarray  # (V, 4) x, y, heading (rad), pitch (rad) of each view
    targets: np.ndarray  # (T, H, W, 3) uint8 target images
    target_keys: list[tuple[str, int]]  # (category, instance) of each target image
    view_index: np.ndarray  # (N,) view of each pair
    target_index: np.ndarray  # (N,) target image of each pair
    labels: np.ndarray  # (N,) float32 p*: 1 if the target's category is in view
    boxes: np.ndarray  # (N, 4) float32 b* = (x, y, w, h) normalised, centre x, y; zeros for negatives
    area: np.ndarray  # (N,) int32 the target's visible pixel area in the view
    category: np.ndarray = field(init=False)  # (N,) str target category of each pair
    target_instance: np.ndarray = field(init=False)  # (N,) instance of each pair's target image

    def __post_init__(self) -> None:
        cats = np.array([c for c, _ in self.target_keys], dtype=object)
        inst = np.array([i for _, i in self.target_keys], dtype=np.int64)
        self.category = cats[self.target_index] if len(self.target_index) else cats[:0]
        self.target_instance = inst[self.target_index] if len(self.target_index) else inst[:0]

    def __len__(self) -> int:
        return len(self.labels)

    def pair(self, i: int) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
        """(view, target image, label, box) of pair i."""
        return self.views[self.view_index[i]], self.targets[self.target_index[i]], float(self.labels[i]), self.boxes[i]


# ---------------------------------------------------------------- boxes
def box_from_pixels(box_px, width: int, height: int) -> np.ndarray:
    """Pixel box (x0, y0, w, h) (the camera's `bounding_boxes`) -> normalised (centre x, centre y, w, h)."""
    b = np.asarray(box_px, dtype=np.float32)
    x0, y0, w, h = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([(x0 + w / 2) / width, (y0 + h / 2) / height, w / width, h / height], axis=-1)


def box_to_pixels(box, width: int, height: int) -> np.ndarray:
    """Normalised (centre x, centre y, w, h) -> pixel box (x0, y0, w, h), floats."""
    b = np.asarray(box, dtype=np.float32)
    w, h = b[..., 2] * width, b[..., 3] * height
    return np.stack([b[..., 0] * width - w / 2, b[..., 1] * height - h / 2, w, h], axis=-1)


# ---------------------------------------------------------------- rendering
def render_views(house: int | str | House, n: int, rng: np.random.Generator,
                 camera: CameraConfig | None = None) -> dict:
    """RGB + semantic views at n random reachable poses of a house (or a house key), random pitch."""
    camera = camera or CameraConfig()
    house = house if isinstance(house, House) else house_from_key(house)
    motion = MotionConfig()
    lattice = Lattice(house, "nav6", motion)
    ids = rng.integers(len(lattice), size=n)
    pitch = np.radians(rng.choice(motion.pitch_levels_deg, size=n, p=PITCH_PROBS))
    x, y, theta = lattice.xy[ids, 0], lattice.xy[ids, 1], lattice.theta[ids]
    out = render(Scene.from_house(house), camera, x, y, theta, pitch, rgb=True)
    return {"house": house, "rgb": out["rgb"], "semantic": out["semantic"],
            "pose": np.stack([x, y, theta, pitch], axis=1)}


def build_dataset(houses, views_per_house: int, instances, rng: np.random.Generator, min_area: int = 30,
                  camera: CameraConfig | None = None) -> DetectionDataset:
    """Render views of each house and pair them with target images (positives and matched negatives)."""
    camera = camera or CameraConfig()
    W, H = camera.width, camera.height
    instances = tuple(instances)
    views, sems, view_house, view_pose = [], [], [], []
    target_keys: list[tuple[str, int]] = []
    target_id: dict[tuple[str, int], int] = {}
    pairs: list[tuple[int, int, float, np.ndarray, int]] = []  # view, target, label, box, area

    def target(cat: str) -> int:
        key = (cat, int(instances[rng.integers(len(instances))]))
        if key not in target_id:
            target_id[key] = len(target_keys)
            target_keys.append(key)
        return target_id[key]

    for key in houses:
        key = house_key(key)
        r = render_views(key, views_per_house, rng, camera)
        base = len(view_house)
        areas = category_areas(r["semantic"])  # (n, NUM_CLASSES)
        boxes = all_bounding_boxes(r["semantic"])  # (n, NUM_CLASSES, 4)
        views.append(r["rgb"])
        sems.append(r["semantic"])
        view_house += [key] * views_per_house
        view_pose.append(r["pose"])
        house_cats = r["house"].categories
        labels = {c: label_of(c) for c in house_cats}
        for v in range(views_per_house):
            in_view = [c for c in house_cats if areas[v, labels[c]] >= min_area]
            if not in_view:
                continue
            cat = in_view[rng.integers(len(in_view))]
            lab = labels[cat]
            # the matched negative: the same category, a view of this house where it is absent
            absent = np.flatnonzero(areas[:, lab] == 0)
            if absent.size == 0:  # in view at every sampled pose: no negative to match
                continue
            u = int(absent[rng.integers(absent.size)])
            pairs.append((base + v, target(cat), 1.0, box_from_pixels(boxes[v, lab], W, H), int(areas[v, lab])))
            pairs.append((base + u, target(cat), 0.0, np.zeros(4, np.float32), 0))
    tgt = np.zeros((0, H, W, 3), np.uint8)
    if target_keys:
        tgt = np.stack([target_image(c, i, camera) for c, i in target_keys])
    order = rng.permutation(len(pairs))
    pairs = [pairs[i] for i in order]
    return DetectionDataset(
        views=np.concatenate(views), semantic=np.concatenate(sems),
        view_house=np.asarray(view_house, dtype=object), view_pose=np.concatenate(view_pose),
        targets=tgt, target_keys=target_keys,
        view_index=np.array([p[0] for p in pairs], dtype=np.int64),
        target_index=np.array([p[1] for p in pairs], dtype=np.int64),
        labels=np.array([p[2] for p in pairs], dtype=np.float32),
        boxes=np.array([p[3] for p in pairs], dtype=np.float32).reshape(-1, 4),
        area=np.array([p[4] for p in pairs], dtype=np.int32),
    )


def make_splits(cfg: DatasetConfig, camera: CameraConfig | None = None) -> dict[str, DetectionDataset]:
    """The three splits: "train", "held_out_houses", "unseen_instances" (see the module docstring)."""
    rng = np.random.default_rng(cfg.seed)
    kw = dict(min_area=cfg.min_area, camera=camera)
    return {
        "train": build_dataset(cfg.train_houses, cfg.views_per_house, cfg.train_instances, rng, **kw),
        "held_out_houses": build_dataset(cfg.test_houses, cfg.views_per_house, cfg.train_instances, rng, **kw),
        "unseen_instances": build_dataset(cfg.train_houses, max(cfg.views_per_house // 2, 1), cfg.unseen_instances,
                                          rng, **kw),
    }


def object_crops(ds: DetectionDataset, min_area: int = 30, margin: float = 0.15) -> tuple[np.ndarray, np.ndarray]:
    """Crops of every object in the data set's views, resized to the view size, with category labels.

    The trunk's pre-training data (the stand-in for ImageNet): (N, H, W, 3) uint8 crops and
    (N,) category indices into CATEGORY_NAMES.
    """
    V, H, W = ds.semantic.shape
    areas = category_areas(ds.semantic)[:, 3:]  # objects only
    boxes = all_bounding_boxes(ds.semantic)[:, 3:]
    crops, labels = [], []
    for v, c in zip(*np.nonzero(areas >= min_area)):
        x0, y0, w, h = (int(b) for b in boxes[v, c])
        mx, my = int(round(margin * w)), int(round(margin * h))
        xa, xb = max(x0 - mx, 0), min(x0 + w + mx, W)
        ya, yb = max(y0 - my, 0), min(y0 + h + my, H)
        crops.append(cv2.resize(ds.views[v, ya:yb, xa:xb], (W, H), interpolation=cv2.INTER_LINEAR))
        labels.append(c)
    if not crops:
        return np.zeros((0, H, W, 3), np.uint8), np.zeros(0, np.int64)
    return np.stack(crops), np.asarray(labels, dtype=np.int64)


__all__ = ["DatasetConfig", "DetectionDataset", "house_from_key", "house_key", "house_keys", "TRAIN_INSTANCES",
           "UNSEEN_INSTANCES", "box_from_pixels", "box_to_pixels", "build_dataset", "make_splits", "object_crops",
           "render_views"]
