"""Tables 5.5 and 5.6 (`vgpl_edu.experiments.grg_search`) at the smoke budget: the rows named as the
dissertation names them, improvements over Random per seed, the claims, and a --ship round trip that
re-tests the same rows from the shipped files alone."""
import json

import pytest
import torch

from vgpl_edu.experiments import RunOptions, committed_path, load, reproduce
from vgpl_edu.experiments import grg_search as G
from vgpl_edu.experiments.base import find_claim
from vgpl_edu.utils.stats import BASELINE_DID_NOT_LEARN, HOLDS, NOT_SEPARATED, VERDICTS, compare
from conftest import model_sandbox


@pytest.fixture
def sandbox(tmp_path, monkeypatch):
    return model_sandbox(tmp_path, monkeypatch, G)


@pytest.mark.slow
def test_table_5_5_at_smoke_ships_and_retests_from_the_shipped_models(sandbox, monkeypatch):
    options = RunOptions(workers=1)  # in this process, so that the sandbox holds
    result = reproduce("table5.5", "smoke", sandbox / "a", options, ship=True)
    keys = [(r["method"], r["scenario"], r["split"]) for r in result["rows"]]
    assert len(keys) == len(G.METHODS_5_5) * 4 and set(keys) >= {(d["method"], d["scenario"], d["split"])
                                                                 for d in result["dissertation"]}
    for r in result["rows"]:
        assert 0.0 <= r["SPL"] <= r["SR"] + 1e-9 <= 1.0 + 1e-9
        if r["method"] != "Random":  # the improvement over Random, seed by seed
            random = next(x for x in result["rows"] if x["method"] == "Random" and x["scenario"] == r["scenario"]
                          and x["split"] == r["split"])
            assert r["SR_gain"] == pytest.approx(r["SR"] - random["SR"], abs=1e-3)
    shipped = {p.name for p in (sandbox / "models" / "grg_search" / "smoke").glob("*.pt")}
    sweeps = {f"rooms-SCENE_PRIORS-sweep{i}-seed1.pt" for i in range(len(G.models.SWEEP["SCENE PRIORS"]))}
    assert shipped == {"rooms-low-seed1.pt", "rooms-SCENE_PRIORS-seed1.pt", "rooms-HRL-GRG-seed1.pt"} | sweeps
    # equal budgets: SCENE PRIORS trains at least HRL-GRG's steps, its pre-training included, with its curriculum
    sp, ours = (next(r for r in result["rows"] if r["method"] == m) for m in ("SCENE PRIORS", "HRL-GRG"))
    assert sp["total_env_steps"] >= G.models.method_budget("rooms", "smoke") == ours["total_env_steps"] > 0
    assert ours["total_env_steps"] <= G.models.hierarchical_bound("rooms", "smoke")
    assert "every baseline's seeds at least HRL-GRG's most" in G.TABLE_5_5.format(result)
    # the sweep: its six runs in the JSON, one chosen (the highest training success), its parameters the model's
    assert len(result["sweeps"]) == len(sweeps) and sum(r["chosen"] for r in result["sweeps"]) == 1
    best = next(r for r in result["sweeps"] if r["chosen"])
    score = [-1.0 if r["train_SR_last"] is None else r["train_SR_last"] for r in result["sweeps"]]  # None: none ended
    assert best["index"] == score.index(max(score))  # the first of the best
    cfg = G.models.model_key("SCENE PRIORS", "rooms", "smoke", 1)[1]
    assert (cfg["train"]["lr"], cfg["entropy_weight"]) == (best["lr"], best["entropy_weight"])
    assert cfg["curriculum_episodes"] == G.models.hier_config("HRL-GRG", "rooms", "smoke", 1).curriculum_episodes
    assert {c["verdict"] for c in result["claims"]} <= set(VERDICTS)
    # one seed: no interval, so SCENE PRIORS is not shown above Random and every claim against it is gated
    assert all(c["verdict"] == BASELINE_DID_NOT_LEARN and c["effect_ci"] is None for c in result["claims"])
    assert len(result["claims"]) == 2 * (2 * 2 + 2) and G.TABLE_5_5.claims(result) == result["claims"]
    found = find_claim(result["claims"], "table5.5/sr_gain_above/HRL-GRG/SCENE_PRIORS/unseen_rooms/unseen_goals")
    assert found["claim"] == "unseen rooms, unseen goals: HRL-GRG improves SR over Random more than SCENE PRIORS"
    monkeypatch.setattr(G.CHAPTER, "checkpoints", sandbox / "empty")  # from the shipped files alone: nothing trains
    again = reproduce("table5.5", "smoke", sandbox / "b", RunOptions(workers=1, models="shipped"))
    assert again["rows"] == result["rows"] and not (sandbox / "empty").exists()
    assert json.loads((sandbox / "b" / "table5.5.json").read_text())["rows"] == result["rows"]


@pytest.mark.slow
def test_table_5_6_at_smoke(sandbox):
    result = reproduce("table5.6", "smoke", sandbox / "a", RunOptions(workers=1))
    cells = {(r["scenario"], r["split"]) for r in result["rows"]}
    assert cells == {("single house", "seen goals"), ("single house", "unseen goals"),
                     ("multiple houses", "seen houses"), ("multiple houses", "unseen houses")}
    assert {r["method"] for r in result["rows"]} == set(G.METHODS_5_6) and "SR_gain" not in result["rows"][0]
    assert G.TABLE_5_6.claims(result) == result["claims"] and len(result["claims"]) == 2 * 4 + 3
    assert find_claim(result["claims"], "table5.6/sr_above/HRL-GRG/DQN/single_house/unseen_goals")["claim"] == (
        "single house, unseen goals: HRL-GRG's SR above DQN's")
    assert find_claim(result["claims"], "table5.6/sr_drops_unseen/HRL/single_house")["claim"] == (
        "single house: HRL's SR drops from seen to unseen goals")
    assert "HRL-GRG" in G.TABLE_5_6.format(result)
    fig = reproduce("fig5.6", "smoke", sandbox / "a", RunOptions(workers=1))  # the same HRL-GRG models
    row = fig["rows"][0]
    assert 0 < row["chance"] < row["room_chance"] < 1 and len(row["strong_edges"]) == 1
    assert [c["verdict"] for c in fig["claims"]] and len(fig["claims"]) == 2 and G.FIG_5_6.claims(fig) == fig["claims"]
    above = find_claim(fig["claims"], "fig5.6/true_share_above_chance/HRL-GRG")
    assert f"({row['chance']:.3f})" in above["claim"] and above["table"] == "fig5.6"
    assert ["sofa", "tv"] in fig["relations"] and all(e[2] >= G.STRONG for e in fig["edges"]["1"])


@pytest.mark.parametrize("name", ["table5.5", "table5.6", "fig5.6"])
@pytest.mark.parametrize("budget", ["paper", "lesson"])
def test_the_claims_computed_from_a_committed_results_rows_are_the_ones_it_stores(name, budget):
    path = committed_path(name, budget)
    if not path.exists():
        pytest.skip(f"no committed {budget} result of {name}")
    result = json.loads(path.read_text())
    found = load(name).claims(result)
    assert [(c["claim"], c["verdict"]) for c in found] == [(c["claim"], c["verdict"]) for c in result["claims"]]
    ids = [c["id"] for c in found]
    assert len(set(ids)) == len(ids) and all(i.startswith(f"{name}/") and c["table"] == name
                                             for i, c in zip(ids, found))


def _rows(values: dict[tuple[str, str, str], list[float]], episodes: int = 100) -> list[dict]:
    """Rows (method, scenario, split) with per-seed SR (and SPL a tenth of it), as a table's rows carry them."""
    return [{"method": m, "scenario": sc, "split": sp, "episodes": episodes, "SR_seeds": v,
             "SPL_seeds": [x / 10 for x in v]} for (m, sc, sp), v in values.items()]


def _cells_5_6(dqn_seen: list[float], dqn_unseen: list[float]) -> list[dict]:
    good, chance = [0.8, 0.82, 0.78], [0.15, 0.12, 0.18]
    values = {}
    for sc, splits in (("single house", ("seen goals", "unseen goals")),
                       ("multiple houses", ("seen houses", "unseen houses"))):
        for sp in splits:
            values |= {("Random", sc, sp): chance, ("HRL-GRG", sc, sp): good, ("A2C", sc, sp): chance,
                       ("HRL", sc, sp): [0.5, 0.55, 0.45], ("DQN", sc, sp): dqn_unseen}
    values["DQN", "single house", "seen goals"] = dqn_seen
    return _rows(values)


def test_table_5_6_claims_against_a_baseline_that_did_not_learn():
    """DQN's seen-goals SR below Random's in every seed (the committed paper rows' case): its "drop"
    to the unseen goals, and HRL-GRG above it, say "baseline did not learn", never "holds"."""
    found = G.TABLE_5_6.claims({"rows": _cells_5_6(dqn_seen=[0.08, 0.08, 0.08], dqn_unseen=[0.0, 0.0, 0.0])})
    verdict = lambda i: find_claim(found, f"table5.6/{i}")["verdict"]  # noqa: E731
    assert verdict("sr_drops_unseen/DQN/single_house") == BASELINE_DID_NOT_LEARN
    assert verdict("sr_above/HRL-GRG/DQN/single_house/unseen_goals") == BASELINE_DID_NOT_LEARN
    assert verdict("sr_above/HRL-GRG/A2C/single_house/unseen_goals") == BASELINE_DID_NOT_LEARN  # at Random's
    assert verdict("sr_above/HRL-GRG/Random/single_house/unseen_goals") == HOLDS  # Random is not gated
    assert verdict("sr_above/HRL-GRG/HRL/multiple_houses/unseen_houses") == HOLDS  # HRL learned
    assert verdict("sr_drops_unseen/HRL/single_house") == NOT_SEPARATED  # learned, no drop
    above = find_claim(found, "table5.6/sr_above/HRL-GRG/HRL/multiple_houses/unseen_houses")
    assert above["effect"] == pytest.approx(0.8 - 0.5) and above["effect_ci"][0] > 0
    # the same DQN, learned on the seen goals: its drop holds (paired: the same models tested twice)
    found = G.TABLE_5_6.claims({"rows": _cells_5_6(dqn_seen=[0.6, 0.5, 0.55], dqn_unseen=[0.1, 0.05, 0.08])})
    drop = find_claim(found, "table5.6/sr_drops_unseen/DQN/single_house")
    paired = compare([0.6, 0.5, 0.55], [0.1, 0.05, 0.08], paired=True, trials=100)
    assert drop["verdict"] == HOLDS and drop["effect"] == round(paired.effect, 4)
    assert drop["effect_ci"] == [round(v, 4) for v in paired.effect_ci]


def test_table_5_5_claims_gate_on_scene_priors_above_random():
    """SCENE PRIORS at Random's SR (as in the committed rows): "HRL-GRG improves more than SCENE PRIORS"
    is "baseline did not learn"; once SCENE PRIORS is above Random, the comparison decides."""
    def rows(scene_priors):
        values = {}
        for sc in ("seen rooms", "unseen rooms"):
            for sp in ("seen goals", "unseen goals"):
                values |= {("Random", sc, sp): [0.1, 0.12, 0.11], ("HRL-GRG", sc, sp): [0.8, 0.75, 0.7],
                           ("SCENE PRIORS", sc, sp): scene_priors[sp]}
        return _rows(values, episodes=400)

    found = G.TABLE_5_5.claims({"rows": rows({"seen goals": [0.11, 0.13, 0.1], "unseen goals": [0.1, 0.11, 0.12]})})
    assert len(found) == 12 and {c["verdict"] for c in found} == {BASELINE_DID_NOT_LEARN}
    gain = find_claim(found, "table5.5/sr_gain_above/HRL-GRG/SCENE_PRIORS/seen_rooms/seen_goals")
    assert gain["effect"] == pytest.approx(0.75 - 0.34 / 3, abs=1e-4)  # the difference of the two improvements
    found = G.TABLE_5_5.claims({"rows": rows({"seen goals": [0.5, 0.45, 0.4], "unseen goals": [0.2, 0.22, 0.18]})})
    verdict = lambda i: find_claim(found, f"table5.5/{i}")["verdict"]  # noqa: E731
    assert verdict("sr_gain_above/HRL-GRG/SCENE_PRIORS/unseen_rooms/unseen_goals") == HOLDS
    assert verdict("sr_drops_unseen/SCENE_PRIORS/seen_rooms") == HOLDS
    lead = find_claim(found, "table5.5/unseen_sr_lead_larger/HRL-GRG/SCENE_PRIORS/seen_rooms")
    assert lead["verdict"] == HOLDS and lead["effect"] == pytest.approx(0.25, abs=1e-4)  # 0.55 - 0.30


def test_figure_5_6_claims_compare_the_seeds_shares_with_chance():
    row = {"true_share_seeds": [0.26, 0.25, 0.27], "room_share_seeds": [0.3, 0.9, 0.1]}
    found = G.FIG_5_6.claims({"rows": [row]})
    true, room = (find_claim(found, f"fig5.6/{k}_above_chance/HRL-GRG") for k in ("true_share", "room_share"))
    assert true["verdict"] == HOLDS and room["verdict"] == NOT_SEPARATED
    assert true["effect_ci"][0] > 0 > room["effect_ci"][0]


def test_strong_edges_and_the_true_relations_by_hand():
    from vgpl_edu.graphs.grg import GoalsRelationalGraph
    from vgpl_edu.world.catalog import CATEGORY_NAMES

    grg = GoalsRelationalGraph(len(CATEGORY_NAMES) + 1, 10)
    sofa, tv, bed = (CATEGORY_NAMES.index(c) for c in ("sofa", "tv", "bed"))
    for _ in range(30):
        grg.record(sofa, {tv: 1})  # every approach to the sofa shows the tv at once: w = 30 / 31 * 1
    grg.record(tv, {bed: 10})  # once, late: w = 0.99^9 / 2, below 0.5
    assert G.strong_edges(grg) == [("sofa", "tv", round(30 / 31, 3))]
    assert frozenset(("sofa", "tv")) in G.true_relations() and frozenset(("bed", "tv")) not in G.true_relations()


def test_same_room_pairs_hold_every_true_relation_and_only_pairs_that_share_a_room():
    rooms = G.same_room_pairs()
    assert G.true_relations() <= rooms  # the generator places a relation inside one room
    assert frozenset(("sofa", "armchair")) in rooms and frozenset(("bed", "toilet")) not in rooms
    assert frozenset(("floor_lamp", "bed")) in rooms  # a floor lamp stands in bedrooms too
    assert all(len(p) == 2 for p in rooms) and len(G.true_relations()) < len(rooms) < 28 * 27 / 2


def test_compare_relations_by_hand():
    edges = [("sofa", "tv", 0.9), ("tv", "sofa", 0.6), ("bed", "sofa", 0.7)]
    out = G.compare_relations(edges, [("tv", "sofa"), ("nightstand", "bed")])
    assert out == {"found": [("sofa", "tv")], "spurious": [("bed", "sofa")], "missed": [("bed", "nightstand")]}
    assert G.compare_relations([], []) == {"found": [], "spurious": [], "missed": []}


def test_plot_object_relations_draws_found_spurious_and_missed_edges():
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.collections import LineCollection

    from vgpl_edu.plotting import plot_object_relations

    edges = [("sofa", "tv", 0.9), ("tv", "sofa", 0.6), ("bed", "sofa", 0.7), ("bed", "toilet", 0.5)]
    fig, ax, pos = plot_object_relations(edges, [("tv", "sofa"), ("nightstand", "bed")])
    widths = [len(c.get_segments()) for c in ax.collections if isinstance(c, LineCollection)]
    assert widths == [1, 2, 1]  # found (the two directions drawn once), spurious, missed
    assert set(pos) == {"sofa", "tv", "bed", "toilet", "nightstand"}
    fig2, ax2, pos2 = plot_object_relations(edges, [("tv", "sofa")], nodes=["sofa", "tv", "bed"], pos=pos)
    assert [len(c.get_segments()) for c in ax2.collections if isinstance(c, LineCollection)] == [1, 1]
    assert pos2 == {k: pos[k] for k in pos2} and set(pos2) >= {"sofa", "tv", "bed"}
    fig.canvas.draw()
    from vgpl_edu.plotting import room_layout

    layout = room_layout(["sofa", "tv", "bed", "nightstand"])
    near = lambda a, b: sum((x - y) ** 2 for x, y in zip(layout[a], layout[b])) ** 0.5  # noqa: E731
    assert near("sofa", "tv") < near("sofa", "bed") and near("bed", "nightstand") < near("tv", "nightstand")
    with pytest.raises(ValueError, match="spaceship"):
        room_layout(["sofa", "spaceship"])


def test_random_walk_success_grows_with_the_goal_region_and_uses_the_envs_goal_poses():
    spec = G.SETTINGS["houses"]["cells"][("multiple houses", "unseen houses")]
    small, large = (G.random_walk_success(spec, "lesson", goal_k=k, seed=3) for k in (5, 400))  # 40 tests
    assert 0.0 <= small["SR"] <= large["SR"] <= 1.0  # the same actions, nested goal sets
    assert small["goal_poses"] < large["goal_poses"] and small["poses"] == large["poses"]
    assert large["SR"] > small["SR"]
    assert G.random_walk_success(spec, "lesson", goal_k=5, seed=3) == small  # seeded
    task = G.setting_task(spec, "lesson").tasks[0]
    from vgpl_edu.world.catalog import label_of
    from vgpl_edu.world.lattice import goal_poses

    target = task.targets[0]
    assert goal_poses(task.context.table.areas[:, label_of(target)], 5).tolist() == task.context.goals(target)[0].tolist()
    with pytest.raises(ValueError, match="goal_k"):
        G.random_walk_success(spec, "smoke", goal_k=0)


def test_the_full_estimate_scales_each_shipped_paper_model_by_its_training_length():
    shipped = {p.stem: json.loads(p.read_text()) for p in (G.CHAPTER.shipped_root / "paper").glob("rooms-*.json")
               if "-sweep" not in p.stem}  # the sweep's runs choose a learning rate: not the table's trainings
    if not shipped:
        pytest.skip("no shipped paper models of Table 5.5")
    paper, full = G.RoomScale.at("paper"), G.RoomScale.at("full")
    bound = G.models.hierarchical_bound("rooms", "full") / G.models.hierarchical_bound("rooms", "paper")
    ratio = {"low": full.low_steps / paper.low_steps, "SCENE_PRIORS": bound,  # HRL-GRG's budget, by its bounds
             "HRL-GRG": full.hier_episodes / paper.hier_episodes}
    method = {name: name.removeprefix("rooms-").rsplit("-seed", 1)[0] for name in shipped}  # rooms-low-seed1 -> low
    by_hand = sum(m["train_seconds"] * ratio[method[name]] for name, m in shipped.items())
    est = G.TABLE_5_5.full_estimate()
    n_full, n_paper = len(full.train_seeds), len(paper.train_seeds)
    assert est["trainings"] == len(shipped) * n_full // n_paper == 15  # 5 seeds x (low, SCENE PRIORS, HRL-GRG)
    assert est["paper_core_hours"] == round(sum(m["train_seconds"] for m in shipped.values()) / 3600, 2)
    assert est["full_core_hours"] == round(by_hand * n_full / n_paper / 3600, 1)


def test_final_training_success_reads_the_last_share_of_a_shipped_record(sandbox):
    folder = G.CHAPTER.shipped_root / "paper"
    folder.mkdir(parents=True)
    torch.save({"extra": {"success": [False] * 90 + [True] * 10}}, folder / "rooms-HRL-GRG-seed1.pt")
    torch.save({"extra": {"curve": [(1600, 1.0), (3200, 0.0), (4800, 0.25), (6400, 0.75)]}},
               folder / "rooms-SCENE_PRIORS-seed1.pt")
    assert G.final_training_success("HRL-GRG", "rooms", 1) == 1.0
    assert G.final_training_success("HRL-GRG", "rooms", 1, share=0.2) == 0.5
    assert G.final_training_success("SCENE PRIORS", "rooms", 1, share=0.5) == 0.5
    with pytest.raises(FileNotFoundError, match="rooms-DQN-seed1.pt"):
        G.final_training_success("DQN", "rooms", 1)


def test_the_sweep_chooses_the_best_training_success_and_the_first_on_a_tie(monkeypatch):
    M = G.models
    grid = M.SWEEP["SCENE PRIORS"]
    scores = [0.2, None, 0.5, 0.5, 0.1, 0.4]  # None: no training episode ended in that run
    runs = [{"index": i, "train_SR_last": s} for i, s in enumerate(scores)]
    monkeypatch.setattr(M, "sweep_results", lambda method, setting, budget: runs)
    monkeypatch.setattr(M, "env_steps", lambda method, setting, budget, seed: 400_000 + seed)  # HRL-GRG's, measured
    assert M.chosen_params("SCENE PRIORS", "rooms", "paper") == grid[2]
    train, extra = M.baseline_setup("SCENE PRIORS", "rooms", "paper", 5)
    assert (train.lr, extra["entropy_weight"]) == (grid[2]["lr"], grid[2]["entropy_weight"])
    # equal budgets: the most HRL-GRG took in any default seed (99 here), pre-training included; its curriculum
    assert train.steps == M.method_budget("rooms", "paper") == 400_099
    assert extra["curriculum_episodes"] == M.hier_config("HRL-GRG", "rooms", "paper", 5).curriculum_episodes
    short, short_extra = M.baseline_setup("SCENE PRIORS", "rooms", "paper", 1, grid[0], M.SWEEP_SHARE)
    assert short.steps == 100_025 and short_extra["curriculum_episodes"] == extra["curriculum_episodes"] // 4
    s = G.RoomScale.at("paper")
    assert M.hierarchical_bound("rooms", "paper") == s.low_steps + s.hier_episodes * 200  # the bound of it
    monkeypatch.setattr(M, "env_steps", lambda method, setting, budget, seed: None if seed == 5 else 1)
    with pytest.raises(ValueError, match="seeds \\[5\\] at paper recorded no steps"):
        M.method_budget("rooms", "paper")
    # the house settings (Table 5.6) keep their budget and keys until they are retrained the same way
    assert M.baseline_setup("DQN", "house", "paper", 1) == (M.flat_config("paper", 1), {})
    assert M.rollout_steps(2120, 8, 10) == 2160 and M.rollout_steps(160, 16) == 160


def test_a_sweep_runs_manifest_is_of_its_methods_trainer_family():
    """`validity --stamp` reads each shipped manifest's family from its name: a sweep run's is its method's."""
    from vgpl_edu.experiments.grg_search.probes import family, manifest_family
    meta = {"config": {"setting": "rooms"}}
    assert manifest_family(meta | {"name": "rooms-SCENE_PRIORS-sweep3-seed1"}) == family("SCENE PRIORS")
    assert manifest_family(meta | {"name": "rooms-SCENE_PRIORS-seed5"}) == family("SCENE PRIORS")
    for bad in ("rooms-SCENE_PRIORS-sweepX-seed1", "rooms-PPO-sweep1-seed1", "house-HRL-GRG-seed1"):
        with pytest.raises(ValueError, match="not a model of grg_search's methods"):
            manifest_family(meta | {"name": bad})
