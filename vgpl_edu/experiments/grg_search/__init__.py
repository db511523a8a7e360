"""Chapter 5.4.2: object search in single rooms (the AI2-THOR stand-in, Table 5.5) and in multi-room
houses (the House3D stand-in, Table 5.6), on chapter 3's search task, and what HRL-GRG's GRG learned
(Figure 5.6).

- `tasks`: the rooms and houses of each split, the seen and unseen goals, the settings' sizes and caps,
  the budgets' `RoomScale` and the cells' fixed test lists;
- `methods`: the tables' methods and the networks their trainings share;
- `probes`: the trainer families and their probes (docs/ARCHITECTURE.md, Validity);
- `models`: configs, cache names, training (`CHAPTER`'s cache), the flat baselines' budget, curriculum and
  sweep (`EQUAL_BUDGET`, `method_budget`, `SWEEP`), and a trained method on a test task;
- `tables`: Tables 5.5 and 5.6, their rows, claims, budgets and sweeps (`budget_text`, `sweep_text`);
- `figure`: Figure 5.6 and the random-walk check of Random's SR;
- `playback`: one test episode beside its baseline's, for notebook 04b's animation;
- `watch`: the "Watch it learn" cell's agent, HRL-GRG's high level and GRG trained now in a few rooms.
"""
from .figure import (FIG_5_6, STRONG, Figure56, compare_relations, random_walk_success, random_walk_table,
                     same_room_pairs, strong_edges, true_relations)
from .methods import HIERARCHICAL, METHODS_5_5, METHODS_5_6
from .models import CHAPTER, final_training_success, model_entry, model_name, policy_on
from .playback import cell_episode, grg_plans, option_name, playback_baseline, search_playback
from .probes import families, family, manifest_family
from .tables import TABLE_5_5, TABLE_5_6, GRGSearchTable, budget_text, sweep_text, test_cell
from .tasks import (ROOM_KINDS, SETTINGS, SPLITS, TEST_EPSILON, TEST_SEED, UNSEEN_HOUSE_GOALS, UNSEEN_PER_KIND,
                    RoomScale, goal_split, house_goal_split, house_seeds, house_task, kind_categories, limits,
                    multi_room_house, room_seeds, room_task, setting_task)
from .watch import WatchSize, watch_it_learn, watch_rooms

__all__ = [
    "CHAPTER", "FIG_5_6", "GRGSearchTable", "HIERARCHICAL", "METHODS_5_5", "METHODS_5_6", "ROOM_KINDS", "RoomScale",
    "SETTINGS", "SPLITS", "STRONG", "TABLE_5_5", "TABLE_5_6", "TEST_EPSILON", "TEST_SEED", "UNSEEN_HOUSE_GOALS",
    "UNSEEN_PER_KIND", "Figure56", "cell_episode", "compare_relations", "families", "family",
    "final_training_success", "goal_split", "grg_plans", "house_goal_split", "house_seeds", "house_task",
    "kind_categories", "limits", "manifest_family", "model_entry", "model_name", "multi_room_house", "option_name",
    "playback_baseline", "policy_on", "random_walk_success", "random_walk_table", "room_seeds", "room_task",
    "same_room_pairs", "search_playback", "setting_task", "strong_edges", "test_cell", "true_relations",
    "budget_text", "sweep_text",
    "WatchSize", "watch_it_learn", "watch_rooms",
]
