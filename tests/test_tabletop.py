"""Section 6.2 machinery: the tabletop's action semantics, the videos, the shipped set, the policies."""
import numpy as np
import pytest

from vgpl_edu.agents.graph_policy import GraphPolicy, GraphPolicyConfig, ReplayPolicy
from vgpl_edu.demos import SALAD, STACKING, demonstrate
from vgpl_edu.demos.dataset import SHIPPED, load_shipped, load_video, save_video
from vgpl_edu.demos.demonstrator import record
from vgpl_edu.demos.perception import reach_points, segments_from_labels, smooth_labels, track_hand
from vgpl_edu.demos.primitives import HOLD, NO_ACTION, destination, perform
from vgpl_edu.demos.tabletop import FRAME_SHAPE, Tabletop, random_layout
from vgpl_edu.graphs.precedence import build_precedence_graph


def salad_world(seed=0, hand="right"):
    return Tabletop(SALAD, random_layout(SALAD, np.random.default_rng(seed)), hand=hand, human=False)


def do(world, action, obj, after=None):
    contact = world.hand if world.held == obj else world.contact_point(obj)
    dest = destination(world, after) if after else None
    for _ in perform(world, action, contact, dest):
        pass
    return world.done[-1] if world.done else None


def test_primitives_follow_geometry_and_the_task_rules():
    w = salad_world()
    do(w, "cut", "cucumber")
    assert w.state["cucumber"] == "whole" and w.done == []  # a whole cucumber must be peeled first
    do(w, "peel", "cucumber")
    do(w, "cut", "cucumber")
    assert w.state["cucumber"] == "chopped" and w.done == ["peel cucumber", "cut cucumber"]
    do(w, "place", "cucumber", "in bowl")
    assert w.state["cucumber"] == "in bowl"
    assert np.linalg.norm(w.position("cucumber") - w.position("bowl")) < 0.1
    assert w.violations == 0
    do(w, "add", "dressing", "in bowl")  # before the tomato and lettuce are in: a precedence violation
    assert w.state["dressing"] == "in bowl" and w.violations == 1


def test_carrying_elsewhere_changes_nothing_and_covered_objects_cannot_be_picked():
    w = salad_world(1)
    do(w, "cut", "tomato")
    for _ in perform(w, "place", w.contact_point("tomato"), np.array([0.05, 0.05])):  # not over the bowl
        pass
    assert w.state["tomato"] == "chopped"
    s = Tabletop(STACKING, random_layout(STACKING, np.random.default_rng(0)), human=False)
    do(s, "pick", "small box")
    do(s, "put on top", "small box", "on big box")
    do(s, "pick", "cup")
    do(s, "put on top", "cup", "on small box")
    assert s.state["cup"] == "on small box" and s.violations == 0
    do(s, "pick", "small box")  # the cup is on it
    assert s.held is None and s.state["small box"] == "on big box"


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="hand must be one of"):
        Tabletop(SALAD, random_layout(SALAD, np.random.default_rng(0)), hand="both")
    with pytest.raises(ValueError, match="no position for"):
        Tabletop(SALAD, {"cucumber": (0.1, 0.1)})
    w = salad_world()
    with pytest.raises(ValueError, match="unknown primitive"):
        next(perform(w, "juggle", w.hand))
    with pytest.raises(ValueError, match="give dest"):
        next(perform(w, "place", w.hand))


@pytest.fixture(scope="module")
def video():
    return record(demonstrate(SALAD, 3))


def test_video_ground_truth_is_consistent(video):
    assert video.frames.shape[1:] == FRAME_SHAPE and video.frames.dtype == np.uint8
    assert len(video.labels) == len(video.frames) == len(video.states) == len(video.hand_track)
    assert [segments_from_labels(video.labels, 1)[k][2] for k in range(len(video.quads))] == [q[2] for q in video.quads]
    for (first, last), (obj, before, action, after) in zip(video.segments, video.quads):
        assert set(video.labels[first:last + 1]) == {action}
        assert all(video.states[t][obj] == before for t in range(first, first + HOLD))
        assert all(video.states[t][obj] == after for t in range(last - HOLD + 1, last + 1))
    assert video.states[-1] == SALAD.goal()
    again = record(demonstrate(SALAD, 3))
    assert np.array_equal(again.frames, video.frames) and again.labels == video.labels


def test_hand_tracker_and_reach_points_find_the_hand(video):
    track = track_hand(video.frames)
    assert np.abs(track - video.hand_track).max() < 0.01  # within 1 cm in every frame
    reach = reach_points(video.frames, track)
    for (first, _), quad in zip(video.segments, video.quads):
        k = SALAD.objects.index(quad[0])
        assert np.linalg.norm(reach[first] - video.positions[first, k]) < 0.02


def test_label_smoothing_and_segments():
    labels = ["none"] * 3 + ["cut"] * 5 + ["peel"] + ["cut"] * 4 + ["none"] * 2 + ["mix", "mix"] + ["none"]
    assert segments_from_labels(smooth_labels(labels), 3) == [(3, 12, "cut")]
    assert segments_from_labels(labels, 1)[-1] == (15, 16, "mix")
    assert NO_ACTION == "none"


def test_shipped_demonstrations_regenerate_exactly(tmp_path):
    for task, seeds in SHIPPED.items():
        shipped = load_shipped(task)
        assert [v.demo.seed for v in shipped] == list(seeds)
    v = load_shipped("stacking")[0]
    fresh = record(demonstrate(STACKING, v.demo.seed))
    assert np.array_equal(v.frames, fresh.frames) and v.quads == fresh.quads and v.script == fresh.script
    path = save_video(fresh, tmp_path / "v.npz")
    back = load_video(path)
    assert back.states == fresh.states and back.segments == fresh.segments
    np.savez(tmp_path / "other.npz", x=np.zeros(3))
    with pytest.raises(ValueError, match="not a demonstration video"):
        load_video(tmp_path / "other.npz")
    with pytest.raises(FileNotFoundError, match="python -m vgpl_edu.demos"):
        load_video(tmp_path / "missing.npz")


@pytest.mark.parametrize("task", [SALAD, STACKING], ids=["salad", "stacking"])
def test_graph_policy_succeeds_on_a_new_layout_where_replay_fails(task):
    demos = [record(demonstrate(task, s)) for s in range(4)]
    graph = build_precedence_graph([v.quads for v in demos])
    video = demos[0]
    new = random_layout(task, np.random.default_rng(77))
    rng = np.random.default_rng(0)
    replay_home = ReplayPolicy(video).run(Tabletop(task, video.demo.layout, hand=video.demo.hand, human=False), rng)
    assert replay_home.success  # replay does work where the demonstration was made
    replay = ReplayPolicy(video).run(Tabletop(task, new, hand=video.demo.hand, human=False), rng)
    assert not replay.goal
    other = "left" if video.demo.hand == "right" else "right"
    for hand in (video.demo.hand, other):
        result = GraphPolicy(graph).run(Tabletop(task, new, hand=hand, human=False), rng)
        assert result.success and result.violations == 0 and result.primitives == len(task.steps)
    assert not ReplayPolicy(video).run(Tabletop(task, video.demo.layout, hand=other, human=False), rng).goal


def test_random_ties_expose_the_cross_object_waits():
    graph = build_precedence_graph([demonstrate(SALAD, s).quads for s in range(20)])
    assert not any(graph.has_edge(u, v) for u, v in SALAD.cross_object())
    policy = GraphPolicy(graph, config=GraphPolicyConfig(tie_break="random"))
    outcomes = [policy.run(salad_world(s), np.random.default_rng(s)) for s in range(8)]
    assert all(o.goal for o in outcomes)  # the salad gets made ...
    assert sum(o.violations for o in outcomes) > 0  # ... but sometimes dressed before all vegetables are in
    with pytest.raises(ValueError, match="tie_break must be one of"):
        GraphPolicy(graph, config=GraphPolicyConfig(tie_break="alphabetical"))
