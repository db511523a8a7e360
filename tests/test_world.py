"""The world: catalog, layouts (JSON, validation), the house generator and the physics."""
from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from vgpl_edu.world import (CATALOG, CATEGORY_NAMES, SEMANTIC_CLASSES, Box, CameraConfig, House, MotionConfig,
                            PlacedObject, Pose, RobotStart, RobotWorld, Room, Scene, Wall, category,
                            generate_house, label_of, render, target_image)
from vgpl_edu.world.camera import BACKGROUND_COLOR, instance_appearance
from vgpl_edu.world.catalog import PATTERNS, ROOM_TYPES
from vgpl_edu.world.generate import _UNIT, RELATIONS
from vgpl_edu.world.lattice import Lattice
from vgpl_edu.world.layout import ROBOT_RADIUS
from vgpl_edu.world.physics import ACTION_SETS, action_names

SEEDS = range(30)


def box_distance(a: Box, b: Box) -> float:
    """Euclidean gap between two boxes (0 if they touch or overlap)."""
    dx = max(a.x0 - b.x1, 0.0, b.x0 - a.x1)
    dy = max(a.y0 - b.y1, 0.0, b.y0 - a.y1)
    return math.hypot(dx, dy)


def first(house: House, name: str) -> PlacedObject | None:
    return next((o for o in house.objects if o.category == name), None)


# ---------------------------------------------------------------------------- catalog
def test_catalog_has_enough_categories_with_distinct_looks():
    assert len(CATALOG) >= 24
    assert len(set(CATEGORY_NAMES)) == len(CATALOG)
    looks = [(c.color, c.pattern) for c in CATALOG]
    assert len(set(looks)) == len(looks), "two categories share colour and pattern"
    for c in CATALOG:
        assert c.pattern in PATTERNS
        assert c.rooms and set(c.rooms) <= set(ROOM_TYPES)
        assert c.footprint[0] > 0 and c.footprint[1] > 0 and c.height > 0
        assert all(0 <= v <= 255 for v in c.color)
    assert SEMANTIC_CLASSES[:3] == ("ceiling", "floor", "wall")
    assert [label_of(n) for n in CATEGORY_NAMES] == list(range(3, 3 + len(CATALOG)))
    assert all(SEMANTIC_CLASSES[label_of(n)] == n for n in CATEGORY_NAMES)


def test_instances_look_different_but_reproducible():
    for name in CATEGORY_NAMES:
        looks = [instance_appearance(name, i) for i in (0, 1, 2, 9999)]
        colors = [tuple(np.round(c, 6)) for c, _, _ in looks]
        assert len(set(colors)) == len(colors), name
        assert len({p for _, p, _ in looks}) == len(looks), name
        c0, p0, s0 = instance_appearance(name, 0)
        c1, p1, s1 = looks[0]
        assert np.array_equal(c0, c1) and p0 == p1 and s0 == s1


def test_target_image_plain_background_and_instance_differs():
    cfg = CameraConfig()
    for name in ("tv", "toaster", "wardrobe", "bed"):
        img = target_image(name, 0, cfg)
        assert img.shape == (cfg.height, cfg.width, 3) and img.dtype == np.uint8
        corners = img[[0, 0, -1, -1], [0, -1, 0, -1]]
        assert (corners == BACKGROUND_COLOR).all(), name
        obj = (img != BACKGROUND_COLOR).any(axis=-1)
        assert 0.05 < obj.mean() < 0.9, name  # the object fills a good part, not all
        assert not np.array_equal(img, target_image(name, 1, cfg)), name
        assert np.array_equal(img, target_image(name, 0, cfg))


# ---------------------------------------------------------------------------- layout
def test_box_geometry():
    a = Box(0.0, 0.0, 1.0, 1.0)
    assert a.center == (0.5, 0.5)
    assert a.overlaps(Box(0.5, 0.5, 2.0, 2.0))
    assert not a.overlaps(Box(1.0, 0.0, 2.0, 1.0))  # touching edges do not overlap
    assert a.overlaps(Box(1.04, 0.0, 2.0, 1.0), margin=0.05)
    assert Box(0.2, 0.2, 0.8, 0.8).inside(a) and not Box(0.2, 0.2, 1.2, 0.8).inside(a)
    assert a.distance_to_point(0.5, 0.5) == 0.0
    assert a.distance_to_point(3.0, 0.5) == pytest.approx(2.0)
    assert a.distance_to_point(4.0, 5.0) == pytest.approx(5.0)  # corner: 3-4-5


def test_object_footprint_follows_facing():
    w, d = category("sofa").footprint  # 1.8 wide, 0.8 deep
    for facing in (0, 180):  # front looks east / west: depth along x
        b = PlacedObject("sofa", 2.0, 3.0, facing).box
        assert (b.x1 - b.x0, b.y1 - b.y0) == pytest.approx((d, w))
        assert b.center == pytest.approx((2.0, 3.0))
    for facing in (90, 270):
        b = PlacedObject("sofa", 2.0, 3.0, facing).box
        assert (b.x1 - b.x0, b.y1 - b.y0) == pytest.approx((w, d))


def test_hand_made_house_validates(open_room):
    house = open_room([PlacedObject("tv", 3.79, 2.0, 180)])
    assert house.validate() is house
    assert house.categories == ("tv",)
    assert house.room_at(1.0, 1.0).type == "living_room"
    assert len(house.obstacles()) == 5


@pytest.mark.parametrize("preset", ["multi_room", "single_room"])
@pytest.mark.parametrize("seed", [0, 7])
def test_json_round_trip_is_exact(preset, seed):
    house = generate_house(seed, preset=preset)
    text = house.to_json()
    back = House.from_json(text)
    assert back.to_json() == text
    assert back == house
    assert json.loads(text)["format"] == "vgpl_edu.house/1"


def test_save_and_load(tmp_path, multi_house):
    path = tmp_path / "layouts" / "house.json"
    path.parent.mkdir()
    multi_house.save(path)
    assert House.load(path) == multi_house
    assert House.load(path).fingerprint() == multi_house.fingerprint()


# ---------------------------------------------------------------------------- generator
@pytest.mark.parametrize("preset", ["multi_room", "single_room"])
def test_generator_is_deterministic_per_seed(preset):
    a = [generate_house(s, preset=preset).to_json() for s in range(5)]
    b = [generate_house(s, preset=preset).to_json() for s in range(5)]
    assert a == b
    layouts = [json.loads(t) for t in a]
    for d in layouts:
        d.pop("name")
    assert len({json.dumps(d) for d in layouts}) == len(layouts), "two seeds gave the same layout"


def test_generated_houses_are_valid_and_rich():
    for seed in SEEDS:
        house = generate_house(seed)
        house.validate()
        assert len(house.rooms) >= 4, seed
        assert len(house.categories) >= 10, seed
        assert len(house.doors) >= len(house.rooms) - 1, seed
        for o in house.objects:  # every object stands in a room it belongs to
            room = house.room_at(*o.box.center)
            assert room is not None and room.type in category(o.category).rooms, (seed, o)
        instances = [o.instance for o in house.objects]
        assert len(set(instances)) == len(instances), seed
    for seed in range(10):
        house = generate_house(seed, preset="single_room")
        house.validate()
        assert len(house.rooms) == 1 and 5.0 <= house.width <= 6.0 and 5.0 <= house.height <= 6.0
        assert len(house.categories) >= 2


def test_six_room_house():
    types = ("living_room", "kitchen", "bedroom", "bathroom", "study", "bedroom")
    house = generate_house(3, room_types=types)
    assert sorted(r.type for r in house.rooms) == sorted(types)
    house.validate()


def test_exclude_keeps_categories_out():
    house = generate_house(0, exclude=("tv", "toaster"))
    assert "tv" not in house.categories and "toaster" not in house.categories
    assert "tv" in generate_house(0).categories


def test_every_room_is_reachable():
    """Doors on a spanning tree of the room grid: the robot reaches a cell in every room."""
    for seed in range(8):
        house = generate_house(seed)
        cells = Lattice(house, "nav6").cells()
        for room in house.rooms:
            b = room.box
            inside = (cells[:, 0] > b.x0) & (cells[:, 0] < b.x1) & (cells[:, 1] > b.y0) & (cells[:, 1] < b.y1)
            assert inside.any(), (seed, room.name)


@pytest.mark.parametrize("dependent", ["toaster", "towel_rack"])
def test_related_objects_stand_near_their_anchor(dependent):
    anchor, kind = RELATIONS[dependent]
    assert kind == "beside"

    def near_fraction(relation_prob: float) -> tuple[float, int]:
        near = []
        for seed in SEEDS:
            house = generate_house(seed, relation_prob=relation_prob)
            dep, anc = first(house, dependent), first(house, anchor)
            if dep is not None and anc is not None:
                near.append(box_distance(dep.box, anc.box) <= 1.0)
        return float(np.mean(near)), len(near)

    frac, n = near_fraction(0.8)
    assert n >= 15, "too few houses hold both objects"
    assert frac > 0.5, f"{dependent} near {anchor} in only {frac:.0%} of {n} houses"
    frac_always, _ = near_fraction(1.0)
    frac_never, _ = near_fraction(0.0)
    assert frac_always > 0.75  # not 1: a related placement that keeps failing falls back to anywhere
    assert frac_never < frac - 0.3  # the relation, not the room size, puts them together


def test_tv_hidden_behind_the_sofa():
    """The sofa faces the tv: right behind the sofa, looking at the tv, the low robot camera
    (0.6 m) does not see the tv (0.8 m) over the sofa (0.9 m), though it would without it."""
    assert RELATIONS["sofa"] == ("tv", "faces")
    cfg = CameraConfig()
    hidden = []
    for seed in SEEDS:
        house = generate_house(seed)
        sofa, tv = first(house, "sofa"), first(house, "tv")
        if sofa is None or tv is None:
            continue
        fx, fy = _UNIT[sofa.facing]
        back = category("sofa").footprint[1] / 2 + 0.25
        x, y = sofa.x - fx * back, sofa.y - fy * back
        if not RobotWorld(house).is_free(x, y):
            continue
        theta = math.radians(sofa.facing)
        label = label_of("tv")
        without = [o for o in house.objects if o is not sofa]
        seen_without = render(Scene.from_objects(without, house.walls), cfg, x, y, theta, 0.0, rgb=False)["semantic"]
        if not (seen_without == label).any():
            continue  # the tv is not in front of this sofa (placed without the relation)
        seen = render(Scene.from_house(house), cfg, x, y, theta, 0.0, rgb=False)["semantic"]
        hidden.append(not (seen == label).any())
    assert len(hidden) >= 10
    assert np.mean(hidden) > 0.5


# ---------------------------------------------------------------------------- physics
def test_action_sets():
    assert len(ACTION_SETS["nav6"]) == 6 and len(ACTION_SETS["search8"]) == 8
    assert action_names("search8")[:6] == action_names("nav6")
    assert action_names("search8")[6:] == ("tilt_up", "tilt_down")
    with pytest.raises(ValueError, match=r"action_set must be one of 'nav6', 'search8'; got 'nav4'"):
        action_names("nav4")


def test_moves_and_turns_in_an_open_room(open_room):
    world = RobotWorld(open_room(), MotionConfig())
    p = Pose(2.1, 2.1, 0, 1)  # facing east, camera level
    expected = {  # heading 0 (east): forward +x, left +y (counter-clockwise), ...
        "move_forward": (2.3, 2.1), "move_backward": (1.9, 2.1), "move_left": (2.1, 2.3), "move_right": (2.1, 1.9)}
    for action, (x, y) in expected.items():
        q, blocked = world.transition(p, action)
        assert not blocked and (q.x, q.y, q.heading, q.pitch) == pytest.approx((x, y, 0, 1)), action
    north = p._replace(heading=1)
    assert world.transition(north, "move_forward")[0][:2] == pytest.approx((2.1, 2.3))
    assert world.transition(north, "move_left")[0][:2] == pytest.approx((1.9, 2.1))
    assert world.transition(p._replace(heading=2), "move_forward")[0][:2] == pytest.approx((1.9, 2.1))
    assert world.transition(p._replace(heading=3), "move_forward")[0][:2] == pytest.approx((2.1, 1.9))
    assert world.transition(p, "rotate_left") == (p._replace(heading=1), False)
    assert world.transition(p, "rotate_right") == (p._replace(heading=3), False)
    assert world.transition(p._replace(heading=3), "rotate_left") == (p, False)
    up, blocked = world.transition(p, "tilt_up")
    assert up.pitch == 2 and not blocked
    assert world.transition(up, "tilt_up") == (up, True)  # already at the top pitch
    down = world.transition(world.transition(p, "tilt_down")[0], "tilt_down")
    assert down == (p._replace(pitch=0), True)
    assert world.pitch_rad(up) == pytest.approx(math.radians(30))
    with pytest.raises(ValueError, match="unknown action 'jump'"):
        world.transition(p, "jump")


def test_walls_and_objects_block_moves(open_room):
    # east wall's inner face at x = 3.94; a tv (0.3 deep, 1.0 wide) at x in [0.9, 1.2], y in [1.5, 2.5]
    world = RobotWorld(open_room([PlacedObject("tv", 1.05, 2.0, 0)]))
    near_wall = Pose(3.7, 2.1, 0, 1)
    assert world.transition(near_wall, "move_forward") == (near_wall, True)  # would end 0.04 m from the wall
    assert world.transition(near_wall, "move_backward")[1] is False
    touching = Pose(3.59, 2.1, 0, 1)  # ends exactly one radius (0.15 m) from the wall: allowed both ways
    there, blocked = world.transition(touching, "move_forward")
    assert not blocked and there.x == pytest.approx(3.79)
    back, blocked = world.transition(there, "move_backward")
    assert not blocked and back.x == pytest.approx(3.59)
    facing_tv = Pose(1.5, 2.0, 2, 1)  # west of it the tv's face at x = 1.2
    assert world.transition(facing_tv, "move_forward") == (facing_tv, True)
    # a sweep through a thin obstacle is blocked even if both ends are free
    thin = open_room(extra_walls=[Wall(Box(2.0, 1.0, 2.02, 3.0), "living_room")], start=(1.0, 1.0, 0))
    big = RobotWorld(thin, MotionConfig(step=0.6))
    before = Pose(1.8, 2.0, 0, 1)
    assert big.is_free(1.8, 2.0) and big.is_free(2.4, 2.0)
    assert big.transition(before, "move_forward") == (before, True)
    assert big.transition(Pose(1.8, 0.5, 0, 1), "move_forward")[1] is False  # below the wall's end


def test_is_free_and_step(open_room):
    world = RobotWorld(open_room([PlacedObject("tv", 1.05, 2.0, 0)]))
    assert world.is_free(2.0, 2.0)
    assert not world.is_free(1.05, 2.0)  # inside the tv
    assert not world.is_free(1.3, 2.0)  # 0.1 m from it
    assert not world.is_free(0.1, 2.0)  # inside the wall's radius
    assert world.pose == Pose(2.1, 2.1, 0, 1)  # placed at the layout's start
    assert world.step("move_forward") is False and world.pose[:2] == pytest.approx((2.3, 2.1))
    assert tuple(world.robot.position) == pytest.approx((2.3, 2.1))


def test_motion_config_checks():
    assert MotionConfig().num_headings == 4 and MotionConfig().level_pitch == 1
    with pytest.raises(ValueError, match="step must be positive"):
        MotionConfig(step=0.0)
    with pytest.raises(ValueError, match="turn_deg must divide 360"):
        MotionConfig(turn_deg=70.0)
    with pytest.raises(ValueError, match="pitch_levels_deg must be increasing and contain 0"):
        MotionConfig(pitch_levels_deg=(10.0, 20.0))


def test_robot_radius_default():
    assert MotionConfig().robot_radius == ROBOT_RADIUS == 0.15


def test_dataclasses_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        Box(0, 0, 1, 1).x0 = 2  # type: ignore[misc]
    assert RobotStart(1.0, 1.0) == RobotStart(1.0, 1.0, 0)
    assert Room("r", "kitchen", Box(0, 0, 1, 1)).type == "kitchen"
