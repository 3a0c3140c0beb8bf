"""Independent route validator and reward evaluator.

Shares no code with any planner: it reads only the instance and the node routes.
Timing is constant speed: drone ``k`` is at its origin at ``T_curr + Δt_k`` and at each
later node after the flown time; a segment is scanned when a drone reaches the end of
the arc (``t_j``), and with several visits the earliest counts (the paper's earliest-scan
rule, constraints 2g–2h). The reward of a segment is
``min(β ω (t_scan − B), R^max)`` clipped at zero, with ``B`` the instance's belief.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from fleetwatch.planner.instance import PlanningInstance

__all__ = ["RouteCheck", "evaluate_routes", "scan_times", "validate_routes"]

BUDGET_TOL_S = 1e-6
"""A route within ``budget_s + BUDGET_TOL_S`` seconds is within budget (float sums)."""


@dataclass(frozen=True)
class RouteCheck:
    """Validation of one route: ``ok`` and, if not, why."""

    ok: bool
    problem: str = ""
    flown_s: float = 0.0


def _route_arcs(instance: PlanningInstance, route: npt.NDArray[np.int64]) -> npt.NDArray[np.int64]:
    net = instance.network
    if route.shape[0] < 2:
        return np.empty(0, dtype=np.int64)
    return net.arcs_between(route[:-1], route[1:])


def validate_routes(
    instance: PlanningInstance, routes: Sequence[npt.ArrayLike], *, check_budget: bool = True
) -> list[RouteCheck]:
    """Check every route: simple path ``O'_k → D_k`` over existing arcs within budget.

    Parameters
    ----------
    instance
        The planning instance.
    routes
        One node sequence per drone, in the instance's order.
    check_budget
        Also require flown time ≤ ``budget_s`` (skip for over-budget shortest paths).

    Returns
    -------
    list of RouteCheck
        One per drone.
    """
    if len(routes) != len(instance.drones):
        return [RouteCheck(False, f"{len(routes)} routes for {len(instance.drones)} drones")] * max(
            1, len(instance.drones)
        )
    out = []
    for d, r in zip(instance.drones, routes, strict=True):
        route = np.asarray(r, dtype=np.int64)
        if route.ndim != 1 or route.shape[0] == 0:
            out.append(RouteCheck(False, "empty route"))
            continue
        if route[0] != d.origin:
            out.append(RouteCheck(False, f"starts at {route[0]}, not at origin {d.origin}"))
            continue
        if route[-1] != d.destination:
            out.append(RouteCheck(False, f"ends at {route[-1]}, not at destination {d.destination}"))
            continue
        if np.unique(route).shape[0] != route.shape[0]:
            out.append(RouteCheck(False, "visits a node twice (not a simple path)"))
            continue
        if np.any((route < 0) | (route >= instance.network.n_nodes)):
            out.append(RouteCheck(False, "names a node outside the network"))
            continue
        arcs = _route_arcs(instance, route)
        if np.any(arcs < 0):
            k = int(np.flatnonzero(arcs < 0)[0])
            out.append(RouteCheck(False, f"no arc {route[k]}->{route[k + 1]}"))
            continue
        flown = float(instance.network.arc_length_m[arcs].sum() / instance.speed_mps)
        if check_budget and flown > d.budget_s + BUDGET_TOL_S:
            out.append(RouteCheck(False, f"flies {flown:.3f} s > budget {d.budget_s:.3f} s", flown))
            continue
        out.append(RouteCheck(True, "", flown))
    return out


def scan_times(instance: PlanningInstance, routes: Sequence[npt.ArrayLike]) -> npt.NDArray[np.float64]:
    """Earliest planned scan time (global clock) per segment; ``inf`` where unvisited."""
    net = instance.network
    first = np.full(net.n_segments, np.inf)
    for d, r in zip(instance.drones, routes, strict=True):
        route = np.asarray(r, dtype=np.int64)
        arcs = _route_arcs(instance, route)
        if arcs.size == 0:
            continue
        t_arrive = instance.t_now_s + d.offset_s + np.cumsum(net.arc_length_m[arcs]) / instance.speed_mps
        np.minimum.at(first, arcs // 2, t_arrive)
    return first


def evaluate_routes(instance: PlanningInstance, routes: Sequence[npt.ArrayLike]) -> float:
    """Total reward of the routes under constant-speed timing and earliest scan.

    Parameters
    ----------
    instance
        The planning instance (belief, β, ω, R^max, T_curr, speed).
    routes
        One node sequence per drone.

    Returns
    -------
    float
        ``Σ_s min(β_s ω_s (t_scan,s − B_s), R^max_s)⁺`` over visited segments.
    """
    t = scan_times(instance, routes)
    seen = np.isfinite(t)
    info = instance.info
    age = np.maximum(t[seen] - instance.last_visit[seen], 0.0)
    # Eq. 1 written out again on purpose: the judge of every planner shares no code with them.
    return float(np.minimum(info.beta[seen] * info.length_m[seen] * age, info.r_max[seen]).sum())
