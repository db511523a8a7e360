"""Chapter 7, optimality against generalizability (`reproduce tradeoff`): every chapter's agents on one plane."""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from .common import figure_and_axes, interval_bars


def plot_tradeoff(result: Mapping, ax=None, chapters: Sequence[str] | None = None, labels: bool = True,
                  figsize=(10, 7)):
    """Chapter 7 (`reproduce tradeoff`): each agent one point, optimality on its trained condition (x)
    against generalizability on the unseen one (y), with its 95% intervals over the training seeds on
    both axes, coloured and marked by chapter (the same colour whichever `chapters` are drawn) and
    labelled by agent. Returns (fig, ax)."""
    from ..utils.stats import interval_text

    words = {"SPL": "SPL", "trained_1x": "success within 1x the minimal steps", "SR": "SR", "SR_new": "SR"}
    fig, ax = figure_and_axes(ax, figsize)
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
    return interval_bars([r[key] for r in rows], [r.get(f"{key}_ci") or [r[key], r[key]] for r in rows])
