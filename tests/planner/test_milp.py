"""The paper's MILP on HiGHS: exactness on tiny graphs, labelled edge cases, fallbacks."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from fleetwatch.information import InformationModel
from fleetwatch.network import RoadNetwork, eixample_network
from fleetwatch.planner import MilpSettings, PlannerOptions, RouteStatus, plan, shortest_routes
from fleetwatch.planner import milp as milp_mod
from fleetwatch.planner._milp_model import build_model, prune
from fleetwatch.planner.bruteforce import enumerate_optimum
from fleetwatch.planner.examples import random_cluster_instance, tiny_grid_instance
from fleetwatch.planner.instance import DroneTask, PlanningInstance
from fleetwatch.planner.milp import extract_routes, solve_milp
from fleetwatch.planner.validate import evaluate_routes, validate_routes

EXACT = PlannerOptions(planner="milp", timing="exact", warm_start=False, time_limit_s=20)
PAPER = replace(EXACT, timing="paper")


def _assert_valid(inst: PlanningInstance, routes: list[np.ndarray]) -> None:
    checks = validate_routes(inst, routes)
    assert all(c.ok for c in checks), [c.problem for c in checks]


@pytest.mark.parametrize("k", [1, 2])
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_exact_milp_matches_enumeration(k: int, seed: int) -> None:
    """Exact timing reaches the enumerated optimum, planned = re-evaluated, bound ≥ it."""
    inst = tiny_grid_instance(k, seed=seed)
    best, _ = enumerate_optimum(inst)
    res = plan(inst, EXACT)
    assert res.status == RouteStatus.OPTIMAL
    assert res.objective == pytest.approx(best, rel=1e-6)
    assert res.objective_planned == pytest.approx(res.objective, rel=1e-6)
    assert res.best_bound is not None and res.best_bound >= best * (1 - 1e-4) - 1e-6
    _assert_valid(inst, res.routes)


@pytest.mark.parametrize("time_flow", [False, True])
def test_time_flow_extension_does_not_change_the_optimum(time_flow: bool) -> None:
    """With or without the arc-time flow rows the model's optimum is the enumerated one."""
    inst = tiny_grid_instance(2, seed=5, alpha=1.0)
    best, _ = enumerate_optimum(inst)
    res = solve_milp(inst, replace(EXACT, milp=MilpSettings(time_flow=time_flow)))
    assert res.status == RouteStatus.OPTIMAL
    assert evaluate_routes(inst, res.routes) == pytest.approx(best, rel=1e-6)
    assert res.extra["time_flow"] is time_flow


@pytest.mark.parametrize("k", [1, 2])
@pytest.mark.parametrize("seed", [0, 1, 4, 5])
def test_ablation_switches_keep_the_enumerated_optimum(k: int, seed: int) -> None:
    """Per-segment scan rows and the arc-time flow with per-arc lower rows cut no optimum."""
    inst = tiny_grid_instance(k, seed=seed, alpha=1.0)
    best, _ = enumerate_optimum(inst)
    for time_flow in (False, True):
        settings = MilpSettings(time_flow=time_flow, scan_pair_rows=True, tf_arc_lower=True)
        res = solve_milp(inst, replace(EXACT, milp=settings))
        assert res.status == RouteStatus.OPTIMAL
        assert evaluate_routes(inst, res.routes) == pytest.approx(best, rel=1e-6)
        assert res.objective_planned == pytest.approx(best, rel=1e-6)
    paired = build_model(inst, "exact", MilpSettings(scan_pair_rows=True))
    assert paired.n_rows < build_model(inst, "exact").n_rows  # the switch took effect


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_paper_timing_never_beats_the_true_optimum(seed: int) -> None:
    """One-sided timing may plan more than its routes earn, never less; real ≤ optimum."""
    inst = tiny_grid_instance(2, seed=seed)
    best, _ = enumerate_optimum(inst)
    res = plan(inst, PAPER)
    assert res.status == RouteStatus.OPTIMAL
    assert res.objective <= best + 1e-6
    assert res.objective_planned is not None
    assert res.objective_planned >= res.objective - 1e-6
    _assert_valid(inst, res.routes)


def test_three_drones_and_warm_start_reach_the_optimum(tiny3: PlanningInstance) -> None:
    """Three drones with the fast planner's warm start: optimal and never above the truth."""
    best, _ = enumerate_optimum(tiny3)
    res = plan(tiny3, replace(EXACT, warm_start=True))
    assert res.status == RouteStatus.OPTIMAL
    assert res.objective == pytest.approx(best, rel=1e-6)
    assert res.extra["warm_start"] in ("fast", "shortest")
    _assert_valid(tiny3, res.routes)


def test_pruning_and_per_arc_big_m(eixample_cluster2: PlanningInstance) -> None:
    """Kept arcs lie in the ellipse (none into O' or out of D) and every big-M is local."""
    inst = eixample_cluster2
    v = inst.speed_mps
    for k, d in enumerate(inst.drones):
        arcs, nodes, d_o, d_d = prune(inst, k)
        net = inst.network
        assert not np.any(net.arc_head[arcs] == d.origin)
        assert not np.any(net.arc_tail[arcs] == d.destination)
        lhs = d_o[net.arc_tail[arcs]] + net.arc_length_m[arcs] / v + d_d[net.arc_head[arcs]]
        assert np.all(lhs <= d.budget_s + 1e-6)
        assert np.all(d_o[nodes] + d_d[nodes] <= d.budget_s + 1e-6)
        assert nodes.shape[0] < net.n_nodes  # pruning removed something
    model = build_model(inst, "exact")
    # No coefficient is a global constant: each is at most the largest budget plus
    # offset (time bounds, per-arc M) or a reward (β ω, R^best).
    biggest = max(d.offset_s + d.budget_s for d in inst.drones)
    rewards = float(np.max(model.r_best))
    assert np.max(np.abs(model.matrix.data)) <= max(biggest, rewards) + 1e-6
    for b in model.drones:
        assert np.all(b.t_lb <= b.t_ub + 1e-9)
        assert b.t_lb[b.node_local[b.origin]] == b.t_ub[b.node_local[b.origin]] == b.offset_s


def test_extract_routes_rejects_cycles_and_broken_paths(tiny1: PlanningInstance) -> None:
    """A solution with an extra cycle or a gap is unusable; a clean path is read back."""
    model = build_model(tiny1, "exact")
    b = model.drones[0]
    net = tiny1.network
    path = shortest_routes(tiny1)[0]
    arcs = net.arcs_between(path[:-1], path[1:])
    vals = np.zeros(model.n_cols)
    vals[b.x_col + np.searchsorted(b.arcs, arcs)] = 1.0
    routes, why = extract_routes(tiny1, model, vals)
    assert routes is not None and why == ""
    np.testing.assert_array_equal(routes[0], path)
    # A disjoint cycle around the block 0-1-5-4... drawn from kept arcs only.
    cyc = [(0, 1), (1, 5), (5, 4), (4, 0)]
    cyc_arcs = [net.arc_between(i, j) for i, j in cyc]
    pos = np.searchsorted(b.arcs, cyc_arcs)
    if np.all(b.arcs[np.minimum(pos, b.arcs.shape[0] - 1)] == cyc_arcs):
        with_cycle = vals.copy()
        with_cycle[b.x_col + pos] = 1.0
        routes, why = extract_routes(tiny1, model, with_cycle)
        assert routes is None and ("cycle" in why or "two arcs" in why)
    broken = vals.copy()
    broken[b.x_col + np.searchsorted(b.arcs, arcs[1])] = 0.0
    routes, why = extract_routes(tiny1, model, broken)
    assert routes is None and "breaks off" in why


def test_future_beliefs_never_make_the_model_infeasible(tiny2: PlanningInstance) -> None:
    """All segments planned in the future: optimal with reward 0; half of them: still fine."""
    future = replace(tiny2, last_visit=np.full(tiny2.network.n_segments, tiny2.t_now_s + 500.0))
    res = plan(future, EXACT)
    assert res.status in (RouteStatus.OPTIMAL, RouteStatus.TRIVIAL)
    assert res.objective == 0.0
    _assert_valid(future, res.routes)
    mixed = tiny2.last_visit.copy()
    mixed[::2] = tiny2.t_now_s + 15.0  # reachable after the visit time: reward possible
    inst = replace(tiny2, last_visit=mixed)
    best, _ = enumerate_optimum(inst)
    for opts in (EXACT, PAPER):
        res = plan(inst, opts)
        assert res.status == RouteStatus.OPTIMAL
        assert res.objective <= best + 1e-6
    assert plan(inst, EXACT).objective == pytest.approx(best, rel=1e-6)


def test_edge_cases_are_labelled_not_raised(tiny1: PlanningInstance) -> None:
    """Empty cluster, O' = D, impossible budget and an unreachable destination."""
    empty = replace(tiny1, drones=[])
    assert plan(empty, EXACT).status == RouteStatus.EMPTY
    at_dest = replace(tiny1, drones=[DroneTask(0, 5, 5, 0.0, 100.0)])
    res = plan(at_dest, EXACT)
    assert res.status == RouteStatus.TRIVIAL and [list(r) for r in res.routes] == [[5]]
    broke = replace(tiny1, drones=[DroneTask(0, 4, 7, 0.0, 1.0)])
    res = plan(broke, EXACT)
    assert res.status == RouteStatus.OVER_BUDGET
    assert list(res.routes[0]) == list(shortest_routes(broke)[0])
    # A network of two components (built directly, bypassing from_edges' repair).
    net = RoadNetwork(
        xy=np.array([[0.0, 0.0], [100.0, 0.0], [500.0, 0.0], [600.0, 0.0]]),
        seg_u=np.array([0, 2]),
        seg_v=np.array([1, 3]),
        seg_length_m=np.array([100.0, 100.0]),
        node_ids=np.arange(4),
    )
    far = PlanningInstance(
        network=net,
        drones=[DroneTask(0, 0, 3, 0.0, 100.0), DroneTask(1, 0, 1, 0.0, 30.0)],
        last_visit=np.zeros(2),
        t_now_s=100.0,
        info=InformationModel.from_network(net, 1e-3),
        speed_mps=10.0,
    )
    res = plan(far, EXACT)
    assert res.drone_status[0] == RouteStatus.UNREACHABLE
    assert list(res.routes[0]) == [0]
    assert list(res.routes[1]) == [0, 1]


def test_solve_milp_directly_fixes_drones_it_cannot_model(tiny2: PlanningInstance) -> None:
    """Called without plan(), drones at their destination are fixed, the rest solved."""
    inst = replace(tiny2, drones=[tiny2.drones[0], DroneTask(9, 3, 3, 0.0, 50.0)])
    res = solve_milp(inst, EXACT)
    assert res.status == RouteStatus.OPTIMAL
    assert list(res.routes[1]) == [3]
    assert res.extra["fixed_drones"] == [1]
    _assert_valid(inst, res.routes)


@pytest.fixture(scope="module")
def hard_cluster() -> PlanningInstance:
    """A three-drone Eixample cluster HiGHS cannot prove optimal in a fraction of a second."""
    return random_cluster_instance(eixample_network(), np.random.default_rng(3004), k=3)


def test_paper_fallback_flies_shortest_paths_when_not_proven(
    hard_cluster: PlanningInstance,
) -> None:
    """Algorithm 1: not proven optimal (node limit 1, short time limit) → shortest paths."""
    opts = replace(EXACT, fallback="paper", node_limit=1, time_limit_s=1.0)
    res = plan(hard_cluster, opts)
    assert res.status == RouteStatus.FALLBACK
    assert res.fallback_reason
    sp = shortest_routes(hard_cluster)
    assert [list(r) for r in res.routes] == [list(r) for r in sp]
    assert res.objective == pytest.approx(evaluate_routes(hard_cluster, sp))


def test_incumbent_fallback_is_never_below_shortest_paths(
    hard_cluster: PlanningInstance,
) -> None:
    """Incumbent policy under the same limits: valid routes, at least the shortest paths."""
    opts = replace(EXACT, fallback="incumbent", node_limit=1, time_limit_s=1.0, warm_start=True)
    res = plan(hard_cluster, opts)
    assert res.status in (RouteStatus.FEASIBLE, RouteStatus.OPTIMAL, RouteStatus.FALLBACK)
    _assert_valid(hard_cluster, res.routes)
    assert res.objective >= evaluate_routes(hard_cluster, shortest_routes(hard_cluster)) - 1e-6
    assert res.n_vars > 0 and res.n_cons > 0
    assert "mip_nodes" in res.extra and "highs_status" in res.extra


def test_highs_failure_becomes_a_labelled_fallback(
    tiny2: PlanningInstance, monkeypatch: pytest.MonkeyPatch
) -> None:
    """An exception inside HiGHS is caught: shortest paths, status fallback, a reason."""

    def boom() -> None:
        raise RuntimeError("simulated solver crash")

    monkeypatch.setattr(milp_mod, "_new_highs", boom)
    res = plan(tiny2, EXACT)
    assert res.status == RouteStatus.FALLBACK
    assert res.fallback_reason is not None and "simulated solver crash" in res.fallback_reason
    assert [list(r) for r in res.routes] == [list(r) for r in shortest_routes(tiny2)]


def test_wrong_solver_objective_is_not_trusted(
    tiny2: PlanningInstance, monkeypatch: pytest.MonkeyPatch
) -> None:
    """If HiGHS claims more than its routes earn (exact timing), optimality is not trusted."""
    real_run = milp_mod._run_highs

    def lying(*args: object, **kwargs: object) -> object:
        status, values, info = real_run(*args, **kwargs)  # type: ignore[arg-type]
        info["objective"] = float(info["objective"]) * 2 + 100.0
        return status, values, info

    monkeypatch.setattr(milp_mod, "_run_highs", lying)
    res = plan(tiny2, replace(EXACT, fallback="paper"))
    assert res.status == RouteStatus.FALLBACK
    res = plan(tiny2, EXACT)
    assert res.status == RouteStatus.FEASIBLE
    assert res.extra["objective_mismatch"] > 0
    assert res.objective < res.objective_planned  # type: ignore[operator]


def test_extra_highs_options_are_applied_and_checked(tiny2: PlanningInstance) -> None:
    """Benchmark HiGHS options keep the optimum; an unknown option is a labelled fallback."""
    best, _ = enumerate_optimum(tiny2)
    extra = MilpSettings(highs_options=("mip_heuristic_effort=0.0", "presolve=off"))
    res = plan(tiny2, replace(EXACT, milp=extra))
    assert res.status == RouteStatus.OPTIMAL
    assert res.objective == pytest.approx(best, rel=1e-6)
    assert res.extra["highs_options"] == ["mip_heuristic_effort=0.0", "presolve=off"]
    unknown = MilpSettings(highs_options=("no_such_option=1",))
    res = plan(tiny2, replace(EXACT, fallback="paper", milp=unknown))
    assert res.status == RouteStatus.FALLBACK
    assert res.fallback_reason is not None and "no_such_option" in res.fallback_reason
