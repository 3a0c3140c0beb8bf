"""The spatiotemporal view (x, y, time) of one cluster of drones (paper Fig. 4)."""

from __future__ import annotations

import numpy as np
from matplotlib.artist import Artist
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from fleetwatch._errors import RunFolderError
from fleetwatch.runfolder.read import RunFolder, StrategyRun
from fleetwatch.viz._draw import new_figure, origin
from fleetwatch.viz.palette import HIGHLIGHT, NETWORK, OKABE_ITO

__all__ = ["choose_call", "plot_spacetime"]

_DRONE_COLORS = [
    OKABE_ITO[k]
    for k in ("blue", "orange", "bluish_green", "reddish_purple", "vermillion", "sky_blue", "black")
]


def choose_call(sr: StrategyRun) -> int:
    """Pick the most interesting planner call of a strategy for the 3D view.

    The call with the most drones ``k``, ties broken by the largest objective gain over
    the shortest paths (``objective − objective_shortest``), among the calls that
    logged plans. Merge calls are preferred to others of the same ``k``.

    Raises
    ------
    RunFolderError
        No planner call of the strategy logged plans.
    """
    pc = sr.planner_calls
    with_plans = set(int(c) for c in np.unique(sr.plans["call_id"]))
    best: tuple[int, int, float, int] | None = None
    for i in range(len(pc)):
        cid = int(pc["call_id"][i])
        if cid not in with_plans:
            continue
        gain = float(pc["objective"][i] - pc["objective_shortest"][i])
        key = (
            int(pc["k"][i]),
            int(pc["trigger"][i] == "merge"),
            gain if np.isfinite(gain) else -np.inf,
            -cid,
        )
        if best is None or key > best:
            best = key
    if best is None:
        raise RunFolderError(
            f"strategy {sr.name} logged no planner call with plans, so there is no cluster to "
            "draw; choose another strategy with --strategy"
        )
    return -best[3]


def plot_spacetime(
    run: RunFolder, strategy: str | None = None, call_id: int | None = None, *, before_s: float = 300.0
) -> Figure:
    """Draw the planned routes of one planner call in (x, y, time).

    For each drone of the call: its planned route from the call (solid), its shortest
    path from the same start (dashed), and the arcs it flew during ``before_s``
    seconds before the call (thin, faded). The replanning instant is a horizontal
    plane at the call's time; roads of the region are drawn on the floor.

    Parameters
    ----------
    run
        The run folder.
    strategy
        Strategy (default: ``decentralized`` if present).
    call_id
        Planner call to draw (default: :func:`choose_call`).
    before_s
        How much flown trajectory before the call to show (s).

    Returns
    -------
    matplotlib.figure.Figure
        One 3D axes.

    Raises
    ------
    RunFolderError
        The call does not exist or logged no plans.
    """
    sr = run.strategy(strategy)
    cid = choose_call(sr) if call_id is None else int(call_id)
    pc = sr.planner_calls
    hit = np.flatnonzero(pc["call_id"] == cid)
    plans = sr.plans.take(sr.plans["call_id"] == cid)
    if hit.size == 0 or len(plans) == 0:
        ids = np.unique(sr.plans["call_id"])
        span = f"{int(ids.min())}–{int(ids.max())}" if ids.size else "none"
        raise RunFolderError(
            f"strategy {sr.name} has no planner call {cid} with plans (calls with plans: {span}); "
            "give another --cluster or leave it out to pick one automatically"
        )
    row = int(hit[0])
    t_call = float(pc["time_s"][row])
    net = run.network
    xy = net.xy - origin(net)
    fig = new_figure(7.2, 6.4)
    ax = fig.add_subplot(projection="3d")
    members = [int(m) for m in str(pc["members"][row]).split(";") if m.strip().lstrip("-").isdigit()]
    drones = sorted(set(members) | {int(d) for d in np.unique(plans["drone"])})
    pts_all = []
    t_lo, t_hi = t_call, t_call
    tr = sr.trajectory
    for k, d in enumerate(drones):
        color = _DRONE_COLORS[k % len(_DRONE_COLORS)]
        for kind, ls, lw in (("planned", "-", 2.2), ("shortest", "--", 1.4)):
            m = (plans["drone"] == d) & (plans["kind"] == kind)
            order = np.argsort(plans["seq"][m], kind="stable")
            nodes = plans["node"][m][order]
            ts = plans["t_s"][m][order]
            if nodes.size == 0:
                continue
            p = xy[nodes]
            ax.plot(p[:, 0], p[:, 1], ts, ls=ls, lw=lw, color=color, gid=f"{kind}-{d}")
            pts_all.append(p)
            t_lo, t_hi = min(t_lo, float(ts.min())), max(t_hi, float(ts.max()))
        flown = (tr["drone"] == d) & (tr["t_end_s"] <= t_call + 1e-9) & (tr["t_end_s"] > t_call - before_s)
        if flown.any():
            rows = np.flatnonzero(flown)
            segs = [
                [(*xy[tr["from_node"][r]], tr["t_start_s"][r]), (*xy[tr["to_node"][r]], tr["t_end_s"][r])]
                for r in rows
            ]
            lc = Line3DCollection(segs, colors=color, linewidths=1.0, alpha=0.45)
            lc.set_gid(f"flown-{d}")
            ax.add_collection3d(lc)
            pts_all.append(xy[tr["from_node"][rows]])
            t_lo = min(t_lo, float(tr["t_start_s"][rows].min()))
    pts = np.concatenate(pts_all)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.1 * float(max(np.ptp(pts, axis=0).max(), 100.0))
    lo, hi = lo - pad, hi + pad
    # Roads of the region on the floor, for orientation.
    a, b = xy[net.seg_u], xy[net.seg_v]
    inside = np.all((a >= lo) & (a <= hi) & (b >= lo) & (b <= hi), axis=1)
    floor = [[(*a[s], t_lo), (*b[s], t_lo)] for s in np.flatnonzero(inside)]
    if floor:
        roads = Line3DCollection(floor, colors=NETWORK, linewidths=0.6)
        roads.set_gid("floor-roads")
        ax.add_collection3d(roads)
    gx, gy = np.meshgrid([lo[0], hi[0]], [lo[1], hi[1]])
    plane = ax.plot_surface(gx, gy, np.full_like(gx, t_call), color=HIGHLIGHT, alpha=0.22, shade=False)
    plane.set_gid("replan-plane")
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(t_lo, t_hi)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("time (s)")
    handles: list[Artist] = [
        Line2D([], [], color=_DRONE_COLORS[k % len(_DRONE_COLORS)], lw=2.2, label=f"drone {d}")
        for k, d in enumerate(drones)
    ]
    handles += [
        Line2D([], [], color="black", lw=2.2, label="planned route"),
        Line2D([], [], color="black", lw=1.4, ls="--", label="shortest path"),
        Line2D([], [], color="black", lw=1.0, alpha=0.45, label=f"flown ({before_s:.0f} s before)"),
        Patch(facecolor=HIGHLIGHT, alpha=0.3, label=f"replanning at t = {t_call:.0f} s"),
    ]
    ax.legend(handles=handles, loc="upper left", fontsize=7)
    trig = str(pc["trigger"][row])
    ax.set_title(f"{sr.name}: planner call {cid} ({trig}, k = {int(pc['k'][row])}) at t = {t_call:.0f} s")
    ax.view_init(elev=22, azim=-60)
    return fig
