"""Learning you can watch: each chapter's "Watch it learn" agent, trained at its `test` size, ends
every seed's curve above where it began (the last tenth's success above the first tenth's) and above
Random's rate on the same tasks, and the
sentence the notebook prints is the curves' (issue 32, item 1)."""
from __future__ import annotations

import time

import numpy as np
import pytest

from vgpl_edu.experiments import WATCH, watch_function
from vgpl_edu.utils.learning_curves import LiveCurves, tenths

SEEDS = (1, 2, 3)
TEST_SECONDS = 30  # the limit per chapter (a loaded 2-core CI machine; the sizes aim at ~10 s)


@pytest.mark.parametrize("notebook", sorted(WATCH))
def test_the_live_agent_learns_in_every_seed(notebook):
    start = time.perf_counter()
    curves = watch_function(notebook)("test", seeds=SEEDS, progress=False)
    seconds = time.perf_counter() - start
    assert isinstance(curves, LiveCurves)
    assert curves.seeds == list(SEEDS)
    ends = curves.ends()
    assert all(curves.rises().values()), f"{notebook}: a seed's last tenth is not above its first: {ends}"
    assert "rose in every one of the 3 seeds" in curves.describe()
    random = curves.random_rate()
    assert all(last > random for _, last in ends.values()), f"{notebook}: a seed ends at or below Random's {random:.2f}: {ends}"
    assert seconds < TEST_SECONDS * 2, f"{notebook}: the test size took {seconds:.0f} s"


def test_describe_is_written_from_the_curves():
    x = np.arange(1, 21)
    up = np.linspace(0.0, 1.0, 20)
    flat = np.full(20, 0.3)
    curves = LiveCurves("A", x, {1: up, 2: flat}, {1: 0.1, 2: np.full(20, 0.1)}, "test", 1.0)
    assert curves.rises() == {1: True, 2: False}
    assert tenths(up) == (pytest.approx(up[:2].mean()), pytest.approx(up[-2:].mean()))
    text = curves.describe()
    assert "rose in 1 of the 2 seeds (seed 1), not in the others" in text
    assert "Random on the same tasks: 0.10" in text
    down = LiveCurves("A", x, {1: up[::-1]}, {1: 0.0}, "test", 1.0)
    assert "did not rise in any of the 1 seeds" in down.describe()
    back = LiveCurves.from_json(curves.to_json())
    assert back.rises() == curves.rises() and back.describe() == text


def test_live_curves_refuse_mismatched_seeds_and_lengths():
    with pytest.raises(ValueError, match="same seeds"):
        LiveCurves("A", [0, 1], {1: [0, 1]}, {2: 0.0}, "test", 0.0)
    with pytest.raises(ValueError, match="seed 1's curve has"):
        LiveCurves("A", [0, 1, 2], {1: [0, 1]}, {1: 0.0}, "test", 0.0)


def test_the_hrl_grg_watcher_changes_no_trained_number():
    """`train_grg_search`'s `on_episodes` (`agents.options.run_options`' hook, where notebook 04b's watch tests
    the agent) changes nothing the training computes: the same high level, GRG counts and training episodes
    with a tester that runs the agent's own high level and GRG on fixed starts at every call, and without."""
    import dataclasses

    import torch

    from vgpl_edu.agents import grg_search as G
    from vgpl_edu.experiments.grg_search import watch as W
    from vgpl_edu.experiments.grg_search.models import hier_config, low_config, low_net

    s = W.WatchSize.at("smoke")
    task = W.watch_rooms(s)
    low_cfg, low = low_config("rooms", s.low_budget, 1), low_net("rooms", s.low_budget, 1)
    low_inputs = G.low_tables(task, low_cfg)
    tests = task.test_tasks(s.tests, W.WATCH_SEED)
    cfg = dataclasses.replace(hier_config("HRL-GRG", "rooms", s.low_budget, 3), episodes=12, curriculum_episodes=6,
                              eps_episodes=6, batch_size=4, learning_starts=4)
    calls = []

    def test_now(agent, ended):
        tester = G.GRGSearchAgent(dataclasses.replace(agent.cfg, num_envs=len(tests), replay_size=1), task, low_cfg,
                                  low, grg=agent.grg, high=agent.high, low_inputs=low_inputs)
        calls.append((ended, [r.success for r in G.evaluate_grg_search(tester, tests, seed=3, epsilon=0.0)]))

    plain, plain_runs = G.train_grg_search(cfg, task, low_cfg, low, low_inputs=low_inputs, quiet=True)
    watched, watched_runs = G.train_grg_search(cfg, task, low_cfg, low, low_inputs=low_inputs, quiet=True,
                                               on_episodes=test_now)
    assert calls and calls[-1][0] == cfg.episodes  # the hook ran, up to the last episode
    assert plain.learner.updates == watched.learner.updates > 0
    assert all(torch.equal(a, b) for a, b in zip(plain.high.state_dict().values(), watched.high.state_dict().values()))
    assert np.array_equal(plain.grg._counts, watched.grg._counts) and plain.grg.runs.sum() > 0
    assert [(r.success, r.steps, r.path) for r in plain_runs] == [(r.success, r.steps, r.path) for r in watched_runs]
