"""Tables 3.1 and 3.2: object search with HIEM, its ablations and the baselines (chapter 3).

Table 3.1: one relational house (a generated living room whose placement follows real-world
relations: the sofa faces the tv, so the low tv hides behind it from the room's far side), its 6
searchable targets, random starts, a 500-step cap and at most 25 low-level steps per option
(section 3.4.2). Every learned method trains once per training seed; all are tested on the same
fixed list of (target, start) pairs (`SearchTask.test_tasks`), epsilon 0.05 for the value-based
choices, A2C and OC sampling their policies. A row's SR, AS, MS, SPL and AR (gamma 0.99, Eq. 3.7)
are means over the training seeds with 95% t intervals over the seeds (`SR_ci`, ...;
`utils.stats.interval`) and the per-seed values (`SR_seeds`, ...); the claims compare the per-seed
values (`utils.stats.compare`). Oracle and Random do not train; they run with the seeds as their random
streams.

Three more rows of Table 3.1, `DQN-predicted`, `H-DQN-predicted` and `HIEM-predicted`, train and test
the same agents on chapter 4's predicted segmentation and depth (`SearchTask.images`), as the
dissertation feeds them; the rows without the suffix see the camera's ground truth. The env's
rewards and goal tests, and the intrinsic reward's goal poses, stay the true scene's.

Table 3.2: the average SPL of Random, A2C, DQN, OC, H-DQN and HIEM over 4 other generated
living rooms, each method trained anew in each house.

Each HIEM variant and H-DQN acts with the proxy low level of its training seed, pre-trained once
per (house, seed) and frozen (`agents.hiem_proxy.train_proxy`). Models live in the model cache under
`data/checkpoints/hiem/<budget>/`, keyed by their config and valid while their trainer family
computes the same thing (`family`: one per method, the proxies and the `-predicted` rows apart;
docs/ARCHITECTURE.md, Validity); the `lesson` and `paper` models are shipped in
`data/models/hiem/<budget>/`.

The package by concern: `tasks` (the houses, methods, search tasks and `SearchScale`), `probes` (the
trainer families), `models` (configs, cache keys, training), `tables` (the tables and their claims),
`playback` (Figure 3.3's episodes and the test list's option use, for the notebook) and `watch` (the
notebook's "Watch it learn": HIEM trained now on a small task, `watch_it_learn`).
"""
from .models import (CHAPTER, hiem_config, mean_train_seconds, model_entry, model_key, test_policy, train_config,
                     train_missing, train_model, trained_proxy)
from .playback import (COLLAPSED_SHARE, OptionUse, RunOverTests, episode_records, figure_3_3, learning_curves,
                       option_labels, test_list_runs)
from .probes import FAMILY_KEYS, families, family, manifest_family, train_method
from .tables import (INTRINSIC, NO_INTRINSIC, TABLE_3_1, TABLE_3_2, SearchTable, above, table_3_1_claims,
                     table_3_2_claims, test_method, test_summary)
from .tasks import (HOUSE_3_1, HOUSES_3_2, LEARNED, METHODS_3_1, METHODS_3_2, METHODS_PREDICTED, METRICS, PREDICTED,
                    SEGMENTER_BUDGET, TEST_EPSILON, TEST_SEED, VARIANT_OF, SearchScale, house, house_task, is_learned,
                    proxies, proxy_of, search_task, split, uses_proxy)
from .watch import WATCH_HOUSE, WatchSize, watch_it_learn, watch_task

__all__ = [
    "CHAPTER", "FAMILY_KEYS", "HOUSE_3_1", "HOUSES_3_2", "INTRINSIC", "LEARNED", "METHODS_3_1", "METHODS_3_2",
    "METHODS_PREDICTED", "METRICS", "NO_INTRINSIC", "PREDICTED", "SEGMENTER_BUDGET", "TABLE_3_1", "TABLE_3_2",
    "TEST_EPSILON", "TEST_SEED", "VARIANT_OF", "SearchScale", "SearchTable", "above", "episode_records", "families",
    "family", "figure_3_3", "hiem_config", "house", "house_task", "is_learned", "learning_curves", "manifest_family",
    "mean_train_seconds", "model_entry", "model_key", "proxies", "proxy_of", "search_task", "split",
    "table_3_1_claims", "table_3_2_claims", "test_method", "test_policy", "test_summary", "train_config",
    "train_method", "train_missing", "train_model", "trained_proxy", "uses_proxy", "WATCH_HOUSE", "WatchSize",
    "watch_it_learn", "watch_task", "COLLAPSED_SHARE", "OptionUse", "RunOverTests", "option_labels", "test_list_runs",
]
