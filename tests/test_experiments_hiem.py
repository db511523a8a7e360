"""Tables 3.1 and 3.2 (`vgpl_edu.experiments.hiem`) at the smoke budget: the rows named as the
dissertation names them, the intervals over the training seeds, the claims, a --ship round trip that
re-tests the same rows from the shipped files alone, and Figure 3.3's episodes."""
import copy
import json

import numpy as np
import pytest
import torch

from vgpl_edu.agents.hiem import HIEMConfig, HIEMPolicy, train_hiem
from vgpl_edu.agents.hiem_proxy import train_proxy
from vgpl_edu.evaluation import evaluate
from vgpl_edu.experiments import RunOptions, reproduce
from vgpl_edu.experiments import hiem as exp
from vgpl_edu.experiments.base import find_claim
from vgpl_edu.utils import TorchThreads
from vgpl_edu.utils.stats import BASELINE_DID_NOT_LEARN, DOES_NOT_HOLD, HOLDS, NOT_SEPARATED, VERDICTS, compare

from conftest import model_sandbox


@pytest.fixture
def sandbox(tmp_path, monkeypatch):
    from vgpl_edu.experiments import approach  # the predicted rows' segmentation network

    model_sandbox(tmp_path, monkeypatch, exp, approach)
    exp.search_task.cache_clear()
    return tmp_path


@pytest.mark.slow
def test_table_3_1_at_smoke_ships_and_retests_from_the_shipped_models(sandbox, monkeypatch):
    options = RunOptions(workers=1, seeds=(1, 2))  # in this process, so that the sandbox holds
    result = reproduce("table3.1", "smoke", sandbox / "a", options, ship=True)
    rows = {r["method"]: r for r in result["rows"]}
    assert list(rows) == list(exp.METHODS_3_1) == [r["method"] for r in result["dissertation"]]
    for m, r in rows.items():
        assert r["n_seeds"] == 2 and len(r["SR_seeds"]) == 2 and 0.0 <= r["SR"] <= 1.0
        assert r["SR_ci"][0] <= r["SR"] <= r["SR_ci"][1] and 0.0 <= r["SPL"] <= r["SR"] + 1e-9
        assert (r["train_seconds"] is None) == (m in ("Oracle", "Random"))
    assert rows["Oracle"]["SR"] == rows["Oracle"]["SPL"] == 1.0 and rows["Oracle"]["AS"] == rows["Oracle"]["MS"]
    # every learned method of both seeds, and each seed's proxies, shipped, with the segmentation network
    shipped = sorted(p.name for p in (sandbox / "models" / "hiem" / "smoke").glob("*.pt"))
    assert len(shipped) == 2 * (len(exp.LEARNED) + 1 + len(exp.METHODS_PREDICTED) + 1)
    assert {"house2-proxy-seed1.pt", "house2-proxy-predicted-seed1.pt", "house2-HIEM-predicted-seed2.pt"} <= set(shipped)
    assert list((sandbox / "models" / "approach" / "smoke").glob("segdepth*.pt"))
    assert result["provenance"]["models"] == "shipped"
    # from the shipped files alone, in an empty cache: the same rows, nothing trained
    monkeypatch.setattr(exp.CHAPTER, "checkpoints", sandbox / "empty")
    again = reproduce("table3.1", "smoke", sandbox / "b", RunOptions(workers=1, seeds=(1, 2), models="shipped"))
    assert again["rows"] == result["rows"] and not (sandbox / "empty").exists()
    assert json.loads((sandbox / "b" / "table3.1.json").read_text())["rows"] == result["rows"]
    # the claims of section 3.4.3, each with a verdict, found by their ids
    found = exp.TABLE_3_1.claims(result)
    assert len(found) == len({c["id"] for c in found}) == ((len(exp.LEARNED) - 1) + len(exp.INTRINSIC) * len(
        exp.NO_INTRINSIC) + 2 + len(exp.METHODS_PREDICTED) + 2)
    assert {c["verdict"] for c in found} <= set(VERDICTS)
    assert all({"effect", "effect_ci"} <= set(c) for c in found)
    assert find_claim(found, "table3.1/predicted_spl_above/HIEM-predicted/DQN-predicted")["claim"] == (
        "on predicted images too, HIEM's SPL above DQN's")
    assert find_claim(found, "table3.1/termination_helps/HIEM/HIEM-term")["claim"] == (
        "termination helps: HIEM's SPL above HIEM-term's")
    assert find_claim(found, "table3.1/spl_above/HIEM/HIEM-term")["claim"] == "HIEM's SPL above HIEM-term's"
    text = exp.TABLE_3_1.format(result)
    assert "with 95% t intervals over the seeds" in text and "bootstrap" not in text
    assert "over the training seeds (Welch's t; effect = a - b; a learned method not above Random: 'baseline did " \
           "not learn'):\n[table3.1] HIEM's SPL above A2C's: " in text
    # Figure 3.3: four methods from one start, the hierarchical ones with one option label per step
    fig = exp.figure_3_3("smoke", 1)
    assert fig["task"]["target"] == "tv" and list(fig["runs"]) == ["DQN", "H-DQN", "HIEM-low", "HIEM"]
    for m, (path, options) in fig["runs"].items():
        assert len(path) == fig["records"][m].steps + 1
        assert (options is None) == (m == "DQN") and (options is None or len(options) == len(path) - 1)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from vgpl_edu.plotting import plot_option_trajectories, plot_option_trajectory, plot_who_acts

    task = exp.search_task(exp.HOUSE_3_1)
    _, axes = plot_option_trajectories(task.house, task.context.lattice, fig["runs"], target="tv")
    labels = axes[3].get_legend_handles_labels()[1]  # HIEM's legend: one entry per option kind, then start / end
    assert any(label.startswith("approach ") or label.startswith("random") for label in labels)
    path, options = fig["runs"]["HIEM"]
    with pytest.raises(ValueError, match="one label per step"):
        plot_option_trajectory(task.house, task.context.lattice, path, options[:-1])
    _, ax = plot_who_acts(options, ["proxy"] * len(options))
    assert ax.get_xlim() == (0, len(options))
    with pytest.raises(ValueError, match="one entry per step"):
        plot_who_acts(options, ["proxy"])
    plt.close("all")


@pytest.mark.slow
def test_table_3_2_averages_spl_over_four_other_houses(sandbox):
    result = reproduce("table3.2", "smoke", sandbox / "a", RunOptions(workers=1))
    assert [r["method"] for r in result["rows"]] == list(exp.METHODS_3_2)
    assert result["houses"] == list(exp.HOUSES_3_2) and exp.HOUSE_3_1 not in exp.HOUSES_3_2
    for r in result["rows"]:
        assert set(r["SPL_houses"]) == {str(h) for h in exp.HOUSES_3_2}
        assert r["SPL"] == pytest.approx(np.mean(list(r["SPL_houses"].values())), abs=1e-3)  # one seed at smoke
    found = exp.TABLE_3_2.claims(result)
    assert [c["id"] for c in found] == [f"table3.2/spl_above/HIEM/{m}" for m in exp.METHODS_3_2 if m != "HIEM"]


def _rows(**seeds):
    """Rows of Table 3.1 with every metric's per-seed values the given ones (SR and SPL alike)."""
    return [{"method": m, **{f"{k}_seeds": v for k in exp.METRICS}} for m, v in seeds.items()]


def test_claims_compare_the_seeds_and_gate_on_random():
    """A claim's verdict is `compare` on the rows' per-seed values (unpaired; SR with the test list's
    length as `trials`), with its effect; against a learned method whose score is not above Random's
    it is "baseline did not learn", never "holds"."""
    learned = [0.60, 0.62, 0.61, 0.63, 0.60]
    rows = _rows(Random=[0.20, 0.22, 0.21, 0.19, 0.20], A2C=[0.21, 0.19, 0.20, 0.22, 0.18],
                 DQN=learned, OC=learned, **{"H-DQN": [0.30, 0.31, 0.29, 0.30, 0.32]},
                 **{m: [0.90, 0.91, 0.89, 0.92, 0.90] for m in ("HIEM-proxy", "HIEM-low", "HIEM-term", "HIEM")})
    found = {c["id"]: c for c in exp.table_3_1_claims(rows, trials=100)}
    a2c = found["table3.1/spl_above/HIEM/A2C"]  # far above A2C, but A2C is not above Random
    assert a2c["verdict"] == BASELINE_DID_NOT_LEARN and a2c["baseline_vs_random"] == NOT_SEPARATED
    expected = compare([0.90, 0.91, 0.89, 0.92, 0.90], [0.21, 0.19, 0.20, 0.22, 0.18])
    assert a2c["effect"] == round(expected.effect, 4) and a2c["effect_ci"] == [round(v, 4) for v in expected.effect_ci]
    assert found["table3.1/spl_above/HIEM/DQN"]["verdict"] == HOLDS  # DQN learned: the comparison as it is
    assert found["table3.1/spl_above/HIEM/DQN"]["baseline_vs_random"] == HOLDS
    assert found["table3.1/spl_above/HIEM/HIEM-low"]["verdict"] == NOT_SEPARATED  # the same values
    assert found["table3.1/intrinsic_helps/H-DQN/DQN"]["verdict"] == DOES_NOT_HOLD
    # SR is a success rate: the t interval is floored at the binomial spread of `trials` episodes
    sr = exp.above(rows, "HIEM", "HIEM-low", "SR", trials=100)
    assert sr == compare([0.90, 0.91, 0.89, 0.92, 0.90], [0.90, 0.91, 0.89, 0.92, 0.90], trials=100)
    assert sr.effect_ci[1] - sr.effect_ci[0] > 0.05  # identical seeds still leave the test episodes' spread
    spl = exp.above(rows, "HIEM", "HIEM-low", "SPL", trials=100)  # SPL is no success rate: no floor
    assert spl == compare([0.90, 0.91, 0.89, 0.92, 0.90], [0.90, 0.91, 0.89, 0.92, 0.90])
    assert spl.effect_ci[1] - spl.effect_ci[0] < sr.effect_ci[1] - sr.effect_ci[0]
    # Table 3.2: Random itself is not gated
    plain = [{"method": m, "SPL_seeds": r["SPL_seeds"]} for r, m in zip(rows, [r["method"] for r in rows])]
    got = {c["id"]: c for c in exp.table_3_2_claims([r for r in plain if r["method"] in exp.METHODS_3_2])}
    assert got["table3.2/spl_above/HIEM/Random"]["verdict"] == HOLDS and "baseline_vs_random" not in got[
        "table3.2/spl_above/HIEM/Random"]
    assert got["table3.2/spl_above/HIEM/A2C"]["verdict"] == BASELINE_DID_NOT_LEARN


def test_the_test_list_is_fixed_and_shared():
    task = exp.search_task(exp.HOUSE_3_1)
    assert len(task.targets) == 6 and "tv" in task.targets and "sofa" in task.targets
    a, b = task.test_tasks(30, exp.TEST_SEED), task.test_tasks(30, exp.TEST_SEED)
    assert a == b and {t["target"] for t in a} == set(task.targets)
    ctx = task.context
    assert all(t["start"] in set(ctx.start_poses(t["target"]).tolist()) for t in a)
    with pytest.raises(ValueError, match="images must be one of"):
        type(task)(task.house, task.targets, images="drawn")
    with pytest.raises(ValueError, match="needs a segmenter"):
        type(task)(task.house, task.targets, images="predicted")
    with pytest.raises(ValueError, match="not in house"):
        type(task)(task.house, ("dragon",))


def test_the_segmentation_network_never_saw_a_chapter_3_house():
    """The -predicted rows' network (chapter 4's) trained on other houses than the ones it segments here."""
    from vgpl_edu.experiments import approach
    from vgpl_edu.world.generate import generate_house

    seen = {generate_house(s).fingerprint() for s in (*approach.SEG_TRAIN_HOUSES, *approach.SEG_HELD_OUT)}
    assert len(seen) == len(approach.SEG_TRAIN_HOUSES) + len(approach.SEG_HELD_OUT)
    assert not seen & {exp.house(h).fingerprint() for h in (exp.HOUSE_3_1, *exp.HOUSES_3_2)}


# ---------------------------------------------------------------- notebook 02's watch and the options' use
@TorchThreads(1)
def test_train_hiem_computes_the_same_with_the_watch_hook():
    s = exp.WatchSize.at("smoke")
    task = exp.watch_task(s.max_steps)
    cfg = HIEMConfig(alpha_decay_episodes=s.alpha_decay_episodes, alpha_delay_episodes=s.alpha_delay_episodes)
    proxy, _ = train_proxy(task, s.train_config(s.proxy_steps, 1), quiet=True)
    tests = task.test_tasks(4, exp.TEST_SEED)
    env = task.env(len(tests))

    def test_now(steps, nets, alpha):  # what watch_it_learn does between two steps
        policy = HIEMPolicy(task, cfg, copy.deepcopy(nets["high"]), copy.deepcopy(nets["low"]), proxy, 0.0, 0.05, 1)
        evaluate(policy, env, len(tests), seed=1, tasks=tests, progress=False)

    plain, record = train_hiem(task, cfg, s.train_config(s.steps, 1), proxy, quiet=True)
    watched, record2 = train_hiem(task, cfg, s.train_config(s.steps, 1), proxy, quiet=True, on_step=test_now)
    assert record == record2
    for name in plain:
        for a, b in zip(plain[name].state_dict().values(), watched[name].state_dict().values()):
            assert torch.equal(a, b)


def test_option_use_counts_by_hand():
    class Log:  # two envs: env 0 holds options of 1, 2 and 1 steps; env 1 one option of 3 steps
        cfg = HIEMConfig()
        log = [(None, None, np.array([0, 0])), (None, None, np.array([0, 1])), (None, None, np.array([1, 2])),
               (None, None, np.array([0, 0]))]
        terms = [np.array([np.nan, np.nan]), np.array([0.9, 0.2]), np.array([0.1, 0.3]), np.array([np.nan, 0.4])]

    class R:
        def __init__(self, steps):
            self.steps = steps

    use = exp.OptionUse.measure(Log(), [R(4), R(3)])
    assert use.options == 4 and use.mean_length == 7 / 4 and use.one_step_share == 0.5
    assert use.term_share == 0.5  # env 0's second option began where term could end the first; its third was forced
    assert abs(use.mean_term - np.mean([0.9, 0.1, 0.2, 0.3])) < 1e-12
