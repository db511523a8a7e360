"""Chapter 5, the Goals Relational Graph: in the goal grid world (section 5.4.1) the learned graph
and its matrices, a hierarchical episode and what HRL-GRG's high level sees; in the rooms and houses
(section 5.4.2) the object relations it learned against the true ones.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from .common import figure_and_axes, figure_and_panels, hide_ticks


# ---------------------------------------------------------------- section 5.4.1: the goal grid world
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

    fig, ax = figure_and_axes(ax, figsize)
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


def plot_grg_matrices(grg, axes=None, random_node: int | None = None, figsize=(12, 5.2)):
    """Heat maps of a GRG's edge weights W (Eq. 5.1) and its relations C = C(tau*_ij) (the
    max-product plans), row i = from g_i, column j = to g_j. Returns (fig, axes)."""
    fig, axes = figure_and_panels(axes, 1, 2, figsize, layout="constrained")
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
    import matplotlib.pyplot as plt

    from ..agents.hrl_grg import RANDOM
    from ..world.gridworld import GRID_SIZE, draw_grid_map

    fig, ax = figure_and_axes(ax, figsize)
    goal = episode["goal"]
    ax.imshow(draw_grid_map(grid, goal=goal), extent=(-0.5, GRID_SIZE - 0.5, GRID_SIZE - 0.5, -0.5))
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
    import torch

    from ..agents.hrl_grg import NUM_NODES, RANDOM, candidate_mask, high_view

    window = np.asarray(window, dtype=np.float32)[None]
    mask = candidate_mask(window)[0]
    weight = (agent.grg.relations()[:, goal].astype(np.float32) if agent.cfg.use_relation
              else np.ones(NUM_NODES, np.float32))
    candidates = np.flatnonzero(mask)
    q = None
    if agent.high is not None and agent.cfg.high_network == "candidate":
        onehot = np.zeros((1, NUM_NODES - 1), np.float32)
        onehot[0, goal] = 1.0
        with torch.inference_mode():
            q = agent.q_values(agent.high, torch.from_numpy(high_view(window)), torch.from_numpy(onehot),
                               torch.from_numpy(weight[None]), torch.from_numpy(mask[None])).numpy()[0]
    fig, axes = figure_and_panels(axes, 1, len(candidates) + 1, figsize or (2.2 * (len(candidates) + 1), 2.6),
                                  layout="constrained")
    axes = np.ravel(axes)
    axes[0].imshow(window[0, 0], cmap="Greys", vmin=0, vmax=1)
    axes[0].set_title("obstacles", fontsize=8)
    for ax, sg in zip(axes[1:], candidates):
        loc = np.ones((7, 7), np.float32) if sg == RANDOM else window[0, 2 + sg]
        ax.imshow(loc * weight[sg], cmap="viridis", vmin=0, vmax=1)
        name = "random" if sg == RANDOM else f"g{sg}"
        ax.set_title(f"{name}: C = {weight[sg]:.2f}" + ("" if q is None else f"\nQ = {q[sg]:.3f}"), fontsize=8)
    for ax in axes:
        hide_ticks(ax)
    return fig, axes


# ---------------------------------------------------------------- section 5.4.2: object search, rooms and houses
def _first_room() -> dict[str, str]:
    """Each catalog category's first room type (the room `room_layout` draws it in)."""
    from ..world.catalog import CATALOG

    return {c.name: c.rooms[0] for c in CATALOG}


def room_layout(names: Sequence[str]) -> dict[str, tuple[float, float]]:
    """Node positions for catalog categories, grouped by room: each room type (`ROOM_TYPES`
    order) a small circle on a large one, a category in the room it is listed under first."""
    from ..world.catalog import ROOM_TYPES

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

    fig, ax = figure_and_axes(ax, figsize)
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
