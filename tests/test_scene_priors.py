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


def test_scene_priors_trains_by_chapter_3s_a2c_and_tests_in_rooms_it_never_saw():
    """The net sees a task's channels laid out over the graph's categories (`OnTables`): trained on one
    room, the same weights act in a room of another kind."""
    from vgpl_edu.agents.common import TrainConfig
    from vgpl_edu.agents.search import MultiSearchTask, SearchTask
    from vgpl_edu.evaluation import evaluate
    from vgpl_edu.world.generate import generate_house

    def task(seed, kind):
        room = generate_house(seed, preset="single_room", room_types=(kind,))
        probe = SearchTask(room, tuple(room.categories))
        return MultiSearchTask((SearchTask(room, tuple(probe.context.searchable[:3]), max_steps=30),))

    train_task, other = task(5000, "kitchen"), task(7000, "bedroom")
    graph = sp.corpus_graph(sp.CorpusConfig(rooms=40))
    nets, record = sp.train_scene_priors(train_task, TrainConfig(steps=320, num_envs=8, seed=0), graph,
                                         sp.category_embeddings(graph, dim=8))
    net = nets["net"]
    assert record["episodes"] >= 0 and net.embeddings.requires_grad is False
    tests = other.test_tasks(4, seed=0)
    env = other.env(len(tests))
    result = evaluate(sp.scene_priors_policy(other, net, seed=0), env, len(tests), seed=0, tasks=tests, progress=False)
    env.close()
    assert len(result.records) == 4 and all(r.steps <= 30 for r in result.records)
    # the layout: a task channel lands on its category's node, every other node is zero
    wrapped = sp.OnTables(net, other.tables.categories)
    seen = []
    net.register_forward_pre_hook(lambda _m, args: seen.append(args[0]))
    x = torch.rand(1, 4, len(other.tables.categories), 10, 10)
    wrapped(x, torch.zeros(1, 4, 10, 10), torch.zeros(1, len(graph.categories)))
    k = other.tables.categories[0]
    assert torch.equal(seen[0][0, :, graph.categories.index(k)], x[0, :, 0])
    assert seen[0].sum() == pytest.approx(float(x.sum()), rel=1e-5)
    with pytest.raises(ValueError, match="no node for"):
        sp.OnTables(net, ("dragon",))
