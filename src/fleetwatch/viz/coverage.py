"""Maps of coverage (visits per segment) and of age of information at the end."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.colors import BoundaryNorm, Normalize
from matplotlib.figure import Figure

from fleetwatch.runfolder.read import RunFolder
from fleetwatch.viz._draw import map_axes, network_collection, new_figure
from fleetwatch.viz.palette import AGE_CMAP, COVERAGE_CMAP, NETWORK

__all__ = ["age_at_end", "plot_aoi", "plot_coverage"]


def _grid(n: int) -> tuple[int, int]:
    cols = min(n, 2)
    return (n + cols - 1) // cols, cols


def _map_panels(run: RunFolder, strategies: Sequence[str] | None) -> tuple[Figure, np.ndarray, list[str]]:
    """A figure with one map axes per strategy (spare grid cells hidden)."""
    names = list(strategies) if strategies is not None else run.strategies
    rows, cols = _grid(len(names))
    fig = new_figure(5.2 * cols, 4.4 * rows)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    for ax in axes[len(names) :]:
        ax.set_visible(False)
    return fig, axes[: len(names)], names


def age_at_end(run: RunFolder, strategy: str) -> np.ndarray:
    """Age of information of every segment at the end of the run, in seconds.

    ``horizon − last visit``; a segment never visited has the age of the whole run
    (last-visit times start at 0, as in the information model).
    """
    sr = run.strategy(strategy)
    h = sr.horizon_s
    last = sr.last_visit(h, run.network.n_segments)
    return np.asarray(h - np.where(np.isfinite(last), last, 0.0), dtype=np.float64)


def plot_coverage(run: RunFolder, strategies: Sequence[str] | None = None) -> Figure:
    """One map per strategy: segments coloured by how often they were flown.

    Unvisited segments are light grey; visited ones take a colour per visit count
    (1, 2, 3–4, 5+). The panel title gives the share of segments visited.

    Returns
    -------
    matplotlib.figure.Figure
        One map axes per strategy and a shared colour bar.
    """
    fig, axes, names = _map_panels(run, strategies)
    net = run.network
    bounds = [0.5, 1.5, 2.5, 4.5, 6.5]  # 1, 2, 3–4, 5+ visits
    norm = BoundaryNorm(bounds, ncolors=256)
    mappable = None
    for ax, name in zip(axes, names, strict=True):
        counts = run.strategy(name).visit_counts(run.strategy(name).horizon_s, net.n_segments)
        ax.add_collection(network_collection(net, colors=NETWORK, linewidths=0.5, gid="unvisited"))
        seen = counts > 0
        lc = network_collection(net, colors=None, linewidths=1.6, zorder=2, gid="visited")
        lc.set_segments([s for s, v in zip(lc.get_segments(), seen, strict=True) if v])
        lc.set_array(np.minimum(counts[seen], 5).astype(float))
        lc.set_cmap(COVERAGE_CMAP)
        lc.set_norm(norm)
        ax.add_collection(lc)
        mappable = lc
        map_axes(ax, net)
        ax.set_title(f"{name}: coverage {100.0 * seen.mean():.1f} %")
    if mappable is not None:
        cb = fig.colorbar(mappable, ax=list(axes), shrink=0.8, ticks=[1, 2, 3.5, 5.5])
        cb.ax.set_yticklabels(["1", "2", "3–4", "5+"])
        cb.set_label("visits per segment (grey: never)")
    return fig


def plot_aoi(run: RunFolder, strategies: Sequence[str] | None = None) -> Figure:
    """One map per strategy: segments coloured by age of information at the end (min).

    All panels share one colour scale, from 0 to the longest horizon; the panel title
    gives the mean age.

    Returns
    -------
    matplotlib.figure.Figure
        One map axes per strategy and a shared colour bar.
    """
    fig, axes, names = _map_panels(run, strategies)
    net = run.network
    norm = Normalize(0.0, run.horizon_s / 60.0)
    mappable = None
    for ax, name in zip(axes, names, strict=True):
        age_min = age_at_end(run, name) / 60.0
        lc = network_collection(net, colors=None, linewidths=1.3, gid="age")
        lc.set_array(age_min)
        lc.set_cmap(AGE_CMAP + "_r")  # fresh = bright, stale = dark
        lc.set_norm(norm)
        ax.add_collection(lc)
        mappable = lc
        map_axes(ax, net)
        ax.set_title(f"{name}: mean age {age_min.mean():.1f} min")
    if mappable is not None:
        cb = fig.colorbar(mappable, ax=list(axes), shrink=0.8)
        cb.set_label("age of information at the end (min)")
    return fig
