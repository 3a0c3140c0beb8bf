"""The state of a run as arrays: the drones (positions, legs, batteries, beliefs) and
the parcels (status, times, detour budgets).

Every drone flies a node route at constant speed; its leg is the route, the exact
arrival time at each node and the arcs between them. Besides the ragged per-drone
legs, the arc each drone is on (or will fly next) is kept in flat arrays, so the
positions of the whole fleet at any instant are a few vectorised operations
(:meth:`FleetState.positions`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from fleetwatch.network import RoadNetwork
from fleetwatch.params import FleetParams, Parameters
from fleetwatch.sim.demand import Orders
from fleetwatch.sim.fleet import FleetStart, flight_pct, flight_pct_per_m

__all__ = [
    "ASSIGNED",
    "CHARGING",
    "DELIVER",
    "DELIVERED",
    "IDLE",
    "LEG_NAMES",
    "PICKED",
    "PICKUP",
    "REFUSED",
    "TO_CHARGE",
    "UNRELEASED",
    "WAITING",
    "FleetState",
    "ParcelState",
    "Stations",
]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]

# Drone modes; the three legs are the consecutive values PICKUP..TO_CHARGE.
IDLE, PICKUP, DELIVER, TO_CHARGE, CHARGING = range(5)
LEG_NAMES = {PICKUP: "pickup", DELIVER: "deliver", TO_CHARGE: "charge"}
"""The ``leg`` column of the trajectory log per flying mode."""
# Parcel states; REFUSED: released, but no drone could ever fly it (never waited for).
UNRELEASED, WAITING, ASSIGNED, PICKED, DELIVERED, REFUSED = range(6)


class Stations:
    """The charging stations and, per node, the nearest one and its distance."""

    def __init__(self, network: RoadNetwork, nodes: IntArray) -> None:
        rows = network.shortest_paths.rows_m(nodes)
        self.nodes = nodes
        self.dist_m: FloatArray = rows.min(axis=0)
        self.nearest: IntArray = nodes[np.argmin(rows, axis=0)]


class ParcelState:
    """The orders, their fixed budgets and their progress.

    ``budget_m = (1 + α)·d(O, D)`` and ``budget_s = budget_m / speed`` are the detour
    budget of each parcel (paper II-C), computed once here for the whole run.
    ``flyable`` marks the orders a drone on a full battery can fly
    (:func:`fleetwatch.sim.feasibility.order_energy`; default: all); the others are
    refused when released.
    """

    def __init__(
        self,
        network: RoadNetwork,
        orders: Orders,
        stations: Stations,
        params: Parameters,
        flyable: npt.NDArray[np.bool_] | None = None,
    ) -> None:
        sp = network.shortest_paths
        self.orders = orders
        self.n = orders.n
        self.short_m = np.array(
            [sp.dist_m(int(o), int(d)) for o, d in zip(orders.origin, orders.destination, strict=True)]
        )
        self.budget_m = (1.0 + params.planning.detour_alpha) * self.short_m
        self.budget_s = self.budget_m / params.fleet.speed_mps
        # Battery needed from the origin on: the whole budget, then the nearest station.
        self.need_after_pickup = (
            flight_pct_per_m(params.fleet) * (self.budget_m + stations.dist_m[orders.destination])
            + params.simulation.reserve_margin_pct
        )
        self.flyable = np.ones(self.n, dtype=bool) if flyable is None else np.asarray(flyable, dtype=bool)
        self.status = np.full(self.n, UNRELEASED, dtype=np.int64)
        self.drone = np.full(self.n, -1, dtype=np.int64)
        self.pickup_s = np.full(self.n, np.nan)
        self.delivered_s = np.full(self.n, np.nan)


class FleetState:
    """Drones as arrays (index = drone id) plus their legs and beliefs.

    Attributes
    ----------
    node, mode, battery, parcel, next_t
        Current (or last reached) node, mode (``IDLE`` … ``CHARGING``), charge (%),
        assigned parcel (−1: none), time of the drone's next event (arc end or charge
        end; ``inf``: none).
    route, times, arcs, pos
        The leg: nodes, arrival times, arcs, and the index of the last reached node.
    true_last, belief
        The true last-visit time per segment, and each drone's belief of it.

    Parameters
    ----------
    network, start
        The road network and the fleet's start.
    track_scans
        Remember the scans between belief syncs (for :meth:`sync_beliefs`).
    """

    def __init__(self, network: RoadNetwork, start: FleetStart, *, track_scans: bool = False) -> None:
        n = int(start.start_node.shape[0])
        self.network = network
        self.n = n
        self.node = start.start_node.copy()
        self.mode = np.full(n, IDLE, dtype=np.int64)
        self.battery = start.start_battery_pct.astype(np.float64).copy()
        self.parcel = np.full(n, -1, dtype=np.int64)
        self.next_t = np.full(n, np.inf)
        self.route: list[IntArray] = [np.array([v], dtype=np.int64) for v in self.node]
        self.times: list[FloatArray] = [np.zeros(1) for _ in range(n)]
        self.arcs: list[IntArray] = [np.empty(0, dtype=np.int64) for _ in range(n)]
        self.pos = np.zeros(n, dtype=np.int64)
        # The arc route[pos] → route[pos + 1] of each drone, flat for positions().
        self.has_arc = np.zeros(n, dtype=bool)
        self.arc_from = self.node.copy()
        self.arc_to = self.node.copy()
        self.arc_t0 = np.zeros(n)
        self.arc_t1 = np.zeros(n)
        self.true_last = np.zeros(network.n_segments)
        self.belief = np.zeros((n, network.n_segments))
        # (drone, segment) scans since the last belief sync, when beliefs are synced.
        self.track_scans = track_scans
        self.scans: list[tuple[int, int]] = []

    def _sync_arc(self, k: int) -> None:
        pos = int(self.pos[k])
        route = self.route[k]
        if pos + 1 < route.shape[0]:
            self.has_arc[k] = True
            self.arc_from[k], self.arc_to[k] = route[pos], route[pos + 1]
            self.arc_t0[k], self.arc_t1[k] = self.times[k][pos], self.times[k][pos + 1]
        else:
            self.has_arc[k] = False

    def set_route(self, k: int, j: int, new_route: IntArray, speed_mps: float) -> str | None:
        """Replace drone ``k``'s route after its ``j``-th node by ``new_route`` (from it).

        Returns
        -------
        str or None
            What is wrong with the route (nothing is changed then), or ``None``.
        """
        route, times = self.route[k], self.times[k]
        new = np.asarray(new_route, dtype=np.int64)
        if new.shape[0] == 0 or new[0] != route[j]:
            return f"drone {k}: new route does not start at node {int(route[j])}"
        net = self.network
        arcs = net.arcs_between(new[:-1], new[1:]) if new.shape[0] > 1 else np.empty(0, np.int64)
        if np.any(arcs < 0):
            return f"drone {k}: route uses a missing arc"
        dt = np.cumsum(net.arc_length_m[arcs]) / speed_mps
        self.route[k] = np.concatenate([route[: j + 1], new[1:]])
        self.times[k] = np.concatenate([times[: j + 1], times[j] + dt])
        self.arcs[k] = np.concatenate([self.arcs[k][:j], arcs])
        pos = int(self.pos[k])
        self.next_t[k] = self.times[k][pos + 1] if pos + 1 < self.route[k].shape[0] else np.inf
        self._sync_arc(k)
        return None

    def start_leg(self, k: int, mode: int, t: float) -> None:
        """Start a new leg of drone ``k`` at its node (route of one node, not moving)."""
        self.route[k] = np.array([int(self.node[k])], dtype=np.int64)
        self.times[k] = np.array([t])
        self.arcs[k] = np.empty(0, dtype=np.int64)
        self.pos[k] = 0
        self.mode[k] = mode
        self.next_t[k] = np.inf
        self.has_arc[k] = False

    def finish_arc(self, k: int) -> tuple[int, int, float, float]:
        """Move drone ``k`` to the end of its current arc.

        Returns
        -------
        tuple
            ``(from_node, arc, t_start, t_end)`` of the finished arc.
        """
        pos = int(self.pos[k]) + 1
        self.pos[k] = pos
        route, times = self.route[k], self.times[k]
        self.node[k] = int(route[pos])
        self.next_t[k] = times[pos + 1] if pos + 1 < route.shape[0] else np.inf
        self._sync_arc(k)
        return int(route[pos - 1]), int(self.arcs[k][pos - 1]), float(times[pos - 1]), float(times[pos])

    def plan_origin(self, k: int, t: float, fleet: FleetParams) -> tuple[int, int, float, float]:
        """``(j, O'_k, Δt_k, battery at O'_k)``: where drone ``k`` can start a new route.

        The end of its current arc (reached in ``Δt_k``), or its node if it is not
        moving along an arc at ``t``.
        """
        pos = int(self.pos[k])
        times = self.times[k]
        if pos + 1 >= self.route[k].shape[0] or times[pos] >= t:
            return pos, int(self.route[k][pos]), 0.0, float(self.battery[k])
        j = pos + 1
        battery = float(self.battery[k] - flight_pct(times[j] - times[pos], fleet))
        return j, int(self.route[k][j]), float(times[j] - t), battery

    def positions(self, t: float) -> FloatArray:
        """``(n, 2)`` positions at ``t``: linear along the arc being flown, else the node."""
        xy = self.network.xy
        flying = self.has_arc & (self.mode >= PICKUP) & (self.mode <= TO_CHARGE) & (t > self.arc_t0)
        t0, t1 = self.arc_t0, self.arc_t1
        with np.errstate(divide="ignore", invalid="ignore"):
            f = np.where(flying, np.minimum(1.0, (t - t0) / (t1 - t0)), 0.0)
        a, b = xy[self.arc_from], xy[self.arc_to]
        moving = a + f[:, None] * (b - a)
        return np.asarray(np.where(flying[:, None], moving, xy[self.node]), dtype=np.float64)

    def scan(self, k: int, seg: int, t: float) -> None:
        """Drone ``k`` scans segment ``seg`` at ``t``: the true state and its belief."""
        self.true_last[seg] = t
        self.belief[k, seg] = max(self.belief[k, seg], t)
        if self.track_scans:
            self.scans.append((k, seg))

    def sync_beliefs(self, clusters: Sequence[IntArray], joined: Sequence[bool]) -> None:
        """Every cluster adopts the element-wise max of its members' beliefs.

        A cluster that did not gain a member (``joined`` false) was in sync at the
        previous sync, and beliefs change only by scans since, so only the segments its
        members scanned can differ: only those columns are merged (same result as the
        full merge, at a fraction of the cost).
        """
        belief = self.belief
        scanned: dict[int, list[int]] = {}
        for k, seg in self.scans:
            scanned.setdefault(k, []).append(seg)
        self.scans = []
        for members, new in zip(clusters, joined, strict=True):
            if new:
                belief[members] = belief[members].max(axis=0)
                continue
            cols = [s for k in members.tolist() for s in scanned.get(k, ())]
            if cols:
                idx = np.ix_(members, np.unique(cols))
                belief[idx] = belief[idx].max(axis=0)
