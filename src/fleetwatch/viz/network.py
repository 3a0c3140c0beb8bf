"""Draw a road network with its segments coloured by β (uncertainty growth density).

The map follows the convention of every fleetwatch figure (:mod:`fleetwatch.viz._draw`,
``docs/figures.md``): metres from the network's south-west corner, equal aspect.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from fleetwatch._errors import ConfigError
from fleetwatch.network import RoadNetwork
from fleetwatch.viz._draw import map_axes, network_collection, new_figure

__all__ = ["FIGURE_SUFFIXES", "plot_network"]

FIGURE_SUFFIXES = (".png", ".pdf")
"""File types :func:`plot_network` writes (chosen by the output file's suffix)."""

BETA_LABEL = "β (information units per m per s)"


def plot_network(
    network: RoadNetwork,
    beta: npt.ArrayLike | None = None,
    *,
    out: str | Path | None = None,
    ax: Any = None,
    title: str | None = None,
) -> Any:
    """Draw ``network``'s segments as straight lines coloured by β, with a colour bar.

    Parameters
    ----------
    network
        The road network (coordinates in metres; the axes show metres from its
        south-west corner).
    beta
        β per segment (information units per metre per second); ``None`` draws the
        default uniform β (:data:`fleetwatch.information.DEFAULT_BETA`).
    out
        If given, save the figure there: ``.png`` (150 dpi) or ``.pdf``.
    ax
        A matplotlib Axes to draw into; default: a new figure (no pyplot state, so it
        works without a display).
    title
        Figure title; default: the network's name and size.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.

    Raises
    ------
    ConfigError
        ``out`` has another suffix than ``.png``/``.pdf``, or ``beta`` has the wrong length.
    """
    out_path = None if out is None else Path(out).expanduser()
    if out_path is not None and out_path.suffix.lower() not in FIGURE_SUFFIXES:
        raise ConfigError(
            f"cannot write a figure to {out_path}: use a .png or .pdf file name, e.g. --out network.png"
        )
    if beta is None:
        from fleetwatch.information import DEFAULT_BETA

        values = np.full(network.n_segments, DEFAULT_BETA)
    else:
        values = np.asarray(beta, dtype=np.float64).reshape(-1)
        if values.shape[0] != network.n_segments:
            raise ConfigError(
                f"β has {values.shape[0]} values but the network has {network.n_segments} segments"
            )

    if ax is None:
        fig = new_figure(8.0, 6.5)
        ax = fig.add_subplot()
    else:
        fig = ax.figure

    lo, hi = float(values.min()), float(values.max())
    if hi <= lo:  # uniform β: give the colour scale a visible width around the value
        pad = abs(lo) * 0.05 or 1e-6
        lo, hi = lo - pad, hi + pad
    lines = network_collection(network, colors=None, linewidths=1.2)
    lines.set_cmap("viridis")
    lines.set_array(values)
    lines.set_clim(lo, hi)
    ax.add_collection(lines)
    map_axes(ax, network)
    ax.set_title(
        title
        if title is not None
        else f"{network.name}: {network.n_nodes} nodes, {network.n_segments} segments"
    )
    fig.colorbar(lines, ax=ax, label=BETA_LABEL, shrink=0.8)
    if out_path is not None:
        out_path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out_path, dpi=150)
    return fig
