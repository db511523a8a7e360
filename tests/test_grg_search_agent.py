"""HRL-GRG for object search (`vgpl_edu.agents.grg_search`): the node tables, one option's GRG events
and termination, and every method's training and test loop at a tiny scale on two rooms."""
import numpy as np
import pytest

from vgpl_edu.agents import gaple
from vgpl_edu.agents import grg_search as S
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
    net, _ = gaple.train_approach(cfg, S.low_tables(rooms, cfg), budget="smoke")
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


@pytest.mark.parametrize("method", S.METHODS)
def test_every_method_trains_and_tests_on_two_rooms(rooms, low, method):
    low_cfg, low_net = low
    cfg = S.GRGSearchConfig(method=method, episodes=24, num_envs=8, max_low_steps=5, curriculum_episodes=12,
                            learning_starts=16, batch_size=8, eps_episodes=12, seed=0)
    agent, train = S.train_grg_search(cfg, rooms, low_cfg, low_net)
    assert len(train) == 24 and all(r is not None for r in train)
    if cfg.flags.uses_grg:  # the ended options were counted: some sub-goal rows of the GRG hold counts
        assert agent.grg.counts.sum() > 0
    else:
        assert agent.grg.counts.sum() == 0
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
