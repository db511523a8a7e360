"""Figures for the notebooks, one module per chapter: top-down maps, first-person panels, training
curves, each chapter's figures and the episodes' animations.

Every figure function takes an optional matplotlib `ax` (or `axes`) and returns `(fig, ax)`, so a
figure can be composed from several calls; one figure per function. pyplot is imported inside
the functions: importing this package picks no backend.

- `houses`: the task's houses (chapter 1): `plot_house`, `plot_views`, `plot_goal_poses`
- `training_curves`: `plot_training_curves` (every chapter), `plot_live_curves` (every "Watch it learn" cell)
- `reward_from_vision` (chapter 2): `plot_search_curves`
- `hiem` (chapter 3): `plot_option_trajectory`, `plot_option_trajectories`, `plot_who_acts`
- `generalizable_approach` (chapter 4): `plot_segdepth_examples`, `plot_success_bars`,
  `plot_feature_distances`
- `goals_relational_graph` (chapter 5): `plot_grg`, `plot_grg_matrices`, `plot_grid_episode`,
  `plot_candidate_maps`, `room_layout`, `plot_object_relations`
- `human_priors` (chapter 6): `plot_route`, `plot_word_attention`, `plot_precedence_graph`,
  `plot_localisation`
- `optimality_vs_generalizability` (chapter 7): `plot_tradeoff`
- `animation`: `animate_episode`, `animation_html`, `save_animation`
- `common`: what they share (new or given axes, tick-less panels, missing values, intervals)
"""
from .animation import animate_episode, animation_html, save_animation
from .generalizable_approach import plot_feature_distances, plot_segdepth_examples, plot_success_bars
from .goals_relational_graph import (plot_candidate_maps, plot_grg, plot_grg_matrices, plot_grid_episode,
                                     plot_object_relations, room_layout)
from .hiem import plot_option_trajectories, plot_option_trajectory, plot_who_acts
from .houses import plot_goal_poses, plot_house, plot_views
from .human_priors import plot_localisation, plot_precedence_graph, plot_route, plot_word_attention
from .optimality_vs_generalizability import plot_tradeoff
from .reward_from_vision import plot_search_curves
from .training_curves import plot_live_curves, plot_training_curves

__all__ = [
    "plot_house", "plot_views", "plot_goal_poses",
    "plot_training_curves",
    "plot_live_curves",
    "plot_search_curves",
    "plot_option_trajectory", "plot_option_trajectories", "plot_who_acts",
    "plot_segdepth_examples", "plot_success_bars", "plot_feature_distances",
    "plot_grg", "plot_grg_matrices", "plot_grid_episode", "plot_candidate_maps", "room_layout",
    "plot_object_relations",
    "plot_route", "plot_word_attention", "plot_precedence_graph", "plot_localisation",
    "plot_tradeoff",
    "animate_episode", "animation_html", "save_animation",
]
