"""The agent-based fleet simulation (paper III-C, IV-A; Algorithm 1).

Time model (``docs/simulation.md``): **exact motion** plus a **communication tick**.
Every drone flies a node route at constant speed, so the arrival time at each node is
exact; the simulation jumps from one event to the next (an arc end, an order release,
the end of a charge, a communication tick every ``simulation.comm_tick_s`` ≤ 1 s).
Events at the same instant are handled in this order: arc ends (scans, by drone
index), charge ends, completed legs (pickups plan, deliveries free the drone, station
arrivals start charging), order releases, dispatch, communication.

A drone scans the segment of each arc it finishes, on every leg, collecting
``min(β ω (t − T^last), R^max)`` with the true global ``T^last`` (then set to ``t``); its
own belief is updated the same way.
"""

from __future__ import annotations

import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from fleetwatch.information import InformationModel
from fleetwatch.information import information_for as build_information
from fleetwatch.network import RoadNetwork
from fleetwatch.params import Parameters
from fleetwatch.planner import PlannerOptions, PlanResult, shortest_routes
from fleetwatch.planner.instance import DroneTask, PlanningInstance
from fleetwatch.planner.validate import evaluate_routes
from fleetwatch.sim.clusters import components, groups, new_join_clusters
from fleetwatch.sim.demand import Orders, make_orders
from fleetwatch.sim.dispatch import assign
from fleetwatch.sim.fleet import FleetStart, charging_stations, initial_fleet
from fleetwatch.sim.parallel import ClusterPlanner
from fleetwatch.sim.strategies import (
    check_strategy,
    chunks,
    uses_comm,
)

__all__ = [
    "SimulationInvariantError",
    "StrategyResult",
    "build_information",
    "load_run_network",
    "simulate",
]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]

IDLE, PICKUP, DELIVER, TO_CHARGE, CHARGING = range(5)
_LEG = {PICKUP: "pickup", DELIVER: "deliver", TO_CHARGE: "charge"}
# Parcel states.
_UNRELEASED, _WAITING, _ASSIGNED, _PICKED, _DELIVERED = range(5)
# Tolerance (s) of the detour-budget check: the planner validator's own tolerance.
BUDGET_TOL_S = 1e-6


class SimulationInvariantError(RuntimeError):
    """An invariant of the simulation failed (a bug, not a user error)."""


@dataclass
class StrategyResult:
    """The outcome of one strategy's run.

    Attributes
    ----------
    strategy
        The strategy name.
    metrics
        Table I metrics and the extra figures (``docs/simulation.md``).
    tables
        Logs as column dictionaries: ``trajectory``, ``events``, ``planner_calls``,
        ``plans``, ``parcels``, ``drones`` (written to Parquet by
        :func:`fleetwatch.runfolder.write_strategy`).
    stations
        Charging-station nodes (internal indices).
    violations
        Invariant violations (empty in a correct run).
    """

    strategy: str
    metrics: dict[str, Any]
    tables: dict[str, dict[str, list[Any]]]
    stations: IntArray
    violations: list[str] = field(default_factory=list)


def load_run_network(spec: str) -> RoadNetwork:
    """Load the network of a run from its spec (:func:`fleetwatch.network.load_network`)."""
    from fleetwatch.network import load_network

    return load_network(spec)


def simulate(
    params: Parameters,
    strategy: str,
    *,
    network: RoadNetwork | None = None,
    info: InformationModel | None = None,
    planner: PlannerOptions | None = None,
    strict: bool = False,
    progress: bool = False,
) -> StrategyResult:
    """Simulate one strategy.

    The fleet start and the orders depend only on ``params`` (seed, network, fleet and
    demand sections), not on the strategy, so strategies run with the same seed are
    paired: same drones, same parcels.

    Parameters
    ----------
    params
        Run parameters.
    strategy
        ``shortest``, ``distributed``, ``decentralized`` or ``centralized``.
    network
        The road network (default: ``load_network(params.network)``).
    info
        The information model (default: built from ``params.information``).
    planner
        Planner options (default: from ``params.planner``).
    strict
        Raise :class:`SimulationInvariantError` at the first invariant violation
        (tests); otherwise violations are counted in ``metrics``.
    progress
        Show a tqdm progress bar (parcels delivered) on stderr.

    Returns
    -------
    StrategyResult
    """
    check_strategy(strategy)
    net = network if network is not None else load_run_network(params.network)
    inf = info if info is not None else build_information(net, params)
    opts = planner if planner is not None else params.planner
    # One generator per run; children for the fleet and the demand so that both are
    # identical across strategies for one seed.
    root = np.random.default_rng(params.seed)
    fleet_rng, demand_rng = root.spawn(2)
    fleet = initial_fleet(net, params.fleet, fleet_rng)
    orders = make_orders(net, params.demand, demand_rng)
    stations = charging_stations(net, params.fleet)
    sim = _Sim(params, strategy, net, inf, fleet, orders, stations, opts, strict, progress)
    try:
        return sim.run()
    finally:
        sim.cluster_planner.close()


class _Sim:
    """State and event loop of one strategy's run."""

    def __init__(
        self,
        params: Parameters,
        strategy: str,
        network: RoadNetwork,
        info: InformationModel,
        fleet: FleetStart,
        orders: Orders,
        stations: IntArray,
        opts: PlannerOptions,
        strict: bool,
        progress: bool,
    ) -> None:
        self.p = params
        self.strategy = strategy
        self.net = network
        self.info = info
        self.sp = network.shortest_paths
        self.opts = opts
        self.strict = strict
        self.progress = progress
        self.fleet = fleet
        self.orders = orders
        self.stations = stations
        self.speed = params.fleet.speed_mps
        self.alpha = params.planning.detour_alpha
        self.pct_per_s = params.fleet.consumption_pct_per_min / 60.0
        self.pct_per_m = self.pct_per_s / self.speed
        self.margin = params.simulation.reserve_margin_pct
        self.chunk = params.simulation.chunk_size
        self.cluster_planner = ClusterPlanner(
            network, info, opts, self.speed, params.simulation.planner_workers, seed=params.seed
        )

        n = params.fleet.n_drones
        self.n = n
        self.node = fleet.start_node.copy()
        self.state = np.full(n, IDLE, dtype=np.int64)
        self.route: list[IntArray] = [np.array([v], dtype=np.int64) for v in self.node]
        self.arcs: list[IntArray] = [np.empty(0, dtype=np.int64) for _ in range(n)]
        self.times: list[FloatArray] = [np.zeros(1) for _ in range(n)]
        self.pos = np.zeros(n, dtype=np.int64)
        self.battery = fleet.start_battery_pct.astype(np.float64).copy()
        self.parcel = np.full(n, -1, dtype=np.int64)
        self.next_t = np.full(n, np.inf)

        n_seg = network.n_segments
        self.true_last = np.zeros(n_seg)
        self.belief = np.zeros((n, n_seg))

        P = orders.n
        self.P = P
        self.p_state = np.full(P, _UNRELEASED, dtype=np.int64)
        self.p_drone = np.full(P, -1, dtype=np.int64)
        self.p_pickup = np.full(P, np.nan)
        self.p_delivered = np.full(P, np.nan)
        self.short_m = np.array(
            [self.sp.dist_m(int(o), int(d)) for o, d in zip(orders.origin, orders.destination, strict=True)]
        )
        st_rows = self.sp.rows_m(stations)
        self.station_dist_m = st_rows.min(axis=0)
        self.station_of = stations[np.argmin(st_rows, axis=0)]
        self.need_after_pickup = (
            self.pct_per_m * ((1.0 + self.alpha) * self.short_m + self.station_dist_m[orders.destination])
            + self.margin
        )

        self.t = 0.0
        self.total_gain = 0.0
        self.min_battery = float(self.battery.min()) if n else 100.0
        self.largest_cluster = 1
        self.budget_overruns = 0
        self.n_delivered = 0
        self.fallbacks: Counter[str] = Counter()
        self.cpu: list[float] = []
        self.violations: list[str] = []
        self.prev_labels = np.arange(n, dtype=np.int64)

        self.traj: dict[str, list[Any]] = {
            k: []
            for k in (
                "drone",
                "t_start_s",
                "t_end_s",
                "from_node",
                "to_node",
                "segment",
                "leg",
                "battery_pct",
                "parcel",
                "info_gain",
            )
        }
        self.events: dict[str, list[Any]] = {
            k: [] for k in ("time_s", "drone", "kind", "parcel", "node", "cluster")
        }
        self.calls: dict[str, list[Any]] = {
            k: []
            for k in (
                "call_id",
                "time_s",
                "trigger",
                "members",
                "k",
                "planner",
                "status",
                "objective",
                "objective_shortest",
                "gap",
                "cpu_s",
                "wall_s",
                "fallback_reason",
            )
        }
        self.plans: dict[str, list[Any]] = {k: [] for k in ("call_id", "drone", "kind", "seq", "node", "t_s")}

    # ------------------------------------------------------------------ checks
    def _violation(self, what: str) -> None:
        if self.strict:
            raise SimulationInvariantError(f"{self.strategy} t={self.t:.3f}: {what}")
        self.violations.append(what)

    # ------------------------------------------------------------------ logs
    def _event(self, kind: str, drone: int = -1, parcel: int = -1, node: int = -1, cluster: str = "") -> None:
        e = self.events
        e["time_s"].append(self.t)
        e["drone"].append(int(drone))
        e["kind"].append(kind)
        e["parcel"].append(int(parcel))
        e["node"].append(int(node))
        e["cluster"].append(cluster)

    # ------------------------------------------------------------------ routes
    def _set_route(self, k: int, j: int, new_route: IntArray) -> None:
        """Replace drone ``k``'s route after its ``j``-th node by ``new_route`` (from it)."""
        route, times = self.route[k], self.times[k]
        new = np.asarray(new_route, dtype=np.int64)
        if new.shape[0] == 0 or new[0] != route[j]:
            self._violation(f"drone {k}: new route does not start at node {int(route[j])}")
            return
        arcs = self.net.arcs_between(new[:-1], new[1:]) if new.shape[0] > 1 else np.empty(0, np.int64)
        if np.any(arcs < 0):
            self._violation(f"drone {k}: route uses a missing arc")
            return
        dt = np.cumsum(self.net.arc_length_m[arcs]) / self.speed
        self.route[k] = np.concatenate([route[: j + 1], new[1:]])
        self.times[k] = np.concatenate([times[: j + 1], times[j] + dt])
        self.arcs[k] = np.concatenate([self.arcs[k][:j], arcs])
        pos = int(self.pos[k])
        self.next_t[k] = self.times[k][pos + 1] if pos + 1 < self.route[k].shape[0] else np.inf

    def _start_leg(self, k: int, state: int, target: int) -> bool:
        """Start a shortest-path leg from the drone's node; False if already there."""
        node = int(self.node[k])
        self.route[k] = np.array([node], dtype=np.int64)
        self.times[k] = np.array([self.t])
        self.arcs[k] = np.empty(0, dtype=np.int64)
        self.pos[k] = 0
        self.state[k] = state
        self.next_t[k] = np.inf
        if node == target:
            return False
        self._set_route(k, 0, self.sp.path(node, target))
        return True

    def _position(self, k: int, t: float) -> FloatArray:
        pos = int(self.pos[k])
        r = self.route[k]
        if self.state[k] in _LEG and pos + 1 < r.shape[0]:
            t0, t1 = self.times[k][pos], self.times[k][pos + 1]
            if t > t0:
                f = min(1.0, (t - t0) / (t1 - t0))
                a, b = self.net.xy[r[pos]], self.net.xy[r[pos + 1]]
                return np.asarray(a + f * (b - a), dtype=np.float64)
        return np.asarray(self.net.xy[self.node[k]], dtype=np.float64)

    # ------------------------------------------------------------------ motion
    def _arrive(self, k: int) -> bool:
        """Finish drone ``k``'s current arc at ``self.t``; True when its leg is done."""
        pos = int(self.pos[k]) + 1
        self.pos[k] = pos
        arc = int(self.arcs[k][pos - 1])
        seg = arc // 2
        t0, t1 = float(self.times[k][pos - 1]), float(self.times[k][pos])
        self.battery[k] -= (t1 - t0) * self.pct_per_s
        gain = float(min(self.info.rate[seg] * max(t1 - self.true_last[seg], 0.0), self.info.r_max[seg]))
        self.true_last[seg] = t1
        self.belief[k, seg] = max(self.belief[k, seg], t1)
        self.total_gain += gain
        b = float(self.battery[k])
        self.min_battery = min(self.min_battery, b)
        if b < -1e-9:
            self._violation(f"drone {k}: battery {b:.4f} % below 0")
        tr = self.traj
        tr["drone"].append(k)
        tr["t_start_s"].append(t0)
        tr["t_end_s"].append(t1)
        tr["from_node"].append(int(self.route[k][pos - 1]))
        tr["to_node"].append(int(self.route[k][pos]))
        tr["segment"].append(seg)
        tr["leg"].append(_LEG[int(self.state[k])])
        tr["battery_pct"].append(b)
        # The assigned parcel on pickup and delivery legs, -1 on the way to a charger.
        tr["parcel"].append(int(self.parcel[k]))
        tr["info_gain"].append(gain)
        self.node[k] = int(self.route[k][pos])
        if pos + 1 < self.route[k].shape[0]:
            self.next_t[k] = self.times[k][pos + 1]
            return False
        self.next_t[k] = np.inf
        return True

    # ------------------------------------------------------------------ planning
    def _plan_origin(self, k: int) -> tuple[int, int, float, float]:
        """``(j, O'_k, Δt_k, battery at O'_k)``: the end of the drone's current arc."""
        pos = int(self.pos[k])
        times = self.times[k]
        if pos + 1 >= self.route[k].shape[0] or times[pos] >= self.t:
            # At a node and not yet moving along the next arc: plan from here.
            return pos, int(self.route[k][pos]), 0.0, float(self.battery[k])
        j = pos + 1
        dt = float(times[j] - self.t)
        b = float(self.battery[k] - (times[j] - times[pos]) * self.pct_per_s)
        return j, int(self.route[k][j]), dt, b

    def _task(self, k: int) -> tuple[int, DroneTask] | None:
        p = int(self.parcel[k])
        dest = int(self.orders.destination[p])
        j, origin, dt, b = self._plan_origin(k)
        if origin == dest:
            return None
        detour = (1.0 + self.alpha) * self.short_m[p] / self.speed - (self.t + dt - self.p_pickup[p])
        battery = (b - self.pct_per_m * self.station_dist_m[dest] - self.margin) / self.pct_per_s
        budget = float(min(detour, battery))
        return j, DroneTask(drone_id=k, origin=origin, destination=dest, offset_s=dt, budget_s=budget)

    def _plan_clusters(self, clusters: list[tuple[list[int], FloatArray]]) -> list[list[_Chunk]]:
        """Plan each cluster's delivering members jointly, in chunks (later chunks see
        earlier chunks' visits).

        Pure with respect to the simulation state (reads it, changes nothing): the
        clusters triggered at one instant — disjoint drones, their own beliefs — are
        planned independently (in parallel with ``simulation.planner_workers`` > 1) and
        applied afterwards in cluster order, with results identical to a serial run.
        """
        chunked = [
            (chunks([(k, jt) for k in members if (jt := self._task(k)) is not None], self.chunk), belief)
            for members, belief in clusters
        ]
        jobs = [([[task for _, (_, task) in ch] for ch in cks], belief) for cks, belief in chunked]
        planned = self.cluster_planner.plan_many(self.t, jobs)
        return [
            [
                _Chunk([k for k, _ in ch], [j for _, (j, _) in ch], inst, res)
                for ch, (inst, res) in zip(cks, pl, strict=True)
            ]
            for (cks, _), pl in zip(chunked, planned, strict=True)
        ]

    def _apply(self, planned: list[_Chunk], trigger: str) -> None:
        """Log the planner calls of one cluster and fly the new routes."""
        for ch in planned:
            inst, res = ch.instance, ch.result
            base = shortest_routes(inst)
            call_id = len(self.calls["call_id"])
            c = self.calls
            c["call_id"].append(call_id)
            c["time_s"].append(self.t)
            c["trigger"].append(trigger)
            c["members"].append(";".join(str(k) for k in ch.drones))
            c["k"].append(len(ch.drones))
            c["planner"].append(res.planner)
            c["status"].append(res.status)
            c["objective"].append(float(res.objective))
            c["objective_shortest"].append(float(evaluate_routes(inst, base)))
            c["gap"].append(float(res.gap) if res.gap is not None else float("nan"))
            c["cpu_s"].append(float(res.cpu_s))
            c["wall_s"].append(float(res.wall_s))
            c["fallback_reason"].append(res.fallback_reason or "")
            self.cpu.append(float(res.cpu_s))
            if res.fallback_reason:
                self.fallbacks[_reason_key(res.fallback_reason)] += 1
            for k, j, task, route, short in zip(
                ch.drones, ch.starts, inst.drones, res.routes, base, strict=True
            ):
                for kind, r in (("planned", route), ("shortest", short)):
                    r = np.asarray(r, dtype=np.int64)
                    arcs = self.net.arcs_between(r[:-1], r[1:]) if r.shape[0] > 1 else r[:0]
                    t_s = (
                        self.t
                        + task.offset_s
                        + np.concatenate([[0.0], np.cumsum(self.net.arc_length_m[arcs]) / self.speed])
                    )
                    pl = self.plans
                    pl["call_id"].extend([call_id] * r.shape[0])
                    pl["drone"].extend([k] * r.shape[0])
                    pl["kind"].extend([kind] * r.shape[0])
                    pl["seq"].extend(range(r.shape[0]))
                    pl["node"].extend(int(v) for v in r)
                    pl["t_s"].extend(float(tv) for tv in t_s)
                self._set_route(k, j, np.asarray(route, dtype=np.int64))

    def _replan(self, members: list[int], belief: FloatArray, trigger: str) -> None:
        self._apply(self._plan_clusters([(members, belief)])[0], trigger)

    # ------------------------------------------------------------------ legs
    def _pickup(self, k: int) -> None:
        p = int(self.parcel[k])
        if self.p_state[p] != _ASSIGNED:
            self._violation(f"parcel {p} picked up twice or unassigned")
        self.p_state[p] = _PICKED
        self.p_pickup[p] = self.t
        dest = int(self.orders.destination[p])
        self._event("pickup", k, p, int(self.node[k]))
        self._start_leg(k, DELIVER, int(self.node[k]))  # route [origin], not moving yet
        if self.strategy == "shortest":
            self._set_route(k, 0, self.sp.path(int(self.node[k]), dest))
        elif self.strategy in ("distributed", "decentralized"):
            self._event("replan", k, p, int(self.node[k]), str(k))
            self._replan([k], self.belief[k], "pickup")
        else:  # centralized: the whole delivering fleet, the new pickup first
            others = [int(i) for i in np.flatnonzero(self.state == DELIVER) if i != k]
            members = [k, *others]
            self._event("replan", k, p, int(self.node[k]), ";".join(map(str, members)))
            self.largest_cluster = max(self.largest_cluster, len(members))
            self._replan(members, self.true_last, "centralized")

    def _deliver(self, k: int) -> None:
        p = int(self.parcel[k])
        if self.p_state[p] != _PICKED:
            self._violation(f"parcel {p} delivered twice or never picked up")
        self.p_state[p] = _DELIVERED
        self.p_delivered[p] = self.t
        flown = self.t - self.p_pickup[p]
        if flown > (1.0 + self.alpha) * self.short_m[p] / self.speed + BUDGET_TOL_S:
            self.budget_overruns += 1
            self._violation(f"parcel {p}: delivery took {flown:.3f} s, over its detour budget")
        self._event("delivery", k, p, int(self.node[k]))
        self.n_delivered += 1
        self.parcel[k] = -1
        self.state[k] = IDLE
        self.next_t[k] = np.inf

    def _start_charge(self, k: int) -> None:
        self.state[k] = CHARGING
        self._event("charge_start", k, -1, int(self.node[k]))
        minutes = max(0.0, 100.0 - float(self.battery[k])) / self.p.fleet.charging_pct_per_min
        self.next_t[k] = self.t + 60.0 * minutes

    def _dispatch(self) -> None:
        idle = np.flatnonzero(self.state == IDLE)
        waiting = np.flatnonzero(self.p_state == _WAITING)
        if idle.size == 0 or waiting.size == 0:
            return
        dist = self.sp.rows_m(self.node[idle])[:, self.orders.origin[waiting]]
        dec = assign(
            idle,
            self.node[idle],
            self.battery[idle],
            waiting,
            self.orders.origin[waiting],
            self.need_after_pickup[waiting],
            dist,
            self.pct_per_m,
            rule=self.p.simulation.dispatch,
        )
        for k, p in dec.assignments:
            self.p_state[p] = _ASSIGNED
            self.p_drone[p] = k
            self.parcel[k] = p
            if not self._start_leg(k, PICKUP, int(self.orders.origin[p])):
                self._pickup(k)
        for k in dec.to_charge:
            station = int(self.station_of[self.node[k]])
            if not self._start_leg(k, TO_CHARGE, station):
                self._start_charge(k)

    def _communicate(self) -> None:
        pos = np.vstack([self._position(k, self.t) for k in range(self.n)])
        labels = components(pos, self.p.planning.comm_range_m)
        # Members keep syncing while in range (free: only a belief exchange).
        for members in groups(labels):
            self.belief[members] = self.belief[members].max(axis=0)
        jobs: list[tuple[list[int], list[int]]] = []
        for members in new_join_clusters(labels, self.prev_labels):
            ids = [int(i) for i in members]
            self._event("merge", -1, -1, -1, ";".join(map(str, ids)))
            self.largest_cluster = max(self.largest_cluster, len(ids))
            jobs.append((ids, [k for k in ids if self.state[k] == DELIVER]))
        # Plan every triggered cluster first, then apply in cluster order: the clusters
        # are independent, so this is the serial order a parallel map must reproduce.
        planned = iter(self._plan_clusters([(dl, self.belief[ids[0]]) for ids, dl in jobs if dl]))
        for _, dl in jobs:
            if dl:
                self._event("replan", -1, -1, -1, ";".join(map(str, dl)))
                self._apply(next(planned), "merge")
        self.prev_labels = labels

    # ------------------------------------------------------------------ loop
    def run(self) -> StrategyResult:
        from tqdm import tqdm

        wall0 = time.perf_counter()
        release = self.orders.release_s
        next_order = 0
        tick = self.p.simulation.comm_tick_s
        n_tick = 0
        comm = uses_comm(self.strategy)
        cap = self.p.simulation.horizon_cap_s
        capped = False
        bar = tqdm(
            total=self.P,
            desc=f"{self.strategy:>13}",
            unit="parcel",
            file=sys.stderr,
            disable=not self.progress,
            leave=False,
        )
        while self.n_delivered < self.P:
            t_drone = float(self.next_t.min()) if self.n else np.inf
            t_order = float(release[next_order]) if next_order < self.P else np.inf
            t_tick = n_tick * tick if comm else np.inf
            t = min(t_drone, t_order, t_tick)
            if t > cap:
                capped = True
                self.t = cap
                break
            if not (np.isfinite(t_drone) or np.isfinite(t_order)):
                # Nobody flies or charges and no order is due: ticks cannot change that.
                self._violation(f"run stalled with {self.P - self.n_delivered} parcels undelivered")
                break
            if t < self.t:
                self._violation(f"time ran backwards from {self.t} to {t}")
            self.t = t
            done: list[int] = []
            for kk in np.flatnonzero(self.next_t <= t):
                k = int(kk)
                if self.state[k] == CHARGING:
                    self.battery[k] = 100.0
                    self.state[k] = IDLE
                    self.next_t[k] = np.inf
                    self._event("charge_end", k, -1, int(self.node[k]))
                elif self._arrive(k):
                    done.append(k)
            for k in done:
                s = int(self.state[k])
                if s == PICKUP:
                    self._pickup(k)
                elif s == DELIVER:
                    self._deliver(k)
                    bar.update(1)
                elif s == TO_CHARGE:
                    self._start_charge(k)
            while next_order < self.P and release[next_order] <= t:
                self.p_state[next_order] = _WAITING
                self._event("order", -1, next_order, int(self.orders.origin[next_order]))
                next_order += 1
            self._dispatch()
            if comm and t >= t_tick:
                self._communicate()
                n_tick += 1
        bar.close()
        t_end = self.t
        if not capped and np.any(self.p_state != _DELIVERED) and not self.violations:
            self._violation("run ended with parcels not delivered")
        return self._result(t_end, capped, time.perf_counter() - wall0)

    # ------------------------------------------------------------------ results
    def _result(self, t_end: float, capped: bool, wall_s: float) -> StrategyResult:
        delivered = self.p_state == _DELIVERED
        short_s = self.short_m / self.speed
        flown = self.p_delivered - self.p_pickup
        delay = np.where(delivered, 100.0 * (flown - short_s) / short_s, np.nan)
        horizon = max(t_end, 1e-9)
        metrics: dict[str, Any] = {
            "total_info_gain": float(self.total_gain),
            "coverage_pct": float(100.0 * np.mean(self.true_last > 0)),
            "aoi_pct": float(100.0 * np.mean((t_end - self.true_last) / horizon)),
            "delivery_delay_pct": float(np.mean(delay[delivered])) if delivered.any() else 0.0,
            "planner_calls": len(self.cpu),
            "cpu_s_per_call": float(np.mean(self.cpu)) if self.cpu else 0.0,
            "parcels_delivered": int(delivered.sum()),
            "horizon_s": float(t_end),
            "horizon_cap_hit": bool(capped),
            "fallbacks": dict(sorted(self.fallbacks.items())),
            "largest_cluster": int(self.largest_cluster),
            "min_battery_pct": float(self.min_battery),
            "wall_s": float(wall_s),
            "budget_overruns": int(self.budget_overruns),
            "invariant_violations": len(self.violations),
        }
        parcels = {
            "parcel": list(range(self.P)),
            "release_s": self.orders.release_s.tolist(),
            "origin": self.orders.origin.tolist(),
            "destination": self.orders.destination.tolist(),
            "drone": self.p_drone.tolist(),
            "pickup_s": self.p_pickup.tolist(),
            "delivered_s": self.p_delivered.tolist(),
            "shortest_s": short_s.tolist(),
            "flown_s": np.where(delivered, flown, np.nan).tolist(),
            "delay_pct": delay.tolist(),
        }
        drones = {
            "drone": list(range(self.n)),
            "start_node": self.fleet.start_node.tolist(),
            "start_battery_pct": self.fleet.start_battery_pct.tolist(),
        }
        tables = {
            "trajectory": self.traj,
            "events": self.events,
            "planner_calls": self.calls,
            "plans": self.plans,
            "parcels": parcels,
            "drones": drones,
        }
        return StrategyResult(self.strategy, metrics, tables, self.stations.copy(), self.violations)


@dataclass
class _Chunk:
    """One planner call of a cluster: its drones, where their new routes start, the
    instance and the result."""

    drones: list[int]
    starts: list[int]
    instance: PlanningInstance
    result: PlanResult


def _reason_key(reason: str) -> str:
    """Fallback reason without drone-specific details (for counting)."""
    return reason.split(":")[0].strip()
