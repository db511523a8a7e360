"""HIEM's pieces (chapter 3, `vgpl_edu.agents.hiem`): the variants' flags, alpha's schedule, Eq. 3.2's
target, the termination loss of Eq. 3.5, Eq. 3.6's target and the networks of Figure 3.2, by hand."""
import math

import pytest
import torch

from vgpl_edu.agents.common import extrinsic_target, termination_loss
from vgpl_edu.agents.hiem import VARIANTS, HIEMConfig, alpha_schedule, best_option_value, intrinsic_target
from vgpl_edu.agents.nets import HighLevelNet, LowLevelNet


def test_alpha_schedule_is_the_public_codes():
    # max((10000 - max(episode - 100, 0)) / 10000, 0)
    assert alpha_schedule(0, 10_000, 100) == 1.0 and alpha_schedule(100, 10_000, 100) == 1.0
    assert alpha_schedule(101, 10_000, 100) == pytest.approx(1 - 1e-4)
    assert alpha_schedule(5_100, 10_000, 100) == 0.5
    assert alpha_schedule(10_100, 10_000, 100) == 0.0 and alpha_schedule(50_000, 10_000, 100) == 0.0
    with pytest.raises(ValueError, match="decay_episodes must be positive"):
        alpha_schedule(0, 0, 100)


def test_the_ablations_change_exactly_what_they_name():
    assert set(VARIANTS) == {"HIEM", "HIEM-term", "HIEM-low", "HIEM-proxy", "h-DQN"}
    hdqn, proxy, low, term, full = (HIEMConfig(variant=v) for v in ("h-DQN", "HIEM-proxy", "HIEM-low", "HIEM-term",
                                                                     "HIEM"))
    assert not hdqn.learns_termination and all(hdqn.alpha(e) == 1.0 for e in (0, 5_000, 10**6))  # never Q_l^e
    assert proxy.learns_termination and all(proxy.alpha(e) == 0.0 for e in (0, 10**6))  # never the proxy
    assert low.learns_termination and low.alpha(10**6) == 1.0
    assert not term.learns_termination and term.alpha(5_100) == full.alpha(5_100) == 0.5
    assert full.learns_termination and full.alpha(0) == 1.0 and full.alpha(10**6) == 0.0
    with pytest.raises(ValueError, match="variant must be one of"):
        HIEMConfig(variant="HIEM-fast")
    with pytest.raises(ValueError, match="gamma must lie in"):
        HIEMConfig(gamma=0.0)


def test_extrinsic_target_is_eq_3_2_with_the_greedy_high_level():
    reward, done = torch.tensor([0.0, 1.0]), torch.tensor([0.0, 1.0])
    beta, q_option, q_best = torch.tensor([0.25, 0.5]), torch.tensor([2.0, 5.0]), torch.tensor([4.0, 7.0])
    # 0 + 0.9 * (0.75 * 2 + 0.25 * 4) = 2.25; the goal reached: the reward alone
    got = extrinsic_target(reward, done, 0.9, beta, q_option, q_best)
    assert torch.allclose(got, torch.tensor([2.25, 1.0]))
    # never terminating (h-DQN, HIEM-term): the option's own value; always: the best one's
    assert torch.allclose(extrinsic_target(reward[:1], done[:1], 0.9, torch.zeros(1), q_option[:1], q_best[:1]),
                          torch.tensor([1.8]))
    assert torch.allclose(extrinsic_target(reward[:1], done[:1], 0.9, torch.ones(1), q_option[:1], q_best[:1]),
                          torch.tensor([3.6]))


def test_the_best_option_is_valued_the_double_dqn_way():
    online = torch.tensor([[1.0, 3.0, -math.inf], [5.0, 2.0, 0.0], [-math.inf, -math.inf, -math.inf]])
    target = torch.tensor([[10.0, 20.0, 30.0], [7.0, 8.0, 9.0], [1.0, 2.0, 3.0]])
    # online picks (sub-goal 1, sub-goal 0), target values; no sub-goal available: 0
    assert best_option_value(online, target).tolist() == [20.0, 7.0, 0.0]


def test_termination_loss_raises_term_only_where_the_option_is_worse_by_more_than_the_margin():
    term = torch.tensor([0.5, 0.5, 0.5], requires_grad=True)
    q_option = torch.tensor([1.0, 2.0, 1.998], requires_grad=True)
    v = torch.tensor([2.0, 2.0, 2.0])
    loss = termination_loss(term, q_option, v, margin=0.005)
    loss.backward()
    # d/dterm of mean(term * (q - v + 0.005)) = (q - v + 0.005) / 3
    assert torch.allclose(term.grad, torch.tensor([-0.995, 0.005, 0.003]) / 3)
    assert q_option.grad is None or torch.all(q_option.grad == 0)  # stopgrad: the values get no gradient
    # a descent step raises term for the bad option and lowers it for the others
    stepped = term.detach() - 1.0 * term.grad
    assert stepped[0] > 0.5 and stepped[1] < 0.5 and stepped[2] < 0.5


def test_intrinsic_target_is_eq_3_6():
    q_next = torch.tensor([[1.0, 4.0], [2.0, 0.5]])
    got = intrinsic_target(torch.tensor([0.0, 1.0]), torch.tensor([0.0, 1.0]), 0.9, q_next)
    assert torch.allclose(got, torch.tensor([3.6, 1.0]))


def test_the_networks_of_figure_3_2():
    torch.manual_seed(0)
    high = HighLevelNet(n_classes=12, n_targets=6, n_subgoals=13)
    semantic, depth, target = torch.rand(2, 4, 12, 10, 10), torch.rand(2, 4, 10, 10), torch.eye(6)[:2]
    q, term = high(semantic, depth, target)
    assert q.shape == term.shape == (2, 13) and torch.all((term > 0) & (term < 1))
    assert high.reduce.out_channels == 1 and high.reduce.kernel_size == (1, 1)  # the 1 x 1 convolution
    extrinsic, proxy = LowLevelNet(n_actions=6, n_targets=6), LowLevelNet(n_actions=6)
    mask = torch.rand(2, 4, 10, 10)
    assert extrinsic(mask, depth, target).shape == proxy(mask, depth).shape == (2, 6)
    with pytest.raises(ValueError, match="needs the target one-hot"):
        extrinsic(mask, depth)


def test_the_subgoal_space_of_a_house():
    import numpy as np

    from vgpl_edu.agents.hiem import RANDOM, SubgoalSpace
    from vgpl_edu.envs.object_search import ObjectSearchEnv
    from vgpl_edu.world import generate_house
    from vgpl_edu.world.catalog import label_of

    ctx = ObjectSearchEnv(generate_house(3, preset="single_room", room_types=("living_room",)), action_set="nav6",
                          backend="tabulated", observation=("depth10",)).ctx
    space = SubgoalSpace(ctx)
    assert space.names[-1] == RANDOM and set(space.names[:-1]) == set(ctx.searchable) and len(space) == len(space.names)
    poses = np.arange(len(ctx.lattice))
    avail = space.available(poses)
    for k, name in enumerate(space.names[:-1]):  # in view exactly where the camera sees some of it
        assert np.array_equal(avail[:, k], ctx.table.areas[:, label_of(name)] > 0)
    assert avail[:, -1].all()  # random is always available
    sofa = space.index("sofa")
    goals = ctx.goals("sofa")[0]
    reward = space.intrinsic_reward(poses, np.full(len(poses), sofa))
    assert set(np.flatnonzero(reward)) == set(goals.tolist()) and reward.dtype == np.float32
    assert not space.intrinsic_reward(goals, np.full(len(goals), space.index(RANDOM))).any()  # random never pays
    assert avail[goals, sofa].all()  # a goal pose of an object sees it
    with pytest.raises(ValueError, match="without a reachable goal pose"):
        SubgoalSpace(ctx, ["toaster"])
    with pytest.raises(ValueError, match="unknown sub-goal"):
        space.index("dragon")


def test_the_inputs_history_and_channels():
    import numpy as np

    from vgpl_edu.agents.hiem import SubgoalSpace
    from vgpl_edu.agents.search import FrameHistory, SearchTables, semantic_channels, subgoal_inputs, to_tensors
    from vgpl_edu.envs.observations import resize_area
    from vgpl_edu.world.catalog import label_of

    history = FrameHistory(num_envs=2, history=3, size=2)
    history.reset([0, 1], np.array([np.full((2, 2), 1.0), np.full((2, 2), 2.0)]))
    assert history.frames[0].tolist() == [[[1, 1], [1, 1]]] * 3  # the first frame repeated
    out = history.push(np.array([np.full((2, 2), 5.0), np.full((2, 2), 6.0)]))
    assert out[:, :, 0, 0].tolist() == [[1, 1, 5], [2, 2, 6]]  # oldest first
    history.reset([1], np.array([np.full((2, 2), 9.0)]))  # one env's new episode leaves the other alone
    assert history.frames[:, :, 0, 0].tolist() == [[1, 1, 5], [9, 9, 9]]
    with pytest.raises(ValueError, match="must be positive"):
        FrameHistory(0)
    poses = FrameHistory(num_envs=2, history=4, size=None, dtype=np.int64)  # pose ids: one number per frame
    poses.reset([0, 1], np.array([7, 8]))
    assert poses.push(np.array([9, 10])).tolist() == [[7, 7, 7, 9], [8, 8, 8, 10]]

    labels10 = np.array([[[3, 4], [4, 0]]])  # one 2 x 2 frame
    masks = semantic_channels(labels10, np.array([4, 3, 7]))
    assert masks.shape == (1, 3, 2, 2) and masks[0, 0].tolist() == [[0, 1], [1, 0]] and not masks[0, 2].any()

    task = _task()
    tables, space = SearchTables(task), SubgoalSpace(task.context)
    sofa = tables.channel("sofa")
    pose = int(np.argmax(task.context.table.areas[:, label_of("sofa")]))  # where the sofa fills the view most
    expected = resize_area((task.context.table.semantic[pose] == label_of("sofa")).astype(np.float32))
    assert np.allclose(tables.channels[pose, sofa], expected) and expected.max() > 0.5  # the share of each cell
    state = {"poses": np.array([[pose] * 4, [pose] * 4]), "target": np.zeros((2, 3), np.float32)}
    semantic, depth, target = to_tensors(state, tables)
    assert semantic.shape == (2, 4, len(task.house.categories), 10, 10) and depth.shape == (2, 4, 10, 10)
    assert float(depth.max()) <= 1.0  # metres / 10
    mask, _ = subgoal_inputs(state, tables, space.channels(tables)[[space.index("sofa"), len(space) - 1]])
    assert np.allclose(mask[0, -1].numpy(), expected) and not mask[1].any()  # random: no channel
    with pytest.raises(ValueError, match="unknown category"):
        tables.channel("dragon")


def test_the_predicted_images_plug_into_the_tables_and_the_subgoals():
    """`SearchTask.images="predicted"`: the tables and the available sub-goals come from the segmenter;
    a segmenter that returns the camera's images gives exactly the ground-truth tables."""
    import numpy as np

    from vgpl_edu.agents.hiem import SubgoalSpace
    from vgpl_edu.agents.search import SearchTables, SearchTask
    from vgpl_edu.world.catalog import label_of

    task = _task()
    ctx, truth = task.context, SearchTables(task)
    labels = np.array([label_of(c) for c in ctx.searchable])
    assert np.array_equal(truth.visible[:, [truth.channel(c) for c in ctx.searchable]], ctx.table.areas[:, labels] > 0)
    camera = SearchTask(task.house, task.targets, images="predicted",
                        segmenter=lambda c: (c.table.semantic, c.table.depth))
    same = SearchTables(camera)
    assert np.array_equal(same.channels, truth.channels) and np.allclose(same.depth, truth.depth)
    sofa = label_of("sofa")
    blind = SearchTask(task.house, task.targets, images="predicted",  # a segmenter that never sees the sofa
                       segmenter=lambda c: (np.where(c.table.semantic == sofa, 0, c.table.semantic), c.table.depth))
    tables = SearchTables(blind)
    assert not tables.channels[:, tables.channel("sofa")].any() and not tables.visible[:, tables.channel("sofa")].any()
    space, gt_space = SubgoalSpace(ctx, tables=tables), SubgoalSpace(ctx)
    poses = np.arange(len(ctx.lattice))
    k = space.index("sofa")
    assert not space.available(poses)[:, k].any() and gt_space.available(poses)[:, k].any()
    assert np.array_equal(space.intrinsic_reward(poses, np.full(len(poses), k)),  # reached: the true scene's
                          gt_space.intrinsic_reward(poses, np.full(len(poses), k)))
    wrong = SearchTask(task.house, task.targets, images="predicted", segmenter=lambda c: (c.table.semantic[:, ::2], c.table.depth))
    with pytest.raises(ValueError, match="the segmenter gave"):
        SearchTables(wrong)


def test_the_image_size_is_a_task_field_the_tables_and_networks_follow():
    """`SearchTask.size`: chapter 5.4.2's rooms see 30 x 30 images through the same tables and trunks;
    the tables are built once per task and cannot be written to."""
    import numpy as np

    from vgpl_edu.agents.flat import FlatNet
    from vgpl_edu.agents.option_critic import OptionCriticNet
    from vgpl_edu.agents.search import SearchTask, to_tensors

    task = _task()
    assert task.tables is task.tables and task.tables.channels.shape[-2:] == (10, 10)
    with pytest.raises(ValueError, match="read-only"):
        task.tables.depth[0, 0, 0] = 1.0
    big = SearchTask(task.house, task.targets, size=30)
    tables = big.tables
    K = len(task.house.categories)
    assert tables.channels.shape == (len(task.context.lattice), K, 30, 30) and tables.depth.shape[-2:] == (30, 30)
    assert np.array_equal(tables.visible, task.tables.visible)  # the same scene, only finer
    # a cell of the 10 x 10 grid is the mean of its 3 x 3 block of the 30 x 30 one (area resizing)
    coarse = tables.channels.reshape(*tables.channels.shape[:2], 10, 3, 10, 3).mean(axis=(3, 5))
    assert np.allclose(coarse, task.tables.channels, atol=1e-5)
    state = {"poses": np.zeros((2, 4), np.int64), "target": np.zeros((2, big.target_dim), np.float32)}
    inputs = to_tensors(state, tables)
    assert FlatNet(K, big.target_dim, size=30)(*inputs).shape == (2, 6)
    assert OptionCriticNet(K, big.target_dim, size=30)(*inputs)[0].shape == (2, 4)
    for bad in (0, 2.5):
        with pytest.raises(ValueError, match="size must be a positive int"):
            SearchTask(task.house, task.targets, size=bad)


def _task():
    from vgpl_edu.experiments.hiem import HOUSE_3_1, search_task

    return search_task(HOUSE_3_1)


def _agent(variant: str, num_envs: int = 4, with_proxy: bool = True):
    import numpy as np

    from vgpl_edu.agents.hiem import NUM_ACTIONS, HIEMAgent, HIEMConfig, SubgoalSpace, build_nets
    from vgpl_edu.agents.search import SearchTables

    task = _task()
    cfg = HIEMConfig(variant=variant, alpha_decay_episodes=10, alpha_delay_episodes=0)
    high, low = build_nets(task, cfg)
    proxy = LowLevelNet(NUM_ACTIONS) if with_proxy else None
    space, tables = SubgoalSpace(task.context), SearchTables(task)
    return task, cfg, space, HIEMAgent(cfg, space, tables, high, low, proxy, num_envs, np.random.default_rng(0))


def test_the_ablation_flags_change_how_the_agent_acts():
    import numpy as np

    from vgpl_edu.agents.hiem import EXTRINSIC, PROXY, RANDOM_ACTS, build_nets
    from vgpl_edu.world.catalog import label_of

    # h-DQN: no Q_l^e at all, the proxy acts for every option, term never ends one early
    task, cfg, space, agent = _agent("h-DQN")
    assert build_nets(task, cfg)[1] is None and agent.low is None
    sofa = space.index("sofa")
    ctx = task.context
    seen = np.flatnonzero((ctx.table.areas[:, label_of("sofa")] > 0) & ~ctx.goals("sofa")[1])[:4]
    state = {"poses": np.repeat(seen[:, None], 4, axis=1), "target": np.zeros((4, task.target_dim), np.float32)}
    from vgpl_edu.agents.search import to_tensors

    for _ in range(5):
        agent.needs_option[:] = True
        agent.propose(state, agent.high(*to_tensors(state, agent.tables))[0], epsilon=1.0,
                      alpha=np.full(4, cfg.alpha(10**6)))
        assert set(agent.actor.tolist()) <= {PROXY, RANDOM_ACTS}
    agent.subgoal[:], agent.option_steps[:], agent.needs_option[:] = sofa, 0, False
    import torch

    always = torch.ones(4, len(space))  # term(s') = 1 everywhere: ignored, h-DQN learns no termination
    forced = agent.end_options(seen, np.zeros(4, bool))
    agent.draw_terminations(always)
    assert not forced.any() and not agent.needs_option.any()  # the sofa still in view, not reached, 1 step
    agent.option_steps[:] = cfg.max_option_steps - 1
    assert agent.end_options(seen, np.zeros(4, bool)).all()  # the 25-step cap forces the end
    agent.needs_option[:], agent.option_steps[:] = False, 0
    agent.end_options(seen, np.ones(4, bool))  # the episode ended: a new option, though nothing forced it
    assert agent.needs_option.all()
    # HIEM: the same term(s') = 1 ends every option at once
    _, _, _, full = _agent("HIEM")
    full.subgoal[:], full.needs_option[:] = sofa, False
    assert not full.end_options(seen, np.zeros(4, bool)).any() and not full.needs_option.any()
    full.draw_terminations(always)
    assert full.needs_option.all()
    full.needs_option[:] = False
    full.draw_terminations(torch.zeros(4, len(space)))  # term = 0: every option goes on
    assert not full.needs_option.any()
    # reaching the sub-goal's goal pose or losing it from view is forced for every variant
    goal = ctx.goals("sofa")[0][:1]
    agent.subgoal[:], agent.option_steps[:] = sofa, 0
    assert agent.end_options(np.repeat(goal, 4), np.zeros(4, bool)).all()
    # HIEM-proxy: no proxy needed, the extrinsic low level acts for every non-random option
    _, pcfg, _, pagent = _agent("HIEM-proxy", with_proxy=False)
    pagent.propose(state, pagent.high(*to_tensors(state, pagent.tables))[0], epsilon=1.0,
                   alpha=np.full(4, pcfg.alpha(0)))
    assert set(pagent.actor.tolist()) <= {EXTRINSIC, RANDOM_ACTS}
    with pytest.raises(ValueError, match="needs the pre-trained proxy"):
        _agent("HIEM", with_proxy=False)


def _tiny_task():
    from vgpl_edu.agents.search import SearchTask
    from vgpl_edu.world import Box, House, PlacedObject, RobotStart, Room, Wall

    size, t = 2.4, 0.06
    walls = [Wall(Box(0.0, 0.0, size, t), "living_room"), Wall(Box(0.0, size - t, size, size), "living_room"),
             Wall(Box(0.0, t, t, size - t), "living_room"), Wall(Box(size - t, t, size, size - t), "living_room")]
    objects = [PlacedObject("tv", size - 0.25, size / 2, 180), PlacedObject("houseplant", 0.35, 0.35, 0)]
    house = House(size, size, [Room("room", "living_room", Box(0.0, 0.0, size, size))], walls, objects,
                  RobotStart(size / 2, size / 2, 0), name="tiny").validate()
    return SearchTask(house, ("tv", "houseplant"))


def test_the_proxy_learns_to_approach_a_visible_object():
    """Learning test: after a short pre-training (Eq. 3.6) the proxy approaches a visible object
    within one option's 25 steps far more often than random actions do, on the same starts."""
    import torch

    from vgpl_edu.agents.baselines import RandomPolicy
    from vgpl_edu.agents.common import NUM_ACTIONS, TrainConfig
    from vgpl_edu.agents.hiem_proxy import ProxyPolicy, approach_env, train_proxy
    from vgpl_edu.evaluation import evaluate

    torch.set_num_threads(1)
    task = _tiny_task()
    proxy, record = train_proxy(task, TrainConfig(steps=12_000, num_envs=16, seed=3, learning_starts=500))
    assert not any(p.requires_grad for p in proxy.parameters())  # frozen after pre-training
    env = approach_env(task, 100)
    learned = evaluate(ProxyPolicy(task, proxy, epsilon=0.05, seed=0), env, 200, seed=100, progress=False).summary()
    random = evaluate(RandomPolicy(NUM_ACTIONS, seed=0), env, 200, seed=100, progress=False).summary()
    assert learned["SR"] > random["SR"] + 0.25, (learned, random, record["curve"][-3:])


def test_the_extrinsic_low_level_can_start_as_the_proxy():
    import torch


    torch.manual_seed(0)
    proxy, low = LowLevelNet(6), LowLevelNet(6, n_targets=5)
    mask, depth, target = torch.rand(3, 4, 10, 10), torch.rand(3, 4, 10, 10), torch.eye(5)[:3]
    assert not torch.allclose(low(mask, depth, target), proxy(mask, depth))
    low.start_from(proxy)
    assert torch.allclose(low(mask, depth, target), proxy(mask, depth), atol=1e-6)  # Q_l^e = Q_l^i at the start
    with pytest.raises(ValueError, match="copies a proxy"):
        proxy.start_from(low)


def test_option_value_is_eq_3_1():
    from vgpl_edu.agents.hiem import option_value

    q_low = torch.tensor([[1.0, 3.0, 2.0]])
    assert option_value(q_low).item() == 3.0  # the greedy low level
    assert option_value(q_low, torch.tensor([[0.5, 0.25, 0.25]])).item() == pytest.approx(0.5 + 0.75 + 0.5)
