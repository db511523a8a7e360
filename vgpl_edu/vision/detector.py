"""The object recognition module with the target object given (Sec. 2.3.1, Figure 2.2).

A siamese network: one frozen trunk embeds both the current view and the target image; a
separate FC layer projects each embedding; a joint FC layer fuses the two; a classification
head (is the target in view) and a box-regression head (x, y, w, h), each two FC layers.
Trained with Eq. 2.1 (binary cross-entropy + lambda * L2 on the boxes of positives,
lambda = 0.5) by SGD.

The dissertation's trunk is an ImageNet ResNet-50, frozen at res4f (1024 features). Here the
trunk is a small CNN pre-trained on rendered views (`pretrain_trunk`: category classification
of object crops, the stand-in for ImageNet classification) and then frozen. Because it is
frozen, its features are computed once per image and the heads train on them, the same trick
the policy uses with its per-pose tables.

Sizes (the dissertation's in brackets): trunk map C x h x w = 32 x 6 x 8 for a 64 x 48 view,
embedded as its global max-pool plus its 3 x 4 average-pooled map, 32 + 384 = 416 features
[1024]; projections 256 [512]; joint 256 [512].
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from ..utils.checks import check_binary, check_range, check_shape
from ..budget import progress
from ..rewards import DetectorAreaTable
from ..utils import TorchThreads, seed_everything
from ..utils.checkpoint_files import load_checkpoint, read_checkpoint_config, save_checkpoint
from ..world.catalog import CATEGORY_NAMES
from .dataset import DatasetConfig, DetectionDataset, make_splits, object_crops


# ---------------------------------------------------------------- configs
@dataclass
class TrunkConfig:
    """The trunk CNN and its pre-training on object crops (the stand-in for ImageNet)."""

    channels: tuple[int, int, int] = (16, 32, 32)  # output channels of the three conv layers
    epochs: int = 6  # pre-training epochs over the crops
    lr: float = 3e-3  # Adam learning rate of the pre-training
    batch_size: int = 64  # crops per pre-training step
    seed: int = 0  # seed of the initial weights and the crop order

    def __post_init__(self) -> None:
        self.channels = tuple(int(c) for c in self.channels)
        if len(self.channels) != 3 or min(self.channels) < 1:
            raise ValueError(f"channels must be three positive ints; got {self.channels}")
        for name in ("epochs", "batch_size"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be positive; got {getattr(self, name)}")


@dataclass
class DetectorConfig:
    """The siamese detector's layer sizes and its SGD training on Eq. 2.1."""

    proj_dim: int = 256  # FC projection of each input's trunk features (512 in the dissertation)
    joint_dim: int = 256  # joint FC over the two projections (512 in the dissertation)
    head_dim: int = 64  # hidden width of the two-FC classification and regression heads
    box_weight: float = 0.5  # lambda of Eq. 2.1
    lr: float = 0.05  # SGD learning rate
    momentum: float = 0.9  # SGD momentum
    weight_decay: float = 1e-4  # SGD weight decay
    epochs: int = 30  # passes over the training pairs (each pair twice with flip_views)
    batch_size: int = 64  # pairs per SGD step
    threshold: float = 0.5  # presence probability above which the target counts as detected
    flip_views: bool = True  # also train on every view mirrored left-right (box x -> 1 - x)
    seed: int = 0  # seed of the initial weights and the pair order

    def __post_init__(self) -> None:
        for name in ("proj_dim", "joint_dim", "head_dim", "epochs", "batch_size"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be positive; got {getattr(self, name)}")
        if self.box_weight < 0:
            raise ValueError(f"box_weight must be >= 0; got {self.box_weight}")
        if self.lr <= 0:
            raise ValueError(f"lr must be positive; got {self.lr}")
        if not 0 < self.threshold < 1:
            raise ValueError(f"threshold must lie in (0, 1); got {self.threshold}")


# ---------------------------------------------------------------- networks
def to_tensor(images: np.ndarray | torch.Tensor) -> torch.Tensor:
    """uint8 images (N, H, W, 3) -> float (N, 3, H, W) in [-0.5, 0.5]."""
    x = torch.tensor(np.asarray(images)) if isinstance(images, np.ndarray) else torch.as_tensor(images)
    if x.ndim != 4 or x.shape[-1] != 3:
        raise ValueError(f"images must be (N, H, W, 3) RGB; got shape {tuple(x.shape)}")
    return x.permute(0, 3, 1, 2).float().div(255.0).sub(0.5)


class Trunk(nn.Module):
    """A small CNN: three stride-2 convolutions, (N, 3, H, W) -> (N, C, H/8, W/8).

    The output is standardised per channel with the mean and spread measured on the
    pre-training crops (buffers set by `pretrain_trunk`), so the FC layers above see features
    of unit scale whatever the trunk learned. `embed` turns the map into the feature vector
    the siamese network works on (the role of ResNet-50's res4f features).
    """

    def __init__(self, channels: tuple[int, int, int] = (16, 32, 32)) -> None:
        super().__init__()
        c1, c2, c3 = channels
        self.convs = nn.Sequential(
            nn.Conv2d(3, c1, 5, stride=2, padding=2), nn.ReLU(),
            nn.Conv2d(c1, c2, 3, stride=2, padding=1), nn.ReLU(),
            nn.Conv2d(c2, c3, 3, stride=2, padding=1), nn.ReLU(),
        )
        self.register_buffer("mean", torch.zeros(1, c3, 1, 1))
        self.register_buffer("std", torch.ones(1, c3, 1, 1))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (self.convs(x) - self.mean) / self.std

    def embed(self, x: torch.Tensor) -> torch.Tensor:
        """Feature vector (N, C + C * H/16 * W/16): a global max-pool of the map (what is in
        view, wherever it is) and the map average-pooled 2 x 2 (roughly where)."""
        fmap = self(x)
        return torch.cat([fmap.amax(dim=(2, 3)), nn.functional.avg_pool2d(fmap, 2).flatten(1)], dim=1)

    @torch.no_grad()
    def set_standardisation(self, images: np.ndarray, batch: int = 256) -> None:
        """Measure the per-channel mean and std of the raw features of uint8 images (N, H, W, 3)."""
        feats = torch.cat([self.convs(to_tensor(images[i:i + batch])) for i in range(0, len(images), batch)])
        self.mean.copy_(feats.mean(dim=(0, 2, 3), keepdim=True))
        self.std.copy_(feats.std(dim=(0, 2, 3), keepdim=True) + 1e-3)

    def freeze(self) -> "Trunk":
        """Fix the weights (requires_grad off, eval mode), as the dissertation fixes ResNet-50."""
        for p in self.parameters():
            p.requires_grad_(False)
        return self.eval()


class SiameseDetector(nn.Module):
    """Figure 2.2: shared frozen trunk, unshared projections, joint FC, two two-FC heads."""

    def __init__(self, trunk: Trunk, image_shape: tuple[int, int], cfg: DetectorConfig | None = None) -> None:
        super().__init__()
        self.cfg = cfg or DetectorConfig()
        self.image_shape = tuple(int(s) for s in image_shape)  # (H, W)
        self.trunk = trunk.freeze()
        with torch.no_grad():
            self.feature_dim = int(trunk.embed(torch.zeros(1, 3, *self.image_shape)).shape[1])
        c = self.cfg
        self.view_fc = nn.Linear(self.feature_dim, c.proj_dim)  # view projection
        self.target_fc = nn.Linear(self.feature_dim, c.proj_dim)  # target projection (not shared)
        self.joint_fc = nn.Linear(2 * c.proj_dim, c.joint_dim)
        self.cls_head = nn.Sequential(nn.Linear(c.joint_dim, c.head_dim), nn.ReLU(), nn.Linear(c.head_dim, 1))
        self.box_head = nn.Sequential(nn.Linear(c.joint_dim, c.head_dim), nn.ReLU(), nn.Linear(c.head_dim, 4))

    def train(self, mode: bool = True) -> "SiameseDetector":
        super().train(mode)
        self.trunk.eval()  # the trunk stays frozen
        return self

    @torch.no_grad()
    def embed(self, images: np.ndarray, batch: int = 256) -> torch.Tensor:
        """Frozen trunk features of uint8 images (N, H, W, 3) -> (N, feature_dim)."""
        if tuple(images.shape[1:3]) != self.image_shape:
            raise ValueError(f"images must be {self.image_shape[0]}x{self.image_shape[1]} (H x W); "
                             f"got {images.shape[1]}x{images.shape[2]}")
        out = [self.trunk.embed(to_tensor(images[i:i + batch])) for i in range(0, len(images), batch)]
        return torch.cat(out) if out else torch.zeros(0, self.feature_dim)

    def heads(self, f_view: torch.Tensor, f_target: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Trunk features (B, D) x 2 -> presence logits (B,) and boxes (B, 4) in [0, 1]."""
        relu = torch.relu
        joint = relu(self.joint_fc(torch.cat([relu(self.view_fc(f_view)), relu(self.target_fc(f_target))], 1)))
        return self.cls_head(joint).squeeze(1), torch.sigmoid(self.box_head(joint))

    def forward(self, view: torch.Tensor, target: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Float images (B, 3, H, W) x 2 -> presence logits (B,), boxes (B, 4)."""
        with torch.no_grad():
            f_view, f_target = self.trunk.embed(view), self.trunk.embed(target)
        return self.heads(f_view, f_target)

    @torch.no_grad()
    def detect(self, views: np.ndarray, targets: np.ndarray, batch: int = 256) -> tuple[np.ndarray, np.ndarray]:
        """Presence probabilities (N,) and boxes (N, 4) for uint8 views and target images (N or 1 of them)."""
        self.eval()
        f_view = self.embed(views, batch)
        f_target = self.embed(targets, batch)
        if len(f_target) == 1:
            f_target = f_target.expand(len(f_view), -1)
        logits, boxes = self.heads(f_view, f_target)
        return torch.sigmoid(logits).numpy(), boxes.numpy()


# ---------------------------------------------------------------- Eq. 2.1
def detection_loss(logits: torch.Tensor, boxes_pred: torch.Tensor, labels: torch.Tensor, boxes_true: torch.Tensor,
                   box_weight: float = 0.5, reduction: str = "mean") -> torch.Tensor:
    """Eq. 2.1: sum_i BCE(p_i, p*_i) + lambda sum_i 1_i^obj ||b_i - b*_i||^2.

    logits: (B,) presence logits (p_i = sigmoid(logit)); labels: (B,) p* in {0, 1};
    boxes: (B, 4). The box term counts positives only. reduction="sum" is Eq. 2.1 as written;
    "mean" divides it by B (so the learning rate does not depend on the batch size). box_weight
    (lambda) >= 0.
    """
    if reduction not in ("mean", "sum"):
        raise ValueError(f"reduction must be 'mean' or 'sum'; got {reduction!r}")
    dims = check_shape("logits", logits, ("B",), numpy=False)
    check_shape("boxes_pred", boxes_pred, ("B", 4), dims, numpy=False)
    check_shape("labels", labels, ("B",), dims, numpy=False)
    check_shape("boxes_true", boxes_true, ("B", 4), dims, numpy=False)
    check_binary("labels", labels)
    check_range("box_weight", box_weight, 0.0, what=" (lambda of the box term)")
    labels = labels.float()
    bce = nn.functional.binary_cross_entropy_with_logits(logits, labels, reduction="sum")
    l2 = (labels * ((boxes_pred - boxes_true) ** 2).sum(dim=1)).sum()
    loss = bce + box_weight * l2
    return loss / max(len(labels), 1) if reduction == "mean" else loss


def box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Intersection over union of boxes (..., 4) given as (centre x, centre y, w, h)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    ax0, ax1 = a[..., 0] - a[..., 2] / 2, a[..., 0] + a[..., 2] / 2
    ay0, ay1 = a[..., 1] - a[..., 3] / 2, a[..., 1] + a[..., 3] / 2
    bx0, bx1 = b[..., 0] - b[..., 2] / 2, b[..., 0] + b[..., 2] / 2
    by0, by1 = b[..., 1] - b[..., 3] / 2, b[..., 1] + b[..., 3] / 2
    iw = np.clip(np.minimum(ax1, bx1) - np.maximum(ax0, bx0), 0, None)
    ih = np.clip(np.minimum(ay1, by1) - np.maximum(ay0, by0), 0, None)
    inter = iw * ih
    union = a[..., 2] * a[..., 3] + b[..., 2] * b[..., 3] - inter
    return np.where(union > 0, inter / np.where(union > 0, union, 1.0), 0.0)


# ---------------------------------------------------------------- training
def pretrain_trunk(crops: np.ndarray, labels: np.ndarray, cfg: TrunkConfig | None = None,
                   quiet: bool | None = None) -> tuple[Trunk, dict[str, float]]:
    """Pre-train the trunk on category classification of object crops, then freeze it.

    A global-average-pool + linear classifier over CATEGORY_NAMES sits on the trunk during
    pre-training and is thrown away after, as ImageNet's classifier is; Adam, with random
    left-right flips. Returns the frozen trunk and {"crop_accuracy": training accuracy of the
    last epoch, "seconds": wall time}. `quiet`: no progress bar (None: `budget.is_quiet()`).
    """
    cfg = cfg or TrunkConfig()
    if len(crops) == 0:
        raise ValueError("crops: no object crops to pre-train on (render more views)")
    if len(crops) != len(labels):
        raise ValueError(f"crops and labels differ in length: {len(crops)} vs {len(labels)}")
    t0 = time.perf_counter()
    seed_everything(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    trunk = Trunk(cfg.channels)
    classifier = nn.Sequential(nn.AdaptiveAvgPool2d(1), nn.Flatten(), nn.Linear(cfg.channels[-1], len(CATEGORY_NAMES)))
    opt = torch.optim.Adam([*trunk.parameters(), *classifier.parameters()], lr=cfg.lr)
    y_all = torch.as_tensor(labels, dtype=torch.long)
    correct = 0
    with TorchThreads(1):
        for _ in progress(range(cfg.epochs), quiet=quiet, desc="pre-train trunk"):
            order, correct = rng.permutation(len(crops)), 0
            for i in range(0, len(order), cfg.batch_size):
                idx = order[i:i + cfg.batch_size]
                x, y = to_tensor(crops[idx]), y_all[idx]
                if len(idx) > 1:  # flips: an object seen from either side is the same object
                    flip = torch.rand(len(idx)) < 0.5
                    x = torch.where(flip[:, None, None, None], x.flip(-1), x)
                logits = classifier(trunk.convs(x))
                loss = nn.functional.cross_entropy(logits, y)
                opt.zero_grad()
                loss.backward()
                opt.step()
                correct += int((logits.argmax(1) == y).sum())
        trunk.set_standardisation(crops)
    return trunk.freeze(), {"crop_accuracy": correct / len(crops), "seconds": time.perf_counter() - t0}


def train_detector(ds: DetectionDataset, trunk: Trunk, cfg: DetectorConfig | None = None,
                   quiet: bool | None = None) -> tuple[SiameseDetector, dict[str, list[float]]]:
    """Train the siamese heads on Eq. 2.1 with SGD; the trunk stays frozen.

    Returns the detector and {"loss": mean loss per epoch}. `quiet`: no progress bar (None:
    `budget.is_quiet()`).
    """
    cfg = cfg or DetectorConfig()
    if len(ds) == 0:
        raise ValueError("ds: the training set has no pairs")
    seed_everything(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    net = SiameseDetector(trunk, ds.views.shape[1:3], cfg)
    history: dict[str, list[float]] = {"loss": []}
    with TorchThreads(1):
        f_views, f_targets = net.embed(ds.views), net.embed(ds.targets)  # frozen: computed once
        vi, ti = torch.as_tensor(ds.view_index), torch.as_tensor(ds.target_index)
        labels, boxes = torch.as_tensor(ds.labels), torch.as_tensor(ds.boxes)
        if cfg.flip_views:  # the mirrored views: the same pairs, box centre x -> 1 - x
            f_views = torch.cat([f_views, net.embed(np.ascontiguousarray(ds.views[:, :, ::-1]))])
            mirrored = boxes.clone()
            mirrored[:, 0] = torch.where(labels > 0.5, 1.0 - boxes[:, 0], boxes[:, 0])
            vi, ti = torch.cat([vi, vi + len(ds.views)]), torch.cat([ti, ti])
            labels, boxes = torch.cat([labels, labels]), torch.cat([boxes, mirrored])
        n = len(labels)
        params = [p for p in net.parameters() if p.requires_grad]
        opt = torch.optim.SGD(params, lr=cfg.lr, momentum=cfg.momentum, weight_decay=cfg.weight_decay)
        net.train()
        for _ in progress(range(cfg.epochs), quiet=quiet, desc="train detector"):
            order, total = torch.as_tensor(rng.permutation(n)), 0.0
            for i in range(0, len(order), cfg.batch_size):
                idx = order[i:i + cfg.batch_size]
                logits, pred = net.heads(f_views[vi[idx]], f_targets[ti[idx]])
                loss = detection_loss(logits, pred, labels[idx], boxes[idx], cfg.box_weight)  # Eq. 2.1
                opt.zero_grad()
                loss.backward()
                opt.step()
                total += float(loss.detach()) * len(idx)
            history["loss"].append(total / n)
    return net.eval(), history


@torch.no_grad()
def predict(net: SiameseDetector, ds: DetectionDataset) -> tuple[np.ndarray, np.ndarray]:
    """Presence probabilities (N,) and boxes (N, 4) for every pair of a data set."""
    net.eval()
    with TorchThreads(1):
        f_views, f_targets = net.embed(ds.views), net.embed(ds.targets)
        logits, boxes = net.heads(f_views[torch.as_tensor(ds.view_index)], f_targets[torch.as_tensor(ds.target_index)])
    return torch.sigmoid(logits).numpy(), boxes.numpy()


def evaluate_detector(net: SiameseDetector, ds: DetectionDataset, threshold: float | None = None) -> dict[str, float]:
    """Presence accuracy, precision, recall and ROC AUC (threshold-free); on the positives, mean
    box IoU and the correlation of the predicted box area with the true one (what the rewards
    are built on)."""
    threshold = net.cfg.threshold if threshold is None else threshold
    prob, boxes = predict(net, ds)
    said, truth = prob >= threshold, ds.labels > 0.5
    pos = np.flatnonzero(truth)
    tp = int((said & truth).sum())
    return {
        "accuracy": float((said == truth).mean()) if len(ds) else float("nan"),
        "precision": tp / max(int(said.sum()), 1),
        "recall": tp / max(len(pos), 1),
        "auc": roc_auc(prob, truth),
        "mean_iou": float(box_iou(boxes[pos], ds.boxes[pos]).mean()) if len(pos) else float("nan"),
        "area_corr": _corr(boxes[pos, 2] * boxes[pos, 3], ds.boxes[pos, 2] * ds.boxes[pos, 3]),
        "n": len(ds),
        "n_positive": len(pos),
    }


def roc_auc(score: np.ndarray, truth: np.ndarray) -> float:
    """ROC AUC: the chance that a random positive scores above a random negative (ties count 1/2),
    from the ranks of the scores (Mann-Whitney U), so O(n log n) time and O(n) memory."""
    score, truth = np.asarray(score, dtype=np.float64), np.asarray(truth, dtype=bool)
    n_pos = int(truth.sum())
    n_neg = len(truth) - n_pos
    if n_pos == 0 or n_neg == 0:
        return float("nan")
    order = np.argsort(score, kind="stable")
    _, first, counts = np.unique(score[order], return_index=True, return_counts=True)
    ranks = np.empty(len(score))
    ranks[order] = np.repeat(first + (counts + 1) / 2, counts)  # 1-based ranks, ties share their mean
    return float((ranks[truth].sum() - n_pos * (n_pos + 1) / 2) / (n_pos * n_neg))


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson correlation, nan when either side is constant or too short."""
    if len(a) < 2 or a.std() == 0 or b.std() == 0:
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


def fit_detector(data: DatasetConfig, trunk_cfg: TrunkConfig, cfg: DetectorConfig, quiet: bool | None = None
                 ) -> tuple[SiameseDetector, dict[str, Any]]:
    """The whole pipeline: render the splits of `data`, pre-train the trunk, train, evaluate.

    Returns the detector and a report: {"splits": {split: evaluate_detector(...)},
    "crop_accuracy", "sizes": pairs per split, "seconds": {stage: wall time}}. `quiet`: no
    progress bars (None: `budget.is_quiet()`).
    """
    t0 = time.perf_counter()
    splits = make_splits(data)
    t1 = time.perf_counter()
    crops, labels = object_crops(splits["train"], data.min_area)
    trunk, pre = pretrain_trunk(crops, labels, trunk_cfg, quiet)
    t2 = time.perf_counter()
    net, _ = train_detector(splits["train"], trunk, cfg, quiet)
    t3 = time.perf_counter()
    report = {
        "splits": {name: evaluate_detector(net, ds) for name, ds in splits.items()},
        "crop_accuracy": pre["crop_accuracy"],
        "sizes": {name: len(ds) for name, ds in splits.items()} | {"crops": len(crops)},
        "seconds": {"render": t1 - t0, "pretrain": t2 - t1, "train": t3 - t2, "total": time.perf_counter() - t0},
    }
    return net, report


# ---------------------------------------------------------------- checkpoints
def save_detector(path: str | Path, net: SiameseDetector, trunk_cfg: TrunkConfig) -> Path:
    """Save the detector (trunk included) with its configs; see `load_detector`."""
    config = {"detector": asdict(net.cfg), "trunk": asdict(trunk_cfg), "image_shape": list(net.image_shape)}
    return save_checkpoint(path, {"detector": net}, config)


def load_detector(path: str | Path) -> SiameseDetector:
    """A detector saved by `save_detector` (weights_only load); a clear ValueError if mismatched."""
    state = load_checkpoint(path)
    try:
        config = read_checkpoint_config(path)["config"]
        trunk = Trunk(TrunkConfig(**config["trunk"]).channels)
        net = SiameseDetector(trunk, tuple(config["image_shape"]), DetectorConfig(**config["detector"]))
        net.load_state_dict(state["detector"])
    except (KeyError, TypeError, RuntimeError, FileNotFoundError) as err:
        raise ValueError(f"checkpoint {path} is not a detector checkpoint: {err}") from None
    net.trunk.freeze()
    return net.eval()


# ---------------------------------------------------------------- the detector on an env's lattice
def detect_poses(net: SiameseDetector, env, target: str, instance: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The detector at every lattice pose of an object-search env: probabilities (P,), boxes (P, 4).

    Views come from the env's per-pose RGB table, the target image from the env's target
    instance (or `instance`); both are computed once per house and cached by the env's context.
    """
    env = getattr(env, "unwrapped", env)
    ctx = env.ctx
    instance = env.target_instance if instance is None else instance
    views = ctx.image_table("rgb")
    tgt = ctx.target_image(target, instance)[None]
    with TorchThreads(1):
        return net.detect(views, tgt)


def detector_area_table(net: SiameseDetector, env, targets=None, threshold: float | None = None) -> DetectorAreaTable:
    """A `DetectorAreaTable` for an env: the detector's box area (pixels) per pose, 0 if not detected."""
    env = getattr(env, "unwrapped", env)
    targets = env.targets if targets is None else ((targets,) if isinstance(targets, str) else tuple(targets))
    areas = {}
    for target in targets:
        prob, boxes = detect_poses(net, env, target)
        areas[target] = detected_areas(net, prob, boxes, threshold)
    return DetectorAreaTable(areas)


def detected_areas(net: SiameseDetector, prob: np.ndarray, boxes: np.ndarray,
                   threshold: float | None = None) -> np.ndarray:
    """The detector's box areas in pixels of its image, 0 where it says "not in view"
    (prob below `threshold`, by default its own): the a_t of the chapter 2 rewards."""
    threshold = net.cfg.threshold if threshold is None else threshold
    H, W = net.image_shape
    return np.where(np.asarray(prob) >= threshold, boxes[:, 2] * W * boxes[:, 3] * H, 0.0)
