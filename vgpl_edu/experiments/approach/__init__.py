"""Chapter 4: Tables 4.1-4.4 and Figures 4.6 and 4.8, the generalizable approach policy.

The world (the House3D stand-in): generated 4-room houses (`generate_house(seed)`), every
category of a house a single instance (section 4.4.1 keeps only such targets).

- The segmentation + depth network (`vgpl_edu.vision.segdepth`) trains on the views of 20 houses
  (seeds 100-119) and is scored on 4 held-out houses (120-123); no policy house is among them, so
  the policies' predicted inputs are the network's on houses it never saw.
- Setting 1 (s1): train on 6 targets of house 0, test on those and on 5 other targets of the house.
- Setting 2 (s2): train on 6 targets in each of houses 1-4, test there and on 6 targets in each
  of the unseen houses 5-8.
- Every test: 100 fixed starts per (house, target) where the target is in view (drawn with
  `TEST_SEED`), a 1000-step cap, the same list for every method; success within 1x, 3x and 5x
  the minimal steps, and the average steps of the successes.

Methods (section 4.4.3): a) random; b) Ye et al. 2018 (pixel features + binary attention mask)
with the true ("b-gt") and the predicted ("b-pred") mask; c) true segmentation and depth; d) true
segmentation and predicted depth; e) predicted segmentation and depth. Table 4.3 blocks b-pred's
target channel ("b-pred-blocked"). Each learned method trains once per training seed per setting;
rows are means over the seeds with 95% t intervals over the seeds and the per-seed values; claims
compare the per-seed values (`utils.stats.compare`), and one against a learned method is gated on
that method's success being above a) random's.

Table 4.4's stand-in (the Active Vision Dataset is real images): method e)'s models tested, without
retraining, in the same houses seen through a different camera (`SensorShift`'s palette and noise,
plus a stripe texture over the image), and with 0.3 m moves (the AVD's 30 cm; its 30 degree turns
break the pose lattice, whose positions stay on a grid only with 90 degree turns).

Figure 4.8: for pairs of poses with the same heading, the L1 distance between normalised depth
features and between the pixel trunk's features, against their Manhattan distance in steps.

Trained models live in the chapter's model cache (`CHAPTER`, `experiments.base.Chapter`) under
`data/checkpoints/approach/<budget>/`, the shipped `paper` ones in `data/models/approach/paper/`.
By concern: `tasks` (the methods, the budget's sizes, the houses, settings, camera domains and
fixed test lists), `models` (the segmentation network, with its trainer family, and chapter 2's
pixel trunk), `views` (what a method sees at every pose, kept on disk, and its tables), `probes`
(the policies' trainer families), `policies` (the approach policies' configs, cache and training),
`testing` (the tests and Figure 4.8's distances), `tables` (rows, claims, the report and the
tables), `playback` (a test episode to watch), `watch` (notebook 03's "Watch it learn": GAPLE trained
now on one room).
"""
from .models import (PROBE_SEGDEPTH, SMOKE_NET, catalog_features, embed, model_id, pixel_trunk, segdepth_config,
                     segdepth_entry, segdepth_family, segdepth_key, segdepth_net, segdepth_scores, target_features,
                     probe_predictions, train_probe_segdepth, train_segdepth_model, weights_id)
from .playback import PREDICTED_VIEWS, episode_steps, shown_test
from .policies import approach_config, cache_key, model_entry, train_missing, train_model, trained_net
from .probes import PROBE_POLICY, PROBE_TARGETS, PROBE_TRUNK, families, family, manifest_family, train_probe_trunk
from .tables import (DISSERTATION_4_1, DISSERTATION_4_2, DISSERTATION_4_3, DISSERTATION_4_4, FIG_4_6, FIG_4_8,
                     TABLE_4_1, TABLE_4_2, TABLE_4_3, TABLE_4_4, TABLES, ApproachTable, BlockedTable, DistanceFigure,
                     DropTable, ShiftTable, approach_rows, blocked_claims, distance_claim, drop_claims, format_result,
                     result_episodes, shift_claims, shift_rows, test_episodes)
from .tasks import (BLOCKED, CHAPTER, CONDITIONS, DOMAINS, KS, LEARNED, METHOD_CONFIG, METHOD_NAMES, METHODS, MOTION,
                    PROBE_HOUSE, S1_HOUSE, S2_NEW, S2_TRAIN, SEG_HELD_OUT, SEG_TRAIN_HOUSES, SETTINGS, SHIFT,
                    TEST_SEED, ApproachScale, domain_of, fresh_context, house_context, house_targets, probe_context,
                    setting_tasks, test_tasks, textured)
from .testing import feature_distances, growth, metrics, run_tests, test_method
from .views import build_tables, cached_views, house_views, pixel_features, predicted_views, tables_for
from .watch import NEW_TARGETS, WATCH_METHOD, WATCH_TARGETS, WatchSize, watch_it_learn, watch_room, watch_tests

__all__ = [
    "CHAPTER", "ApproachScale", "METHODS", "LEARNED", "BLOCKED", "METHOD_CONFIG", "METHOD_NAMES", "SETTINGS",
    "CONDITIONS", "KS", "DOMAINS", "SHIFT", "MOTION", "TEST_SEED", "S1_HOUSE", "S2_TRAIN", "S2_NEW", "SEG_TRAIN_HOUSES",
    "SEG_HELD_OUT", "PROBE_HOUSE", "house_context", "fresh_context", "house_targets", "probe_context", "setting_tasks",
    "test_tasks", "textured", "domain_of",
    "SMOKE_NET", "segdepth_config", "train_segdepth_model", "segdepth_entry", "segdepth_net", "segdepth_key",
    "segdepth_scores", "PROBE_SEGDEPTH", "train_probe_segdepth", "probe_predictions", "segdepth_family", "model_id",
    "weights_id",
    "pixel_trunk", "embed", "catalog_features", "target_features",
    "cached_views", "predicted_views", "pixel_features", "house_views", "tables_for", "build_tables",
    "PROBE_TARGETS", "PROBE_TRUNK", "PROBE_POLICY", "train_probe_trunk", "family", "families", "manifest_family",
    "approach_config", "cache_key", "model_entry", "trained_net", "train_model", "train_missing",
    "metrics", "test_method", "run_tests", "feature_distances", "growth",
    "approach_rows", "shift_rows", "test_episodes", "result_episodes", "drop_claims", "blocked_claims", "shift_claims",
    "distance_claim", "format_result",
    "DISSERTATION_4_1", "DISSERTATION_4_2", "DISSERTATION_4_3", "DISSERTATION_4_4", "ApproachTable", "DropTable",
    "BlockedTable", "ShiftTable", "DistanceFigure", "TABLE_4_1", "TABLE_4_2", "TABLE_4_3", "TABLE_4_4", "FIG_4_6",
    "FIG_4_8", "TABLES",
    "PREDICTED_VIEWS", "shown_test", "episode_steps",
    "WatchSize", "WATCH_METHOD", "WATCH_TARGETS", "NEW_TARGETS", "watch_room", "watch_tests", "watch_it_learn",
]
