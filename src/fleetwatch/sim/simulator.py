"""The agent-based fleet simulation (paper III-C, IV-A; Algorithm 1): the event loop.

Time model (``docs/simulation.md``): **exact motion** plus a **communication tick**.
Every drone flies a node route at constant speed, so the arrival time at each node is
exact; the simulation jumps from one event to the next (an arc end, an order release,
the end of a charge, a communication tick every ``simulation.comm_tick_s`` ≤ 1 s).
Events at the same instant are handled in this order: arc ends (scans, by drone
index), charge ends, completed legs (pickups plan, deliveries free the drone, station
arrivals start charging), order releases, dispatch, communication.

A drone scans the segment of each arc it finishes, on every leg
(``simulation.scan_legs = "delivery"``: on delivery legs only), collecting
``min(β ω (t − T^last), R^max)`` with the true global ``T^last`` (then set to ``t``); its
own belief is updated the same way. Only drones carrying a parcel link into clusters
(``simulation.cluster_members``). An order no drone could ever fly is refused when
released; the run ends when every parcel is delivered or refused, or at once when it
stalls.

The state lives in :mod:`fleetwatch.sim.state`, the logs in
:mod:`fleetwatch.sim.recorder`, what a strategy decides in
:mod:`fleetwatch.sim.strategies`, the replans in :mod:`fleetwatch.sim.replan` and the
metrics from the recorded logs by :func:`fleetwatch.runfolder.metrics.metrics_from_logs`.
"""

from __future__ import annotations

import sys
import time

import numpy as np
import numpy.typing as npt

from fleetwatch.information import InformationModel, information_for
from fleetwatch.network import RoadNetwork, load_network
from fleetwatch.params import Parameters
from fleetwatch.planner import PlannerOptions
from fleetwatch.planner.validate import BUDGET_TOL_S
from fleetwatch.runfolder.metrics import metrics_from_logs
from fleetwatch.sim.clusters import clusters_and_joins, components, member_components
from fleetwatch.sim.demand import make_orders
from fleetwatch.sim.dispatch import DispatchDecision, assign, charge_for_waiting
from fleetwatch.sim.feasibility import check_run_feasible, parcel_energy
from fleetwatch.sim.fleet import FleetStart, charging_stations, flight_pct, flight_pct_per_m, initial_fleet
from fleetwatch.sim.parallel import ClusterPlanner
from fleetwatch.sim.recorder import Recorder
from fleetwatch.sim.replan import Replanner
from fleetwatch.sim.result import StrategyResult, parcel_outcomes
from fleetwatch.sim.state import (
    ASSIGNED,
    CHARGING,
    DELIVER,
    DELIVERED,
    IDLE,
    LEG_NAMES,
    PICKED,
    PICKUP,
    REFUSED,
    TO_CHARGE,
    WAITING,
    FleetState,
    ParcelState,
    Stations,
)
from fleetwatch.sim.strategies import Replan, Strategy, make_strategy

__all__ = [
    "SimulationInvariantError",
    "StrategyResult",
    "simulate",
]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]


class SimulationInvariantError(RuntimeError):
    """An invariant of the simulation failed (a bug, not a user error)."""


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
        A registered strategy name (:data:`fleetwatch.sim.strategies.STRATEGY_CLASSES`):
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
    strat = make_strategy(strategy, params.simulation)
    net = network if network is not None else load_network(params.network)
    inf = info if info is not None else information_for(net, params)
    opts = planner if planner is not None else params.planner
    # One generator per run; children for the fleet and the demand so that both are
    # identical across strategies for one seed.
    root = np.random.default_rng(params.seed)
    fleet_rng, demand_rng = root.spawn(2)
    fleet = initial_fleet(net, params.fleet, fleet_rng)
    orders = make_orders(net, params.demand, demand_rng)
    stations = Stations(net, charging_stations(net, params.fleet))
    parcel_state = ParcelState(net, orders, stations, params)
    energy = parcel_energy(parcel_state, stations, params)
    check_run_feasible(energy)
    parcel_state.flyable = energy.flyable
    cluster_planner = ClusterPlanner(
        net, inf, opts, params.fleet.speed_mps, params.simulation.planner_workers, seed=params.seed
    )
    try:
        sim = _Sim(params, strat, inf, fleet, parcel_state, stations, cluster_planner)
        sim.strict = strict
        return sim.run(progress)
    finally:
        cluster_planner.close()


class _Sim:
    """The event loop of one strategy's run."""

    def __init__(
        self,
        params: Parameters,
        strategy: Strategy,
        info: InformationModel,
        start: FleetStart,
        parcels: ParcelState,
        stations: Stations,
        planner: ClusterPlanner,
        *,
        strict: bool = False,
    ) -> None:
        self.params = params
        self.strategy = strategy
        self.info = info
        self.start = start
        self.fleet = FleetState(planner.network, start, track_scans=strategy.communicates)
        self.parcels = parcels
        self.stations = stations
        self.recorder = Recorder()
        self.replanner = Replanner(
            params, self.fleet, parcels, stations, self.recorder, planner, self._violation
        )
        self.strict = strict
        self.t = 0.0
        self.n_delivered = 0
        self.n_refused = 0
        self.violations: list[str] = []
        self.prev_labels = np.arange(self.fleet.n, dtype=np.int64)

    @property
    def network(self) -> RoadNetwork:
        """The run's road network."""
        return self.fleet.network

    def _violation(self, what: str) -> None:
        if self.strict:
            raise SimulationInvariantError(f"{self.strategy.name} t={self.t:.3f}: {what}")
        self.violations.append(what)

    def _event(self, kind: str, drone: int = -1, parcel: int = -1, node: int = -1, cluster: str = "") -> None:
        self.recorder.event(self.t, kind, drone, parcel, node, cluster)

    # Motion.
    def _fly(self, k: int, j: int, route: IntArray) -> None:
        problem = self.fleet.set_route(k, j, route, self.params.fleet.speed_mps)
        if problem is not None:
            self._violation(problem)

    def _start_leg(self, k: int, mode: int, target: int) -> bool:
        """Start a shortest-path leg from the drone's node; False if already there."""
        node = int(self.fleet.node[k])
        self.fleet.start_leg(k, mode, self.t)
        if node == target:
            return False
        self._fly(k, 0, self.network.shortest_paths.path(node, target))
        return True

    def _arrive(self, k: int) -> bool:
        """Finish drone ``k``'s current arc at ``self.t`` (scan it); True when its leg is done."""
        fleet = self.fleet
        from_node, arc, t0, t1 = fleet.finish_arc(k)
        seg = arc // 2
        fleet.battery[k] -= flight_pct(t1 - t0, self.params.fleet)
        gain = 0.0
        if self.params.simulation.scan_legs == "all" or fleet.mode[k] == DELIVER:
            gain = float(self.info.reward_at(seg, t1, fleet.true_last))
            fleet.scan(k, seg, t1)
        b = float(fleet.battery[k])
        if b < -1e-9:
            self._violation(f"drone {k}: battery {b:.4f} % below 0")
        # The parcel is the assigned one on pickup and delivery legs, -1 on the way to a charger.
        leg = LEG_NAMES[int(fleet.mode[k])]
        self.recorder.add(
            "trajectory", k, t0, t1, from_node, int(fleet.node[k]), seg, leg, b, int(fleet.parcel[k]), gain
        )
        return not bool(fleet.has_arc[k])

    # Legs.
    def _replan(self, decision: Replan, drone: int = -1, parcel: int = -1, node: int = -1) -> None:
        members = list(decision.members)
        self._event("replan", drone, parcel, node, ";".join(map(str, members)))
        self.replanner.replan(members, self._belief(decision), decision.trigger, self.t, decision.chunk_size)

    def _belief(self, decision: Replan) -> FloatArray:
        fleet = self.fleet
        return fleet.true_last if decision.belief == "true" else fleet.belief[decision.members[0]]

    def _pickup(self, k: int) -> None:
        fleet, parcels = self.fleet, self.parcels
        p = int(fleet.parcel[k])
        if parcels.status[p] != ASSIGNED:
            self._violation(f"parcel {p} picked up twice or unassigned")
        parcels.status[p] = PICKED
        parcels.pickup_s[p] = self.t
        node = int(fleet.node[k])
        self._event("pickup", k, p, node)
        self._start_leg(k, DELIVER, node)  # route [origin], not moving yet
        delivering = [int(i) for i in np.flatnonzero(fleet.mode == DELIVER)]
        decision = self.strategy.at_pickup(k, delivering)
        if decision is None:
            self._fly(k, 0, self.network.shortest_paths.path(node, int(parcels.orders.destination[p])))
            return
        # Several replans run one after the other, each on the routes the previous set.
        for d in (decision,) if isinstance(decision, Replan) else decision:
            self._replan(d, k, p, node)

    def _deliver(self, k: int) -> None:
        fleet, parcels = self.fleet, self.parcels
        p = int(fleet.parcel[k])
        if parcels.status[p] != PICKED:
            self._violation(f"parcel {p} delivered twice or never picked up")
        parcels.status[p] = DELIVERED
        parcels.delivered_s[p] = self.t
        flown = self.t - parcels.pickup_s[p]
        if flown > parcels.budget_s[p] + BUDGET_TOL_S:
            self._violation(f"parcel {p}: delivery took {flown:.3f} s, over its detour budget")
        self._event("delivery", k, p, int(fleet.node[k]))
        self.n_delivered += 1
        fleet.parcel[k] = -1
        fleet.mode[k] = IDLE
        fleet.next_t[k] = np.inf

    def _start_charge(self, k: int) -> None:
        fleet = self.fleet
        fleet.mode[k] = CHARGING
        self._event("charge_start", k, -1, int(fleet.node[k]))
        minutes = max(0.0, 100.0 - float(fleet.battery[k])) / self.params.fleet.charging_pct_per_min
        fleet.next_t[k] = self.t + 60.0 * minutes

    def _end_charge(self, k: int) -> None:
        fleet = self.fleet
        fleet.battery[k] = 100.0
        fleet.mode[k] = IDLE
        fleet.next_t[k] = np.inf
        self._event("charge_end", k, -1, int(fleet.node[k]))

    def _dispatch(self) -> None:
        fleet, parcels = self.fleet, self.parcels
        idle = np.flatnonzero(fleet.mode == IDLE)
        waiting = np.flatnonzero(parcels.status == WAITING)
        if idle.size == 0 or waiting.size == 0:
            return
        origin = parcels.orders.origin
        dec = assign(
            idle,
            fleet.node[idle],
            fleet.battery[idle],
            waiting,
            origin[waiting],
            parcels.need_after_pickup[waiting],
            self.network.shortest_paths.rows_m(fleet.node[idle])[:, origin[waiting]],
            flight_pct_per_m(self.params.fleet),
            rule=self.params.simulation.dispatch,
        )
        for k, p in dec.assignments:
            parcels.status[p] = ASSIGNED
            parcels.drone[p] = k
            fleet.parcel[k] = p
            if not self._start_leg(k, PICKUP, int(origin[p])):
                self._pickup(k)
        for k in dec.to_charge:
            self._go_charge(k, int(self.stations.nearest[fleet.node[k]]))
        self._charge_for_waiting(dec)

    def _go_charge(self, k: int, station: int) -> None:
        if not self._start_leg(k, TO_CHARGE, station):
            self._start_charge(k)

    def _charge_for_waiting(self, dec: DispatchDecision) -> None:
        """Send a free drone to charge for each waiting order no charging drone can take.

        A drone that charges to full at the station nearest its position may still be
        short of an order far from it: the order waits for ever while the drone idles
        full. An order is covered when a drone charging (or on its way to a station,
        just sent included) will be able to take it once full from that station;
        otherwise the free drone nearest the station next to the order's origin goes
        there (from that station a full drone can fly any flyable order).
        """
        fleet, parcels, st = self.fleet, self.parcels, self.stations
        waiting = np.flatnonzero(parcels.status == WAITING)
        free = np.flatnonzero(fleet.mode == IDLE)
        if waiting.size == 0 or free.size == 0:
            return
        sp = self.network.shortest_paths
        origin = parcels.orders.origin[waiting]
        targets = st.nearest[origin]
        charging = np.flatnonzero((fleet.mode == TO_CHARGE) | (fleet.mode == CHARGING))
        bound = np.array([int(fleet.route[int(k)][-1]) for k in charging], dtype=np.int64)
        for k, station in charge_for_waiting(
            free,
            sp.rows_m(fleet.node[free])[:, targets],
            sp.rows_m(bound)[:, origin] if bound.size else np.empty((0, waiting.size)),
            sp.rows_m(targets)[:, origin],
            parcels.need_after_pickup[waiting],
            targets,
            flight_pct_per_m(self.params.fleet),
        ):
            self._go_charge(k, station)

    # Communication.
    def _communicate(self) -> None:
        fleet = self.fleet
        labels = self._labels()
        # A cluster triggers when two of its members were apart at the previous tick.
        clusters, joined = clusters_and_joins(labels, self.prev_labels)
        # Members keep syncing while in range (free: only a belief exchange).
        fleet.sync_beliefs(clusters, joined)
        decisions: list[Replan] = []
        for members, new in zip(clusters, joined, strict=True):
            if not new:
                continue
            ids = [int(i) for i in members]
            self._event("merge", -1, -1, -1, ";".join(map(str, ids)))
            decision = self.strategy.at_merge(ids, [k for k in ids if fleet.mode[k] == DELIVER])
            if decision is not None:
                decisions.append(decision)
        # Plan every triggered cluster first, then apply in cluster order: the clusters
        # are independent, so this is the serial order a parallel map must reproduce.
        planned = self.replanner.plan([(d.members, self._belief(d), d.chunk_size) for d in decisions], self.t)
        for d, chunks in zip(decisions, planned, strict=True):
            self._event("replan", -1, -1, -1, ";".join(map(str, d.members)))
            self.replanner.apply(chunks, d.trigger, self.t)
        self.prev_labels = labels

    def _labels(self) -> IntArray:
        """Cluster label per drone; drones that are not cluster members stay alone.

        With ``simulation.cluster_members = "delivering"`` (paper III) only drones
        carrying a parcel link: the others neither relay, merge beliefs nor trigger.
        """
        fleet = self.fleet
        positions = fleet.positions(self.t)
        if self.params.simulation.cluster_members == "all":
            return components(positions, self.params.planning.comm_range_m)
        members = np.flatnonzero(fleet.mode == DELIVER)
        return member_components(positions, members, self.params.planning.comm_range_m)

    def _release(self, next_order: int, t: float) -> int:
        """Release the orders due by ``t`` (refusing the unflyable); the next order's index."""
        parcels = self.parcels
        release = parcels.orders.release_s
        while next_order < parcels.n and release[next_order] <= t:
            node = int(parcels.orders.origin[next_order])
            self._event("order", -1, next_order, node)
            if parcels.flyable[next_order]:
                parcels.status[next_order] = WAITING
            else:
                # No drone could ever fly it: refused now rather than waited for.
                parcels.status[next_order] = REFUSED
                self._event("refused", -1, next_order, node)
                self.n_refused += 1
            next_order += 1
        return next_order

    # The loop.
    def _step(self, t: float) -> list[int]:
        """Arc ends and charge ends at ``t``; returns the drones whose leg is done."""
        done: list[int] = []
        for kk in np.flatnonzero(self.fleet.next_t <= t):
            k = int(kk)
            if self.fleet.mode[k] == CHARGING:
                self._end_charge(k)
            elif self._arrive(k):
                done.append(k)
        return done

    def _finish_legs(self, done: list[int]) -> int:
        """Pickups, deliveries and station arrivals of ``done``; returns the deliveries."""
        delivered = 0
        for k in done:
            mode = int(self.fleet.mode[k])
            if mode == PICKUP:
                self._pickup(k)
            elif mode == DELIVER:
                self._deliver(k)
                delivered += 1
            elif mode == TO_CHARGE:
                self._start_charge(k)
        return delivered

    def run(self, progress: bool = False) -> StrategyResult:
        """Run to the last delivery (or the horizon cap) and return the result."""
        from tqdm import tqdm

        wall0 = time.perf_counter()
        n_parcels = self.parcels.n
        release = self.parcels.orders.release_s
        next_order = 0
        sp = self.params.simulation
        n_tick = 0
        comm = self.strategy.communicates
        capped = False
        bar = tqdm(
            total=n_parcels,
            desc=f"{self.strategy.name:>13}",
            unit="parcel",
            file=sys.stderr,
            disable=not progress,
            leave=False,
        )
        while self.n_delivered + self.n_refused < n_parcels:
            t_drone = float(self.fleet.next_t.min()) if self.fleet.n else np.inf
            t_order = float(release[next_order]) if next_order < n_parcels else np.inf
            t_tick = n_tick * sp.comm_tick_s if comm else np.inf
            t = min(t_drone, t_order, t_tick)
            if not (np.isfinite(t_drone) or np.isfinite(t_order)):
                # Nobody flies or charges, no order is due and dispatch left the waiting
                # parcels to nobody: nothing can change, so end now rather than at the cap.
                left = n_parcels - self.n_delivered - self.n_refused
                self._violation(f"run stalled with {left} parcels undelivered")
                break
            if t > sp.horizon_cap_s:
                capped = True
                self.t = sp.horizon_cap_s
                break
            if t < self.t:
                self._violation(f"time ran backwards from {self.t} to {t}")
            self.t = t
            bar.update(self._finish_legs(self._step(t)))
            next_order = self._release(next_order, t)
            self._dispatch()
            if comm and t >= t_tick:
                self._communicate()
                n_tick += 1
        bar.close()
        return self._result(capped, time.perf_counter() - wall0)

    def _result(self, capped: bool, wall_s: float) -> StrategyResult:
        done = (self.parcels.status == DELIVERED) | (self.parcels.status == REFUSED)
        if not capped and not done.all() and not self.violations:
            self._violation("run ended with parcels not delivered")
        outcomes = parcel_outcomes(self.parcels, self.params.fleet.speed_mps)
        tables = self.recorder.all_tables(self.parcels.orders, self.start, outcomes)
        metrics = metrics_from_logs(
            tables,
            network=self.network,
            params=self.params,
            wall_s=wall_s,
            violations=self.violations,
            end_s=self.t,
            capped=capped,
        )
        return StrategyResult(
            self.strategy.name, metrics, tables, self.stations.nodes.copy(), self.violations
        )
