"""Tests of the plan() dispatcher: which drones are solved, labels, bounds."""

from __future__ import annotations

import numpy as np
from tests.conftest import grid_network

from fleetwatch.information import InformationModel
from fleetwatch.planner import DroneTask, PlannerOptions, PlanningInstance, RouteStatus, plan
from fleetwatch.planner.bruteforce import enumerate_optimum


def _grid_instance(drones: list[DroneTask], last_visit: np.ndarray | None = None) -> PlanningInstance:
    net = grid_network(3, 3)
    info = InformationModel.from_network(net, 1e-3, saturation_s=1e9)
    lv = np.zeros(net.n_segments) if last_visit is None else last_visit
    return PlanningInstance(net, drones, lv, t_now_s=1000.0, info=info, speed_mps=10.0)


def test_equal_length_alternatives_are_a_choice() -> None:
    """Corner to corner on a grid with no slack still has six shortest paths to choose from.

    The segments of the route scipy would return are marked as just seen, so the
    planner must pick another 400 m path; the brute force optimum confirms it.
    """
    inst = _grid_instance([DroneTask(0, origin=0, destination=8, offset_s=0.0, budget_s=40.0)])
    first = inst.network.shortest_paths.path(0, 8)
    seen = inst.network.arcs_between(first[:-1], first[1:]) // 2
    lv = np.zeros(inst.network.n_segments)
    lv[seen] = 1000.0
    inst = _grid_instance(list(inst.drones), lv)
    res = plan(inst, PlannerOptions(planner="fast"))
    best, _ = enumerate_optimum(inst)
    assert res.status == RouteStatus.HEURISTIC
    assert res.objective == best > 0
    assert list(res.routes[0]) != list(first)


def test_fixed_drone_reward_is_added_to_the_bound() -> None:
    """With one drone fixed (at its destination) and one planned, the MILP's bound covers
    the full objective, so the reported gap is never negative and the bound ≥ optimum."""
    drones = [
        DroneTask(0, origin=4, destination=4, offset_s=0.0, budget_s=10.0),
        DroneTask(1, origin=0, destination=2, offset_s=0.0, budget_s=40.0),
    ]
    inst = _grid_instance(drones)
    res = plan(inst, PlannerOptions(planner="milp", time_limit_s=10.0))
    assert res.drone_status[0] == RouteStatus.TRIVIAL
    assert res.best_bound is not None and res.best_bound >= res.objective - 1e-6
    assert res.gap is not None and res.gap >= 0.0
    best, _ = enumerate_optimum(inst)
    assert abs(res.objective - best) < 1e-6


def test_over_budget_and_at_destination_are_labelled() -> None:
    """A drone whose shortest path exceeds its budget flies it anyway, labelled over_budget;
    a drone at its destination gets the one-node route, labelled trivial."""
    drones = [
        DroneTask(0, origin=0, destination=8, offset_s=0.0, budget_s=10.0),
        DroneTask(1, origin=3, destination=3, offset_s=2.0, budget_s=10.0),
    ]
    res = plan(_grid_instance(drones), PlannerOptions(planner="fast"))
    assert res.drone_status == [RouteStatus.OVER_BUDGET, RouteStatus.TRIVIAL]
    assert res.status == RouteStatus.OVER_BUDGET
    assert len(res.routes[0]) == 5 and list(res.routes[1]) == [3]
