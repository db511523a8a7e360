"""What every chapter's figures share: new or given axes, panels without ticks, missing values, intervals.

pyplot is imported inside the functions: importing this module picks no backend.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def figure_and_axes(ax, figsize):
    """(fig, ax): a new figure of `figsize` with one axes when `ax` is None, else `ax` and its figure."""
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=figsize)
        return fig, ax
    return ax.figure, ax


def figure_and_panels(axes, nrows: int, ncols: int, figsize, **subplots):
    """(fig, axes): a new figure of (nrows, ncols) panels when `axes` is None (`subplots`: more
    keywords for `plt.subplots`, e.g. `layout="constrained"`), else `axes` as given and their figure."""
    import matplotlib.pyplot as plt

    if axes is None:
        return plt.subplots(nrows, ncols, figsize=figsize, **subplots)
    return np.asarray(axes).flat[0].figure, axes


def hide_ticks(ax) -> None:
    """No ticks on either axis (an image panel)."""
    ax.set_xticks([])
    ax.set_yticks([])


def nan_for_none(values: Sequence) -> np.ndarray:
    """A float array with NaN where a value is None (a point with nothing to show, e.g. no episode ended)."""
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def interval_bars(values: Sequence[float], intervals: Sequence[Sequence[float]]) -> np.ndarray:
    """(2, n) distances from each value down and up to its 95% interval (lo, hi), 0 where the
    interval does not reach past the value: matplotlib's `xerr` / `yerr`."""
    mean = np.asarray(values, dtype=float)
    ci = np.asarray(intervals, dtype=float).reshape(-1, 2)
    return np.stack([mean - ci[:, 0], ci[:, 1] - mean]).clip(0)
