"""Chapter 4's feature representation module: semantic segmentation and depth from one RGB image.

The dissertation adopts DeepLabv3+ (Chen et al. 2018, Figure 4.2) on an Xception-65 backbone and
spawns a second decoder for depth. `SegDepthNet` is the same design small enough for a CPU:

- a residual encoder (three stride-2 stages, 64 x 48 -> 8 x 6), its last stage dilated;
- an atrous spatial pyramid (ASPP): 1 x 1, three 3 x 3 convolutions with dilation rates 1, 2 and 3,
  and image pooling, concatenated and projected;
- two decoders of the same architecture with a skip connection from the first stage (the
  low-level features, 1/2 resolution): one to per-pixel class logits (`SEG_CLASSES`: background
  and every catalog category), one to depth in metres (a regression layer instead of the
  classifier, section 4.3.2).

Eq. 4.1 (`segdepth_loss`) is the mean pixel cross entropy plus lambda = 0.01 times the mean squared
depth error; the network trains with SGD (momentum, polynomial learning-rate decay).

The data set (section 4.4.2): the RGB views of every lattice pose of generated houses with their
ground-truth semantic and depth images, views over 80% background dropped. `evaluate_segdepth`
reports mean IoU and RMSE (metres and normalised by the 10 m range) on held-out houses, per
category too. `predict_views` gives a house's predicted images at every pose, which the policies of
chapter 4 (methods d and e) see instead of the simulator's.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from ..utils.checks import check_labels, check_range, check_shape
from ..budget import progress
from ..utils import TorchThreads, seed_everything
from ..world.camera import CameraConfig
from ..world.catalog import CATEGORY_NAMES, LABEL_WALL
from .detector import to_tensor

SEG_CLASSES: tuple[str, ...] = ("background", *CATEGORY_NAMES)  # ceiling, floor and wall are background
NUM_SEG_CLASSES = len(SEG_CLASSES)
MAX_DEPTH = CameraConfig().max_depth  # metres; the normalised RMSE divides by it


def seg_classes(semantic: np.ndarray) -> np.ndarray:
    """The camera's semantic labels (0 ceiling, 1 floor, 2 wall, 3... categories) -> segmentation
    classes (0 background, 1... categories), uint8."""
    s = np.asarray(semantic).astype(np.int64)
    return np.where(s > LABEL_WALL, s - LABEL_WALL, 0).astype(np.uint8)


def class_to_label(classes: np.ndarray) -> np.ndarray:
    """Segmentation classes -> the camera's semantic labels (background -> 0), uint8."""
    c = np.asarray(classes).astype(np.int64)
    return np.where(c > 0, c + LABEL_WALL, 0).astype(np.uint8)


# ---------------------------------------------------------------- the network (Figure 4.2)
@dataclass
class SegDepthConfig:
    """The network's widths and its training (SGD, Eq. 4.1)."""

    channels: tuple[int, int, int] = (24, 48, 64)
    """widths of the encoder's three stages (1/2, 1/4 and 1/8 resolution)"""
    aspp_channels: int = 48
    """width of each ASPP branch and of its projection"""
    aspp_rates: tuple[int, ...] = (1, 2, 3)
    """dilation rates of the ASPP's 3 x 3 branches (on the 8 x 6 map)"""
    skip_channels: int = 16
    """the low-level features' width after their 1 x 1 projection"""
    lam: float = 0.01
    """lambda of Eq. 4.1"""
    lr: float = 0.05
    """SGD learning rate at the start (polynomial decay, power 0.9, to 0)"""
    momentum: float = 0.9
    weight_decay: float = 1e-4
    epochs: int = 8
    """passes over the training views"""
    batch_size: int = 32
    seed: int = 0

    def __post_init__(self) -> None:
        self.channels, self.aspp_rates = tuple(self.channels), tuple(self.aspp_rates)
        if len(self.channels) != 3 or min(self.channels) < 1:
            raise ValueError(f"channels must be three positive widths; got {self.channels}")
        for name in ("aspp_channels", "skip_channels", "epochs", "batch_size"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be a positive int; got {getattr(self, name)!r}")
        if not self.aspp_rates or min(self.aspp_rates) < 1:
            raise ValueError(f"aspp_rates must be positive dilation rates; got {self.aspp_rates}")
        if self.lam < 0 or self.lr <= 0:
            raise ValueError(f"lam must be >= 0 and lr > 0; got lam={self.lam}, lr={self.lr}")


def _conv(c_in: int, c_out: int, k: int = 3, stride: int = 1, dilation: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(c_in, c_out, k, stride, padding=dilation * (k // 2), dilation=dilation, bias=False),
                         nn.BatchNorm2d(c_out), nn.ReLU())


class ResidualBlock(nn.Module):
    """Two 3 x 3 convolutions with an identity shortcut (He et al. 2016)."""

    def __init__(self, c: int, dilation: int = 1) -> None:
        super().__init__()
        self.body = nn.Sequential(_conv(c, c, dilation=dilation),
                                  nn.Conv2d(c, c, 3, padding=dilation, dilation=dilation, bias=False),
                                  nn.BatchNorm2d(c))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.relu(x + self.body(x))


class ASPP(nn.Module):
    """Atrous spatial pyramid pooling: a 1 x 1 branch, 3 x 3 branches at several dilation rates
    and image pooling (the map's mean, broadcast back), concatenated and projected by a 1 x 1."""

    def __init__(self, c_in: int, c: int, rates: Sequence[int]) -> None:
        super().__init__()
        self.branches = nn.ModuleList([_conv(c_in, c, k=1)] + [_conv(c_in, c, dilation=r) for r in rates])
        self.image_pool = nn.Sequential(nn.Conv2d(c_in, c, 1), nn.ReLU())  # no BatchNorm on a 1 x 1 map
        self.project = _conv(c * (len(rates) + 2), c, k=1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        pooled = self.image_pool(x.mean(dim=(2, 3), keepdim=True)).expand(-1, -1, *x.shape[2:])
        return self.project(torch.cat([b(x) for b in self.branches] + [pooled], dim=1))


class Decoder(nn.Module):
    """DeepLabv3+'s decoder: the ASPP output upsampled to the low-level features' resolution,
    joined with them (the skip connection), refined by two 3 x 3 convolutions, then the output
    layer (class logits or depth) and a bilinear upsampling to the image size."""

    def __init__(self, c_aspp: int, c_low: int, c_skip: int, c_out: int) -> None:
        super().__init__()
        self.skip = _conv(c_low, c_skip, k=1)
        self.refine = nn.Sequential(_conv(c_aspp + c_skip, c_aspp), _conv(c_aspp, c_aspp))
        self.out = nn.Conv2d(c_aspp, c_out, 1)

    def forward(self, aspp: torch.Tensor, low: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
        up = F.interpolate(aspp, size=low.shape[2:], mode="bilinear", align_corners=False)
        y = self.out(self.refine(torch.cat([up, self.skip(low)], dim=1)))
        return F.interpolate(y, size=size, mode="bilinear", align_corners=False)


class SegDepthNet(nn.Module):
    """RGB (N, 3, H, W) -> (class logits (N, C, H, W), depth in metres (N, H, W))."""

    def __init__(self, cfg: SegDepthConfig | None = None, num_classes: int = NUM_SEG_CLASSES) -> None:
        super().__init__()
        cfg = cfg or SegDepthConfig()
        c1, c2, c3 = cfg.channels
        self.stage1 = nn.Sequential(_conv(3, c1, stride=2), ResidualBlock(c1))  # 1/2: the low-level features
        self.stage2 = nn.Sequential(_conv(c1, c2, stride=2), ResidualBlock(c2))  # 1/4
        self.stage3 = nn.Sequential(_conv(c2, c3, stride=2), ResidualBlock(c3, dilation=2))  # 1/8
        self.aspp = ASPP(c3, cfg.aspp_channels, cfg.aspp_rates)
        self.seg_decoder = Decoder(cfg.aspp_channels, c1, cfg.skip_channels, num_classes)
        self.depth_decoder = Decoder(cfg.aspp_channels, c1, cfg.skip_channels, 1)  # the same, a regression output

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        low = self.stage1(x)
        aspp = self.aspp(self.stage3(self.stage2(low)))
        size = x.shape[2:]
        return self.seg_decoder(aspp, low, size), self.depth_decoder(aspp, low, size).squeeze(1)


def segdepth_loss(seg_logits: torch.Tensor, seg_target: torch.Tensor, depth_pred: torch.Tensor,
                  depth_target: torch.Tensor, lam: float = 0.01) -> torch.Tensor:
    """Eq. 4.1: L = 1/N sum_i -p*_i log p_i + lam 1/N sum_i ||d_i - d*_i||^2, over the N pixels.

    seg_logits (B, C, H, W); seg_target (B, H, W) integer class ids in 0..C-1; depth_pred, depth_target
    (B, H, W) metres; lam >= 0.
    """
    dims = check_shape("depth_pred", depth_pred, ("B", "H", "W"), numpy=False)
    check_shape("depth_target", depth_target, ("B", "H", "W"), dims, numpy=False)
    check_shape("seg_logits", seg_logits, ("B", "C", "H", "W"), dims, numpy=False)
    check_shape("seg_target", seg_target, ("B", "H", "W"), dims, numpy=False)
    check_labels("seg_target", seg_target, dims["C"][0])
    check_range("lam", lam, 0.0, what=" (lambda, the weight of the depth term)")
    return F.cross_entropy(seg_logits, seg_target.long()) + lam * (depth_pred - depth_target).pow(2).mean()


# ---------------------------------------------------------------- the data set (section 4.4.2)
@dataclass
class SegDepthData:
    """Views with their ground truth: rgb (N, H, W, 3) uint8, classes (N, H, W) uint8 segmentation
    classes, depth (N, H, W) float32 metres, house (N,) the index into `houses` of each view."""

    rgb: np.ndarray
    classes: np.ndarray
    depth: np.ndarray
    house: np.ndarray
    houses: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.rgb)


def background_share(semantic: np.ndarray) -> np.ndarray:
    """The share of each view's pixels that are background (ceiling, floor, wall)."""
    return (np.asarray(semantic) <= LABEL_WALL).mean(axis=(-2, -1))


def build_segdepth_data(contexts: Sequence, max_background: float = 0.8, per_house: int | None = None,
                        seed: int = 0, view_transform: Callable[[np.ndarray], np.ndarray] | None = None) -> SegDepthData:
    """The views of every lattice pose of each house (`WorldContext`s), those over `max_background`
    background dropped (4.4.2), at most `per_house` of them drawn per house (seeded)."""
    if not 0 < max_background <= 1:
        raise ValueError(f"max_background must lie in (0, 1]; got {max_background}")
    if not contexts:
        raise ValueError("contexts: give at least one house's WorldContext")
    rng = np.random.default_rng(seed)
    parts = []
    for h, ctx in enumerate(contexts):
        keep = np.flatnonzero(background_share(ctx.table.semantic) <= max_background)
        if per_house is not None and keep.size > per_house:
            keep = np.sort(rng.choice(keep, per_house, replace=False))
        rgb = ctx.image_table("rgb")[keep]
        parts.append((view_transform(rgb) if view_transform else rgb, seg_classes(ctx.table.semantic[keep]),
                      ctx.table.depth[keep].astype(np.float32), np.full(keep.size, h, np.int64)))
    rgb, classes, depth, house = (np.concatenate(x) for x in zip(*parts))
    return SegDepthData(rgb, classes, depth, house, tuple(c.house.name for c in contexts))


# ---------------------------------------------------------------- training and metrics
@TorchThreads(2)
def train_segdepth(data: SegDepthData, cfg: SegDepthConfig | None = None, quiet: bool | None = None,
                   desc: str = "seg+depth") -> tuple[SegDepthNet, dict]:
    """Minimise Eq. 4.1 with SGD over `cfg.epochs` passes of the views (shuffled, seeded).
    Returns the network (eval mode) and a record: per-epoch mean loss, cross entropy and depth
    MSE, and train_seconds. `quiet`: no progress bar (None: `budget.is_quiet()`)."""
    cfg = cfg or SegDepthConfig()
    seed_everything(cfg.seed)
    net = SegDepthNet(cfg)
    opt = torch.optim.SGD(net.parameters(), lr=cfg.lr, momentum=cfg.momentum, weight_decay=cfg.weight_decay)
    rng = np.random.default_rng(cfg.seed)
    n = len(data)
    steps = cfg.epochs * max(1, n // cfg.batch_size)
    record: dict = {"loss": [], "cross_entropy": [], "depth_mse": []}
    start, step = time.perf_counter(), 0
    net.train()
    for _ in progress(range(cfg.epochs), quiet=quiet, desc=desc):
        order = rng.permutation(n)
        sums = np.zeros(3)
        batches = 0
        for b in range(max(1, n // cfg.batch_size)):
            idx = order[b * cfg.batch_size:(b + 1) * cfg.batch_size]
            for group in opt.param_groups:
                group["lr"] = cfg.lr * (1 - step / steps) ** 0.9  # DeepLab's "poly" schedule
            x = to_tensor(data.rgb[idx])
            seg_t = torch.from_numpy(data.classes[idx].astype(np.int64))
            depth_t = torch.from_numpy(data.depth[idx])
            logits, depth = net(x)
            loss = segdepth_loss(logits, seg_t, depth, depth_t, cfg.lam)
            opt.zero_grad()
            loss.backward()
            opt.step()
            with torch.no_grad():
                ce = F.cross_entropy(logits, seg_t).item()
                sums += (loss.item(), ce, (depth - depth_t).pow(2).mean().item())
            batches += 1
            step += 1
        for k, v in zip(record, sums / batches):
            record[k].append(round(float(v), 5))
    record["train_seconds"] = time.perf_counter() - start
    return net.eval(), record


@torch.no_grad()
def predict(net: SegDepthNet, rgb: np.ndarray, batch: int = 256) -> tuple[np.ndarray, np.ndarray]:
    """Predicted segmentation classes (N, H, W) uint8 and depth (N, H, W) float32 metres (clipped to
    [0, 10 m]) of uint8 views (N, H, W, 3)."""
    net.eval()
    classes, depth = [], []
    with TorchThreads(2):
        for i in range(0, len(rgb), batch):
            logits, d = net(to_tensor(rgb[i:i + batch]))
            classes.append(logits.argmax(1).to(torch.uint8).numpy())
            depth.append(d.clamp(0.0, MAX_DEPTH).numpy().astype(np.float32))
    return np.concatenate(classes), np.concatenate(depth)


def confusion(pred: np.ndarray, truth: np.ndarray, num_classes: int = NUM_SEG_CLASSES) -> np.ndarray:
    """(C, C) pixel counts: row = true class, column = predicted class."""
    t, p = np.asarray(truth).astype(np.int64).ravel(), np.asarray(pred).astype(np.int64).ravel()
    return np.bincount(t * num_classes + p, minlength=num_classes * num_classes).reshape(num_classes, num_classes)


def iou_per_class(conf: np.ndarray) -> np.ndarray:
    """IoU_c = TP / (TP + FP + FN) per class from a confusion matrix; NaN where the class appears
    in neither the truth nor the prediction."""
    tp = np.diag(conf).astype(np.float64)
    union = conf.sum(0) + conf.sum(1) - tp
    return np.where(union > 0, tp / np.maximum(union, 1), np.nan)


def mean_iou(conf: np.ndarray) -> float:
    """The mean of the per-class IoUs over the classes present in the ground truth."""
    present = conf.sum(1) > 0
    return float(np.nanmean(iou_per_class(conf)[present])) if present.any() else float("nan")


def rmse(pred: np.ndarray, truth: np.ndarray) -> float:
    """Root mean squared error over every pixel."""
    diff = np.asarray(pred, np.float64) - np.asarray(truth, np.float64)
    return float(np.sqrt(np.mean(diff ** 2)))


def evaluate_segdepth(net: SegDepthNet, data: SegDepthData) -> dict:
    """mIoU, pixel accuracy, depth RMSE (metres; normalised by the 10 m range) and per category
    IoU and RMSE (over the pixels the category covers) of `net` on `data`."""
    classes, depth = predict(net, data.rgb)
    conf = confusion(classes, data.classes)
    ious = iou_per_class(conf)
    per_category = {}
    for c, name in enumerate(SEG_CLASSES):
        covered = data.classes == c
        if covered.any():
            per_category[name] = {"iou": round(float(ious[c]), 4), "pixels": int(covered.sum()),
                                  "rmse": round(rmse(depth[covered], data.depth[covered]), 4)}
    err = rmse(depth, data.depth)
    return {"mIoU": round(mean_iou(conf), 4), "pixel_accuracy": round(float(np.trace(conf) / conf.sum()), 4),
            "rmse_m": round(err, 4), "rmse_normalised": round(err / MAX_DEPTH, 5), "views": len(data),
            "houses": list(data.houses), "per_category": per_category}


def predict_views(net: SegDepthNet, ctx, view_transform: Callable[[np.ndarray], np.ndarray] | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
    """A house's predicted images at every lattice pose (a `WorldContext`): semantic labels (P, H, W)
    uint8 in the camera's label space (background -> 0) and depth (P, H, W) float32 metres;
    `view_transform` changes the RGB views first (e.g. `SensorShift`, Table 4.4's stand-in)."""
    rgb = ctx.image_table("rgb")
    classes, depth = predict(net, view_transform(rgb) if view_transform else rgb)
    return class_to_label(classes), depth
