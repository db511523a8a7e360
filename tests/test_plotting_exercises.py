"""Figures (under Agg) and the homework checkers of notebook 00."""
from __future__ import annotations

import subprocess
import sys

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from vgpl_edu.evaluation import EpisodeRecord, spl  # noqa: E402
from vgpl_edu.exercises import check_goal_poses, check_spl  # noqa: E402
from vgpl_edu.plotting import (plot_goal_poses, plot_house, plot_search_curves, plot_training_curves,  # noqa: E402
                               plot_views)
from vgpl_edu.plotting.training_curves import moving_average  # noqa: E402
from vgpl_edu.world import CameraConfig, SEMANTIC_CLASSES, Scene, render  # noqa: E402
from vgpl_edu.world.lattice import Lattice, goal_poses  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def lattice(multi_house):
    return Lattice(multi_house)


@pytest.fixture(scope="module")
def frame(multi_house, lattice):
    return render(Scene.from_house(multi_house), CameraConfig(), lattice.xy[0, 0], lattice.xy[0, 1],
                  lattice.theta[0], 0.0)


def test_importing_plotting_picks_no_backend():
    code = "import sys, vgpl_edu.plotting; assert 'matplotlib.pyplot' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


# ---------------------------------------------------------------------------- plot_house
def test_plot_house_one_line_per_trajectory_with_legend(multi_house, lattice):
    dist = lattice.distances_from(0)
    far = int(np.argmax(dist))
    path, _ = lattice.shortest_path(0, [far])
    xy_path = lattice.xy[path[:5]]  # a trajectory given as (x, y) rows
    fig, ax = plot_house(multi_house, trajectories={"ids": path, "xy": xy_path}, goals=[far], pose=0,
                         lattice=lattice, highlight="tv")
    assert len(ax.lines) == 2
    np.testing.assert_allclose(ax.lines[0].get_xydata(), lattice.xy[path])
    np.testing.assert_allclose(ax.lines[1].get_xydata(), xy_path)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["lattice", "goal poses", f"ids ({len(path) - 1} steps)", "xy (4 steps)"]
    texts = {t.get_text() for t in ax.texts}
    assert "sofa" in texts and "living room" in texts
    assert ax.get_xlim() == pytest.approx((-0.1, multi_house.width + 0.1))


def test_plot_house_plain_and_on_given_axes(single_house):
    fig, axes = plt.subplots(1, 2)
    out_fig, out_ax = plot_house(single_house, ax=axes[1])
    assert out_fig is fig and out_ax is axes[1]
    assert len(out_ax.lines) == 0 and out_ax.get_legend() is None
    assert len(out_ax.images) == 1


def test_plot_house_pose_ids_need_a_lattice(multi_house):
    with pytest.raises(ValueError, match="lattice"):
        plot_house(multi_house, trajectories=[[0, 1, 2]])
    with pytest.raises(ValueError, match="legend"):
        plot_house(multi_house, legend="left")


# ---------------------------------------------------------------------------- plot_views
def test_plot_views_panels_legend_and_colorbar(frame):
    fig, axes = plot_views(frame)
    assert [ax.get_title() for ax in axes] == ["RGB", "semantic", "depth (m)"]
    assert len(fig.axes) == 4  # three panels and the depth colour bar
    present = [SEMANTIC_CLASSES[c] for c in np.unique(frame["semantic"])]
    assert [t.get_text() for t in axes[1].get_legend().get_texts()] == present


def test_plot_views_small_images_and_history_stacks(frame):
    obs = {"semantic10": np.stack([frame["semantic"][0, ::5, ::6][:10, :10]] * 4),  # (k, 10, 10) history
           "depth10": np.ones((10, 10), np.float32), "mask10": np.zeros((10, 10), np.float32),
           "target": np.zeros(28, np.float32)}
    fig, axes = plot_views(obs, titles={"mask10": "attention"})
    assert [ax.get_title() for ax in axes] == ["semantic 10x10", "depth 10x10 (m)", "attention"]
    assert axes[0].images[0].get_array().shape[:2] == (10, 10)


def test_plot_views_errors(frame):
    with pytest.raises(ValueError, match="no image"):
        plot_views({"target": np.zeros(3)})
    _, axes = plt.subplots(1, 2)
    with pytest.raises(ValueError, match="need as many axes"):
        plot_views(frame, axes=axes)


# ---------------------------------------------------------------------------- curves, goals
def test_plot_training_curves():
    runs = np.arange(30, dtype=float).reshape(3, 10)
    fig, ax = plot_training_curves({"a": [1, 2, 3, 4], "b": (np.array([0, 10, 20]), [3, 2, 1]), "seeds": runs},
                                   smooth=2, ylabel="SPL")
    assert len(ax.lines) == 3
    np.testing.assert_allclose(ax.lines[0].get_ydata(), [1, 1.5, 2.5, 3.5])
    np.testing.assert_allclose(ax.lines[1].get_xdata(), [0, 10, 20])
    assert len(ax.collections) == 1  # the min-max band of the runs
    assert ax.get_ylabel() == "SPL"
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["a", "b", "seeds (mean of 3)"]


def test_plot_search_curves():
    """Table 2.1's curves: one SR and one AL line per trained row of the scenario, a band over the seeds."""
    curve = {"steps": [10, 20, 30], "SR": [0.1, None, 0.5], "AL": [None, 40.0, 20.0],
             "SR_seeds": [[0.1, None, 0.4], [0.1, None, 0.6]]}
    result = {"rows": [{"method": "random walk", "scenario": "s"}, {"method": "ours-low", "scenario": "s", "curve": curve},
                       {"method": "RF1", "scenario": "other", "curve": curve}],
              "ablation": [{"method": "RF1-detector", "scenario": "s", "curve": curve}], "provenance": {"budget": "smoke"}}
    fig, axes = plot_search_curves(result, "s")
    assert [len(ax.lines) for ax in axes] == [2, 2]  # ours-low and the ablation, not the other scenario's RF1
    np.testing.assert_allclose(axes[0].lines[0].get_ydata(), [0.1, np.nan, 0.5])  # None: no episode ended there
    assert axes[0].lines[1].get_linestyle() == "--"  # the ablation dashed
    assert [t.get_text() for t in axes[0].get_legend().get_texts()] == ["ours-low (2 seeds)", "RF1-detector (2 seeds)"]
    with pytest.raises(ValueError, match="no training curves for scenario 'x'"):
        plot_search_curves(result, "x")
    plt.close("all")


def test_smooth_is_a_trailing_moving_average():
    np.testing.assert_allclose(moving_average(np.array([2.0, 4.0, 6.0, 8.0]), 3), [2, 3, 4, 6])
    np.testing.assert_allclose(moving_average(np.array([1.0, 5.0]), 1), [1, 5])


def test_plot_goal_poses(multi_house):
    from vgpl_edu.envs.context import WorldContext
    from vgpl_edu.world import MotionConfig

    ctx = WorldContext.get(multi_house, "nav6", MotionConfig(), CameraConfig())
    goals = ctx.goals("tv")[0]
    fig, axes = plot_goal_poses(multi_house, ctx.lattice, goals, target="tv", views=3)
    assert len(axes) == 1 + min(3, len(goals))
    assert len(axes[0].collections) >= 2  # lattice dots, goal markers (and their heading arrows)


# ---------------------------------------------------------------------------- check_spl
def library_spl(successes, shortest, taken):
    return spl([EpisodeRecord(episode=i, seed=0, target="", success=bool(s), steps=int(p), min_steps=int(l),
                              total_reward=0.0, discounted_reward=0.0)
                for i, (s, l, p) in enumerate(zip(successes, shortest, taken))])


def numpy_spl(successes, shortest, taken):
    return float(np.mean(successes * shortest / np.maximum(shortest, taken)))


def spl_without_max(successes, shortest, taken):
    return float(np.mean(successes * shortest / taken))


def spl_over_successes(successes, shortest, taken):
    return float(np.mean((shortest / np.maximum(shortest, taken))[successes])) if successes.any() else 0.0


def not_implemented(*args, **kwargs):
    raise NotImplementedError


@pytest.mark.parametrize("fn", [library_spl, numpy_spl])
def test_check_spl_accepts_correct(fn, capsys):
    assert check_spl(fn) is True
    assert capsys.readouterr().out.startswith("correct")


@pytest.mark.parametrize("fn", [spl_without_max, spl_over_successes, lambda s, l, p: "0.5", lambda s, l, p: 1 / 0])
def test_check_spl_rejects_wrong_without_raising(fn, capsys):
    assert check_spl(fn) is False
    assert "wrong on case" in capsys.readouterr().out


def test_check_spl_reports_expected_and_got(capsys):
    assert check_spl(spl_without_max) is False
    out = capsys.readouterr().out
    assert "expected 0.750000, got 1.083333" in out


def test_checkers_handle_not_implemented(capsys):
    assert check_spl(not_implemented) is False
    assert check_goal_poses(not_implemented, house_seed=None) is False
    out = capsys.readouterr().out
    assert out.count("not implemented yet") == 2


def test_checkers_need_a_callable():
    with pytest.raises(TypeError, match="expects a function"):
        check_spl(0.5)
    with pytest.raises(TypeError, match="expects a function"):
        check_goal_poses([1, 2, 3])


# ---------------------------------------------------------------------------- check_goal_poses
def goal_poses_loop(areas, k=5):
    ranked = sorted(areas, reverse=True)
    threshold = ranked[min(k, len(ranked)) - 1] if len(ranked) else 0
    return [i for i, a in enumerate(areas) if a > 0 and a >= threshold]


def top_k(areas, k=5):
    return np.argsort(areas)[::-1][:k]


def without_zero_rule(areas, k=5):
    return np.flatnonzero(areas >= np.sort(areas)[::-1][min(k, len(areas)) - 1])


def test_check_goal_poses_accepts_correct(capsys):
    assert check_goal_poses(goal_poses) is True  # includes house 0's areas
    assert check_goal_poses(goal_poses_loop, house_seed=None) is True
    assert capsys.readouterr().out.count("correct") == 2


@pytest.mark.parametrize("fn", [top_k, without_zero_rule, lambda areas, k=5: None])
def test_check_goal_poses_rejects_wrong(fn, capsys):
    assert check_goal_poses(fn, house_seed=None) is False
    assert "wrong on case" in capsys.readouterr().out
