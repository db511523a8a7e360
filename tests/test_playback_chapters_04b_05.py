"""The playback helpers of notebooks 04b and 05: chapter 5.4.2's episode beside its baseline
(`experiments.grg_search`: the baseline shown, one test episode, the options and GRG plans per step)
and chapter 6.1's recorded rollouts as step records (`experiments.vln`: the most attended words)."""
import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from vgpl_edu.agents import vln as vln_agent
from vgpl_edu.agents.grg_search import GRGSearchConfig
from vgpl_edu.envs import vln as world, vln_data
from vgpl_edu.envs.vln_batch import VLNBatch
from vgpl_edu.experiments import grg_search as G
from vgpl_edu.experiments import vln as V
from vgpl_edu.experiments.vln import playback as VP
from vgpl_edu.graphs.grg import GoalsRelationalGraph
from vgpl_edu.language import SPECIALS, Vocabulary
from vgpl_edu.playback import StepRecord
from conftest import model_sandbox

CELL = ("unseen rooms", "unseen goals")


# ---------------------------------------------------------------- chapter 5.4.2
def test_the_baseline_shown_is_the_tables_where_its_model_is_shipped(tmp_path, monkeypatch):
    model_sandbox(tmp_path, monkeypatch, G)
    assert G.playback_baseline("rooms", "lesson") == "Random"  # nothing shipped in the sandbox
    folder = G.CHAPTER.shipped_root / "lesson"
    folder.mkdir(parents=True)
    (folder / f"{G.model_name('SCENE PRIORS', 'rooms', 1)}.pt").write_bytes(b"")
    assert G.playback_baseline("rooms", "lesson") == "SCENE PRIORS"
    assert G.playback_baseline("rooms", "lesson", seed=5) == "Random"  # another seed's model is not shipped
    assert G.playback_baseline("houses", "lesson") == "Random"
    (folder / f"{G.model_name('HRL', 'houses', 1)}.pt").write_bytes(b"")
    assert G.playback_baseline("houses", "lesson") == "HRL"
    with pytest.raises(ValueError, match="setting"):
        G.playback_baseline("kitchen", "lesson")


def test_the_repositorys_lesson_models_give_scene_priors():
    assert G.playback_baseline("rooms", "lesson") == ("SCENE PRIORS" if (
        G.CHAPTER.shipped_root / "lesson" / "rooms-SCENE_PRIORS-seed1.pt").exists() else "Random")


def _stub_agent(method: str, grg: GoalsRelationalGraph, categories: list[str]):
    """What `grg_plans` reads of an agent: its method's flags, its nodes and its GRG."""
    return SimpleNamespace(cfg=GRGSearchConfig(method=method), grg=grg,
                           nodes=SimpleNamespace(categories=categories, node=categories.index))


def test_grg_plans_by_hand():
    categories = ["sofa", "tv", "fridge"]  # nodes 0..2, node 3 "random"
    grg = GoalsRelationalGraph(4, 5)
    for _ in range(20):
        grg.record(0, {1: 1})  # the tv appears at once while approaching the sofa
        grg.record(3, {0: 2})  # and the sofa soon while walking at random
    agent = _stub_agent("hrl-grg", grg, categories)
    plans = G.grg_plans(agent, "tv", ["random", "sofa", "tv", "fridge", "sofa"])
    assert plans == [("random", "sofa", "tv"), ("sofa", "tv"), ("tv",), None, ("sofa", "tv")]
    assert G.grg_plans(_stub_agent("h-dqn", grg, categories), "tv", ["sofa", "tv"]) == [None, None]  # HRL: no GRG
    assert G.grg_plans(agent, "tv", []) == []
    assert [G.option_name(s) for s in ("random", "sofa")] == ["random", "approach sofa"]


@pytest.fixture(scope="module")
def random_episode():
    """Random's test episode 0 of the unseen rooms' unseen goals at smoke (Random needs no model)."""
    return G.cell_episode("Random", "rooms", CELL, "smoke", seed=1, k=0)


def test_cell_episode_runs_the_cells_fixed_task(random_episode):
    record, labels = random_episode
    task = G.setting_task(G.SETTINGS["rooms"]["cells"][CELL], "smoke")
    first = task.test_tasks(G.RoomScale.at("smoke").tests, G.TEST_SEED)[0]
    assert labels is None  # a flat method has no sub-goals
    assert (record.house, record.target, record.path[0]) == (first["house"], first["target"], first["start"])
    assert record.seed == 1 and len(record.path) == record.steps + 1 <= task.max_steps + 1
    again, _ = G.cell_episode("Random", "rooms", CELL, "smoke", seed=1, k=0)
    assert again.path == record.path  # seeded
    with pytest.raises(ValueError, match="k must be in"):
        G.cell_episode("Random", "rooms", CELL, "smoke", seed=1, k=10_000)


def test_search_playback_of_an_episode(random_episode):
    record, _ = random_episode
    task = G.setting_task(G.SETTINGS["rooms"]["cells"][CELL], "smoke")
    recs = G.search_playback(task, record)
    assert [r.where for r in recs] == record.path and all(isinstance(r, StepRecord) for r in recs)
    assert [r.t for r in recs] == list(range(len(record.path))) and recs[0].action is None
    assert all(r.option is None and r.grg_path is None for r in recs)
    assert recs[-1].success == record.success
    ids = task.tasks[record.house].context.goals(record.target)[0]
    assert recs[0].map.goals == tuple(int(i) for i in ids) and recs[0].map.target == record.target
    assert set(recs[0].views) == {"rgb", "semantic", "depth"} and recs[0].phi is not None

    labels = ["random"] * 2 + ["sofa"] * (record.steps - 2)  # one sub-goal per action
    grg = GoalsRelationalGraph(3, 5)
    agent = _stub_agent("hrl-grg", grg, ["sofa", record.target])
    recs = G.search_playback(task, record, labels, agent, max_steps=3)
    assert len(recs) == 4  # t = 0 shows the first option
    assert [r.option for r in recs] == ["random", "random", "random", "approach sofa"]
    assert [r.grg_path for r in recs] == [None] * 4  # an empty GRG plans nothing: C(tau*) = 0
    with pytest.raises(ValueError, match="one per action"):
        G.search_playback(task, record, labels[:-1])
    with pytest.raises(ValueError, match="house"):
        G.search_playback(task, dataclasses.replace(record, house=len(task.tasks)))


# ---------------------------------------------------------------- chapter 6.1
def test_attended_words_by_hand():
    vocab = Vocabulary([*SPECIALS, "left", "sofa", "stop"])  # ids 3, 4, 5
    tokens = [3, 4, 5, 2, 0, 0]  # "left sofa stop <eos>", padding
    beta = [0.1, 0.5, 0.15, 0.2, 0.9, 0.0]
    assert V.attended_words(tokens, beta, vocab) == [("sofa", 0.5), ("<eos>", 0.2), ("stop", 0.15)]
    assert V.attended_words(tokens, beta, vocab, top=10)[-1] == ("left", 0.1)  # padding never counts
    assert V.attended_words(tokens, beta, vocab, top=1) == [("sofa", 0.5)]
    with pytest.raises(ValueError, match="same length"):
        V.attended_words(tokens, beta[:-1], vocab)
    with pytest.raises(ValueError, match="top"):
        V.attended_words(tokens, beta, vocab, top=0)


@pytest.fixture(scope="module")
def vln_route():
    data, vocab = vln_data.load_dataset("smoke"), vln_data.load_vocab("smoke")
    return data["val_unseen"][0], vocab


def _untrained(vocab, model: str) -> vln_agent.VLNAgent:
    torch.manual_seed(0)
    return vln_agent.VLNAgent(len(vocab), world.FEATURE_DIM + world.ANGLE_DIM, vln_agent.VLNConfig(model=model)).eval()


def test_playback_records_of_the_experts_rollout_end_with_its_stop(vln_route):
    route, vocab = vln_route
    batch = VLNBatch([route], vocab)
    with torch.no_grad():
        out = vln_agent.rollout(_untrained(vocab, "hierarchical"), batch, "teacher", record=True)
    recs = V.playback_records(batch, out["trace"])
    assert [r.where for r in recs] == [*route.path, route.goal]  # the expert's path, then its STOP at the goal
    assert recs[-1].action == "stop" and recs[-1].success and not recs[0].success
    assert all(r.option.count("'") == 6 for r in recs)  # three quoted words each
    alive = [t for t in out["trace"] if t["alive"][0]]
    first = V.attended_words(batch.instruction[0], alive[0]["words"][0], vocab)[0]
    assert recs[1].option.startswith(f"'{first[0]}' {first[1]:.2f}")
    assert recs[0].option == recs[1].option  # the start shows the first decision's words
    last = V.attended_words(batch.instruction[0], alive[-1]["words"][0], vocab)[0]
    assert recs[-1].option.startswith(f"'{last[0]}' {last[1]:.2f}")  # the STOP's
    assert all(r.option is None for r in V.playback_records(batch, out["trace"], top_words=None))
    with pytest.raises(ValueError, match="moves"):
        V.playback_records(batch, out["trace"][1:])
    with pytest.raises(ValueError, match="b must be"):
        V.playback_records(batch, out["trace"], b=1)


def test_playback_records_of_a_greedy_rollout(vln_route):
    route, vocab = vln_route
    batch = VLNBatch([route], vocab)
    with torch.no_grad():
        out = vln_agent.rollout(_untrained(vocab, "follower"), batch, "greedy", record=True)
    recs = V.playback_records(batch, out["trace"], top_words=None)
    traj = batch.trajectory(0)
    stopped = int([t for t in out["trace"] if t["alive"][0]][-1]["action"][0]) == 0
    assert [r.where for r in recs] == traj + traj[-1:] * stopped
    assert (recs[-1].action == "stop") == stopped
    assert recs[-1].success == bool(batch.metrics()[0]["success"])
    assert np.isclose(recs[0].map.headings[0], route.start_theta)


def test_contrast_route_picks_by_its_rule(vln_route, monkeypatch):
    route, vocab = vln_route
    outcomes = {}
    monkeypatch.setattr(VP, "evaluate_routes", lambda agent, batch: [{"success": float(s)} for s in outcomes[agent]])
    agents, routes = {"hierarchical": "h", "follower": "f"}, [route] * 4
    for h, f, shown in [([0, 1, 1, 0], [0, 1, 0, 1], 2),  # the first agent alone succeeds at 2
                        ([0, 1, 0, 0], [0, 1, 0, 1], 3),  # else the second alone, at 3
                        ([0, 1, 0, 0], [0, 1, 0, 0], 1),  # else both, at 1
                        ([0, 0, 0, 0], [0, 0, 0, 0], 0)]:  # else route 0
        outcomes.update(h=h, f=f)
        index, success = V.contrast_route(agents, routes, vocab)
        assert index == shown and success == {"hierarchical": [bool(v) for v in h], "follower": [bool(v) for v in f]}
    with pytest.raises(ValueError, match="two named agents"):
        V.contrast_route({"h": "h"}, routes, vocab)
    with pytest.raises(ValueError, match="no route"):
        V.contrast_route(agents, [], vocab)


def test_attention_shifts_count_a_change_only_past_the_margin():
    vocab = vln_data.load_vocab("smoke")
    tokens = np.array([vocab.index["sofa"], vocab.index["stop"], vocab.eos_id, vocab.pad_id])
    betas = np.array([[0.50, 0.48, 0.02, 0.0], [0.48, 0.50, 0.02, 0.0], [0.10, 0.85, 0.05, 0.0],
                      [0.80, 0.15, 0.05, 0.0]])
    s = V.attention_shifts(tokens, betas, vocab)
    assert s["top"] == ["sofa", "stop", "stop", "sofa"] and s["flips"] == [1, 3] and s["changes"] == [3]
    np.testing.assert_allclose(s["moved"], [0.02, 0.38, 0.70])
    assert V.attention_shifts(tokens, betas, vocab, margin=0.0)["changes"] == [1, 3]
