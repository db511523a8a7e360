"""Tables 5.1, 5.3 and 5.4: the goal grid world of section 5.4.1.

Every learned method trains once per training seed (the dissertation's 1, 5, 13, 45, 99 at
`paper`) on the 100 training maps with the 12 training goals, and is tested on the 20 unseen
maps: fixed tasks (map, goal, start) per split (seen goals, unseen goals, all goals), the same
for every method and seed. A row's SR, SPL, AS and MS are means over the training seeds, with a
95% t interval over the seeds (`SR_ci`, ...) and the per-seed values (`SR_seeds`, ...);
Oracle and Random, which do not train, are run with the same seeds for their random streams.
Trained models live in the chapter's model cache (`CHAPTER`, `experiments.base.Chapter`) under
`data/checkpoints/goalgrid/<budget>/`, keyed by their config (with the low level's, for the
models built on it) and valid while their trainer family computes what it did
(docs/ARCHITECTURE.md, Validity), so the three tables share the pre-trained low level, DQN and
HRL-GRG. The `lesson` and `paper` models are shipped in `data/models/goalgrid/<budget>/` and used
first where they match (`reproduce --models auto | shipped | train`).

By concern: `tasks` (the budget's sizes, the method names, the fixed test tasks), `probes` (the
trainings as the cache stores them and their trainer families), `models` (configs, cache keys,
the cache), `tables` (the tests, rows, claims and the three tables), `playback` (episodes to
watch, the trainers' speed), `watch` (the "Watch it learn" cell's DQN, trained now).
"""
from .models import (cache_key, checkpoint_name, flat_config, flat_dqn, flat_dqn_entry, hierarchical,
                     hierarchical_config, hierarchical_entry, low_level, low_level_config, low_level_entry, model_entry,
                     model_keys, train_missing, train_model, training_seconds)
from .playback import flat_episode, flat_steps, pick_episode, trace_spl, trace_steps, training_throughput
from .probes import PROBE_LOW, families, family, manifest_family
from .tables import (CHANCE_CHAIN_FRACTION, TABLE_5_1, TABLE_5_3, TABLE_5_4, TABLES, GridTable, above, chain_fraction,
                     claims, evaluate_method, evaluate_methods, failed_min_steps, method_rows, option_outcomes,
                     seed_results, table_5_1_claims, table_5_3_claims, table_5_4_claims)
from .tasks import (CHAPTER, METHOD_KEYS, METHOD_NAMES, METRICS, OPTION_KEYS, SEEDS, SPLITS, TEST_EPSILON, GridScale,
                    first_seed, test_tasks)
from .watch import WatchSize, watch_it_learn

__all__ = [
    "CHAPTER", "GridScale", "SEEDS", "SPLITS", "METHOD_NAMES", "METHOD_KEYS", "METRICS", "OPTION_KEYS", "TEST_EPSILON",
    "first_seed", "test_tasks",
    "PROBE_LOW", "family", "families", "manifest_family",
    "low_level_config", "flat_config", "hierarchical_config", "checkpoint_name", "cache_key", "low_level_entry",
    "low_level", "flat_dqn_entry", "flat_dqn", "hierarchical_entry", "hierarchical", "model_entry", "model_keys",
    "train_model", "train_missing", "training_seconds",
    "evaluate_method", "option_outcomes", "failed_min_steps", "seed_results", "method_rows", "evaluate_methods",
    "chain_fraction", "CHANCE_CHAIN_FRACTION", "above", "table_5_1_claims", "table_5_3_claims", "table_5_4_claims",
    "GridTable", "TABLE_5_1", "TABLE_5_3", "TABLE_5_4", "TABLES", "claims",
    "trace_steps", "trace_spl", "pick_episode", "flat_episode", "flat_steps", "training_throughput",
    "WatchSize", "watch_it_learn",
]
