"""Chapter 2's policy: n-step returns by hand, Figure 2.4's network, the per-pose tables against
the env, an A2C learning test on a tiny room, and Table 2.1 at the smoke budget."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import torch

from vgpl_edu.agents.a2c import (A2CConfig, A2CPolicy, SearchPolicyNet, a2c_loss, evaluate_a2c, load_a2c,
                                 n_step_returns, save_a2c, train_a2c)
from vgpl_edu.agents.search_tables import (TableSearch, build_scene_tables, evaluate_tables, location_maps,
                                           random_walk, summarize)
from vgpl_edu.envs.object_search import ObjectSearchEnv
from vgpl_edu.evaluation import evaluate
from vgpl_edu.rewards import RF1, RF2, IncrementalAreaReward, goal_area_threshold
from vgpl_edu.vision import DetectorConfig, SiameseDetector, Trunk, detector_area_table
from vgpl_edu.vision.dataset import box_from_pixels
from vgpl_edu.world import Box, House, PlacedObject, RobotStart, Room, Wall, label_of
from vgpl_edu.world.sensor import SensorShift


def tiny_room(size: float = 2.4) -> House:
    """A 2.4 m living room with a tv on the east wall and a houseplant in a corner (840 poses)."""
    t = 0.06
    walls = [Wall(Box(0.0, 0.0, size, t), "living_room"), Wall(Box(0.0, size - t, size, size), "living_room"),
             Wall(Box(0.0, t, t, size - t), "living_room"), Wall(Box(size - t, t, size, size - t), "living_room")]
    objects = [PlacedObject("tv", size - 0.25, size / 2, 180), PlacedObject("houseplant", 0.35, 0.35, 0)]
    return House(size, size, [Room("room", "living_room", Box(0.0, 0.0, size, size))], walls, objects,
                 RobotStart(size / 2, size / 2, 0), name="tiny").validate()


@pytest.fixture(scope="module")
def detector():
    """An untrained detector (random heads on an untrained trunk; the tables must match the env
    whatever the detector says), its threshold at the median presence probability over the tiny
    room's poses, so that it detects the tv at about half of them."""
    torch.manual_seed(0)
    net = SiameseDetector(Trunk(), (48, 64)).eval()
    env = ObjectSearchEnv(tiny_room(), target="tv", action_set="search8", backend="tabulated",
                          observation=("depth10",), target_as="image")
    views = env.ctx.image_table("rgb")
    net.trunk.set_standardisation(views)
    prob, _ = net.detect(views, env.ctx.target_image("tv", env.target_instance)[None])
    net.cfg = DetectorConfig(threshold=float(np.median(prob)))
    return net


@pytest.fixture(scope="module")
def tables(detector):
    return build_scene_tables(detector, tiny_room(), ("tv", "houseplant"), name="tiny")


# ---------------------------------------------------------------- the update by hand
def test_n_step_returns_by_hand():
    # two envs, three steps, gamma 0.5, bootstrap V(s_3) = (8, 4)
    # env 0: rewards 1, 2, 3, no episode end: R_2 = 3 + 0.5 * 8 = 7, R_1 = 2 + 3.5 = 5.5, R_0 = 1 + 2.75 = 3.75
    # env 1: rewards 1, 1, 1, its episode ends at step 1: R_2 = 1 + 0.5 * 4 = 3, R_1 = 1 (cut), R_0 = 1 + 0.5 = 1.5
    rewards = torch.tensor([[1.0, 1.0], [2.0, 1.0], [3.0, 1.0]])
    dones = torch.tensor([[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    returns = n_step_returns(rewards, dones, torch.tensor([8.0, 4.0]), gamma=0.5)
    assert returns.tolist() == [[3.75, 1.5], [5.5, 1.0], [7.0, 3.0]]


def test_a2c_loss_by_hand():
    # uniform policy over 2 actions (log pi = -ln 2, H = ln 2); V = (1, 0); R = (3, -1): A = (2, -1)
    logits = torch.zeros(2, 2, requires_grad=True)
    values = torch.tensor([1.0, 0.0], requires_grad=True)
    loss, parts = a2c_loss(logits, values, torch.tensor([0, 1]), torch.tensor([3.0, -1.0]), entropy_weight=0.1)
    ln2 = float(np.log(2))
    assert parts["policy_loss"] == pytest.approx(-(2 * -ln2 + -1 * -ln2) / 2)  # -mean A log pi
    assert parts["value_loss"] == pytest.approx((4 + 1) / 2)
    assert parts["entropy"] == pytest.approx(ln2)
    assert float(loss.detach()) == pytest.approx(parts["policy_loss"] + 0.5 * 2.5 - 0.1 * ln2)
    loss.backward()
    assert values.grad.tolist() == pytest.approx([-0.5 * 2, 0.5 * 1])  # d(0.5 mean (R - V)^2)/dV, A held fixed


# ---------------------------------------------------------------- Figure 2.4's network
def test_network_shapes_and_scene_specific_heads():
    torch.manual_seed(0)
    net = SearchPolicyNet(feature_dim=20, num_scenes=3, num_actions=8, proj_dim=16, fusion_dim=12, head_dim=10)
    B = 6
    x = {"view": torch.randn(B, 20), "target": torch.randn(B, 20), "location": torch.zeros(B, 25),
         "scene": torch.tensor([0, 1, 2, 0, 1, 2])}
    logits, value = net(**x)
    assert logits.shape == (B, 8) and value.shape == (B,)
    assert net.view_fc is not net.target_fc and not torch.equal(net.view_fc.weight, net.target_fc.weight)
    # the same inputs through another scene's head give other outputs
    same = {k: v[:1].expand(3, *v.shape[1:]) for k, v in x.items() if k != "scene"}
    l3, v3 = net(**same, scene=torch.tensor([0, 1, 2]))
    assert not torch.allclose(l3[0], l3[1]) and not torch.allclose(v3[1], v3[2])
    # samples of scene 0 train scene 0's head and the shared layers, never another scene's head
    l0, v0 = net(**{k: v[:2] for k, v in same.items()}, scene=torch.tensor([0, 0]))
    (l0.sum() + v0.sum()).backward()
    assert net.heads[0].fc.weight.grad is not None and net.fusion.weight.grad is not None
    assert net.heads[1].fc.weight.grad is None and net.heads[2].policy.weight.grad is None


def test_location_maps_by_hand():
    # a box centred at (0.5, 0.3), 0.3 wide and 0.16 high: x in [0.35, 0.65] -> columns 1, 2, 3
    # (cells of 0.2); y in [0.22, 0.38] -> row 1 only
    maps = location_maps(np.array([0.9, 0.2]), np.array([[0.5, 0.3, 0.3, 0.16]] * 2), threshold=0.5)
    expect = np.zeros((5, 5))
    expect[1, 1:4] = 1
    assert maps.shape == (2, 25) and maps.dtype == np.float32
    assert np.array_equal(maps[0].reshape(5, 5), expect)
    assert not maps[1].any()  # not detected: an empty map


# ---------------------------------------------------------------- the tables are the env
def test_tables_match_the_env(tables, detector):
    env = ObjectSearchEnv(tiny_room(), target=("tv", "houseplant"), action_set="search8", backend="tabulated",
                          observation=("depth10",), target_as="image")
    assert tables.num_poses == len(env.lattice) and tables.num_actions == 8
    assert np.array_equal(tables.next_pose, env.lattice.next_pose)
    area_table = detector_area_table(detector, env)
    for j, t in enumerate(tables.targets):
        assert np.allclose(tables.areas[j], area_table.areas[t], atol=1e-3)  # the detector's areas
        assert np.array_equal(tables.is_goal[j], env.ctx.goals(t)[1])
        box = env.ctx.table.boxes[:, label_of(t)].astype(float)
        assert tables.goal_area[j] == pytest.approx(goal_area_threshold(box[:, 2] * box[:, 3]))  # RF1's goal size
        assert np.array_equal(tables.detected_goal[j], tables.areas[j] >= tables.goal_area[j])
    assert 0.2 < (tables.areas[0] > 0).mean() < 0.8  # the tv: detected at some poses, not at others
    # the env's random starts are drawn from the tables' start poses
    for seed in range(20):
        _, info = env.reset(seed=seed, options={"target": "tv"})
        assert tables.starts[0, info["pose_id"]]
    k = 3.0
    hooks = {"ours": lambda j: IncrementalAreaReward(k / tables.image_pixels, area_source=tables.area_table()),
             "RF2": lambda j: RF2(k / tables.image_pixels, area_source=tables.area_table()),
             "RF1": lambda j: RF1(goal_area=tables.goal_area[j], area_source=tables.area_table()),
             "RF1-true": lambda j: RF1()}
    rng = np.random.default_rng(0)
    for reward, make_hook in hooks.items():
        for task, target in enumerate(tables.targets):
            hook = make_hook(task)
            start = int(np.flatnonzero(tables.starts[task])[rng.integers(tables.starts[task].sum())])
            env = ObjectSearchEnv(tiny_room(), target=target, action_set="search8", backend="tabulated",
                                  observation=("depth10",), reward_fn=hook, max_steps=60)
            env.reset(seed=0, options={"start": start})
            search = TableSearch([tables], 1, reward=reward, k=k, max_steps=60, autoreset=False)
            search.reset(tasks=[task], starts=[start])
            for a in rng.integers(8, size=60):
                _, r_env, term, trunc, info = env.step(int(a))
                r, done, ended = search.step(np.array([a]))
                assert search.pose[0] == info["pose_id"]
                assert r[0] == pytest.approx(r_env, abs=1e-6), (reward, target)
                assert bool(done[0]) == (term or trunc)
                if done[0]:
                    assert bool(ended["success"][0]) == info["is_success"] and ended["length"][0] == info["steps"]
                    break


def test_shifted_views_change_the_tables(tables, detector):
    shifted = build_scene_tables(detector, tiny_room(), ("tv", "houseplant"), view_transform=SensorShift(seed=1))
    assert np.array_equal(shifted.next_pose, tables.next_pose) and np.array_equal(shifted.is_goal, tables.is_goal)
    assert np.array_equal(shifted.target_features, tables.target_features)  # the target image is not shifted
    assert not np.allclose(shifted.view_features, tables.view_features)
    rgb = np.full((2, 4, 4, 3), 120, np.uint8)
    out = SensorShift(noise_std=0.0)(rgb)
    assert out.shape == rgb.shape and out.dtype == np.uint8
    assert np.array_equal(SensorShift(seed=3)(rgb), SensorShift(seed=3)(rgb))  # seeded noise
    with pytest.raises(ValueError, match="rgb must be uint8"):
        SensorShift()(rgb.astype(np.float32))


# ---------------------------------------------------------------- learning
def test_a2c_learns_on_a_tiny_room(tables):
    """Ground-truth box areas and maps (the detector is not under test here), reward "ours":
    after ~4 s of training (100k steps) the policy finds the tv far faster than a random walk
    (seeds 0-2: SR 0.97-1.0 and AL 18-21 against the random walk's 0.40 and 79, 200-step cap)."""
    env = ObjectSearchEnv(tiny_room(), target="tv", action_set="search8", backend="tabulated",
                          observation=("depth10",))
    boxes = env.ctx.table.boxes[:, label_of("tv")].astype(np.float64)
    truth = dataclasses.replace(
        tables.select("tv"), areas=(boxes[:, 2] * boxes[:, 3])[None].astype(np.float32),
        presence=(boxes[:, 2] > 0)[None].astype(np.float32),
        location=location_maps((boxes[:, 2] > 0).astype(float), box_from_pixels(boxes, 64, 48), 0.5)[None])
    cfg = A2CConfig(total_steps=100_000, num_envs=16, max_steps=200, proj_dim=64, fusion_dim=64, head_dim=64, seed=0)
    net, history = train_a2c(cfg, [truth], budget="smoke")
    ours = summarize(evaluate_a2c(net, [truth], episodes_per_target=40, max_steps=200, seed=1))
    rand = summarize(evaluate_tables(random_walk, [truth], episodes_per_target=40, max_steps=200, seed=1))
    assert ours["SR"] >= 0.9 and ours["SR"] >= rand["SR"] + 0.3, (ours, rand)
    assert ours["AL"] < 0.5 * rand["AL"], (ours, rand)
    # the same policy acts in the real env through `vgpl_edu.evaluation.evaluate`
    env = ObjectSearchEnv(tiny_room(), target="tv", action_set="search8", backend="tabulated",
                          observation=("depth10",), max_steps=200)
    result = evaluate(A2CPolicy(net, truth), env, episodes=10, seed=0, progress=False)
    assert result.summary()["SR"] >= 0.7


def test_checkpoint_round_trip(tmp_path):
    cfg = A2CConfig(proj_dim=8, fusion_dim=8, head_dim=8)
    net = SearchPolicyNet(12, 2, 8, 8, 8, 8)
    path = save_a2c(tmp_path / "a2c.pt", net, cfg, {"train_seconds": 1.5})
    back, cfg2, extra = load_a2c(path)
    assert cfg2 == cfg and extra["train_seconds"] == 1.5 and len(back.heads) == 2
    for k, v in net.state_dict().items():
        assert torch.equal(v, back.state_dict()[k])
    (tmp_path / "bad.pt").write_bytes(b"nope")
    with pytest.raises(ValueError, match="bad.pt"):
        load_a2c(tmp_path / "bad.pt")


@pytest.mark.parametrize("field, value", [("reward", "RF3"), ("exploration", "medium"), ("n_steps", 0),
                                          ("gamma", 1.5), ("k", -1.0), ("lr", 0.0)])
def test_bad_config_names_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        A2CConfig(**{field: value})


def test_bad_table_search_input(tables):
    with pytest.raises(ValueError, match="reward"):
        TableSearch([tables], 2, reward="RF9")
    search = TableSearch([tables], 2)
    with pytest.raises(ValueError, match="actions"):
        search.step(np.array([0, 8]))
    with pytest.raises(ValueError, match="targets: 'sofa'"):
        tables.select("sofa")
    assert tables.select("houseplant").targets == ("houseplant",)
    assert np.array_equal(tables.select(["houseplant"]).areas[0], tables.areas[1])


# ---------------------------------------------------------------- Table 2.1 at smoke
def test_table_2_1_at_smoke(tmp_path, monkeypatch):
    from vgpl_edu.experiments import reproduce
    from vgpl_edu.experiments import reward_from_vision as exp

    monkeypatch.setattr(exp, "CHECKPOINTS", tmp_path / "checkpoints")
    # two scenes stand in for the four of 16obj-4scene (each scene costs ~5 s to tabulate);
    # `python -m vgpl_edu reproduce table2.1 --budget smoke` runs all four (~45 s)
    two = dict(list(exp.SCENES.items())[:2])
    monkeypatch.setitem(exp.SCENARIOS, "16obj-4scene", {k: v[:2] for k, v in two.items()})
    result = reproduce("table2.1", "smoke", out_dir=tmp_path)
    saved = json.loads((tmp_path / "table2.1.json").read_text())
    assert saved["rows"] == result["rows"] and saved["provenance"]["budget"] == "smoke"
    keys = {(r["method"], r["scenario"]) for r in saved["rows"]}
    assert keys >= {(m, s) for m in exp.METHODS for s in exp.SCENARIOS}
    assert keys >= {(m, exp.SHIFTED) for m in exp.SHIFTED_METHODS}
    for r in saved["rows"]:
        assert {"method", "scenario", "AL", "SR"} <= set(r) and 0 <= r["SR"] <= 1
    assert {(r["method"], r["scenario"]) for r in saved["dissertation"]} >= {(m, s) for m in exp.METHODS
                                                                              for s in exp.SCENARIOS}
    assert {r["method"] for r in saved["rows"]} == set(exp.METHODS)  # the ablation stays out of the table
    assert {(r["method"], r["scenario"]) for r in saved["ablation"]} == {("RF1-true", s) for s in exp.SCENARIOS}
    goals = {(g["scene"], g["target"]): g for g in saved["rf1_goals"]}
    assert set(goals) == {(k, t) for k, ts in exp.SCENARIOS["16obj-4scene"].items() for t in ts}
    for g in goals.values():
        assert 0 <= g["detected_and_true"] <= min(g["detected_goals"], g["true_goals"]) and g["goal_area"] > 0
    text = exp.format(saved)
    assert "ours-low" in text and "Ablation: RF1-true" in text


def test_worker_processes_train_what_one_process_trains(tables, tmp_path, monkeypatch):
    """`train_missing` in two spawned worker processes saves the same networks as in this one."""
    from vgpl_edu.experiments import reward_from_vision as exp

    weights = {}
    for workers in (1, 2):
        monkeypatch.setattr(exp, "CHECKPOINTS", tmp_path / f"workers{workers}")
        assert exp.train_missing("smoke", {"1obj-1scene": [tables]}, {"id": "test"}, workers=workers) == len(exp.TRAINED)
        assert exp.train_missing("smoke", {"1obj-1scene": [tables]}, {"id": "test"}, workers=workers) == 0  # cached
        weights[workers] = {m: load_a2c(tmp_path / f"workers{workers}" / "smoke" / "1obj-1scene" / f"{m}.pt")[0]
                            for m in exp.TRAINED}
    for m in exp.TRAINED:
        one, two = weights[1][m].state_dict(), weights[2][m].state_dict()
        assert all(torch.equal(one[k], two[k]) for k in one), m


def test_rf1_pays_where_the_detector_sees_a_goal(tables):
    """TableSearch's RF1 pays +10 at the detector's goal states, not at the true ones (RF1-true
    does), and an episode ends at a true goal only."""
    low = dataclasses.replace(tables, goal_area=np.full(len(tables.targets), np.float32(1.0)))  # any box is a goal
    detected, true = low.detected_goal[0], low.is_goal[0]
    only_detected = np.flatnonzero(detected & ~true)
    assert only_detected.size and np.flatnonzero(true).size
    # a start one action away from a detected-only goal pose, and one from a true goal pose
    for target_pose, expect in ((int(only_detected[0]), {"RF1": 10.0, "RF1-true": -0.01}),
                                (int(np.flatnonzero(true)[0]), None)):
        moves = np.argwhere(low.next_pose == target_pose)  # (pose, action) pairs that lead there
        moves = moves[(moves[:, 0] != target_pose) & ~true[moves[:, 0]]]
        assert moves.size, target_pose
        prev, action = map(int, moves[0])
        for reward in ("RF1", "RF1-true"):
            search = TableSearch([low], 1, reward=reward, max_steps=10, autoreset=False)
            search.reset(tasks=[0], starts=[prev])
            r, done, _ = search.step(np.array([action]))
            if expect is None:  # the true goal: RF1-true pays, RF1 pays only if the detector agrees
                assert r[0] == (10.0 if reward == "RF1-true" or detected[target_pose] else -0.01) and done[0]
            else:
                assert r[0] == pytest.approx(expect[reward]) and not done[0]
