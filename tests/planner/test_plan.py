"""Tests of the plan() dispatcher: which drones are solved, labels, bounds."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from tests.conftest import grid_network

from fleetwatch.information import InformationModel
from fleetwatch.planner import (
    DroneTask,
    PlannerOptions,
    PlanningInstance,
    PlanResult,
    RouteStatus,
    evaluate_routes,
    plan,
    shortest_routes,
)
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


def test_bound_covers_the_cluster_with_a_fixed_drone() -> None:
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


# ---------------------------------------------------------------- safety nets
PLAN_MODULE = importlib.import_module("fleetwatch.planner.plan")
MILP = PlannerOptions(planner="milp", time_limit_s=10.0, warm_start=False)


def _double(result: Callable[[PlanningInstance], PlanResult]) -> Callable[..., PlanResult]:
    """A test double of the planner dispatch that answers with ``result(instance)``."""

    def solve(
        instance: PlanningInstance, opts: PlannerOptions, seed: int, fixed: dict[int, Any], t0: float
    ) -> PlanResult:
        return result(instance)

    return solve


def test_solver_error_falls_back_to_shortest_paths(
    tiny2: PlanningInstance, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A planner that raises: shortest paths, status fallback, the exception as reason."""

    def boom(instance: PlanningInstance) -> PlanResult:
        raise RuntimeError("simulated planner crash")

    monkeypatch.setattr(PLAN_MODULE, "_solve", _double(boom))
    res = plan(tiny2, MILP)
    assert res.status == RouteStatus.FALLBACK
    assert res.fallback_reason == "planner failed: RuntimeError: simulated planner crash"
    assert [list(r) for r in res.routes] == [list(r) for r in shortest_routes(tiny2)]
    assert res.drone_status == [RouteStatus.FALLBACK] * 2
    assert res.objective == pytest.approx(evaluate_routes(tiny2, shortest_routes(tiny2)))


def test_invalid_solution_falls_back_and_says_why(
    tiny2: PlanningInstance, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A planner whose route for drone 1 ends at the wrong node is not trusted."""

    def broken(instance: PlanningInstance) -> PlanResult:
        routes = [np.array([4, 5, 6, 7]), np.array([0, 1, 2])]
        return PlanResult(routes=routes, status=RouteStatus.OPTIMAL, planner="milp", best_bound=1e6)

    monkeypatch.setattr(PLAN_MODULE, "_solve", _double(broken))
    res = plan(tiny2, MILP)
    assert res.status == RouteStatus.FALLBACK
    assert res.fallback_reason is not None
    assert "drone 1: ends at 2, not at destination 3" in res.fallback_reason
    assert [list(r) for r in res.routes] == [list(r) for r in shortest_routes(tiny2)]


def test_route_for_a_fixed_drone_must_be_its_shortest_path(monkeypatch: pytest.MonkeyPatch) -> None:
    """A planner that moves a drone labelled over_budget is caught as well."""
    drones = [
        DroneTask(0, origin=0, destination=2, offset_s=0.0, budget_s=10.0),
        DroneTask(1, origin=0, destination=8, offset_s=0.0, budget_s=60.0),
    ]
    inst = _grid_instance(drones)

    def moves_fixed(instance: PlanningInstance) -> PlanResult:
        return PlanResult(
            routes=[np.array([0, 3, 4, 5, 2]), np.array([0, 1, 2, 5, 8])], status="heuristic", planner="fast"
        )

    monkeypatch.setattr(PLAN_MODULE, "_solve", _double(moves_fixed))
    res = plan(inst, PlannerOptions())
    assert res.status == RouteStatus.FALLBACK
    assert res.fallback_reason is not None and "drone 0: a fixed (over_budget) drone" in res.fallback_reason


def test_time_out_without_incumbent_falls_back(
    tiny2: PlanningInstance, monkeypatch: pytest.MonkeyPatch
) -> None:
    """HiGHS stops at its time limit with no solution and no warm start: shortest paths,
    and the reason names the time limit."""
    milp_mod = importlib.import_module("fleetwatch.planner.milp")

    def timed_out(*args: object, **kwargs: object) -> tuple[str, None, dict[str, float]]:
        return "Time limit reached", None, {"solve_s": 10.0}

    monkeypatch.setattr(milp_mod, "_run_highs", timed_out)
    for fallback in ("incumbent", "paper"):
        res = plan(tiny2, replace(MILP, fallback=fallback))
        assert res.status == RouteStatus.FALLBACK
        assert res.fallback_reason == "not proven optimal (time limit reached)"
        assert [list(r) for r in res.routes] == [list(r) for r in shortest_routes(tiny2)]


def test_optimal_claim_the_bound_does_not_back_is_feasible(
    tiny2: PlanningInstance, monkeypatch: pytest.MonkeyPatch
) -> None:
    """'optimal' with a bound 10 % above the re-evaluated objective becomes 'feasible'."""

    def overclaims(instance: PlanningInstance) -> PlanResult:
        routes = shortest_routes(instance)
        value = evaluate_routes(instance, routes)
        return PlanResult(routes=routes, status=RouteStatus.OPTIMAL, planner="milp", best_bound=1.1 * value)

    monkeypatch.setattr(PLAN_MODULE, "_solve", _double(overclaims))
    res = plan(tiny2, MILP)
    assert res.status == RouteStatus.FEASIBLE
    assert res.gap == pytest.approx(0.1)
    assert res.extra["unconfirmed_optimal_gap"] == pytest.approx(0.1)
