"""SCENE PRIORS (`vgpl_edu.agents.scene_priors`): the GCN layer by hand, the corpus graph built
without any experiment's houses, fixed embeddings, and the network's shapes and gradients."""
import numpy as np
import pytest
import torch

from vgpl_edu.agents import scene_priors as sp
from vgpl_edu.world.generate import RELATIONS


def test_normalized_adjacency_and_one_gcn_layer_by_hand():
    # a path 0 - 1 - 2: A + I has degrees 2, 3, 2
    a = np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]], dtype=np.float32)
    a_hat = sp.normalized_adjacency(a)
    d = np.array([2.0, 3.0, 2.0])
    expected = (a + np.eye(3)) / np.sqrt(d[:, None] * d[None, :])
    assert np.allclose(a_hat.numpy(), expected, atol=1e-6)
    assert np.allclose(a_hat.numpy(), a_hat.numpy().T)
    layer = sp.GCNLayer(a_hat, 2, 1)
    with torch.no_grad():
        layer.linear.weight.copy_(torch.tensor([[1.0, -1.0]]))
        layer.linear.bias.zero_()
    h = torch.tensor([[[1.0, 0.0], [0.0, 1.0], [2.0, 0.0]]])  # H W = [1, -1, 2]
    out = layer(h)[0, :, 0].detach().numpy()
    hw = np.array([1.0, -1.0, 2.0])
    assert np.allclose(out, expected @ hw, atol=1e-6)
    assert out[0] == pytest.approx(1 / 2 - 1 / np.sqrt(6))  # node 0: itself and node 1
    with pytest.raises(ValueError, match="square"):
        sp.normalized_adjacency(np.zeros((2, 3)))


def test_the_corpus_is_its_own_generator_and_never_an_experiments_house():
    cfg = sp.CorpusConfig(rooms=120)
    seeds = cfg.seeds()
    assert min(seeds) >= sp.CORPUS_SEED0 and len(seeds) == 120
    # the experiments' house seeds (chapters 3-5) are all far below the corpus's
    assert max(seeds) < sp.CORPUS_SEED0 + 100_000 and sp.CORPUS_SEED0 > 10_000
    assert cfg.relation_prob != 0.8  # not the experiments' relation strength
    graph = sp.corpus_graph(cfg)
    assert np.array_equal(graph.adjacency, graph.adjacency.T) and not np.diag(graph.adjacency).any()
    assert graph.counts.max() <= cfg.rooms and (graph.pairs <= np.minimum.outer(graph.counts, graph.counts)).all()
    true = {tuple(sorted((a, b))) for a, (b, _) in RELATIONS.items()}
    found = {tuple(sorted((a, b))) for a, b, _ in graph.edges()}
    assert found and len(found & true) >= len(found) / 2  # mostly the generator's relations...
    assert found != true  # ...but not all of them: a corpus, not the houses' own rules
    again = sp.corpus_graph(cfg)
    assert np.array_equal(again.pairs, graph.pairs)  # deterministic per seed
    other = sp.corpus_graph(sp.CorpusConfig(rooms=120, seed=1))
    assert not set(other.config.seeds()) & set(seeds)
    with pytest.raises(ValueError, match="relation_prob"):
        sp.CorpusConfig(relation_prob=1.5)


def test_noise_drops_and_adds_pairs():
    rooms = list(sp.corpus_rooms(sp.CorpusConfig(rooms=40)))
    clean = sp.cooccurrence(rooms, sp.CorpusConfig(rooms=40, noise=0.0))[1]
    noisy = sp.cooccurrence(rooms, sp.CorpusConfig(rooms=40, noise=0.5))[1]
    assert not np.array_equal(clean, noisy)
    assert ((noisy > 0) & (clean == 0)).any()  # spurious pairs


def test_embeddings_are_fixed_unit_vectors():
    graph = sp.corpus_graph(sp.CorpusConfig(rooms=80))
    for kind in ("svd", "random"):
        e = sp.category_embeddings(graph, 8, kind)
        assert e.shape == (len(graph.categories), 8) and np.allclose(np.linalg.norm(e, axis=1), 1.0, atol=1e-5)
        assert np.array_equal(e, sp.category_embeddings(graph, 8, kind))
    svd = sp.category_embeddings(graph, 8)
    k = {c: i for i, c in enumerate(graph.categories)}
    # a related pair (stove, microwave) is closer than an unrelated one (stove, bed)
    assert svd[k["stove"]] @ svd[k["microwave"]] > svd[k["stove"]] @ svd[k["bed"]]
    with pytest.raises(ValueError, match="kind"):
        sp.category_embeddings(graph, 8, "glove")
    with pytest.raises(ValueError, match="dim"):
        sp.category_embeddings(graph, 0)


def test_the_network_runs_and_learns_only_what_it_should():
    graph = sp.corpus_graph(sp.CorpusConfig(rooms=80))
    emb = sp.category_embeddings(graph, 8)
    K = len(graph.categories)
    net = sp.ScenePriorsNet(graph, emb, n_actions=6, history=4, size=10, hidden=16)
    semantic, depth, target = torch.rand(3, 4, K, 10, 10), torch.rand(3, 4, 10, 10), torch.eye(K)[:3]
    logits, value = net(semantic, depth, target)
    assert logits.shape == (3, 6) and value.shape == (3,)
    assert net.node_features(semantic).shape == (3, K, 9) and net.graph_scores(semantic).shape == (3, K)
    (logits.sum() + value.sum()).backward()
    assert all(layer.linear.weight.grad is not None for layer in net.gcn)
    assert "embeddings" not in dict(net.named_parameters()) and not net.embeddings.requires_grad
    with pytest.raises(ValueError, match="embeddings have"):
        sp.ScenePriorsNet(graph, emb[:3], 6)
