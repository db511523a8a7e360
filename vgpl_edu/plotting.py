"""Figures for the notebooks: top-down maps, first-person panels, training curves.

Every function takes an optional matplotlib `ax` (or `axes`) and returns `(fig, ax)`, so a
figure can be composed from several calls. The house itself is drawn by
`vgpl_edu.world.draw.top_down` (the same raster the envs' `render()` shows), placed in world
coordinates (metres, x east, y north); everything on top of it (labels, lattice points, goal
poses, trajectories, the robot) is a matplotlib artist, so it stays crisp and has a legend.
pyplot is imported inside the functions: importing this module picks no backend.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from .world.camera import instance_appearance
from .world.catalog import SEMANTIC_CLASSES
from .world.draw import PX_PER_M, SEMANTIC_PALETTE, colorize_semantic, top_down
from .world.layout import House

IMAGE_KEYS = ("rgb", "semantic", "depth", "mask", "target_image", "semantic10", "depth10", "mask10")
TITLES = {"rgb": "RGB", "semantic": "semantic", "depth": "depth (m)", "mask": "target mask",
          "target_image": "target image", "semantic10": "semantic 10x10", "depth10": "depth 10x10 (m)",
          "mask10": "target mask 10x10"}


def _axes(ax, figsize):
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=figsize)
        return fig, ax
    return ax.figure, ax


def _xy(points, lattice=None) -> np.ndarray:
    """(n, 2) positions from pose ids (with a lattice) or from rows (x, y, ...)."""
    arr = np.asarray(points)
    if arr.ndim == 1 and arr.size and np.issubdtype(arr.dtype, np.integer):
        if lattice is None:
            raise ValueError("pose ids need `lattice=` to be turned into positions")
        return lattice.xy[arr]
    return arr.reshape(-1, arr.shape[-1] if arr.ndim > 1 else 2)[:, :2].astype(float)


def _named(trajectories) -> list[tuple[str, object]]:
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

    fig, ax = _axes(ax, figsize)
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
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    keys = [k for k in (keys or IMAGE_KEYS) if k in obs_or_frame]
    if not keys:
        raise ValueError(f"no image to show; expected some of {', '.join(IMAGE_KEYS)}, got {', '.join(obs_or_frame)}")
    if axes is None:
        fig, axes = plt.subplots(1, len(keys), figsize=(panel_size * len(keys) * 1.25, panel_size), squeeze=False)
        axes = axes[0]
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
        ax.set_xticks([])
        ax.set_yticks([])
    return axes[0].figure, axes[: len(keys)]


def _smooth(y: np.ndarray, window: int) -> np.ndarray:
    """Moving average over `window` points (shorter at the start, so nothing is dropped)."""
    if window <= 1:
        return y
    c = np.cumsum(np.insert(y, 0, 0.0))
    n = np.arange(1, len(y) + 1)
    lo = np.maximum(n - window, 0)
    return (c[n] - c[lo]) / (n - lo)


def _xy_curve(value) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(value, tuple) and len(value) == 2 and np.ndim(value[0]) >= 1 and np.ndim(value[1]) >= 1:
        return np.asarray(value[0], dtype=float), np.asarray(value[1], dtype=float)
    y = np.asarray(value, dtype=float)
    return np.arange(y.shape[-1], dtype=float), y


def plot_training_curves(curves: Mapping[str, object], ax=None, smooth: int = 1, ylabel: str = "return",
                         xlabel: str = "episode", title: str | None = None, figsize=(6, 3.5)):
    """One line per `{name: y}` or `{name: (x, y)}`; y of shape (runs, steps) shows the mean
    over runs with a band from min to max. `smooth`: moving-average window (1 = raw)."""
    fig, ax = _axes(ax, figsize)
    for name, value in curves.items():
        x, y = _xy_curve(value)
        if y.ndim == 2:
            lo, hi = _smooth(y.min(0), smooth), _smooth(y.max(0), smooth)
            (line,) = ax.plot(x, _smooth(y.mean(0), smooth), label=f"{name} (mean of {len(y)})")
            ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.2, linewidth=0)
        else:
            ax.plot(x, _smooth(y, smooth), label=name)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(alpha=0.3)
    if curves:
        ax.legend(fontsize=8, frameon=False)
    return fig, ax


def plot_search_curves(result: Mapping, scenario: str, axes=None, figsize=(12, 3.6)):
    """Table 2.1's learning curves of one scenario: the training episodes' success rate (the mean
    over the training seeds, a band from the lowest to the highest seed) and average length of
    the successful ones, against environment steps, one line per trained method and the
    ablation (a `table2.1` result's `curve` fields)."""
    import matplotlib.pyplot as plt

    rows = [r for r in list(result["rows"]) + list(result.get("ablation", []))
            if r["scenario"] == scenario and "curve" in r]
    if not rows:
        raise ValueError(f"no training curves for scenario {scenario!r} in this result")
    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=figsize, layout="constrained")
    else:
        fig = axes[0].figure
    as_float = lambda v: np.array([np.nan if x is None else x for x in v], dtype=float)  # noqa: E731
    for r in rows:
        c = r["curve"]
        x = np.asarray(c["steps"], dtype=float)
        style = "--" if r["method"].startswith("RF1-") else "-"
        (line,) = axes[0].plot(x, as_float(c["SR"]), style, label=f"{r['method']} ({len(c['SR_seeds'])} seeds)")
        per_seed = np.array([as_float(v) for v in c["SR_seeds"]])
        if len(per_seed) > 1 and np.isfinite(per_seed).any(axis=0).all():
            axes[0].fill_between(x, np.nanmin(per_seed, 0), np.nanmax(per_seed, 0), color=line.get_color(),
                                 alpha=0.15, linewidth=0)
        axes[1].plot(x, as_float(c["AL"]), style, color=line.get_color(), label=r["method"])
    axes[0].set_ylabel("success rate of the training episodes")
    axes[1].set_ylabel("AL of the successful training episodes")
    axes[1].set_yscale("log")
    for ax in axes:
        ax.set_xlabel("environment steps")
        ax.grid(alpha=0.3)
        ax.set_title(f"{scenario}, budget {result.get('provenance', {}).get('budget', '?')}", fontsize=10)
    axes[0].legend(fontsize=8, frameon=False)
    return fig, axes


def plot_goal_poses(house: House, lattice, goal_ids, target: str | None = None, camera=None, views: int = 6,
                    figsize=(10.5, 6)):
    """The goal poses of a target on the map, and the RGB views from up to `views` of them."""
    import matplotlib.pyplot as plt

    from .world.camera import CameraConfig, Scene
    from .world.lattice import render_poses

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
            vax.set_xticks([])
            vax.set_yticks([])
            view_axes.append(vax)
    return fig, [ax, *view_axes]


def plot_grg(grg, ax=None, labels=None, threshold: float = 0.05, top_k: int = 2, random_node: int | None = None,
             edge_labels: bool = False, figsize=(6, 6)):
    """Figure 5.3: a learned Goals Relational Graph (`vgpl_edu.graphs.GoalsRelationalGraph`).

    Nodes on a circle in id order (0 at the top, clockwise). For each node, its `top_k`
    strongest outgoing edges with w_ij > `threshold` are drawn as arrows, wider and darker the
    larger the weight. labels: node names (a sequence or {id: name}; default the ids, "rand"
    for `random_node`). random_node: the "random/explore" node, drawn as a grey square.
    edge_labels: print w_ij on the drawn edges.
    """
    import networkx as nx

    fig, ax = _axes(ax, figsize)
    n = grg.num_goals
    w = grg.weights()
    edges = []
    for i in range(n):
        out = [(w[i, j], j) for j in range(n) if j != i and w[i, j] > threshold]
        out.sort(key=lambda t: (-t[0], t[1]))  # strongest first, lower id on ties
        edges += [(i, j, float(wij)) for wij, j in out[:max(top_k, 0)]]
    g = nx.DiGraph()
    g.add_nodes_from(range(n))
    g.add_weighted_edges_from(edges)
    angle = np.pi / 2 - 2 * np.pi * np.arange(n) / n
    pos = {i: (float(np.cos(a)), float(np.sin(a))) for i, a in enumerate(angle)}
    names = {i: str(i) for i in range(n)}
    if random_node is not None:
        names[random_node] = "rand"
    if labels is not None:
        names.update(labels.items() if isinstance(labels, Mapping) else enumerate(labels))
    goals = [i for i in range(n) if i != random_node]
    nx.draw_networkx_nodes(g, pos, nodelist=goals, node_color="#9ecae1", edgecolors="#3182bd", ax=ax)
    if random_node is not None:
        nx.draw_networkx_nodes(g, pos, nodelist=[random_node], node_shape="s", node_size=450, node_color="#d9d9d9",
                               edgecolors="#636363", ax=ax)
    nx.draw_networkx_labels(g, pos, labels={i: names[i] for i in range(n)}, font_size=8, ax=ax)
    if edges:
        top = max(e[2] for e in edges)
        strength = [e[2] / top for e in edges]
        colors = [(0.1, 0.1, 0.4, 0.25 + 0.75 * s) for s in strength]
        style = "arc3,rad=0.12"  # curved, so i -> j and j -> i do not overlap
        nx.draw_networkx_edges(g, pos, edgelist=[e[:2] for e in edges], width=[0.5 + 3.0 * s for s in strength],
                               edge_color=colors, arrows=True, arrowsize=12, connectionstyle=style, ax=ax)
        if edge_labels:
            nx.draw_networkx_edge_labels(g, pos, edge_labels={e[:2]: f"{e[2]:.2f}" for e in edges},
                                         font_size=6, connectionstyle=style, ax=ax)
    ax.set_title(f"GRG: top {top_k} outgoing edges per node (w > {threshold:g})", fontsize=9)
    ax.set_aspect("equal")
    ax.set_axis_off()
    return fig, ax


def _first_room() -> dict[str, str]:
    """Each catalog category's first room type (the room `room_layout` draws it in)."""
    from .world.catalog import CATALOG

    return {c.name: c.rooms[0] for c in CATALOG}


def room_layout(names: Sequence[str]) -> dict[str, tuple[float, float]]:
    """Node positions for catalog categories, grouped by room: each room type (`ROOM_TYPES`
    order) a small circle on a large one, a category in the room it is listed under first."""
    from .world.catalog import ROOM_TYPES

    first = _first_room()
    unknown = [n for n in names if n not in first]
    if unknown:
        raise ValueError(f"room_layout: {unknown} are not catalog categories; pass pos= for other nodes")
    pos = {}
    for r, room in enumerate(ROOM_TYPES):
        members = [n for n in names if first[n] == room]
        angle = math.pi / 2 - 2 * math.pi * r / len(ROOM_TYPES)
        cx, cy = 3.2 * math.cos(angle), 3.2 * math.sin(angle)
        radius = 0.35 + 0.16 * len(members)
        for k, n in enumerate(members):
            a = math.pi / 2 + 2 * math.pi * k / max(len(members), 1)
            pos[n] = (cx + radius * math.cos(a), cy + radius * math.sin(a))
    return pos


def plot_object_relations(edges: Sequence, relations: Sequence, ax=None, nodes: Sequence[str] | None = None,
                          pos: Mapping | None = None, title: str | None = None, legend: bool = True,
                          figsize=(8, 6.5)):
    """Figure 5.6: learned object relations beside the true ones, on one undirected graph.

    edges: the learned strong edges (a, b, w), a direction and its reverse drawn once (the larger
    w); relations: the true category pairs (a, b). A learned edge that is a true relation is drawn
    green, one that is not grey, both wider the larger w; a true relation not learned is a dashed
    red line. nodes: the categories to draw (default every one an edge or relation names); an
    edge with a node outside them is left out. pos: node positions (default each catalog category
    on a small circle of its first room type (`room_layout`)); pass one call's `pos` to the next
    to draw two graphs on the same layout. legend: explain the three kinds of line. Returns
    (fig, ax, pos).
    """
    import networkx as nx

    fig, ax = _axes(ax, figsize)
    learned: dict[frozenset, float] = {}
    for a, b, w in edges:
        key = frozenset((a, b))
        learned[key] = max(learned.get(key, 0.0), float(w))
    truth = {frozenset(p) for p in relations}
    names = list(nodes) if nodes is not None else sorted({n for p in (*learned, *truth) for n in p})
    keep = lambda pair: all(n in names for n in pair)  # noqa: E731
    g = nx.Graph()
    g.add_nodes_from(names)
    g.add_edges_from(tuple(p) for p in (*learned, *truth) if keep(p))
    by_room = pos is None
    pos = dict(pos) if pos is not None else room_layout(names)
    nx.draw_networkx_nodes(g, pos, ax=ax, node_color="#e8eef7", edgecolors="#6b7a90", node_size=300)
    nx.draw_networkx_labels(g, pos, ax=ax, font_size=7)
    drawn = [(p, w) for p, w in learned.items() if keep(p)]
    for found, color in ((True, "#2ca25f"), (False, "#969696")):
        part = [(tuple(p), w) for p, w in drawn if (p in truth) == found]
        if part:
            nx.draw_networkx_edges(g, pos, ax=ax, edgelist=[e for e, _ in part], edge_color=color,
                                   width=[0.6 + 3.0 * max(w - 0.5, 0.0) / 0.5 for _, w in part])
    missed = [tuple(p) for p in truth if p not in learned and keep(p)]
    if missed:
        nx.draw_networkx_edges(g, pos, ax=ax, edgelist=missed, edge_color="#de2d26", style="dashed", width=1.0)
    if by_room:  # name each room's circle
        first = _first_room()
        for room in sorted({first[n] for n in names}):
            xy = np.array([pos[n] for n in names if first[n] == room])
            ax.text(xy[:, 0].mean(), xy[:, 1].max() + 0.35, room.replace("_", " "), ha="center", fontsize=8,
                    color="#555555", style="italic")
    if legend:
        from matplotlib.lines import Line2D

        handles = [Line2D([], [], color="#2ca25f", lw=2.5, label="learned, a true relation"),
                   Line2D([], [], color="#969696", lw=2.5, label="learned, not a relation"),
                   Line2D([], [], color="#de2d26", lw=1, ls="--", label="true relation, not learned")]
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.02), ncol=3, fontsize=7, frameon=False)
    ax.set_title(title or "learned strong edges against the true relations", fontsize=10)
    ax.set_axis_off()
    return fig, ax, pos


def plot_grg_matrices(grg, axes=None, random_node: int | None = None, figsize=(12, 5.2)):
    """Heat maps of a GRG's edge weights W (Eq. 5.1) and its relations C = C(tau*_ij) (the
    max-product plans), row i = from g_i, column j = to g_j. Returns (fig, axes)."""
    import matplotlib.pyplot as plt

    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=figsize, layout="constrained")
    else:
        fig = axes[0].figure
    n = grg.num_goals
    names = [("rand" if i == random_node else str(i)) for i in range(n)]
    for ax, (matrix, title) in zip(axes, [(grg.weights(), "edge weights $w_{ij}$ (Eq. 5.1)"),
                                          (grg.relations(), r"relations $\mathbb{C}(\tau^*_{ij})$ (planned)")]):
        im = ax.imshow(matrix, cmap="viridis", vmin=0.0, vmax=1.0)
        ax.set_xticks(range(n), names, fontsize=7)
        ax.set_yticks(range(n), names, fontsize=7)
        ax.set_xlabel("to goal $g_j$")
        ax.set_ylabel("from goal $g_i$")
        ax.set_title(title, fontsize=10)
    fig.colorbar(im, ax=list(axes), shrink=0.8)
    return fig, axes


def plot_grid_episode(grid, episode: Mapping, ax=None, title: str | None = None, figsize=(6, 6)):
    """Figure 5.4: one recorded hierarchical episode (`evaluate_hierarchical(..., records=True)`
    traces) on its grid map, each option's cells in its sub-goal's colour, red for the designated
    goal, the start as a green triangle. Returns (fig, ax)."""
    from .agents.hrl_grg import RANDOM
    from .world.gridworld import GRID_SIZE, draw_grid_map

    fig, ax = _axes(ax, figsize)
    goal = episode["goal"]
    ax.imshow(draw_grid_map(grid, goal=goal), extent=(-0.5, GRID_SIZE - 0.5, GRID_SIZE - 0.5, -0.5))
    import matplotlib.pyplot as plt

    others = [c for i, c in enumerate(plt.get_cmap("tab10").colors) if i != 3]  # tab10 without its red
    colours, labelled = {goal: "red"}, set()
    for k, o in enumerate(episode["options"]):
        sg = o["subgoal"]
        colour = colours.setdefault(sg, others[(len(colours) - 1) % len(others)])
        name = ("random" if sg == RANDOM else f"g{sg}") + (" (designated goal)" if sg == goal else "")
        seg = np.array(episode["cells"][o["first"]:o["last"] + 1], dtype=float) + 0.08 * (k % 3 - 1)  # offset overlaps
        ax.plot(seg[:, 1], seg[:, 0], "-o", color=colour, linewidth=2.5, markersize=3,
                label=None if sg in labelled else f"sub-goal {name}")
        labelled.add(sg)
    ax.plot(episode["start"][1], episode["start"][0], "^", color="limegreen", markeredgecolor="black", markersize=13,
            label="start")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    outcome = "success" if episode["success"] else "failure"
    ax.set_title(title or f"map {episode['map']}, goal g{goal}: {outcome} in {episode['steps']} steps "
                          f"(shortest {episode['min_steps']})", fontsize=9)
    ax.set_axis_off()
    return fig, ax


def plot_candidate_maps(agent, window: np.ndarray, goal: int, axes=None, figsize=None):
    """What HRL-GRG's high level sees at one step (section 5.3.3): for each candidate sub-goal sg
    in view (and the random one), the obstacle map and sg's map scaled by C(tau*(sg, g)), with
    the Q value the network gives it. `window`: one (18, 7, 7) observation window; `goal`: the
    designated goal. Returns (fig, axes)."""
    import matplotlib.pyplot as plt
    import torch

    from .agents.hrl_grg import NUM_NODES, RANDOM, candidate_mask, high_view

    window = np.asarray(window, dtype=np.float32)[None]
    mask = candidate_mask(window)[0]
    weight = agent.grg.relations()[:, goal].astype(np.float32) if agent.cfg.use_relation else np.ones(NUM_NODES, np.float32)
    candidates = np.flatnonzero(mask)
    q = None
    if agent.high is not None and agent.cfg.high_network == "candidate":
        onehot = np.zeros((1, NUM_NODES - 1), np.float32)
        onehot[0, goal] = 1.0
        with torch.inference_mode():
            q = agent.q_values(agent.high, torch.from_numpy(high_view(window)), torch.from_numpy(onehot),
                               torch.from_numpy(weight[None]), torch.from_numpy(mask[None])).numpy()[0]
    if axes is None:
        fig, axes = plt.subplots(1, len(candidates) + 1, figsize=figsize or (2.2 * (len(candidates) + 1), 2.6),
                                 layout="constrained")
    else:
        fig = np.ravel(axes)[0].figure
    axes = np.ravel(axes)
    axes[0].imshow(window[0, 0], cmap="Greys", vmin=0, vmax=1)
    axes[0].set_title("obstacles", fontsize=8)
    for ax, sg in zip(axes[1:], candidates):
        loc = np.ones((7, 7), np.float32) if sg == RANDOM else window[0, 2 + sg]
        ax.imshow(loc * weight[sg], cmap="viridis", vmin=0, vmax=1)
        name = "random" if sg == RANDOM else f"g{sg}"
        ax.set_title(f"{name}: C = {weight[sg]:.2f}" + ("" if q is None else f"\nQ = {q[sg]:.3f}"), fontsize=8)
    for ax in axes:
        ax.set_xticks([])
        ax.set_yticks([])
    return fig, axes


def plot_precedence_graph(graph, ax=None, reduce: bool = True, figsize=(9, 6)):
    """Figure 6.4: a demonstration precedence graph, transitively reduced, in topological layers
    (left to right), edge width by how many demonstrations show it. Returns (fig, ax)."""
    import matplotlib.pyplot as plt
    import networkx as nx

    from .graphs.precedence import layers

    shown = nx.transitive_reduction(graph) if reduce else graph.copy()
    if reduce:
        shown.add_edges_from((u, v, graph.edges[u, v]) for u, v in shown.edges)
    if ax is None:
        fig, ax = plt.subplots(figsize=figsize)
    else:
        fig = ax.figure
    pos = {}
    for x, layer in enumerate(layers(shown)):
        for y, node in enumerate(layer):
            pos[node] = (x, -(y - (len(layer) - 1) / 2))
    counts = [shown.edges[e].get("count", 1) for e in shown.edges]
    top = max(counts, default=1)
    nx.draw_networkx_nodes(shown, pos, ax=ax, node_color="#f3e3c3", node_size=1800, edgecolors="#7a5c2e")
    nx.draw_networkx_labels(shown, pos, ax=ax, font_size=8)
    nx.draw_networkx_edges(shown, pos, ax=ax, width=[0.8 + 2.5 * c / top for c in counts], arrowsize=14,
                           node_size=1800, edge_color="#555555")
    ax.set_axis_off()
    return fig, ax


def plot_localisation(frame: np.ndarray, perceived: Mapping, true: Mapping | None = None, ax=None,
                      title: str | None = None, figsize=(8, 5.6)):
    """Section 6.2's object localiser on one tabletop camera frame, on table axes (metres): a cross
    where `locate_objects` put each object (`perceived`, None: not visible) and, if given, a circle
    where it truly is (`true`). Returns (fig, ax)."""
    from .demos.perception import table_point

    fig, ax = _axes(ax, figsize)
    h, w = frame.shape[:2]
    (left, bottom), (right, top) = table_point(-0.5, h - 0.5), table_point(w - 0.5, -0.5)  # pixel edges
    ax.imshow(frame, extent=(left, right, bottom, top))
    seen = {name: xy for name, xy in perceived.items() if xy is not None}
    if true:
        xy = np.array([true[name] for name in perceived])
        ax.scatter(xy[:, 0], xy[:, 1], s=110, facecolors="none", edgecolors="white", linewidths=1.6,
                   label="true position (simulator)")
    if seen:
        xy = np.array(list(seen.values()))
        ax.scatter(xy[:, 0], xy[:, 1], s=70, marker="x", color="black", linewidths=2,
                   label="perceived (locate_objects)")
    for name, xy in seen.items():
        ax.annotate(name, xy, xytext=(6, 6), textcoords="offset points", fontsize=8,
                    bbox={"boxstyle": "round,pad=0.15", "fc": "white", "alpha": 0.7, "lw": 0})
    hidden = [name for name, xy in perceived.items() if xy is None]
    ax.set_title((title or "where the camera frame puts each object")
                 + (f"\nnot visible: {', '.join(hidden)}" if hidden else ""), fontsize=9)
    ax.set_xlabel("table x (m)")
    ax.set_ylabel("table y (m)")
    ax.legend(loc="upper right", fontsize=8)
    return fig, ax


def _segments(options: Sequence) -> list[tuple[int, int, object]]:
    """(start, end, option) runs of equal consecutive options: step t acted under options[t]."""
    runs, start = [], 0
    for t in range(1, len(options) + 1):
        if t == len(options) or options[t] != options[start]:
            runs.append((start, t, options[start]))
            start = t
    return runs


def plot_option_trajectory(house: House, lattice, path: Sequence[int], options: Sequence | None = None,
                           ax=None, title: str | None = None, target: str | None = None, figsize=(5, 5)):
    """One episode on the map, each stretch coloured by the option it ran under (Figure 3.3).

    path: the pose ids visited (start included, len T + 1); options: the label of the option each
    of the T steps acted under (e.g. "approach sofa (proxy)"), or None for a flat policy (one colour).
    The target is outlined in red; the start is a circle, the end a cross."""
    import matplotlib.pyplot as plt

    fig, ax = plot_house(house, ax=ax, highlight=target, labels=True, room_names=False, legend=None, figsize=figsize)
    xy = lattice.xy[np.asarray(path)]
    labels = list(options) if options is not None else ["atomic actions"] * (len(path) - 1)
    if len(labels) != len(path) - 1:
        raise ValueError(f"options: one label per step ({len(path) - 1}); got {len(labels)}")
    palette = plt.get_cmap("tab10")
    colour = {name: palette(i % 10) for i, name in enumerate(dict.fromkeys(labels))}
    shown = set()
    for start, end, name in _segments(labels):
        seg = xy[start:end + 1]
        ax.plot(seg[:, 0], seg[:, 1], color=colour[name], lw=2.2, alpha=0.9, zorder=5,
                label=None if name in shown else name)
        shown.add(name)
    ax.scatter(*xy[0], marker="o", s=50, color="white", edgecolors="k", zorder=6, label="start")
    ax.scatter(*xy[-1], marker="X", s=70, color="k", zorder=6, label=f"end ({len(path) - 1} steps)")
    ax.set_title(title or house.name, fontsize=10)
    ax.legend(fontsize=7, frameon=True, loc="upper left", bbox_to_anchor=(0.0, -0.12), ncol=1)
    return fig, ax


def plot_option_trajectories(house: House, lattice, runs: Mapping[str, tuple], target: str | None = None,
                             figsize=None):
    """Figure 3.3: several methods' episodes from one start side by side; `runs` is
    {method: (path, options or None)} (see `plot_option_trajectory`)."""
    import matplotlib.pyplot as plt

    n = len(runs)
    fig, axes = plt.subplots(1, n, figsize=figsize or (4.2 * n, 5.6))
    for ax, (method, (path, options)) in zip(np.atleast_1d(axes), runs.items()):
        plot_option_trajectory(house, lattice, path, options, ax=ax, title=f"{method}: {len(path) - 1} steps",
                               target=target)
    fig.suptitle(f"From one start to the {target}: each stretch coloured by its option" if target else
                 "Each stretch coloured by its option")
    fig.tight_layout()
    return fig, axes


def plot_who_acts(subgoals: Sequence[str], actors: Sequence[str], ended: Sequence[bool] | None = None,
                  ax=None, title: str = "Who acts when (Figure 3.1)", figsize=(11, 2.6)):
    """One episode's timeline: per atomic step, the sub-goal the high level proposed (top band)
    and which low level acted for it (bottom band: the proxy pi_l^p, the extrinsic pi_l, or
    random actions); option ends are vertical lines."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    fig, ax = _axes(ax, figsize)
    if len(subgoals) != len(actors):
        raise ValueError(f"subgoals and actors: one entry per step; got {len(subgoals)} and {len(actors)}")
    palette = plt.get_cmap("tab10")
    sub_colour = {s: palette(i % 10) for i, s in enumerate(dict.fromkeys(subgoals))}
    actor_colour = {"proxy": "black", "extrinsic": "goldenrod", "random": "0.75"}  # apart from tab10's sub-goal colours
    for start, end, name in _segments(list(subgoals)):
        ax.broken_barh([(start, end - start)], (1.1, 0.8), color=sub_colour[name])
    for start, end, name in _segments(list(actors)):
        ax.broken_barh([(start, end - start)], (0.0, 0.8), color=actor_colour.get(name, "k"))
    for t, e in enumerate(ended or []):
        if e:
            ax.axvline(t + 1, color="k", lw=0.6, alpha=0.5)
    ax.set_yticks([0.4, 1.5], ["low level acting", "sub-goal"])
    ax.set_xlabel("atomic step")
    ax.set_xlim(0, len(subgoals))
    ax.set_title(title)
    handles = [Patch(color=c, label=f"sub-goal: {s}") for s, c in sub_colour.items()]
    handles += [Patch(color=c, label=f"acts: {a}") for a, c in actor_colour.items() if a in set(actors)]
    ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    return fig, ax


# ---------------------------------------------------------------- chapter 4
def plot_segdepth_examples(rgb: np.ndarray, semantic: np.ndarray, depth: np.ndarray, pred_semantic: np.ndarray,
                           pred_depth: np.ndarray, axes=None, max_depth: float = 10.0):
    """Figure 4.5: per row one view: RGB, true and predicted segmentation, true and predicted depth.
    semantic / pred_semantic are the camera's label images (the true one shown with ceiling, floor and
    wall merged into background, as the network predicts them); depth in metres, each row on the
    scale of its true depth. Returns (fig, axes)."""
    import matplotlib.pyplot as plt

    n = len(rgb)
    if axes is None:
        fig, axes = plt.subplots(n, 5, figsize=(13, 2.1 * n), squeeze=False)
    else:
        fig = np.asarray(axes).flat[0].figure
    titles = ("RGB", "segmentation (true)", "segmentation (predicted)", "depth (true, m)", "depth (predicted, m)")
    for i in range(n):
        true = np.where(np.asarray(semantic[i]) <= 2, 0, semantic[i]).astype(np.uint8)  # ceiling, floor, wall -> background
        images = (rgb[i], colorize_semantic(true), colorize_semantic(pred_semantic[i]), depth[i], pred_depth[i])
        top = min(max_depth, max(float(np.max(depth[i])), 0.1))
        for j, (ax, img) in enumerate(zip(axes[i], images)):
            ax.imshow(img, cmap="viridis" if j >= 3 else None, vmin=0 if j >= 3 else None, vmax=top if j >= 3 else None)
            ax.set_xticks([]), ax.set_yticks([])
            if i == 0:
                ax.set_title(titles[j], fontsize=9)
    return fig, axes


def plot_success_bars(rows: Sequence[Mapping], setting: str, ax=None, names: Mapping[str, str] | None = None,
                      ks=(1, 3, 5), figsize=(11, 3.6)):
    """Figure 4.6: grouped bars of success within k x the minimal steps, trained and new, per method
    (rows of `table4.1` / `fig4.6`), with each bar's 95% interval over the training seeds."""
    fig, ax = _axes(ax, figsize)
    rows = [r for r in rows if r["setting"] == setting]
    groups = [(k, c) for k in ks for c in ("trained", "new")]
    width = 0.8 / len(rows)
    x = np.arange(len(groups))
    for i, r in enumerate(rows):
        values = [r.get(f"{c}_{k}x") or 0.0 for k, c in groups]
        cis = [r.get(f"{c}_{k}x_ci") or [v, v] for (k, c), v in zip(groups, values)]
        err = np.array([[v - lo for v, (lo, _) in zip(values, cis)], [hi - v for v, (_, hi) in zip(values, cis)]])
        ax.bar(x + (i - (len(rows) - 1) / 2) * width, values, width, yerr=np.clip(err, 0, None), capsize=2,
               label=(names or {}).get(r["method"], r["method"]))
    ax.set_xticks(x, [f"{k}x, {c}" for k, c in groups])
    ax.set(ylabel="success rate", ylim=(0, 1.05), title=f"setting {setting[1]}: success within k x the minimal steps")
    ax.legend(fontsize=7, ncol=3)
    return fig, ax


def plot_feature_distances(houses: Mapping[str, Mapping], ax=None, figsize=(7, 3.8)):
    """Figure 4.8: mean L1 feature distance against Manhattan distance (steps) for depth and pixel
    features, one thin line per house and the mean over houses in bold (`fig4.8`'s "houses")."""
    fig, ax = _axes(ax, figsize)
    for name, color in (("depth", "tab:blue"), ("pixel", "tab:orange")):
        curves = []
        for h in houses.values():
            y = np.array([np.nan if v is None else v for v in h[name]], dtype=float)
            ax.plot(h["distance_steps"], y, color=color, alpha=0.25, lw=0.8)
            curves.append(y)
        d = next(iter(houses.values()))["distance_steps"]
        ax.plot(d, np.nanmean(curves, axis=0), color=color, lw=2.2,
                label=f"{name} features (mean over {len(curves)} houses)")
    ax.axvline(9, color="grey", ls=":", lw=1)
    ax.set(xlabel="Manhattan distance between the poses (steps)", ylabel="mean L1 feature distance",
           title="feature distance vs physical distance (same heading)")
    ax.legend(fontsize=8)
    return fig, ax


def plot_tradeoff(result: Mapping, ax=None, chapters: Sequence[str] | None = None, labels: bool = True,
                  figsize=(10, 7)):
    """Chapter 7 (`reproduce tradeoff`): each agent one point, optimality on its trained condition (x)
    against generalizability on the unseen one (y), with its 95% intervals over the training seeds on
    both axes, coloured and marked by chapter (the same colour whichever `chapters` are drawn) and
    labelled by agent. Returns (fig, ax)."""
    from .utils.stats import interval_text

    words = {"SPL": "SPL", "trained_1x": "success within 1x the minimal steps", "SR": "SR", "SR_new": "SR"}
    fig, ax = _axes(ax, figsize)
    everyone = sorted({r["chapter"] for r in result["rows"]})
    shown = [c for c in everyone if chapters is None or c in chapters]
    for i, chapter in enumerate(everyone):
        rows = [r for r in result["rows"] if r["chapter"] == chapter]
        if chapter not in shown:
            continue
        x, y = np.array([r["optimality"] for r in rows]), np.array([r["generalizability"] for r in rows])
        metrics = sorted({f"{words.get(r['optimality_metric'], r['optimality_metric'])} vs "
                          f"{words.get(r['generalizability_metric'], r['generalizability_metric'])}" for r in rows})
        ax.errorbar(x, y, xerr=_interval_bars(rows, "optimality"), yerr=_interval_bars(rows, "generalizability"),
                    fmt="osD^vP*X"[i % 8], color=f"C{i}", ms=6, lw=0.8, capsize=2,
                    label=f"chapter {chapter}: {', '.join(metrics)}")
        if labels:
            for r, xi, yi in zip(rows, x, y):
                ax.annotate(r["agent"], (xi, yi), xytext=(3, 3), textcoords="offset points", fontsize=7,
                            color=f"C{i}")
    corr = result["by_chapter"].get(shown[0], {}) if len(shown) == 1 else result["correlation"]
    rho = "no rank correlation" if corr.get("rho") is None else \
        f"Spearman's rho {interval_text(corr['rho'], corr['rho_ci'])} over {corr['agents']} agents"
    xs = sorted({words.get(r["optimality_metric"], r["optimality_metric"]) for r in result["rows"]
                 if r["chapter"] in shown})
    xlabel = (f"optimality: {xs[0]} on the trained condition" if len(xs) == 1 else
              "optimality: SPL on the trained condition (chapter 4: success within 1x the minimal steps)")
    ax.set(xlabel=xlabel, ylabel="generalizability: SR on the unseen condition",
           title=f"optimality against generalizability, {'chapter ' + shown[0] if len(shown) == 1 else 'all chapters'}"
                 f"\n{rho}")
    ax.legend(fontsize=8, loc="best")
    return fig, ax


def _interval_bars(rows: Sequence[Mapping], key: str) -> np.ndarray:
    """(2, n) distances from each row's `key` down and up to its 95% interval (0 where it has none)."""
    mean = np.array([r[key] for r in rows], dtype=float)
    ci = np.array([r.get(f"{key}_ci") or [r[key], r[key]] for r in rows], dtype=float)
    return np.stack([mean - ci[:, 0], ci[:, 1] - mean]).clip(0)


def plot_route(graph, route, ax=None, trajectory: Sequence[int] | None = None, instruction: int | str | None = 0,
               figsize=(7, 7)):
    """Section 6.1: a VLN route on its house's top-down map (`envs.vln.NavGraph`, `Route`).

    The navigation graph's viewpoints (grey dots) and edges (thin lines), the route (a line from its
    start, with the start heading as an arrow, to its goal) and, with `trajectory` (viewpoint ids), the
    path an agent took. instruction: an index into the route's instructions or a text, shown as the
    title (None: none). Returns (fig, ax)."""
    import textwrap

    paths = {"route": graph.xy[list(route.path)]}
    if trajectory is not None:
        paths["agent"] = graph.xy[list(trajectory)]
    fig, ax = plot_house(graph.house, ax=ax, trajectories=paths, legend="below", labels=True, figsize=figsize)
    for a, nbrs in enumerate(graph.neighbors):
        for b in nbrs:
            if a < b:
                ax.plot(*graph.xy[[a, b]].T, color="0.6", lw=0.5, zorder=1)
    ax.scatter(graph.xy[:, 0], graph.xy[:, 1], s=6, color="0.45", zorder=2, label="viewpoints")
    x, y = graph.xy[route.start]
    theta = 2 * math.pi * route.start_heading / 12
    ax.arrow(x, y, 0.45 * math.cos(theta), 0.45 * math.sin(theta), width=0.04, head_width=0.16,
             length_includes_head=True, color="k", zorder=8)
    if instruction is not None:
        text = route.instructions[instruction] if isinstance(instruction, int) else str(instruction)
        ax.set_title("\n".join(textwrap.wrap(f'"{text}"', 70)), fontsize=8)
    return fig, ax


def plot_word_attention(words: Sequence[str], weights, ax=None, steps: Sequence[str] | None = None,
                        title: str = "attention over the instruction's words", figsize=(10, 4)):
    """A (T, L) map of attention over words per step (Eq. 6.3's or 6.5's beta): row t = step t (named
    by `steps`, e.g. the action taken), column j = word j. Returns (fig, ax)."""
    fig, ax = _axes(ax, figsize)
    weights = np.asarray(weights)[:, :len(words)]
    im = ax.imshow(weights, aspect="auto", cmap="magma", vmin=0.0)
    ax.set_xticks(range(len(words)), words, rotation=70, fontsize=7)
    ax.set_yticks(range(len(weights)), steps if steps is not None else range(len(weights)), fontsize=7)
    ax.set_xlabel("instruction word $j$")
    ax.set_ylabel("step $t$")
    ax.set_title(title, fontsize=9)
    fig.colorbar(im, ax=ax, fraction=0.03, label=r"$\beta_{t,j}$")
    return fig, ax



# ---------------------------------------------------------------------------- animations
def _episodes(records) -> list[tuple[str, list]]:
    """[(name, records)] from one episode (a sequence of `playback.StepRecord`) or a {name: episode} dict."""
    named = [(str(k), list(v)) for k, v in records.items()] if isinstance(records, Mapping) else [("", list(records))]
    if not named:
        raise ValueError("records: no episode to animate; give a list of StepRecord or a {name: list} dict")
    for name, recs in named:
        if not recs:
            raise ValueError(f"records{f' {name!r}' if name else ''}: an empty episode; it needs at least its start")
        if not all(hasattr(r, "map") and hasattr(r, "views") for r in recs):
            raise TypeError("records: expected vgpl_edu.playback.StepRecord items (from house_records, "
                            "grid_records, route_records or run_records)")
    return named


def animate_episode(records, *, keys: Sequence[str] | None = None, stride: int = 1, max_frames: int | None = None,
                    fps: float = 4.0, title: str | None = None, panel_size: float = 2.2, dpi: int = 72):
    """An episode as a matplotlib animation: the map with the path so far, the first-person images
    beside it, the step, action, reward, Phi and goal test above the map, the option or sub-goal
    and the GRG path under it.

    records: one episode (a list of `vgpl_edu.playback.StepRecord`, start first) or a {name:
    episode} dict shown side by side (an agent beside its baseline, from the same start); a
    shorter episode holds its last frame. Frame i shows step i * stride of each episode, and the
    last frame its last step, so with stride 1 there is one frame per step. max_frames raises the
    stride as far as needed to stay within that many frames (to_jshtml costs about 0.1 s a frame);
    a stride above 1 is named in the title. keys: the views to show (default: every view of the
    first record). Show it inline with `animation_html(anim)` (`to_jshtml`, no ffmpeg) and save a
    GIF with `save_animation(anim, path)`. Returns the `matplotlib.animation.FuncAnimation`, with
    `frame_count` and `stride` set.
    """
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation

    from .playback import VIEW_TITLES, map_image

    if not isinstance(stride, (int, np.integer)) or stride < 1:
        raise ValueError(f"stride must be a positive int; got {stride!r}")
    episodes = _episodes(records)
    longest = max(len(r) for _, r in episodes)
    if max_frames is not None:
        if not isinstance(max_frames, (int, np.integer)) or max_frames < 2:
            raise ValueError(f"max_frames must be an int >= 2; got {max_frames!r}")
        stride = max(stride, math.ceil((longest - 1) / (max_frames - 1)))
    keys = list(keys) if keys is not None else list(episodes[0][1][0].views)
    for name, recs in episodes:
        missing = [k for k in keys if k not in recs[0].views]
        if missing:
            raise ValueError(f"episode {name!r} has no view {', '.join(missing)}; it has {', '.join(recs[0].views)}")
    frames = -(-(longest - 1) // stride) + 1  # the last step always gets a frame
    cols, nv = len(episodes), max(len(keys), 1)
    # per episode: the map on the left, the views stacked on its right (as the envs' render())
    height = max(nv, 2) * panel_size * 0.8 + 0.9
    first_map, first_view = map_image(episodes[0][1], 0), episodes[0][1][0].views[keys[0]] if keys else None
    map_w = (height - 0.9) * first_map.shape[1] / first_map.shape[0]
    view_w = ((height - 0.9) / nv * 0.8 * first_view.shape[1] / first_view.shape[0]) if keys else 0.5
    fig = plt.figure(figsize=(cols * (map_w + view_w) + 0.3 * (cols - 1), height), dpi=dpi)
    ratios = [map_w, view_w] * cols
    grid = fig.add_gridspec(nv, 2 * cols, width_ratios=ratios, hspace=0.3, wspace=0.06,
                            left=0.01, right=0.99, bottom=0.08, top=0.86 if (title or stride > 1) else 0.9)
    artists = []
    for c, (name, recs) in enumerate(episodes):
        ax_map = fig.add_subplot(grid[:, 2 * c])
        im_map = ax_map.imshow(map_image(recs, 0), interpolation="nearest")
        view_ims = []
        for j, k in enumerate(keys):
            ax = fig.add_subplot(grid[j, 2 * c + 1])
            view_ims.append(ax.imshow(recs[0].views[k], interpolation="nearest"))
            ax.set_title(VIEW_TITLES.get(k, k), fontsize=7, pad=2)
            ax.set_xticks([])
            ax.set_yticks([])
        ax_map.set_xticks([])
        ax_map.set_yticks([])
        head = ax_map.set_title("", fontsize=8)
        sub = ax_map.text(0.5, -0.01, "", transform=ax_map.transAxes, ha="center", va="top", fontsize=7, wrap=True)
        artists.append((name, recs, im_map, view_ims, head, sub))
    if title or stride > 1:
        fig.suptitle((title or "") + (f" (every {stride} steps)" if stride > 1 else ""), fontsize=9)

    def update(i: int):
        out = []
        for name, recs, im_map, view_ims, head, sub in artists:
            t = min(i * stride, len(recs) - 1)
            r = recs[t]
            im_map.set_data(map_image(recs, t))
            for im, k in zip(view_ims, keys):
                im.set_data(r.views[k])
            done = " (ended)" if t == len(recs) - 1 and i * stride > t else ""
            head.set_text((f"{name}\n" if name else "") + r.caption() + done)
            sub.set_text(r.detail())
            out += [im_map, *view_ims, head, sub]
        return out

    update(0)
    anim = FuncAnimation(fig, update, frames=frames, interval=1000.0 / fps, blit=False)
    anim.frame_count, anim.stride = frames, stride  # FuncAnimation keeps neither
    return anim


def animation_html(anim, embed_limit_mb: float = 40.0):
    """The animation as inline HTML for a notebook (`to_jshtml`: play, step and loop buttons, no
    ffmpeg), its figure closed so that no still copy is shown as well."""
    import matplotlib
    import matplotlib.pyplot as plt
    from IPython.display import HTML

    with matplotlib.rc_context({"animation.embed_limit": embed_limit_mb}):
        html = anim.to_jshtml(default_mode="once")
    plt.close(anim._fig)
    return HTML(html)


def save_animation(anim, path, fps: float | None = None):
    """Save the animation as a GIF (Pillow, which matplotlib needs anyway): written to a temporary
    file first, so a failed save leaves nothing half-written. Returns the path.

    An animation of `animate_episode` is drawn once per frame straight into Pillow (matplotlib's
    own writer draws every frame twice); any other animation goes through `PillowWriter`."""
    from pathlib import Path

    from matplotlib.animation import PillowWriter
    from PIL import Image

    path = Path(path)
    if path.suffix.lower() != ".gif":
        raise ValueError(f"save_animation writes GIF files; got {path.name!r} (name it .gif)")
    path.parent.mkdir(parents=True, exist_ok=True)
    fps = fps if fps is not None else 1000.0 / anim._interval
    tmp = path.with_name(path.stem + ".tmp.gif")
    try:
        count = getattr(anim, "frame_count", None)
        if count is None:
            anim.save(str(tmp), writer=PillowWriter(fps=fps))
        else:
            fig, frames = anim._fig, []
            for i in range(count):
                anim._func(i)
                fig.canvas.draw()
                frames.append(Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3]).quantize(
                    colors=255, method=Image.Quantize.MEDIANCUT))
            frames[0].save(tmp, save_all=True, append_images=frames[1:], duration=int(round(1000 / fps)), loop=0)
            anim._draw_was_started = True  # drawn: no "deleted without rendering" warning
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
    return path
