"""The raycast camera: first-person RGB, semantic and depth images, Wolfenstein-style.

One ray per image column is cast in the plane (a broadcast slab test of every ray against
every box of the house). Each column is then drawn row by row with object heights: a row of
the image looks along a slope s_v = (v_horizon - v) / f, so at perpendicular distance d it
sees height z = h_camera + d * s_v. A pixel shows the nearest of

* the front face of a box the ray enters at distance d_in, if 0 <= z(d_in) <= box height;
* the top face of a box lower than the camera, where the descending row meets the top
  (d_top = (height - h_camera) / s_v) inside the box;
* the nearest wall (walls reach the ceiling), or the floor / ceiling in front of it.

Taking the nearest hit per pixel is the same picture as drawing every hit along the ray far
to near (the painter's algorithm): what stands behind a low object shows above it. Tilting
the camera moves the horizon (v_horizon = H/2 + f tan(pitch), the y-shearing of classic
raycasters). Depth is the perpendicular (planar) distance in metres, for every pixel, floor
and ceiling included, clipped at `max_depth`.

Rendering is batched over poses, so a whole lattice of poses is rendered in a few calls.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .catalog import (CATALOG, CATEGORY_NAMES, CEILING_COLOR, FLOOR_COLOR, LABEL_CEILING,
                      LABEL_FLOOR, LABEL_WALL, NUM_CLASSES, PATTERNS, WALL_COLORS, category,
                      label_of)
from .layout import WALL_HEIGHT, House, PlacedObject

_CAT_INDEX = {c.name: i for i, c in enumerate(CATALOG)}
BACKGROUND_COLOR = (255, 255, 255)  # the target image's plain background
TARGET_INSTANCE = 9999  # default instance of a target image (`target_image`): never one of a house's own


@dataclass(frozen=True)
class CameraConfig:
    """The camera's intrinsics and mounting."""

    fov_deg: float = 90.0  # horizontal field of view
    width: int = 64  # columns = rays per frame
    height: int = 48  # rows
    camera_height: float = 0.6  # metres above the floor (a small robot: lower than a sofa)
    max_depth: float = 10.0  # depth of the ceiling / floor at the horizon is clipped here
    ceiling_height: float = WALL_HEIGHT
    objects_per_ray: int = 6  # nearest objects drawn per column (houses here have at most 5 on a ray)

    def __post_init__(self) -> None:
        if not 0 < self.fov_deg < 180:
            raise ValueError(f"fov_deg must lie in (0, 180); got {self.fov_deg}")
        if self.width < 1 or self.height < 1:
            raise ValueError(f"width and height must be positive; got {self.width}x{self.height}")
        if not 0 < self.camera_height < self.ceiling_height:
            raise ValueError(f"camera_height must lie in (0, {self.ceiling_height}); got {self.camera_height}")

    @property
    def focal(self) -> float:
        """Focal length in pixels (square pixels)."""
        return (self.width / 2) / math.tan(math.radians(self.fov_deg) / 2)

    @property
    def column_angles(self) -> np.ndarray:
        """Angle of each column's ray from the optical axis, radians, left column first (+ = left)."""
        return np.arctan((self.width / 2 - np.arange(self.width) - 0.5) / self.focal)


def instance_appearance(category_name: str, instance: int) -> tuple[np.ndarray, float, float]:
    """(RGB colour, pattern phase, pattern scale) of one instance: tinted, never identical."""
    cat = category(category_name)
    rng = np.random.default_rng(10_007 * (_CAT_INDEX[category_name] + 1) + instance)
    tint = 1.0 + rng.uniform(-0.18, 0.18, size=3)
    color = np.clip(np.asarray(cat.color, dtype=np.float64) * tint + rng.uniform(-12, 12, size=3), 0, 255)
    return color, float(rng.uniform(0.0, 1.0)), float(rng.uniform(0.8, 1.25))


@dataclass
class Scene:
    """The house's boxes as flat arrays, ready for broadcasting."""

    wall_boxes: np.ndarray  # (Bw, 4) x0, y0, x1, y1
    wall_colors: np.ndarray  # (Bw, 3)
    obj_boxes: np.ndarray  # (Bo, 4)
    obj_heights: np.ndarray  # (Bo,)
    obj_labels: np.ndarray  # (Bo,)
    obj_colors: np.ndarray  # (Bo, 3)
    obj_patterns: np.ndarray  # (Bo,) index into PATTERNS
    obj_phase: np.ndarray  # (Bo,)
    obj_scale: np.ndarray  # (Bo,)

    @classmethod
    def from_objects(cls, objects: list[PlacedObject], walls=()) -> "Scene":
        boxes = np.array([[o.box.x0, o.box.y0, o.box.x1, o.box.y1] for o in objects], dtype=np.float64).reshape(-1, 4)
        looks = [instance_appearance(o.category, o.instance) for o in objects]
        return cls(
            wall_boxes=np.array([[w.box.x0, w.box.y0, w.box.x1, w.box.y1] for w in walls], dtype=np.float64).reshape(-1, 4),
            wall_colors=np.array([WALL_COLORS[w.room_type] for w in walls], dtype=np.float64).reshape(-1, 3),
            obj_boxes=boxes,
            obj_heights=np.array([o.height for o in objects], dtype=np.float64),
            obj_labels=np.array([label_of(o.category) for o in objects], dtype=np.int64),
            obj_colors=np.array([c for c, _, _ in looks], dtype=np.float64).reshape(-1, 3),
            obj_patterns=np.array([PATTERNS.index(category(o.category).pattern) for o in objects], dtype=np.int64),
            obj_phase=np.array([p for _, p, _ in looks], dtype=np.float64),
            obj_scale=np.array([s for _, _, s in looks], dtype=np.float64),
        )

    @classmethod
    def from_house(cls, house: House) -> "Scene":
        return cls.from_objects(house.objects, house.walls)


def _slab(boxes: np.ndarray, ox, oy, dx, dy):
    """Ray / box intersection for rays (P, W) against boxes (B,): entry, exit, x-face flag."""
    inv_dx, inv_dy = 1.0 / dx[..., None], 1.0 / dy[..., None]  # (P, W, 1)
    ox, oy = ox[:, None, None], oy[:, None, None]
    tx1, tx2 = (boxes[:, 0] - ox) * inv_dx, (boxes[:, 2] - ox) * inv_dx  # (P, W, B)
    ty1, ty2 = (boxes[:, 1] - oy) * inv_dy, (boxes[:, 3] - oy) * inv_dy
    tminx, tminy = np.minimum(tx1, tx2), np.minimum(ty1, ty2)
    t_in = np.maximum(tminx, tminy)
    t_out = np.minimum(np.maximum(tx1, tx2), np.maximum(ty1, ty2))
    t_in = np.where((t_out > t_in) & (t_in > 1e-9), t_in, np.inf)
    return t_in, t_out, tminx >= tminy


def _pattern(pattern: np.ndarray, u: np.ndarray, z: np.ndarray, phase: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Brightness factor of each texture pattern at face coordinates (u along, z up), metres."""
    u, z = u * scale + phase, z * scale + phase
    stripes = 1.0 - 0.3 * (np.floor(u / 0.08) % 2)
    bands = 1.0 - 0.3 * (np.floor(z / 0.1) % 2)
    checker = 1.0 - 0.3 * ((np.floor(u / 0.12) + np.floor(z / 0.12)) % 2)
    du, dz = (u % 0.15) - 0.075, (z % 0.15) - 0.075
    dots = np.where(du * du + dz * dz < 0.035 ** 2, 0.55, 1.0)
    grain = 0.85 + 0.15 * np.sin(u * 45.0 + 3.0 * np.sin(z * 9.0))
    return np.choose(pattern, [np.ones_like(u), stripes, bands, checker, dots, grain])


def render(scene: Scene, cfg: CameraConfig, x, y, theta, pitch, *, camera_height: float | None = None,
           plain_background: bool = False, rgb: bool = True) -> dict[str, np.ndarray]:
    """Render a batch of P camera poses.

    x, y: positions (m); theta: headings (rad, counter-clockwise from east); pitch: camera
    tilts (rad, + = up); each a scalar or an array of shape (P,). Returns a dict with
    "semantic" (P, H, W) uint8 labels, "depth" (P, H, W) float32 metres and, if `rgb`,
    "rgb" (P, H, W, 3) uint8.
    """
    x, y, theta, pitch = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, dtype=np.float64)) for a in (x, y, theta, pitch)))
    P, W, H, f = x.shape[0], cfg.width, cfg.height, cfg.focal
    hc = cfg.camera_height if camera_height is None else camera_height
    col = cfg.column_angles  # (W,)
    cos_col = np.cos(col)
    ang = theta[:, None] + col[None, :]  # (P, W)
    dx, dy = np.cos(ang), np.sin(ang)
    dx = np.where(np.abs(dx) < 1e-12, 1e-12, dx)
    dy = np.where(np.abs(dy) < 1e-12, 1e-12, dy)
    # Row v looks along slope s_v = (v_horizon - v - 0.5) / f; the pitch shears the horizon.
    v_horizon = H / 2 + f * np.tan(pitch)  # (P,)
    row = (np.arange(H) + 0.5)[None, :, None]  # (1, H, 1)
    S = (v_horizon[:, None, None] - row) / f  # (P, H, 1)

    # --- background: nearest wall, or the floor / ceiling in front of it
    if len(scene.wall_boxes):
        tw_in, _, w_xface = _slab(scene.wall_boxes, x, y, dx, dy)
        w_idx = np.argmin(tw_in, axis=-1)  # (P, W)
        t_wall = np.take_along_axis(tw_in, w_idx[..., None], -1)[..., 0]
        w_xface = np.take_along_axis(w_xface, w_idx[..., None], -1)[..., 0]
    else:
        t_wall = np.full((P, W), np.inf)
        w_idx = np.zeros((P, W), dtype=np.int64)
        w_xface = np.zeros((P, W), dtype=bool)
    d_wall = (t_wall * cos_col)[:, None, :]  # (P, 1, W) perpendicular distance
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        inv_S = 1.0 / S
        d_floor = np.where(S < 0, -hc * inv_S, np.inf)  # (P, H, 1)
        d_ceil = np.where(S > 0, (cfg.ceiling_height - hc) * inv_S, np.inf)
        d_plane = np.minimum(d_floor, d_ceil)  # floor below the horizon, ceiling above
        is_wall = np.isfinite(d_wall) & (d_wall <= d_plane)  # (P, H, W)
    depth = np.where(is_wall, d_wall, d_plane)
    label = np.where(is_wall, LABEL_WALL, np.where(S < 0, LABEL_FLOOR, LABEL_CEILING)).astype(np.uint8)
    obj_sel = np.full((P, H, W), -1, dtype=np.int64)  # which object a pixel shows, -1 = background
    obj_top = np.zeros((P, H, W), dtype=bool)  # the pixel shows the object's top face

    # --- objects: painter's algorithm over the K nearest boxes on each ray, far to near.
    # The front face at distance D covers rows with 0 <= hc + D s_v <= height, i.e. a row
    # interval; the top face (objects lower than the camera) covers rows whose slope meets
    # z = height between the entry and exit distances.
    if len(scene.obj_boxes):
        to_in, to_out, o_xface = _slab(scene.obj_boxes, x, y, dx, dy)
        K = min(cfg.objects_per_ray, to_in.shape[-1])
        order = np.argsort(to_in, axis=-1)[..., :K]  # (P, W, K), nearest first
        t_in = np.take_along_axis(to_in, order, -1)
        t_out = np.take_along_axis(to_out, order, -1)
        visible = t_in < t_wall[..., None]
        D_in, D_out = t_in * cos_col[None, :, None], t_out * cos_col[None, :, None]
        heights = scene.obj_heights[order]
        vh = v_horizon[:, None, None]  # rows are compared at their centres (row = v + 0.5)
        for k in range(K - 1, -1, -1):
            ok = visible[..., k]
            if not ok.any():
                continue
            din, dout, hk = np.where(ok, D_in[..., k], 1.0), np.where(ok, D_out[..., k], 1.0), heights[..., k]
            lo = np.where(ok, vh[..., 0] - f * (hk - hc) / din, np.inf)[:, None, :]  # top edge row of the front face
            hi = np.where(ok, vh[..., 0] + f * hc / din, -np.inf)[:, None, :]  # bottom edge row
            front = (row >= lo) & (row <= hi)  # (P, H, W)
            top_lo = (vh[..., 0] - f * (hk - hc) / dout)[:, None, :]
            top = (ok & (hk < hc))[:, None, :] & (row >= top_lo) & (row < lo)
            sel = order[..., k][:, None, :]
            paint = front | top
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                d_top = (hk - hc)[:, None, :] * inv_S
            np.copyto(depth, np.where(front, din[:, None, :], d_top), where=paint)
            np.copyto(label, scene.obj_labels[sel].astype(np.uint8), where=paint)
            np.copyto(obj_sel, sel, where=paint)
            np.copyto(obj_top, top, where=paint)
        obj_xface = np.take_along_axis(o_xface, np.maximum(obj_sel, 0).transpose(0, 2, 1), -1).transpose(0, 2, 1)
    depth = np.minimum(depth, cfg.max_depth).astype(np.float32)
    out = {"semantic": label, "depth": depth}
    if rgb:
        out["rgb"] = _colorize(scene, cfg, x, y, dx, dy, hc, S, depth, label, obj_sel, obj_top,
                               obj_xface if len(scene.obj_boxes) else None, w_idx, w_xface, plain_background)
    return out


def _colorize(scene, cfg, x, y, dx, dy, hc, S, depth, label, obj_sel, obj_top, obj_xface, w_idx, w_xface,
              plain_background) -> np.ndarray:
    """RGB image from the hit buffers: a palette colour per pixel times a shade (texture x light)."""
    P, H, W = label.shape
    n_walls = len(scene.wall_boxes)
    palette = np.concatenate([
        np.asarray([BACKGROUND_COLOR if plain_background else CEILING_COLOR,
                    BACKGROUND_COLOR if plain_background else FLOOR_COLOR], dtype=np.float32),
        scene.wall_colors.astype(np.float32),
        scene.obj_colors.astype(np.float32),
    ])
    material = np.where(label == LABEL_FLOOR, 1, 0)
    if n_walls:
        material = np.where(label == LABEL_WALL, 2 + w_idx[:, None, :], material)
    material = np.where(obj_sel >= 0, 2 + n_walls + obj_sel, material)
    fog = 1.0 / (1.0 + 0.04 * depth)
    shade = (0.75 + 0.25 * fog).astype(np.float32)
    if n_walls:
        shade = np.where(label == LABEL_WALL, shade * np.where(w_xface, 0.88, 1.0)[:, None, :], shade)
    cos_col = np.cos(cfg.column_angles)
    need_xy = (label == LABEL_FLOOR) | (obj_sel >= 0)
    if not plain_background or (obj_sel >= 0).any():
        pi, ri, ci = np.nonzero(need_xy)
        t_hit = depth[pi, ri, ci] / cos_col[ci]
        hx = x[pi] + t_hit * dx[pi, ci]
        hy = y[pi] + t_hit * dy[pi, ci]
        floor_px = label[pi, ri, ci] == LABEL_FLOOR
        factor = np.ones_like(t_hit)
        if not plain_background:
            tiles = 1.0 - 0.12 * ((np.floor(hx / 0.5) + np.floor(hy / 0.5)) % 2)
            factor = np.where(floor_px, tiles, factor)
        o = ~floor_px
        if o.any():
            idx = obj_sel[pi[o], ri[o], ci[o]]
            top = obj_top[pi[o], ri[o], ci[o]]
            xface = obj_xface[pi[o], ri[o], ci[o]]
            z = hc + depth[pi[o], ri[o], ci[o]] * S[pi[o], ri[o], 0]
            u = np.where(top, hx[o], np.where(xface, hy[o], hx[o]))
            v = np.where(top, hy[o], z)
            pattern = _pattern(scene.obj_patterns[idx], u, v, scene.obj_phase[idx], scene.obj_scale[idx])
            factor[o] = pattern * np.where(top, 1.1, np.where(xface, 0.85, 1.0))
        shade[pi, ri, ci] *= factor.astype(np.float32)
    if plain_background:
        shade = np.where(obj_sel >= 0, shade, 1.0)
    return np.clip(palette[material] * shade[..., None], 0, 255).astype(np.uint8)


# ---------------------------------------------------------------- per-category measurements
def category_areas(semantic: np.ndarray) -> np.ndarray:
    """Visible pixel area of every semantic class: (..., H, W) -> (..., NUM_CLASSES) int32."""
    flat = semantic.reshape(-1, semantic.shape[-2] * semantic.shape[-1]).astype(np.int64)
    offsets = (np.arange(flat.shape[0]) * NUM_CLASSES)[:, None]
    counts = np.bincount((flat + offsets).ravel(), minlength=flat.shape[0] * NUM_CLASSES)
    return counts.reshape(*semantic.shape[:-2], NUM_CLASSES).astype(np.int32)


def bounding_boxes(semantic: np.ndarray, label: int) -> np.ndarray:
    """Bounding box (x, y, w, h) in pixels of `label`: (..., H, W) -> (..., 4) int32; zeros if absent."""
    mask = semantic == label
    rows, cols = mask.any(axis=-1), mask.any(axis=-2)  # (..., H), (..., W)
    H, W = semantic.shape[-2:]
    y0 = np.argmax(rows, axis=-1)
    y1 = H - 1 - np.argmax(rows[..., ::-1], axis=-1)
    x0 = np.argmax(cols, axis=-1)
    x1 = W - 1 - np.argmax(cols[..., ::-1], axis=-1)
    present = rows.any(axis=-1)
    box = np.stack([x0, y0, x1 - x0 + 1, y1 - y0 + 1], axis=-1)
    return np.where(present[..., None], box, 0).astype(np.int32)


def visibility(semantic: np.ndarray, label: int) -> np.ndarray:
    """Phi: the fraction of the image the target covers (chapter 1's goal recognition function)."""
    return (semantic == label).mean(axis=(-2, -1))


def visible_categories(semantic: np.ndarray) -> tuple[str, ...]:
    """Names of the catalog categories visible in one semantic image, in catalog order."""
    labels = np.unique(semantic)
    return tuple(CATEGORY_NAMES[lab - 3] for lab in labels if lab >= 3)


def target_image(category_name: str, instance: int, cfg: CameraConfig | None = None, fill: float = 0.6) -> np.ndarray:
    """One object instance alone on a plain background, seen from the front: (H, W, 3) uint8."""
    cfg = cfg or CameraConfig()
    cat = category(category_name)
    obj = PlacedObject(category_name, 0.0, 0.0, facing=0, instance=instance)  # front looks east
    w, d = cat.footprint
    tan_half = math.tan(math.radians(cfg.fov_deg) / 2)
    dist_w = (w / 2) / (fill * tan_half)
    dist_h = cfg.focal * cat.height / (fill * cfg.height)
    dist = d / 2 + max(dist_w, dist_h)
    scene = Scene.from_objects([obj])
    img = render(scene, cfg, dist, 0.0, math.pi, 0.0, camera_height=cat.height / 2, plain_background=True)
    return img["rgb"][0]
