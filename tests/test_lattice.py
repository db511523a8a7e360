"""The pose lattice: reachable poses, transition table, BFS distances, goal poses, pose tables."""
from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from vgpl_edu.world import (CameraConfig, House, PlacedObject, RobotStart, Scene, bounding_boxes, category_areas,
                            label_of, render)
from vgpl_edu.world.lattice import UNREACHABLE, Lattice, all_bounding_boxes, build_pose_table, goal_poses
from vgpl_edu.world.layout import ROBOT_RADIUS
from vgpl_edu.world.physics import Pose


@pytest.fixture(scope="module")
def lattice(single_house):
    return Lattice(single_house, "nav6")


@pytest.fixture(scope="module")
def lattice8(single_house):
    return Lattice(single_house, "search8")


@pytest.fixture(scope="module")
def table(lattice):
    return build_pose_table(lattice, CameraConfig(), keep_images=True, rgb=True)


def nx_distances(g: nx.DiGraph, n: int, sources, reverse: bool = False) -> np.ndarray:
    graph = g.reverse(copy=False) if reverse else g
    lengths = nx.multi_source_dijkstra_path_length(graph, set(int(s) for s in sources))  # unit weights: BFS
    dist = np.full(n, UNREACHABLE)
    for node, d in lengths.items():
        dist[node] = d
    return dist


# ---------------------------------------------------------------------------- the lattice
def test_poses_are_free_and_the_table_is_the_physics(lattice):
    world, house = lattice.world, lattice.house
    P, A = lattice.next_pose.shape
    assert P == len(lattice) == len(lattice.poses) and A == 6
    assert lattice.next_pose.min() >= 0 and lattice.next_pose.max() < P
    s = house.robot_start
    assert lattice.start == 0 and lattice.poses[0] == Pose(s.x, s.y, s.heading, 1)
    boxes = [b for b, _ in house.obstacles()]
    for pid, pose in enumerate(lattice.poses):
        assert world.is_free(pose.x, pose.y)
        assert min(b.distance_to_point(pose.x, pose.y) for b in boxes) >= ROBOT_RADIUS - 1e-6
        assert pose.pitch == 1  # nav6 never tilts
        for a, name in enumerate(lattice.actions):
            nxt, _ = world.transition(pose, name)
            assert lattice.next_pose[pid, a] == lattice.index[nxt]
    # positions on the 0.2 m grid through the start, each with all four headings
    steps = (lattice.xy - lattice.xy[0]) / 0.2
    assert np.allclose(steps, np.round(steps), atol=1e-4)
    cells, counts = np.unique(lattice.xy, axis=0, return_counts=True)
    assert (counts == 4).all() and len(cells) * 4 == P
    assert np.array_equal(lattice.cells(), cells)
    with pytest.raises(ValueError, match="not a reachable lattice pose"):
        lattice.pose_id(Pose(-1.0, -1.0, 0, 1))


def test_search8_adds_the_pitches(lattice, lattice8):
    assert len(lattice8) == 3 * len(lattice)
    assert set(lattice8.pitch.tolist()) == {0, 1, 2}
    assert np.array_equal(np.unique(lattice8.xy, axis=0), lattice.cells())
    assert lattice8.next_pose.shape == (len(lattice8), 8)


def test_start_inside_an_obstacle_is_refused(open_room):
    room = open_room()
    bad = House(room.width, room.height, room.rooms, room.walls, [PlacedObject("tv", 2.0, 2.0, 0)],
                RobotStart(2.0, 2.0, 0))  # not validated on purpose
    with pytest.raises(ValueError, match=r"robot start \(2.00, 2.00\) lies inside an obstacle"):
        Lattice(bad)


def test_to_networkx(lattice):
    g = lattice.to_networkx()
    assert g.number_of_nodes() == len(lattice)
    pairs = {(s, int(t)) for s, row in enumerate(lattice.next_pose) for t in row if t != s}
    assert set(g.edges) == pairs
    for s, t, data in list(g.edges(data=True))[:200]:
        assert lattice.next_pose[s, lattice.actions.index(data["action"])] == t


# ---------------------------------------------------------------------------- shortest paths
@pytest.mark.parametrize("which", ["nav6", "search8"])
def test_distances_from_match_networkx_bfs(which, lattice, lattice8):
    lat = lattice if which == "nav6" else lattice8
    g = lat.to_networkx()
    rng = np.random.default_rng(1)
    for source in [0, *rng.integers(len(lat), size=3).tolist()]:
        expected = nx.single_source_shortest_path_length(g, source)
        got = lat.distances_from(source)
        assert got.dtype == np.int32
        assert {i: int(d) for i, d in enumerate(got) if d != UNREACHABLE} == expected
        assert got[source] == 0


@pytest.mark.parametrize("which", ["nav6", "search8"])
def test_distances_to_match_reverse_multi_source_bfs(which, lattice, lattice8):
    lat = lattice if which == "nav6" else lattice8
    g = lat.to_networkx()
    rng = np.random.default_rng(2)
    for n_goals in (1, 5, 40):
        goals = rng.choice(len(lat), size=n_goals, replace=False)
        assert np.array_equal(lat.distances_to(goals), nx_distances(g, len(lat), goals, reverse=True))
    assert (lat.distances_to([]) == UNREACHABLE).all()
    # moves are reversible, so one goal's distances-to equal its distances-from
    assert np.array_equal(lat.distances_to([7]), lat.distances_from(7))


def test_shortest_path_follows_the_table(lattice):
    rng = np.random.default_rng(3)
    goals = rng.choice(len(lattice), size=5, replace=False)
    to_goal = lattice.distances_to(goals)
    for source in rng.integers(len(lattice), size=20).tolist():
        path, actions = lattice.shortest_path(source, goals)
        assert path[0] == source and path[-1] in goals
        assert len(actions) == len(path) - 1 == to_goal[source]
        for a, (s, t) in zip(actions, zip(path, path[1:])):
            assert lattice.next_pose[s, a] == t
    path, actions = lattice.shortest_path(int(goals[0]), goals)
    assert path == [int(goals[0])] and actions == []
    with pytest.raises(ValueError, match="no goal pose is reachable"):
        lattice.shortest_path(0, [])


# ---------------------------------------------------------------------------- goal poses
@pytest.mark.parametrize("areas, expected", [
    ([0, 5, 3, 5, 9, 1, 5, 2], [1, 2, 3, 4, 6]),  # 5th largest = 3
    ([9, 9, 9, 9, 9, 9, 1], [0, 1, 2, 3, 4, 5]),  # ties at the threshold all count
    ([0, 0, 4, 0, 0, 0, 2], [2, 6]),  # fewer than 5 poses see it: all that do
    ([0, 0, 0], []),
    ([], []),
    ([3, 1], [0, 1]),  # fewer poses than k
])
def test_goal_rule_by_hand(areas, expected):
    assert goal_poses(np.asarray(areas, dtype=np.int32)).tolist() == expected


def test_goal_rule_on_the_house(lattice, table, single_house):
    for name in single_house.categories:
        areas = table.areas[:, label_of(name)]
        goals = goal_poses(areas)
        assert np.array_equal(goals, table.goal_poses(name))
        fifth = np.sort(areas)[-5]
        assert (areas > 0).sum() >= 5, name
        assert len(goals) >= 5
        assert (areas[goals] >= fifth).all() and (areas[goals] > 0).all()
        others = np.setdiff1d(np.arange(len(lattice)), goals)
        assert (areas[others] < fifth).all()
        assert len(goal_poses(areas, k=1)) >= 1 and (areas[goal_poses(areas, k=1)] == areas.max()).all()


# ---------------------------------------------------------------------------- pose tables
def test_pose_table_matches_the_camera(lattice, table, single_house):
    P, cam = len(lattice), CameraConfig()
    assert table.semantic.shape == (P, cam.height, cam.width) and table.semantic.dtype == np.uint8
    assert table.depth.shape == (P, cam.height, cam.width) and table.depth.dtype == np.float32
    assert table.rgb.shape == (P, cam.height, cam.width, 3) and table.rgb.dtype == np.uint8
    assert np.array_equal(table.areas, category_areas(table.semantic))
    assert np.array_equal(table.boxes, all_bounding_boxes(table.semantic))
    for name in ("floor", "wall", *single_house.categories):
        lab = {"floor": 1, "wall": 2}.get(name) or label_of(name)
        assert np.array_equal(table.boxes[:, lab], bounding_boxes(table.semantic, lab)), name
    for arr in (table.areas, table.boxes, table.semantic, table.depth, table.rgb):
        assert not arr.flags.writeable
    scene = Scene.from_house(single_house)
    for i in np.random.default_rng(4).integers(P, size=5):
        one = render(scene, cam, lattice.xy[i, 0], lattice.xy[i, 1], lattice.theta[i], lattice.pitch_rad[i])
        assert np.array_equal(one["semantic"][0], table.semantic[i])
        assert np.array_equal(one["depth"][0], table.depth[i])
        assert np.array_equal(one["rgb"][0], table.rgb[i])


def test_pose_table_without_images_and_chunking(lattice, table):
    small = build_pose_table(lattice, keep_images=False, chunk=500)
    assert small.semantic is None and small.depth is None and small.rgb is None
    assert np.array_equal(small.areas, table.areas) and np.array_equal(small.boxes, table.boxes)
