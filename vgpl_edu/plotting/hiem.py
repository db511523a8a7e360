"""Chapter 3, HIEM: an episode on the map, each stretch coloured by the option it ran under (Figure 3.3),
and who acts when (Figure 3.1's timeline)."""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..world.layout import House
from .common import figure_and_axes
from .houses import plot_house


def _segments(options: Sequence) -> list[tuple[int, int, object]]:
    """(start, end, option) runs of equal consecutive options: step t acted under options[t]."""
    runs, start = [], 0
    for t in range(1, len(options) + 1):
        if t == len(options) or options[t] != options[start]:
            runs.append((start, t, options[start]))
            start = t
    return runs


def _colours(labels: Sequence) -> dict:
    """A tab10 colour per distinct label, in the order the labels first appear."""
    import matplotlib.pyplot as plt

    palette = plt.get_cmap("tab10")
    return {name: palette(i % 10) for i, name in enumerate(dict.fromkeys(labels))}


def plot_option_trajectory(house: House, lattice, path: Sequence[int], options: Sequence | None = None,
                           ax=None, title: str | None = None, target: str | None = None, figsize=(5, 5)):
    """One episode on the map, each stretch coloured by the option it ran under (Figure 3.3).

    path: the pose ids visited (start included, len T + 1); options: the label of the option each
    of the T steps acted under (e.g. "approach sofa (proxy)"), or None for a flat policy (one colour).
    The target is outlined in red; the start is a circle, the end a cross."""
    fig, ax = plot_house(house, ax=ax, highlight=target, labels=True, room_names=False, legend=None, figsize=figsize)
    xy = lattice.xy[np.asarray(path)]
    labels = list(options) if options is not None else ["atomic actions"] * (len(path) - 1)
    if len(labels) != len(path) - 1:
        raise ValueError(f"options: one label per step ({len(path) - 1}); got {len(labels)}")
    colour = _colours(labels)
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
    from matplotlib.patches import Patch

    fig, ax = figure_and_axes(ax, figsize)
    if len(subgoals) != len(actors):
        raise ValueError(f"subgoals and actors: one entry per step; got {len(subgoals)} and {len(actors)}")
    sub_colour = _colours(subgoals)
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
