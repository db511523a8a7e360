"""Chapter 4's approach policy: the attention mask, the 8-frame history, the schedule, learning."""
import numpy as np
import pytest
import torch

from vgpl_edu.agents import gaple as G
from vgpl_edu.envs.context import WorldContext
from vgpl_edu.evaluation import evaluate
from vgpl_edu.world.camera import CameraConfig
from vgpl_edu.world.catalog import label_of
from vgpl_edu.world.generate import generate_house
from vgpl_edu.world.physics import MotionConfig


@pytest.fixture(scope="module")
def room():
    h = generate_house(2, preset="single_room", room_types=("living_room",))
    return WorldContext.get(h, "nav6", MotionConfig(), CameraConfig())


def test_attention_mask():
    sem = np.array([[label_of("tv"), 0], [label_of("sofa"), label_of("tv")]], np.uint8)
    assert G.attention_mask(sem, "tv").tolist() == [[1.0, 0.0], [0.0, 1.0]]


def test_config_flags_are_checked():
    with pytest.raises(ValueError, match="segmentation"):
        G.ApproachConfig(segmentation="noisy")
    with pytest.raises(ValueError, match="depth=None"):
        G.ApproachConfig(pixel=True)
    with pytest.raises(ValueError, match="block_target"):
        G.ApproachConfig(block_target=True)
    assert G.ApproachConfig(segmentation="predicted", depth="predicted").needs_prediction


def test_tables_and_the_8_frame_history(room):
    cfg = G.ApproachConfig()
    tables = G.ApproachTables(cfg, [G.HouseViews(room, ("tv", "sofa"))])
    P = len(room.lattice)
    assert tables.mask.shape == (2 * P, 10, 10) and tables.depth.shape == (P, 10, 10)
    tv = label_of("tv")
    assert tables.share[:P] == pytest.approx((room.table.semantic == tv).mean(axis=(1, 2)))
    assert tables.depth.max() <= 1.0
    env = tables.env(3, max_steps=50)
    obs, info = env.reset(seed=0, options={"house": [0, 0, 0], "target": ["tv", "sofa", "tv"]})
    inputs = G.ApproachInputs(3, tables)
    inputs.start(info)
    x = inputs.tensors()
    assert x["mask"].shape == (3, 8, 10, 10) and x["depth"].shape == (3, 8, 10, 10)
    first = x["mask"][1, -1].clone()
    assert all(torch.equal(x["mask"][1, f], first) for f in range(8))  # the first frame repeated
    sofa_row = tables.task_offset[1] + info["pose_id"][1]
    assert torch.equal(first, torch.from_numpy(tables.mask[sofa_row]))
    obs, r, term, trunc, info = env.step(np.array([4, 4, 4]))  # rotate: a new view
    inputs.push(info)
    x2 = inputs.tensors()
    assert torch.equal(x2["mask"][1, -2], first)  # the history moved on by one
    assert torch.equal(x2["mask"][1, -1], torch.from_numpy(tables.mask[tables.task_offset[1] + info["pose_id"][1]]))
    env.close()


def test_least_trained_pair():
    rng = np.random.default_rng(0)
    assert G.least_trained(np.array([5, 2, 9]), np.array([0, 0, 0]), rng) == 1
    assert G.least_trained(np.array([2, 2, 9]), np.array([1, 0, 0]), rng) == 1  # fewer running
    picks = {G.least_trained(np.array([3, 3, 3]), np.zeros(3, int), rng) for _ in range(50)}
    assert picks == {0, 1, 2}  # ties broken at random
    with pytest.raises(ValueError, match="one count per pair"):
        G.least_trained(np.array([1, 2]), np.array([0]), rng)


def test_schedule_trains_every_pair_equally(room):
    cfg = G.ApproachConfig(total_steps=3_000, num_envs=4, train_cap=20, seed=0)
    tables = G.ApproachTables(cfg, [G.HouseViews(room, ("tv", "sofa", "houseplant"))])
    _, record = G.train_approach(cfg, tables, quiet=True)
    steps = np.array(list(record["pair_steps"].values()))
    assert steps.sum() == 3_000 and steps.max() - steps.min() <= 2 * cfg.train_cap


# GAPLE learning to approach in this room is tests/test_watch_it_learn.py's notebook 03 case (three seeds,
# each ending above where it began and above Random on the same starts).


def test_the_policy_forwards_only_the_running_envs(room):
    """`evaluate` marks which envs' counted episodes go on (`info["running"]`); the policy feeds only
    those through the network, with the inputs it would have given them in the full batch."""
    cfg = G.ApproachConfig(total_steps=10, seed=0)
    tables = G.ApproachTables(cfg, [G.HouseViews(room, ("tv", "sofa"))])
    net = G.build_net(cfg, tables)
    batches: list[int] = []
    net.register_forward_hook(lambda _m, args, kwargs, _out: batches.append(len(kwargs["mask"])), with_kwargs=True)
    rng = np.random.default_rng(1)
    tasks = [{"house": 0, "target": t, "start": int(p)} for t in ("tv", "sofa")
             for p in rng.choice(room.start_poses(t, "visible"), 6)]
    env = tables.env(len(tasks), max_steps=30)
    result = evaluate(G.ApproachPolicy(tables, net, seed=0), env, len(tasks), seed=0, tasks=tasks, progress=False)
    env.close()
    steps = np.array([r.steps for r in result.records])
    assert steps.min() < steps.max()  # some episodes end early, and the batch shrinks
    # step t forwards the episodes still running at t: as many as last longer than t
    assert batches == [int((steps > t).sum()) for t in range(steps.max())]
    inputs = G.ApproachInputs(3, tables)
    inputs.start({"pose_id": np.array([4, 9, 2]), "house": np.zeros(3, int), "target": np.array(["tv", "sofa", "tv"])})
    full, part = inputs.tensors(), inputs.tensors(np.array([2, 0]))
    assert all(torch.equal(part[k], full[k][[2, 0]]) for k in full)


def test_the_image_size_is_a_config_field(room):
    """`ApproachConfig.size`: chapter 5.4.2's rooms see 30 x 30 masks and depth through the same network."""
    cfg = G.ApproachConfig(size=30)
    tables = G.ApproachTables(cfg, [G.HouseViews(room, ("tv",))])
    assert tables.mask.shape[1:] == tables.depth.shape[1:] == (30, 30)
    coarse = G.ApproachTables(G.ApproachConfig(), [G.HouseViews(room, ("tv",))])
    assert np.allclose(tables.mask.reshape(-1, 10, 3, 10, 3).mean(axis=(2, 4)), coarse.mask, atol=1e-5)
    inputs = G.ApproachInputs(2, tables)
    inputs.start({"pose_id": np.array([0, 1]), "house": np.zeros(2, int), "target": np.array(["tv", "tv"])})
    logits, value = G.build_net(cfg, tables)(**inputs.tensors())
    assert logits.shape == (2, G.NUM_ACTIONS) and value.shape == (2,)
    with pytest.raises(ValueError, match="size must be a positive int"):
        G.ApproachConfig(size=0)
