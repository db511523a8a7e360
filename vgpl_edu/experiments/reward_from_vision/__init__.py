"""Table 2.1 (and a stand-in for Table 2.2): rewards from visual understanding, chapter 2.

Scenes are single-room houses, two living rooms and two kitchens (the dissertation's
AI2-THOR scenes are kitchens and living rooms), each with four targets, and one multi-room
house. Four scenarios:

- 1obj-1scene: the first target of the first scene;
- 4obj-1scene: the four targets of the first scene, one model;
- 16obj-4scene: the 16 targets of the four scenes, one model with four scene-specific heads;
- 1obj-multiroom (ours, not the dissertation's): the armchair of a four-room house, where a
  random walk meets a goal in about 2 of 100 training episodes (1000 steps), so the claim
  "RF1 is too sparse to beat a random walk" is tested by the world, not by the detector.

Five methods: random walk; A2C with reward function 1 (+10 at the task's goal states, -0.01
elsewhere, as the dissertation defines it); with reward function 2 (k a_t every step); with
ours (k a_t when a_t beats the episode's record) at high and at low exploration (two entropy
weights). a_t is the detector's box area (the object recognition module's). The detector is
trained once per budget on rendered houses that include these scenes (as the dissertation
trained its detector on its scenes' images); its held-out scores (houses never rendered in
training; target images of instances never rendered in training) are in the JSON
("detector"). Success, and the end of a training episode, is the task's goal test (the
target's visible area at least the 5th largest over the house).

Training seeds (Table21Scale.train_seeds, `reproduce --seeds`): one policy per (method,
scenario, seed); a row has each metric's mean over the seeds, its 95% t interval over the
seeds (`SR_ci`, `AL_ci`; `utils.stats.interval`) and the per-seed values (`SR_seeds`,
`AL_seeds`), and the training curve (`curve`: the training episodes' success rate and AL
against environment steps, the mean over seeds and `SR_seeds`). The models are cached under
data/checkpoints/reward_from_vision/ and shipped under data/models/reward_from_vision/
(`reproduce table2.1 --ship`), each valid while its trainer family's probe computes what it did
(`family`; docs/ARCHITECTURE.md, Validity).

Ablation ("ablation" in the JSON): "RF1-detector", RF1 paid where the detector's box is at
least the goal size (the 5th largest true box, Sec. 2.3.2) instead of at the task's goal
states, in every scenario: whether a goal test from the detector is enough for RF1.

Test (Sec. 2.4.2): `episodes_per_target` episodes per target from random starts (the same
starts for every method and seed: episode i starts where the env seeded EVAL_SEED + i draws
it), an episode ends at a goal pose or after 5000 steps; AL = average length of the successful
episodes, SR = success rate. The smoke budget cuts the cap to 200 steps.

Table 2.2 stand-in ("1obj-1scene-shifted"): the 1obj-1scene models tested in the same scene
seen through a camera with a shifted palette and pixel noise (`vgpl_edu.world.sensor`),
never seen in training: view features, detector maps recomputed on the shifted views.

The package by concern: `tasks` (the scenes, scenarios, methods, `Table21Scale`, the scene tables and
the fixed test list), `probes` (the trainer families), `models` (the detector and the policies in the
model cache), `tables` (the table, its rows and claims), `playback` (episodes for the notebook) and
`watch` (the notebook's "Watch it learn": A2C with our reward trained live on a tiny room, `watch_it_learn`).
"""
from .models import (CHAPTER, DetectorScale, a2c_config, checkpoint_name, detector, detector_configs, policy,
                     policy_cache, policy_config, train_missing, train_policy)
from .playback import episode_records, shown_episode
from .probes import PROBE_SCENES, families, family, manifest_family, probe_house, train_detector, training_record
from .tables import (CLAIMS, TABLE_2_1, RowInputs, SearchRewardTable, detector_auc, detector_scores, format_claims,
                     interval, mean_curve, rf1_goals, row_compare, row_verdict, seed_row, sensor_claims, summary_table,
                     test_row)
from .tasks import (ABLATION, CURVE_POINTS, EVAL_SEED, HOUSES, METHODS, MULTIROOM, SCENARIOS, SCENES, SEEDS, SENSOR,
                    SHIFTED, SHIFTED_METHODS, TRAINED, Table21Scale, evaluate_method, scene_context, scene_tables,
                    summarize, test_tasks)
from .watch import WatchSize, watch_it_learn

__all__ = [
    "ABLATION", "CHAPTER", "CLAIMS", "CURVE_POINTS", "EVAL_SEED", "HOUSES", "METHODS", "MULTIROOM", "PROBE_SCENES",
    "SCENARIOS", "SCENES", "SEEDS", "SENSOR", "SHIFTED", "SHIFTED_METHODS", "TABLE_2_1", "TRAINED", "DetectorScale",
    "RowInputs", "SearchRewardTable", "Table21Scale", "a2c_config", "checkpoint_name", "detector", "detector_auc",
    "detector_configs", "detector_scores", "episode_records", "evaluate_method", "families", "family",
    "format_claims", "interval", "manifest_family", "mean_curve", "policy", "policy_cache", "policy_config",
    "probe_house", "rf1_goals", "row_compare", "row_verdict", "scene_context", "scene_tables", "seed_row",
    "sensor_claims",
    "shown_episode", "summarize", "summary_table", "test_row", "test_tasks", "train_detector", "train_missing",
    "train_policy", "training_record", "WatchSize", "watch_it_learn",
]
