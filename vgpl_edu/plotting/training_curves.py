"""Training curves, the figure every chapter draws: one line per method, a band over training runs."""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .common import figure_and_axes


def moving_average(y: np.ndarray, window: int) -> np.ndarray:
    """Moving average over `window` points (shorter at the start, so nothing is dropped)."""
    if window <= 1:
        return y
    c = np.cumsum(np.insert(y, 0, 0.0))
    n = np.arange(1, len(y) + 1)
    lo = np.maximum(n - window, 0)
    return (c[n] - c[lo]) / (n - lo)


def _xy_curve(value) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) of a curve given as y (x: 0, 1, ...) or as (x, y)."""
    if isinstance(value, tuple) and len(value) == 2 and np.ndim(value[0]) >= 1 and np.ndim(value[1]) >= 1:
        return np.asarray(value[0], dtype=float), np.asarray(value[1], dtype=float)
    y = np.asarray(value, dtype=float)
    return np.arange(y.shape[-1], dtype=float), y


def plot_training_curves(curves: Mapping[str, object], ax=None, smooth: int = 1, ylabel: str = "return",
                         xlabel: str = "episode", title: str | None = None, figsize=(6, 3.5)):
    """One line per `{name: y}` or `{name: (x, y)}`; y of shape (runs, steps) shows the mean
    over runs with a band from min to max. `smooth`: moving-average window (1 = raw)."""
    fig, ax = figure_and_axes(ax, figsize)
    for name, value in curves.items():
        x, y = _xy_curve(value)
        if y.ndim == 2:
            lo, hi = moving_average(y.min(0), smooth), moving_average(y.max(0), smooth)
            (line,) = ax.plot(x, moving_average(y.mean(0), smooth), label=f"{name} (mean of {len(y)})")
            ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.2, linewidth=0)
        else:
            ax.plot(x, moving_average(y, smooth), label=name)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(alpha=0.3)
    if curves:
        ax.legend(fontsize=8, frameon=False)
    return fig, ax


def plot_live_curves(curves, ax=None, smooth: int = 1, title: str | None = None, figsize=(7, 3.8)):
    """A `utils.learning_curves.LiveCurves` ("Watch it learn"): the agent's mean success over its seeds
    with a band from the lowest to the highest seed, Random's beside it the same way, and the first and
    last tenth of training shaded (what `LiveCurves.rises` compares). `smooth`: moving-average window."""
    n = len(curves.seeds)
    fig, ax = plot_training_curves(
        {f"{curves.method} (range over {n} seeds)": (curves.x, np.stack([curves.success[s] for s in curves.seeds])),
         f"Random (range over {n} seeds)": (curves.x, np.stack([curves.random[s] for s in curves.seeds]))},
        ax=ax, smooth=smooth, ylabel=curves.y_label, xlabel=curves.x_label, figsize=figsize,
        title=title or f"{curves.method}, trained now at `{curves.size}`")
    k = max(1, round(len(curves.x) * 0.1))
    for lo, hi in ((curves.x[0], curves.x[k - 1]), (curves.x[-k], curves.x[-1])):
        ax.axvspan(lo, hi, color="0.85", alpha=0.5, linewidth=0, zorder=0)
    ax.set_ylim(-0.03, 1.03)
    return fig, ax
