"""Chapter 2, learning rewards from vision: Table 2.1's learning curves of the search policies."""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .common import figure_and_panels, nan_for_none


def plot_search_curves(result: Mapping, scenario: str, axes=None, figsize=(12, 3.6)):
    """Table 2.1's learning curves of one scenario: the training episodes' success rate (the mean
    over the training seeds, a band from the lowest to the highest seed) and average length of
    the successful ones, against environment steps, one line per trained method and the
    ablation (a `table2.1` result's `curve` fields)."""
    rows = [r for r in list(result["rows"]) + list(result.get("ablation", []))
            if r["scenario"] == scenario and "curve" in r]
    if not rows:
        raise ValueError(f"no training curves for scenario {scenario!r} in this result")
    fig, axes = figure_and_panels(axes, 1, 2, figsize, layout="constrained")
    for r in rows:
        c = r["curve"]
        x = np.asarray(c["steps"], dtype=float)
        style = "--" if r["method"].startswith("RF1-") else "-"
        (line,) = axes[0].plot(x, nan_for_none(c["SR"]), style, label=f"{r['method']} ({len(c['SR_seeds'])} seeds)")
        per_seed = np.array([nan_for_none(v) for v in c["SR_seeds"]])
        if len(per_seed) > 1 and np.isfinite(per_seed).any(axis=0).all():
            axes[0].fill_between(x, np.nanmin(per_seed, 0), np.nanmax(per_seed, 0), color=line.get_color(),
                                 alpha=0.15, linewidth=0)
        axes[1].plot(x, nan_for_none(c["AL"]), style, color=line.get_color(), label=r["method"])
    axes[0].set_ylabel("success rate of the training episodes")
    axes[1].set_ylabel("AL of the successful training episodes")
    axes[1].set_yscale("log")
    for ax in axes:
        ax.set_xlabel("environment steps")
        ax.grid(alpha=0.3)
        ax.set_title(f"{scenario}, budget {result.get('provenance', {}).get('budget', '?')}", fontsize=10)
    axes[0].legend(fontsize=8, frameon=False)
    return fig, axes
