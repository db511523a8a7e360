"""Chapter 5.4.2's methods: which tables compare which, which are hierarchical, and the networks the
trainings and the probes share (DQN's and A2C's chapter 3 network over the catalog's channels, SCENE
PRIORS' relation graph and embeddings from an external corpus)."""
from __future__ import annotations

import functools

from ...agents import flat, scene_priors
from ...agents.search import MultiSearchTask
from ...world.catalog import CATEGORY_NAMES

METHODS_5_5 = ("Random", "SCENE PRIORS", "HRL-GRG")
METHODS_5_6 = ("Random", "DQN", "A2C", "HRL", "HRL-GRG")
HIERARCHICAL = {"HRL": "h-dqn", "HRL-GRG": "hrl-grg"}  # HRL: H-DQN with the actor-critic low level
EMBEDDINGS = {"dim": 16, "kind": "svd"}  # SCENE PRIORS' fixed category embeddings (the GloVe stand-in)


def flat_net(method: str, task: MultiSearchTask):
    """DQN's or A2C's chapter 3 network over the catalog's channels, on `task`'s tables."""
    net = flat.FlatNet(len(CATEGORY_NAMES), task.target_dim, value=method == "A2C", size=task.size)
    return scene_priors.OnTables(net, task.tables.categories, CATEGORY_NAMES)


def corpus_of(cfg: scene_priors.CorpusConfig):
    """SCENE PRIORS' relation graph and embeddings from an external corpus (never an experiment's room)."""
    graph = scene_priors.corpus_graph(cfg)
    return graph, scene_priors.category_embeddings(graph, EMBEDDINGS["dim"], EMBEDDINGS["kind"])


@functools.lru_cache(maxsize=1)
def corpus():
    """SCENE PRIORS' relation graph and embeddings, from the external corpus (`corpus_of` the default corpus)."""
    return corpus_of(scene_priors.CorpusConfig())
