"""Bar charts of the Table I metrics across strategies."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from fleetwatch.runfolder.read import RunFolder
from fleetwatch.runfolder.schema import METRIC_LABELS, TABLE1_KEYS
from fleetwatch.viz._draw import new_figure
from fleetwatch.viz.palette import strategy_color

__all__ = ["TABLE_METRICS", "plot_summary"]

TABLE_METRICS: tuple[tuple[str, str], ...] = tuple((k, METRIC_LABELS[k]) for k in TABLE1_KEYS)
"""The six metrics of the paper's Table I: key and axis label."""


def _metric(metrics: dict[str, Any], key: str) -> float:
    v = metrics.get(key)
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else float("nan")


def _label(v: float) -> str:
    if not np.isfinite(v):
        return "n/a"
    if abs(v) < 5e-4:  # float noise around zero (e.g. the shortest strategy's delay)
        return "0"
    return f"{v:,.3g}" if abs(v) < 1000 else f"{v:,.0f}"


def plot_summary(run: RunFolder, strategies: Sequence[str] | None = None) -> Figure:
    """Draw one bar chart per Table I metric, one bar per strategy.

    Values come from each strategy's ``metrics.json`` and ``timing.json``; a metric a strategy lacks is
    drawn as a missing bar (labelled ``n/a``).

    Parameters
    ----------
    run
        The run folder.
    strategies
        Strategies to compare (default: all).

    Returns
    -------
    matplotlib.figure.Figure
        Six axes (2 × 3), each with one bar per strategy and the values written on them.
    """
    names = list(strategies) if strategies is not None else run.strategies
    fig = new_figure(9.6, 5.6)
    axes = fig.subplots(2, 3)
    colors = [strategy_color(n, k) for k, n in enumerate(names)]
    x = np.arange(len(names))
    for ax, (key, label) in zip(axes.ravel(), TABLE_METRICS, strict=True):
        vals = np.array([_metric(run.strategy(n).all_metrics, key) for n in names])
        bars = ax.bar(
            x, np.nan_to_num(vals), color=colors, edgecolor="black", linewidth=0.5, gid=f"bars-{key}"
        )
        fmt = [_label(v) for v in vals]
        ax.bar_label(bars, labels=fmt, fontsize=7, padding=2)
        ax.set_xticks(x, names, rotation=20, ha="right", fontsize=8)
        ax.set_ylabel(label, fontsize=9)
        ax.margins(y=0.18)
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle(
        f"Table I metrics — {run.params.fleet.n_drones} drones, {run.params.demand.n_parcels} parcels"
    )
    return fig
