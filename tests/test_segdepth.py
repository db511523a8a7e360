"""Chapter 4's segmentation + depth network: Eq. 4.1, the metrics, the data set and learning."""
import numpy as np
import pytest
import torch

from vgpl_edu.envs.context import WorldContext
from vgpl_edu.vision import segdepth as sd
from vgpl_edu.world.camera import CameraConfig
from vgpl_edu.world.catalog import label_of
from vgpl_edu.world.generate import generate_house
from vgpl_edu.world.physics import MotionConfig


def test_eq_4_1_by_hand():
    logits = torch.tensor([[[[2.0, 0.0]], [[0.0, 1.0]]]])  # (1, 2 classes, 1, 2 pixels)
    target = torch.tensor([[[0, 1]]])
    depth, depth_t = torch.tensor([[[1.0, 3.0]]]), torch.tensor([[[2.0, 3.0]]])
    ce = (-np.log(np.exp(2) / (np.exp(2) + 1)) - np.log(np.exp(1) / (np.exp(1) + 1))) / 2
    mse = (1.0 + 0.0) / 2
    assert sd.segdepth_loss(logits, target, depth, depth_t).item() == pytest.approx(ce + 0.01 * mse, rel=1e-6)
    assert sd.segdepth_loss(logits, target, depth, depth_t, lam=1.0).item() == pytest.approx(ce + mse, rel=1e-6)
    with pytest.raises(ValueError, match="depth_pred"):
        sd.segdepth_loss(logits, target, depth, depth_t[..., :1])


def test_iou_and_rmse_by_hand():
    truth = np.array([[0, 0, 1, 1], [2, 2, 2, 0]])
    pred = np.array([[0, 1, 1, 1], [2, 2, 0, 0]])
    conf = sd.confusion(pred, truth, num_classes=4)
    iou = sd.iou_per_class(conf)
    # class 0: TP 2 (pixels 0, 7), FP 1 (pixel 6), FN 1 (pixel 1) -> 2/4; class 1: TP 2, FP 1 -> 2/3; class 2: TP 2, FN 1 -> 2/3
    assert iou[:3] == pytest.approx([0.5, 2 / 3, 2 / 3])
    assert np.isnan(iou[3])  # absent from truth and prediction
    assert sd.mean_iou(conf) == pytest.approx((0.5 + 2 / 3 + 2 / 3) / 3)
    assert sd.rmse(np.array([1.0, 2.0, 4.0]), np.array([1.0, 0.0, 0.0])) == pytest.approx(np.sqrt(20 / 3))


def test_classes_round_trip_and_background():
    labels = np.array([0, 1, 2, label_of("sofa"), label_of("tv")], np.uint8)
    classes = sd.seg_classes(labels)
    assert classes.tolist() == [0, 0, 0, sd.SEG_CLASSES.index("sofa"), sd.SEG_CLASSES.index("tv")]
    assert sd.class_to_label(classes).tolist() == [0, 0, 0, label_of("sofa"), label_of("tv")]
    assert sd.background_share(np.array([[[0, 1], [5, 6]]])).tolist() == [0.5]


def test_network_shapes_and_config_errors():
    net = sd.SegDepthNet(sd.SegDepthConfig(channels=(8, 8, 8), aspp_channels=8))
    logits, depth = net(torch.zeros(2, 3, 48, 64))
    assert logits.shape == (2, sd.NUM_SEG_CLASSES, 48, 64) and depth.shape == (2, 48, 64)
    with pytest.raises(ValueError, match="channels"):
        sd.SegDepthConfig(channels=(8, 8))
    with pytest.raises(ValueError, match="max_background"):
        sd.build_segdepth_data([object()], max_background=0.0)


@pytest.fixture(scope="module")
def tiny_data():
    ctx = WorldContext.get(generate_house(2, preset="single_room", room_types=("living_room",)), "nav6", MotionConfig(),
                           CameraConfig())
    return sd.build_segdepth_data([ctx], per_house=160, seed=0)


def test_data_set_drops_background_views(tiny_data):
    assert len(tiny_data) == 160
    assert (sd.background_share(sd.class_to_label(tiny_data.classes)) <= 0.8).all()
    assert tiny_data.rgb.dtype == np.uint8 and tiny_data.depth.dtype == np.float32


def test_network_learns_on_a_tiny_set(tiny_data):
    cfg = sd.SegDepthConfig(channels=(16, 24, 32), aspp_channels=24, epochs=6, batch_size=16, seed=0)
    before = sd.evaluate_segdepth(sd.SegDepthNet(cfg), tiny_data)
    net, record = sd.train_segdepth(tiny_data, cfg, quiet=True)
    after = sd.evaluate_segdepth(net, tiny_data)
    assert record["loss"][-1] < 0.6 * record["loss"][0]  # the loss falls
    assert after["mIoU"] > 0.2 and after["mIoU"] > before["mIoU"] + 0.1
    assert after["rmse_m"] < before["rmse_m"]
    assert set(after["per_category"]) >= {"background", "sofa"}
