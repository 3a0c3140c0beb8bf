"""The planner's one entry point: :func:`plan` (paper Section II-C and Algorithm 1).

:func:`plan` takes a :class:`PlanningInstance`, :class:`PlannerOptions` and a seed, and
always returns a :class:`PlanResult` whose routes are valid (checked by
:mod:`fleetwatch.planner.validate`, which shares no code with the planners).

Before any solve, drones that need no decision fly their shortest path, each with a
label in ``drone_status`` (:func:`fleetwatch.planner._ellipse.classify`):

- ``trivial``: already at the destination, or the budget leaves no choice (no arc off
  the shortest path lies in the drone's ellipse);
- ``over_budget``: even the shortest path exceeds the budget (flown anyway: a delivery
  is never dropped, and the simulator records the overrun);
- ``unreachable``: the destination cannot be reached (the route stays ``[origin]``).

These drones stay in the problem with their route fixed: the MILP keeps their arcs
with ``x = 1``, the fast planner counts their scans like the other drones' (earliest
scan). The objective, the bound and the gap are therefore always the whole cluster's.
"""

from __future__ import annotations

import time

import numpy as np
import numpy.typing as npt

from fleetwatch.planner._ellipse import classify, shortest_routes
from fleetwatch.planner.fast import solve_fast
from fleetwatch.planner.instance import PlanningInstance
from fleetwatch.planner.milp import solve_milp
from fleetwatch.planner.options import PlannerOptions
from fleetwatch.planner.result import PlanResult, RouteStatus
from fleetwatch.planner.validate import evaluate_routes, validate_routes

__all__ = ["plan"]

_DEFAULT_OPTIONS = PlannerOptions()

IntArray = npt.NDArray[np.int64]


def plan(
    instance: PlanningInstance, options: PlannerOptions = _DEFAULT_OPTIONS, *, seed: int = 0
) -> PlanResult:
    """Plan the routes of one cluster.

    Parameters
    ----------
    instance
        The cluster's planning instance.
    options
        Planner choice and settings (default: the fast planner).
    seed
        Seed of any randomised choice of a planner (HiGHS's ``random_seed``).

    Returns
    -------
    PlanResult
        Valid routes for every drone (never an exception for a well-formed instance),
        the re-evaluated objective and the solver's status, bound, gap and times.
        When the planner fails, times out without a solution or returns an invalid
        route, the drones fly their shortest paths, with status ``fallback`` and the
        reason in ``fallback_reason``.
    """
    opts = options
    t0, c0 = time.perf_counter(), time.process_time()
    if not instance.drones:
        return PlanResult(routes=[], status=RouteStatus.EMPTY, planner=opts.planner)
    base_routes = shortest_routes(instance)
    labels = classify(instance, base_routes)
    fixed = {k: base_routes[k] for k, lab in enumerate(labels) if lab}

    if opts.planner == "shortest" or len(fixed) == len(labels):
        status = RouteStatus.SHORTEST if opts.planner == "shortest" else _overall(labels)
        res = PlanResult(routes=base_routes, status=status, planner=opts.planner)
    else:
        try:
            res = _solve(instance, opts, seed, fixed, t0)
        except Exception as exc:  # never trust a planner, not even to return
            res = PlanResult(
                routes=base_routes,
                status=RouteStatus.FALLBACK,
                planner=opts.planner,
                fallback_reason=f"planner failed: {exc.__class__.__name__}: {exc}",
            )
    res.drone_status = [lab or res.status for lab in labels]

    # Never trust a planner: re-validate and re-evaluate on the full instance.
    why = _invalid(instance, res.routes, labels, base_routes)
    if why:
        res = PlanResult(
            routes=base_routes,
            status=RouteStatus.FALLBACK,
            planner=res.planner,
            objective_planned=res.objective_planned,
            best_bound=res.best_bound,
            n_vars=res.n_vars,
            n_cons=res.n_cons,
            fallback_reason=f"planner returned an invalid route for {why}",
            drone_status=[lab or RouteStatus.FALLBACK for lab in labels],
            extra=res.extra,
        )
    res.objective = evaluate_routes(instance, res.routes)
    res.settle_gap(opts.mip_rel_gap, relaxed_model=res.planner == "milp" and opts.timing == "paper")
    res.wall_s = time.perf_counter() - t0
    res.cpu_s = time.process_time() - c0
    return res


def _solve(
    instance: PlanningInstance, opts: PlannerOptions, seed: int, fixed: dict[int, IntArray], t0: float
) -> PlanResult:
    """Dispatch on the planner name (:data:`fleetwatch.planner.options.PLANNERS`).

    The MILP's time limit counts from ``t0``, the start of :func:`plan`; the fast
    planner gets no clock at all, so its routes never depend on the machine's load.
    """
    if opts.planner == "milp":
        return solve_milp(instance, opts, seed=seed, fixed=fixed, started=t0)
    if opts.planner == "fast":
        return solve_fast(instance, opts, seed=seed, fixed=fixed)
    if opts.planner == "exact":
        # The exact search takes the whole cluster and gives drones without a choice
        # their shortest route itself (the fixed ones here).
        from fleetwatch.planner.exact import solve_exact

        return solve_exact(
            instance,
            time_limit_s=opts.time_limit_s,
            rel_gap=opts.mip_rel_gap,
            node_limit=opts.node_limit or None,
            warm_start=opts.warm_start,
        )
    raise ValueError(f"no solver for planner {opts.planner!r}")


def _invalid(
    instance: PlanningInstance, routes: list[IntArray], labels: list[str], base: list[IntArray]
) -> str:
    """Why the routes cannot be flown (``""`` if they can): one per drone, planned drones
    valid within budget, fixed drones on their shortest path."""
    if len(routes) != len(instance.drones):
        return f"the cluster: {len(routes)} routes for {len(instance.drones)} drones"
    checks = validate_routes(instance, routes)
    for k, (c, lab) in enumerate(zip(checks, labels, strict=True)):
        route = np.asarray(routes[k])
        if lab and not np.array_equal(route, base[k]):
            return f"drone {k}: a fixed ({lab}) drone must fly its shortest path"
        if not lab and not c.ok:
            return f"drone {k}: {c.problem}"
    return ""


def _overall(labels: list[str]) -> str:
    for lab in (RouteStatus.UNREACHABLE, RouteStatus.OVER_BUDGET):
        if lab in labels:
            return lab
    return RouteStatus.TRIVIAL
