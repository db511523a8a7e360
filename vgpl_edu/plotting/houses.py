"""The task's houses (chapter 1, notebook 00): a top-down map of a house, first-person views, goal poses.

The house itself is drawn by `vgpl_edu.world.draw.top_down` (the same raster the envs' `render()`
shows), placed in world coordinates (metres, x east, y north); everything on top of it (labels,
lattice points, goal poses, trajectories, the robot) is a matplotlib artist, so it stays crisp and
has a legend. The other chapters draw their paths on `plot_house`.
"""
from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ..world.camera import instance_appearance
from ..world.catalog import SEMANTIC_CLASSES
from ..world.draw import PX_PER_M, SEMANTIC_PALETTE, colorize_semantic, top_down
from ..world.layout import House
from .common import figure_and_axes, figure_and_panels, hide_ticks

IMAGE_KEYS = ("rgb", "semantic", "depth", "mask", "target_image", "semantic10", "depth10", "mask10")
TITLES = {"rgb": "RGB", "semantic": "semantic", "depth": "depth (m)", "mask": "target mask",
          "target_image": "target image", "semantic10": "semantic 10x10", "depth10": "depth 10x10 (m)",
          "mask10": "target mask 10x10"}


def _xy(points, lattice=None) -> np.ndarray:
    """(n, 2) positions from pose ids (with a lattice) or from rows (x, y, ...)."""
    arr = np.asarray(points)
    if arr.ndim == 1 and arr.size and np.issubdtype(arr.dtype, np.integer):
        if lattice is None:
            raise ValueError("pose ids need `lattice=` to be turned into positions")
        return lattice.xy[arr]
    return arr.reshape(-1, arr.shape[-1] if arr.ndim > 1 else 2)[:, :2].astype(float)


def _named(trajectories) -> list[tuple[str, object]]:
    """[(label, path)] from a {label: path} dict, or from a sequence of paths ("trajectory i")."""
    if isinstance(trajectories, Mapping):
        return [(str(k), v) for k, v in trajectories.items()]
    return [(f"trajectory {i}", t) for i, t in enumerate(trajectories)]


def plot_house(house: House, ax=None, trajectories=(), goals=None, pose=None, highlight: str | None = None,
               lattice=None, labels: bool = True, room_names: bool = True, legend: str | None = "right",
               figsize=(6, 6)):
    """Top-down map of a house.

    trajectories: a sequence, or a {label: path} dict, of paths; a path is a sequence of pose
    ids (needs `lattice`) or of (x, y) rows. Each is one line, with a circle at its start and
    a cross at its end. goals: goal pose ids (needs `lattice`; drawn as arrows in the goal's
    heading) or (x, y) rows. pose: a pose id (needs `lattice`) or (x, y, heading index), drawn
    as the robot with its field of view. highlight: a category outlined in red. lattice: also
    draws the lattice's reachable positions as small grey dots. legend: "right", "below" or None.
    """
    from matplotlib.patches import Circle, Rectangle, Wedge

    fig, ax = figure_and_axes(ax, figsize)
    img = top_down(house, highlight=highlight)
    s = PX_PER_M  # pixel i of the raster is centred on i / s metres
    ax.imshow(img, extent=(-0.5 / s, (img.shape[1] - 0.5) / s, house.height - (img.shape[0] - 0.5) / s,
                           house.height + 0.5 / s), interpolation="nearest", zorder=0)
    if room_names:
        for room in house.rooms:
            ax.text(room.box.x0 + 0.15, room.box.y1 - 0.15, room.type.replace("_", " "), fontsize=8,
                    style="italic", color="0.35", va="top", ha="left", zorder=3)
    if labels:
        for obj in house.objects:
            ax.text(obj.x, obj.y, obj.category.replace("_", "\n"), fontsize=5.5, ha="center", va="center",
                    color="white" if instance_appearance(obj.category, obj.instance)[0].mean() < 110 else "black",
                    zorder=3)
    if lattice is not None:
        cells = lattice.cells()
        ax.scatter(cells[:, 0], cells[:, 1], s=1.5, color="0.55", linewidths=0, zorder=1, label="lattice")
    if goals is not None and len(goals):
        arr = np.asarray(goals)
        xy = _xy(arr, lattice)
        ax.scatter(xy[:, 0], xy[:, 1], s=40, color="tab:green", edgecolors="k", zorder=4, label="goal poses")
        if lattice is not None and np.issubdtype(arr.dtype, np.integer):
            th = lattice.theta[arr]
            ax.quiver(xy[:, 0], xy[:, 1], np.cos(th), np.sin(th), color="tab:green", scale=25, width=0.006, zorder=4)
    colors = iter(["tab:blue", "tab:orange", "tab:purple", "tab:red", "tab:brown", "tab:pink", "tab:cyan",
                   "tab:olive"] * 10)
    for name, path in _named(trajectories):
        xy = _xy(path, lattice)
        (line,) = ax.plot(xy[:, 0], xy[:, 1], color=next(colors), lw=1.8, alpha=0.9, zorder=5,
                          label=f"{name} ({len(xy) - 1} steps)")
        ax.scatter(*xy[0], marker="o", s=45, color=line.get_color(), edgecolors="k", zorder=6)
        ax.scatter(*xy[-1], marker="X", s=60, color=line.get_color(), edgecolors="k", zorder=6)
    if pose is not None:
        turn = lattice.motion.turn_deg if lattice is not None else 90.0
        x, y, heading = (lattice.poses[int(pose)] if np.ndim(pose) == 0 else pose)[:3]
        deg = heading * turn
        ax.add_patch(Wedge((x, y), 1.2, deg - 45, deg + 45, color="gold", alpha=0.45, zorder=6))
        ax.add_patch(Circle((x, y), 0.15, color="tab:red", zorder=7))
        ax.arrow(x, y, 0.3 * math.cos(math.radians(deg)), 0.3 * math.sin(math.radians(deg)), width=0.03,
                 head_width=0.12, length_includes_head=True, color="k", zorder=8)
    ax.add_patch(Rectangle((0, 0), house.width, house.height, fill=False, lw=1.5, color="0.2", zorder=2))
    ax.set_xlim(-0.1, house.width + 0.1)
    ax.set_ylim(-0.1, house.height + 0.1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(house.name)
    if legend not in ("right", "below", None):
        raise ValueError(f"legend must be 'right', 'below' or None; got {legend!r}")
    if legend and ax.get_legend_handles_labels()[0]:
        where = dict(loc="upper left", bbox_to_anchor=(1.01, 1.0)) if legend == "right" else dict(
            loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3)
        ax.legend(fontsize=8, frameon=False, **where)
    return fig, ax


def _frame_image(value) -> np.ndarray:
    """One image from an observation value: the last frame of a history stack or a batch."""
    arr = np.asarray(value)
    rgb = arr.shape[-1] == 3 and arr.ndim >= 3
    while arr.ndim > (3 if rgb else 2):
        arr = arr[-1]
    return arr


def plot_views(obs_or_frame: Mapping, axes=None, titles: Mapping[str, str] | None = None, keys=None,
               max_depth: float = 10.0, legend: bool = True, panel_size: float = 3.0, subtitle: str | None = None):
    """First-person panels of an observation or a camera frame, one per image key present.

    rgb and target images as they are; semantic labels in `SEMANTIC_PALETTE` with a legend of
    the classes present; depth in metres with a colour bar; masks in grey. A history stack
    (k, H, W) or a batch shows its last frame. Each panel is titled with its image kind
    (`titles` overrides), and `subtitle` (e.g. the pose: heading and pitch) goes under every
    title. Returns (fig, axes).
    """
    from matplotlib.patches import Patch

    keys = [k for k in (keys or IMAGE_KEYS) if k in obs_or_frame]
    if not keys:
        raise ValueError(f"no image to show; expected some of {', '.join(IMAGE_KEYS)}, got {', '.join(obs_or_frame)}")
    _, axes = figure_and_panels(axes, 1, len(keys), (panel_size * len(keys) * 1.25, panel_size), squeeze=False)
    axes = list(np.ravel(axes))
    if len(axes) < len(keys):
        raise ValueError(f"{len(keys)} images ({', '.join(keys)}) need as many axes; got {len(axes)}")
    titles = {**TITLES, **(titles or {})}
    for ax, key in zip(axes, keys):
        img = _frame_image(obs_or_frame[key])
        if key.startswith("semantic"):
            ax.imshow(colorize_semantic(img.astype(np.int64)), interpolation="nearest")
            if legend:
                present = np.unique(img)
                handles = [Patch(color=SEMANTIC_PALETTE[c] / 255, label=SEMANTIC_CLASSES[c]) for c in present]
                ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.02), ncol=3, fontsize=6.5,
                          frameon=False, handlelength=1.0, columnspacing=0.8)
        elif key.startswith("depth"):
            im = ax.imshow(img, cmap="viridis_r", vmin=0.0, vmax=max_depth, interpolation="nearest")
            ax.figure.colorbar(im, ax=ax, fraction=0.035, pad=0.02, label="m")
        elif key.startswith("mask"):
            ax.imshow(img, cmap="gray", vmin=0.0, vmax=1.0, interpolation="nearest")
        else:
            ax.imshow(img, interpolation="nearest")
        ax.set_title(titles.get(key, key) + (f"\n{subtitle}" if subtitle else ""), fontsize=9)
        hide_ticks(ax)
    return axes[0].figure, axes[: len(keys)]


def plot_goal_poses(house: House, lattice, goal_ids, target: str | None = None, camera=None, views: int = 6,
                    figsize=(10.5, 6)):
    """The goal poses of a target on the map, and the RGB views from up to `views` of them."""
    import matplotlib.pyplot as plt

    from ..world.camera import CameraConfig, Scene
    from ..world.lattice import render_poses

    goal_ids = np.asarray(goal_ids, dtype=np.int64)
    n = min(views, len(goal_ids))
    rows = max(1, math.ceil(n / 2))
    fig = plt.figure(figsize=figsize, layout="constrained")
    grid = fig.add_gridspec(rows, 3, width_ratios=(1.7, 1, 1))
    ax = fig.add_subplot(grid[:, 0])
    plot_house(house, ax=ax, goals=goal_ids, highlight=target, lattice=lattice, legend="below")
    ax.set_title(f"{len(goal_ids)} goal poses of {target}" if target else f"{len(goal_ids)} goal poses")
    view_axes = []
    if n:
        frames = render_poses(lattice, Scene.from_house(house), camera or CameraConfig(), goal_ids[:n], rgb=True)
        for i in range(n):
            vax = fig.add_subplot(grid[i // 2, 1 + i % 2])
            vax.imshow(frames["rgb"][i], interpolation="nearest")
            vax.set_title(f"pose {goal_ids[i]}", fontsize=8)
            hide_ticks(vax)
            view_axes.append(vax)
    return fig, [ax, *view_axes]
