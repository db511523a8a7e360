"""Drive a `vgpl/` env yourself in JupyterLab: a small ipywidgets panel.

    panel = Panel(gym.make("vgpl/ObjectSearch-v0", house=0, target="tv"), seed=3)
    panel  # the last expression of a cell shows it

One button per action of the env (`move_forward`, ..., or the grid world's `up` ... `right`),
and a key box: click it and type the keys shown on the buttons (w a s d, q e to turn, r f to
tilt; the grid world's w a s d), since JupyterLab passes key presses to a widget only through a
text box. The panel shows the first-person RGB / semantic / depth images (the grid world's 7x7
view), the top-down map with the path so far and the goal poses, and a line with the step, the
action, the reward, the target area Phi, whether the goal test holds and the steps left to the
nearest goal. "reset" starts a new episode with the seed in the box beside it. `records` keeps
the episode as `vgpl_edu.playback.StepRecord`s, so `plotting.animate_episode(panel.records)`
replays your own search.

With fixed `options` (a map, a goal, a start) every reset gives the same task, whatever the seed.
The panel owns its env: stepping the same env elsewhere (an evaluation, another panel) moves the
panel's robot too, so give other code its own `gym.make`. The callbacks (`press`, `reset`) are
plain methods, which the tests call without a browser.
"""
from __future__ import annotations

from typing import Any

import cv2
import numpy as np

from .playback import VIEW_TITLES, StepRecord, env_record, map_image
from .utils.checks import check_int


def _widgets():
    """ipywidgets, or an ImportError that names the extra that brings it."""
    try:
        import ipywidgets
    except ImportError:
        raise ImportError("the panel needs ipywidgets, in the `notebooks` extra: pip install \"vgpl_edu[notebooks]\" "
                          "(in a checkout: pip install -r environment.txt)") from None
    return ipywidgets

# the key for each action name; the grid world's up / down / left / right share w s a d
KEYS = {"move_forward": "w", "move_backward": "s", "move_left": "a", "move_right": "d", "rotate_left": "q",
        "rotate_right": "e", "tilt_up": "r", "tilt_down": "f", "up": "w", "down": "s", "left": "a", "right": "d"}


def png(image: np.ndarray, scale: int = 1) -> bytes:
    """An RGB uint8 image as PNG bytes (nearest-neighbour upscaled by `scale`)."""
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError(f"png expects an (H, W, 3) uint8 RGB image; got {image.dtype} {image.shape}")
    if scale > 1:
        image = cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
    ok, buf = cv2.imencode(".png", np.ascontiguousarray(image[..., ::-1]))
    if not ok:  # pragma: no cover - cv2 encodes any uint8 RGB image
        raise RuntimeError("could not encode the image as PNG")
    return buf.tobytes()


class Panel:
    """An ipywidgets panel that steps a `vgpl/` env (see the module docstring)."""

    def __init__(self, env, seed: int = 0, options: dict | None = None, view_scale: int = 4) -> None:
        w = _widgets()
        seed = check_int("seed", seed, 0, what=" (the first episode's seed)")
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"options must be a dict of reset options (e.g. {{'target': 'tv'}}) or None; "
                             f"got {type(options).__name__}")
        if isinstance(view_scale, bool) or not isinstance(view_scale, int) or not 1 <= view_scale <= 16:
            raise ValueError(f"view_scale must be an int from 1 to 16 (pixels per camera pixel); got {view_scale!r}")
        self.env = env
        self.actions = self._action_names(env)
        self.options = dict(options or {})
        self.view_scale = view_scale
        self.records: list[StepRecord] = []
        self.done = False
        self._obs: Any = None
        self._info: dict = {}
        self.buttons = []
        for a, name in enumerate(self.actions):
            key = KEYS.get(name)
            b = w.Button(description=f"{name} ({key})" if key else name, tooltip=f"action {a}: {name}",
                         layout=w.Layout(width="auto"))
            b.on_click(lambda _b, a=a: self.press(a))
            self.buttons.append(b)
        self.seed = w.IntText(value=int(seed), description="seed", layout=w.Layout(width="150px"))
        self.reset_button = w.Button(description="reset", button_style="warning", layout=w.Layout(width="auto"))
        self.reset_button.on_click(lambda _b: self.reset())
        keys = ", ".join(f"{KEYS[n]} {n}" for n in self.actions if n in KEYS)
        self.key_box = w.Text(value="", placeholder="click here, then type keys", description="keys",
                              continuous_update=True, tooltip=keys, layout=w.Layout(width="260px"))
        self.key_box.observe(self._on_keys, names="value")
        self.map = w.Image(format="png")
        self.views: dict[str, Any] = {}
        self.status = w.HTML()
        self.reset(seed)
        view_boxes = [w.VBox([w.HTML(f"<b>{VIEW_TITLES.get(k, k)}</b>"), im]) for k, im in self.views.items()]
        self.widget = w.VBox([
            w.HBox(self.buttons, layout=w.Layout(flex_flow="row wrap")),
            w.HBox([self.key_box, self.seed, self.reset_button]),
            self.status,
            w.HBox([self.map, w.VBox(view_boxes)]),
        ])

    @staticmethod
    def _action_names(env) -> tuple[str, ...]:
        from .envs.goal_grid import ACTIONS, GoalGridEnv
        from .envs.object_search import ObjectSearchEnv

        u = env.unwrapped
        if isinstance(u, GoalGridEnv):
            return ACTIONS
        if isinstance(u, ObjectSearchEnv):
            return tuple(u.actions)
        raise TypeError(f"Panel drives a vgpl/ env (ObjectSearch, ObjectApproach or GoalGrid); got {type(u).__name__}")

    # ------------------------------------------------------------------ callbacks
    def reset(self, seed: int | None = None) -> StepRecord:
        """A new episode with `seed` (default: the seed box's value)."""
        seed = int(self.seed.value) if seed is None else check_int("seed", seed, 0, what=" (the episode's seed)")
        self.seed.value = seed
        self._obs, self._info = self.env.reset(seed=int(seed), options=self.options or None)
        self.records = [env_record(self.env, 0, self._obs, self._info)]
        self.done = False
        self._show()
        return self.records[-1]

    def press(self, action: int | str) -> StepRecord:
        """Step the env with `action` (an index or an action name) and show the new step. After the
        episode has ended, a press changes nothing until `reset`."""
        if isinstance(action, str):
            if action not in self.actions:
                raise ValueError(f"unknown action {action!r}; this env's actions are {', '.join(self.actions)}")
            action = self.actions.index(action)
        if not 0 <= int(action) < len(self.actions):
            raise ValueError(f"action must be in [0, {len(self.actions)}); got {action!r}")
        if self.done:
            self._show("the episode has ended: press reset")
            return self.records[-1]
        obs, reward, terminated, truncated, info = self.env.step(int(action))
        self._obs, self._info = obs, info
        before = self.records[-1].where
        self.records.append(env_record(self.env, len(self.records), obs, info, reward, int(action)))
        self.done = bool(terminated or truncated)
        notes = ["blocked: the move hit a wall or an object, the robot stayed"] if self._blocked(info, before) else []
        notes += ["found it!"] if terminated else ["out of steps"] if truncated else []
        self._show("; ".join(notes))
        return self.records[-1]

    def _blocked(self, info: dict, before: int) -> bool:
        """Whether the last action was blocked: the house envs say so (`info["collided"]`); on the grid a
        move that leaves the agent on its cell was (every grid action is a move)."""
        from .envs.goal_grid import GoalGridEnv

        if "collided" in info:
            return bool(info["collided"])
        return isinstance(self.env.unwrapped, GoalGridEnv) and self.records[-1].where == before

    def _on_keys(self, change: dict) -> None:
        text = change["new"]
        if not text:
            return
        for ch in text.lower():
            names = [n for n in self.actions if KEYS.get(n) == ch]
            if names:
                self.press(names[0])
        self.key_box.value = ""

    # ------------------------------------------------------------------ display
    def _show(self, note: str = "") -> None:
        w = _widgets()

        r = self.records[-1]
        self.map.value = png(map_image(self.records, len(self.records) - 1))
        for k, img in r.views.items():
            if k not in self.views:
                self.views[k] = w.Image(format="png")
            self.views[k].value = png(img, self.view_scale)
        target = self._info.get("target", "")
        left = self._info.get("min_steps")
        self.status.value = (f"<b>target: {target}</b> &nbsp; {r.caption()}"
                             + (f" &nbsp; shortest path left: {left} steps" if left is not None else "")
                             + (f" &nbsp; <b>{note}</b>" if note else ""))

    def _repr_mimebundle_(self, **kwargs):
        return self.widget._repr_mimebundle_(**kwargs)
