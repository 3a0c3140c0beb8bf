"""Cooperative detour planning (paper Section II-C and Algorithm 1).

:func:`plan` is the one entry point: it takes a :class:`PlanningInstance` and
:class:`PlannerOptions` and always returns a :class:`PlanResult` whose routes are valid
(checked by :mod:`fleetwatch.planner.validate`, which shares no code with the planners).

Before any solve, drones that need none are routed on their shortest path and taken
out of the joint problem, each with a label in ``drone_status``:

- ``trivial``: already at the destination, or the budget leaves no choice (no arc off
  the shortest path lies on a route within budget,
  ``d(O', i) + ω_ij + d(j, D) ≤ budget · speed``);
- ``over_budget``: even the shortest path exceeds the budget (flown anyway: a delivery
  is never dropped, and the simulator records the overrun);
- ``unreachable``: the destination cannot be reached (the route stays ``[origin]``).

Their planned scans are folded into the belief the other drones plan with, as visits
in the future (which give no reward), so the rest of the cluster does not plan to
rescan them.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import numpy.typing as npt

from fleetwatch.planner.instance import DroneTask, PlanningInstance
from fleetwatch.planner.result import PLANNERS, PlannerOptions, PlanResult, RouteStatus
from fleetwatch.planner.validate import evaluate_routes, scan_times, validate_routes

__all__ = [
    "PLANNERS",
    "DroneTask",
    "PlanResult",
    "PlannerOptions",
    "PlanningInstance",
    "RouteStatus",
    "evaluate_routes",
    "plan",
    "shortest_routes",
    "validate_routes",
]

IntArray = npt.NDArray[np.int64]


def shortest_routes(instance: PlanningInstance) -> list[IntArray]:
    """Shortest path of every drone (``[origin]`` where the destination is unreachable)."""
    sp = instance.network.shortest_paths
    out = []
    for d in instance.drones:
        if not np.isfinite(sp.dist_m(d.origin, d.destination)):
            out.append(np.array([d.origin], dtype=np.int64))
        else:
            out.append(sp.path(d.origin, d.destination))
    return out


def _classify(instance: PlanningInstance, routes: list[IntArray]) -> list[str]:
    """Per-drone label before solving: '' (to plan) or a RouteStatus."""
    net = instance.network
    sp = net.shortest_paths
    labels = []
    for d, route in zip(instance.drones, routes, strict=True):
        dist = sp.dist_m(d.origin, d.destination)
        if d.origin == d.destination:
            labels.append(RouteStatus.TRIVIAL)
        elif not np.isfinite(dist):
            labels.append(RouteStatus.UNREACHABLE)
        elif dist / instance.speed_mps > d.budget_s + 1e-6:
            labels.append(RouteStatus.OVER_BUDGET)
        else:
            # There is a choice only if some arc off the chosen shortest path lies on a
            # route within budget: d(O', i) + ω_ij + d(j, D) ≤ budget · speed. (Another
            # shortest path of equal length is a choice too: it may see other segments.)
            row_o = sp.row_m(d.origin)
            row_d = sp.row_m(d.destination)
            through = row_o[net.arc_tail] + net.arc_length_m + row_d[net.arc_head]
            fits = through <= d.budget_s * instance.speed_mps + 1e-6
            fits[net.arcs_between(route[:-1], route[1:])] = False
            labels.append("" if np.any(fits) else RouteStatus.TRIVIAL)
    return labels


def plan(instance: PlanningInstance, options: PlannerOptions | None = None) -> PlanResult:
    """Plan the routes of one cluster.

    Parameters
    ----------
    instance
        The cluster's planning instance.
    options
        Planner choice and solver settings (defaults: the fast planner).

    Returns
    -------
    PlanResult
        Valid routes for every drone (never an exception for a well-formed instance),
        the re-evaluated objective and the solver's status, bound and times.
    """
    opts = options or PlannerOptions()
    t0, c0 = time.perf_counter(), time.process_time()
    if not instance.drones:
        return PlanResult(routes=[], status=RouteStatus.EMPTY, planner=opts.planner)
    base_routes = shortest_routes(instance)
    labels = _classify(instance, base_routes)
    to_plan = [k for k, lab in enumerate(labels) if lab == ""]

    if opts.planner == "shortest" or not to_plan:
        status = RouteStatus.SHORTEST if opts.planner == "shortest" else _overall(labels)
        res = PlanResult(routes=base_routes, status=status, planner=opts.planner)
    else:
        sub = _sub_instance(instance, to_plan, labels, base_routes)
        res = _solve(sub, opts)
        fixed = [k for k, lab in enumerate(labels) if lab != ""]
        if res.best_bound is not None and fixed:
            # The sub-problem's bound plus the fixed drones' own reward bounds the full
            # objective: a planned drone scanning a fixed drone's segment earlier earns
            # at most what the fixed drone would (the sub-instance counts it as 0).
            fixed_inst = replace(instance, drones=[instance.drones[k] for k in fixed])
            res.best_bound += evaluate_routes(fixed_inst, [base_routes[k] for k in fixed])
        routes = list(base_routes)
        for j, k in enumerate(to_plan):
            routes[k] = np.asarray(res.routes[j], dtype=np.int64)
        res.routes = routes
    res.drone_status = [lab or res.status for lab in labels]

    # Never trust a planner: re-validate and re-evaluate on the full instance.
    checks = validate_routes(instance, res.routes, check_budget=False)
    budget_ok = validate_routes(instance, res.routes)
    bad = [
        (k, c.problem)
        for k, (c, b) in enumerate(zip(checks, budget_ok, strict=True))
        if labels[k] == "" and not (c.ok and b.ok)
    ]
    if bad:
        k, why = bad[0]
        res = PlanResult(
            routes=base_routes,
            status=RouteStatus.FALLBACK,
            planner=res.planner,
            objective_planned=res.objective_planned,
            best_bound=res.best_bound,
            n_vars=res.n_vars,
            n_cons=res.n_cons,
            fallback_reason=f"planner returned an invalid route for drone {k}: {why}",
            drone_status=[lab or RouteStatus.FALLBACK for lab in labels],
            extra=res.extra,
        )
    res.objective = evaluate_routes(instance, res.routes)
    if res.best_bound is not None:
        res.gap = max(0.0, res.best_bound - res.objective) / max(abs(res.objective), 1e-9)
    res.wall_s = time.perf_counter() - t0
    res.cpu_s = time.process_time() - c0
    return res


def _overall(labels: list[str]) -> str:
    for lab in (RouteStatus.UNREACHABLE, RouteStatus.OVER_BUDGET):
        if lab in labels:
            return lab
    return RouteStatus.TRIVIAL


def _sub_instance(
    instance: PlanningInstance, keep: list[int], labels: list[str], routes: list[IntArray]
) -> PlanningInstance:
    fixed = [k for k, lab in enumerate(labels) if lab != ""]
    belief = instance.last_visit
    if fixed:
        fixed_inst = replace(instance, drones=[instance.drones[k] for k in fixed])
        t = scan_times(fixed_inst, [routes[k] for k in fixed])
        belief = np.where(np.isfinite(t), np.maximum(belief, t), belief)
    return replace(instance, drones=[instance.drones[k] for k in keep], last_visit=belief)


def _solve(sub: PlanningInstance, opts: PlannerOptions) -> PlanResult:
    if opts.planner == "exact":
        from fleetwatch.planner.exact import solve_exact

        return solve_exact(
            sub,
            time_limit_s=opts.time_limit_s,
            rel_gap=opts.mip_rel_gap,
            node_limit=opts.node_limit,
            warm_start=opts.warm_start,
        )
    if opts.planner == "milp":
        from fleetwatch.planner.milp import solve_milp

        return solve_milp(sub, opts)
    from fleetwatch.planner.fast import FastSettings, solve_fast

    settings = FastSettings(kicks=1, n_orders_k3=2) if opts.fast_effort == "thorough" else None
    return solve_fast(sub, opts, settings)
