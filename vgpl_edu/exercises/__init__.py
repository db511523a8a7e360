"""Homework checkers used by the notebooks: each `check_*` runs a student's function on
hand-made and random cases against the library, prints what it found and returns True/False."""
from .approach import check_attention_state, check_segdepth_loss
from .grg import check_option_target, check_planner, check_posterior_weight
from .grg_search import check_gcn_layer
from .hiem import check_alpha_schedule, check_extrinsic_target, check_termination_loss
from .human_priors import check_edge_rule, check_ready_nodes
from .vln import check_subgoal_attention
from .reward_from_vision import check_detection_loss, check_incremental_reward, check_n_step_returns
from .tradeoff import check_spearman
from .world_tour import check_goal_poses, check_spl

__all__ = ["check_alpha_schedule", "check_attention_state", "check_segdepth_loss", "check_detection_loss", "check_edge_rule", "check_extrinsic_target", "check_gcn_layer",
           "check_goal_poses", "check_incremental_reward",
           "check_n_step_returns", "check_option_target", "check_planner", "check_posterior_weight",
           "check_ready_nodes", "check_spearman", "check_spl", "check_subgoal_attention", "check_termination_loss"]
