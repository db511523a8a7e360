"""Chapter 5 agents: the low level learns, the hierarchical agent's options follow section 5.3."""
import gymnasium as gym
import numpy as np
import pytest
import torch

import vgpl_edu.envs  # noqa: F401
from vgpl_edu.agents.common import ReplayBuffer, double_dqn_targets, linear_epsilon, load_checkpoint, save_checkpoint
from vgpl_edu.agents.dqn import DQNConfig, QNetwork, act, check_variant, reset_near_goal, train_dqn
from vgpl_edu.agents.hrl_grg import METHODS, RANDOM, HierarchicalAgent, HierarchicalPolicy, HRLConfig
from vgpl_edu.evaluation import evaluate


def success_near_goal(env, policy, episodes=60, seed=7):
    rng = np.random.default_rng(seed)
    wins = 0
    for e in range(episodes):
        obs, info = reset_near_goal(env, 50_000 + e, 2, rng)
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(obs, rng))
            done = terminated or truncated
        wins += terminated
    return wins / episodes


def test_low_level_learns_to_reach_a_visible_goal():
    """A short Double-DQN training on two maps beats random actions by a wide margin."""
    torch.set_num_threads(1)
    env = gym.make("vgpl/GoalGrid-v0", maps=[0, 1], max_steps=10)
    cfg = DQNConfig(episodes=250, eps_episodes=80, gamma=0.9, lr=1e-3, update_every=2, learning_starts=200,
                    target_update=200, seed=3)
    before = QNetwork(2, 4)
    net, returns = train_dqn(cfg, env, start_near_goal=2)
    greedy = lambda obs, rng: act(net, obs["window"][[0, 1]], None, 0.0, rng, 4)  # noqa: E731
    untrained = lambda obs, rng: act(before, obs["window"][[0, 1]], None, 0.0, rng, 4)  # noqa: E731
    random = lambda obs, rng: int(rng.integers(4))  # noqa: E731
    learned = success_near_goal(env, greedy)
    assert learned > success_near_goal(env, random) + 0.25
    assert learned > success_near_goal(env, untrained) + 0.25
    assert np.mean(returns[-50:]) > np.mean(returns[:50])


def test_double_dqn_target_by_hand():
    r = torch.tensor([0.0, 1.0])
    disc = torch.tensor([0.9, 0.81])
    done = torch.tensor([0.0, 1.0])
    online = torch.tensor([[1.0, 3.0], [float("-inf"), 2.0]])
    target = torch.tensor([[10.0, 20.0], [5.0, 7.0]])
    y = double_dqn_targets(r, disc, done, online, target)
    assert torch.allclose(y, torch.tensor([0.9 * 20.0, 1.0]))  # argmax by the online net, value by the target


def test_replay_and_epsilon():
    buf = ReplayBuffer(3, {"x": ((2,), np.float32), "a": ((), np.int64)})
    for i in range(5):
        buf.add(x=[i, i], a=i)
    assert len(buf) == 3 and sorted(buf.data["a"].tolist()) == [2, 3, 4]
    batch = buf.sample(8, np.random.default_rng(0))
    assert batch["x"].shape == (8, 2) and batch["a"].dtype == torch.int64
    assert linear_epsilon(0, 1.0, 0.1, 10) == 1.0 and linear_epsilon(5, 1.0, 0.1, 10) == pytest.approx(0.55)
    assert linear_epsilon(50, 1.0, 0.1, 10) == 0.1
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer(0, {})


def test_checkpoint_round_trip_and_corrupt_file(tmp_path):
    net = QNetwork(2, 4)
    path = save_checkpoint(tmp_path / "low.pt", {"net": net}, DQNConfig(), {"returns": [0.0, 1.0]})
    state = load_checkpoint(path)
    other = QNetwork(2, 4)
    other.load_state_dict(state["net"])
    x = torch.randn(3, 2, 7, 7)
    assert torch.equal(net(x), other(x)) and state["extra"]["returns"] == [0.0, 1.0]
    (tmp_path / "bad.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="corrupt"):
        load_checkpoint(tmp_path / "bad.pt")
    with pytest.raises(ValueError, match="does not exist"):
        load_checkpoint(tmp_path / "missing.pt")


def test_variants_and_network_shapes():
    for variant, n in (("dqn", 2), ("dqn_onehot", 17), ("dqn_full", 18)):
        channels, onehot = check_variant(variant)
        assert len(channels) == n
        net = QNetwork(n, 4, 16 if onehot else 0)
        out = net(torch.zeros(5, n, 7, 7), torch.zeros(5, 16) if onehot else None)
        assert out.shape == (5, 4)
    with pytest.raises(ValueError, match="variant must be one of"):
        check_variant("dqn_bad")


def test_method_flags_follow_table_5_4():
    flags = {m: (HRLConfig(method=m).use_relation, HRLConfig(method=m).use_termination, HRLConfig(method=m).high_network)
             for m in METHODS}
    assert flags["hrl-grg"] == (True, True, "candidate")
    assert flags["-relation"] == (False, True, "candidate")
    assert flags["-termination"] == (True, False, "candidate")
    assert flags["-high-level"] == (True, True, None)
    assert flags["h-dqn"][2] == "onehot" and not HRLConfig(method="h-dqn").uses_grg
    with pytest.raises(ValueError, match="method must be one of"):
        HierarchicalAgent(HRLConfig(method="hrl"), QNetwork(2, 4))


@pytest.mark.parametrize("method", METHODS)
def test_options_end_by_the_rules_and_record_the_grg(method):
    """Run a learning episode by hand: options never exceed N_max^l steps, candidates are the
    visible goals plus random, and every finished option is recorded in the GRG."""
    env = gym.make("vgpl/GoalGrid-v0", maps="train", max_steps=40)
    cfg = HRLConfig(method=method, max_low_steps=5, learning_starts=10_000)
    agent = HierarchicalAgent(cfg, QNetwork(2, 4))
    obs, info = env.reset(seed=3)
    agent.begin(obs, info, learning=True)
    lengths, current, done = [], None, False
    while not done:
        a = agent.act(obs, info, epsilon=0.5)
        opt = agent.option
        if opt is not current:
            assert opt["sg"] in agent.candidates(info)  # chosen among the goals in view + random
            if current is not None:
                lengths.append(current["steps"])
            current = opt
        obs, _, terminated, truncated, info = env.step(a)
        done = terminated or truncated
    agent.finish(obs, info, terminated)
    assert all(1 <= n <= 5 for n in lengths)
    if agent.cfg.uses_grg:
        assert agent.grg.runs.sum() == len(lengths) + 1
    assert agent.candidates(info)[-1] == RANDOM


def test_hierarchical_policy_evaluates():
    env = gym.make("vgpl/GoalGrid-v0", maps="test")
    agent = HierarchicalAgent(HRLConfig(method="-high-level"), QNetwork(2, 4))
    result = evaluate(HierarchicalPolicy(agent, epsilon=0.1), env, episodes=3, seed=1, progress=False)
    assert len(result.records) == 3 and all(r.steps <= 100 for r in result.records)
