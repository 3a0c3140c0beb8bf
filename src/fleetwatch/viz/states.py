"""Where every drone is, and what it does, at any instant of a strategy's run.

Positions are not stored in a run folder: a drone flies the arc ``from_node → to_node``
at constant speed between ``t_start_s`` and ``t_end_s`` and waits (or charges) at its
node between arcs. :class:`DroneTracks` interpolates them, with battery and parcel; the
replay page's JavaScript uses the same rules (``tests/viz`` checks they agree).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from fleetwatch.runfolder.read import StrategyRun

__all__ = ["DroneStates", "DroneTracks", "state_at"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True)
class DroneStates:
    """Where every drone is at one instant, and what it is doing.

    Attributes
    ----------
    time_s
        The instant.
    drone
        Drone ids.
    xy
        ``(n, 2)`` positions in network metres.
    state
        ``pickup``, ``deliver``, ``charge`` (flying that leg), ``charging`` (at a
        station) or ``idle`` (waiting at a node).
    battery_pct
        Battery charge, linear between the values logged at arc ends.
    parcel
        Parcel carried or about to be carried (``-1`` if none).
    node
        Node the drone is at, or the node it flies towards.
    """

    time_s: float
    drone: IntArray
    xy: FloatArray
    state: npt.NDArray[np.str_]
    battery_pct: FloatArray
    parcel: IntArray
    node: IntArray


class DroneTracks:
    """Every drone's arcs and charges of one strategy, indexed for :meth:`state_at`.

    Build it once per strategy and query it at many instants (animation frames).

    Parameters
    ----------
    run
        The strategy's logs.
    """

    def __init__(self, run: StrategyRun) -> None:
        self.run = run
        self.drone_ids = run.drone_ids
        tr = run.trajectory
        start = {
            int(d): (int(n), float(b))
            for d, n, b in zip(
                run.drones["drone"], run.drones["start_node"], run.drones["start_battery_pct"], strict=True
            )
        }
        ev = run.events
        cons = run.consumption_pct_per_min
        out: dict[int, Any] = {}
        for d in self.drone_ids:
            d = int(d)
            rows = np.flatnonzero(tr["drone"] == d)
            rows = rows[np.argsort(tr["t_start_s"][rows], kind="stable")]
            ts = tr["t_start_s"][rows]
            te = tr["t_end_s"][rows]
            b1 = tr["battery_pct"][rows]
            b0 = np.minimum(b1 + cons * (te - ts) / 60.0, 100.0)
            mine = ev["drone"] == d
            cs = np.sort(ev["time_s"][mine & (ev["kind"] == "charge_start")])
            ce = np.sort(ev["time_s"][mine & (ev["kind"] == "charge_end")])
            node0, bat0 = start.get(d, (int(tr["from_node"][rows[0]]) if rows.size else -1, 100.0))
            out[d] = {
                "rows": rows,
                "ts": ts,
                "te": te,
                "b0": b0,
                "b1": b1,
                "cs": cs,
                "ce": ce,
                "node0": node0,
                "bat0": bat0,
            }
        self._index = out

    def state_at(self, t: float, xy: FloatArray) -> DroneStates:
        """Interpolate every drone's position, state, battery and parcel at time ``t``.

        Parameters
        ----------
        t
            Time in seconds from the start of the run.
        xy
            Node coordinates of the run's network (``RoadNetwork.xy``).

        Returns
        -------
        DroneStates
            One entry per drone, in ``run.drone_ids`` order.
        """
        tr = self.run.trajectory
        idx = self._index
        ids = self.drone_ids
        n = ids.shape[0]
        pos = np.zeros((n, 2))
        state = np.full(n, "idle", dtype="<U8")
        bat = np.zeros(n)
        parcel = np.full(n, -1, dtype=np.int64)
        node = np.full(n, -1, dtype=np.int64)
        for k, d in enumerate(ids):
            info = idx[int(d)]
            rows, ts, te = info["rows"], info["ts"], info["te"]
            i = int(np.searchsorted(ts, t, side="right")) - 1
            if i < 0:  # before its first arc: at the start node
                node[k] = info["node0"]
                pos[k] = xy[info["node0"]] if info["node0"] >= 0 else np.nan
                bat[k] = info["bat0"]
                if rows.size and tr["leg"][rows[0]] == "deliver":
                    parcel[k] = tr["parcel"][rows[0]]
                continue
            r = rows[i]
            a, b = int(tr["from_node"][r]), int(tr["to_node"][r])
            if t < te[i]:  # flying the arc
                dur = te[i] - ts[i]
                f = (t - ts[i]) / dur if dur > 0 else 1.0
                pos[k] = xy[a] + f * (xy[b] - xy[a])
                state[k] = tr["leg"][r]
                bat[k] = info["b0"][i] + f * (info["b1"][i] - info["b0"][i])
                parcel[k] = tr["parcel"][r]
                node[k] = b
                continue
            pos[k] = xy[b]
            node[k] = b
            bat[k] = info["b1"][i]
            nxt = i + 1 if i + 1 < rows.size else -1
            cs, ce = info["cs"], info["ce"]
            j = int(np.searchsorted(cs, t, side="right")) - 1
            if j >= 0 and cs[j] >= te[i] and (j >= ce.size or t < ce[j]):
                state[k] = "charging"
                # Charge linearly from the arrival charge to the next departure's.
                end = ce[j] if j < ce.size else np.inf
                target = info["b0"][nxt] if nxt >= 0 else 100.0
                if np.isfinite(end) and end > cs[j]:
                    g = min(max((t - cs[j]) / (end - cs[j]), 0.0), 1.0)
                    bat[k] = info["b1"][i] + g * (target - info["b1"][i])
            if nxt >= 0 and tr["leg"][rows[nxt]] == "deliver":
                parcel[k] = tr["parcel"][rows[nxt]]
        return DroneStates(float(t), ids.astype(np.int64), pos, state, bat, parcel, node)


def state_at(run: StrategyRun, t: float, xy: FloatArray) -> DroneStates:
    """Every drone's state at time ``t`` (one query; use :class:`DroneTracks` for many)."""
    return DroneTracks(run).state_at(t, xy)
