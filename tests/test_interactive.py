"""The ipywidgets panel (`vgpl_edu.interactive.Panel`): its callbacks, without a browser."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import vgpl_edu  # noqa: F401  (registers the vgpl/ ids)
from vgpl_edu.interactive import Panel, png
from vgpl_edu.registration import registered_ids


@pytest.fixture
def house_panel():
    return Panel(gym.make("vgpl/ObjectSearch-v0", house=0, target="tv", max_steps=5), seed=3)


def test_a_button_steps_the_env_and_updates_the_images(house_panel):
    p = house_panel
    before = p.map.value, p.views["rgb"].value, p.views["depth"].value
    start = p.records[0].where
    p.buttons[p.actions.index("rotate_left")].click()  # the button's own on_click callback
    assert len(p.records) == 2 and p.records[-1].action == "rotate_left"
    expected = p.env.unwrapped.lattice.next_pose[start, p.actions.index("rotate_left")]
    assert p.records[-1].where == expected == p.env.unwrapped._pid
    assert p.views["rgb"].value != before[1] and p.views["depth"].value != before[2]
    assert p.map.value != before[0]  # the robot turned on the map
    assert "t=1" in p.status.value and "rotate_left" in p.status.value and "Phi=" in p.status.value


def test_keys_step_the_env(house_panel):
    p = house_panel
    p.key_box.value = "qe"  # rotate left, rotate right: back to the start pose
    assert [r.action for r in p.records[1:]] == ["rotate_left", "rotate_right"]
    assert p.records[-1].where == p.records[0].where
    assert p.key_box.value == ""  # cleared for the next keys
    p.key_box.value = "z?"  # not a key of this env: nothing happens
    assert len(p.records) == 3


def test_the_episode_ends_and_reset_starts_another(house_panel):
    p = house_panel
    for _ in range(5):
        p.press("rotate_left")
    assert p.done and "out of steps" in p.status.value
    p.press("rotate_left")  # ignored after the end
    assert len(p.records) == 6 and "press reset" in p.status.value
    p.seed.value = 4
    p.reset_button.click()
    assert len(p.records) == 1 and not p.done and p.records[0].t == 0
    obs, info = gym.make("vgpl/ObjectSearch-v0", house=0, target="tv").reset(seed=4)
    assert p.records[0].where == info["pose_id"]


def test_reaching_the_goal_says_so():
    env = gym.make("vgpl/ObjectSearch-v0", house=0, target="tv", backend="tabulated")
    p = Panel(env, seed=3)
    from vgpl_edu.agents.baselines import OraclePolicy

    oracle = OraclePolicy(env)
    while not p.done:
        p.press(oracle(None, p._info))
    assert p.records[-1].success and "found it!" in p.status.value and "goal test holds" in p.status.value


def test_the_grid_world_panel_shows_the_7x7_view():
    p = Panel(gym.make("vgpl/GoalGrid-v0"), seed=1)
    assert p.actions == ("up", "down", "left", "right") and list(p.views) == ["window"]
    before = p.views["window"].value
    p.key_box.value = "wasd"
    assert [r.action is not None for r in p.records[1:]] == [True] * 4
    assert "target: g" in p.status.value
    # the 7x7 view is 7 cells of 24 px, upscaled by the panel's view scale
    from PIL import Image
    import io

    assert Image.open(io.BytesIO(p.views["window"].value)).size == (7 * 24 * 4, 7 * 24 * 4)
    assert before is not None


@pytest.mark.parametrize("env_id", registered_ids())
def test_every_vgpl_env_gets_a_panel(env_id):
    p = Panel(gym.make(env_id), seed=0)
    p.press(0)
    assert len(p.records) == 2 and p.widget is not None
    assert "application/vnd.jupyter.widget-view+json" in p._repr_mimebundle_()


def test_bad_input():
    with pytest.raises(TypeError, match="Panel drives a vgpl/ env"):
        Panel(gym.make("CartPole-v1"))
    p = Panel(gym.make("vgpl/GoalGrid-v0"), seed=0)
    with pytest.raises(ValueError, match="unknown action 'jump'; this env's actions are up, down, left, right"):
        p.press("jump")
    with pytest.raises(ValueError, match=r"action must be in \[0, 4\)"):
        p.press(7)
    with pytest.raises(ValueError, match="png expects"):
        png(np.zeros((4, 4)))


def test_a_blocked_move_says_blocked():
    p = Panel(gym.make("vgpl/ObjectSearch-v0", house=0, target="tv", max_steps=60), seed=3)
    seen = set()
    for _ in range(40):
        if p.done:
            break
        p.press("move_forward")
        blocked = bool(p._info["collided"])
        seen.add(blocked)
        assert ("blocked" in p.status.value) == blocked
        assert blocked == (p.records[-1].where == p.records[-2].where)
    assert seen == {True, False}  # walked into a wall at least once, and moved at least once
    grid = Panel(gym.make("vgpl/GoalGrid-v0"), seed=1)
    seen = set()
    for action in ["up"] * 16 + ["left"] * 16:
        if grid.done:
            break
        grid.press(action)
        stayed = grid.records[-1].where == grid.records[-2].where
        seen.add(stayed)
        assert ("blocked" in grid.status.value) == stayed
    assert seen == {True, False}
