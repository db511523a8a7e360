"""Chapter 4, the generalizable approach: the segmentation + depth network's predictions (Figure 4.5),
success within k x the minimal steps (Figure 4.6), and feature against physical distance (Figure 4.8)."""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..world.draw import colorize_semantic
from .common import figure_and_axes, figure_and_panels, hide_ticks, interval_bars, nan_for_none


def plot_segdepth_examples(rgb: np.ndarray, semantic: np.ndarray, depth: np.ndarray, pred_semantic: np.ndarray,
                           pred_depth: np.ndarray, axes=None, max_depth: float = 10.0):
    """Figure 4.5: per row one view: RGB, true and predicted segmentation, true and predicted depth.
    semantic / pred_semantic are the camera's label images (the true one shown with ceiling, floor and
    wall merged into background, as the network predicts them); depth in metres, each row on the
    scale of its true depth. Returns (fig, axes)."""
    n = len(rgb)
    fig, axes = figure_and_panels(axes, n, 5, (13, 2.1 * n), squeeze=False)
    titles = ("RGB", "segmentation (true)", "segmentation (predicted)", "depth (true, m)", "depth (predicted, m)")
    for i in range(n):
        # ceiling, floor and wall -> background
        true = np.where(np.asarray(semantic[i]) <= 2, 0, semantic[i]).astype(np.uint8)
        images = (rgb[i], colorize_semantic(true), colorize_semantic(pred_semantic[i]), depth[i], pred_depth[i])
        top = min(max_depth, max(float(np.max(depth[i])), 0.1))
        for j, (ax, img) in enumerate(zip(axes[i], images)):
            depth_panel = j >= 3
            ax.imshow(img, cmap="viridis" if depth_panel else None, vmin=0 if depth_panel else None,
                      vmax=top if depth_panel else None)
            hide_ticks(ax)
            if i == 0:
                ax.set_title(titles[j], fontsize=9)
    return fig, axes


def plot_success_bars(rows: Sequence[Mapping], setting: str, ax=None, names: Mapping[str, str] | None = None,
                      ks=(1, 3, 5), figsize=(11, 3.6)):
    """Figure 4.6: grouped bars of success within k x the minimal steps, trained and new, per method
    (rows of `table4.1` / `fig4.6`), with each bar's 95% interval over the training seeds."""
    fig, ax = figure_and_axes(ax, figsize)
    rows = [r for r in rows if r["setting"] == setting]
    groups = [(k, c) for k in ks for c in ("trained", "new")]
    width = 0.8 / len(rows)
    x = np.arange(len(groups))
    for i, r in enumerate(rows):
        values = [r.get(f"{c}_{k}x") or 0.0 for k, c in groups]
        cis = [r.get(f"{c}_{k}x_ci") or [v, v] for (k, c), v in zip(groups, values)]
        ax.bar(x + (i - (len(rows) - 1) / 2) * width, values, width, yerr=interval_bars(values, cis), capsize=2,
               label=(names or {}).get(r["method"], r["method"]))
    ax.set_xticks(x, [f"{k}x, {c}" for k, c in groups])
    ax.set(ylabel="success rate", ylim=(0, 1.05), title=f"setting {setting[1]}: success within k x the minimal steps")
    ax.legend(fontsize=7, ncol=3)
    return fig, ax


def plot_feature_distances(houses: Mapping[str, Mapping], ax=None, figsize=(7, 3.8)):
    """Figure 4.8: mean L1 feature distance against Manhattan distance (steps) for depth and pixel
    features, one thin line per house and the mean over houses in bold (`fig4.8`'s "houses")."""
    fig, ax = figure_and_axes(ax, figsize)
    for name, color in (("depth", "tab:blue"), ("pixel", "tab:orange")):
        curves = []
        for h in houses.values():
            y = nan_for_none(h[name])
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
