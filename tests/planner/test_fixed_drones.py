"""Drones with a fixed route (no slack) stay in the cluster's objective.

A fixed drone's scans count under the earliest-scan rule like any other drone's: a
planned drone earns nothing for flying a segment after it and takes the fixed drone's
reward when flying ahead of it. Each instance below is one where folding the fixed
drone's scans into the belief made both planners pick the wrong route (the MILP even
claimed optimality at a gap of several per cent); the optimum comes from the
brute-force oracle.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from fleetwatch.information import InformationModel
from fleetwatch.network import RoadNetwork
from fleetwatch.planner import DroneTask, PlannerOptions, PlanningInstance, RouteStatus, plan, shortest_routes
from fleetwatch.planner.bruteforce import enumerate_optimum
from fleetwatch.planner.milp import solve_milp

MILP = PlannerOptions(planner="milp", time_limit_s=20.0)
FAST = PlannerOptions(planner="fast")


def _grid_instance(rows: int, seed: int, drones: list[DroneTask]) -> PlanningInstance:
    """A ``rows × 4`` grid of 100 m blocks, β = 1e-3, no saturation, speed 10 m/s,
    T = 1000 s, last visits uniform in [0, 1000] s drawn from ``seed``."""
    net = RoadNetwork.grid(rows, 4, 100.0, name="grid")
    lv = np.random.default_rng(seed).uniform(0.0, 1000.0, size=net.n_segments)
    info = InformationModel.from_network(net, 1e-3, saturation_s=1e9)
    return PlanningInstance(net, drones, lv, t_now_s=1000.0, info=info, speed_mps=10.0)


def _behind() -> PlanningInstance:
    """2 × 4 grid: drone 0 flies 0→1→2→3 with no slack; drone 1, also 0→3, starts 60 s
    later with 50 s of budget (the top row 0-4-5-6-7-3 fits)."""
    return _grid_instance(2, 0, [DroneTask(0, 0, 3, 0.0, 30.0), DroneTask(1, 0, 3, 60.0, 50.0)])


def _ahead() -> PlanningInstance:
    """As :func:`_behind`, but the drone with slack starts 60 s before the fixed one."""
    return _grid_instance(2, 4, [DroneTask(0, 0, 3, 60.0, 30.0), DroneTask(1, 0, 3, 0.0, 50.0)])


def _three() -> PlanningInstance:
    """3 × 4 grid, three drones 4→7 along the middle row: the fixed one (no slack) at
    30 s, one with slack 60 s behind it and one 30 s ahead of it."""
    drones = [DroneTask(0, 4, 7, 30.0, 30.0), DroneTask(1, 4, 7, 90.0, 50.0), DroneTask(2, 4, 7, 0.0, 50.0)]
    return _grid_instance(3, 10, drones)


CASES = {"behind": _behind, "ahead": _ahead, "three": _three}


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("options", [MILP, FAST], ids=["milp", "fast"])
def test_fixed_drone_cases_reach_the_enumerated_optimum(case: str, options: PlannerOptions) -> None:
    """Both planners reach the brute-force optimum of the whole cluster."""
    inst = CASES[case]()
    best, _ = enumerate_optimum(inst)
    res = plan(inst, options)
    assert res.drone_status[0] == RouteStatus.TRIVIAL
    assert list(res.routes[0]) == list(shortest_routes(inst)[0])
    assert res.objective == pytest.approx(best, rel=1e-9)
    assert res.objective_planned == pytest.approx(best, rel=1e-6)


@pytest.mark.parametrize("case", sorted(CASES))
def test_optimal_means_the_whole_cluster_within_the_gap(case: str) -> None:
    """The MILP's bound covers the whole cluster: status optimal, bound ≥ the optimum,
    and the reported gap within ``mip_rel_gap``."""
    inst = CASES[case]()
    best, _ = enumerate_optimum(inst)
    res = plan(inst, MILP)
    assert res.status == RouteStatus.OPTIMAL
    assert res.best_bound is not None and res.best_bound >= best - 1e-6
    assert res.gap is not None and res.gap <= MILP.mip_rel_gap


def test_solve_milp_alone_keeps_fixed_drones_in_the_model() -> None:
    """Called without plan(), the MILP classifies the drones itself and still solves the
    whole cluster: the no-slack drone is fixed on its shortest path, not folded away."""
    inst = _behind()
    best, _ = enumerate_optimum(inst)
    res = solve_milp(inst, MILP)
    assert res.extra["fixed_drones"] == [0]
    assert res.status == RouteStatus.OPTIMAL
    assert res.objective == pytest.approx(best, rel=1e-9)
    assert res.best_bound is not None and res.best_bound >= best - 1e-6


def test_over_budget_drone_stays_in_the_objective() -> None:
    """A drone over its budget flies its shortest path and its reward counts: the
    objective is the whole cluster's, and the planned drone avoids rescanning behind it."""
    inst = _behind()
    over = replace(inst, drones=[replace(inst.drones[0], budget_s=20.0), inst.drones[1]])
    res = plan(over, MILP)
    assert res.drone_status[0] == RouteStatus.OVER_BUDGET
    # The optimum with the fixed drone's budget raised to its flown time.
    relaxed = replace(over, drones=[replace(over.drones[0], budget_s=30.0), over.drones[1]])
    assert res.objective == pytest.approx(enumerate_optimum(relaxed)[0], rel=1e-9)
