"""Tests of the exact planner (`fleetwatch.planner.exact`): optimum, bound, status."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from fleetwatch.planner import PlannerOptions, plan
from fleetwatch.planner._exact_tables import bound_table, drone_graph, root_walk
from fleetwatch.planner.bruteforce import enumerate_optimum
from fleetwatch.planner.exact import solve_exact
from fleetwatch.planner.examples import tiny_grid_instance
from fleetwatch.planner.instance import DroneTask, PlanningInstance
from fleetwatch.planner.result import RouteStatus
from fleetwatch.planner.validate import evaluate_routes, validate_routes


def _with_budget(inst: PlanningInstance, k: int, budget_s: float) -> PlanningInstance:
    drones = list(inst.drones)
    d = drones[k]
    drones[k] = DroneTask(d.drone_id, d.origin, d.destination, d.offset_s, budget_s)
    return replace(inst, drones=drones)


def _check_exact(inst: PlanningInstance) -> None:
    best, _ = enumerate_optimum(inst)
    res = solve_exact(inst, time_limit_s=60.0)
    assert res.status == RouteStatus.OPTIMAL
    assert res.objective == pytest.approx(best, rel=1e-9, abs=1e-9)
    assert res.objective == pytest.approx(evaluate_routes(inst, res.routes), rel=1e-12)
    assert res.best_bound is not None and res.best_bound >= best - 1e-9
    assert res.gap is not None and res.gap <= 1e-4
    assert all(c.ok for c in validate_routes(inst, res.routes))


@pytest.mark.parametrize("k", [1, 2, 3])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_equals_brute_force_on_tiny_grids(k: int, seed: int) -> None:
    """K = 1, 2, 3 on the 12-node grid: the enumerated optimum, proven, valid routes."""
    _check_exact(tiny_grid_instance(k, seed=seed))


@pytest.mark.parametrize("alpha", [0.5, 0.9])
def test_equals_brute_force_with_other_detours(alpha: float) -> None:
    """Other budgets change which detours fit; still the enumerated optimum."""
    _check_exact(tiny_grid_instance(3, seed=5, alpha=alpha))


def test_zero_slack_drone_is_in_the_model() -> None:
    """A drone whose budget equals its shortest time stays in the one model: the
    optimum equals enumeration over *all* drones (its scans count in the objective)."""
    base = tiny_grid_instance(2, seed=3)
    inst = _with_budget(base, 1, base.shortest_time_s(1))
    _check_exact(inst)
    res = solve_exact(inst)
    sp = inst.network.shortest_paths.path(inst.drones[1].origin, inst.drones[1].destination)
    assert np.array_equal(res.routes[1], sp)
    # The cluster objective counts the zero-slack drone's reward too.
    alone = evaluate_routes(replace(inst, drones=[inst.drones[0]]), [res.routes[0]])
    assert res.objective > alone


def test_zero_slack_drone_among_three() -> None:
    """K = 3 with the first drone (4→7, no offset) at zero slack: the enumerated
    optimum of the whole cluster."""
    base = tiny_grid_instance(3, seed=1)
    inst = _with_budget(base, 0, base.shortest_time_s(0))
    _check_exact(inst)


def test_fixed_drones_at_destination_and_over_budget() -> None:
    """A drone at its destination flies nothing; one over budget flies its shortest
    path; both are labelled, and the rest is optimal against their scans."""
    base = tiny_grid_instance(3, seed=2)
    drones = list(base.drones)
    d0 = drones[0]
    drones[0] = DroneTask(d0.drone_id, d0.destination, d0.destination, d0.offset_s, 10.0)
    inst = replace(base, drones=drones)
    inst = _with_budget(inst, 1, 0.5 * inst.shortest_time_s(1))
    res = solve_exact(inst)
    assert res.drone_status[0] == RouteStatus.TRIVIAL
    assert res.drone_status[1] == RouteStatus.OVER_BUDGET
    assert res.routes[0].tolist() == [inst.drones[0].origin]
    sp = inst.network.shortest_paths.path(inst.drones[1].origin, inst.drones[1].destination)
    assert np.array_equal(res.routes[1], sp)
    # Brute force over the one free drone, with the fixed drones' routes as given.
    from fleetwatch.planner.bruteforce import simple_paths_within_budget

    best = max(
        evaluate_routes(inst, [res.routes[0], res.routes[1], p]) for p in simple_paths_within_budget(inst, 2)
    )
    assert res.objective == pytest.approx(best, rel=1e-9)
    assert res.status == RouteStatus.OPTIMAL
    assert res.best_bound is not None and res.best_bound >= best - 1e-9


def test_limit_keeps_status_and_bound_honest() -> None:
    """Stopped by a node limit, the result is either proven (gap ≤ 1e-4) or
    ``feasible``; its bound is never below the true optimum."""
    inst = tiny_grid_instance(3, seed=0)
    best, _ = enumerate_optimum(inst)
    for warm in (True, False):
        res = solve_exact(inst, node_limit=1, warm_start=warm, ascent_rounds=0)
        assert res.best_bound is not None and res.best_bound >= best - 1e-9
        assert res.objective <= best + 1e-9
        assert all(c.ok for c in validate_routes(inst, res.routes))
        if res.status == RouteStatus.OPTIMAL:
            assert res.gap is not None and res.gap <= 1e-4
        else:
            assert res.status == RouteStatus.FEASIBLE


def test_time_limit_on_a_cold_start_without_proof() -> None:
    """A tiny time limit from the shortest paths cannot prove a K = 3 optimum whose
    root bound is loose: status feasible, gap > 1e-4, bound above the optimum."""
    inst = tiny_grid_instance(3, seed=0)
    best, _ = enumerate_optimum(inst)
    res = solve_exact(inst, node_limit=1, warm_start=False, ascent_rounds=0)
    assert res.extra["complete"] is False
    assert res.status == RouteStatus.FEASIBLE
    assert res.gap is not None and res.gap > 1e-4
    assert res.best_bound is not None and res.best_bound >= best


def test_deterministic() -> None:
    """The same instance gives the same routes and bound."""
    inst = tiny_grid_instance(3, seed=4)
    a, b = solve_exact(inst), solve_exact(inst)
    assert [r.tolist() for r in a.routes] == [r.tolist() for r in b.routes]
    assert a.best_bound == b.best_bound


@pytest.mark.parametrize("delta", [0.5, 1.0, 3.0])
@pytest.mark.parametrize("seed", [0, 3])
def test_completion_table_bounds_every_route(delta: float, seed: int) -> None:
    """The root value of the completion table is at least the best route's reward of
    a lone drone, for any bucket width."""
    inst = replace(tiny_grid_instance(1, seed=seed), drones=[tiny_grid_instance(1).drones[0]])
    best, _ = enumerate_optimum(inst)
    g = drone_graph(inst, 0)
    dl = min(delta, float(g.tau.min()))
    root, _ = root_walk(inst, g, bound_table(inst, g, dl))
    assert root >= best - 1e-9


def test_registered_as_planner() -> None:
    """``plan(..., PlannerOptions(planner="exact"))`` runs it and re-validates."""
    inst = tiny_grid_instance(2, seed=1)
    best, _ = enumerate_optimum(inst)
    res = plan(inst, PlannerOptions(planner="exact"))
    assert res.planner == "exact"
    assert res.status == RouteStatus.OPTIMAL
    assert res.objective == pytest.approx(best, rel=1e-9)


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 6])
def test_second_stage_with_prices_is_exact(seed: int) -> None:
    """Forcing the second stage (Lagrangian prices, reachability refinement, finer
    buckets) after one node still gives the enumerated optimum with a valid bound."""
    inst = tiny_grid_instance(3, seed=seed)
    best, _ = enumerate_optimum(inst)
    res = solve_exact(inst, stage_nodes=1, warm_start=False, ascent_rounds=0)
    assert res.extra["stages"] == 2
    assert res.status == RouteStatus.OPTIMAL
    assert res.objective == pytest.approx(best, rel=1e-9)
    assert res.best_bound is not None and res.best_bound >= best - 1e-9


@pytest.mark.parametrize("limit", [5, 40, 200])
def test_second_stage_bound_under_node_limit(limit: int) -> None:
    """Stopped inside the second stage, the bound still covers the true optimum."""
    inst = tiny_grid_instance(3, seed=1, alpha=0.9)
    best, _ = enumerate_optimum(inst)
    res = solve_exact(inst, stage_nodes=1, node_limit=limit, warm_start=False, ascent_rounds=0)
    assert res.best_bound is not None and res.best_bound >= best - 1e-9
    assert res.objective <= best + 1e-9
    if res.status == RouteStatus.OPTIMAL:
        assert res.gap is not None and res.gap <= 1e-4


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"time_limit_s": 0.0}, "time limit"),
        ({"rel_gap": 1.5}, "rel_gap"),
        ({"delta_s": 0.0}, "bucket widths"),
        ({"node_limit": 0}, "node_limit"),
    ],
)
def test_bad_settings_are_one_line_errors(kwargs: dict[str, float], pattern: str) -> None:
    """Invalid settings raise a ConfigError naming the setting."""
    from fleetwatch._errors import ConfigError

    with pytest.raises(ConfigError, match=pattern):
        solve_exact(tiny_grid_instance(1), **kwargs)  # type: ignore[arg-type]
