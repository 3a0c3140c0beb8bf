"""A snapshot of the fleet at one instant (paper Fig. 2)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch

from fleetwatch.runfolder.read import RunFolder, StrategyRun
from fleetwatch.runfolder.schema import LEGS
from fleetwatch.viz._draw import map_axes, network_collection, new_figure, origin
from fleetwatch.viz.palette import DESTINATION, HIGHLIGHT, LEG_COLORS, ORIGIN, STATION
from fleetwatch.viz.states import state_at

__all__ = ["current_leg_rows", "plot_snapshot"]


def current_leg_rows(sr: StrategyRun, drone: int, t: float) -> npt.NDArray[np.int64]:
    """Trajectory rows of the leg a drone flies at ``t`` (or the next one if it waits).

    A leg is a maximal run of consecutive arcs of the drone with the same ``leg`` and
    ``parcel``. Returns no rows once the drone has flown its last arc.
    """
    tr = sr.trajectory
    rows = np.flatnonzero(tr["drone"] == drone)  # sorted by time (load_run sorts)
    if rows.size == 0:
        return rows
    ends = tr["t_end_s"][rows]
    i = int(np.searchsorted(ends, t, side="right"))  # first arc not finished at t
    if i >= rows.size:
        return rows[:0]
    key = (tr["leg"][rows[i]], tr["parcel"][rows[i]])
    lo = i
    while lo > 0 and (tr["leg"][rows[lo - 1]], tr["parcel"][rows[lo - 1]]) == key:
        lo -= 1
    hi = i
    while hi + 1 < rows.size and (tr["leg"][rows[hi + 1]], tr["parcel"][rows[hi + 1]]) == key:
        hi += 1
    return rows[lo : hi + 1]


def plot_snapshot(run: RunFolder, strategy: str | None = None, t: float | None = None) -> Figure:
    """Draw the network and the fleet at time ``t``.

    Shown: road segments (grey); each drone's current leg coloured by its kind
    (delivering blue, to a pickup purple, to a charger orange); the drones, coloured
    by state, with their communication disks (radius ``planning.comm_range_m``),
    edged in vermillion when the drone merged within the last 30 s; origins (green
    triangles) of parcels released but not yet picked up; destinations (blue squares)
    of parcels released but not yet delivered; charging stations (black crosses).

    Parameters
    ----------
    run
        The run folder.
    strategy
        Strategy to show (default: ``decentralized`` if present).
    t
        Time in seconds (default: half the horizon).

    Returns
    -------
    matplotlib.figure.Figure
        One map axes.
    """
    sr = run.strategy(strategy)
    net = run.network
    t = 0.5 * sr.horizon_s if t is None else float(t)
    o = origin(net)
    xy = net.xy - o
    fig = new_figure(8.6, 6.0)
    ax = fig.add_subplot()
    ax.add_collection(network_collection(net, linewidths=0.5))
    states = state_at(sr, t, net.xy)
    pos = states.xy - o
    tr = sr.trajectory
    # Current legs, one collection per kind.
    by_leg: dict[str, list[npt.NDArray[np.float64]]] = {leg: [] for leg in LEGS}
    for d in states.drone:
        for r in current_leg_rows(sr, int(d), t):
            leg = str(tr["leg"][r])
            by_leg.setdefault(leg, []).append(xy[[tr["from_node"][r], tr["to_node"][r]]])
    for leg, segs in by_leg.items():
        if segs:
            ax.add_collection(
                LineCollection(
                    segs, colors=LEG_COLORS.get(leg, "#7F7F7F"), linewidths=2.2, zorder=3, gid=f"leg-{leg}"
                )
            )
    # Drones in a merge during the last 30 s are highlighted (members from the cluster
    # column: the simulator logs one merge row per cluster with drone -1).
    ev = sr.events
    recent = sr.cluster_events() & (ev["time_s"] <= t + 1e-6) & (ev["time_s"] > t - 30.0)
    merged = set(int(d) for d in ev["drone"][recent] if d >= 0)
    for cl in ev["cluster"][recent]:
        merged.update(int(m) for m in str(cl).split(";") if m.strip().lstrip("-").isdigit())
    R = run.comm_range_m
    disks = [Circle((float(x), float(y)), R) for x, y in pos]
    edge = [HIGHLIGHT if int(d) in merged else "#555555" for d in states.drone]
    pc = PatchCollection(
        disks,
        facecolors=(0.0, 0.45, 0.7, 0.06),
        edgecolors=edge,
        linewidths=[1.6 if int(d) in merged else 0.6 for d in states.drone],
        zorder=2,
    )
    pc.set_gid("comm-disks")
    ax.add_collection(pc)
    colors = [LEG_COLORS.get(str(s), LEG_COLORS["idle"]) for s in states.state]
    ax.scatter(
        pos[:, 0], pos[:, 1], s=46, c=colors, edgecolors="black", linewidths=0.8, zorder=6, gid="drones"
    )
    for d, (x, y) in zip(states.drone, pos, strict=True):
        ax.annotate(
            str(int(d)), (float(x), float(y)), xytext=(4, 4), textcoords="offset points", fontsize=7, zorder=7
        )
    # Parcels open at t.
    pr = sr.parcels
    if len(pr):
        released = pr["release_s"] <= t
        waiting = released & ~(pr["pickup_s"] <= t)
        undelivered = released & ~(pr["delivered_s"] <= t)
        og = xy[pr["origin"][waiting]]
        de = xy[pr["destination"][undelivered]]
        ax.scatter(
            og[:, 0],
            og[:, 1],
            marker="^",
            s=40,
            c=ORIGIN,
            edgecolors="black",
            linewidths=0.5,
            zorder=5,
            gid="origins",
        )
        ax.scatter(
            de[:, 0],
            de[:, 1],
            marker="s",
            s=34,
            c=DESTINATION,
            edgecolors="black",
            linewidths=0.5,
            zorder=5,
            gid="destinations",
        )
    if run.stations.size:
        st = xy[run.stations]
        ax.scatter(st[:, 0], st[:, 1], marker="P", s=70, c=STATION, zorder=5, gid="stations")
    map_axes(ax, net)
    handles = [
        Line2D([], [], color=LEG_COLORS["deliver"], lw=2.2, label="delivering"),
        Line2D([], [], color=LEG_COLORS["pickup"], lw=2.2, label="to pickup"),
        Line2D([], [], color=LEG_COLORS["charge"], lw=2.2, label="to charger"),
        Line2D([], [], ls="", marker="o", mfc="white", mec="black", label="drone"),
        Patch(facecolor=(0.0, 0.45, 0.7, 0.06), edgecolor="#555555", label=f"comm. range {R:.0f} m"),
        Line2D([], [], ls="", marker="^", mfc=ORIGIN, mec="black", label="parcel origin"),
        Line2D([], [], ls="", marker="s", mfc=DESTINATION, mec="black", label="parcel destination"),
        Line2D([], [], ls="", marker="P", color=STATION, label="charging station"),
    ]
    # Outside the map: a busy fleet fills every corner of it.
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, borderaxespad=0.0)
    ax.set_title(f"{sr.name}: fleet at t = {t:.0f} s ({t / 60:.1f} min)")
    return fig
