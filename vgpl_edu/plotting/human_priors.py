"""Chapter 6, human priors: a VLN route and the attention over its instruction's words (section 6.1);
a demonstration precedence graph and the tabletop object localiser (section 6.2)."""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from .common import figure_and_axes
from .houses import plot_house


# ---------------------------------------------------------------- section 6.1: vision and language navigation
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
    fig, ax = figure_and_axes(ax, figsize)
    weights = np.asarray(weights)[:, :len(words)]
    im = ax.imshow(weights, aspect="auto", cmap="magma", vmin=0.0)
    ax.set_xticks(range(len(words)), words, rotation=70, fontsize=7)
    ax.set_yticks(range(len(weights)), steps if steps is not None else range(len(weights)), fontsize=7)
    ax.set_xlabel("instruction word $j$")
    ax.set_ylabel("step $t$")
    ax.set_title(title, fontsize=9)
    fig.colorbar(im, ax=ax, fraction=0.03, label=r"$\beta_{t,j}$")
    return fig, ax


# ---------------------------------------------------------------- section 6.2: tabletop demonstrations
def plot_precedence_graph(graph, ax=None, reduce: bool = True, figsize=(9, 6)):
    """Figure 6.4: a demonstration precedence graph, transitively reduced, in topological layers
    (left to right), edge width by how many demonstrations show it. Returns (fig, ax)."""
    import networkx as nx

    from ..graphs.precedence import layers

    shown = nx.transitive_reduction(graph) if reduce else graph.copy()
    if reduce:
        shown.add_edges_from((u, v, graph.edges[u, v]) for u, v in shown.edges)
    fig, ax = figure_and_axes(ax, figsize)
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
    from ..demos.perception import table_point

    fig, ax = figure_and_axes(ax, figsize)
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
