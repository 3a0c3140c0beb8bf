"""The independent route validator and reward evaluator, on a hand-checkable grid."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from fleetwatch.information import InformationModel
from fleetwatch.network import RoadNetwork
from fleetwatch.planner.instance import DroneTask, PlanningInstance
from fleetwatch.planner.validate import BUDGET_TOL_S, evaluate_routes, scan_times, validate_routes

# 3 × 4 grid of 100 m edges, nodes r*4 + c:
#   0 - 1 - 2 - 3
#   4 - 5 - 6 - 7
#   8 - 9 - 10 - 11
SPEED = 10.0  # m/s: every edge takes 10 s


def _instance(budgets: tuple[float, ...] = (51.0,), *, t_now: float = 1000.0) -> PlanningInstance:
    """Drone 0 flies 4→7 (30 s shortest), drone 1 flies 0→3 (offset 5 s); belief all zero."""
    net = RoadNetwork.grid(3, 4, 100.0)
    tasks = [(4, 7, 0.0), (0, 3, 5.0)]
    drones = [
        DroneTask(drone_id=j, origin=o, destination=d, offset_s=off, budget_s=b)
        for j, ((o, d, off), b) in enumerate(zip(tasks, budgets, strict=False))
    ]
    info = InformationModel.from_network(net, 1e-3, saturation_s=1e6)
    return PlanningInstance(
        network=net,
        drones=drones,
        last_visit=np.zeros(net.n_segments),
        t_now_s=t_now,
        info=info,
        speed_mps=SPEED,
    )


def _seg(net: RoadNetwork, a: int, b: int) -> int:
    return int(net.arcs_between(np.array([a]), np.array([b]))[0]) // 2


def test_route_within_budget_is_ok_and_reports_flown_time() -> None:
    """A 500 m detour (50 s) under a 51 s budget is valid, with its flown time."""
    (check,) = validate_routes(_instance(), [[4, 0, 1, 2, 3, 7]])
    assert check.ok and check.problem == ""
    assert check.flown_s == pytest.approx(50.0)


def test_route_over_budget_is_rejected_even_when_far_below_one_and_a_half_budgets() -> None:
    """A 700 m route (70 s) breaks a 51 s budget: rejected, although 70 < 1.5 × 51."""
    (check,) = validate_routes(_instance(), [[4, 0, 1, 2, 6, 10, 11, 7]])
    assert not check.ok
    assert check.flown_s == pytest.approx(70.0)
    assert "budget" in check.problem and "70.000" in check.problem and "51.000" in check.problem


def test_budget_boundary_and_tolerance() -> None:
    """Flying exactly the budget (or within the 1 µs tolerance) passes; a millisecond more fails."""
    route = [[4, 0, 1, 2, 3, 7]]  # 50 s
    assert validate_routes(_instance((50.0,)), route)[0].ok
    assert validate_routes(_instance((50.0 - BUDGET_TOL_S / 2,)), route)[0].ok
    assert 50.0 - BUDGET_TOL_S + BUDGET_TOL_S == 50.0  # exactly at the tolerance: still ok
    assert validate_routes(_instance((50.0 - BUDGET_TOL_S,)), route)[0].ok
    assert not validate_routes(_instance((50.0 - 1e-3,)), route)[0].ok
    assert not validate_routes(_instance((49.0,)), route)[0].ok


def test_check_budget_false_accepts_over_budget_paths() -> None:
    """check_budget=False skips only the budget test, still reporting the flown time."""
    (check,) = validate_routes(_instance((10.0,)), [[4, 5, 6, 7]], check_budget=False)
    assert check.ok and check.flown_s == pytest.approx(30.0)
    (strict,) = validate_routes(_instance((10.0,)), [[4, 5, 6, 7]])
    assert not strict.ok


@pytest.mark.parametrize(
    ("route", "problem"),
    [
        ([], "empty route"),
        ([[4, 5], [5, 6]], "empty route"),  # not one-dimensional
        ([5, 6, 7], "starts at 5, not at origin 4"),
        ([4, 5, 6], "ends at 6, not at destination 7"),
        ([4, 5, 4, 5, 6, 7], "visits a node twice (not a simple path)"),
        ([4, 5, 10, 11, 7], "no arc 5->10"),
        ([4, 5, 6, 2, 3, 7], ""),  # a valid detour, for contrast
    ],
)
def test_each_kind_of_bad_route_names_its_problem(route: list, problem: str) -> None:
    """Every malformed route is rejected with its own one-line reason."""
    (check,) = validate_routes(_instance(), [route])
    assert check.ok == (problem == "")
    assert check.problem == problem


def test_nodes_outside_the_network_are_rejected() -> None:
    """A route through a node id beyond the network, or negative, is rejected as such."""
    inst = _instance()
    inst.drones[0] = replace(inst.drones[0], destination=7)
    for bad in (12, -1):
        (check,) = validate_routes(inst, [[4, bad, 7]])
        assert not check.ok
        assert check.problem == "names a node outside the network"


def test_route_count_must_match_drones() -> None:
    """Giving a different number of routes than drones fails every entry with the counts."""
    inst = _instance((51.0, 51.0))
    checks = validate_routes(inst, [[4, 5, 6, 7]])
    assert len(checks) == 2
    assert all(not c.ok and c.problem == "1 routes for 2 drones" for c in checks)
    none = validate_routes(replace(inst, drones=[]), [[4, 5, 6, 7]])
    assert len(none) == 1 and not none[0].ok


def test_second_drone_checked_independently() -> None:
    """Each drone's route is checked against its own origin, destination and budget."""
    inst = _instance((51.0, 31.0))
    checks = validate_routes(inst, [[4, 5, 6, 7], [0, 4, 5, 6, 7, 3]])
    assert checks[0].ok
    assert not checks[1].ok and checks[1].flown_s == pytest.approx(50.0)


def test_scan_times_use_offsets_and_keep_the_earliest() -> None:
    """Scan time = T_curr + Δt + flown time at the arc's end; a segment seen twice keeps the earliest."""
    inst = _instance((51.0, 51.0))
    net = inst.network
    # drone 0: 4-0-1-2-3-7 ; drone 1 (offset 5 s): 0-1-2-3
    t = scan_times(inst, [[4, 0, 1, 2, 3, 7], [0, 1, 2, 3]])
    assert t[_seg(net, 4, 0)] == pytest.approx(1010.0)
    assert t[_seg(net, 0, 1)] == pytest.approx(1015.0)  # drone 1 at 1015, drone 0 at 1020
    assert t[_seg(net, 1, 2)] == pytest.approx(1025.0)  # drone 1 at 1025, drone 0 at 1030
    assert t[_seg(net, 3, 7)] == pytest.approx(1050.0)
    seen = {_seg(net, a, b) for a, b in [(4, 0), (0, 1), (1, 2), (2, 3), (3, 7)]}
    assert np.isfinite(t).sum() == len(seen)
    assert np.all(np.isinf(np.delete(t, sorted(seen))))


def test_scan_times_ignore_single_node_routes() -> None:
    """A drone already at its destination (one-node route) scans nothing."""
    inst = _instance()
    inst.drones[0] = replace(inst.drones[0], origin=7)
    assert np.all(np.isinf(scan_times(inst, [[7]])))


def test_evaluate_routes_is_eq1_with_cap_and_clip() -> None:
    """Reward = Σ min(β ω age, R^max), age clipped at 0 for beliefs in the future."""
    inst = _instance()
    net = inst.network
    s40, s01, s12 = _seg(net, 4, 0), _seg(net, 0, 1), _seg(net, 1, 2)
    s23, s37 = _seg(net, 2, 3), _seg(net, 3, 7)
    last = np.zeros(net.n_segments)
    last[s40] = 2000.0  # planned in the future: no reward
    last[s01] = 1000.0  # scanned at 1020: age 20 s
    r_max = np.full(net.n_segments, 1e9)
    r_max[s12] = 0.25  # caps the 1030 s × 0.1 = 103 reward at 0.25
    info = InformationModel(beta=inst.info.beta, length_m=inst.info.length_m, r_max=r_max)
    inst = replace(inst, last_visit=last, info=info)
    rate = 1e-3 * 100.0
    expected = 0.0 + rate * 20.0 + 0.25 + rate * 1040.0 + rate * 1050.0
    assert evaluate_routes(inst, [[4, 0, 1, 2, 3, 7]]) == pytest.approx(expected, rel=1e-12)
    assert {s40, s01, s12, s23, s37} == set(
        np.flatnonzero(np.isfinite(scan_times(inst, [[4, 0, 1, 2, 3, 7]])))
    )


def test_scan_times_need_one_route_per_drone() -> None:
    """scan_times refuses a route list that does not match the drones (no silent truncation)."""
    with pytest.raises(ValueError):
        scan_times(_instance((51.0, 51.0)), [[4, 5, 6, 7]])


def test_one_arc_routes_and_idle_drones() -> None:
    """A one-arc route is flown and scans its segment; a drone already at its destination
    scans nothing but does not hide the scans of the drones after it."""
    inst = _instance((51.0, 51.0))
    inst.drones[0] = replace(inst.drones[0], origin=7, destination=7)
    inst.drones[1] = replace(inst.drones[1], destination=1)
    checks = validate_routes(inst, [[7], [0, 1]])
    assert checks[0].ok and checks[0].flown_s == 0.0
    assert checks[1].ok and checks[1].flown_s == pytest.approx(10.0)
    t = scan_times(inst, [[7], [0, 1]])
    assert t[_seg(inst.network, 0, 1)] == pytest.approx(1015.0)
    assert np.isfinite(t).sum() == 1


@pytest.mark.parametrize(
    "bad",
    [[], [5, 6, 7], [4, 5, 6], [4, 5, 4, 5, 6, 7], [4, 12, 7], [4, 5, 10, 11, 7], [4, 0, 1, 2, 6, 10, 11, 7]],
)
def test_a_bad_first_route_does_not_stop_the_check(bad: list[int]) -> None:
    """Whatever is wrong with drone 0's route, it fails with ok=False and drone 1's route is
    still checked (one result per drone)."""
    checks = validate_routes(_instance((51.0, 31.0)), [bad, [0, 1, 2, 3]])
    assert len(checks) == 2
    assert checks[0].ok is False and checks[0].problem
    assert checks[1].ok is True and checks[1].flown_s == pytest.approx(30.0)


def test_missing_arc_named_after_arc_zero() -> None:
    """The first missing arc is named even when the route uses arc 0 before it."""
    inst = _instance()
    assert int(inst.network.arcs_between(np.array([0]), np.array([1]))[0]) == 0
    (check,) = validate_routes(inst, [[4, 0, 1, 6, 7]])
    assert check.ok is False and check.problem == "no arc 1->6"


def test_route_count_mismatch_results_are_failures() -> None:
    """A wrong number of routes gives results whose ok is False (not merely falsy)."""
    checks = validate_routes(_instance((51.0, 51.0)), [[4, 5, 6, 7]])
    assert all(c.ok is False for c in checks)
