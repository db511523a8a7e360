"""Section 6.2's low level looks: the object localiser, and the graph policy aiming where it sees."""
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import vgpl_edu.agents.graph_policy as graph_policy  # noqa: E402
from vgpl_edu.agents.graph_policy import GraphPolicy, GraphPolicyConfig  # noqa: E402
from vgpl_edu.demos import SALAD, STACKING, demonstrate  # noqa: E402
from vgpl_edu.demos.perception import locate_objects, table_point  # noqa: E402
from vgpl_edu.demos.primitives import destination, perform  # noqa: E402
from vgpl_edu.demos.tabletop import FRAME_SHAPE, Tabletop, random_layout  # noqa: E402
from vgpl_edu.graphs.precedence import build_precedence_graph  # noqa: E402
from vgpl_edu.plotting import plot_localisation  # noqa: E402

PIXEL = 0.005  # metres per pixel (200 px per metre)
PARK = (0.0, 0.1)  # the hand off the table, out of the camera's view


def world(task, seed, hand="right"):
    w = Tabletop(task, random_layout(task, np.random.default_rng(seed)), hand=hand, human=False)
    w.move_hand(w.base + PARK)
    return w


def names(w):
    return list(w.task.objects) + list(w.task.fixtures)


def errors(w, found):
    return {n: float(np.linalg.norm(xy - w.position(n))) for n, xy in found.items() if xy is not None}


def do(w, action, obj, after=None):
    contact = w.hand if w.held == obj else w.contact_point(obj)
    for _ in perform(w, action, contact, destination(w, after) if after else None):
        pass
    if w.held is None:
        w.move_hand(w.base + PARK)


def test_table_point_inverts_the_renderers_pixel_mapping():
    w = world(SALAD, 0)
    for p in [(0.0, 0.0), (0.6, 0.4), (1.2, 0.8), (0.123, 0.777)]:
        assert np.abs(table_point(*w._px(p)) - p).max() <= PIXEL / 2 + 1e-12


@pytest.mark.parametrize("task", [SALAD, STACKING], ids=["salad", "stacking"])
def test_localiser_finds_every_object_within_a_pixel_on_new_layouts(task):
    for seed in range(4):
        w = world(task, seed)
        found = locate_objects(w.render(4.0, np.random.default_rng(seed)), names(w))
        assert set(found) == set(names(w)) and all(xy is not None for xy in found.values())
        assert max(errors(w, found).values()) < PIXEL, (seed, errors(w, found))


def test_localiser_follows_the_salad_through_its_states():
    """Peeled and chopped produce shows its flesh (the cucumber's and the lettuce's are alike), and
    the bowl fills up; with where each object was last seen, every object is still found."""
    w = world(SALAD, 1)
    rng = np.random.default_rng(0)
    seen = locate_objects(w.render(4.0, rng), names(w))
    for action, obj, after in [("peel", "cucumber", None), ("cut", "lettuce", None), ("cut", "tomato", None),
                               ("place", "tomato", "in bowl"), ("add", "dressing", "in bowl")]:
        do(w, action, obj, after)
        found = locate_objects(w.render(4.0, rng), names(w), near=seen)
        err = errors(w, found)
        assert set(err) == set(names(w)), (action, obj, found)
        assert err[obj] < 2 * PIXEL, (action, obj, err)  # chopped: the pieces' blob, about a pixel off
        assert err["bowl"] < PIXEL, (action, obj, err)  # its rim, whatever is in it
        seen = found
    assert w.state["lettuce"] == "chopped" and w.state["cucumber"] == "peeled"
    assert max(err[o] for o in ("cucumber", "lettuce", "dressing")) < 2 * PIXEL


def test_absent_and_occluded_objects_are_reported_not_visible():
    w = world(STACKING, 0)
    w.bodies["lid"].position = (1.5, 0.4)  # off the table: out of the frame
    w.state["small box"] = "on big box"  # drawn above the ball, right over it
    w.bodies["small box"].position = w.bodies["ball"].position
    found = locate_objects(w.render(4.0, np.random.default_rng(0)), names(w))
    assert found["lid"] is None and found["ball"] is None
    assert max(errors(w, found).values()) < PIXEL  # the others are still found

    w = world(STACKING, 1)
    cup = w.position("cup")
    w.move_hand(cup + 0.1 * (cup - w.base) / np.linalg.norm(cup - w.base))  # the arm lies across the cup
    found = locate_objects(w.render(4.0, np.random.default_rng(0)), names(w))
    assert found["cup"] is None  # part of it may be hidden: its centre would be off
    w.move_hand(w.base + PARK)
    assert locate_objects(w.render(4.0, np.random.default_rng(0)), ["cup"])["cup"] is not None


def test_bad_input_is_named():
    frame = world(SALAD, 0).render()
    with pytest.raises(ValueError, match=r"frame must be a uint8 RGB .* shape \(160, 240, 3\); got \(160, 120, 3\)"):
        locate_objects(frame[:, :120], ["bowl"])
    with pytest.raises(ValueError, match="frame must be a uint8.*float32"):
        locate_objects(frame.astype(np.float32), ["bowl"])
    with pytest.raises(ValueError, match="frame must be.*got list"):
        locate_objects(frame.tolist(), ["bowl"])
    with pytest.raises(ValueError, match="unknown object 'spoon'; known: cucumber"):
        locate_objects(frame, ["bowl", "spoon"])
    with pytest.raises(ValueError, match="positions must be one of"):
        GraphPolicy(build_precedence_graph([demonstrate(SALAD, 0).quads]), config=GraphPolicyConfig(positions="camera"))
    with pytest.raises(ValueError, match="no position for 'bowl'"):
        destination(world(SALAD, 0), "in bowl", positions={"cucumber": (0.1, 0.1)})
    assert FRAME_SHAPE == frame.shape


@pytest.fixture(scope="module")
def graphs():
    return {t.name: build_precedence_graph([demonstrate(t, s).quads for s in range(10)]) for t in (SALAD, STACKING)}


@pytest.mark.parametrize("task", [SALAD, STACKING], ids=["salad", "stacking"])
def test_graph_policy_aiming_at_perceived_positions_does_the_task(task, graphs):
    """On the demonstrated table and hand (and on a new layout with the other hand), with the
    simulator's states: every aim is a localised position, a few millimetres off, never exact."""
    demo = demonstrate(task, 0)
    other = "left" if demo.hand == "right" else "right"
    tables = [(demo.layout, demo.hand), (random_layout(task, np.random.default_rng(5)), other)]
    for layout, hand in tables:
        perceived = GraphPolicy(graphs[task.name]).run(Tabletop(task, layout, hand=hand, human=False),
                                                       np.random.default_rng(0))
        assert perceived.success and perceived.primitives == len(task.steps)
        errors = [e for _, e in perceived.aims]
        assert len(errors) >= len(task.steps) and {o for o, _ in perceived.aims} == set(task.objects + task.fixtures)
        assert 0 < np.mean(errors) and max(errors) < 0.02
        truth = GraphPolicy(graphs[task.name], config=GraphPolicyConfig(positions="true")).run(
            Tabletop(task, layout, hand=hand, human=False), np.random.default_rng(0))
        assert truth.success and {e for _, e in truth.aims} == {0.0}


def test_controllers_aim_where_the_camera_puts_the_objects(graphs, monkeypatch):
    """A camera that sees everything 6 cm to the left: the perceived policy acts on empty table,
    the true-position ablation is not affected."""
    def shifted(frame, objects, near=None):
        found = locate_objects(frame, objects, near)
        return {o: None if xy is None else xy - (0.06, 0.0) for o, xy in found.items()}

    monkeypatch.setattr(graph_policy, "locate_objects", shifted)
    task = SALAD
    layout = random_layout(task, np.random.default_rng(5))
    perceived = GraphPolicy(graphs["salad"]).run(Tabletop(task, layout, human=False), np.random.default_rng(0))
    assert not perceived.goal and min(e for _, e in perceived.aims) > 0.05
    truth = GraphPolicy(graphs["salad"], config=GraphPolicyConfig(positions="true")).run(
        Tabletop(task, layout, human=False), np.random.default_rng(0))
    assert truth.success


def test_an_object_not_visible_keeps_its_last_perceived_position(graphs):
    w = world(STACKING, 1)
    policy = GraphPolicy(graphs["stacking"])
    rng = np.random.default_rng(0)
    seen = {}
    _, before = policy.look(w, rng, seen)
    cup = w.position("cup")
    w.move_hand(cup + 0.1 * (cup - w.base) / np.linalg.norm(cup - w.base))  # the arm across the cup
    _, now = policy.look(w, rng, seen)
    assert np.array_equal(now["cup"], before["cup"])  # remembered, not re-read from a half-hidden cup
    assert np.linalg.norm(now["cup"] - cup) < PIXEL
    assert set(now) == set(names(w))


def test_plot_localisation_marks_perceived_and_true_positions():
    w = world(SALAD, 2)
    frame = w.render(4.0, np.random.default_rng(0))
    found = locate_objects(frame, names(w))
    found["dressing"] = None
    fig, ax = plot_localisation(frame, found, {n: w.position(n) for n in names(w)})
    assert len(ax.collections) == 2 and "not visible: dressing" in ax.get_title()
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["true position (simulator)",
                                                                    "perceived (locate_objects)"]
    assert ax.get_xlabel() == "table x (m)"
    plt.close(fig)


def test_experiment_reports_the_localisation_error_beside_the_rows():
    from vgpl_edu.experiments.demo_graph import METHODS, localisation_error, tables

    assert "graph policy (true positions)" in METHODS
    aims = [("cup", 0.002), ("ball", 0.004), ("cup", 0.04), ("bowl", 0.05)]  # radii 0.035, 0.02, 0.11
    assert localisation_error(aims) == {"mean": 0.024, "max": 0.05, "aims": 4, "off_target": {"cup": 1}}
    assert localisation_error([]) == {"mean": None, "max": None, "aims": 0, "off_target": {}}
    row = {"part": "policy", "task": "salad", "scenario": "new layout", "SR": 1.0, "goal": 1.0, "violations": 0.0,
           "episodes": 2}
    result = {"rows": [{"part": "perception", "method": "perception", "task": "salad", "object": 1.0},
                       {"part": "graph", "method": "graph", "task": "salad", "against": "true order", "precision": 1.0,
                        "recall": 0.6, "edges": 5, "reference_edges": 8},
                       {**row, "method": "graph policy",
                        "localisation_error": localisation_error([("cup", 0.002), ("ball", 0.006)])},
                       {**row, "method": "graph policy (true positions)"}]}
    t = tables(result)
    assert t["localisation"].to_rows() == [{"task": "salad", "scenario": "new layout", "method": "graph policy",
                                            "mean_cm": 0.4, "max_cm": 0.6, "aims": 2, "off_target": 0}]
    result["rows"].pop(2)  # a result made before the controllers localised: no such table
    assert "localisation" not in tables(result)
