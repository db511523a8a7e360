"""Episodes as step records (`vgpl_edu.playback`) and their animation (`plotting.animate_episode`)."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from PIL import Image

import vgpl_edu  # noqa: F401  (registers the vgpl/ ids)
from vgpl_edu.agents.baselines import OraclePolicy, RandomPolicy
from vgpl_edu.envs.goal_grid import GoalGridEnv
from vgpl_edu.playback import (GridMapView, HouseMap, StepRecord, grid_records, house_records, map_image,
                               route_records, run_records, window_image)
from vgpl_edu.plotting import animate_episode, animation_html, save_animation


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.fixture(scope="module")
def search_env():
    return gym.make("vgpl/ObjectSearch-v0", house=0, target="tv", backend="tabulated", max_steps=12)


def test_run_records_one_record_per_step_start_included(search_env):
    recs = run_records(search_env, RandomPolicy.for_env(search_env, seed=0), seed=3)
    assert len(recs) == 13 and [r.t for r in recs] == list(range(13))
    assert recs[0].action is None and all(r.action in search_env.unwrapped.actions for r in recs[1:])
    # the records replay the env: same poses as a fresh run with the same seeds
    obs, info = search_env.reset(seed=3)
    policy = RandomPolicy.for_env(search_env, seed=0)
    poses = [info["pose_id"]]
    for _ in range(12):
        obs, _, _, _, info = search_env.step(policy(obs, info))
        poses.append(info["pose_id"])
    assert [r.where for r in recs] == poses
    assert set(recs[0].views) == {"rgb", "semantic", "depth"}
    assert all(v.dtype == np.uint8 and v.shape == (48, 64, 3) for v in recs[0].views.values())
    assert isinstance(recs[0].map, HouseMap)


def test_house_records_match_the_env_along_the_oracle_path(search_env):
    """Views, Phi and the goal test rebuilt from pose ids equal what the env reported."""
    env = gym.make("vgpl/ObjectSearch-v0", house=0, target="tv", backend="tabulated", max_steps=200,
                   observation=("rgb", "semantic"))
    obs, info = env.reset(seed=5)
    oracle = OraclePolicy(env)
    path, phis, rgbs, flags = [info["pose_id"]], [info["phi"]], [obs["rgb"]], [info["is_success"]]
    done = False
    while not done:
        obs, _, term, trunc, info = env.step(oracle(obs, info))
        path.append(info["pose_id"]), phis.append(info["phi"]), rgbs.append(obs["rgb"]), flags.append(info["is_success"])
        done = term or trunc
    u = env.unwrapped
    goal_ids, is_goal, _ = u.ctx.goals("tv")
    recs = house_records(u.house, u.lattice, path, "tv", goals=goal_ids, is_goal=is_goal)
    assert [r.success for r in recs] == flags and recs[-1].success and not recs[0].success
    assert np.allclose([r.phi for r in recs], phis)
    assert all(np.array_equal(r.views["rgb"], im) for r, im in zip(recs, rgbs))
    # actions read off the lattice lead from each pose to the next
    nxt = u.lattice.next_pose
    for a, b, r in zip(path, path[1:], recs[1:]):
        assert nxt[a, u.actions.index(r.action)] == b
    assert len(house_records(u.house, u.lattice, path, "tv", max_steps=3)) == 4


def test_house_records_checks_lengths(search_env):
    u = search_env.unwrapped
    with pytest.raises(ValueError, match="empty path"):
        house_records(u.house, u.lattice, [], "tv")
    with pytest.raises(ValueError, match="options: 1 values for a path of 2 steps"):
        house_records(u.house, u.lattice, [0, 0], "tv", options=["x"])
    with pytest.raises(ValueError, match="one per action"):
        house_records(u.house, u.lattice, [0, 0], "tv", rewards=[0.0, 1.0])


def test_map_image_draws_the_path_so_far(search_env):
    recs = run_records(search_env, OraclePolicy(search_env), seed=3)
    first, last = map_image(recs, 0), map_image(recs, len(recs) - 1)
    assert first.shape == last.shape and not np.array_equal(first, last)
    with pytest.raises(ValueError, match="t must be in"):
        map_image(recs, len(recs))


def test_grid_records_window_and_goal_test():
    env = GoalGridEnv(maps=[3], goals=[5])
    obs, info = env.reset(seed=0)
    cells, windows = [info["pose_id"]], [obs["window"]]
    done = False
    while not done:
        obs, _, term, trunc, info = env.step(env.optimal_actions()[0])
        cells.append(info["pose_id"]), windows.append(obs["window"])
        done = term or trunc
    recs = grid_records(3, 5, cells, subgoals=[5] * len(cells), grg_paths=[[2, 5]] * len(cells))
    assert recs[-1].success and not any(r.success for r in recs[:-1])
    assert recs[-1].reward == 1.0 and sum(r.reward for r in recs) == 1.0
    assert all(np.array_equal(r.views["window"], window_image(w)) for r, w in zip(recs, windows))
    assert recs[1].option == "g5" and recs[1].grg_path == ("g2", "g5")
    assert isinstance(recs[0].map, GridMapView) and "GRG path: g2 > g5" in recs[1].detail()


def test_window_image_marks_obstacles_and_goals():
    w = np.zeros((18, 7, 7), np.float32)
    w[0, 0, 0] = 1  # an obstacle top left
    w[2 + 4, 6, 6] = 1  # goal 4 bottom right
    img = window_image(w, cell_px=10)
    assert img.shape == (70, 70, 3)
    assert tuple(img[5, 5]) == (55, 55, 60)  # dark obstacle
    assert tuple(img[35, 35]) != (248, 248, 248)  # the agent in the centre
    assert tuple(img[62, 62]) not in ((248, 248, 248), (55, 55, 60))  # goal colour
    with pytest.raises(ValueError, match="window must be"):
        window_image(np.zeros((7, 7)))


def test_route_records_follow_a_route():
    from vgpl_edu.envs.vln import nav_graph
    from vgpl_edu.envs.vln_routes import Route

    g = nav_graph(0)
    a = 0
    b = int(np.argmax(np.where(np.isfinite(g.distances[a]), g.distances[a], -1)))
    path = g.shortest_path(a, b)
    route = Route(0, tuple(path), 0, ("go there",), "test")
    recs = route_records(g, route, path, subgoals=["there"] * len(path))
    assert len(recs) == len(path) and recs[-1].success and not recs[0].success
    assert recs[1].action == f"to viewpoint {path[1]}" and recs[2].option == "there"
    assert recs[0].views["rgb"].shape == (48, 64, 3)
    assert map_image(recs, 1).shape == map_image(recs, 0).shape


def test_animation_has_one_frame_per_step_and_saves_a_gif(search_env, tmp_path):
    recs = run_records(search_env, RandomPolicy.for_env(search_env, seed=0), seed=3, max_steps=5)
    anim = animate_episode(recs)
    assert anim.frame_count == len(recs) == 6
    out = save_animation(anim, tmp_path / "walk.gif")
    with Image.open(out) as im:
        assert im.n_frames == 6
    assert not list(tmp_path.glob("*.tmp.gif"))
    html = animation_html(animate_episode(recs, stride=2)).data
    assert "<script" in html and html.count("data:image/png;base64") + html.count("frames[") >= 3


def test_side_by_side_episodes_hold_the_shorter_ones_last_frame(search_env):
    short = run_records(search_env, RandomPolicy.for_env(search_env, seed=0), seed=3, max_steps=2)
    long = run_records(search_env, RandomPolicy.for_env(search_env, seed=1), seed=3, max_steps=6)
    anim = animate_episode({"short": short, "long": long}, title="two")
    assert anim.frame_count == 7
    texts = anim._func(6)
    heads = [a.get_text() for a in texts if hasattr(a, "get_text")]
    assert any(h.startswith("short\nt=2") and "(ended)" in h for h in heads)
    assert any(h.startswith("long\nt=6") for h in heads)
    assert animate_episode(long, stride=4).frame_count == 3  # t = 0, 4, then the last, 6


def test_animate_episode_rejects_bad_input(search_env, tmp_path):
    recs = run_records(search_env, RandomPolicy.for_env(search_env, seed=0), seed=3, max_steps=1)
    with pytest.raises(ValueError, match="empty episode"):
        animate_episode({"a": []})
    with pytest.raises(TypeError, match="StepRecord"):
        animate_episode([1, 2])
    with pytest.raises(ValueError, match="stride"):
        animate_episode(recs, stride=0)
    with pytest.raises(ValueError, match="no view window"):
        animate_episode(recs, keys=["window"])
    with pytest.raises(ValueError, match="GIF"):
        save_animation(animate_episode(recs), tmp_path / "x.mp4")
    assert not list(tmp_path.iterdir())


def test_caption_names_the_step():
    r = StepRecord(3, 0, None, {}, "move_forward", 1.0, 0.25, True, "approach tv", ("tv",))
    assert r.caption() == "t=3  move_forward  r=1  Phi=0.250  goal test holds"
    assert r.detail() == "option: approach tv   GRG path: tv"


def test_house_records_without_rewards_print_none(search_env):
    u = search_env.unwrapped
    recs = house_records(u.house, u.lattice, [0, 0, 0], "tv")
    assert recs[0].reward == 0.0 and recs[1].reward is None and "r=" not in recs[1].caption()
    recs = house_records(u.house, u.lattice, [0, 0, 0], "tv", rewards=[0.5, 0.0])
    assert recs[1].reward == 0.5 and "r=0.5" in recs[1].caption()


def test_house_records_max_steps_cuts_the_per_step_inputs(search_env):
    u = search_env.unwrapped
    path = [0] * 10
    recs = house_records(u.house, u.lattice, path, "tv", options=list("abcdefghij"), rewards=[1.0] * 9,
                         grg_paths=[("tv",)] * 10, max_steps=3)
    assert len(recs) == 4 and [r.option for r in recs] == list("abcd") and recs[3].reward == 1.0
    with pytest.raises(ValueError, match="options: 2 values"):
        house_records(u.house, u.lattice, path, "tv", options=["a", "b"], max_steps=3)


def test_max_frames_raises_the_stride(search_env):
    recs = run_records(search_env, RandomPolicy.for_env(search_env, seed=0), seed=3)  # 13 records
    assert animate_episode(recs, max_frames=5).frame_count == 5  # stride 3: t = 0, 3, 6, 9, 12
    assert animate_episode(recs, max_frames=100).frame_count == 13
    with pytest.raises(ValueError, match="max_frames"):
        animate_episode(recs, max_frames=1)


def test_a_stride_is_named_in_the_title(search_env):
    recs = run_records(search_env, RandomPolicy.for_env(search_env, seed=0), seed=3)
    anim = animate_episode(recs, max_frames=5, title="walk")
    assert anim.stride == 3 and anim._fig._suptitle.get_text() == "walk (every 3 steps)"
    assert animate_episode(recs, title="walk")._fig._suptitle.get_text() == "walk"


def test_the_last_step_gets_a_frame_whatever_the_stride(search_env):
    recs = run_records(search_env, RandomPolicy.for_env(search_env, seed=0), seed=3)  # t = 0 .. 12
    anim = animate_episode(recs, stride=5)  # t = 0, 5, 10, then 12
    assert anim.frame_count == 4
    heads = [a.get_text() for a in anim._func(3) if hasattr(a, "get_text")]
    assert any(h.startswith("t=12") for h in heads)


@pytest.mark.parametrize("args, message", [((999, 0, [0]), "map_id must be in"), ((3, 20, [0]), "goal must be in"),
                                           ((3, 0, [300]), "cells must be flat cells")])
def test_grid_records_reject_bad_ids(args, message):
    with pytest.raises(ValueError, match=message):
        grid_records(*args)


def test_house_and_route_records_reject_ids_out_of_range(search_env):
    from vgpl_edu.envs.vln import nav_graph
    from vgpl_edu.envs.vln_routes import Route

    u = search_env.unwrapped
    with pytest.raises(ValueError, match=r"path \(lattice pose ids\): id -1 out of range"):
        house_records(u.house, u.lattice, [0, -1], "tv")
    g = nav_graph(0)
    with pytest.raises(ValueError, match=r"trajectory \(viewpoints\): id 9999 out of range"):
        route_records(g, Route(0, (0, 1), 0, ("go",), "r"), [0, 9999])


def test_goal_names():
    from vgpl_edu.agents.hrl_grg import RANDOM
    from vgpl_edu.playback import goal_name

    assert goal_name(3) == "g3" and goal_name(np.int64(15)) == "g15" and goal_name(RANDOM) == "random"
    assert goal_name("tv") == "tv"
    assert grid_records(3, 5, [0, 0], subgoals=[RANDOM, 5])[0].option == "random"


def test_house_maps_name_their_objects():
    from vgpl_edu.world import generate_house
    from vgpl_edu.world.draw import PX_PER_M, to_px, top_down

    house = generate_house(0)
    plain, named = top_down(house, (2.0, 2.0, 0)), top_down(house, (2.0, 2.0, 0), labels=True)
    assert plain.shape == named.shape
    for obj in house.objects:  # text drawn over every object's centre
        cx, cy = to_px(house, (obj.box.x0 + obj.box.x1) / 2, (obj.box.y0 + obj.box.y1) / 2, PX_PER_M)
        window = (slice(max(0, cy - 8), cy + 8), slice(max(0, cx - 30), cx + 30))
        assert (plain[window] != named[window]).any(), obj.category
