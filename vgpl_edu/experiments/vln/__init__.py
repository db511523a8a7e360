"""Section 6.1, Table 6.1: instruction following in seen and unseen houses, over training seeds.

`python -m vgpl_edu reproduce table6.1 [--seeds 1 5 ...]` (`TABLE_6_1`) trains, once per training seed, the
EnvDrop-style follower, the hierarchical model and the hierarchical model without section 6.1's
extra low-level data (`vgpl_edu.agents.vln`), on the training routes of `data/vln/<budget>/`
(`python -m vgpl_edu vln-data`), and tests each on every (route, instruction) of val seen (new
routes in the training houses) and val unseen (houses never trained in): SR, SPL, navigation
error (metres) and oracle SR, R2R's metrics (`vgpl_edu.envs.vln_batch.VLNBatch.metrics`). Two rows that
learn nothing frame them: the shortest path (the expert the agents imitate: SR 1) and a random
walk of the training routes' mean length (the floor).

The dissertation reports no numbers for section 6.1; it expects the hierarchical model to be
"more robust", which we test as: it drops less from seen to unseen houses than the follower
(`VLNTable.claims`).

The package by concern: `models` (the methods, the data's and the training's sizes per budget, the agents'
configs, the training, the trainer families and the model cache), `tables` (the fixed test list, the two
baselines and Table 6.1 with its claims), `playback` (a recorded episode step by step and the route to watch
two agents on, for the notebook) and `watch` (the notebook's "Watch it learn": the follower trained now in one
small house, `watch_it_learn`).
"""
from .models import (CHAPTER, LEARNED, METHODS, METRICS, PROBE_DATA, PROBE_TRAIN, RATES, SPLITS, TEST_SEED, VLNScale,
                     VLNTrainScale, _sampler, agent_config, data_fingerprint, episode_batch, episodes, families, family,
                     manifest_family, method_id, model_config, model_entry, model_name, train_agent, train_missing,
                     trained_agent)
from .playback import ATTENTION_MARGIN, attended_words, attention_shifts, contrast_route, playback_records
from .tables import TABLE_6_1, VLNTable, random_walk_hops, run_baseline, test_batch, test_method
from .watch import WATCH_HELD_OUT, WATCH_HOUSE, WATCH_SEED, WatchSize, watch_it_learn, watch_routes

__all__ = [
    "ATTENTION_MARGIN", "CHAPTER", "LEARNED", "METHODS", "METRICS", "PROBE_DATA", "PROBE_TRAIN", "RATES", "SPLITS",
    "TABLE_6_1", "TEST_SEED", "VLNScale", "VLNTable", "VLNTrainScale", "WATCH_HELD_OUT", "WATCH_HOUSE", "WATCH_SEED",
    "WatchSize", "agent_config", "attended_words", "attention_shifts", "contrast_route", "data_fingerprint",
    "episode_batch", "episodes", "families", "family", "manifest_family", "method_id", "model_config", "model_entry",
    "model_name", "playback_records", "random_walk_hops", "run_baseline", "test_batch", "test_method", "train_agent",
    "train_missing", "trained_agent", "watch_it_learn", "watch_routes",
]
