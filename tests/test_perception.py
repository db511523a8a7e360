"""The three perception modules reach a stated accuracy on held-out demonstrations."""
import pytest
import torch

from vgpl_edu.demos import demonstrate
from vgpl_edu.demos.demonstrator import record
from vgpl_edu.demos.perception import PerceptionConfig, evaluate_perception, train_perception
from vgpl_edu.graphs.precedence import build_precedence_graph, edge_precision_recall

FLOORS = {"action_frames": 0.85, "object": 0.85, "state_before": 0.7, "state_after": 0.7}  # held-out shares


@pytest.fixture(scope="module")
def stacking():
    torch.set_num_threads(1)
    train = [record(demonstrate("stacking", s)) for s in range(16)]
    held = [record(demonstrate("stacking", 10_000 + s)) for s in range(4)]
    return train, held, train_perception(train, PerceptionConfig(epochs_crops=12))


def test_perception_beats_its_floors_on_held_out_demonstrations(stacking):
    _, held, perception = stacking
    accuracy = evaluate_perception(perception, held)
    for name, floor in FLOORS.items():
        assert accuracy[name] >= floor, (name, accuracy)
    assert accuracy["segments_recall"] >= 0.8


def test_graph_from_perceived_quads_keeps_the_true_edges(stacking):
    train, _, perception = stacking
    truth = build_precedence_graph([v.quads for v in train])
    perceived = build_precedence_graph([perception.perceive(v.frames)[0] for v in train], min_count=4)
    precision, recall = edge_precision_recall(perceived, truth)
    assert precision >= 0.8 and recall >= 0.8, (precision, recall, sorted(perceived.edges))
