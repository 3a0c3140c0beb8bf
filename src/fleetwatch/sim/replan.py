"""Replanning a group of drones (Algorithm 1, eq. 3): planning origins and budgets,
chunked planner calls, and flying (and logging) the new routes."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from fleetwatch.network import RoadNetwork
from fleetwatch.params import Parameters
from fleetwatch.planner import PlanResult, shortest_routes
from fleetwatch.planner.instance import DroneTask, PlanningInstance
from fleetwatch.planner.validate import evaluate_routes
from fleetwatch.sim.fleet import flight_pct_per_m, flight_s
from fleetwatch.sim.parallel import ClusterPlanner
from fleetwatch.sim.recorder import Recorder
from fleetwatch.sim.state import FleetState, ParcelState, Stations
from fleetwatch.sim.strategies import chunks

__all__ = ["Chunk", "Replanner"]

FloatArray = npt.NDArray[np.float64]


@dataclass
class Chunk:
    """One planner call of a cluster: its drones, where their new routes start, the
    instance and the result."""

    drones: list[int]
    starts: list[int]
    instance: PlanningInstance
    result: PlanResult


class Replanner:
    """Builds the planning instances of a run's replans and applies their results.

    Parameters
    ----------
    params
        Run parameters.
    fleet, parcels, stations
        The run's state (read when planning, changed when applying).
    recorder
        Where the planner calls and plans are logged.
    planner
        The planner (serial or on a process pool).
    violation
        Called with the message of a failed invariant.
    """

    def __init__(
        self,
        params: Parameters,
        fleet: FleetState,
        parcels: ParcelState,
        stations: Stations,
        recorder: Recorder,
        planner: ClusterPlanner,
        violation: Callable[[str], None],
    ) -> None:
        self.params = params
        self.fleet = fleet
        self.parcels = parcels
        self.stations = stations
        self.recorder = recorder
        self.planner = planner
        self.violation = violation

    @property
    def network(self) -> RoadNetwork:
        """The run's road network."""
        return self.fleet.network

    def task(self, k: int, t: float) -> tuple[int, DroneTask] | None:
        """Drone ``k``'s route start index and planning task, or ``None`` if it is on
        the last arc of its delivery (nothing left to plan)."""
        fp = self.params.fleet
        p = int(self.fleet.parcel[k])
        dest = int(self.parcels.orders.destination[p])
        j, origin, dt, b = self.fleet.plan_origin(k, t, fp)
        if origin == dest:
            return None
        detour = self.parcels.budget_s[p] - (t + dt - self.parcels.pickup_s[p])
        margin = self.params.simulation.reserve_margin_pct
        battery = flight_s(b - flight_pct_per_m(fp) * self.stations.dist_m[dest] - margin, fp)
        budget = float(min(detour, battery))
        return j, DroneTask(drone_id=k, origin=origin, destination=dest, offset_s=dt, budget_s=budget)

    def plan(self, clusters: Sequence[tuple[Sequence[int], FloatArray, int]], t: float) -> list[list[Chunk]]:
        """Plan each cluster's drones jointly, in chunks (later chunks see earlier
        chunks' visits).

        Each cluster is ``(members, belief, chunk_size)``; ``chunk_size`` 0 plans all
        its members in one call.

        Pure with respect to the simulation state (reads it, changes nothing): the
        clusters triggered at one instant — disjoint drones, their own beliefs — are
        planned independently (in parallel with ``simulation.planner_workers`` > 1) and
        applied afterwards in cluster order, with results identical to a serial run.
        """
        chunked = [
            (chunks([(k, jt) for k in members if (jt := self.task(k, t)) is not None], size), belief)
            for members, belief, size in clusters
        ]
        jobs = [([[task for _, (_, task) in ch] for ch in cks], belief) for cks, belief in chunked]
        planned = self.planner.plan_many(t, jobs)
        return [
            [
                Chunk([k for k, _ in ch], [j for _, (j, _) in ch], inst, res)
                for ch, (inst, res) in zip(cks, pl, strict=True)
            ]
            for (cks, _), pl in zip(chunked, planned, strict=True)
        ]

    def apply(self, planned: Sequence[Chunk], trigger: str, t: float) -> None:
        """Log the planner calls of one cluster and fly the new routes."""
        net = self.network
        speed = self.params.fleet.speed_mps
        for ch in planned:
            inst, res = ch.instance, ch.result
            base = shortest_routes(inst)
            call_id = self.recorder.planner_call(t, trigger, ch.drones, res, evaluate_routes(inst, base))
            for k, j, task, route, short in zip(
                ch.drones, ch.starts, inst.drones, res.routes, base, strict=True
            ):
                for kind, r in (("planned", route), ("shortest", short)):
                    r = np.asarray(r, dtype=np.int64)
                    arcs = net.arcs_between(r[:-1], r[1:]) if r.shape[0] > 1 else r[:0]
                    t_s = (
                        t + task.offset_s + np.concatenate([[0.0], np.cumsum(net.arc_length_m[arcs]) / speed])
                    )
                    self.recorder.plan(call_id, k, kind, r, t_s)
                problem = self.fleet.set_route(k, j, np.asarray(route, dtype=np.int64), speed)
                if problem is not None:
                    self.violation(problem)

    def replan(
        self, members: Sequence[int], belief: FloatArray, trigger: str, t: float, chunk_size: int = 0
    ) -> None:
        """Plan and fly one group of drones now (``chunk_size`` 0: one call)."""
        self.apply(self.plan([(members, belief, chunk_size)], t)[0], trigger, t)
