"""Tests of the fast cooperative detour planner (:mod:`fleetwatch.planner.fast`)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from fleetwatch.information import InformationModel
from fleetwatch.network import RoadNetwork, eixample_network
from fleetwatch.planner import (
    PlannerOptions,
    PlanningInstance,
    RouteStatus,
    evaluate_routes,
    plan,
    shortest_routes,
    validate_routes,
)
from fleetwatch.planner.bruteforce import enumerate_optimum
from fleetwatch.planner.examples import random_cluster_instance, tiny_grid_instance
from fleetwatch.planner.fast import FastSettings, solve_fast
from fleetwatch.planner.instance import DroneTask

DATA_DIR = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "barcelona"
FAST = PlannerOptions(planner="fast")


def _loop_instance(offsets: tuple[float, ...]) -> PlanningInstance:
    """Five nodes: shortest 0-1-2 (200 m, seen in the future: worth 0) and a detour
    0-3-4-2 (100 + 200 + 100 m, never seen). β = 1e-3, speed 10 m/s, T = 1000 s,
    budget exactly the detour's 40 s."""
    xy = np.array([[0, 0], [100, 0], [200, 0], [0, 100], [200, 100]], dtype=float)
    eu = np.array([0, 1, 0, 3, 4])
    ev = np.array([1, 2, 3, 4, 2])
    length = np.array([100.0, 100.0, 100.0, 200.0, 100.0])
    net = RoadNetwork.from_edges(np.arange(5), xy, eu, ev, length, name="loop")
    last = np.zeros(net.n_segments)
    for u, v in ((0, 1), (1, 2)):
        last[net.segment_between(u, v)] = 5000.0  # planned by another drone
    drones = [
        DroneTask(drone_id=j, origin=0, destination=2, offset_s=o, budget_s=40.0)
        for j, o in enumerate(offsets)
    ]
    info = InformationModel.from_network(net, 1e-3)
    return PlanningInstance(
        network=net, drones=drones, last_visit=last, t_now_s=1000.0, info=info, speed_mps=10.0
    )


def test_single_drone_takes_the_hand_computed_detour() -> None:
    """One drone: the detour is worth 1e-3·(100·1010 + 200·1030 + 100·1040) = 411."""
    inst = _loop_instance((0.0,))
    res = plan(inst, FAST)
    assert res.status == RouteStatus.HEURISTIC
    assert res.planner == "fast"
    assert res.routes[0].tolist() == [0, 3, 4, 2]
    assert res.objective == pytest.approx(411.0, abs=1e-9)
    assert evaluate_routes(inst, shortest_routes(inst)) == 0.0


def test_two_drones_give_the_detour_to_the_later_one() -> None:
    """Two drones, offsets 0 and 5 s: only one scan of the detour counts, and the
    later one is worth more (413 > 411), so the later drone must take it — a choice
    one-drone-at-a-time ascent cannot reach from 'first drone takes the detour'."""
    inst = _loop_instance((0.0, 5.0))
    res = plan(inst, FAST)
    assert res.routes[0].tolist() == [0, 1, 2]
    assert res.routes[1].tolist() == [0, 3, 4, 2]
    assert res.objective == pytest.approx(413.0, abs=1e-9)
    assert res.objective == pytest.approx(enumerate_optimum(inst)[0], abs=1e-9)
    # With one drone order and no group moves, coordinate ascent stalls at 411 (what
    # the group moves are for); the second order alone also finds the trade.
    one_order = solve_fast(inst, FAST, FastSettings(max_pair_rounds=0, n_orders_k2=1))
    assert one_order.objective == pytest.approx(411.0, abs=1e-9)
    two_orders = solve_fast(inst, FAST, FastSettings(max_pair_rounds=0, n_orders_k2=2))
    assert two_orders.objective == pytest.approx(413.0, abs=1e-9)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("alpha", [0.5, 0.7])
def test_one_drone_reaches_the_enumerated_optimum(seed: int, alpha: float) -> None:
    """K = 1 on the 12-node grid: the fast planner finds the true optimum exactly."""
    inst = tiny_grid_instance(1, seed=seed, alpha=alpha)
    opt, _ = enumerate_optimum(inst)
    res = solve_fast(inst, FAST)
    assert res.objective == pytest.approx(opt, rel=1e-12)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("alpha", [0.5, 0.7])
@pytest.mark.parametrize("k", [2, 3])
def test_cluster_reaches_the_enumerated_optimum(seed: int, alpha: float, k: int) -> None:
    """K = 2, 3 on the 12-node grid: never above the enumerated optimum (the objective
    is the evaluator's), and equal to it with the default settings."""
    inst = tiny_grid_instance(k, seed=seed, alpha=alpha)
    opt, _ = enumerate_optimum(inst)
    res = solve_fast(inst, FAST)
    assert res.objective <= opt + 1e-9 * opt
    assert res.objective == pytest.approx(opt, rel=1e-12)
    assert all(c.ok for c in validate_routes(inst, res.routes))


@pytest.fixture(scope="module")
def grid_clusters() -> list[PlanningInstance]:
    """One cluster per K = 1..5 on the built-in 805-node Eixample (seeded)."""
    net = eixample_network()
    rng = np.random.default_rng(20261213)
    return [random_cluster_instance(net, rng, k=k) for k in range(1, 6)]


def test_eixample_clusters_valid_and_never_below_shortest_paths(
    grid_clusters: list[PlanningInstance],
) -> None:
    """K = 1..5 through ``plan``: every route is a valid simple path within budget, the
    objective is the evaluator's, and it is at least the shortest paths' reward
    (on these, well above it)."""
    for inst in grid_clusters:
        res = plan(inst, FAST)
        assert len(res.routes) == len(inst.drones)
        assert all(c.ok for c in validate_routes(inst, res.routes))
        assert res.objective == pytest.approx(evaluate_routes(inst, res.routes), rel=1e-12)
        sp = evaluate_routes(inst, shortest_routes(inst))
        assert res.objective >= sp
        assert res.objective > 1.1 * sp
        planned = [s for s in res.drone_status if s == RouteStatus.HEURISTIC]
        assert planned, "every drone of these clusters has slack to plan"


def test_deterministic(grid_clusters: list[PlanningInstance]) -> None:
    """Same instance (also after a JSON round trip) and any seed: the same routes."""
    inst = grid_clusters[2]
    a = solve_fast(inst, FAST)
    b = solve_fast(PlanningInstance.from_json_dict(inst.to_json_dict()), FAST, seed=99)
    assert [r.tolist() for r in a.routes] == [r.tolist() for r in b.routes]
    assert a.objective == b.objective


def test_budgets_are_respected_with_a_tight_budget(grid_clusters: list[PlanningInstance]) -> None:
    """Budgets barely above the shortest time: routes still fit (validator, 1e-6 s)."""
    inst = grid_clusters[1]
    sp = inst.network.shortest_paths
    tight = [
        replace(d, budget_s=1.02 * sp.dist_m(d.origin, d.destination) / inst.speed_mps) for d in inst.drones
    ]
    inst = replace(inst, drones=tight)
    res = plan(inst, FAST)
    checks = validate_routes(inst, res.routes)
    assert all(c.ok for c in checks), [c.problem for c in checks]
    assert all(c.flown_s <= d.budget_s + 1e-6 for c, d in zip(checks, tight, strict=True))


def test_future_beliefs_give_nothing_and_break_nothing(
    grid_clusters: list[PlanningInstance],
) -> None:
    """Beliefs in the future (planned visits of other drones) are worth nothing: with
    all of them in the future the objective is 0; with the cluster's best segments
    moved to the future the planner still returns valid routes, collects nothing from
    them, and matches the evaluator."""
    inst = grid_clusters[2]
    all_future = replace(inst, last_visit=np.full_like(inst.last_visit, inst.t_now_s + 1e4))
    res = solve_fast(all_future, FAST)
    assert res.objective == 0.0
    assert all(c.ok for c in validate_routes(all_future, res.routes))

    first = solve_fast(inst, FAST)
    used = np.unique(np.concatenate([inst.network.arcs_between(r[:-1], r[1:]) // 2 for r in first.routes]))
    last = inst.last_visit.copy()
    last[used] = inst.t_now_s + 600.0
    moved = replace(inst, last_visit=last)
    res = solve_fast(moved, FAST)
    assert all(c.ok for c in validate_routes(moved, res.routes))
    assert res.objective == pytest.approx(evaluate_routes(moved, res.routes), rel=1e-12)
    assert res.objective >= evaluate_routes(moved, shortest_routes(moved))
    assert res.objective > 0.0


def test_mixed_cluster_through_plan() -> None:
    """``plan`` routes a drone already at its destination trivially and plans the rest
    with the fast planner (its scans compete with nobody's)."""
    base = tiny_grid_instance(2, seed=1)
    d0 = base.drones[0]
    at_dest = replace(base.drones[1], origin=7, destination=7)
    inst = replace(base, drones=[d0, at_dest])
    res = plan(inst, FAST)
    assert res.drone_status == [RouteStatus.HEURISTIC, RouteStatus.TRIVIAL]
    assert res.routes[1].tolist() == [7]
    assert all(c.ok for c in validate_routes(inst, res.routes))
    opt, _ = enumerate_optimum(replace(inst, drones=[d0]))
    assert res.objective == pytest.approx(opt, rel=1e-12)


def test_settings_change_the_search_not_the_guarantees() -> None:
    """A deliberately weak search (width 2, no pair moves) still returns valid routes
    that are at least the shortest paths' reward."""
    inst = tiny_grid_instance(3, seed=4, alpha=0.7)
    weak = FastSettings(width=2, cap=1, rho_factors=(1.0,), max_pair_rounds=0, pool=1)
    res = solve_fast(inst, FAST, weak)
    assert all(c.ok for c in validate_routes(inst, res.routes))
    assert res.objective >= evaluate_routes(inst, shortest_routes(inst))


def test_polish_only_improves_a_weak_search(grid_clusters: list[PlanningInstance]) -> None:
    """The wide last best response (``polish_width``) never lowers the cluster's reward
    and keeps every route valid; after a deliberately narrow search it finds more."""
    inst = grid_clusters[1]
    narrow = FastSettings(width=4, cap=1, max_pair_rounds=0)
    base = solve_fast(inst, FAST, narrow)
    polished = solve_fast(inst, FAST, replace(narrow, polish_width=256, polish_cap=6))
    assert all(c.ok for c in validate_routes(inst, polished.routes))
    assert polished.objective == pytest.approx(evaluate_routes(inst, polished.routes), rel=1e-12)
    assert polished.objective > base.objective
    assert polished.extra["beam_passes"] > base.extra["beam_passes"]


def test_real_eixample_cluster() -> None:
    """On the real Eixample graph (641 nodes), a three-drone cluster is planned with
    valid routes above the shortest paths' reward (skipped without the data)."""
    nodes, edges = DATA_DIR / "eixample_nodes.csv", DATA_DIR / "eixample_edges.csv"
    if not (nodes.is_file() and edges.is_file()):
        pytest.skip("real Eixample data not present beside the repository")
    import pandas as pd

    n = pd.read_csv(nodes)
    e = pd.read_csv(edges)
    net = RoadNetwork.from_edges(
        n["id"].to_numpy(),
        n[["x", "y"]].to_numpy(),
        e["u"].to_numpy(),
        e["v"].to_numpy(),
        e["length_m"].to_numpy(),
        name="eixample (real)",
    )
    inst = random_cluster_instance(net, np.random.default_rng(3), k=3)
    res = plan(inst, FAST)
    assert all(c.ok for c in validate_routes(inst, res.routes))
    assert res.objective > evaluate_routes(inst, shortest_routes(inst))
