"""The raycast camera against hand-computed geometry.

The default camera: 64 x 48 pixels, 90 degree field of view, so the focal length is
f = 32 px and the level horizon sits at v_horizon = 24; row v looks along the slope
s_v = (23.5 - v) / 32 and, at perpendicular distance d, sees height z = 0.6 + d * s_v.
Every expected row below was worked out by hand from that formula (the numbers are in the
comments) and is compared exactly: no boundary falls within a float's reach of a row edge.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from vgpl_edu.world import (CameraConfig, PlacedObject, Scene, Wall, bounding_boxes, category_areas, label_of,
                            render, visibility, visible_categories)
from vgpl_edu.world.catalog import (CEILING_COLOR, FLOOR_COLOR, LABEL_CEILING, LABEL_FLOOR, LABEL_WALL, NUM_CLASSES,
                                   WALL_COLORS)
from vgpl_edu.world.layout import Box
from vgpl_edu.world.lattice import Lattice

CFG = CameraConfig()
H, W = CFG.height, CFG.width
CENTRE = slice(30, 34)  # four central columns, angles within 3.6 degrees of the axis


def wall_at_x(x0: float, room_type: str = "outer") -> Wall:
    """A wall across the view of a camera at the origin facing east, its face at x = x0."""
    return Wall(Box(x0, -10.0, x0 + 0.1, 10.0), room_type)


def shoot(objects=(), walls=(), theta=0.0, pitch=0.0, cfg=CFG, **kw):
    """Render one frame from the origin; returns (semantic, depth, rgb) of that frame."""
    out = render(Scene.from_objects(list(objects), list(walls)), cfg, 0.0, 0.0, theta, pitch, **kw)
    return out["semantic"][0], out["depth"][0], out.get("rgb", [None])[0]


def rows_seeing(d: float, z_lo: float, z_hi: float, pitch: float = 0.0, cfg=CFG) -> list[int]:
    """Rows whose ray meets a face at perpendicular distance d between heights z_lo and z_hi."""
    v = np.arange(cfg.height)
    s = (cfg.height / 2 + cfg.focal * math.tan(pitch) - v - 0.5) / cfg.focal
    z = cfg.camera_height + d * s
    return v[(z >= z_lo) & (z <= z_hi)].tolist()


def rows_of(column: np.ndarray, label: int) -> list[int]:
    return np.flatnonzero(column == label).tolist()


# ---------------------------------------------------------------------------- intrinsics
def test_focal_length_and_column_angles():
    assert CFG.focal == pytest.approx(32.0)
    a = CFG.column_angles
    assert a.shape == (W,)
    assert a[0] == pytest.approx(math.atan(31.5 / 32)) and a[-1] == pytest.approx(-math.atan(31.5 / 32))
    assert a[31] == pytest.approx(math.atan(0.5 / 32))
    assert np.all(np.diff(a) < 0)  # left column first
    assert np.allclose(a, -a[::-1])


# ---------------------------------------------------------------------------- walls, floor, ceiling
def test_wall_ahead_perpendicular_depth_in_every_column():
    sem, depth, _ = shoot(walls=[wall_at_x(2.0)])
    # z = 0.6 + 2 s_v: the wall spans rows with s_v >= -0.3, i.e. v <= 33.1; the top row
    # (s_0 = 0.734, z = 2.07) is still below the 2.5 m ceiling: rows 0..33 are wall.
    assert (sem[:34] == LABEL_WALL).all() and (sem[34:] == LABEL_FLOOR).all()
    # Perpendicular (planar) depth: exactly 2 m in every column, the fisheye corrected.
    assert np.allclose(depth[:34], 2.0, atol=1e-5)
    assert np.allclose(depth[23:25, :], 2.0, atol=1e-5)  # the horizon rows


def test_wall_ceiling_and_floor_rows():
    sem, depth, _ = shoot(walls=[wall_at_x(4.0)])
    # z = 0.6 + 4 (23.5 - v) / 32: z <= 2.5 from v = 8.3 on, z >= 0 up to v = 28.3.
    for c in range(W):
        assert rows_of(sem[:, c], LABEL_CEILING) == list(range(0, 9))
        assert rows_of(sem[:, c], LABEL_WALL) == list(range(9, 29))
        assert rows_of(sem[:, c], LABEL_FLOOR) == list(range(29, 48))
    v = np.arange(H)
    s = (23.5 - v) / 32
    assert np.allclose(depth[:9, 0], (2.5 - 0.6) / s[:9], rtol=1e-6)  # ceiling: (2.5 - h) / s_v
    assert np.allclose(depth[29:, 0], 0.6 / -s[29:], rtol=1e-6)  # floor: h / -s_v
    assert depth[47, 5] == pytest.approx(0.6 * 32 / 23.5, rel=1e-6)
    assert depth[0, 5] == pytest.approx(1.9 * 32 / 23.5, rel=1e-6)
    assert np.allclose(depth[9:29], 4.0, atol=1e-5)


@pytest.mark.parametrize("distance", [1.5, 3.0, 7.0])
def test_wall_rows_match_the_formula(distance):
    sem, depth, _ = shoot(walls=[wall_at_x(distance)])
    expected = rows_seeing(distance, 0.0, 2.5)
    for c in (0, 17, 31, 32, 50, 63):
        assert rows_of(sem[:, c], LABEL_WALL) == expected, c
    assert np.allclose(depth[expected], distance, atol=1e-5)


@pytest.mark.parametrize("heading", [0, 1, 2, 3])
def test_every_heading_sees_its_wall_at_three_metres(heading):
    theta = heading * math.pi / 2
    ux, uy = round(math.cos(theta)), round(math.sin(theta))
    cx, cy = 3.0 * ux, 3.0 * uy  # the wall's near face 3 m ahead, 20 m wide, 0.1 m thick
    half = [10.0 if ux == 0 else 0.0, 10.0 if uy == 0 else 0.0]
    far = 0.1
    box = Box(min(cx, cx + far * ux) - half[0], min(cy, cy + far * uy) - half[1],
              max(cx, cx + far * ux) + half[0], max(cy, cy + far * uy) + half[1])
    sem, depth, _ = shoot(walls=[Wall(box)], theta=theta)
    assert rows_of(sem[:, 0], LABEL_WALL) == rows_seeing(3.0, 0.0, 2.5)
    wall = sem == LABEL_WALL
    assert np.allclose(depth[wall], 3.0, atol=1e-5)


def test_oblique_wall_depth_is_planar():
    """Facing 30 degrees left of a wall's normal, column c (angle a) hits the wall x = 2 at ray
    length 2 / cos(30 deg + a), i.e. perpendicular distance 2 cos(a) / cos(30 deg + a)."""
    theta = math.radians(30)
    sem, depth, _ = shoot(walls=[wall_at_x(2.0)], theta=theta)
    a = CFG.column_angles
    expected = 2.0 * np.cos(a) / np.cos(theta + a)
    assert np.allclose(depth[23], expected, rtol=1e-5)
    for c in (0, 20, 40, 63):
        assert rows_of(sem[:, c], LABEL_WALL) == rows_seeing(float(expected[c]), 0.0, 2.5), c


def test_no_walls_floor_and_ceiling_to_the_horizon():
    sem, depth, _ = shoot()
    assert (sem[:24] == LABEL_CEILING).all() and (sem[24:] == LABEL_FLOOR).all()
    # at the horizon rows the planes lie beyond range: 0.6 / (0.5 / 32) = 38.4 m -> clipped
    assert (depth[23:25] == CFG.max_depth).all()
    assert depth.max() == CFG.max_depth and depth.dtype == np.float32
    near = CameraConfig(max_depth=3.0)
    _, d3, _ = shoot(walls=[wall_at_x(4.0)], cfg=near)
    assert d3.max() == 3.0 and (d3[9:29] == 3.0).all()


def test_tilting_up_moves_the_horizon_down():
    walls = [wall_at_x(4.0)]
    counts = []
    for deg in (-30, 0, 30):
        sem, _, _ = shoot(walls=walls, pitch=math.radians(deg))
        counts.append(int((sem[:, 0] == LABEL_CEILING).sum()))
    assert counts[0] < counts[1] < counts[2]  # more ceiling rows as the camera looks up
    # pitch +30: v_horizon = 24 + 32 tan 30 = 42.475; z = 0.6 + (41.975 - v) / 8
    sem, _, _ = shoot(walls=walls, pitch=math.radians(30))
    assert rows_of(sem[:, 0], LABEL_CEILING) == list(range(0, 27))
    assert rows_of(sem[:, 0], LABEL_WALL) == list(range(27, 47))
    assert rows_of(sem[:, 0], LABEL_FLOOR) == [47]
    # pitch -30: v_horizon = 5.525; the wall's foot at v = 9.8
    sem, _, _ = shoot(walls=walls, pitch=math.radians(-30))
    assert rows_of(sem[:, 0], LABEL_WALL) == list(range(0, 10))
    assert rows_of(sem[:, 0], LABEL_FLOOR) == list(range(10, 48))
    for deg in (-30, 30):
        p = math.radians(deg)
        sem, _, _ = shoot(walls=walls, pitch=p)
        assert rows_of(sem[:, 40], LABEL_WALL) == rows_seeing(4.0, 0.0, 2.5, pitch=p)


# ---------------------------------------------------------------------------- objects
MICROWAVE = PlacedObject("microwave", 2.2, 0.0, 0)  # 0.4 m high; box x in [2.0, 2.4], y in [-0.25, 0.25]


def test_microwave_box():
    b = MICROWAVE.box
    assert (b.x0, b.y0, b.x1, b.y1) == pytest.approx((2.0, -0.25, 2.4, 0.25))
    assert MICROWAVE.height == 0.4


def test_wall_shows_above_a_low_object():
    """A 0.4 m object 2 m ahead of a wall 4 m ahead; what stands behind it shows above it
    (exact rows in `test_low_object_rows_exact`)."""
    sem, depth, _ = shoot([MICROWAVE], [wall_at_x(4.0)])
    lab = label_of("microwave")
    # columns whose rays meet the front face x = 2 within |y| <= 0.25: |31.5 - c| <= 4
    for c in range(28, 36):
        col = sem[:, c]
        obj = rows_of(col, lab)
        assert obj == list(range(obj[0], obj[-1] + 1))  # one contiguous run
        assert obj[0] == 27 and obj[-1] == 33
        assert rows_of(col, LABEL_CEILING) == list(range(0, 9))  # as without the object
        wall = rows_of(col, LABEL_WALL)
        assert wall[0] == 9 and wall[-1] == obj[0] - 1  # the wall continues down to the object
        assert rows_of(col, LABEL_FLOOR) == list(range(obj[-1] + 1, 48))
        assert np.allclose(depth[27:33, c], 2.0, atol=1e-5)
        assert np.allclose(depth[9:26, c], 4.0, atol=1e-5)
    for c in (27, 36):
        assert lab not in sem[:, c]
    assert visible_categories(sem) == ("microwave",)


def test_low_object_rows_exact():
    """Front face at D = 2: 0 <= 0.6 + 2 (23.5 - v) / 32 <= 0.4 <=> 26.7 <= v <= 33.1, so rows
    27..33. Row 26 looks over the object (it meets z = 0.4 at 2.56 m, past the back at 2.4 m)
    and sees the wall; row 33 meets the front at z = 0.006 (the floor there lies 2.02 m away,
    behind the face)."""
    sem, depth, _ = shoot([MICROWAVE], [wall_at_x(4.0)])
    lab = label_of("microwave")
    for c in range(28, 36):
        assert rows_of(sem[:, c], lab) == list(range(27, 34)), c
        assert rows_of(sem[:, c], LABEL_WALL) == list(range(9, 27)), c
        assert rows_of(sem[:, c], LABEL_FLOOR) == list(range(34, 48)), c
        assert np.allclose(depth[27:34, c], 2.0, atol=1e-5)
        assert depth[26, c] == pytest.approx(4.0)


def test_top_face_of_a_low_deep_object_exact():
    """A bed (0.55 m, 2 m deep) from x = 2 to 4 before a wall at 5 m. Front: 0 <= 0.6 + 2 s <= 0.55
    <=> 24.3 <= v <= 33.1, rows 25..33. Top (z = 0.55 met between 2 and 4 m): 0.05 / -s in
    [2, 4] <=> 23.9 <= v <= 24.3, row 24, at depth 0.05 * 32 / 0.5 = 3.2 m. Above: the wall."""
    bed = PlacedObject("bed", 3.0, 0.0, 0)
    assert (bed.box.x0, bed.box.x1) == pytest.approx((2.0, 4.0))
    sem, depth, _ = shoot([bed], [wall_at_x(5.0)])
    lab = label_of("bed")
    for c in range(30, 34):
        assert rows_of(sem[:, c], lab) == list(range(24, 34)), c
        assert depth[24, c] == pytest.approx(3.2, rel=1e-5)
        assert np.allclose(depth[25:34, c], 2.0, atol=1e-5)
        assert rows_of(sem[:, c], LABEL_WALL) == rows_seeing(5.0, 0.0, 2.5)[:12]  # rows 12..23


def test_top_face_of_a_low_deep_object():
    """The bed above: its top face is seen, farther than the front, nearer than the wall; what
    lies beyond shows above."""
    bed = PlacedObject("bed", 3.0, 0.0, 0)
    sem, depth, _ = shoot([bed], [wall_at_x(5.0)])
    lab = label_of("bed")
    for c in range(30, 34):
        rows = rows_of(sem[:, c], lab)
        assert rows == list(range(24, 34))
        assert rows_of(sem[:, c], LABEL_WALL) == list(range(12, rows[0]))
        assert np.allclose(depth[25:33, c], 2.0, atol=1e-5)
        assert np.all(depth[rows, c] <= 4.0 + 1e-5) and np.all(depth[rows, c] >= 2.0 - 1e-5)


def test_tall_object_hides_the_wall_behind_it():
    """A wardrobe (2.0 m) with its front 1 m ahead (x in [1, 1.6], y in [-0.6, 0.6]): its front
    covers 0.6 + (23.5 - v) / 32 in [0, 2] <=> v <= 42.7 (the top row sees z = 1.33), so
    rows 0..42, then floor; columns |31.5 - c| <= 19.2, i.e. 13..50, show no wall at all."""
    wardrobe = PlacedObject("wardrobe", 1.3, 0.0, 0)
    toaster = PlacedObject("toaster", 2.5, 0.0, 0)  # low, behind the wardrobe: hidden too
    sem, depth, _ = shoot([wardrobe, toaster], [wall_at_x(4.0)])
    lab = label_of("wardrobe")
    for c in range(13, 51):
        assert rows_of(sem[:, c], lab) == list(range(0, 43)), c
        assert rows_of(sem[:, c], LABEL_FLOOR) == list(range(43, 48)), c
    assert not (sem[:, 13:51] == LABEL_WALL).any()
    assert np.allclose(depth[:43, 13:51], 1.0, atol=1e-5)
    for c in list(range(0, 13)) + list(range(51, 64)):
        assert LABEL_WALL in sem[:, c] and lab not in sem[:, c], c
    assert label_of("toaster") not in sem


def test_objects_behind_a_wall_are_not_drawn():
    fridge = PlacedObject("fridge", 3.0, 0.0, 0)
    sem, _, _ = shoot([fridge], [wall_at_x(2.0)])
    assert label_of("fridge") not in sem
    sem, _, _ = shoot([fridge], [wall_at_x(5.0)])
    assert label_of("fridge") in sem


# ---------------------------------------------------------------------------- rgb
def test_rgb_colours_follow_the_labels():
    sem, depth, rgb = shoot([MICROWAVE], [wall_at_x(4.0, "kitchen")])
    assert rgb.shape == (H, W, 3) and rgb.dtype == np.uint8
    wall_c, ceil_c, floor_c = (np.asarray(c, dtype=float) for c in (WALL_COLORS["kitchen"], CEILING_COLOR, FLOOR_COLOR))
    # shade = 0.75 + 0.25 / (1 + 0.04 d); a wall seen face-on along x is darkened by 0.88, floor tiles by 0.88
    for label, colour, low in ((LABEL_WALL, wall_c, 0.75 * 0.88), (LABEL_CEILING, ceil_c, 0.75),
                               (LABEL_FLOOR, floor_c, 0.75 * 0.88)):
        px = rgb[sem == label].astype(float)
        assert len(px) > 0
        assert np.all(px <= colour + 1) and np.all(px >= low * colour - 1), label
    obj = rgb[sem == label_of("microwave")].astype(float)
    assert len(obj) > 0 and not np.allclose(obj.mean(0), wall_c, atol=10)
    plain = shoot([MICROWAVE], [wall_at_x(4.0)], plain_background=True)
    assert (plain[2][plain[0] == LABEL_FLOOR] == 255).all() and (plain[2][plain[0] == LABEL_CEILING] == 255).all()
    no_rgb = render(Scene.from_objects([MICROWAVE], [wall_at_x(4.0)]), CFG, 0.0, 0.0, 0.0, 0.0, rgb=False)
    assert set(no_rgb) == {"semantic", "depth"}


def test_batched_render_equals_single_renders(multi_house):
    lat = Lattice(multi_house, "search8")
    ids = np.random.default_rng(0).choice(len(lat), size=7, replace=False)
    scene = Scene.from_house(multi_house)
    batch = render(scene, CFG, lat.xy[ids, 0], lat.xy[ids, 1], lat.theta[ids], lat.pitch_rad[ids])
    assert batch["semantic"].shape == (7, H, W) and batch["semantic"].dtype == np.uint8
    assert batch["depth"].shape == (7, H, W) and batch["depth"].dtype == np.float32
    assert batch["rgb"].shape == (7, H, W, 3) and batch["rgb"].dtype == np.uint8
    for n, i in enumerate(ids):
        one = render(scene, CFG, lat.xy[i, 0], lat.xy[i, 1], lat.theta[i], lat.pitch_rad[i])
        for key in ("semantic", "depth", "rgb"):
            assert np.array_equal(one[key][0], batch[key][n]), (i, key)
    assert (batch["semantic"] < NUM_CLASSES).all()
    assert (batch["depth"] > 0).all() and (batch["depth"] <= CFG.max_depth).all()


# ---------------------------------------------------------------------------- measurements
def test_areas_boxes_visibility_on_a_hand_made_image():
    sem = np.ones((2, 6, 8), dtype=np.uint8)  # floor
    sem[:, :2] = LABEL_CEILING
    sem[0, 2:5, 3:8] = label_of("tv")  # rows 2..4, columns 3..7
    sem[0, 5, 0] = label_of("bed")
    areas = category_areas(sem)
    assert areas.shape == (2, NUM_CLASSES) and areas.dtype == np.int32
    assert areas[0, label_of("tv")] == 15 and areas[0, label_of("bed")] == 1
    assert areas[1, LABEL_FLOOR] == 32 and areas[1, LABEL_CEILING] == 16
    assert (areas.sum(-1) == 48).all()
    boxes = bounding_boxes(sem, label_of("tv"))
    assert boxes.tolist() == [[3, 2, 5, 3], [0, 0, 0, 0]]  # (x, y, w, h); zeros if absent
    assert bounding_boxes(sem[0], label_of("bed")).tolist() == [0, 5, 1, 1]
    assert visibility(sem, label_of("tv")).tolist() == [15 / 48, 0.0]
    assert visible_categories(sem[0]) == ("tv", "bed")  # catalog order
    assert visible_categories(sem[1]) == ()
