"""Chapter 2's object recognition module: Eq. 2.1 by hand, boxes, the data set, learning."""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import torch

import vgpl_edu.envs  # noqa: F401 - registers the envs
from vgpl_edu.rewards import DetectorAreaTable, IncrementalAreaReward, reward_sequence
from vgpl_edu.vision import (DatasetConfig, DetectorConfig, SiameseDetector, Trunk, TrunkConfig, box_from_pixels,
                             box_iou, box_to_pixels, build_dataset, detection_loss, detector_area_table,
                             evaluate_detector, load_detector, make_splits, object_crops, pretrain_trunk,
                             save_detector, train_detector)
from vgpl_edu.world import CameraConfig, Scene, bounding_boxes, generate_house, label_of, render
from vgpl_edu.world.camera import BACKGROUND_COLOR, instance_appearance

CAM = CameraConfig()


# ---------------------------------------------------------------- Eq. 2.1 and boxes by hand
def test_detection_loss_by_hand():
    # pair 0: positive, p = sigmoid(0) = 1/2, box off by (0.1, 0, 0, 0.2) -> ||db||^2 = 0.05
    # pair 1: negative, p = sigmoid(ln 3) = 3/4; its box is ignored however far off
    logits = torch.tensor([0.0, math.log(3.0)])
    labels = torch.tensor([1.0, 0.0])
    pred = torch.tensor([[0.5, 0.5, 0.2, 0.2], [0.9, 0.9, 0.9, 0.9]], requires_grad=True)
    true = torch.tensor([[0.4, 0.5, 0.2, 0.4], [0.0, 0.0, 0.0, 0.0]])
    by_hand = -math.log(0.5) - math.log(1 - 0.75) + 0.5 * 0.05  # = 3 ln 2 + 0.025
    total = detection_loss(logits, pred, labels, true, box_weight=0.5, reduction="sum")
    assert float(total.detach()) == pytest.approx(by_hand, abs=1e-6)
    mean = detection_loss(logits, pred, labels, true)
    assert float(mean.detach()) == pytest.approx(by_hand / 2, abs=1e-6)
    mean.backward()
    assert torch.all(pred.grad[1] == 0)  # no box loss on a negative
    assert torch.allclose(pred.grad[0], 0.5 * 2 * (pred[0] - true[0]).detach() / 2)
    bce_only = detection_loss(logits, pred, labels, true, box_weight=0.0, reduction="sum")
    assert float(bce_only.detach()) == pytest.approx(3 * math.log(2))
    with pytest.raises(ValueError, match="reduction"):
        detection_loss(logits, pred, labels, true, reduction="max")


def test_box_iou_by_hand():
    a = np.array([0.5, 0.5, 0.4, 0.4])  # x in [0.3, 0.7], y in [0.3, 0.7]
    b = np.array([0.6, 0.5, 0.4, 0.4])  # x in [0.4, 0.8]: overlap 0.3 x 0.4 = 0.12, union 0.2
    assert box_iou(a, b) == pytest.approx(0.6)
    assert box_iou(a, a) == pytest.approx(1.0)
    assert box_iou(a, np.array([0.1, 0.1, 0.1, 0.1])) == 0.0  # disjoint
    assert box_iou(np.zeros(4), np.zeros(4)) == 0.0  # empty boxes
    assert box_iou(np.stack([a, a]), np.stack([b, a])) == pytest.approx([0.6, 1.0])


def test_box_conversions_by_hand():
    # pixels x0 = 10, y0 = 12, w = 20, h = 6 in a 64 x 48 image: centre (20, 15)
    box = box_from_pixels([10, 12, 20, 6], 64, 48)
    assert box == pytest.approx([20 / 64, 15 / 48, 20 / 64, 6 / 48])
    assert box_to_pixels(box, 64, 48) == pytest.approx([10, 12, 20, 6])


# ---------------------------------------------------------------- the data set
@pytest.fixture(scope="module")
def small_ds():
    return build_dataset((0,), 80, (1000, 1001, 1002), np.random.default_rng(0))


def test_balanced_pairs(small_ds):
    ds = small_ds
    assert len(ds) > 40 and ds.labels.mean() == 0.5
    # each positive's category has a matched negative: neither input alone gives the answer
    pos, neg = sorted(ds.category[ds.labels == 1]), sorted(ds.category[ds.labels == 0])
    assert pos == neg
    assert ds.views.dtype == np.uint8 and ds.views.shape[1:] == (CAM.height, CAM.width, 3)
    assert ds.targets.shape[1:] == (CAM.height, CAM.width, 3)


def test_target_instance_differs_from_the_scene(small_ds):
    house = generate_house(0)
    for cat, inst in small_ds.target_keys:
        scene_instances = [o.instance for o in house.objects if o.category == cat]
        assert scene_instances and inst not in scene_instances
        target_color = instance_appearance(cat, inst)[0]
        for s in scene_instances:
            assert np.abs(instance_appearance(cat, s)[0] - target_color).max() > 1.0  # a visibly other tint


def test_target_images_show_the_object_alone(small_ds):
    for img in small_ds.targets:
        for corner in (img[0, 0], img[0, -1], img[-1, 0], img[-1, -1]):
            assert tuple(corner) == BACKGROUND_COLOR
        assert (img != np.array(BACKGROUND_COLOR, np.uint8)).any(axis=-1).mean() > 0.03  # the object is there


def test_labels_match_ground_truth_visibility(small_ds):
    """Re-render every view from its pose: positives show the target, negatives do not."""
    ds = small_ds
    scene = Scene.from_house(generate_house(0))
    x, y, th, pitch = ds.view_pose.T
    sem = render(scene, CAM, x, y, th, pitch, rgb=False)["semantic"]
    assert np.array_equal(sem, ds.semantic)
    for i in range(len(ds)):
        s = sem[ds.view_index[i]]
        lab = label_of(ds.category[i])
        area = int((s == lab).sum())
        assert area == ds.area[i]
        if ds.labels[i] == 1:
            assert area >= 30
            assert ds.boxes[i] == pytest.approx(box_from_pixels(bounding_boxes(s, lab), CAM.width, CAM.height))
            assert np.all((ds.boxes[i] > 0) & (ds.boxes[i] <= 1))
        else:
            assert area == 0 and np.all(ds.boxes[i] == 0)


def test_splits_keep_houses_and_instances_apart():
    cfg = DatasetConfig(train_houses=(0,), test_houses=(100,), views_per_house=30)
    splits = make_splits(cfg)
    assert set(splits) == {"train", "held_out_houses", "unseen_instances"}
    assert set(splits["train"].view_house) == {"multi_room-0"}
    assert set(splits["held_out_houses"].view_house) == {"multi_room-100"}
    assert set(splits["unseen_instances"].view_house) == {"multi_room-0"}
    assert set(splits["train"].target_instance) <= set(cfg.train_instances)
    assert set(splits["held_out_houses"].target_instance) <= set(cfg.train_instances)
    assert set(splits["unseen_instances"].target_instance) <= set(cfg.unseen_instances)
    with pytest.raises(ValueError, match="train_houses and test_houses"):
        DatasetConfig(train_houses=(0, 1), test_houses=(1,))
    with pytest.raises(ValueError, match="instances"):
        DatasetConfig(train_instances=(3,))
    with pytest.raises(ValueError, match="views_per_house"):
        DatasetConfig(views_per_house=0)
    with pytest.raises(ValueError, match="test_houses: a house key"):
        DatasetConfig(test_houses=("attic-3",))
    assert DatasetConfig(train_houses=(2, "single_room-2"), test_houses=(5,)).train_houses == (
        "multi_room-2", "single_room-2")


def test_object_crops(small_ds):
    crops, labels = object_crops(small_ds)
    assert len(crops) == len(labels) > 0 and crops.shape[1:] == (CAM.height, CAM.width, 3)
    house_cats = {label_of(c) - 3 for c in generate_house(0).categories}
    assert set(labels.tolist()) <= house_cats


# ---------------------------------------------------------------- learning
# A small run (about 15 s on 2 cores): 8 training houses (4 multi-room, 4 single-room) x 250
# views, 2 held-out houses. Chance is 0.5 for accuracy and AUC (the pairs are balanced). Over
# seeds 0-4 this run reached, on unseen instances, accuracy 0.68-0.71 and AUC 0.75-0.78; on the
# held-out houses AUC 0.71-0.75 but accuracy only 0.60-0.68 (new houses shift the calibration
# of the 0.5 threshold, mostly towards "yes"). The lesson budget reaches accuracy 0.76 / AUC 0.84
# on held-out houses and 0.79 / 0.87 on unseen instances.
MARGINS = {  # split: (least accuracy, least AUC)
    "unseen_instances": (0.64, 0.70),
    "held_out_houses": (0.58, 0.68),
}


@pytest.fixture(scope="module")
def trained():
    torch.manual_seed(0)
    splits = make_splits(DatasetConfig(views_per_house=250))
    crops, labels = object_crops(splits["train"])
    trunk, pre = pretrain_trunk(crops, labels, TrunkConfig(epochs=5), quiet=True)
    before = {k: v.clone() for k, v in trunk.state_dict().items()}
    net, history = train_detector(splits["train"], trunk, DetectorConfig(epochs=16), quiet=True)
    return {"splits": splits, "net": net, "trunk_before": before, "history": history, "pretrain": pre}


def test_trunk_learned_categories(trained):
    assert trained["pretrain"]["crop_accuracy"] > 0.5  # over the 28-category catalog


def test_detector_beats_chance(trained):
    net, splits = trained["net"], trained["splits"]
    train = splits["train"]
    mean_box = train.boxes[train.labels == 1].mean(axis=0)
    for name, (least_accuracy, least_auc) in MARGINS.items():
        ds = splits[name]
        report = evaluate_detector(net, ds)
        assert report["n"] == len(ds) and report["n_positive"] == len(ds) // 2
        assert report["accuracy"] >= least_accuracy, (name, report)
        assert report["auc"] >= least_auc, (name, report)
        pos = ds.labels == 1
        baseline = box_iou(np.broadcast_to(mean_box, ds.boxes[pos].shape), ds.boxes[pos]).mean()
        assert report["mean_iou"] >= 1.5 * baseline, (name, report, baseline)  # boxes, not one mean box
        assert report["area_corr"] > 0.4, (name, report)
    losses = trained["history"]["loss"]
    assert losses[-1] < losses[0]


def test_trunk_stays_frozen(trained):
    net = trained["net"]
    after = net.trunk.state_dict()
    assert after.keys() == trained["trunk_before"].keys()
    for k, v in trained["trunk_before"].items():
        assert torch.equal(v, after[k]), k
    assert not any(p.requires_grad for p in net.trunk.parameters())
    assert all(p.requires_grad for n, p in net.named_parameters() if not n.startswith("trunk."))


def test_checkpoint_round_trip(trained, tmp_path):
    net, ds = trained["net"], trained["splits"]["held_out_houses"]
    path = save_detector(tmp_path / "detector.pt", net, TrunkConfig(epochs=5))
    back = load_detector(path)
    assert isinstance(back, SiameseDetector) and back.cfg == net.cfg
    p1, b1 = net.detect(ds.views[:16], ds.targets[:1])
    p2, b2 = back.detect(ds.views[:16], ds.targets[:1])
    assert np.allclose(p1, p2) and np.allclose(b1, b2)
    (tmp_path / "bad.pt").write_bytes(b"not a checkpoint")
    (tmp_path / "bad.json").write_text("{}")
    with pytest.raises(ValueError, match="bad.pt"):
        load_detector(tmp_path / "bad.pt")


def test_detector_area_table_on_an_env(trained, single_house):
    """The detector's per-pose areas drive the incremental reward of an env episode."""
    net = trained["net"]
    env = gym.make("vgpl/ObjectSearch-v0", house=single_house, target="toilet", backend="tabulated",
                   observation=("depth10",))
    assert detector_area_table(net, env).targets == ("toilet",)  # the env's targets by default
    table = detector_area_table(net, env, targets=("toilet", "trash_can"))
    assert isinstance(table, DetectorAreaTable) and table.targets == ("toilet", "trash_can")
    areas = table.areas["toilet"]
    assert areas.shape == (len(env.unwrapped.lattice),) and (areas >= 0).all() and (areas <= 64 * 48).all()
    assert 0 < (areas > 0).mean() < 1  # detected at some poses, not at others
    hook = IncrementalAreaReward(1.0, area_source=table)
    env.close()
    env = gym.make("vgpl/ObjectSearch-v0", house=single_house, target="toilet", backend="tabulated",
                   observation=("depth10",), reward_fn=hook)
    _, info = env.reset(seed=0)
    pids, rewards = [info["pose_id"]], []
    for a in np.random.default_rng(0).integers(6, size=30):
        _, r, term, _, info = env.step(int(a))
        pids.append(info["pose_id"])
        rewards.append(r)
        if term:
            break
    assert rewards == pytest.approx(reward_sequence("ours", areas[pids])[1:])
    env.close()


def test_bad_detector_input():
    with pytest.raises(ValueError, match="box_weight"):
        DetectorConfig(box_weight=-1.0)
    with pytest.raises(ValueError, match="threshold"):
        DetectorConfig(threshold=1.5)
    with pytest.raises(ValueError, match="channels"):
        TrunkConfig(channels=(8, 8))
    net = SiameseDetector(Trunk(), (CAM.height, CAM.width))
    with pytest.raises(ValueError, match="images must be 48x64"):
        net.embed(np.zeros((1, 32, 32, 3), np.uint8))
    with pytest.raises(ValueError, match="crops"):
        pretrain_trunk(np.zeros((0, 48, 64, 3), np.uint8), np.zeros(0, np.int64))


def test_auc_by_hand():
    from vgpl_edu.vision.detector import roc_auc

    # positives 0.9, 0.4 vs negatives 0.4, 0.1: pairs won 1 + 1 + 1/2 (tie) + 1 = 3.5 of 4
    assert roc_auc(np.array([0.9, 0.4, 0.4, 0.1]), np.array([True, True, False, False])) == pytest.approx(0.875)
    assert np.isnan(roc_auc(np.array([0.3, 0.5]), np.array([True, True])))  # no negative
    # the rank formula equals the pairwise definition, ties included
    rng = np.random.default_rng(0)
    score, truth = rng.integers(0, 7, 300) / 7, rng.random(300) < 0.3
    pos, neg = score[truth], score[~truth]
    pairwise = ((pos[:, None] > neg).sum() + 0.5 * (pos[:, None] == neg).sum()) / (len(pos) * len(neg))
    assert roc_auc(score, truth) == pytest.approx(pairwise)
