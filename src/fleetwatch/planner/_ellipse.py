"""The planners' shared geometry: the ellipse pruning, the tolerances, the shortest paths.

One home for what the pre-solve classification, the fast planner and the MILP must
agree on:

- :func:`ellipse` — the arcs a drone can fly within its budget,
  ``d(O', i) + τ_ij + d(j, D) ≤ B`` (in seconds), never into ``O'`` nor out of ``D``;
- :data:`ELLIPSE_TOL_S` — the slack on the budget inside the planners' models;
- :data:`BUDGET_TOL_S` — the validator's acceptance tolerance (re-exported);
- :func:`shortest_routes` — the shortest-path baseline of every drone;
- :func:`classify` — which drones need no solve (``trivial``, ``over_budget``,
  ``unreachable``).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from fleetwatch.planner.instance import PlanningInstance
from fleetwatch.planner.result import RouteStatus
from fleetwatch.planner.validate import BUDGET_TOL_S

__all__ = ["BUDGET_TOL_S", "ELLIPSE_TOL_S", "classify", "ellipse", "shortest_routes"]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]

ELLIPSE_TOL_S = 1e-7
"""Slack (s) on a budget in the ellipse test and in the planners' own budget checks:
budgets are often an exact multiple of block times, so sums of arc times in another
order must not drop a route that fits; and it is ten times below :data:`BUDGET_TOL_S`,
so a route a planner accepts always passes the validator."""


def ellipse(inst: PlanningInstance, k: int) -> tuple[IntArray, FloatArray, FloatArray]:
    """Ellipse of drone ``k``: its kept arcs and every node's distances in seconds.

    Arc ``(i, j)`` is kept iff ``d(O', i) + τ_ij + d(j, D) ≤ budget + ELLIPSE_TOL_S``,
    ``j ≠ O'`` and ``i ≠ D`` (a simple path never enters its origin nor leaves its
    destination).

    Returns
    -------
    tuple
        ``(arcs, d_o, d_d)``: sorted kept arc indices; time from ``O'`` to every node
        and from every node to ``D`` (``inf`` where unreachable).
    """
    net = inst.network
    d = inst.drones[k]
    v = inst.speed_mps
    sp = net.shortest_paths
    d_o = sp.row_m(d.origin) / v
    d_d = sp.row_m(d.destination) / v
    tail, head = net.arc_tail, net.arc_head
    through = d_o[tail] + net.arc_length_m / v + d_d[head]
    keep = (through <= d.budget_s + ELLIPSE_TOL_S) & (head != d.origin) & (tail != d.destination)
    return np.flatnonzero(keep).astype(np.int64), d_o, d_d


def shortest_routes(instance: PlanningInstance) -> list[IntArray]:
    """Shortest path of every drone (``[origin]`` where the destination is unreachable)."""
    sp = instance.network.shortest_paths
    out = []
    for d in instance.drones:
        if d.origin == d.destination or not np.isfinite(sp.dist_m(d.origin, d.destination)):
            out.append(np.array([d.origin], dtype=np.int64))
        else:
            out.append(sp.path(d.origin, d.destination))
    return out


def classify(instance: PlanningInstance, routes: list[IntArray]) -> list[str]:
    """Per-drone label before solving: ``""`` (to plan) or a :class:`RouteStatus`.

    Parameters
    ----------
    instance
        The cluster.
    routes
        Its :func:`shortest_routes`.

    Returns
    -------
    list of str
        ``trivial`` (at the destination, or no arc off the shortest path lies in the
        ellipse), ``over_budget`` (even the shortest path exceeds the budget by more
        than :data:`BUDGET_TOL_S`), ``unreachable``, or ``""``.
    """
    net = instance.network
    sp = net.shortest_paths
    labels = []
    for k, (d, route) in enumerate(zip(instance.drones, routes, strict=True)):
        dist = sp.dist_m(d.origin, d.destination)
        if d.origin == d.destination:
            labels.append(RouteStatus.TRIVIAL)
        elif not np.isfinite(dist):
            labels.append(RouteStatus.UNREACHABLE)
        elif dist / instance.speed_mps > d.budget_s + BUDGET_TOL_S:
            labels.append(RouteStatus.OVER_BUDGET)
        else:
            # A choice exists only if an arc off the chosen shortest path lies in the
            # ellipse (another shortest path of equal length is a choice too: it may
            # see other segments).
            fits = np.zeros(net.n_arcs, dtype=bool)
            fits[ellipse(instance, k)[0]] = True
            fits[net.arcs_between(route[:-1], route[1:])] = False
            labels.append("" if np.any(fits) else RouteStatus.TRIVIAL)
    return labels
