"""Chapter 5 agents and experiments: the low level learns, the two-level loop's options follow
section 5.3, -relation uses no relation value, the tables' claims are judged from intervals."""
import copy
from json import dumps as json_dumps

import numpy as np
import pytest
import torch

import vgpl_edu  # noqa: F401 - registers the envs
from vgpl_edu.agents.common import ReplayBuffer, VectorEpisodes, double_dqn_targets, linear_epsilon
from vgpl_edu.agents.dqn import DQNConfig, check_variant, epsilon_greedy, train_dqn
from vgpl_edu.agents.hrl_grg import (NUM_NODES, RANDOM, HierarchicalAgent, HRLConfig, candidate_mask,
                                     evaluate_hierarchical, high_inputs, make_env, run_episodes, train_hierarchical)
from vgpl_edu.agents.nets import QNetwork
from vgpl_edu.agents.options import METHODS, NONE
from vgpl_edu.envs.vector.grid import GoalGridVectorEnv
from vgpl_edu.experiments import goal_grid as ch5
from vgpl_edu.experiments.base import find_claim
from vgpl_edu.utils import TorchThreads
from vgpl_edu.utils.checkpoint import ModelCache
from vgpl_edu.world.gridworld import UNSEEN_GOALS, load_maps


@pytest.fixture(autouse=True)
def _one_thread():
    with TorchThreads(1):
        yield


def near_goal_success(policy, episodes: int = 64, seed: int = 50_000) -> float:
    """Success rate of `policy(obs) -> actions` from starts at most 2 cells from the goal, 10 steps."""
    env = GoalGridVectorEnv(episodes, maps=[0, 1], max_steps=10)
    obs, _ = env.reset(seed=seed, options={"near_goal": 2})
    running, wins = np.ones(episodes, bool), np.zeros(episodes, bool)
    while running.any():
        obs, _, terminated, truncated, _ = env.step(policy(obs))
        wins |= running & terminated
        running &= ~(terminated | truncated)
    return float(wins.mean())


def test_low_level_learns_to_reach_a_visible_goal():
    """A short Double-DQN training on two maps beats random actions and the untrained net."""
    cfg = DQNConfig(episodes=200, eps_episodes=60, gamma=0.9, lr=1e-3, update_every=2, learning_starts=200,
                    target_update=200, maps=(0, 1), max_steps=10, start_radius=2, num_envs=8, seed=3)
    torch.manual_seed(0)
    before = QNetwork(2, 4)
    net, run = train_dqn(cfg)
    rng = np.random.default_rng(0)
    learned = near_goal_success(lambda obs: epsilon_greedy(net, obs["window"][:, [0, 1]], None, 0.0, rng))
    untrained = near_goal_success(lambda obs: epsilon_greedy(before, obs["window"][:, [0, 1]], None, 0.0, rng))
    randomly = near_goal_success(lambda obs: rng.integers(4, size=len(obs["goal"])))
    assert learned > randomly + 0.25 and learned > untrained + 0.25
    assert run.returns[-50:].mean() > run.returns[:50].mean()
    assert (run.steps >= 1).all() and (run.steps <= 10).all() and (run.min_steps <= 4).all()  # near-goal starts


def test_double_dqn_target_by_hand():
    r = torch.tensor([0.0, 1.0])
    disc = torch.tensor([0.9, 0.81])
    done = torch.tensor([0.0, 1.0])
    online = torch.tensor([[1.0, 3.0], [float("-inf"), 2.0]])
    target = torch.tensor([[10.0, 20.0], [5.0, 7.0]])
    y = double_dqn_targets(r, disc, done, online, target)
    assert torch.allclose(y, torch.tensor([0.9 * 20.0, 1.0]))  # argmax by the online net, value by the target


def test_replay_batches_and_epsilon():
    buf = ReplayBuffer(3, {"x": ((2,), np.float32), "a": ((), np.int64)})
    for i in range(5):
        buf.add(x=[i, i], a=i)
    assert len(buf) == 3 and sorted(buf.data["a"].tolist()) == [2, 3, 4]
    batch = buf.sample(8, np.random.default_rng(0))
    assert batch["x"].shape == (8, 2) and batch["a"].dtype == torch.int64
    many = ReplayBuffer(4, {"a": ((), np.int64)})
    many.add_batch(a=np.array([0, 1, 2]))
    many.add_batch(a=np.array([3, 4]))  # wraps around: the oldest (0) is overwritten
    many.add_batch(a=np.zeros(0, np.int64))
    assert len(many) == 4 and sorted(many.data["a"].tolist()) == [1, 2, 3, 4]
    many.add_batch(a=np.arange(10, 16))  # more than the capacity: the last four stay
    assert sorted(many.data["a"].tolist()) == [12, 13, 14, 15]
    assert linear_epsilon(0, 1.0, 0.1, 10) == 1.0 and linear_epsilon(5, 1.0, 0.1, 10) == pytest.approx(0.55)
    assert linear_epsilon(50, 1.0, 0.1, 10) == 0.1
    np.testing.assert_allclose(linear_epsilon(np.array([0, 5, 50]), 1.0, 0.1, 10), [1.0, 0.55, 0.1])
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer(0, {})


def test_vector_episodes_hand_out_every_episode_once():
    env = GoalGridVectorEnv(3, max_steps=2, autoreset_mode="disabled")
    run = VectorEpisodes(env, 5, options=lambda k: {"curriculum": k})
    _, info = run.reset(seed=0)
    assert run.episode.tolist() == [0, 1, 2] and (info["min_steps"] == 1).all()  # curriculum 0..2: next to the goal
    started = []
    for _ in range(4):
        env.step(np.zeros(3, int))
        _, _, term, trunc, _ = env.step(np.zeros(3, int))
        run.next(term | trunc)
        started += [k for k in run.episode.tolist() if k >= 0 and k not in started]
    assert sorted(set(started) | {0, 1, 2}) == [0, 1, 2, 3, 4] and not run.active.any()


def test_variants_and_network_shapes():
    for variant, n in (("dqn", 2), ("dqn_onehot", 17), ("dqn_full", 18)):
        channels, onehot = check_variant(variant)
        assert len(channels) == n
        net = QNetwork(n, 4, 16 if onehot else 0)
        out = net(torch.zeros(5, n, 7, 7), torch.zeros(5, 16) if onehot else None)
        assert out.shape == (5, 4)
    with pytest.raises(ValueError, match="variant must be one of"):
        check_variant("dqn_bad")


def test_network_round_trip_through_the_model_cache(tmp_path):
    """Saved by the cache, read back into a fresh network: the same outputs (channels-last weights too)."""
    torch.manual_seed(0)
    net = QNetwork(2, 4)
    cache = ModelCache(tmp_path)
    entry = cache.get_or_train("low", DQNConfig(), ch5.family("low_level"), lambda: ({"net": net}, {"returns": [0.0, 1.0]}))
    again = cache.lookup("low", DQNConfig(), ch5.family("low_level"))
    other = again.load_into(QNetwork(2, 4), "net")
    x = torch.randn(3, 2, 7, 7)
    assert entry.trained and not again.trained and again.extra["returns"] == [0.0, 1.0]
    assert torch.allclose(net(x), other(x))
    assert cache.lookup("low", DQNConfig(episodes=1), ch5.family("low_level")) is None  # another config: not this model


def test_method_flags_follow_table_5_4():
    configs = {m: HRLConfig(method=m) for m in METHODS}
    flags = {m: (c.use_relation, c.use_termination, c.high_network) for m, c in configs.items()}
    assert flags["hrl-grg"] == (True, True, "candidate")
    assert flags["-relation"] == (False, True, "candidate")
    assert flags["-termination"] == (True, False, "candidate")
    assert flags["-high-level"] == (True, True, None)
    assert flags["h-dqn"][2] == "onehot" and not HRLConfig(method="h-dqn").uses_grg
    with pytest.raises(ValueError, match="method must be one of"):
        HierarchicalAgent(HRLConfig(method="hrl"), QNetwork(2, 4))


@pytest.mark.parametrize("method", METHODS)
def test_options_end_by_the_rules_and_record_the_grg(method):
    """The two-level loop with records: sub-goals among the goals in view + random, options of
    1..N_max^l steps that end for the reason they give, every ended option in the GRG."""
    cfg = HRLConfig(method=method, max_low_steps=5, max_steps=40, num_envs=4, learning_starts=10_000,
                    curriculum_episodes=20)
    agent = HierarchicalAgent(cfg, QNetwork(2, 4))
    run = run_episodes(agent, make_env(cfg), 6, np.random.default_rng(3), learning=True, epsilon=0.5,
                       options=lambda k: {"curriculum": k}, seed=3, records=True)
    maps = load_maps()
    options = 0
    for trace in run.traces:
        assert len(trace["cells"]) == trace["steps"] + 1 == len(trace["subgoals"]) + 1 and trace["steps"] <= 40
        goals = maps[trace["map"]].goals
        for o in trace["options"]:
            options += 1
            assert o["subgoal"] in (*o["in_view"], RANDOM)
            assert 1 <= o["last"] - o["first"] <= 5
            assert set(trace["subgoals"][o["first"]:o["last"]]) == {o["subgoal"]}
            end = trace["cells"][o["last"]]
            if o["ended"] == "sub-goal reached":
                assert end == tuple(goals[o["subgoal"]])
            if o["ended"] == "a goal on its plan appeared":
                assert cfg.use_termination and set(o["ends_on"]) & set(o["plan"][1:])
                assert any(max(abs(end[0] - goals[j][0]), abs(end[1] - goals[j][1])) <= 3 for j in o["ends_on"])
        assert trace["success"] == (trace["cells"][-1] == tuple(goals[trace["goal"]]))
    assert options > 6
    assert agent.grg.runs.sum() == (options if cfg.uses_grg else 0)


def test_relation_ablation_ignores_the_grg_counts():
    """-relation: no C(tau*) weighs, picks or explores, so other GRG counts give the same choices
    (for hrl-grg they do not, which shows the test can tell)."""
    env = GoalGridVectorEnv(32, maps="test")
    obs, _ = env.reset(seed=0)
    goal = obs["goal"].argmax(1)
    rng = np.random.default_rng(1)
    busy = copy.deepcopy(HierarchicalAgent(HRLConfig(), QNetwork(2, 4)).grg)
    busy.record_many(rng.integers(NUM_NODES, size=500), rng.integers(0, 11, size=(500, NUM_NODES)))
    for method, same in (("-relation", True), ("hrl-grg", False)):
        torch.manual_seed(0)
        blank = HierarchicalAgent(HRLConfig(method=method), QNetwork(2, 4))
        counted = HierarchicalAgent(HRLConfig(method=method), blank.low, grg=busy)
        counted.high.load_state_dict(blank.high.state_dict())
        choices = []
        for agent in (blank, counted):
            opt = agent.option_state(32)
            agent.plan_episodes(opt, np.arange(32), goal)
            if method == "-relation":
                assert (opt.weight == 1).all()
            agent.begin_options(opt, np.arange(32), high_inputs(obs["window"], obs["goal"]), np.full(32, 0.5),
                                np.random.default_rng(7))
            choices.append(opt.subgoal.copy())
        assert np.isin(choices[0], np.arange(NUM_NODES)).all()
        assert candidate_mask(obs["window"])[np.arange(32), choices[0]].all()
        assert np.array_equal(choices[0], choices[1]) == same, method


def test_grg_learns_the_chains_while_training():
    """-high-level (no network: only the GRG learns) on an untrained low level: after 200
    episodes most goals' strongest edge points to a chain neighbour (chance: about 0.11)."""
    cfg = HRLConfig(method="-high-level", episodes=200, num_envs=16, curriculum_episodes=100, seed=0)
    torch.manual_seed(0)
    agent, run = train_hierarchical(cfg, QNetwork(2, 4))
    assert len(run.returns) == 200 and agent.grg.runs.sum() > 1000
    assert ch5.chain_fraction(agent.grg) > 0.6 > 5 * ch5.CHANCE_CHAIN_FRACTION


def test_evaluate_hierarchical_runs_fixed_tasks():
    tasks = ch5.test_tasks("unseen", 3)
    agent = HierarchicalAgent(HRLConfig(method="-high-level"), QNetwork(2, 4))
    run = evaluate_hierarchical(agent, tasks, seed=1, records=True)
    assert len(run.steps) == 3 and (run.steps <= 100).all() and agent.grg.runs.sum() == 0  # no learning
    assert [(t["map"], t["goal"], t["start"]) for t in run.traces] == [(t["map"], t["goal"], t["start"]) for t in tasks]
    again = evaluate_hierarchical(agent, tasks, seed=1)
    assert np.array_equal(run.steps, again.steps)  # the same seed, the same episodes


# ---------------------------------------------------------------------------- experiments
def test_grid_scale_budgets():
    assert ch5.GridScale.at("paper").train_seeds == ch5.SEEDS and ch5.GridScale.at("paper").tasks == 500
    full = ch5.GridScale.at("full")  # the dissertation's Table 5.2: 100,000 episodes, schedules over 10,000
    assert full.hier_episodes == full.flat_episodes == 100_000 and full.train_seeds == ch5.SEEDS
    hrl = ch5.hierarchical_config("hrl-grg", full, 1)
    assert hrl.eps_episodes == hrl.curriculum_episodes == 10_000 and hrl.episodes == 100_000
    paper = ch5.flat_config("dqn", ch5.GridScale.at("paper"), 1)  # paper: a third and a half of the training
    assert (paper.eps_episodes, paper.curriculum_episodes) == (paper.episodes // 3, paper.episodes // 2)
    assert set(ch5.GridScale.fields_doc()) >= {"low_episodes", "num_envs"}
    assert all(ch5.GridScale.fields_doc().values())
    low = ch5.low_level_config(ch5.GridScale.at("lesson"), seed=5)
    assert low.max_steps == 20 and low.start_radius == 3  # the checkpoint records what the low level trained on
    assert low.seed == 5 and ch5.hierarchical_config("hrl-grg", ch5.GridScale.at("lesson"), 5).seed == 5


def test_one_model_per_method_and_training_seed():
    """Each (method, seed) has its own cache entry, built on its own seed's low level."""
    names = {ch5.cache_key(k, "paper", seed)[0] for k in ("low_level", "dqn", "-relation") for seed in (1, 5)}
    assert names == {"low_level-seed1", "low_level-seed5", "dqn-seed1", "dqn-seed5", "relation-ablation-seed1",
                     "relation-ablation-seed5"}
    _, cfg, key = ch5.cache_key("hrl-grg", "paper", 13)
    assert cfg.seed == 13 and key["low_level"]["seed"] == 13


def test_test_tasks_are_fixed_and_valid():
    a, b = ch5.test_tasks("unseen", 10), ch5.test_tasks("unseen", 10)
    assert a == b and all(t["goal"] in UNSEEN_GOALS and t["map"] >= 100 for t in a)
    assert ch5.test_tasks("seen", 10) != a


def test_evaluate_method_oracle_and_random_on_the_tasks():
    tasks = ch5.test_tasks("overall", 5)
    oracle = ch5.evaluate_method("Oracle", "smoke", tasks, seed=1).summary()
    assert oracle["SR"] == 1.0 and oracle["SPL"] == 1.0
    assert ch5.evaluate_method("Random", "smoke", tasks, seed=1).summary()["SR"] < 1.0


def test_above():
    assert ch5.above([0.7, 0.8, 0.75], [0.1, 0.2, 0.15]) == "holds"
    assert ch5.above([0.1, 0.2], [0.7, 0.8]) == "does not hold"
    assert ch5.above([0.1, 0.8], [0.4, 0.5]) == "not separated at this budget"


def _rows(sr: dict[str, list[float]], split: str = "unseen") -> list[dict]:
    return [{"method": m, "split": split, "SR_seeds": v} for m, v in sr.items()]


def test_claims_from_results():
    results = {
        "table5.1": {"rows": _rows({"DQN": [0.3, 0.35], "DQN_ONEHOT": [0.0, 0.05], "DQN_FULL": [0.3, 0.4]})},
        "table5.3": {"rows": _rows({"HRL-GRG": [0.6, 0.7], "H-DQN": [0.1, 0.2], "DQN": [0.6, 0.65]})
                     + [{"method": "HRL-GRG", "split": "seen", "SR_per_seed": [0.5], "grg_chain_fraction": 0.925,
                        "grg_chain_fraction_seeds": [0.9, 0.95]}]},  # old key
        "table5.4": {"rows": _rows({"HRL-GRG": [0.65, 0.7], "-relation": [0.1, 0.15], "-termination": [0.45, 0.5],
                                    "-high-level": [0.55, 0.6]})},
    }
    found = ch5.claims(results)
    verdict = lambda claim_id: find_claim(found, claim_id)["verdict"]  # noqa: E731
    assert [c["id"] for c in found] == [
        "table5.1/sr_above/DQN/DQN_ONEHOT", "table5.1/sr_above/DQN/DQN_FULL", "table5.3/sr_above/HRL-GRG/H-DQN",
        "table5.3/sr_above/HRL-GRG/DQN", "table5.3/grg_chains/HRL-GRG", "table5.4/most_harmful/-relation",
        "table5.4/sr_above/HRL-GRG/-relation", "table5.4/sr_above/HRL-GRG/-termination",
        "table5.4/sr_above/HRL-GRG/-high-level"]
    assert verdict("table5.1/sr_above/DQN/DQN_ONEHOT") == "holds"
    assert verdict("table5.1/sr_above/DQN/DQN_FULL") == "not separated at this budget"
    assert verdict("table5.3/sr_above/HRL-GRG/H-DQN") == "holds"
    assert verdict("table5.3/sr_above/HRL-GRG/DQN") == "not separated at this budget"
    assert verdict("table5.4/most_harmful/-relation") == "holds"
    assert verdict("table5.4/sr_above/HRL-GRG/-relation") == "holds"
    assert verdict("table5.4/sr_above/HRL-GRG/-termination") == "holds"
    assert verdict("table5.4/sr_above/HRL-GRG/-high-level") == "not separated at this budget"
    chains = find_claim(found, "table5.3/grg_chains/HRL-GRG")
    assert chains["verdict"] == "holds" and chains["chain_fraction"] == 0.925 and chains["table"] == "table5.3"
    assert found[0]["claim"] == "DQN above DQN_ONEHOT on unseen goals (SR)"  # the wording, as the notebook prints it
    assert [c["id"] for c in ch5.TABLE_5_4.claims(results["table5.4"])] == [c["id"] for c in found[5:]]
    results["table5.4"]["rows"] = _rows({"HRL-GRG": [0.6], "-relation": [0.5, 0.55], "-termination": [0.1, 0.15],
                                         "-high-level": [0.6, 0.6]})
    assert find_claim(ch5.claims(results), "table5.4/most_harmful/-relation")["verdict"] == "does not hold"
    with pytest.raises(ValueError, match="no row for 'DQN'"):
        ch5.claims({"table5.1": {"rows": []}})


def test_training_throughput_counts_steps():
    r = ch5.training_throughput("hrl-grg", episodes=6, num_envs=3)
    assert r["env_steps"] > 6 and r["steps_per_s"] > 0 and r["updates"] == 0  # too short to start learning
    with pytest.raises(ValueError, match="kind must be one of"):
        ch5.training_throughput("ppo")


def test_option_state_starts_empty():
    opt = HierarchicalAgent(HRLConfig(), QNetwork(2, 4)).option_state(3)
    assert (opt.subgoal == NONE).all() and opt.on_plan.shape == (3, NUM_NODES, 16)
    assert opt.start["view"].dtype == bool and opt.start["goal"].shape == (3, 16)


def test_rows_carry_seed_intervals():
    rows = ch5.evaluate_methods(["Random"], "smoke", seeds=(1, 2, 3))
    for r in rows:
        assert r["n_seeds"] == 3 and len(r["SR_seeds"]) == 3
        assert r["SR"] == pytest.approx(np.mean(r["SR_seeds"]), abs=1e-4)
        assert r["SR_ci"][0] <= r["SR"] <= r["SR_ci"][1]
    assert ch5.TABLE_5_3.seeds("smoke") == list(ch5.GridScale.at("smoke").train_seeds)
    assert ch5.TABLE_5_3.seeds("smoke", ch5_options(seeds=(7, 8))) == [7, 8]


def test_a_tables_test_jobs_give_the_rows_tested_in_process():
    """A table's run (`base.Table.run`: one test job per method and seed) gives the rows
    `evaluate_methods` tests in this process; Oracle and Random train nothing and have no training time."""
    import dataclasses

    table = dataclasses.replace(ch5.TABLE_5_3, methods=("Oracle", "Random"))
    assert table.test_jobs("smoke", [1, 2]) == [("Oracle", "smoke", 1), ("Oracle", "smoke", 2), ("Random", "smoke", 1),
                                                ("Random", "smoke", 2)]
    rows, seeds, extra = table.run("smoke", ch5_options(workers=1, seeds=(1, 2)))
    assert seeds == [1, 2] and extra == {} and table.train("smoke", seeds) == 0
    assert rows == [r | {"train_seconds": None} for r in ch5.evaluate_methods(["Oracle", "Random"], "smoke", (1, 2))]
    assert [(r["method"], r["split"]) for r in rows] == [(m, s) for m in ("Oracle", "Random") for s in ch5.SPLITS]


def ch5_options(**kw):
    from vgpl_edu.experiments import RunOptions

    return RunOptions(**kw)


def test_chapter_5_figures_draw_what_the_agent_recorded_and_sees():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from vgpl_edu.plotting import plot_candidate_maps, plot_grg_matrices, plot_grid_episode

    agent = HierarchicalAgent(HRLConfig(method="hrl-grg"), QNetwork(2, 4))
    agent.grg.record(0, {1: 1})
    agent.grg.record(1, {2: 2})
    fig, axes = plot_grg_matrices(agent.grg, random_node=RANDOM)
    w, c = (ax.images[0].get_array() for ax in axes)
    assert np.allclose(w, agent.grg.weights()) and np.allclose(c, agent.grg.relations())
    assert c[0, 2] >= w[0, 2] and c[0, 2] > 0  # planning through g1 reaches g2
    plt.close(fig)

    tasks = ch5.test_tasks("unseen", 2)
    run = evaluate_hierarchical(agent, tasks, seed=1, records=True)
    episode = run.traces[0]
    fig, ax = plot_grid_episode(load_maps()[episode["map"]], episode)
    drawn = [line for line in ax.lines if line.get_label().startswith("sub-goal")]
    assert len(drawn) == len({o["subgoal"] for o in episode["options"]})  # one legend entry per sub-goal
    assert sum(len(line.get_xdata()) for line in ax.lines[:-1]) == sum(o["last"] - o["first"] + 1
                                                                      for o in episode["options"])
    plt.close(fig)

    import gymnasium as gym

    obs, _ = gym.make("vgpl/GoalGrid-v0", maps="test").reset(seed=0, options=tasks[0])
    window = obs["window"]
    in_view = int(window[2:].any(axis=(1, 2)).sum())
    fig, axes = plot_candidate_maps(agent, window, tasks[0]["goal"])
    assert len(axes) == in_view + 2  # obstacles, each goal in view, the random sub-goal
    titles = [ax.get_title() for ax in axes[1:]]
    assert titles[-1].startswith("random") and all("Q = " in t for t in titles)
    plt.close(fig)


def test_full_estimate_scales_the_paper_training_times(tmp_path, monkeypatch):
    monkeypatch.setattr(ch5.CHAPTER, "shipped", tmp_path)
    folder = tmp_path / "paper"
    folder.mkdir()
    for seed in ch5.SEEDS:
        for key in ("low_level", "dqn", "h-dqn", "hrl-grg"):
            name = ch5.cache_key(key, "paper", seed)[0]
            (folder / f"{name}.json").write_text(json_dumps({"train_seconds": 36.0}))
    est = ch5.TABLE_5_3.full_estimate()
    paper, full = ch5.GridScale.at("paper"), ch5.GridScale.at("full")
    assert est["trainings"] == 20 and est["paper_core_hours"] == 0.2  # 20 x 36 s
    expected = 5 * 36 * (full.low_episodes / paper.low_episodes + 3 * full.hier_episodes / paper.hier_episodes) / 3600
    assert est["full_core_hours"] == round(expected, 1)
    assert "100,000 / 2,000 per model" in est["basis"]  # what `reproduce --estimate` prints
    (folder / "hrl-grg-seed99.json").unlink()
    with pytest.raises(ValueError, match="no paper model 'hrl-grg-seed99'"):
        ch5.TABLE_5_3.full_estimate()


def test_option_outcomes_and_failed_min_steps():
    traces = [{"options": [{"subgoal": 3, "ended": "sub-goal reached"}, {"subgoal": RANDOM, "ended": "10 low-level steps"},
                           {"subgoal": 5, "ended": "10 low-level steps"}, {"subgoal": 2, "ended": "goal reached"}]},
              {"options": [{"subgoal": 1, "ended": "a goal on its plan appeared"}, {"subgoal": 4}]}]  # the last: no end
    out = ch5.option_outcomes(traces)
    assert out == {"subgoal_reached": 0.5, "ended_by_cap": 0.4, "ended_early": 0.2}  # 2 of 4 towards goals; of 5 options
    assert ch5.option_outcomes([]) == {"subgoal_reached": None, "ended_by_cap": None, "ended_early": None}
    from vgpl_edu.evaluation import EpisodeRecord, EvaluationResult

    rec = lambda ok, m: EpisodeRecord(episode=0, seed=0, target="g0", success=ok, steps=m, min_steps=m,  # noqa: E731
                                      total_reward=float(ok), discounted_reward=float(ok))
    assert ch5.failed_min_steps(EvaluationResult([rec(True, 4), rec(False, 10), rec(False, 13)])) == 11.5
    assert ch5.failed_min_steps(EvaluationResult([rec(True, 4)])) is None
