"""HRL-GRG for object search (`vgpl_edu.agents.grg_search`): the node tables, one option's GRG events
and termination through the shared option loop (`agents.options`), the high level's network, and every
method's training and test loop at a tiny scale on two rooms."""
from pathlib import Path

import numpy as np
import pytest
import torch

from vgpl_edu.agents import gaple
from vgpl_edu.agents import grg_search as S
from vgpl_edu.agents.nets import LowLevelNet
from vgpl_edu.agents.options import METHODS
from vgpl_edu.agents.search import MultiSearchTask, SearchTask
from vgpl_edu.evaluation import spl, success_rate
from vgpl_edu.world.catalog import CATEGORY_NAMES
from vgpl_edu.world.generate import generate_house


@pytest.fixture(scope="module")
def rooms():
    out = []
    for seed, kind in ((5000, "kitchen"), (7000, "bedroom")):
        room = generate_house(seed, preset="single_room", room_types=(kind,))
        probe = SearchTask(room, tuple(room.categories))
        out.append(SearchTask(room, tuple(probe.context.searchable[:3]), max_steps=40, size=10))
    return MultiSearchTask(tuple(out))


@pytest.fixture(scope="module")
def low(rooms):
    cfg = gaple.ApproachConfig(total_steps=2_000, num_envs=4, train_cap=20, seed=0)
    net, _ = gaple.train_approach(cfg, S.low_tables(rooms, cfg), quiet=True)
    return cfg, net


def test_the_nodes_are_the_catalog_and_candidates_are_approachable_categories_in_view(rooms):
    nodes = S.NodeTables(rooms)
    assert nodes.categories == CATEGORY_NAMES and nodes.candidates.shape[1] == len(CATEGORY_NAMES) + 1
    assert nodes.candidates[:, -1].all()  # RANDOM is always a candidate
    tables = rooms.tables
    for h, t in enumerate(rooms.tasks):
        rows = slice(tables.pose_offset[h], tables.pose_offset[h] + len(t.context.lattice))
        for c in t.house.categories:
            k = nodes.node(c)
            assert np.array_equal(nodes.visible[rows, k], t.tables.visible[:, t.tables.channel(c)])
            assert np.array_equal(nodes.candidates[rows, k], nodes.visible[rows, k] & (c in t.context.searchable))
            if c in t.context.searchable:
                assert np.array_equal(nodes.reached[rows, k], t.context.goals(c)[1])
    absent = [c for c in CATEGORY_NAMES if c not in tables.categories]
    assert absent and not nodes.candidates[:, [nodes.node(c) for c in absent]].any()


@pytest.mark.parametrize("method", METHODS)
def test_every_method_trains_and_tests_on_two_rooms(rooms, low, method):
    low_cfg, low_net = low
    cfg = S.GRGSearchConfig(method=method, episodes=24, num_envs=8, max_low_steps=5, curriculum_episodes=12,
                            learning_starts=16, batch_size=8, eps_episodes=12, seed=0)
    agent, train = S.train_grg_search(cfg, rooms, low_cfg, low_net)
    assert len(train) == 24 and all(r is not None for r in train)
    if cfg.uses_grg:  # the ended options were counted: some sub-goal rows of the GRG hold counts
        assert agent.grg.counts.sum() > 0
    else:
        assert agent.grg.counts.sum() == 0
    if agent.high is not None:  # the high level learned: gradient steps moved it off its start (the target
        # net, not synced yet), one replayed option per option the GRG counted
        assert 0 < agent.learner.updates < cfg.target_update
        assert any(not torch.equal(p, q) for p, q in zip(agent.high.parameters(), agent.learner.q_target.parameters()))
        if cfg.uses_grg:
            assert len(agent.replay) == agent.grg.runs.sum()
    tests = rooms.test_tasks(3, seed=1)
    records = S.evaluate_grg_search(agent, tests, seed=0)
    again = S.evaluate_grg_search(agent, tests, seed=0)
    assert [r.steps for r in records] == [r.steps for r in again]  # fixed tasks, seeded: the same episodes
    labels = []
    moved = S.evaluate_grg_search(agent.on(rooms), tests, seed=0, subgoals=labels)  # the same nets and GRG
    assert [r.steps for r in moved] == [r.steps for r in records]
    assert [len(x) for x in labels] == [r.steps for r in records]  # one sub-goal per step
    assert all(s == "random" or s in CATEGORY_NAMES for x in labels for s in x)
    assert [(r.house, r.target) for r in records] == [(t["house"], t["target"]) for t in tests]
    assert all(r.path[0] == t["start"] and len(r.path) == r.steps + 1 for r, t in zip(records, tests))
    assert all(r.steps <= 40 for r in records) and 0.0 <= spl(records) <= success_rate(records) <= 1.0
    assert all(r.total_reward == float(r.success) for r in records)  # the sparse reward, summed over the episode


def test_the_plan_and_relations_come_from_the_grid_worlds_grg(rooms, low):
    """tau*(sg, g) through a category seen on the way: the option ends when it appears (plan_mask),
    and the candidates are weighted by C(tau*) unless the method drops the relation."""
    low_cfg, low_net = low
    agent = S.GRGSearchAgent(S.GRGSearchConfig(max_low_steps=5), rooms, low_cfg, low_net)
    a, j, g = (agent.nodes.node(c) for c in ("fridge", "stove", "toaster"))
    for _ in range(20):
        agent.grg.record(a, {j: 1})  # approaching the fridge shows the stove at once
        agent.grg.record(j, {g: 2})  # approaching the stove shows the toaster a step later
    path, value = agent.grg.plan(a, g)
    assert path == [a, j, g] and value == pytest.approx(agent.grg.weight(a, j) * agent.grg.weight(j, g))
    mask = agent.plan_mask(a, g)
    assert mask[j] and mask[g] and mask.sum() == 2
    assert agent.relations(np.array([g]))[0, a] == pytest.approx(value)
    flat = S.GRGSearchAgent(S.GRGSearchConfig(method="-relation", max_low_steps=5), rooms, low_cfg, low_net,
                            grg=agent.grg)
    assert (flat.relations(np.array([g])) == 1.0).all()
    with pytest.raises(ValueError, match="method must be one of"):
        S.GRGSearchConfig(method="grg")


def test_the_grg_learns_what_the_trained_options_saw(rooms, low, monkeypatch):
    """After training (one env, so that each option's steps are known), the GRG's counts are exactly the
    events of the options the episodes ran: for every option (sg, its steps) and every other node j,
    event k if j was first in view after k steps of the option, else event N + 1 (RANDOM: never in view)."""
    low_cfg, low_net = low
    cfg = S.GRGSearchConfig(method="hrl-grg", episodes=12, num_envs=1, max_low_steps=5, curriculum_episodes=12,
                            learning_starts=16, batch_size=8, eps_episodes=12, seed=0)
    starts, steps = [], [0]  # (env step at which each option began, its sub-goal); env steps so far
    choose, low_actions = S.GRGSearchAgent.choose, S.GRGSearchAgent.low_actions

    def logged_choose(self, *args):
        sg = choose(self, *args)
        starts.append((steps[0], int(sg[0])))
        return sg

    def counted_low_actions(self, *args):
        steps[0] += 1
        return low_actions(self, *args)

    monkeypatch.setattr(S.GRGSearchAgent, "choose", logged_choose)
    monkeypatch.setattr(S.GRGSearchAgent, "low_actions", counted_low_actions)
    agent, train = S.train_grg_search(cfg, rooms, low_cfg, low_net)
    monkeypatch.undo()
    assert [r.episode for r in train] == list(range(12)) and steps[0] == sum(r.steps for r in train)
    # the (house, pose) row after each env step, the episodes one after another
    rows = np.concatenate([rooms.tables.rows({"house": np.full(r.steps, r.house), "pose_id": np.array(r.path[1:])})
                           for r in train])
    ends = [s for s, _ in starts[1:]] + [steps[0]]
    K, N = agent.K, cfg.max_low_steps
    expected = np.zeros((K + 1, K + 1, N + 1), np.int64)
    for (begin, sg), end in zip(starts, ends):
        assert 1 <= end - begin <= N  # no option outlasts N_max^l
        seen = agent.nodes.visible[rows[begin:end]]  # (steps of the option, K)
        for j in range(K + 1):
            if j != sg:
                expected[sg, j, int(np.argmax(seen[:, j])) if j < K and seen[:, j].any() else N] += 1
    assert np.array_equal(agent.grg.counts, expected)
    assert expected[:, :, :N].sum() > 0  # something was seen: the GRG holds relations, not only "not seen"
    goal = np.array([agent.nodes.node(t) for t in rooms.tasks[0].targets])
    assert (agent.relations(goal)[:, :K] > 0).any()


def _scripted_episode(agent, start, target, actions, subgoal, episodes=1, learning=False):
    """Episodes in room 0 (one after another where the config has one env) where the high level always picks
    `subgoal` and the low level plays `actions`, tested (or, learning, trained: GRG counts and replay, no
    update before `learning_starts`): (the env steps at which the high level chose, the first record)."""
    chosen, steps = [], [0]

    def choose(seen, *_):
        chosen.append(steps[0])
        return np.full(len(seen.mask), subgoal)

    def low_actions(inputs, sg, rng, generator):
        steps[0] += 1
        return np.array([actions[steps[0] - 1]])

    agent.choose, agent.low_actions = choose, low_actions
    tasks = [{"house": 0, "target": target, "start": start}] * episodes
    if learning:
        records = S.run_episodes(agent, episodes, np.random.default_rng(0), learning=True, epsilon=0.0, tasks=tasks)
    else:
        records = S.evaluate_grg_search(agent, tasks, seed=0)
    return chosen, records[0]


def test_an_option_ends_on_its_subgoal_on_the_plan_or_after_n_max_steps(rooms, low):
    """Room 0 (the kitchen), target stove, from pose 0 turning right: the views cycle through
    {fridge, toaster} (pose 0), {dining_table}, {microwave}, {fridge, stove, kitchen_sink, microwave}."""
    low_cfg, low_net = low
    ctx, lattice = rooms.tasks[0].context, rooms.tasks[0].context.lattice
    agent = S.GRGSearchAgent(S.GRGSearchConfig(max_low_steps=5), rooms, low_cfg, low_net)
    K, node = agent.K, agent.nodes.node
    turn = [5] * 40  # rotate_right
    walk = [0]
    for _ in range(4):
        walk.append(int(lattice.next_pose[walk[-1], 5]))
    views = [{agent.nodes.categories[k] for k in np.flatnonzero(agent.nodes.visible[p])} for p in walk]
    assert walk[4] == walk[0] and views == [{"fridge", "toaster"}, {"dining_table"}, {"microwave"},
                                            {"fridge", "stove", "kitchen_sink", "microwave"}, {"fridge", "toaster"}]
    assert not ctx.goals("stove")[1][walk].any()  # the episode runs its 40 steps
    # no plan yet (C = 0 everywhere): a RANDOM option lasts N_max^l = 5 steps
    chosen, record = _scripted_episode(agent, 0, "stove", turn, K)
    assert record.path == (walk[:4] * 11)[:41] and not record.success
    assert chosen == [0, 5, 10, 15, 20, 25, 30, 35]
    # the plan tau*(RANDOM, stove) = RANDOM -> microwave -> stove: an option ends when microwave or stove
    # comes into view, unless it was in view when the option began
    for _ in range(20):
        agent.grg.record(K, {node("microwave"): 1})
        agent.grg.record(node("microwave"), {node("stove"): 1})
    assert agent.grg.plan(K, node("stove"))[0] == [K, node("microwave"), node("stove")]
    chosen, _ = _scripted_episode(agent, 0, "stove", turn, K)
    # 0 -> 2 (microwave appears), 2 -> 3 (stove appears; microwave was in view), 3 -> 8 (all in view at 3:
    # nothing on the plan can appear, N_max^l), and again every 8 steps; the last option ends with the episode
    assert chosen == [0, 2, 3, 8, 10, 11, 16, 18, 19, 24, 26, 27, 32, 34, 35]
    no_termination = S.GRGSearchAgent(S.GRGSearchConfig(method="-termination", max_low_steps=5), rooms, low_cfg,
                                      low_net, grg=agent.grg, low_inputs=agent.low_tables)
    assert _scripted_episode(no_termination, 0, "stove", turn, K)[0] == [0, 5, 10, 15, 20, 25, 30, 35]
    short = S.GRGSearchAgent(S.GRGSearchConfig(max_low_steps=3), rooms, low_cfg, low_net,
                             low_inputs=agent.low_tables)  # a new GRG: no plan, N_max^l = 3
    assert _scripted_episode(short, 0, "stove", turn, K)[0] == list(range(0, 40, 3))
    # a sub-goal reached ends its option: the shortest path from pose 0 to the kitchen sink (8 steps)
    path, actions = lattice.shortest_path(0, ctx.goals("kitchen_sink")[0])
    assert len(actions) == 8 and not ctx.goals("stove")[1][path].any()
    long = S.GRGSearchAgent(S.GRGSearchConfig(max_low_steps=10), rooms, low_cfg, low_net, low_inputs=agent.low_tables)
    walk_on = actions + turn
    chosen, record = _scripted_episode(long, 0, "stove", walk_on, node("kitchen_sink"))
    assert record.path[:9] == path and chosen[:2] == [0, 8]
    chosen, _ = _scripted_episode(long, 0, "stove", walk_on, K)  # RANDOM on the same walk: N_max^l = 10 steps
    assert chosen[:2] == [0, 10]
    # the episode's end ends its option: with N_max^l = 3 the first episode's last option runs 1 step (39 -> 40),
    # and the next episode (the same env) begins with a new choice at once, not 2 steps later; while learning,
    # that option too is counted in the GRG and stored, with its 1 step's discount, not done (no goal reached)
    one_env = S.GRGSearchAgent(S.GRGSearchConfig(method="-termination", max_low_steps=3, num_envs=1), rooms,
                               low_cfg, low_net, low_inputs=agent.low_tables)  # the GRG learns, ends no option
    chosen, record = _scripted_episode(one_env, 0, "stove", turn * 2, K, episodes=2, learning=True)
    assert record.steps == 40 and chosen == list(range(0, 40, 3)) + list(range(40, 80, 3))
    assert one_env.grg.runs.sum() == len(one_env.replay) == len(chosen) == 28
    last = {k: v[13] for k, v in one_env.replay.data.items()}  # the first episode's last option
    assert last["discount"] == pytest.approx(0.99) and last["done"] == 0.0 and last["subgoal"] == K
    assert (one_env.replay.data["discount"][:12] == np.float32(0.99 ** 3)).all()


def test_the_high_level_network_keeps_the_shipped_layout(rooms):
    """HRL-GRG's high level in the houses (`CandidateNet`) has the layers, names and initial draws of chapter 3's
    low level with one output (what the shipped models and the probes' fingerprints were made with), and every
    shipped HRL-GRG model loads into it (strictly)."""
    torch.manual_seed(3)
    net = S.CandidateNet(size=10)
    torch.manual_seed(3)
    old = LowLevelNet(1, size=10)
    mine, theirs = net.state_dict(), old.state_dict()
    assert list(mine) == list(theirs) and all(torch.equal(mine[k], theirs[k]) for k in mine)
    x, depth = torch.rand(5, 4, 10, 10), torch.rand(5, 4, 10, 10)
    assert torch.equal(net(x, depth), old(x, depth).squeeze(1))  # one value per candidate, (B,)
    models = Path(__file__).resolve().parents[1] / "data" / "models" / "grg_search"
    shipped = sorted(models.glob("*/*-HRL-GRG-seed*.pt"))
    assert shipped
    for path in shipped:
        state = torch.load(path, weights_only=True)["high"]
        size = int(round((state["mask_fc.1.weight"].shape[1] / 4) ** 0.5))  # the setting's image size
        S.CandidateNet(size=size).load_state_dict(state)
    kinds = {m: type(S.build_high(S.GRGSearchConfig(method=m), rooms)).__name__ for m in METHODS}
    assert kinds == {"h-dqn": "HighLevelNet", "hrl-grg": "CandidateNet", "-relation": "CandidateNet",
                     "-termination": "CandidateNet", "-high-level": "NoneType"}
