"""Drawing helpers shared by the figures and the animation (internal)."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from fleetwatch.network import RoadNetwork
from fleetwatch.viz.palette import NETWORK

__all__ = ["map_axes", "network_collection", "new_figure", "origin", "segment_lines"]


def new_figure(width_in: float = 6.4, height_in: float = 4.8) -> Figure:
    """A figure not registered with pyplot (no global state; Agg canvas on save)."""
    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    return fig


def origin(network: RoadNetwork) -> npt.NDArray[np.float64]:
    """Lower-left corner of the network: maps show metres from it (readable ticks)."""
    return np.asarray(network.xy.min(axis=0), dtype=np.float64)


def segment_lines(network: RoadNetwork) -> npt.NDArray[np.float64]:
    """``(n_segments, 2, 2)`` segment end points in map coordinates."""
    xy = network.xy - origin(network)
    return np.stack([xy[network.seg_u], xy[network.seg_v]], axis=1)


def network_collection(
    network: RoadNetwork,
    *,
    colors: Any = NETWORK,
    linewidths: Any = 0.6,
    zorder: float = 1.0,
    gid: str = "network",
) -> LineCollection:
    """The road segments as one :class:`LineCollection` (map coordinates)."""
    # colors=None leaves the colours to a colour map (set_array); explicit colours win over it.
    kw = {} if colors is None else {"colors": colors}
    lc = LineCollection(
        list(segment_lines(network)), linewidths=linewidths, zorder=zorder, capstyle="round", **kw
    )
    lc.set_gid(gid)
    return lc


def map_axes(ax: Axes, network: RoadNetwork) -> None:
    """Equal aspect, limits of the network with a margin, labelled axes in metres."""
    xy = network.xy - origin(network)
    span = np.ptp(xy, axis=0)
    pad = 0.03 * float(max(span.max(), 1.0))
    ax.set_xlim(float(xy[:, 0].min()) - pad, float(xy[:, 0].max()) + pad)
    ax.set_ylim(float(xy[:, 1].min()) - pad, float(xy[:, 1].max()) + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m from the south-west corner)")
    ax.set_ylabel("y (m)")
