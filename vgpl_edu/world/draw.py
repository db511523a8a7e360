"""Fast raster drawings with opencv: the top-down map and first-person panels.

Used by the envs' `render()` (an rgb_array every step, so no matplotlib) and by
`vgpl_edu.plotting` for figures.
"""
from __future__ import annotations

import math
from functools import lru_cache

import cv2
import numpy as np

from .camera import instance_appearance
from .catalog import NUM_CLASSES
from .layout import House

PX_PER_M = 40


def semantic_palette() -> np.ndarray:
    """A fixed, distinct colour per semantic class: (NUM_CLASSES, 3) uint8."""
    hsv = np.zeros((NUM_CLASSES, 1, 3), dtype=np.uint8)
    hsv[:, 0, 0] = (np.arange(NUM_CLASSES) * 37) % 180
    hsv[:, 0, 1] = 200
    hsv[:, 0, 2] = 230
    pal = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)[:, 0, :]
    pal[0], pal[1], pal[2] = (235, 235, 240), (120, 110, 100), (190, 185, 175)  # ceiling, floor, wall
    return pal


SEMANTIC_PALETTE = semantic_palette()


def colorize_semantic(semantic: np.ndarray) -> np.ndarray:
    return SEMANTIC_PALETTE[semantic]


def colorize_depth(depth: np.ndarray, max_depth: float = 10.0) -> np.ndarray:
    g = (255 * (1.0 - np.clip(depth / max_depth, 0, 1))).astype(np.uint8)  # near = bright
    return np.repeat(g[..., None], 3, axis=-1)


def to_px(house: House, x: float, y: float, scale: int = PX_PER_M) -> tuple[int, int]:
    """World metres -> map pixel (north up)."""
    return int(round(x * scale)), int(round((house.height - y) * scale))


@lru_cache(maxsize=32)
def _static_map(house_json: str, scale: int) -> np.ndarray:
    house = House.from_json(house_json)
    img = np.full((int(round(house.height * scale)) + 1, int(round(house.width * scale)) + 1, 3), 250, np.uint8)
    for room in house.rooms:
        b = room.box
        cv2.rectangle(img, to_px(house, b.x0, b.y1, scale), to_px(house, b.x1, b.y0, scale), (236, 232, 224), -1)
    for wall in house.walls:
        b = wall.box
        cv2.rectangle(img, to_px(house, b.x0, b.y1, scale), to_px(house, b.x1, b.y0, scale), (60, 60, 60), -1)
    for obj in house.objects:
        b = obj.box
        color = tuple(int(c) for c in instance_appearance(obj.category, obj.instance)[0])
        cv2.rectangle(img, to_px(house, b.x0, b.y1, scale), to_px(house, b.x1, b.y0, scale), color, -1)
        cv2.rectangle(img, to_px(house, b.x0, b.y1, scale), to_px(house, b.x1, b.y0, scale), (40, 40, 40), 1)
    return img


def label_objects(img: np.ndarray, house: House, scale: int = PX_PER_M) -> np.ndarray:
    """Each object's category written on the map (in place; returns `img`), centred on its box, dark
    text on a light outline so it reads on any colour; "bathroom_sink" shows as "bathroom sink"."""
    font, size = cv2.FONT_HERSHEY_SIMPLEX, 0.28 * scale / PX_PER_M
    for obj in house.objects:
        b = obj.box
        text = obj.category.replace("_", " ")
        (tw, th), _ = cv2.getTextSize(text, font, size, 1)
        cx, cy = to_px(house, (b.x0 + b.x1) / 2, (b.y0 + b.y1) / 2, scale)
        at = (int(np.clip(cx - tw // 2, 0, max(0, img.shape[1] - tw))), int(np.clip(cy + th // 2, th, img.shape[0] - 1)))
        cv2.putText(img, text, at, font, size, (255, 255, 255), 3, cv2.LINE_AA)
        cv2.putText(img, text, at, font, size, (20, 20, 20), 1, cv2.LINE_AA)
    return img


def top_down(house: House, pose=None, path=(), fov_deg: float = 90.0, turn_deg: float = 90.0,
             goals=(), scale: int = PX_PER_M, highlight: str | None = None, labels: bool = False) -> np.ndarray:
    """The house from above: walls, objects, goal positions, the path and the robot with its view;
    `labels`: each object's category written on it (`label_objects`: the maps of animations and the panel)."""
    img = _static_map(house.to_json(), scale).copy()
    if highlight is not None:
        for obj in house.objects:
            if obj.category == highlight:
                b = obj.box
                cv2.rectangle(img, to_px(house, b.x0, b.y1, scale), to_px(house, b.x1, b.y0, scale), (230, 30, 30), 2)
    for gx, gy in goals:
        cv2.circle(img, to_px(house, gx, gy, scale), max(2, scale // 12), (40, 180, 40), -1)
    if len(path) > 1:
        pts = np.array([to_px(house, x, y, scale) for x, y in path], dtype=np.int32)
        cv2.polylines(img, [pts], False, (30, 90, 220), max(1, scale // 20))
    if pose is not None:
        x, y, heading = pose[0], pose[1], pose[2]
        th = math.radians(heading * turn_deg)
        c = to_px(house, x, y, scale)
        r = 1.2
        half = math.radians(fov_deg) / 2
        wedge = [c, to_px(house, x + r * math.cos(th + half), y + r * math.sin(th + half), scale),
                 to_px(house, x + r * math.cos(th - half), y + r * math.sin(th - half), scale)]
        overlay = img.copy()
        cv2.fillPoly(overlay, [np.array(wedge, dtype=np.int32)], (255, 210, 80))
        img = cv2.addWeighted(overlay, 0.4, img, 0.6, 0)
        cv2.circle(img, c, int(0.15 * scale), (220, 60, 30), -1)
        cv2.line(img, c, to_px(house, x + 0.25 * math.cos(th), y + 0.25 * math.sin(th), scale), (20, 20, 20), 2)
    if labels:
        label_objects(img, house, scale)
    return img


def panels(images: list[np.ndarray], height: int) -> np.ndarray:
    """Stack first-person images vertically, each scaled (nearest) to fit `height` in total."""
    each = height // len(images)
    rows = []
    for im in images:
        h, w = im.shape[:2]
        new_w = max(1, int(round(w * each / h)))
        rows.append(cv2.resize(im, (new_w, each), interpolation=cv2.INTER_NEAREST))
    width = max(r.shape[1] for r in rows)
    out = np.full((height, width, 3), 255, np.uint8)
    for i, r in enumerate(rows):
        out[i * each:(i + 1) * each, : r.shape[1]] = r
    return out


def side_by_side(left: np.ndarray, right: np.ndarray, gap: int = 4) -> np.ndarray:
    h = max(left.shape[0], right.shape[0])
    out = np.full((h, left.shape[1] + gap + right.shape[1], 3), 255, np.uint8)
    out[: left.shape[0], : left.shape[1]] = left
    out[: right.shape[0], left.shape[1] + gap:] = right
    return out
