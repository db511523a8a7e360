"""Chapter 2's policy: n-step returns by hand, Figure 2.4's network, the per-pose tables served by
the vector env, an A2C learning test on a tiny room, and Table 2.1 at the smoke budget."""
from __future__ import annotations

import dataclasses
import json

import gymnasium as gym

import numpy as np
import pytest
import torch

from vgpl_edu.agents.a2c import (A2CConfig, A2CPolicy, learning_curve, make_net, search_env, search_reward,
                                 target_table, train_a2c)
from vgpl_edu.agents.baselines import RandomPolicy
from vgpl_edu.agents.common import a2c_loss, n_step_returns
from vgpl_edu.agents.nets import SearchPolicyNet
from vgpl_edu.envs.object_search import ObjectSearchEnv
from vgpl_edu.evaluation import evaluate
from vgpl_edu.rewards import goal_area_threshold
from vgpl_edu.utils import validity
from vgpl_edu.utils.checkpoint import ModelCache
from vgpl_edu.utils.validity import Family
from vgpl_edu.vision import DetectorConfig, SiameseDetector, Trunk, detector_area_table
from vgpl_edu.vision.dataset import box_from_pixels
from vgpl_edu.vision.search_scene import build_search_scene, location_maps
from vgpl_edu.world import Box, House, PlacedObject, RobotStart, Room, Wall, label_of
from vgpl_edu.world.catalog import CATEGORY_NAMES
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
    return build_search_scene(detector, tiny_room(), ("tv", "houseplant"), name="tiny")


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
def onehot(names):
    out = torch.zeros(len(names), len(CATEGORY_NAMES))
    for i, n in enumerate(names):
        out[i, CATEGORY_NAMES.index(n)] = 1.0
    return out


def test_network_shapes_and_scene_specific_heads():
    torch.manual_seed(0)
    net = SearchPolicyNet(feature_dim=20, num_scenes=3, num_actions=8, proj_dim=16, fusion_dim=12, head_dim=10)
    net.target_features.copy_(torch.randn(len(CATEGORY_NAMES), 20))
    B = 6
    x = {"features": torch.randn(B, 20), "location": torch.zeros(B, 25), "scene": torch.tensor([0, 1, 2, 0, 1, 2]),
         "target": onehot(["tv", "sofa", "tv", "bed", "tv", "sofa"])}
    logits, value = net(**x)
    assert logits.shape == (B, 8) and value.shape == (B,)
    assert net.view_fc is not net.target_fc and not torch.equal(net.view_fc.weight, net.target_fc.weight)
    # the one-hot target looks up its row of the frozen target-feature table
    other = net(**(x | {"target": onehot(["bed"] * B)}))[0]
    assert not torch.allclose(other[0], logits[0]) and torch.allclose(other[3], logits[3])
    # the same inputs through another scene's head give other outputs
    same = {k: v[:1].expand(3, *v.shape[1:]) for k, v in x.items() if k != "scene"}
    l3, v3 = net(**same, scene=torch.tensor([0, 1, 2]))
    assert not torch.allclose(l3[0], l3[1]) and not torch.allclose(v3[1], v3[2])
    # samples of scene 0 train scene 0's head and the shared layers, never another scene's head
    l0, v0 = net(**{k: v[:2] for k, v in same.items()}, scene=torch.tensor([0, 0]))
    (l0.sum() + v0.sum()).backward()
    assert net.heads[0].fc.weight.grad is not None and net.fusion.weight.grad is not None
    assert net.heads[1].fc.weight.grad is None and net.heads[2].policy.weight.grad is None
    # rebuilt from the scenes (`target_table`), neither trained nor saved with the weights
    assert "target_features" not in net.state_dict() and not net.target_features.requires_grad


def test_location_maps_by_hand():
    # a box centred at (0.5, 0.3), 0.3 wide and 0.16 high: x in [0.35, 0.65] -> columns 1, 2, 3
    # (cells of 0.2); y in [0.22, 0.38] -> row 1 only
    maps = location_maps(np.array([0.9, 0.2]), np.array([[0.5, 0.3, 0.3, 0.16]] * 2), threshold=0.5)
    expect = np.zeros((5, 5))
    expect[1, 1:4] = 1
    assert maps.shape == (2, 25) and maps.dtype == np.float32
    assert np.array_equal(maps[0].reshape(5, 5), expect)
    assert not maps[1].any()  # not detected: an empty map


# ---------------------------------------------------------------- the tables, served by the vector env
def test_the_scene_tables_and_the_env(tables, detector):
    env = ObjectSearchEnv(tiny_room(), target=("tv", "houseplant"), action_set="search8", backend="tabulated",
                          observation=("depth10",), target_as="image")
    assert tables.num_poses == len(env.lattice)
    area_table = detector_area_table(detector, env)
    for j, t in enumerate(tables.targets):
        assert np.allclose(tables.areas[j], area_table.areas[t], atol=1e-3)  # the detector's areas
        box = env.ctx.table.boxes[:, label_of(t)].astype(float)
        assert tables.goal_area[j] == pytest.approx(goal_area_threshold(box[:, 2] * box[:, 3]))  # RF1's goal size
        assert np.array_equal(tables.detected_goal[j], tables.areas[j] >= tables.goal_area[j])
    assert 0.2 < (tables.areas[0] > 0).mean() < 0.8  # the tv: detected at some poses, not at others
    # what the vector env serves is the scene's tables at the episode's pose
    venv = search_env([tables], num_envs=8, reward="ours", max_steps=60)
    obs, info = venv.reset(seed=0)
    feats = target_table([tables])
    for _ in range(30):
        for i in range(8):
            j, pid = tables.targets.index(info["target"][i]), info["pose_id"][i]
            assert np.array_equal(obs["features"][i], tables.view_features[pid])
            assert np.array_equal(obs["location"][i], tables.location[j, pid]) and obs["scene"][i] == 0
            assert np.array_equal(obs["target"][i] @ feats, tables.target_features[j])
        obs, _, _, _, info = venv.step(np.random.default_rng(0).integers(8, size=8))


def test_rewards_of_the_vector_env_are_the_single_envs(tables):
    """Every reward of Table 2.1 in `search_env` gives what the single env gives with the same hook."""
    rng = np.random.default_rng(0)
    actions = rng.integers(8, size=(60, 4))
    for reward in ("ours", "RF2", "RF1", "RF1-detector"):
        venv = search_env([tables], num_envs=4, reward=reward, k=3.0, max_steps=60, autoreset_mode="next_step")
        ref = gym.vector.SyncVectorEnv([lambda: ObjectSearchEnv(
            tiny_room(), target=list(tables.targets), action_set="search8", backend="tabulated", observation=(),
            extra_observations={"features": tables.view_features, "location": dict(zip(tables.targets, tables.location)),
                                "scene": np.zeros(tables.num_poses, np.int64)},
            reward_fn=search_reward(reward, [tables], 3.0), max_steps=60) for _ in range(4)])
        venv.reset(seed=5)
        ref.reset(seed=5)
        for a in actions:
            r1, r2 = venv.step(a)[1], ref.step(a)[1]
            assert np.allclose(r1, r2), reward


def test_rf1_pays_where_the_detector_sees_a_goal(tables):
    """The RF1-detector ablation pays +10 at the detector's goal states, not at the true ones (RF1,
    the dissertation's, does), and an episode ends at a true goal only."""
    low = dataclasses.replace(tables, goal_area=np.full(len(tables.targets), np.float32(1.0)))  # any box is a goal
    env = ObjectSearchEnv(tiny_room(), target="tv", action_set="search8", backend="tabulated", observation=("depth10",))
    next_pose, true = env.lattice.next_pose, env.ctx.goals("tv")[1]
    detected = low.detected_goal[0]
    only_detected = np.flatnonzero(detected & ~true)
    assert only_detected.size and np.flatnonzero(true).size
    for target_pose, expect in ((int(only_detected[0]), {"RF1-detector": 10.0, "RF1": -0.01}),
                                (int(np.flatnonzero(true)[0]), None)):
        moves = np.argwhere(next_pose == target_pose)  # (pose, action) pairs that lead there
        moves = moves[(moves[:, 0] != target_pose) & ~true[moves[:, 0]]]
        assert moves.size, target_pose
        prev, action = map(int, moves[0])
        for reward in ("RF1-detector", "RF1"):
            venv = search_env([low.select("tv")], num_envs=1, reward=reward, max_steps=10)
            venv.reset(seed=0, options={"target": "tv", "start": prev})
            _, r, term, _, _ = venv.step(np.array([action]))
            if expect is None:  # the true goal: RF1 pays, RF1-detector only if the detector agrees
                assert r[0] == (10.0 if reward == "RF1" or detected[target_pose] else -0.01) and term[0]
            else:
                assert r[0] == pytest.approx(expect[reward]) and not term[0]


def test_shifted_views_change_the_tables(tables, detector):
    shifted = build_search_scene(detector, tiny_room(), ("tv", "houseplant"), view_transform=SensorShift(seed=1))
    assert np.array_equal(shifted.goal_area, tables.goal_area)  # the ground truth is not shifted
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
    net, history = train_a2c(cfg, [truth], quiet=True)
    assert len(history["success"]) > 100 and history["train_seconds"] > 0
    assert len(history["end_step"]) == len(history["success"]) and history["end_step"][-1] <= cfg.total_steps
    curve = learning_curve(history, cfg.total_steps, points=5)
    assert curve["SR"][-1] > curve["SR"][0]  # it learns: later training episodes succeed more often
    test = search_env([truth], num_envs=40, reward="none", max_steps=200, autoreset_mode="next_step")
    ours = evaluate(A2CPolicy(net, seed=1), test, episodes=40, seed=1).summary()
    rand = evaluate(RandomPolicy.for_env(test, seed=1), test, episodes=40, seed=1).summary()
    assert ours["SR"] >= 0.9 and ours["SR"] >= rand["SR"] + 0.3, (ours, rand)
    assert ours["AS"] < 0.5 * rand["AS"], (ours, rand)
    # the same policy acts in a single env serving the same tables, through the same `evaluate`
    env = ObjectSearchEnv(tiny_room(), target="tv", action_set="search8", backend="tabulated", observation=(),
                          extra_observations={"features": truth.view_features, "location": {"tv": truth.location[0]},
                                              "scene": np.zeros(truth.num_poses, np.int64)}, max_steps=200)
    result = evaluate(A2CPolicy(net), env, episodes=10, seed=0, progress=False)
    assert result.summary()["SR"] >= 0.7


def test_learning_curve_by_hand():
    """Episodes ending at steps 10, 20 | 60 | (none) | 100 of a 100-step training in 4 windows."""
    history = {"end_step": [10, 20, 60, 100], "success": [True, False, True, True], "length": [10, 20, 40, 5]}
    curve = learning_curve(history, 100, points=4)
    assert curve["steps"] == [25, 50, 75, 100] and curve["episodes"] == [2, 0, 1, 1]
    assert curve["SR"] == [0.5, None, 1.0, 1.0] and curve["AL"] == [10.0, None, 40.0, 5.0]
    with pytest.raises(ValueError, match="one entry per training episode"):
        learning_curve(history | {"length": [1]}, 100)
    with pytest.raises(ValueError, match="positive"):
        learning_curve(history, 100, points=0)


def _nothing_trained() -> tuple[dict, dict]:
    """The probe of a test's family: the round trip needs a family, not what its probe computes."""
    return {}, {}


def test_network_round_trip_through_the_cache(tmp_path, monkeypatch):
    monkeypatch.setattr(validity, "LOCAL_PROBES", tmp_path / "probes")  # the test family's record stays here
    cfg = A2CConfig(proj_dim=8, fusion_dim=8, head_dim=8)
    net = make_net(cfg, 12, 2, target_features=np.ones((len(CATEGORY_NAMES), 12), np.float32))
    entry = ModelCache(tmp_path).get_or_train("a2c", {"a2c": dataclasses.asdict(cfg)},
                                              Family("test/a2c", _nothing_trained), lambda: ({"net": net}, {}))
    back = entry.load_into(make_net(cfg, 12, 2))
    for k, v in net.state_dict().items():
        assert torch.equal(v, back.state_dict()[k])
    with pytest.raises(ValueError, match="net"):
        entry.load_into(make_net(cfg, 13, 2))  # a network of another shape


@pytest.mark.parametrize("field, value", [("reward", "RF3"), ("exploration", "medium"), ("n_steps", 0),
                                          ("gamma", 1.5), ("k", -1.0), ("lr", 0.0)])
def test_bad_config_names_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        A2CConfig(**{field: value})


def test_bad_scene_input(tables):
    with pytest.raises(ValueError, match="reward name"):
        search_env([tables], 2, reward="RF9")
    with pytest.raises(ValueError, match="scenes"):
        search_env([], 2)
    with pytest.raises(ValueError, match="targets: 'sofa'"):
        tables.select("sofa")
    assert tables.select("houseplant").targets == ("houseplant",)
    assert np.array_equal(tables.select(["houseplant"]).areas[0], tables.areas[1])


# ---------------------------------------------------------------- Table 2.1 at smoke
@pytest.mark.slow
def test_table_2_1_at_smoke(tmp_path, monkeypatch):
    from conftest import model_sandbox
    from vgpl_edu.experiments import RunOptions, reproduce
    from vgpl_edu.experiments import reward_from_vision as exp
    from vgpl_edu.experiments.base import find_claim

    model_sandbox(tmp_path, monkeypatch, exp)  # nothing shipped yet
    # two scenes stand in for the four of 16obj-4scene (each scene costs ~5 s to tabulate);
    # `python -m vgpl_edu reproduce table2.1 --budget smoke` runs all four (~1 min)
    two = dict(list(exp.SCENES.items())[:2])
    monkeypatch.setitem(exp.SCENARIOS, "16obj-4scene", {k: v[:2] for k, v in two.items()})
    # train, ship (float16) and test from the shipped files ...
    result = reproduce("table2.1", "smoke", out_dir=tmp_path, options=RunOptions(seeds=(1, 2)), ship=True)
    saved = json.loads((tmp_path / "table2.1.json").read_text())
    assert saved["rows"] == result["rows"] and saved["provenance"]["budget"] == "smoke"
    assert saved["provenance"]["models"] == "shipped"
    shipped = tmp_path / "models" / "reward_from_vision" / "smoke"
    assert (shipped / "detector.pt").exists() and len(list(shipped.rglob("*-seed*.pt"))) == 2 * len(exp.TRAINED) * 4
    # ... then from the shipped files alone, in an empty cache: the same rows, nothing trained
    monkeypatch.setattr(exp.CHAPTER, "checkpoints", tmp_path / "empty")
    again = reproduce("table2.1", "smoke", out_dir=tmp_path / "b", options=RunOptions(seeds=(1, 2), models="shipped"))
    assert again["rows"] == saved["rows"] and again["ablation"] == saved["ablation"]
    assert not (tmp_path / "empty").exists()
    assert saved["provenance"]["seeds"] == [1, 2]
    keys = {(r["method"], r["scenario"]) for r in saved["rows"]}
    assert keys >= {(m, s) for m in exp.METHODS for s in exp.SCENARIOS}
    assert keys >= {(m, exp.SHIFTED) for m in exp.SHIFTED_METHODS}
    for r in saved["rows"] + saved["ablation"]:
        assert {"method", "scenario", "AL", "SR", "SR_ci", "SR_seeds", "n_seeds"} <= set(r) and 0 <= r["SR"] <= 1
        assert r["n_seeds"] == len(r["SR_seeds"]) == 2 and r["SR_ci"][0] <= r["SR"] <= r["SR_ci"][1]
        assert r["SR"] == pytest.approx(np.mean(r["SR_seeds"]), abs=1e-4)
        if r["method"] in exp.TRAINED and r["scenario"] != exp.SHIFTED:  # the training curve, per seed too
            curve = r["curve"]
            assert len(curve["steps"]) == len(curve["SR"]) <= exp.CURVE_POINTS and len(curve["SR_seeds"]) == 2
            assert curve["warmup_steps"] == 16 * 1000 and all(s > curve["warmup_steps"] for s in curve["steps"])
    assert {(r["method"], r["scenario"]) for r in saved["dissertation"]} >= {
        (m, s) for m in exp.METHODS for s in ("1obj-1scene", "4obj-1scene", "16obj-4scene")}
    assert {r["method"] for r in saved["rows"]} == set(exp.METHODS)  # the ablation stays out of the table
    assert {(r["method"], r["scenario"]) for r in saved["ablation"]} == {("RF1-detector", s) for s in exp.SCENARIOS}
    goals = {(g["scene"], g["target"]): g for g in saved["rf1_goals"]}
    assert set(goals) == {(k, t) for k, ts in exp.SCENARIOS["16obj-4scene"].items() for t in ts}
    for g in goals.values():
        assert 0 <= g["detected_and_true"] <= min(g["detected_goals"], g["true_goals"]) and g["goal_area"] > 0
    splits = saved["detector"]["splits"]  # the held-out scores are in the JSON
    assert set(splits) == {"train", "held_out_houses", "unseen_instances"}
    assert all(0 <= v["accuracy"] <= 1 and v["n"] > 0 for v in splits.values())
    assert set(exp.HOUSES) <= set(saved["detector"]["train_houses"])
    text = exp.TABLE_2_1.format(saved)
    assert "ours-low" in text and "Ablation: RF1-detector" in text and "held_out_houses" in text
    assert "Claims, on the 95% intervals" in text
    found = exp.TABLE_2_1.claims(saved)  # every claim in every scenario (each has its rows), one id each
    assert len(found) == len({c["id"] for c in found}) == len(exp.CLAIMS) * len(exp.SCENARIOS)
    low = find_claim(found, "table2.1/al_below/ours-low/random-walk/1obj-multiroom")
    assert low["claim"] == "ours-low: shorter AL than random walk" and low["scenario"] == "1obj-multiroom"
    assert f"1obj-multiroom: ours-low: shorter AL than random walk: {low['verdict']}" in text
    # the two seeds' policies are two trainings, one file per seed
    assert {p.name for p in (shipped / "1obj-1scene").glob("ours-low-seed*.pt")} == {
        "ours-low-seed1.pt", "ours-low-seed2.pt"}


def test_worker_processes_train_what_one_process_trains(tables, tmp_path, monkeypatch):
    """`train_missing` in two spawned worker processes saves the same networks as in this one."""
    from vgpl_edu.experiments import reward_from_vision as exp

    from vgpl_edu.experiments import RunOptions

    weights = {}
    for workers in (1, 2):
        monkeypatch.setattr(exp.CHAPTER, "checkpoints", tmp_path / f"workers{workers}")
        monkeypatch.setattr(exp.CHAPTER, "shipped", tmp_path / "shipped")
        options = RunOptions(workers=workers)
        assert exp.train_missing("smoke", {"1obj-1scene": [tables]}, {"id": "test"}, (1,), options) == len(exp.TRAINED)
        assert exp.train_missing("smoke", {"1obj-1scene": [tables]}, {"id": "test"}, (1,), options) == 0  # cached
        weights[workers] = {m: exp.policy(m, "smoke", "1obj-1scene", [tables], {"id": "test"}, seed=1)[0]
                            for m in exp.TRAINED}
    for m in exp.TRAINED:
        one, two = weights[1][m].state_dict(), weights[2][m].state_dict()
        assert all(torch.equal(one[k], two[k]) for k in one), m


def test_mean_curve_over_seeds_after_the_warmup():
    """Windows that start before the warmup are left out (only successes can have ended there)."""
    from vgpl_edu.experiments import reward_from_vision as exp

    a = {"steps": [10, 20, 30, 40], "SR": [1.0, 0.2, None, 0.6], "AL": [5.0, 50.0, None, 30.0]}
    b = {"steps": [10, 20, 30, 40], "SR": [1.0, 0.4, 0.5, 0.8], "AL": [6.0, None, 20.0, 10.0]}
    curve = exp.mean_curve([a, b], warmup=10)
    assert curve["steps"] == [20, 30, 40] and curve["SR"] == [0.3, 0.5, 0.7] and curve["AL"] == [50.0, 20.0, 20.0]
    assert curve["SR_seeds"] == [[0.2, None, 0.6], [0.4, 0.5, 0.8]] and curve["warmup_steps"] == 10
    assert exp.mean_curve([a], warmup=0)["steps"] == [10, 20, 30, 40]


def test_claims_are_read_off_a_result():
    """The claims cell of notebook 01 is this method: verdicts are `compare` on the rows' per-seed
    values (SR's with the row's test episodes as `trials`), a claim against a trained method that is
    not above the random walk is "baseline did not learn", and the shifted sensor's claims are paired."""
    from vgpl_edu.experiments import reward_from_vision as exp
    from vgpl_edu.experiments.base import find_claim
    from vgpl_edu.utils.stats import BASELINE_DID_NOT_LEARN, compare

    def mean(values):
        got = [v for v in values if v is not None]
        return float(np.mean(got)) if got else None

    def row(method, scenario, al, sr):  # per-seed AL (None: no success) and SR, 30 test episodes a seed
        return {"method": method, "scenario": scenario, "AL": mean(al), "SR": mean(sr), "AL_seeds": list(al),
                "SR_seeds": list(sr), "episodes": 30}

    s, sh = "1obj-1scene", exp.SHIFTED
    curve = lambda *sr: {"curve": {"SR_seeds": [list(x) for x in sr]}}  # noqa: E731
    walk = row("random walk", s, (1400.0, 1500.0, 1600.0), (0.3, 0.3, 0.3))
    rows = [walk,
            row("ours-low", s, (28.0, 30.0, 32.0), (1.0, 1.0, 1.0)) | curve((0.2, 0.9), (0.3, 0.8), (0.25, 0.85)),
            row("ours-high", s, (38.0, 40.0, 42.0), (0.3, 0.4, 0.35)),
            row("RF1", s, (1000.0, 1600.0, 2200.0), (0.6, 0.7, 0.8)) | curve((0.0, 0.1), (0.0, 0.0), (0.0, 0.0)),
            row("RF2", s, (None, None, None), (0.0, 0.0, 0.0)),
            walk | {"scenario": sh},
            row("ours-low", sh, (150.0, 200.0, 250.0), (1.0, 1.0, 1.0)),
            row("ours-high", sh, (20.0, 45.0, 70.0), (0.3, 0.4, 0.35))]
    result = {"rows": rows, "ablation": [row("RF1-detector", s, (20.0, None, None), (0.03, 0.0, 0.0))],
              "dissertation": []}
    found = exp.TABLE_2_1.claims(result)
    assert {c["scenario"] for c in found} == {s}  # no other scenario has rows
    verdicts = {c["id"]: c["verdict"] for c in found}
    assert verdicts == {
        f"table2.1/al_below/ours-low/random-walk/{s}": "holds",
        f"table2.1/sr_above/ours-high/random-walk/{s}": "not separated at this budget",
        f"table2.1/al_below/ours-low/RF1/{s}": "holds",  # RF1 learned: its SR is above the random walk's
        f"table2.1/sr_above/RF1/random-walk/{s}": "holds",
        f"table2.1/sr_above/RF2/random-walk/{s}": "does not hold",
        f"table2.1/al_above/ours-high/ours-low/{s}": "holds",
        f"table2.1/sr_above/RF1/RF1-detector/{s}": BASELINE_DID_NOT_LEARN,  # far above a method that learned nothing
        f"table2.1/learns_faster/ours-low/RF1/{s}": "holds"}
    gated = find_claim(found, f"table2.1/sr_above/RF1/RF1-detector/{s}")
    assert gated["baseline_vs_random"] == "does not hold" and gated["effect"] > 0.5
    assert find_claim(found, f"table2.1/al_below/ours-low/RF1/{s}")["baseline_vs_random"] == "holds"
    expected = compare([0.6, 0.7, 0.8], [0.3, 0.3, 0.3], trials=30)
    assert find_claim(found, f"table2.1/sr_above/RF1/random-walk/{s}") == {
        "id": f"table2.1/sr_above/RF1/random-walk/{s}", "table": "table2.1", "scenario": s,
        "claim": "RF1: higher SR than random walk", "verdict": "holds", "dissertation": "does not hold",
        "effect": round(expected.effect, 4), "effect_ci": [round(v, 4) for v in expected.effect_ci]}
    # a method that never succeeds has the longer AL (no effect to give)
    assert exp.row_verdict(row("a", s, (None, None), (0.0, 0.0)), row("b", s, (9.0, 11.0), (1.0, 1.0)), "AL",
                           higher=False) == "does not hold"
    assert find_claim(found, f"table2.1/sr_above/RF2/random-walk/{s}")["effect"] == -0.3
    sensor = exp.sensor_claims(result)
    assert {c["id"]: c["verdict"] for c in sensor} == {
        "table2.1/shifted_al_above/random-walk": "not separated at this budget",  # the same walks: no difference
        "table2.1/shifted_al_above/ours-low": "holds",
        "table2.1/shifted_al_above/ours-high": "not separated at this budget"}
    low = find_claim(sensor, "table2.1/shifted_al_above/ours-low")
    assert low["AL"] == [30.0, 200.0] and low["effect"] == 170.0
    # the same models measured twice: paired, which separates a steady shift that two methods' spread would hide
    before, after = row("m", s, (30.0, 40.0, 50.0), (1.0,) * 3), row("m", sh, (37.0, 47.0, 57.0), (1.0,) * 3)
    assert exp.row_compare(after, before, "AL", paired=True).verdict == "holds"
    assert exp.row_compare(after, before, "AL").verdict == "not separated at this budget"
    text = exp.format_claims(found)
    assert "1obj-1scene: RF2: higher SR than random walk: does not hold (dissertation: does not hold); effect" in text
