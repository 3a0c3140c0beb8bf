"""Exact reference by enumeration, for tiny instances only.

Lists every simple path ``O'_k → D_k`` within each drone's budget and tries every
combination, scoring each with the independent evaluator. Exponential: meant for
graphs of a dozen nodes, to check that the MILP finds the true optimum and that the
fast planner never claims more than it.
"""

from __future__ import annotations

import itertools

import numpy as np
import numpy.typing as npt

from fleetwatch.planner._ellipse import ELLIPSE_TOL_S
from fleetwatch.planner.instance import PlanningInstance
from fleetwatch.planner.validate import evaluate_routes

__all__ = ["enumerate_optimum", "simple_paths_within_budget"]

IntArray = npt.NDArray[np.int64]


def simple_paths_within_budget(
    instance: PlanningInstance, k: int, *, max_paths: int = 200_000
) -> list[IntArray]:
    """Every simple path of drone ``k`` whose flown time fits its budget."""
    net = instance.network
    d = instance.drones[k]
    speed = instance.speed_mps
    to_dest = net.shortest_paths.row_m(d.destination) / speed
    # The planners' own slack on a budget, so the oracle enumerates the same route set.
    budget = d.budget_s + ELLIPSE_TOL_S
    out: list[IntArray] = []
    path = [d.origin]
    on_path = {d.origin}

    def dfs(node: int, used: float) -> None:
        if len(out) >= max_paths:
            raise ValueError("too many paths to enumerate; use a smaller instance")
        if node == d.destination:
            out.append(np.array(path, dtype=np.int64))
            return
        for a in net.arcs_out_of(node):
            j = int(net.arc_head[a])
            t = used + net.arc_length_m[a] / speed
            if j in on_path or t + to_dest[j] > budget:
                continue
            path.append(j)
            on_path.add(j)
            dfs(j, t)
            path.pop()
            on_path.discard(j)

    dfs(d.origin, 0.0)
    return out


def enumerate_optimum(instance: PlanningInstance) -> tuple[float, list[IntArray]]:
    """The true optimum of a tiny instance and routes that reach it.

    Returns
    -------
    tuple
        ``(best reward, routes)``; the reward is evaluated by
        :func:`fleetwatch.planner.validate.evaluate_routes`.
    """
    options = [simple_paths_within_budget(instance, k) for k in range(len(instance.drones))]
    if any(not o for o in options):
        raise ValueError("a drone has no path within its budget")
    best = -np.inf
    best_routes: list[IntArray] = []
    for combo in itertools.product(*options):
        v = evaluate_routes(instance, list(combo))
        if v > best + 1e-12:
            best, best_routes = v, list(combo)
    return float(best), best_routes
