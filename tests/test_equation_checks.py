"""Issue 31: every equation function of the notebooks (chapters 2-6) takes the shapes its docstring
states and raises a ValueError (a TypeError for a wrong type) naming the argument otherwise, never
broadcasting silently; its labels are integer and in range, its weights, discounts and probabilities
in range. And the checks change no value: one valid call of each function gives, bit for bit, what
the code computed before them (`EXPECTED`)."""
from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
import torch
from torch import nn

from vgpl_edu import evaluation as ev, rewards
from vgpl_edu.agents import common, gaple, hiem, vln
from vgpl_edu.utils import checks
from vgpl_edu.agents import scene_priors as sp
from vgpl_edu.agents.graph_policy import GraphPolicy
from vgpl_edu.agents.option_critic import OCConfig, option_critic_losses
from vgpl_edu.graphs.grg import GoalsRelationalGraph
from vgpl_edu.graphs.precedence import build_precedence_graph, demo_edges
from vgpl_edu.vision.detector import detection_loss
from vgpl_edu.vision.segdepth import segdepth_loss
from vgpl_edu.world.catalog import label_of
from vgpl_edu.world.lattice import goal_poses


def T(*rows) -> torch.Tensor:
    return torch.tensor(rows, dtype=torch.float32)


INF = -math.inf


# ---------------------------------------------------------------- (d) valid calls: the values of before the checks
def valid_calls() -> dict:
    """One valid call (or a few) of each equation function, as plain JSON values."""
    def t(x):
        return x.detach().tolist() if torch.is_tensor(x) else np.asarray(x).tolist()

    out = {}
    online, target = T([1.0, 3.0, INF], [5.0, 2.0, 0.0]), T([10.0, 20.0, 30.0], [7.0, 8.0, 9.0])
    out["double_dqn_targets"] = t(common.double_dqn_targets(T(0.5, 1.0), T(0.9, 0.81), T(0.0, 1.0), online, target))
    out["extrinsic_target"] = t(common.extrinsic_target(T(0.0, 1.0, 0.5), T(0.0, 1.0, 0.0), 0.9, T(0.2, 0.5, 1.0),
                                                        T(1.0, 2.0, 3.0), T(2.0, 1.5, 4.0)))
    out["termination_loss"] = t(common.termination_loss(T(0.1, 0.6, 0.9), T(0.4, 0.2, 0.3), T(0.6, 0.9, 0.3), 0.01))
    out["n_step_returns"] = t(common.n_step_returns(T([1.0, 1.0], [2.0, 1.0], [3.0, 1.0]),
                                                    T([0.0, 0.0], [0.0, 1.0], [0.0, 0.0]), T(8.0, 4.0), 0.5))
    loss, parts = common.a2c_loss(T([0.1, -0.2, 0.3], [1.0, 0.0, -1.0]), T(1.0, 0.5), torch.tensor([2, 0]),
                                  T(3.0, -1.0), 0.01, 0.5)
    out["a2c_loss"] = [t(loss), parts]
    torch.manual_seed(0)
    net = nn.Linear(2, 1)
    with torch.no_grad():
        net.weight.copy_(T([0.5, -0.25])), net.bias.fill_(0.1)
    learner = common.Learner(net, 0.01, "rmsprop", target_update=10)
    x = T([1.0, 2.0], [0.0, -1.0], [3.0, 0.5])
    out["Learner.step"] = [learner.step(net(x).squeeze(1), T(0.3, -0.2, 1.0)), t(net.weight)]
    out["epsilon_greedy_choices"] = t(common.epsilon_greedy_choices(T([0.1, 0.9, 0.3], [0.5, 0.2, 0.1]), 0.5,
                                                                    np.random.default_rng(3), draws="coins_first"))
    q_low = T([1.0, 3.0, 2.0], [0.0, -1.0, 4.0])
    out["option_value"] = [t(hiem.option_value(q_low)),
                           t(hiem.option_value(q_low, T([0.5, 0.25, 0.25], [0.1, 0.2, 0.7])))]
    out["best_option_value"] = t(hiem.best_option_value(T([1.0, 3.0, INF], [INF, INF, INF]),
                                                        T([10.0, 20.0, 30.0], [1.0, 2.0, 3.0])))
    out["intrinsic_target"] = [t(hiem.intrinsic_target(T(0.0, 1.0), T(0.0, 1.0), 0.9, T([1.0, 4.0], [2.0, 0.5]))),
                               t(hiem.intrinsic_target(T(0.0, 0.5), T(0.0, 0.0), 0.9, T([1.0, 4.0], [2.0, 0.5]),
                                                       T([3.0, 1.0], [0.0, 1.0])))]
    out["alpha_schedule"] = hiem.alpha_schedule(150, 100, 100)
    out["option_critic_losses"] = {k: v.item() for k, v in _option_critic()().items()}
    out["detection_loss"] = [t(detection_loss(T(0.0, math.log(3.0)), T([0.5, 0.5, 0.2, 0.2], [0.9, 0.9, 0.9, 0.9]),
                                              T(1.0, 0.0), T([0.4, 0.5, 0.2, 0.4], [0.0, 0.0, 0.0, 0.0]), 0.5, "sum")),
                             t(detection_loss(T(0.3, -1.0), T([0.5, 0.5, 0.2, 0.2], [0.1, 0.1, 0.1, 0.1]),
                                              T(1.0, 0.0), T([0.4, 0.5, 0.2, 0.4], [0.0, 0.0, 0.0, 0.0])))]
    out["segdepth_loss"] = t(segdepth_loss(torch.tensor([[[[2.0, 0.0]], [[0.0, 1.0]]]]), torch.tensor([[[0, 1]]]),
                                           T([[1.0, 3.0]]), T([[2.0, 3.0]]), 0.1))
    sem = np.array([[label_of("tv"), 0], [1, label_of("tv")]], np.uint8)
    out["attention_mask"] = t(gaple.attention_mask(sem, "tv"))
    a_hat = sp.normalized_adjacency(np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]], np.float32))
    out["normalized_adjacency"] = t(a_hat)
    layer = sp.GCNLayer(a_hat, 2, 1)
    with torch.no_grad():
        layer.linear.weight.copy_(T([1.0, -1.0])), layer.linear.bias.fill_(0.5)
    out["GCNLayer.forward"] = t(layer(T([1.0, 0.0], [0.0, 1.0], [2.0, 0.0]).unsqueeze(0)))
    W = nn.Linear(2, 2, bias=False)
    with torch.no_grad():
        W.weight.copy_(T([1.0, 0.5], [0.0, 1.0]))
    w, c = vln.attend(T([1.0, 0.0]), T([2.0, 0.0], [0.0, 5.0], [1.0, 1.0]).unsqueeze(0), W,
                      torch.tensor([[True, True, False]]))
    out["attend"] = [t(w), t(c)]
    for model in vln.MODELS:
        agent, (tokens, views, cands, cmask) = _vln_agent(model), _vln_inputs()
        with torch.no_grad():
            u, u_mask = agent.encode_instruction(tokens)
            state = agent.initial_state(2)
            obs = {"views": views, "candidates": cands, "candidate_mask": cmask}
            logits, h, _, att = agent.step(u, u_mask, obs, state)
            rec = {"u": t(u), "u_mask": t(u_mask), "logits": t(logits), "h": t(h), "views": t(att["views"]),
                   "words": t(att["words"])}
            if model == "hierarchical":
                beta, u_tilde = agent.subgoal(u, u_mask, views, state["h"])
                h2, _, alpha = agent.low_level_step(u_tilde, views, state)
                rec["subgoal"] = [t(beta), t(u_tilde)]
                rec["low_level_step"] = [t(h2), t(alpha)]
            else:
                h2, _, alpha, beta = agent.follower_step(u, u_mask, views, state)
                rec["follower_step"] = [t(h2), t(alpha), t(beta)]
            rec["score_candidates"] = t(agent.score_candidates(cands, cmask, h))
        out[f"vln.{model}"] = rec
    out["vln.a2c_loss"] = t(vln.a2c_loss(_vln_rollout(), [{"success": True}, {"success": False}], 0.9))
    grg = _grg()
    out["GRG.weight"] = [grg.weight(0, 1), grg.weight(0, 2)]
    out["GRG.plan"] = list(grg.plan(0, 2))
    out["demo_edges"] = [list(e) for e in demo_edges(DEMO)]
    out["GraphPolicy.ready"] = sorted(GraphPolicy(build_precedence_graph([DEMO])).ready(
        {"cucumber": "peeled", "tomato": "whole"}, {"peel cucumber"}, None))
    records = _records()
    out["evaluation"] = [ev.success_rate(records), ev.spl(records), ev.average_discounted_reward(records, 0.9),
                         ev.average_steps(records), ev.average_minimal_steps(records), ev.success_within(records, 2)]
    out["goal_poses"] = t(goal_poses(np.array([0, 3, 9, 8, 1, 7, 2, 5], np.int32), 5))
    return out


def _vln_agent(model: str) -> vln.VLNAgent:
    torch.manual_seed(0)
    return vln.VLNAgent(7, 3, vln.VLNConfig(model=model, hidden=4, embedding=2, dropout=0.0)).eval()


def _vln_inputs():
    """tokens (2, 3), views (2, 4, 3), candidates (2, 2, 3) and their mask (2, 2)."""
    g = torch.Generator().manual_seed(1)
    return (torch.tensor([[3, 4, 0], [5, 0, 0]]), torch.randn(2, 4, 3, generator=g), torch.randn(2, 2, 3, generator=g),
            torch.tensor([[True, True], [True, False]]))


def _vln_rollout() -> dict:
    """What `vln.rollout` returns, by hand: B = 2 episodes of T = 3 steps."""
    return {"alive": np.array([[True, True, False], [True, True, True]]),
            "rewards": [np.array([0.5, 0.1]), np.array([-0.2, 0.3]), np.array([0.0, 0.4])],
            "values": [T(0.1, 0.2), T(0.3, -0.1), T(0.0, 0.5)], "log_probs": [T(-0.5, -1.0), T(-0.2, -0.7), T(0.0, -0.3)],
            "entropies": [T(0.6, 0.5), T(0.4, 0.6), T(0.0, 0.2)]}


def _grg() -> GoalsRelationalGraph:
    grg = GoalsRelationalGraph(3, 2, 0.9)
    grg.record(0, {1: 1, 2: 2}), grg.record(1, {2: 1}), grg.record(0, {1: 2})
    return grg


DEMO = [("cucumber", "whole", "peel", "peeled"), ("tomato", "whole", "cut", "chopped"),
        ("cucumber", "peeled", "cut", "chopped")]


def _records(**change) -> list[ev.EpisodeRecord]:
    rows = [(True, 4, 2), (True, 3, 3), (False, 10, 5), (True, 0, 0)]
    records = [ev.EpisodeRecord(0, 0, "cup", s, p, l, 0.0, 0.0) for s, p, l in rows]
    for key, value in change.items():
        setattr(records[0], key, value)
    return records


# Printed by `valid_calls()` on the untouched code (main at 0607249, before this issue's checks), as JSON:
# each must come out the same, bit for bit (floats compared with ==).
EXPECTED = json.loads("""
{
"double_dqn_targets": [18.5, 1.0],
"extrinsic_target": [1.0800000429153442, 1.0, 4.099999904632568],
"termination_loss": -0.14133332669734955,
"n_step_returns": [[3.75, 1.5], [5.5, 1.0], [7.0, 3.0]],
"option_critic_losses": {"critic": 2.682499885559082, "policy": 2.2988271713256836, "termination": -0.14824999868869781},
"a2c_loss": [2.133180618286133, {"policy_loss": 0.5802348852157593, "value_loss": 3.125,
    "entropy": 0.9554480314254761}],
"Learner.step": [0.18937502801418304, [[0.4000000059604645, -0.15000002086162567]]],
"epsilon_greedy_choices": [0, 2],
"option_value": [[3.0, 4.0], [1.75, 2.5999999046325684]],
"best_option_value": [20.0, 0.0],
"intrinsic_target": [[3.5999999046325684, 1.0], [0.8999999761581421, 0.949999988079071]],
"alpha_schedule": 0.5,
"detection_loss": [2.1044416427612305, 0.4463084638118744],
"segdepth_loss": 0.2700948715209961,
"attention_mask": [[1.0, 0.0], [0.0, 1.0]],
"normalized_adjacency": [[0.4999999701976776, 0.40824827551841736, 0.0], [0.40824827551841736,
    0.3333333134651184, 0.40824827551841736], [0.0, 0.40824827551841736, 0.4999999701976776]],
"GCNLayer.forward": [[[0.5458757877349854], [1.4663264751434326], [1.0458757877349854]]],
"attend": [[[0.8807970285415649, 0.11920291185379028, 0.0]], [[1.7615940570831299, 0.5960145592689514]]],
"vln.follower": {"u": [[[0.254346638917923, 0.2958502769470215, -0.052942223846912384,
    0.22655512392520905], [0.3716798424720764, 0.31554096937179565, -0.05954303592443466,
    0.18217210471630096], [0.32254770398139954, 0.3672697842121124, -0.03615318611264229,
    0.13364286720752716]], [[0.32376188039779663, 0.17297455668449402, -0.05907193943858147,
    0.19729511439800262], [0.3230939209461212, 0.319928377866745, -0.04401327669620514,
    0.19803833961486816], [0.3107951581478119, 0.37344250082969666, -0.03615318611264229,
    0.13364286720752716]]], "u_mask": [[true, true, false], [true, false, false]],
    "logits": [[0.2532857060432434, -0.07472382485866547], [-0.09855668991804123, -Infinity]],
    "h": [[-0.10586129873991013, -0.1511840969324112, 0.13908734917640686, 0.17255784571170807],
    [-0.04251006990671158, -0.15829452872276306, 0.12860769033432007, 0.15292242169380188]],
    "views": [[0.25, 0.25, 0.25, 0.25], [0.25, 0.25, 0.25, 0.25]], "words": [[0.5006804466247559,
    0.4993196427822113, 0.0], [1.0, 0.0, 0.0]], "follower_step": [[[-0.10586129873991013,
    -0.1511840969324112, 0.13908734917640686, 0.17255784571170807], [-0.04251006990671158,
    -0.15829452872276306, 0.12860769033432007, 0.15292242169380188]], [[0.25, 0.25, 0.25, 0.25], [0.25,
    0.25, 0.25, 0.25]], [[0.5006804466247559, 0.4993196427822113, 0.0], [1.0, 0.0, 0.0]]],
    "score_candidates": [[0.2532857060432434, -0.07472382485866547], [-0.09855668991804123, -Infinity]]},
"vln.hierarchical": {"u": [[[0.254346638917923, 0.2958502769470215, -0.052942223846912384,
    0.22655512392520905], [0.3716798424720764, 0.31554096937179565, -0.05954303592443466,
    0.18217210471630096], [0.32254770398139954, 0.3672697842121124, -0.03615318611264229,
    0.13364286720752716]], [[0.32376188039779663, 0.17297455668449402, -0.05907193943858147,
    0.19729511439800262], [0.3230939209461212, 0.319928377866745, -0.04401327669620514,
    0.19803833961486816], [0.3107951581478119, 0.37344250082969666, -0.03615318611264229,
    0.13364286720752716]]], "u_mask": [[true, true, false], [true, false, false]],
    "logits": [[-0.3450641334056854, 0.10365482419729233], [0.0755215585231781, -Infinity]],
    "h": [[0.054742176085710526, -0.07929718494415283, -0.12643255293369293, -0.14957958459854126],
    [0.008150813169777393, 0.05543545261025429, -0.14129693806171417, -0.1439698487520218]],
    "views": [[0.2255106419324875, 0.21636590361595154, 0.26484888792037964, 0.29327455163002014],
    [0.24436450004577637, 0.2333630472421646, 0.23059868812561035, 0.2916737496852875]],
    "words": [[0.5060166120529175, 0.4939834177494049, 0.0], [1.0, 0.0, 0.0]],
    "subgoal": [[[0.5060166120529175, 0.4939834177494049, 0.0], [1.0, 0.0, 0.0]], [[0.31230729818344116,
    0.3055771589279175, -0.05620291829109192, 0.20463064312934875], [0.32376188039779663,
    0.17297455668449402, -0.05907193943858147, 0.19729511439800262]]],
    "low_level_step": [[[0.054742176085710526, -0.07929718494415283, -0.12643255293369293,
    -0.14957958459854126], [0.008150813169777393, 0.05543545261025429, -0.14129693806171417,
    -0.1439698487520218]], [[0.2255106419324875, 0.21636590361595154, 0.26484888792037964,
    0.29327455163002014], [0.24436450004577637, 0.2333630472421646, 0.23059868812561035,
    0.2916737496852875]]], "score_candidates": [[-0.3450641334056854, 0.10365482419729233],
    [0.0755215585231781, -Infinity]]},
"vln.a2c_loss": 1.0695874691009521,
"GRG.weight": [0.6333333333333333, 0.3],
"GRG.plan": [[0, 1, 2], 0.31666666666666665],
"demo_edges": [["peel cucumber", "cut cucumber"]],
"GraphPolicy.ready": ["cut cucumber", "cut tomato"],
"evaluation": [0.75, 0.625, 0.596275, 2.3333333333333335, 1.6666666666666667, 0.75],
"goal_poses": [1, 2, 3, 5, 7]
}
""")


@pytest.fixture(scope="module")
def values() -> dict:
    return json.loads(json.dumps(valid_calls()))


@pytest.mark.parametrize("key", sorted(EXPECTED))
def test_a_valid_call_computes_what_it_did_before_the_checks(values, key):
    assert values[key] == EXPECTED[key]


# ---------------------------------------------------------------- (a)-(c) bad input: a named error
def _extrinsic(**change):
    args = dict(reward=T(0.0, 1.0, 0.5), done=T(0.0, 1.0, 0.0), gamma=0.9, beta_next=T(0.2, 0.5, 1.0),
                q_next_option=T(1.0, 2.0, 3.0), q_next_best=T(2.0, 1.5, 4.0))
    return lambda: common.extrinsic_target(**{**args, **change})


def _termination(**change):
    args = dict(term_next=T(0.1, 0.6, 0.9), q_next_option=T(0.4, 0.2, 0.3), v_next=T(0.6, 0.9, 0.3), margin=0.01)
    return lambda: common.termination_loss(**{**args, **change})


def _intrinsic(**change):
    args = dict(reward=T(0.0, 1.0), done=T(0.0, 1.0), gamma=0.9, q_next=T([1.0, 4.0], [2.0, 0.5]))
    return lambda: hiem.intrinsic_target(**{**args, **change})


def _option_critic(**change):
    args = dict(q=T([1.0, 0.5], [0.2, 0.4]), logits=T([[0.1, -0.3, 0.2], [0.0, 0.5, -0.5]], [[1.0, 0.0, 0.0], [0.3, 0.3, -0.2]]),
                term_next=T([0.25, 0.5], [0.9, 0.1]), q_next=T([2.0, 3.0], [1.0, 0.5]), q_next_target=T([2.0, 4.0], [0.5, 1.5]),
                option=torch.tensor([0, 1]), action=torch.tensor([1, 2]), reward=T(0.0, 1.0), done=T(0.0, 0.0),
                cfg=OCConfig(gamma=0.9, entropy_weight=0.01, termination_margin=0.01))
    return lambda: option_critic_losses(**{**args, **change})


def _double_dqn(**change):
    args = dict(reward=T(0.5, 1.0), discount=T(0.9, 0.81), done=T(0.0, 1.0), next_online=T([1.0, 3.0], [5.0, 2.0]),
                next_target=T([10.0, 20.0], [7.0, 8.0]))
    return lambda: common.double_dqn_targets(**{**args, **change})


def _returns(**change):
    args = dict(rewards=T([1.0, 1.0], [2.0, 1.0], [3.0, 1.0]), dones=T([0.0, 0.0], [0.0, 1.0], [0.0, 0.0]),
                bootstrap=T(8.0, 4.0), gamma=0.5)
    return lambda: common.n_step_returns(**{**args, **change})


def _a2c(**change):
    args = dict(logits=T([0.1, -0.2, 0.3], [1.0, 0.0, -1.0]), values=T(1.0, 0.5), actions=torch.tensor([2, 0]),
                returns=T(3.0, -1.0), entropy_weight=0.01, value_weight=0.5)
    return lambda: common.a2c_loss(**{**args, **change})


def _learner_step(**change):
    net = nn.Linear(2, 1)
    args = dict(q_taken=net(T([1.0, 2.0], [0.0, -1.0])).squeeze(1), target=T(0.3, -0.2))
    return lambda: common.Learner(net, 0.01).step(**{**args, **change})


def _epsilon_greedy(**change):
    args = dict(q=T([0.1, 0.9, 0.3], [0.5, 0.2, 0.1]), epsilon=0.5, rng=np.random.default_rng(3), draws="coins_first")
    return lambda: common.epsilon_greedy_choices(**{**args, **change})


def _detection(**change):
    args = dict(logits=T(0.0, 1.0), boxes_pred=T([0.5, 0.5, 0.2, 0.2], [0.9, 0.9, 0.9, 0.9]), labels=T(1.0, 0.0),
                boxes_true=T([0.4, 0.5, 0.2, 0.4], [0.0, 0.0, 0.0, 0.0]))
    return lambda: detection_loss(**{**args, **change})


def _segdepth(**change):
    args = dict(seg_logits=torch.tensor([[[[2.0, 0.0]], [[0.0, 1.0]]]]), seg_target=torch.tensor([[[0, 1]]]),
                depth_pred=T([[1.0, 3.0]]), depth_target=T([[2.0, 3.0]]), lam=0.01)
    return lambda: segdepth_loss(**{**args, **change})


def _attend(**change):
    W = nn.Linear(2, 2, bias=False)
    args = dict(query=T([1.0, 0.0]), keys=T([2.0, 0.0], [0.0, 5.0], [1.0, 1.0]).unsqueeze(0), W=W,
                mask=torch.tensor([[True, True, False]]))
    return lambda: vln.attend(**{**args, **change})


def _vln(model: str, method: str, **change):
    """A call of one of the VLN agent's equations, its inputs valid but for `change`."""
    agent = _vln_agent(model)
    tokens, views, cands, cmask = _vln_inputs()
    with torch.no_grad():
        u, u_mask = agent.encode_instruction(tokens)
    state = agent.initial_state(2)
    args = {"encode_instruction": dict(tokens=tokens),
            "follower_step": dict(u=u, u_mask=u_mask, views=views, state=state),
            "score_candidates": dict(candidates=cands, candidate_mask=cmask, h=state["h"]),
            "subgoal": dict(u=u, u_mask=u_mask, views=views, h_prev=state["h"]),
            "low_level_step": dict(u_tilde=state["h"], views=views, state=state)}[method]
    return lambda: getattr(agent, method)(**{**args, **change})


def _vln_a2c(gamma=0.9, metrics=None, **change):
    out = {**_vln_rollout(), **change}
    return lambda: vln.a2c_loss(out, [{"success": True}, {"success": False}] if metrics is None else metrics, gamma)


def _gcn(h):
    a_hat = sp.normalized_adjacency(np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]], np.float32))
    return lambda: sp.GCNLayer(a_hat, 2, 1)(h)


def _ready(states=None, done=None, held=None):
    policy = GraphPolicy(build_precedence_graph([DEMO]))
    return lambda: policy.ready({"cucumber": "peeled"} if states is None else states,
                                {"peel cucumber"} if done is None else done, held)


B1 = T([0.0], [1.0], [0.5])  # a (B, 1) column where (B,) = (3,) is asked for: it used to broadcast to (3, 3)

BAD: list[tuple[str, object, str, type]] = [
    # (case, the call, the argument its message starts with, the error)
    # Eq. 3.2
    ("extrinsic_target reward (B, 1)", _extrinsic(reward=B1), "reward", ValueError),
    ("extrinsic_target done (B, 1)", _extrinsic(done=B1), "done", ValueError),
    ("extrinsic_target beta_next (B, 1)", _extrinsic(beta_next=B1), "beta_next", ValueError),
    ("extrinsic_target q_next_option (B, 1)", _extrinsic(q_next_option=B1), "q_next_option", ValueError),
    ("extrinsic_target q_next_best (1,)", _extrinsic(q_next_best=T(1.0)), "q_next_best", ValueError),
    ("extrinsic_target gamma 5", _extrinsic(gamma=5.0), "gamma", ValueError),
    ("extrinsic_target gamma NaN", _extrinsic(gamma=math.nan), "gamma", ValueError),
    ("extrinsic_target gamma True", _extrinsic(gamma=True), "gamma", TypeError),
    ("extrinsic_target beta_next 1.5", _extrinsic(beta_next=T(0.2, 1.5, 1.0)), "beta_next", ValueError),
    ("extrinsic_target a list", _extrinsic(reward=[0.0, 1.0, 0.5]), "reward", TypeError),
    # Eq. 3.5
    ("termination_loss term_next (B, 1)", _termination(term_next=B1), "term_next", ValueError),
    ("termination_loss q_next_option (B, 1)", _termination(q_next_option=B1), "q_next_option", ValueError),
    ("termination_loss v_next (1,)", _termination(v_next=T(0.5)), "v_next", ValueError),
    ("termination_loss margin < 0", _termination(margin=-0.01), "margin", ValueError),
    ("termination_loss term_next 2", _termination(term_next=T(0.1, 2.0, 0.9)), "term_next", ValueError),
    # Eq. 3.6
    ("intrinsic_target gamma 5", _intrinsic(gamma=5), "gamma", ValueError),
    ("intrinsic_target reward (B, 1)", _intrinsic(reward=T([0.0], [1.0])), "reward", ValueError),
    ("intrinsic_target done (1,)", _intrinsic(done=T(0.0)), "done", ValueError),
    ("intrinsic_target q_next (B,)", _intrinsic(q_next=T(1.0, 2.0)), "q_next", ValueError),
    ("intrinsic_target q_next_online (B, A + 1)", _intrinsic(q_next_online=T([1.0, 2.0, 3.0], [1.0, 2.0, 3.0])),
     "q_next_online", ValueError),
    # Eq. 3.1 and V_h^e
    ("option_value policy (B, 1)", lambda: hiem.option_value(T([1.0, 3.0], [0.0, 4.0]), T([0.5], [0.5])), "policy",
     ValueError),
    ("option_value policy 1.5", lambda: hiem.option_value(T([1.0, 3.0], [0.0, 4.0]), T([1.5, 0.0], [0.5, 0.5])),
     "policy", ValueError),
    ("option_value q_low (B,)", lambda: hiem.option_value(T(1.0, 3.0)), "q_low", ValueError),
    ("best_option_value next_target (B, K + 1)",
     lambda: hiem.best_option_value(T([1.0, 3.0], [0.0, 4.0]), T([1.0, 3.0, 0.0], [0.0, 4.0, 0.0])), "next_target",
     ValueError),
    # alpha
    ("alpha_schedule episode -1", lambda: hiem.alpha_schedule(-1, 100, 10), "episode", ValueError),
    ("alpha_schedule decay 0", lambda: hiem.alpha_schedule(5, 0, 10), "decay_episodes", ValueError),
    ("alpha_schedule decay 2.5", lambda: hiem.alpha_schedule(5, 2.5, 10), "decay_episodes", TypeError),
    ("alpha_schedule delay -1", lambda: hiem.alpha_schedule(5, 100, -1), "delay_episodes", ValueError),
    # Option-Critic: Eq. 3.2 and 3.5 with its own policies
    ("option_critic_losses option (B, 1)", _option_critic(option=torch.tensor([[0], [1]])), "option", ValueError),
    ("option_critic_losses option 2 of 2", _option_critic(option=torch.tensor([0, 2])), "option", ValueError),
    ("option_critic_losses action 3 of 3", _option_critic(action=torch.tensor([3, 0])), "action", ValueError),
    ("option_critic_losses reward (B, 1)", _option_critic(reward=T([0.0], [1.0])), "reward", ValueError),
    ("option_critic_losses logits (B, W)", _option_critic(logits=T([0.1, 0.2], [0.3, 0.4])), "logits", ValueError),
    ("option_critic_losses q_next_target (B, W + 1)", _option_critic(q_next_target=T([2.0, 4.0, 1.0], [0.5, 1.5, 1.0])),
     "q_next_target", ValueError),
    # Eq. 5.2
    ("double_dqn_targets reward (B, 1)", _double_dqn(reward=T([0.5], [1.0])), "reward", ValueError),
    ("double_dqn_targets discount (1,)", _double_dqn(discount=T(0.9)), "discount", ValueError),
    ("double_dqn_targets done (B, 1)", _double_dqn(done=T([0.0], [1.0])), "done", ValueError),
    ("double_dqn_targets next_target (B, A + 1)", _double_dqn(next_target=T([1.0, 2.0, 3.0], [4.0, 5.0, 6.0])),
     "next_target", ValueError),
    ("double_dqn_targets discount 1.5", _double_dqn(discount=T(0.9, 1.5)), "discount", ValueError),
    ("double_dqn_targets a numpy reward", _double_dqn(reward=np.array([0.5, 1.0])), "reward", TypeError),
    ("Learner.step target (B, 1)", _learner_step(target=T([0.3], [-0.2])), "target", ValueError),
    # the n-step returns and the A2C loss (chapter 2)
    ("n_step_returns bootstrap (N, 1)", _returns(bootstrap=T([8.0], [4.0])), "bootstrap", ValueError),
    ("n_step_returns dones (n, 1)", _returns(dones=T([0.0], [0.0], [1.0])), "dones", ValueError),
    ("n_step_returns rewards (n,)", _returns(rewards=T(1.0, 2.0, 3.0)), "rewards", ValueError),
    ("n_step_returns gamma 1.5", _returns(gamma=1.5), "gamma", ValueError),
    ("a2c_loss values (B, 1)", _a2c(values=T([1.0], [0.5])), "values", ValueError),
    ("a2c_loss returns (B, 1)", _a2c(returns=T([3.0], [-1.0])), "returns", ValueError),
    ("a2c_loss float actions", _a2c(actions=T(2.0, 0.0)), "actions", ValueError),
    ("a2c_loss action 3 of 3", _a2c(actions=torch.tensor([3, 0])), "actions", ValueError),
    ("a2c_loss action -1", _a2c(actions=torch.tensor([-1, 0])), "actions", ValueError),
    ("a2c_loss entropy_weight < 0", _a2c(entropy_weight=-0.1), "entropy_weight", ValueError),
    ("a2c_loss value_weight < 0", _a2c(value_weight=-1.0), "value_weight", ValueError),
    # epsilon-greedy
    ("epsilon_greedy_choices epsilon 1.5", _epsilon_greedy(epsilon=1.5), "epsilon", ValueError),
    ("epsilon_greedy_choices epsilon (B + 1,)", _epsilon_greedy(epsilon=np.full(3, 0.1)), "epsilon", ValueError),
    ("epsilon_greedy_choices an int allowed mask",
     _epsilon_greedy(allowed=np.ones((2, 3), np.int64)), "allowed", ValueError),
    ("epsilon_greedy_choices allowed (B, K + 1)", _epsilon_greedy(allowed=np.ones((2, 4), bool)), "allowed",
     ValueError),
    # Eq. 2.1
    ("detection_loss labels (B, 1)", _detection(labels=T([1.0], [0.0])), "labels", ValueError),
    ("detection_loss logits (B, 1)", _detection(logits=T([0.0], [1.0])), "logits", ValueError),
    ("detection_loss boxes_pred (B, 3)", _detection(boxes_pred=T([0.5, 0.5, 0.2], [0.9, 0.9, 0.9])), "boxes_pred",
     ValueError),
    ("detection_loss boxes_true (1, 4)", _detection(boxes_true=T([0.4, 0.5, 0.2, 0.4])), "boxes_true", ValueError),
    ("detection_loss label 0.5", _detection(labels=T(0.5, 0.0)), "labels", ValueError),
    ("detection_loss box_weight < 0", _detection(box_weight=-1.0), "box_weight", ValueError),
    # Eq. 4.1
    ("segdepth_loss float labels", _segdepth(seg_target=torch.tensor([[[0.7, 1.0]]])), "seg_target", ValueError),
    ("segdepth_loss class 99", _segdepth(seg_target=torch.tensor([[[0, 99]]])), "seg_target", ValueError),
    ("segdepth_loss class -100", _segdepth(seg_target=torch.tensor([[[0, -100]]])), "seg_target", ValueError),
    ("segdepth_loss lam -1", _segdepth(lam=-1.0), "lam", ValueError),
    ("segdepth_loss depth_target (B, H, 1)", _segdepth(depth_target=T([[2.0]])), "depth_target", ValueError),
    ("segdepth_loss seg_logits (B, C, H, 1)", _segdepth(seg_logits=torch.zeros(1, 2, 1, 1)), "seg_logits", ValueError),
    ("segdepth_loss seg_target (H, W)", _segdepth(seg_target=torch.tensor([[0, 1]])), "seg_target", ValueError),
    # GAPLE's attention mask (section 4.3.3)
    ("attention_mask float labels", lambda: gaple.attention_mask(np.full((2, 2), float(label_of("tv"))), "tv"),
     "semantic", ValueError),
    ("attention_mask one row", lambda: gaple.attention_mask(np.zeros(4, np.uint8), "tv"), "semantic", ValueError),
    # the GCN of SCENE PRIORS
    ("normalized_adjacency a negative weight",
     lambda: sp.normalized_adjacency(np.array([[0.0, -1.0], [-1.0, 0.0]])), "adjacency", ValueError),
    ("GCNLayer h (K, F)", _gcn(T([1.0, 0.0], [0.0, 1.0], [2.0, 0.0])), "h", ValueError),
    ("GCNLayer h (B, K + 1, F)", _gcn(torch.zeros(1, 4, 2)), "h", ValueError),
    ("GCNLayer h (B, K, F + 1)", _gcn(torch.zeros(1, 3, 3)), "h", ValueError),
    # Eq. 6.2-6.6
    ("attend mask (B, 1)", _attend(mask=torch.tensor([[True]])), "mask", ValueError),
    ("attend an int mask", _attend(mask=torch.tensor([[1, 1, 0]])), "mask", ValueError),
    ("attend query (d_q,)", _attend(query=T(1.0, 0.0)), "query", ValueError),
    ("attend keys (N, d_k)", _attend(keys=T([2.0, 0.0], [0.0, 5.0])), "keys", ValueError),
    ("attend W of the wrong size", _attend(W=nn.Linear(2, 3, bias=False)), "W", ValueError),
    ("encode_instruction float tokens", _vln("follower", "encode_instruction", tokens=T([3.0, 4.0])), "tokens",
     ValueError),
    ("encode_instruction a word past the vocabulary",
     _vln("follower", "encode_instruction", tokens=torch.tensor([[3, 7]])), "tokens", ValueError),
    ("encode_instruction tokens (L,)", _vln("follower", "encode_instruction", tokens=torch.tensor([3, 4])), "tokens",
     ValueError),
    ("follower_step u_mask (B, 1)", _vln("follower", "follower_step", u_mask=torch.ones(2, 1, dtype=torch.bool)),
     "u_mask", ValueError),
    ("follower_step views (B, V, D + 1)", _vln("follower", "follower_step", views=torch.zeros(2, 4, 4)), "views",
     ValueError),
    ("score_candidates candidate_mask (B, 1)",
     _vln("follower", "score_candidates", candidate_mask=torch.ones(2, 1, dtype=torch.bool)), "candidate_mask",
     ValueError),
    ("score_candidates an int candidate_mask",
     _vln("follower", "score_candidates", candidate_mask=torch.ones(2, 2, dtype=torch.int64)), "candidate_mask",
     ValueError),
    ("score_candidates h (B, H + 1)", _vln("follower", "score_candidates", h=torch.zeros(2, 5)), "h", ValueError),
    ("subgoal u_mask (B, 1)", _vln("hierarchical", "subgoal", u_mask=torch.ones(2, 1, dtype=torch.bool)), "u_mask",
     ValueError),
    ("subgoal views (B, D)", _vln("hierarchical", "subgoal", views=torch.zeros(2, 3)), "views", ValueError),
    ("subgoal h_prev (1, H)", _vln("hierarchical", "subgoal", h_prev=torch.zeros(1, 4)), "h_prev", ValueError),
    ("low_level_step u_tilde (B, H + 1)", _vln("hierarchical", "low_level_step", u_tilde=torch.zeros(2, 5)), "u_tilde",
     ValueError),
    ("vln.a2c_loss gamma 1.5", _vln_a2c(gamma=1.5), "gamma", ValueError),
    ("vln.a2c_loss one metric for two episodes", _vln_a2c(metrics=[{"success": True}]), "metrics", ValueError),
    ("vln.a2c_loss a reward (1,)", _vln_a2c(rewards=[np.array([0.5]), np.array([-0.2, 0.3]), np.array([0.0, 0.4])]),
     "out['rewards'][0]", ValueError),
    ("vln.a2c_loss two steps of values for three", _vln_a2c(values=[T(0.1, 0.2), T(0.3, -0.1)]), "out['values']",
     ValueError),
    # Eq. 5.1 and planning (already checked before this issue) and section 6.2's graph
    ("GoalsRelationalGraph gamma True", lambda: GoalsRelationalGraph(3, 2, True), "gamma", ValueError),
    ("GoalsRelationalGraph.weight a float id", lambda: _grg().weight(0.0, 1), "i", ValueError),
    ("GoalsRelationalGraph.plan an id out of range", lambda: _grg().plan(0, 3), "j", ValueError),
    ("demo_edges a quad of 3", lambda: demo_edges([("cup", "on table", "pick")]), "demo 0, step 0", ValueError),
    ("GraphPolicy.ready done as one string", _ready(done="peel cucumber"), "done", TypeError),
    ("GraphPolicy.ready states as a list", _ready(states=[("cucumber", "peeled")]), "states", TypeError),
    ("GraphPolicy.ready held an int", _ready(held=0), "held", TypeError),
    # the metrics (SR, SPL, AR; Eq. 3.7)
    ("success_rate not records", lambda: ev.success_rate([{"success": True}]), "records[0]", TypeError),
    ("success_rate one record, not a list", lambda: ev.success_rate(_records()[0]), "records", TypeError),
    ("spl negative steps", lambda: ev.spl(_records(steps=-1)), "records[0].steps", ValueError),
    ("spl float min_steps", lambda: ev.spl(_records(min_steps=2.5)), "records[0].min_steps", TypeError),
    ("spl success 1", lambda: ev.spl(_records(success=1)), "records[0].success", TypeError),
    ("average_discounted_reward gamma 0", lambda: ev.average_discounted_reward(_records(), 0.0), "gamma", ValueError),
    ("average_discounted_reward gamma 1.5", lambda: ev.average_discounted_reward(_records(), 1.5), "gamma",
     ValueError),
    ("average_discounted_reward gamma True", lambda: ev.average_discounted_reward(_records(), True), "gamma",
     TypeError),
    ("success_within k 0", lambda: ev.success_within(_records(), 0), "k", ValueError),
    # the goal poses (chapter 2's rule)
    ("goal_poses k 0", lambda: goal_poses(np.array([0, 3, 9]), 0), "k", ValueError),
    ("goal_poses k True", lambda: goal_poses(np.array([0, 3, 9]), True), "k", TypeError),
    ("goal_poses areas (P, 1)", lambda: goal_poses(np.array([[0], [3], [9]])), "areas", ValueError),
    ("goal_poses a negative area", lambda: goal_poses(np.array([0, -3, 9])), "areas", ValueError),
]


@pytest.mark.parametrize("call, name, error", [case[1:] for case in BAD], ids=[case[0] for case in BAD])
def test_bad_input_raises_an_error_that_names_the_argument(call, name, error):
    with pytest.raises(error, match="^" + re.escape(name)):
        call()


# ---------------------------------------------------------------- the checks themselves
def test_named_sizes_bind_across_arguments_and_the_message_says_where_from():
    dims = checks.check_shape("reward", torch.zeros(4), ("B",))
    assert dims == {"B": (4, "reward")}
    checks.check_shape("q", np.zeros((4, 6)), ("B", "A"), dims)
    assert dims["A"] == (6, "q")
    with pytest.raises(ValueError, match=re.escape("q_next must have shape (B, A) with B = 4 (from reward), "
                                                   "A = 6 (from q), got (4, 1)")):
        checks.check_shape("q_next", torch.zeros(4, 1), ("B", "A"), dims)
    with pytest.raises(ValueError, match=re.escape("boxes must have shape (B, 4), got (2, 3)")):
        checks.check_shape("boxes", torch.zeros(2, 3), ("B", 4))
    with pytest.raises(TypeError, match="x must be a torch tensor of shape"):
        checks.check_shape("x", np.zeros(3), ("B",), numpy=False)
    with pytest.raises(ValueError, match="mask must hold bool values"):
        checks.check_shape("mask", torch.ones(3), ("B",), kind="bool")


def test_numbers_ints_and_labels():
    checks.check_range("gamma", np.float32(0.5), 0.0, 1.0)  # numpy scalars are numbers
    checks.check_int("k", np.int64(5), 1)  # numpy ints are ints
    for bad in (True, np.bool_(True)):
        with pytest.raises(TypeError, match="k must be a positive int"):
            checks.check_int("k", bad, 1)
    with pytest.raises(ValueError, match=re.escape("goal_k must be a positive int (the 5 of the goal rule); got 0")):
        checks.check_int("goal_k", 0, 1, what=" (the 5 of the goal rule)")
    with pytest.raises(ValueError, match=re.escape("xi must be a number in (0, 1], got 0")):
        checks.check_range("xi", 0, 0.0, 1.0, low_open=True)
    checks.check_labels("y", np.array([0, 2], np.uint8), 3)
    checks.check_labels("y", torch.zeros(0, dtype=torch.int64), 3)  # an empty batch has no bad label
    with pytest.raises(ValueError, match=re.escape("y must hold class ids in 0..2, got ids from 0 to 3")):
        checks.check_labels("y", torch.tensor([0, 3]), 3)
    with pytest.raises(ValueError, match="y must hold integer class ids"):
        checks.check_labels("y", torch.tensor([True]), 3)


def test_the_issues_cases():
    """What the issue measured at 06dfb27: each now a ValueError that names the argument."""
    with pytest.raises(ValueError, match=r"^reward must have shape \(B,\), got \(3, 1\)"):
        _extrinsic(reward=B1)()  # used to return a (3, 3) target
    with pytest.raises(ValueError, match=r"^term_next must have shape \(B,\), got \(3, 1\)"):
        _termination(term_next=B1)()  # used to be broadcast to (3, 3) and averaged
    with pytest.raises(ValueError, match=r"^gamma must be a number in \[0, 1\]"):
        _intrinsic(gamma=5)()
    with pytest.raises(ValueError, match="^seg_target must hold integer class ids in 0..1, got dtype torch.float32"):
        _segdepth(seg_target=torch.tensor([[[0.7, 1.0]]]))()  # 0.7 used to become class 0
    with pytest.raises(ValueError, match=r"^lam must be a number >= 0"):
        _segdepth(lam=-1)()
    with pytest.raises(ValueError, match="^seg_target must hold class ids in 0..1, got ids from 0 to 99"):
        _segdepth(seg_target=torch.tensor([[[0, 99]]]))()  # used to be torch's IndexError


@pytest.mark.parametrize("call, match", [
    (lambda: rewards.incremental_area_reward(np.ones(3), np.zeros((3, 1))), r"record must have area's shape \(3,\)"),
    (lambda: rewards.incremental_area_reward(np.ones(3), np.zeros(3), k=-1), "k must be a finite number >= 0"),
    (lambda: rewards.rf2_reward(np.ones(3), k=float("nan")), "k must be a finite number >= 0"),
    (lambda: rewards.rf1_reward(np.array([0.0, 1.0])), "at_goal must hold bools"),
], ids=["incremental (B, 1) record", "incremental k < 0", "rf2 k nan", "rf1 float at_goal"])
def test_chapter_2_rewards_check_their_inputs(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_chapter_2_rewards_compute_what_they_did():
    r, record = rewards.incremental_area_reward(np.array([0.2, 0.1]), np.array([0.1, 0.3]), k=2.0)
    assert r.tolist() == [0.4, 0.0] and record.tolist() == [0.2, 0.3]
    assert rewards.rf1_reward(np.array([True, False])).tolist() == [10.0, -0.01]
    assert rewards.rf2_reward(np.array([0.5]), 2).tolist() == [1.0]
