"""Chapter figures (under Agg) on tiny hand-made data: chapter 3's option trajectories and timeline,
chapter 4's segmentation examples, success bars and feature distances, and the package's names."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from vgpl_edu import plotting  # noqa: E402
from vgpl_edu.plotting import (plot_feature_distances, plot_option_trajectories, plot_option_trajectory,  # noqa: E402
                               plot_segdepth_examples, plot_success_bars, plot_who_acts)
from vgpl_edu.world.draw import colorize_semantic  # noqa: E402
from vgpl_edu.world.lattice import Lattice  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def lattice(multi_house):
    return Lattice(multi_house)


@pytest.fixture(scope="module")
def path(lattice):
    far = int(np.argmax(lattice.distances_from(0)))
    return lattice.shortest_path(0, [far])[0][:7]


def test_every_public_name_is_exported():
    names = {"plot_house", "plot_views", "plot_goal_poses", "plot_training_curves", "plot_search_curves",
             "plot_option_trajectory", "plot_option_trajectories", "plot_who_acts", "plot_segdepth_examples",
             "plot_success_bars", "plot_feature_distances", "plot_grg", "plot_grg_matrices", "plot_grid_episode",
             "plot_candidate_maps", "room_layout", "plot_object_relations", "plot_precedence_graph",
             "plot_localisation", "plot_route", "plot_word_attention", "plot_tradeoff", "animate_episode",
             "animation_html", "save_animation"}
    assert names <= set(plotting.__all__)
    assert all(callable(getattr(plotting, n)) for n in plotting.__all__)


# ---------------------------------------------------------------- chapter 3
def test_plot_option_trajectory_colours_each_option_once(multi_house, lattice, path):
    options = ["approach sofa"] * 3 + ["random"] * 2 + ["approach sofa"]
    fig, ax = plot_option_trajectory(multi_house, lattice, path, options, target="tv", title="HIEM")
    # three stretches (sofa, random, sofa again), the start and the end markers
    assert len(ax.lines) == 3
    np.testing.assert_allclose(ax.lines[0].get_xydata(), lattice.xy[path[:4]])
    assert ax.lines[0].get_color() == ax.lines[2].get_color() != ax.lines[1].get_color()
    labels = ax.get_legend_handles_labels()[1]
    assert labels == ["approach sofa", "random", "start", "end (6 steps)"]
    assert ax.get_title() == "HIEM"
    with pytest.raises(ValueError, match="one label per step"):
        plot_option_trajectory(multi_house, lattice, path, options[:-1])


def test_plot_option_trajectories_one_panel_per_method(multi_house, lattice, path):
    fig, axes = plot_option_trajectories(multi_house, lattice, {"DQN": (path, None), "HIEM": (path, ["a"] * 6)},
                                         target="tv")
    assert len(axes) == 2 and [ax.get_title() for ax in axes] == ["DQN: 6 steps", "HIEM: 6 steps"]
    assert axes[0].get_legend_handles_labels()[1][0] == "atomic actions"
    assert fig._suptitle.get_text().startswith("From one start to the tv")


def test_plot_who_acts_bands_and_option_ends():
    subgoals = ["sofa", "sofa", "tv", "tv", "tv"]
    actors = ["proxy", "proxy", "extrinsic", "random", "random"]
    fig, ax = plot_who_acts(subgoals, actors, ended=[False, True, False, False, True])
    assert len(ax.collections) == 2 + 3  # two sub-goal runs, three actor runs
    assert [line.get_xdata()[0] for line in ax.lines] == [2, 5]  # the option ends
    assert ax.get_xlim() == (0, 5)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["sub-goal: sofa", "sub-goal: tv", "acts: proxy", "acts: extrinsic", "acts: random"]


# ---------------------------------------------------------------- chapter 4
def test_plot_segdepth_examples_merges_the_background():
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 255, (2, 6, 8, 3), dtype=np.uint8)
    semantic = rng.integers(0, 8, (2, 6, 8))
    depth = rng.uniform(0.5, 4.0, (2, 6, 8))
    fig, axes = plot_segdepth_examples(rgb, semantic, depth, semantic.astype(np.uint8), depth * 0.9)
    assert axes.shape == (2, 5)
    assert [ax.get_title() for ax in axes[0]][:2] == ["RGB", "segmentation (true)"] and axes[1][0].get_title() == ""
    merged = colorize_semantic(np.where(semantic[0] <= 2, 0, semantic[0]).astype(np.uint8))
    np.testing.assert_array_equal(axes[0][1].images[0].get_array(), merged)
    assert axes[1][3].images[0].get_clim() == pytest.approx((0.0, depth[1].max()))  # the row's true depth scale


def test_plot_success_bars_groups_and_intervals():
    rows = [{"setting": "s1", "method": "a", "trained_1x": 0.5, "trained_1x_ci": [0.4, 0.7], "new_1x": 0.2},
            {"setting": "s1", "method": "b", "trained_1x": 0.8, "new_1x": None},
            {"setting": "s2", "method": "a", "trained_1x": 1.0}]
    fig, ax = plot_success_bars(rows, "s1", names={"a": "method a"}, ks=(1,))
    from matplotlib.container import BarContainer

    bars = [c for c in ax.containers if isinstance(c, BarContainer)]
    assert len(bars) == 2  # one bar group per row of setting s1
    assert [[bar.get_height() for bar in c.patches] for c in bars] == [[0.5, 0.2], [0.8, 0.0]]
    err = bars[0].errorbar.lines[2][0].get_segments()[0]  # the first bar's 95% interval
    np.testing.assert_allclose(err[:, 1], [0.4, 0.7])
    assert [t.get_text() for t in ax.get_xticklabels()] == ["1x, trained", "1x, new"]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["method a", "b"]
    assert ax.get_title() == "setting 1: success within k x the minimal steps"


def test_plot_feature_distances_mean_over_houses():
    houses = {"h0": {"distance_steps": [1, 2, 3], "depth": [0.1, 0.2, 0.3], "pixel": [0.4, None, 0.6]},
              "h1": {"distance_steps": [1, 2, 3], "depth": [0.3, 0.4, 0.5], "pixel": [0.6, 0.7, 0.8]}}
    fig, ax = plot_feature_distances(houses)
    assert len(ax.lines) == 2 * 3 + 1  # per feature two houses and the mean, and the 9-step line
    np.testing.assert_allclose(ax.lines[2].get_ydata(), [0.2, 0.3, 0.4])
    np.testing.assert_allclose(ax.lines[5].get_ydata(), [0.5, 0.7, 0.7])  # None left out of the mean
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["depth features (mean over 2 houses)",
                                                                    "pixel features (mean over 2 houses)"]


# ---------------------------------------------------------------- chapter 5 (the goal grid world)
@pytest.fixture(scope="module")
def grid_agent():
    import torch

    from vgpl_edu.agents.hrl_grg import HierarchicalAgent, HRLConfig
    from vgpl_edu.agents.nets import QNetwork

    torch.manual_seed(0)
    agent = HierarchicalAgent(HRLConfig(method="hrl-grg"), QNetwork(2, 4))
    agent.grg.record(0, {1: 1})
    agent.grg.record(1, {2: 2})
    return agent


def test_plot_grg_matrices_shows_the_weights_and_the_planned_relations(grid_agent):
    from vgpl_edu.agents.hrl_grg import RANDOM
    from vgpl_edu.plotting import plot_grg_matrices

    fig, axes = plot_grg_matrices(grid_agent.grg, random_node=RANDOM)
    w, c = (ax.images[0].get_array() for ax in axes)
    np.testing.assert_allclose(w, grid_agent.grg.weights())
    np.testing.assert_allclose(c, grid_agent.grg.relations())
    assert axes[0].get_xticklabels()[RANDOM].get_text() == "rand"
    _, given = plt.subplots(1, 2)
    assert plot_grg_matrices(grid_agent.grg, axes=given)[0] is given[0].figure


def test_plot_grid_episode_one_line_per_option_and_a_legend_entry_per_sub_goal():
    from vgpl_edu.agents.hrl_grg import RANDOM
    from vgpl_edu.plotting import plot_grid_episode
    from vgpl_edu.world.gridworld import load_maps

    episode = {"map": 0, "goal": 3, "start": (1, 1), "success": True, "steps": 5, "min_steps": 4,
               "cells": [(1, 1), (1, 2), (1, 3), (2, 3), (3, 3), (3, 4)],
               "options": [{"subgoal": 5, "first": 0, "last": 2}, {"subgoal": RANDOM, "first": 2, "last": 3},
                           {"subgoal": 5, "first": 3, "last": 4}, {"subgoal": 3, "first": 4, "last": 5}]}
    fig, ax = plot_grid_episode(load_maps()[0], episode)
    assert len(ax.lines) == 4 + 1  # the options and the start
    labels = ax.get_legend_handles_labels()[1]
    assert labels == ["sub-goal g5", "sub-goal random", "sub-goal g3 (designated goal)", "start"]
    assert ax.lines[3].get_color() == "red" and ax.lines[0].get_color() == ax.lines[2].get_color()
    np.testing.assert_allclose(ax.lines[0].get_xdata(), [0.92, 1.92, 2.92])  # the columns, offset apart from overlaps
    assert ax.get_title() == "map 0, goal g3: success in 5 steps (shortest 4)"


def test_plot_candidate_maps_one_panel_per_candidate_in_view(grid_agent):
    import gymnasium as gym

    import vgpl_edu  # noqa: F401 - registers the envs
    from vgpl_edu.plotting import plot_candidate_maps

    obs, info = gym.make("vgpl/GoalGrid-v0", maps="test").reset(seed=0)
    window = obs["window"]
    in_view = int(window[2:].any(axis=(1, 2)).sum())
    fig, axes = plot_candidate_maps(grid_agent, window, info["goal"])
    assert len(axes) == in_view + 2  # obstacles, each goal in view, the random sub-goal
    titles = [ax.get_title() for ax in axes]
    assert titles[0] == "obstacles" and titles[-1].startswith("random") and all("Q = " in t for t in titles[1:])
    assert all(not ax.get_xticks().size and not ax.get_yticks().size for ax in axes)
