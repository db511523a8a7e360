"""Observation images and their 10x10 versions, shared by the envs and the wrappers; and the
argument checks every env of the package shares (ints, actions, reset options, stepping without
a running episode).

Chapters 3-5 feed policies semantic and depth images (and chapter 4 a target attention mask)
resized to 10x10. Depth and the mask are area-averaged (each output cell is the mean of the
input pixels it covers, like cv2.INTER_AREA); semantic labels are sampled at the cell centres
(labels cannot be averaged). Written as two small matrix products so that a batch of poses
and a single frame give bit-identical results.
"""
from __future__ import annotations

import difflib
import operator
from collections.abc import Iterable, Mapping
from functools import lru_cache
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from ..utils.checks import check_int, got as _got, is_int  # noqa: F401 - the envs import them from here too
from ..world.camera import CameraConfig
from ..world.catalog import CATEGORY_NAMES, NUM_CLASSES

CURRICULUM_HEAD_START = 10
"""section 5.4.1's curriculum: episode k starts among the nearest (k + 10) / curriculum_episodes of the starts"""


def curriculum_count(n: int, episode: int, curriculum_episodes: int) -> int:
    """How many of `n` starts, nearest to the goal first, episode `episode` (0, 1, ...) may start from
    under section 5.4.1's curriculum of `curriculum_episodes` episodes: the nearest share
    (episode + 10) / curriculum_episodes, at least one; all of them once the curriculum is over."""
    return max(int(n * min((int(episode) + CURRICULUM_HEAD_START) / curriculum_episodes, 1.0)), 1)


SMALL = 10  # side of the resized images
IMAGE_KEYS = ("rgb", "semantic", "depth", "mask")
SMALL_KEYS = ("semantic10", "depth10", "mask10")
OBSERVATION_KEYS = IMAGE_KEYS + SMALL_KEYS


@lru_cache(maxsize=16)
def area_weights(n_in: int, n_out: int = SMALL) -> np.ndarray:
    """(n_out, n_in) matrix: row i averages the input pixels covered by output cell i."""
    w = np.zeros((n_out, n_in), dtype=np.float64)
    scale = n_in / n_out
    for i in range(n_out):
        lo, hi = i * scale, (i + 1) * scale
        for j in range(int(np.floor(lo)), min(int(np.ceil(hi)), n_in)):
            w[i, j] = (min(hi, j + 1) - max(lo, j)) / scale
    w = w.astype(np.float32)
    w.flags.writeable = False
    return w


def resize_area(images: np.ndarray, n: int = SMALL) -> np.ndarray:
    """Area-average (..., H, W) float images to (..., n, n) float32."""
    H, W = images.shape[-2:]
    return (area_weights(H, n) @ images.astype(np.float32) @ area_weights(W, n).T).astype(np.float32)


def resize_labels(labels: np.ndarray, n: int = SMALL) -> np.ndarray:
    """Sample (..., H, W) label images at the centres of an n x n grid."""
    H, W = labels.shape[-2:]
    rows = ((np.arange(n) + 0.5) * H / n).astype(np.int64)
    cols = ((np.arange(n) + 0.5) * W / n).astype(np.int64)
    return labels[..., rows[:, None], cols[None, :]]


def check_observation(observation, allow_empty: bool = False) -> tuple[str, ...]:
    """Validate the `observation` argument: a key or a tuple (list) of known keys (empty only with
    `allow_empty`, where the caller's extra observations are all the policy sees)."""
    if isinstance(observation, str):
        observation = (observation,)
    if not isinstance(observation, (tuple, list)):
        raise ValueError(f"observation must be a key or a tuple of keys of {', '.join(OBSERVATION_KEYS)}; "
                         f"got {observation!r}")
    keys = tuple(observation)
    if not keys and not allow_empty:
        raise ValueError(f"observation must name at least one of {', '.join(OBSERVATION_KEYS)}")
    for k in keys:
        if k not in OBSERVATION_KEYS:
            raise ValueError(f"observation: unknown key {k!r}; allowed: {', '.join(OBSERVATION_KEYS)}")
    if len(set(keys)) != len(keys):
        raise ValueError(f"observation: keys repeat in {keys}")
    return keys


def image_space(key: str, cam: CameraConfig) -> spaces.Box:
    """The gymnasium space of one observation key ("...10" keys are 10x10)."""
    if key not in OBSERVATION_KEYS:
        raise ValueError(f"observation: unknown key {key!r}; allowed: {', '.join(OBSERVATION_KEYS)}")
    if key == "rgb":
        return spaces.Box(0, 255, (cam.height, cam.width, 3), np.uint8)
    shape = (SMALL, SMALL) if key.endswith("10") else (cam.height, cam.width)
    base = key.removesuffix("10")
    if base == "semantic":
        return spaces.Box(0, NUM_CLASSES - 1, shape, np.uint8)
    high = cam.max_depth if base == "depth" else 1.0  # depth in metres, mask in [0, 1]
    return spaces.Box(0.0, high, shape, np.float32)


def target_space(target_as: str, cam: CameraConfig) -> tuple[str, spaces.Box]:
    """The goal description's key and space: a one-hot label or a target image."""
    if target_as == "label":
        return "target", spaces.Box(0.0, 1.0, (len(CATEGORY_NAMES),), np.float32)
    if target_as == "image":
        return "target_image", spaces.Box(0, 255, (cam.height, cam.width, 3), np.uint8)
    raise ValueError(f"target_as must be one of 'label', 'image'; got {target_as!r}")


def check_extra_observations(extra, num_poses: int, targets, where: str = "extra_observations") -> dict:
    """Validate caller-given tabulated observations: {key: array (P, ...)} (per pose) or
    {key: {target: array (P, ...)}} (per target and pose), e.g. chapter 2's frozen-trunk features
    of every pose's view. Returns {key: (kind, value)} with kind "pose" or "target"; arrays are
    made read-only."""
    if extra is None:
        return {}
    if not isinstance(extra, dict):
        raise ValueError(f"{where} must be a dict {{key: per-pose array or {{target: per-pose array}}}}; got {type(extra).__name__}")
    out = {}
    for key, value in extra.items():
        if not isinstance(key, str) or key in OBSERVATION_KEYS or key in ("target", "target_image"):
            raise ValueError(f"{where}: key {key!r} must be a new name (not one of {', '.join(OBSERVATION_KEYS)}, "
                             "target, target_image)")
        if isinstance(value, dict):
            missing = [t for t in targets if t not in value]
            if missing:
                raise ValueError(f"{where}[{key!r}] is per target but lacks {', '.join(map(repr, missing))}")
            arrays = {t: _pose_array(value[t], num_poses, f"{where}[{key!r}][{t!r}]") for t in targets}
            shapes = {(a.shape[1:], a.dtype) for a in arrays.values()}
            if len(shapes) != 1:
                raise ValueError(f"{where}[{key!r}]: every target's array must have the same shape and dtype")
            out[key] = ("target", arrays)
        else:
            out[key] = ("pose", _pose_array(value, num_poses, f"{where}[{key!r}]"))
    return out


def _pose_array(value, num_poses: int, where: str) -> np.ndarray:
    arr = np.asarray(value)
    if arr.ndim < 1 or arr.shape[0] != num_poses:
        raise ValueError(f"{where} must have one row per lattice pose ({num_poses}); got shape {arr.shape}")
    if arr.dtype.kind not in "iuf":
        raise ValueError(f"{where} must be a numeric array; got dtype {arr.dtype}")
    if arr.flags.writeable:
        arr = arr.view()
        arr.flags.writeable = False
    return arr


def extra_space(arr: np.ndarray) -> spaces.Box:
    """The space of one row of an extra observation table."""
    if arr.dtype.kind in "iu":
        info = np.iinfo(arr.dtype)
        return spaces.Box(info.min, info.max, arr.shape[1:], arr.dtype)
    return spaces.Box(-np.inf, np.inf, arr.shape[1:], arr.dtype)


# ---------------------------------------------------------------------------- argument checks of every env
EPISODE_ENDED = "episode ended (terminated/truncated): call reset() before step()"
NOT_STARTED = "call reset() before step()"


class EpisodeNotRunning(ResetNeeded, RuntimeError):
    """step() with no episode running: before the first reset() or after the episode ended.
    Gymnasium's `ResetNeeded` (what its OrderEnforcing wrapper raises), and a RuntimeError."""


def check_action(action: Any, n: int, space: str) -> int:
    """`action` as an index into `Discrete(n)`: an int, a numpy integer or a 0-d integer array;
    a bool, a float, a string or an integer out of [0, n) is a ValueError naming the action
    space (`space`, e.g. "(up, down, left, right)"). The envs call it only off their fast path
    (`type(action) is int` and in range)."""
    if isinstance(action, np.integer):  # e.g. an action space's sample()
        a = int(action)
    elif isinstance(action, (bool, np.bool_)) or "bool" in str(getattr(action, "dtype", "")):
        a = None  # a bool (or a bool tensor) is not an action
    else:
        try:
            a = operator.index(action)  # an int, a 0-d integer array (or tensor)
        except TypeError:
            a = None
    if a is None or not 0 <= a < n:
        raise ValueError(f"action must be an int in [0, {n}) {space}; got {_got(action)}")
    return a


def check_options(options: Any, known: Iterable[str]) -> dict:
    """The reset `options` as a dict (None: empty) whose keys are all `known`, else a
    ValueError naming the unknown key, the known ones and a close match ("did you mean ...?")."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"options must be a dict of reset options or None; got {_got(options)}")
    known = tuple(known)
    for key in options:
        if key not in known:
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ValueError(f"options: unknown key {key!r}; allowed: {', '.join(known)}{hint}")
    return dict(options)


def check_seed(seed: Any, name: str = "seed") -> int | None:
    """A reset seed: None or an int >= 0 (a numpy integer becomes an int, as gymnasium's seeding
    wants one; a bool is not a seed)."""
    return None if seed is None else check_int(name, seed, 0, what=" or None")
