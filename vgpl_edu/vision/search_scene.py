"""What chapter 2's policy sees at every lattice pose of a scene, computed once from the detector.

The world is static and the robot's poses form a lattice, so the policy's inputs of Figure 2.4
are a pure function of the pose and can be tabulated once per scene:

- the frozen trunk's features of the view at every pose (the detector's trunk, the stand-in
  for the dissertation's ResNet-50), and of each target image;
- the detector's output at every (target, pose): its box area (what the rewards are built on,
  0 where it says "not in view") and the 5 x 5 binary location map of where it puts the target;
- RF1's goal size per target (the 5th largest true box, Sec. 2.3.2).

`build_search_scene` makes a `SearchScene` from a trained `SiameseDetector`; the A2C agent
(`vgpl_edu.agents.a2c.search_env`) hands its arrays to the vector env as extra observation
keys and its areas to the rewards of `vgpl_edu.rewards`.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Callable, Sequence

import numpy as np
import torch

from ..envs.object_search import ObjectSearchEnv
from ..rewards import GroundTruthBoxArea, goal_area_threshold
from ..utils import TorchThreads
from .detector import detected_areas

GRID = 5  # the location map is GRID x GRID


def location_maps(prob: np.ndarray, boxes: np.ndarray, threshold: float, n: int = GRID) -> np.ndarray:
    """The detector's binary location maps (N, n * n): a cell is 1 where the predicted box
    (centre x, centre y, w, h, normalised) overlaps it and the presence probability is at
    least `threshold`; all zeros where the target is not detected. Row-major, top row first."""
    prob, boxes = np.asarray(prob), np.asarray(boxes, dtype=np.float64)
    lo, hi = boxes[:, :2] - boxes[:, 2:] / 2, boxes[:, :2] + boxes[:, 2:] / 2  # (N, 2) x and y extents
    edges = np.arange(n) / n  # left / top edge of each cell
    cols = (lo[:, :1] < edges + 1 / n) & (hi[:, :1] > edges)  # (N, n)
    rows = (lo[:, 1:] < edges + 1 / n) & (hi[:, 1:] > edges)
    maps = rows[:, :, None] & cols[:, None, :] & (prob >= threshold)[:, None, None]
    return maps.reshape(len(prob), n * n).astype(np.float32)


@dataclass
class SearchScene:
    """The policy's inputs and the detector's outputs at every lattice pose of one scene.

    Built from a trained detector by `build_search_scene`;
    here they are plain arrays, so the agent never imports the vision module.
    """

    name: str  # the scene's name (its house's name)
    house: Any  # the House (or what ObjectSearchEnv takes as `house`)
    targets: tuple[str, ...]  # target categories, T of them
    view_features: np.ndarray  # (P, D) float32 frozen trunk features of each pose's view
    target_features: np.ndarray  # (T, D) float32 frozen trunk features of each target image
    presence: np.ndarray  # (T, P) float32 the detector's presence probability
    location: np.ndarray  # (T, P, GRID * GRID) float32 the detector's binary location maps
    areas: np.ndarray  # (T, P) float32 the detector's box area in pixels, 0 if not detected
    goal_area: np.ndarray  # (T,) float32 RF1's goal size: the 5th largest true box area (pixels)
    image_pixels: int  # W * H of the camera image (k / image_pixels per pixel of area)

    @property
    def num_poses(self) -> int:
        return self.view_features.shape[0]

    @property
    def feature_dim(self) -> int:
        return self.view_features.shape[1]

    def select(self, targets: Sequence[str]) -> "SearchScene":
        """The same scene with only some of its targets (in the given order)."""
        targets = (targets,) if isinstance(targets, str) else tuple(targets)
        for t in targets:
            if t not in self.targets:
                raise ValueError(f"targets: {t!r} is not a target of scene {self.name!r}; "
                                 f"allowed: {', '.join(self.targets)}")
        idx = [self.targets.index(t) for t in targets]
        per_target = ("target_features", "presence", "location", "areas", "goal_area")
        return replace(self, targets=targets, **{f: getattr(self, f)[idx] for f in per_target})

    @property
    def detected_goal(self) -> np.ndarray:
        """(T, P) bool: RF1's goal states as the detector sees them, its box at least `goal_area`."""
        return self.areas >= self.goal_area[:, None]



@torch.no_grad()
@TorchThreads(1)
def build_search_scene(detector, house, targets: Sequence[str], name: str | None = None,
                       view_transform: Callable[[np.ndarray], np.ndarray] | None = None,
                       **env_kwargs: Any) -> SearchScene:
    """The tables of one scene from a trained `SiameseDetector` (its frozen trunk gives the features).

    house: whatever `ObjectSearchEnv` takes; targets: categories of the house.
    view_transform: applied to the (P, H, W, 3) uint8 views before the trunk and the detector
    see them (e.g. `vgpl_edu.world.sensor.SensorShift()` for the Table 2.2 stand-in); the
    target images and the ground truth are not changed. env_kwargs go to `ObjectSearchEnv`.
    """
    targets = (targets,) if isinstance(targets, str) else tuple(targets)
    env = ObjectSearchEnv(house=house, target=targets, target_as="image", action_set="search8",
                          backend="tabulated", observation=("depth10",), **env_kwargs)
    ctx = env.ctx
    views = ctx.image_table("rgb")
    if view_transform is not None:
        views = np.ascontiguousarray(view_transform(views))
    detector.eval()
    f_view = detector.embed(views)  # (P, D)
    f_target = detector.embed(np.stack([ctx.target_image(t, env.target_instance) for t in targets]))  # (T, D)
    presence, location, areas = [], [], []
    for j in range(len(targets)):
        logits, boxes = detector.heads(f_view, f_target[j:j + 1].expand(len(f_view), -1))
        prob, boxes = torch.sigmoid(logits).numpy(), boxes.numpy()
        presence.append(prob)
        areas.append(detected_areas(detector, prob, boxes))
        location.append(location_maps(prob, boxes, detector.cfg.threshold))
    goal_area = [goal_area_threshold(GroundTruthBoxArea().per_pose(ctx, t), ctx.goal_k) for t in targets]
    return SearchScene(
        name=name or env.house.name, house=env.house, targets=targets,
        view_features=f_view.numpy().astype(np.float32), target_features=f_target.numpy().astype(np.float32),
        presence=np.stack(presence).astype(np.float32), location=np.stack(location),
        areas=np.stack(areas).astype(np.float32), goal_area=np.array(goal_area, np.float32),
        image_pixels=env.camera.width * env.camera.height)
