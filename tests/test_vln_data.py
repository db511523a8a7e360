"""Section 6.1's data: the navigation graph, panoramas, the grammar, the splits and the batched episodes."""
from __future__ import annotations

import json
import math

import networkx as nx
import numpy as np
import pytest

from vgpl_edu.envs import vln, vln_data
from vgpl_edu.envs.vln import (FEATURE_DIM, MAX_CANDIDATES, NUM_VIEWS, SUCCESS_RADIUS, nav_graph, orientation, panorama,
                               view_features)
from vgpl_edu.envs.vln_batch import VLNBatch
from vgpl_edu.envs.vln_data import (SPLITS, build_dataset, build_object_routes, load_dataset, load_object_routes,
                                    load_vocab, split_houses)
from vgpl_edu.envs.vln_routes import Route, sample_routes
from vgpl_edu.experiments.vln import VLNScale
from vgpl_edu.language import OBJECT_NAMES, ROOM_NAMES, SPECIALS, Vocabulary, instruction_for, tokenize
from vgpl_edu.world.camera import CameraConfig, Scene, category_areas, render
from vgpl_edu.world.catalog import CATEGORY_NAMES, NUM_CLASSES

HOUSES = (9000, 9001, 9500)  # the smoke budget's houses: two training, one unseen


@pytest.fixture(scope="module")
def smoke():
    return build_dataset(VLNScale.at("smoke"))


@pytest.fixture(scope="module")
def objects():
    return build_object_routes(VLNScale.at("smoke"))


@pytest.fixture(scope="module")
def vocab(smoke, objects):
    return vln_data.build_vocab(smoke, objects)


def mentions(text: str) -> tuple[set[str], set[str]]:
    """(categories, room types) an instruction names: the longest name at each place, objects first
    (so "kitchen sink" is an object, not the kitchen)."""
    names = [(tuple(tokenize(n)), ("object", c)) for c, ns in OBJECT_NAMES.items() for n in ns]
    names += [(tuple(tokenize(n)), ("room", r)) for r, ns in ROOM_NAMES.items() for n in ns]
    names.sort(key=lambda x: -len(x[0]))
    tokens, found, i = tokenize(text), (set(), set()), 0
    while i < len(tokens):
        for words, (kind, key) in names:
            if tuple(tokens[i:i + len(words)]) == words:
                found[kind == "room"].add(key)
                i += len(words)
                break
        else:
            i += 1
    return found


# ---------------------------------------------------------------------------- the navigation graph
@pytest.mark.parametrize("seed", HOUSES)
def test_distances_are_networkx_shortest_paths_on_the_edges(seed):
    g = nav_graph(seed)
    G = nx.Graph()
    for a, nbrs in enumerate(g.neighbors):
        for b in nbrs:
            G.add_edge(a, int(b), weight=float(np.linalg.norm(g.xy[a] - g.xy[b])))
    lengths = dict(nx.all_pairs_dijkstra_path_length(G))
    expected = np.array([[lengths[a][b] for b in range(len(g))] for a in range(len(g))])
    np.testing.assert_allclose(g.distances, expected, atol=1e-9)
    assert nx.is_connected(G) and G.number_of_nodes() == len(g) > 40  # the largest component only
    edge = np.array([d["weight"] for *_, d in G.edges(data=True)])
    assert np.all(np.isclose(edge, 0.8) | np.isclose(edge, 0.8 * math.sqrt(2)))  # 8-neighbours on the 0.8 m grid
    for a, b in [(0, len(g) - 1), (3, len(g) // 2)]:
        path = g.shortest_path(a, b)
        assert g.is_path(path) and len(path) - 1 == g.hops[a, b]
        assert sum(g.distances[u, v] for u, v in zip(path, path[1:])) == pytest.approx(g.distances[a, b])
    assert set(g.room) <= set(ROOM_NAMES) and len(set(g.room)) == 4  # every room of the house is reachable


def test_heading_is_the_move_direction():
    g = nav_graph(HOUSES[0])
    a = 0
    for b in g.neighbors[a]:
        d = g.xy[b] - g.xy[a]
        assert g.heading(a, int(b)) == pytest.approx(math.atan2(d[1], d[0]))


# ---------------------------------------------------------------------------- panoramas (Eq. 6.1)
def test_orientation_by_hand():
    np.testing.assert_allclose(orientation(0.0, 0.0), [1, 0, 1, 0])
    np.testing.assert_allclose(orientation(math.pi / 2, math.pi / 6), [0, 1, math.sqrt(3) / 2, 0.5], atol=1e-7)
    assert orientation(np.zeros((2, 3)), 0.0).shape == (2, 3, 4)


def test_view_features_are_class_shares_and_a_depth_histogram():
    sem = np.zeros((1, 4, 4), dtype=np.uint8)
    sem[0, :2] = 2  # half wall
    sem[0, 3, :] = CATEGORY_NAMES.index("sofa") + 3
    depth = np.full((1, 4, 4), 0.2, dtype=np.float32)
    depth[0, 2:] = 7.0
    f = view_features(sem, depth)
    assert f.shape == (1, FEATURE_DIM) and FEATURE_DIM == NUM_CLASSES + 8
    assert f[0, 2] == 0.5 and f[0, 0] == 0.25 and f[0, CATEGORY_NAMES.index("sofa") + 3] == 0.25
    np.testing.assert_allclose(f[0, NUM_CLASSES:], [0.5, 0, 0, 0, 0, 0, 0, 0.5])


def test_panorama_views_are_the_camera_at_their_heading_and_pitch():
    g = nav_graph(HOUSES[0])
    pano = panorama(g)
    assert pano.shape == (len(g), NUM_VIEWS, FEATURE_DIM) and pano.dtype == np.float32
    v, scene = 5, Scene.from_house(g.house)
    for p, pitch in enumerate(vln.PANO_PITCHES_DEG):
        for k in (0, 4, 7):  # view p * 12 + k looks at k * 30 degrees, pitched by `pitch`
            x, y = g.xy[v]
            out = render(scene, CameraConfig(), x, y, math.radians(30 * k), math.radians(pitch), rgb=False)
            np.testing.assert_array_equal(g.view_areas[v, p * 12 + k], category_areas(out["semantic"])[0])
            np.testing.assert_allclose(pano[v, p * 12 + k], view_features(out["semantic"], out["depth"])[0])
    seen = vln.visible_objects(g)[v]
    assert seen and all(g.view_areas[v, :, CATEGORY_NAMES.index(c) + 3].max() == a for c, a in seen.items())


# ---------------------------------------------------------------------------- the grammar
def test_instructions_name_only_objects_seen_and_rooms_passed(smoke):
    rng = np.random.default_rng(3)
    routes = [r for rs in smoke.values() for r in rs]
    routes += [r for h in HOUSES for r in sample_routes(nav_graph(h), h, 40, rng)]
    named_objects = named_rooms = 0
    for r in routes:
        g = nav_graph(r.house)
        seen = {CATEGORY_NAMES[c] for c in np.flatnonzero(g.view_areas[list(r.path), :, 3:].max(axis=(0, 1)) > 0)}
        passed = {str(g.room[v]) for v in r.path}
        for text in r.instructions:
            objs, rooms = mentions(text)
            assert objs <= seen, (r.route_id, text, objs - seen)
            assert rooms <= passed, (r.route_id, text, rooms - passed)
            named_objects += len(objs)
            named_rooms += len(rooms)
    assert named_objects > 2 * len(routes) and named_rooms > len(routes)  # it does name things


def test_instructions_vary_and_turns_follow_the_headings():
    g = nav_graph(HOUSES[0])
    a, b = 0, int(np.flatnonzero(g.hops[0] == 5)[0])
    path = tuple(g.shortest_path(a, b))
    first = g.heading(path[0], path[1])
    k = int(round(first / (math.pi / 6))) % 12
    ahead, behind = Route(9000, path, k, (), "t"), Route(9000, path, (k + 6) % 12, (), "t")
    rng = np.random.default_rng(0)
    texts = {instruction_for(ahead, g, rng) for _ in range(6)}
    assert len(texts) == 6  # several phrasings of one route
    turns = [tokenize(instruction_for(behind, g, rng))[:4] for _ in range(10)]
    assert all({"around", "back", "u", "other"} & set(t) for t in turns)  # facing away from the first move


# ---------------------------------------------------------------------------- splits and vocabulary
@pytest.mark.parametrize("budget", ["smoke", "lesson", "paper", "full"])
def test_split_houses(budget):
    train, seen, unseen = (split_houses(s, VLNScale.at(budget)) for s in SPLITS)
    assert seen == train and not set(unseen) & set(train)
    assert min(train + unseen) >= vln_data.VLN_SEED_BASE and len(set(unseen)) == len(unseen)


def test_splits_are_disjoint_where_they_should_be(smoke):
    for budget, data in [("smoke", smoke), ("lesson", load_dataset("lesson")), ("paper", load_dataset("paper"))]:
        scale = VLNScale.at(budget)
        pairs = {s: {(r.house, r.start, r.goal) for r in data[s]} for s in SPLITS}
        assert len(pairs["train"]) == len(data["train"]) == scale.train_houses * scale.train_routes  # distinct pairs
        assert not pairs["val_seen"] & pairs["train"]
        assert {r.house for r in data["val_seen"]} <= set(split_houses("train", scale))
        assert not {r.house for r in data["val_unseen"]} & {r.house for r in data["train"]}
        for r in data["train"][:50]:
            assert len(r.instructions) == 3 and vln.MIN_HOPS <= len(r.path) - 1 <= vln.MAX_HOPS


def words(routes) -> set[str]:
    return {t for r in routes for s in r.instructions for t in tokenize(s)}


def test_vocabulary_is_built_from_training_text_only(smoke, objects, vocab):
    train_words = words([*smoke["train"], *objects])
    assert set(vocab.tokens) == train_words | set(SPECIALS) and vocab.tokens[:3] == SPECIALS
    only_unseen = words(smoke["val_unseen"]) - train_words
    assert only_unseen  # at smoke some words of val unseen are never seen in training ...
    for word in only_unseen:  # ... and read as <unk>
        assert vocab.encode(word, 4).tolist() == [vocab.unk_id, vocab.eos_id, 0, 0]
    saved = load_vocab("paper")
    assert set(saved.tokens) == words([*load_dataset("paper")["train"], *load_object_routes("paper")]) | set(SPECIALS)
    v = Vocabulary.build(["Walk past the sofa.", "walk to the sofa"])
    ids = v.encode("walk past the zebra", 8)
    assert ids.dtype == np.int64 and ids.tolist()[3:] == [v.unk_id, v.eos_id, 0, 0, 0]
    assert v.decode(v.encode("walk past the sofa .", 8)) == "walk past the sofa ."
    assert v.encode("walk walk walk walk", 3).tolist() == [v.index["walk"]] * 2 + [v.eos_id]  # cut, <eos> kept
    assert Vocabulary.from_dict(json.loads(json.dumps(v.to_dict()))).tokens == v.tokens and len(v) == len(v.tokens)
    assert tokenize("Turn left, then stop.") == ["turn", "left", ",", "then", "stop", "."]


def test_dataset_is_deterministic_and_the_committed_data_is_current(smoke, tmp_path):
    again = build_dataset(VLNScale.at("smoke"))
    assert [[r.to_dict() for r in again[s]] for s in SPLITS] == [[r.to_dict() for r in smoke[s]] for s in SPLITS]
    from vgpl_edu.__main__ import main

    assert main(["vln-data", "--budget", "smoke", "--out", str(tmp_path)]) == 0
    for name in (*SPLITS, "objects", "vocab"):  # regenerating gives the committed bytes
        assert (tmp_path / f"{name}.json").read_text() == (vln_data.dataset_folder("smoke") / f"{name}.json").read_text()
    assert load_dataset("smoke", tmp_path) == smoke


def test_a_smaller_budget_draws_the_first_routes_of_a_larger_one():
    small, large = load_dataset("smoke"), load_dataset("lesson")
    for split in ("train", "val_unseen"):
        for house in split_houses(split, VLNScale.at("smoke")):
            mine = [r for r in small[split] if r.house == house]
            assert mine == [r for r in large[split] if r.house == house][:len(mine)]


def test_object_routes(objects):
    for r in objects:
        g = nav_graph(r.house)
        (label,) = r.instructions
        c = CATEGORY_NAMES.index(label.replace(" ", "_")) + 3
        best = g.view_areas[:, :, c].max(axis=1)
        assert r.goal == int(np.argmax(best)) and best[r.start] > 0 and 2 <= len(r.path) - 1 <= 6
        assert list(r.path) == g.shortest_path(r.start, r.goal)


def test_bad_input_gets_a_clear_error():
    with pytest.raises(ValueError, match="split must be one of"):
        split_houses("test", VLNScale.at("smoke"))
    with pytest.raises(ValueError, match="budget must be one of"):
        VLNScale.at("huge")
    g = nav_graph(HOUSES[0])
    far = int(np.flatnonzero(g.hops[0] >= 3)[0])
    with pytest.raises(ValueError, match="is not a path"):
        VLNBatch([Route(HOUSES[0], (0, far), 0, ("go",), "bad")], Vocabulary(list(SPECIALS)), 8)
    with pytest.raises(ValueError, match="asked for"):
        sample_routes(g, HOUSES[0], 10**6, np.random.default_rng(0))


# ---------------------------------------------------------------------------- the batched episodes
def test_teacher_reaches_every_goal_on_the_route(smoke, objects, vocab):
    for routes in (*smoke.values(), objects):
        batch = VLNBatch(routes, vocab, 64, instruction_index=[i % len(r.instructions) for i, r in enumerate(routes)])
        done = np.zeros(len(batch), dtype=bool)
        while not done.all():
            _, done = batch.step(batch.teacher_actions())
        for b, (r, m) in enumerate(zip(routes, batch.metrics())):
            assert m["success"] == 1 and m["oracle_success"] == 1 and m["spl"] == pytest.approx(1.0)
            assert m["nav_error"] == 0 and m["path_length"] == pytest.approx(m["shortest"])
            assert batch.trajectory(b) == list(r.path)


def test_observations_and_candidate_orientations(smoke, vocab):
    routes = smoke["train"][:4]
    batch = VLNBatch(routes, vocab, 64, instruction_index=1)
    obs = batch.reset()
    B, K, D = len(routes), MAX_CANDIDATES, FEATURE_DIM + 4
    assert obs["views"].shape == (B, NUM_VIEWS, D) and obs["candidates"].shape == (B, K, D)
    assert obs["instruction"].shape == (B, 64) and obs["instruction"].dtype == np.int64
    assert obs["views"].dtype == obs["candidates"].dtype == np.float32 and obs["candidate_mask"].dtype == bool
    assert vocab.decode(obs["instruction"][0]) == " ".join(tokenize(routes[0].instructions[1]))
    g, v = batch.graphs[0], routes[0].start
    nbrs = g.neighbors[v]
    assert obs["candidate_mask"][0].tolist() == [True] * (len(nbrs) + 1) + [False] * (K - 1 - len(nbrs))
    assert not obs["candidates"][0, 0].any() and not obs["candidates"][0, len(nbrs) + 1:].any()
    batch.heading[0] = g.heading(v, int(nbrs[0]))  # face the first neighbour
    obs = batch.observe()
    np.testing.assert_allclose(obs["candidates"][0, 1, FEATURE_DIM:], [1, 0, 1, 0], atol=1e-6)  # straight ahead
    for k, n in enumerate(nbrs[1:], start=2):
        rel = g.heading(v, int(n)) - batch.heading[0]
        np.testing.assert_allclose(obs["candidates"][0, k, FEATURE_DIM:], [math.cos(rel), math.sin(rel), 1, 0], atol=1e-6)
        view = 12 + int(math.floor(g.heading(v, int(n)) / (math.pi / 6) + 0.5)) % 12  # the level view nearest it
        np.testing.assert_array_equal(obs["candidates"][0, k, :FEATURE_DIM], panorama(g)[v, view])
    batch.heading[0] = 0.0  # facing east: view p * 12 + 3 is 90 degrees to the left
    obs = batch.observe()
    np.testing.assert_allclose(obs["views"][0, 2 * 12 + 3, FEATURE_DIM:], [0, 1, math.sqrt(3) / 2, 0.5], atol=1e-6)
    np.testing.assert_array_equal(obs["views"][0, :, :FEATURE_DIM], panorama(g)[v])


def test_actions_are_checked_and_finished_episodes_ignore_them(smoke, vocab):
    routes = smoke["val_unseen"]
    batch = VLNBatch(routes, vocab, 64)
    obs = batch.reset()
    b = int(np.argmin(obs["candidate_mask"].sum(1)))
    padded = int(obs["candidate_mask"][b].sum())  # the first padded index
    assert padded < MAX_CANDIDATES
    bad = batch.teacher_actions()
    bad[b] = padded
    with pytest.raises(ValueError, match="not a candidate"):
        batch.step(bad)
    assert [batch.trajectory(i) for i in range(len(routes))] == [[r.start] for r in routes]  # nobody moved
    with pytest.raises(ValueError, match="shape"):
        batch.step(np.zeros(len(routes) + 1, dtype=np.int64))
    _, done = batch.step(np.zeros(len(routes), dtype=np.int64))  # everyone stops at the start
    assert done.all()
    _, done = batch.step(np.full(len(routes), MAX_CANDIDATES + 5))  # ignored
    for r, m in zip(routes, batch.metrics()):
        g = nav_graph(r.house)
        assert m["success"] == 0 and m["spl"] == 0 and m["path_length"] == 0
        assert m["nav_error"] == pytest.approx(g.distances[r.start, r.goal]) and m["nav_error"] > SUCCESS_RADIUS


def test_an_episode_ends_after_max_steps(smoke, vocab):
    batch = VLNBatch(smoke["train"][:2], vocab, 64, max_steps=3)
    done, steps = np.zeros(2, dtype=bool), 0
    while not done.all():
        _, done = batch.step(np.ones(2, dtype=np.int64))  # always the first neighbour, never STOP
        steps += 1
    assert steps == 3 and [len(batch.trajectory(b)) for b in range(2)] == [4, 4]
    assert all(m["path_length"] >= 3 * 0.8 - 1e-9 for m in batch.metrics())
