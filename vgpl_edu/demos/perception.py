"""The three perception modules of section 6.2: a demonstration video -> quads (o, s, a, s').

- Action detection (after Lea et al., 2016, temporal convolutional networks): an opencv hand
  tracker (skin colour -> mask -> centroid) gives per-frame motion and appearance features
  around the hand; a small dilated 1-D convolution labels every frame with a primitive or
  "none"; runs of one label become the video's action segments.
- Object recognition (after Lei et al., 2012): a small CNN names the object in a crop around
  the hand at the segment's first frame (the hand itself masked out).
- Object-state perception (after Yang et al., 2013): the same CNN shape names the object's state
  in the crops at the segment's first frame (state before) and last frame (state after).

The robot's low level also looks: `locate_objects` finds every object of the scene in a camera
frame by its known colours (opencv masks, as the hand tracker), and the controllers aim there.

All three are trained on the ground truth kept beside training videos and scored on held-out
ones (`evaluate_perception`).
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import lru_cache

import cv2
import numpy as np
import torch
from torch import nn

from ..budget import progress
from ..utils import TorchThreads, seed_everything
from .demonstrator import Video
from .primitives import HOLD, NO_ACTION, PRIMITIVES
from .tabletop import FRAME_SHAPE, GRIP, LOOKS, PX_PER_M, ROBOT_RGB, SKIN_RGB, SLEEVE_RGB, TABLE, TABLE_RGB

ACTION_LABELS = (NO_ACTION,) + PRIMITIVES
CROP = 40  # pixels (0.2 m) around the hand or an object


@dataclass
class PerceptionConfig:
    """Training settings of the three modules."""

    epochs_action: int = 40  # passes over the training videos for the action detector
    epochs_crops: int = 20  # passes over the crops for the object and state networks
    lr: float = 3e-3  # Adam learning rate, all three
    crops_per_video: int = 40  # extra object-centred crops drawn per training video
    min_segment: int = 3  # shortest run of one label kept as an action segment (frames)
    seed: int = 0  # initial weights and crop sampling


# --- the hand tracker and the object localiser (opencv) ------------------------------------
def _mask(frame: np.ndarray, rgb, tol: int = 24) -> np.ndarray:
    lo, hi = _bounds(tuple(int(v) for v in rgb), tol)
    return cv2.inRange(frame, lo, hi)


@lru_cache(maxsize=None)
def _bounds(rgb: tuple[int, ...], tol: int) -> tuple[np.ndarray, np.ndarray]:
    """A colour's inRange bounds, +-tol clipped to 0..255 (computed once per colour: masks run per frame)."""
    lo = np.clip(np.array(rgb) - tol, 0, 255).astype(np.uint8)
    hi = np.clip(np.array(rgb) + tol, 0, 255).astype(np.uint8)
    lo.flags.writeable = hi.flags.writeable = False
    return lo, hi


def _hand_mask(frame: np.ndarray) -> np.ndarray:
    """The pixels of a hand, its sleeve or the robot's arm (255) in a frame or a crop."""
    return _mask(frame, SKIN_RGB) | _mask(frame, SLEEVE_RGB) | _mask(frame, ROBOT_RGB, 12)


def table_point(u: float, v: float) -> np.ndarray:
    """Image pixel (column u, row v) -> table point (x, y) in metres: the inverse of the renderer's
    mapping (`Tabletop._px`: x -> x * PX_PER_M, y -> (TABLE[1] - y) * PX_PER_M; y = 0 at the bottom)."""
    return np.array([u / PX_PER_M, TABLE[1] - v / PX_PER_M])


_KERNEL = np.ones((3, 3), np.uint8)


def track_hand(frames: np.ndarray) -> np.ndarray:
    """The hand's position (metres) in every frame: the centroid of the skin-coloured pixels
    (after a morphological opening, which removes isolated pixels of camera noise).

    A frame without skin (hand out of view) repeats the last position found.
    """
    track, last = [], np.array([TABLE[0] / 2, 0.0])
    for frame in frames:
        skin = cv2.morphologyEx(_mask(frame, SKIN_RGB), cv2.MORPH_OPEN, _KERNEL)  # drop lone noisy pixels
        m = cv2.moments(skin, binaryImage=True)
        if m["m00"] > 5:
            last = table_point(m["m10"] / m["m00"], m["m01"] / m["m00"])
        track.append(last)
    return np.array(track)


MIN_BLOB = 12  # pixels of area: the smallest blob taken for an object (the ball, the smallest, covers about 50)
RIMS = {"bowl": (150, 150, 150)}  # the bowl's grey rim (as Tabletop draws it), unbroken around what is in it
_PIECES = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (9, 9))  # joins the pieces of a chopped object
_NEAR_HAND = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (11, 11))  # 5 px around the arm: its edge, the gripper


def object_colours(name: str) -> tuple[tuple[int, int, int], ...]:
    """The colours an object can show: its own, its flesh (produce peeled or chopped), its rim."""
    look = LOOKS[name]
    return (look.rgb,) + ((look.flesh,) if look.flesh else ()) + ((RIMS[name],) if name in RIMS else ())


def _check_frame(frame) -> None:
    if not isinstance(frame, np.ndarray) or frame.shape != FRAME_SHAPE or frame.dtype != np.uint8:
        got = f"{frame.shape} {frame.dtype}" if isinstance(frame, np.ndarray) else type(frame).__name__
        raise ValueError(f"frame must be a uint8 RGB camera frame of shape {FRAME_SHAPE}; got {got}")


def locate_objects(frame: np.ndarray, objects: Iterable[str], near: Mapping[str, object] | None = None
                   ) -> dict[str, np.ndarray | None]:
    """Where a camera frame puts each object: {name: (x, y) table metres, or None where not visible}.

    An object's pixels are those of its known colours (`object_colours`); an opening drops lone
    noisy pixels and a closing joins a chopped object's pieces into one blob. A blob's centre is
    that of its outer contour, filled, so what lies on or in it (a box on a box, the pieces in the
    bowl, a cup's inside) does not move it. Of several blobs of its colours (a peeled cucumber
    and chopped lettuce share a flesh colour) the object is the one nearest `near[name]`, where
    the caller last saw or put it, and without that the largest.

    Not visible, reported None: no blob of its colours of MIN_BLOB pixels (off the frame, under
    another object), or the blob comes within 5 px of the hand or the arm (their blurred edge,
    the gripper), which may hide part of it: its centre would be off (a held object, under the
    gripper, almost always is). The caller decides where an unseen object is; `GraphPolicy`
    keeps the last position it perceived (or the place it put the object).
    """
    _check_frame(frame)
    objects = list(objects)
    unknown = [o for o in objects if o not in LOOKS]
    if unknown:
        raise ValueError(f"unknown object {unknown[0]!r}; known: {', '.join(LOOKS)}")
    near = near or {}
    hand = cv2.dilate(cv2.morphologyEx(_hand_mask(frame), cv2.MORPH_OPEN, _KERNEL), _NEAR_HAND)
    found: dict[str, np.ndarray | None] = {}
    for name in objects:
        mask = np.zeros(frame.shape[:2], np.uint8)
        for rgb in object_colours(name):
            mask |= _mask(frame, rgb)
        mask = cv2.morphologyEx(cv2.morphologyEx(mask, cv2.MORPH_OPEN, _KERNEL), cv2.MORPH_CLOSE, _PIECES)
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        blobs = []  # (area, centre, contour)
        for c in contours:
            m = cv2.moments(c)
            if m["m00"] >= MIN_BLOB:
                blobs.append((m["m00"], table_point(m["m10"] / m["m00"], m["m01"] / m["m00"]), c))
        if not blobs:
            found[name] = None
            continue
        if name in near:
            _, centre, contour = min(blobs, key=lambda b: float(np.linalg.norm(b[1] - np.asarray(near[name]))))
        else:
            _, centre, contour = max(blobs, key=lambda b: b[0])
        filled = cv2.drawContours(np.zeros_like(mask), [contour], -1, 255, cv2.FILLED)
        found[name] = None if (filled & hand).any() else centre
    return found


def reach_points(frames: np.ndarray, track: np.ndarray) -> np.ndarray:
    """Where the hand acts in every frame: GRIP beyond the hand, away from the arm.

    The arm's direction comes from the sleeve pixels near the hand (their centroid -> the hand).
    """
    out = track.copy()
    for t, (frame, hand) in enumerate(zip(frames, track)):
        window = crop(frame, hand, 48, hide_hand=False)
        ys, xs = np.nonzero(_mask(window, SLEEVE_RGB))
        if len(xs) < 5:
            continue
        d = np.array([24 - xs.mean(), ys.mean() - 24])  # sleeve centroid -> hand, in table axes
        out[t] = hand + GRIP * d / (np.linalg.norm(d) + 1e-9)
    return out


def crop(frame: np.ndarray, xy, size: int = CROP, hide_hand: bool = True) -> np.ndarray:
    """A size x size crop centred at table point `xy`, hand, arm and gripper painted table colour."""
    h, w = frame.shape[:2]
    cx, cy = min(max(round(xy[0] * PX_PER_M), 0), w), min(max(round((TABLE[1] - xy[1]) * PX_PER_M), 0), h)
    r0, c0, side = cy - size // 2, cx - size // 2, 2 * (size // 2)
    out = np.empty((side, side, frame.shape[2]), frame.dtype)
    out[:] = TABLE_RGB  # beyond the frame: table colour
    fr0, fr1, fc0, fc1 = max(r0, 0), min(r0 + side, h), max(c0, 0), min(c0 + side, w)
    if fr0 < fr1 and fc0 < fc1:
        out[fr0 - r0:fr1 - r0, fc0 - c0:fc1 - c0] = frame[fr0:fr1, fc0:fc1]
    if hide_hand:
        out[_hand_mask(out) > 0] = TABLE_RGB
    return out


def frame_features(frames: np.ndarray, track: np.ndarray) -> np.ndarray:
    """(T, 9) per-frame features for action detection: hand velocity and speed (cm per frame),
    mean colour around the hand, and how much that neighbourhood changed since the last frame."""
    T = len(frames)
    vel = np.diff(track, axis=0, prepend=track[:1]) * 100
    colour, change = np.zeros((T, 3)), np.zeros((T, 3))
    previous = None
    for t in range(T):
        patch = crop(frames[t], track[t], 32).astype(np.float32) / 255
        colour[t] = patch.mean(axis=(0, 1))
        change[t] = 0 if previous is None else np.abs(patch - previous).mean(axis=(0, 1)) * 10
        previous = patch
    speed = np.linalg.norm(vel, axis=1, keepdims=True)
    return np.concatenate([vel, speed, colour, change], axis=1).astype(np.float32)


# --- the networks ---------------------------------------------------------------------------
class ActionTCN(nn.Module):
    """Dilated 1-D convolutions over per-frame features -> a primitive label per frame."""

    def __init__(self, n_features: int = 9, hidden: int = 32, n_labels: int = len(ACTION_LABELS)) -> None:
        super().__init__()
        self.net = nn.Sequential(
            nn.Conv1d(n_features, hidden, 5, padding=2), nn.ReLU(),
            nn.Conv1d(hidden, hidden, 5, padding=4, dilation=2), nn.ReLU(),
            nn.Conv1d(hidden, hidden, 5, padding=8, dilation=4), nn.ReLU(),
            nn.Conv1d(hidden, n_labels, 1))

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (B, T, F) -> (B, T, n_labels)
        return self.net(x.transpose(1, 2)).transpose(1, 2)


class CropNet(nn.Module):
    """A small CNN over a 40 x 40 crop -> one of n labels (object names or object states)."""

    def __init__(self, n_labels: int) -> None:
        super().__init__()
        self.net = nn.Sequential(
            nn.Conv2d(3, 16, 5, stride=2, padding=2), nn.ReLU(),  # 20 x 20
            nn.Conv2d(16, 32, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2),  # 10 x 10
            nn.Conv2d(32, 32, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2),  # 5 x 5
            nn.Flatten(), nn.Linear(32 * 25, 64), nn.ReLU(), nn.Linear(64, n_labels))

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (B, 40, 40, 3) uint8 -> (B, n)
        return self.net(x.permute(0, 3, 1, 2).float() / 255)


def _fit(net: nn.Module, xs: list[torch.Tensor], ys: list[torch.Tensor], epochs: int, lr: float,
         rng: np.random.Generator, desc: str) -> list[float]:
    """Adam on cross-entropy over a list of (input, label) batches; returns the mean loss per epoch."""
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    losses = []
    for _ in progress(range(epochs), desc=desc, leave=False):
        total = 0.0
        for i in rng.permutation(len(xs)):
            logits = net(xs[i])
            loss = nn.functional.cross_entropy(logits.reshape(-1, logits.shape[-1]), ys[i].reshape(-1))
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item()
        losses.append(total / len(xs))
    return losses


def smooth_labels(labels: list[str], window: int = 5) -> list[str]:
    """Each frame's label replaced by the most common label in a window around it (kept on a tie)."""
    half = window // 2
    out = []
    for t in range(len(labels)):
        around = labels[max(0, t - half): t + half + 1]
        mode = max(dict.fromkeys(around), key=around.count)
        out.append(mode if around.count(mode) > around.count(labels[t]) else labels[t])
    return out


def segments_from_labels(labels: list[str], min_len: int = 3) -> list[tuple[int, int, str]]:
    """Runs of one primitive label, at least `min_len` frames long: (first, last, action)."""
    runs, start = [], 0
    for t in range(1, len(labels) + 1):
        if t == len(labels) or labels[t] != labels[start]:
            if labels[start] != NO_ACTION and t - start >= min_len:
                runs.append((start, t - 1, labels[start]))
            start = t
    return runs


# --- the three modules together -------------------------------------------------------------
@dataclass
class Perception:
    """The trained modules: action TCN, object CropNet, state CropNet, and their label sets."""

    action_net: ActionTCN
    object_net: CropNet
    state_net: CropNet
    objects: tuple[str, ...]
    states: tuple[str, ...]
    config: PerceptionConfig = field(default_factory=PerceptionConfig)

    @torch.no_grad()
    def detect_actions(self, frames: np.ndarray, track: np.ndarray | None = None) -> list[str]:
        """A primitive label (or "none") for every frame."""
        track = track_hand(frames) if track is None else track
        logits = self.action_net(torch.from_numpy(frame_features(frames, track))[None])[0]
        return [ACTION_LABELS[i] for i in logits.argmax(-1).tolist()]

    @torch.no_grad()
    def recognize_object(self, crops: np.ndarray) -> list[str]:
        return [self.objects[i] for i in self.object_net(torch.from_numpy(np.asarray(crops))).argmax(-1).tolist()]

    @torch.no_grad()
    def state_scores(self, crops: np.ndarray) -> np.ndarray:
        """(N, len(states)) log-probabilities of each state for each crop."""
        return torch.log_softmax(self.state_net(torch.from_numpy(np.asarray(crops))), -1).numpy()

    def perceive_state(self, crops: np.ndarray) -> list[str]:
        return [self.states[i] for i in self.state_scores(crops).argmax(-1).tolist()]

    def perceive(self, frames: np.ndarray, labels: list[str] | None = None
                 ) -> tuple[list[tuple[str, str, str, str]], list[tuple[int, int, str]]]:
        """A video's perceived quads (o, s, a, s') and the action segments they come from.

        A primitive starts and ends with the hand still (primitives.HOLD frames): the object and
        its state before are read where the hand acts in the segment's first frame, from that
        frame and the next two (a vote of three crops); the state after from the last three.
        `labels`: the action detector's per-frame labels, if already computed.
        """
        track = track_hand(frames)
        labels = self.detect_actions(frames, track) if labels is None else labels
        segments = segments_from_labels(smooth_labels(labels), self.config.min_segment)
        if not segments:
            return [], []
        reach = reach_points(frames, track)
        before = [_window(frames, reach[a], a, +1) for a, _, _ in segments]
        after = [_window(frames, reach[b], b, -1) for _, b, _ in segments]
        objects = _vote(self.recognize_object(np.concatenate(before)))
        states_before = _vote(self.perceive_state(np.concatenate(before)))
        states_after = _vote(self.perceive_state(np.concatenate(after)))
        quads = [(o, s, a, s2) for o, s, (_, _, a), s2 in zip(objects, states_before, segments, states_after)]
        return quads, segments


VOTE = HOLD  # crops per reading: the segment's first (last) frame and the two after (before) it


def _window_frames(t: int, direction: int, n_frames: int) -> list[int]:
    return [min(max(t + direction * k, 0), n_frames - 1) for k in range(VOTE)]


def _window(frames: np.ndarray, xy, t: int, direction: int) -> np.ndarray:
    return np.stack([crop(frames[u], xy) for u in _window_frames(t, direction, len(frames))])


def _vote(labels: list[str]) -> list[str]:
    """The most common label of each group of VOTE (the first one, nearest the segment, on a tie)."""
    groups = [labels[i:i + VOTE] for i in range(0, len(labels), VOTE)]
    return [max(g, key=g.count) for g in groups]


def _training_crops(video: Video, rng: np.random.Generator, n_extra: int):
    """(crops, object labels, state labels): at the hand at each step's first and last frame, and
    centred on random objects in random frames (what the robot sees of the scene)."""
    from .tasks import get_task

    task = get_task(video.demo.task)
    crops, objects, states = [], [], []
    reach = reach_points(video.frames, video.hand_track)
    for (first, last), quad in zip(video.segments, video.quads):
        for t, direction in ((first, +1), (last, -1)):
            for u in _window_frames(t, direction, len(video.frames)):
                crops.append(crop(video.frames[u], reach[t] + rng.normal(0, 0.005, 2)))
                objects.append(quad[0])
                states.append(video.states[u][quad[0]])
    for _ in range(n_extra):
        t, k = int(rng.integers(len(video.frames))), int(rng.integers(len(task.objects)))
        obj = task.objects[k]
        crops.append(crop(video.frames[t], video.positions[t, k] + rng.normal(0, 0.005, 2)))
        objects.append(obj)
        states.append(video.states[t][obj])
    return crops, objects, states


@TorchThreads(1)  # small networks: one thread is the fastest on 2 cores (restored on return)
def train_perception(videos: list[Video], config: PerceptionConfig | None = None) -> Perception:
    """Train the three modules on the ground truth of `videos`."""
    config = config or PerceptionConfig()
    rng = seed_everything(config.seed)
    xs, ys, crops, objs, states = [], [], [], [], []
    for v in videos:
        xs.append(torch.from_numpy(frame_features(v.frames, track_hand(v.frames)))[None])
        ys.append(torch.tensor([ACTION_LABELS.index(a) for a in v.labels])[None])
        c, o, s = _training_crops(v, rng, config.crops_per_video)
        crops += c
        objs += o
        states += s
    object_names, state_names = tuple(sorted(set(objs))), tuple(sorted(set(states)))
    action_net, object_net, state_net = ActionTCN(), CropNet(len(object_names)), CropNet(len(state_names))
    _fit(action_net, xs, ys, config.epochs_action, config.lr, rng, "action detector")
    batches = np.array_split(rng.permutation(len(crops)), max(1, len(crops) // 64))
    images = torch.from_numpy(np.stack(crops))
    o = torch.tensor([object_names.index(x) for x in objs])
    s = torch.tensor([state_names.index(x) for x in states])
    _fit(object_net, [images[b] for b in batches], [o[b] for b in batches], config.epochs_crops, config.lr, rng, "objects")
    _fit(state_net, [images[b] for b in batches], [s[b] for b in batches], config.epochs_crops, config.lr, rng, "states")
    for net in (action_net, object_net, state_net):
        net.eval()
    return Perception(action_net, object_net, state_net, object_names, state_names, config)


def _overlap(a: tuple[int, int], b: tuple[int, int]) -> float:
    inter = max(0, min(a[1], b[1]) - max(a[0], b[0]) + 1)
    return inter / (max(a[1], b[1]) - min(a[0], b[0]) + 1)


def evaluate_perception(perception: Perception, videos: list[Video]) -> dict[str, float]:
    """Accuracy of each module on videos (held out from training).

    action_frames: share of frames labelled right; segments_precision / _recall: detected
    segments matching a true step (same action, overlap IoU >= 0.5); object, state_before,
    state_after: accuracy on the matched segments; quads: share of true steps whose perceived
    quad is exactly right; videos_exact: share of videos whose whole quad sequence is right.
    """
    n_frames = right_frames = n_found = n_true = n_matched = 0
    right = {"object": 0, "state_before": 0, "state_after": 0, "quads": 0}
    exact = 0
    for v in videos:
        labels = perception.detect_actions(v.frames)
        n_frames += len(labels)
        right_frames += sum(a == b for a, b in zip(labels, v.labels))
        quads, segments = perception.perceive(v.frames, labels)
        exact += list(quads) == list(v.quads)
        n_found += len(segments)
        n_true += len(v.segments)
        used = set()
        for (first, last), truth in zip(v.segments, v.quads):
            match = next((i for i, (a, b, act) in enumerate(segments)
                          if i not in used and act == truth[2] and _overlap((a, b), (first, last)) >= 0.5), None)
            if match is None:
                continue
            used.add(match)
            n_matched += 1
            q = quads[match]
            right["object"] += q[0] == truth[0]
            right["state_before"] += q[1] == truth[1]
            right["state_after"] += q[3] == truth[3]
            right["quads"] += tuple(q) == tuple(truth)
    m = max(n_matched, 1)
    return {"action_frames": right_frames / max(n_frames, 1),
            "segments_precision": n_matched / max(n_found, 1), "segments_recall": n_matched / max(n_true, 1),
            "object": right["object"] / m, "state_before": right["state_before"] / m,
            "state_after": right["state_after"] / m, "quads": right["quads"] / max(n_true, 1),
            "videos_exact": exact / max(len(videos), 1)}
