"""Planner results and their status labels."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["PlanResult", "RouteStatus"]


class RouteStatus:
    """Labels of :attr:`PlanResult.status` (plain strings, for logs and JSON)."""

    OPTIMAL = "optimal"  # proven optimal (within the relative gap)
    FEASIBLE = "feasible"  # a feasible solution, optimality not proven (limit reached)
    HEURISTIC = "heuristic"  # the fast planner's answer (no bound)
    SHORTEST = "shortest"  # shortest paths by request (planner "shortest")
    FALLBACK = "fallback"  # shortest paths because the solver gave nothing usable
    TRIVIAL = "trivial"  # no solve needed (at destination, no slack)
    EMPTY = "empty"  # no drone to plan
    UNREACHABLE = "unreachable"  # a destination cannot be reached at all
    OVER_BUDGET = "over_budget"  # even the shortest path exceeds a drone's budget


@dataclass
class PlanResult:
    """What a planner returns for one instance.

    Attributes
    ----------
    routes
        One node path per drone (same order as the instance's drones), each from
        ``origin`` to ``destination``. Always present and valid, whatever happened.
    status
        A :class:`RouteStatus` label.
    planner
        Which planner produced the routes.
    objective
        Reward of the routes re-evaluated by the independent validator.
    objective_planned
        Objective the solver reported (``None`` if none); never trusted.
    best_bound
        Proven upper bound on the optimum (MILP only).
    gap
        Relative gap ``(bound − objective) / max(|objective|, 1e-9)``.
    wall_s, cpu_s
        Wall-clock and CPU time of the call.
    n_vars, n_cons
        Model size (MILP).
    fallback_reason
        Why shortest paths were used instead of a solution, if they were.
    drone_status
        Per-drone labels (e.g. ``trivial`` for a drone with no slack).
    extra
        Planner-specific diagnostics (nodes explored, iterations...).
    """

    routes: list[npt.NDArray[np.int64]]
    status: str
    planner: str
    objective: float = 0.0
    objective_planned: float | None = None
    best_bound: float | None = None
    gap: float | None = None
    wall_s: float = 0.0
    cpu_s: float = 0.0
    n_vars: int = 0
    n_cons: int = 0
    fallback_reason: str | None = None
    drone_status: list[str] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)

    def settle_gap(self, mip_rel_gap: float, *, relaxed_model: bool = False) -> None:
        """Set :attr:`gap` from :attr:`best_bound` and :attr:`objective`; keep
        ``optimal`` only if the bound backs it within ``mip_rel_gap``.

        ``optimal`` promises that the routes are proven within the relative gap of the
        optimum of the whole cluster's model, so the gap must agree; a solver's claim
        the numbers do not back becomes ``feasible``, with the gap found in
        ``extra["unconfirmed_optimal_gap"]``. With ``relaxed_model`` (the MILP's paper
        timing, whose planned reward may exceed what its routes earn) the check is
        against the model's own objective :attr:`objective_planned`; :attr:`gap`
        stays the gap to the re-evaluated objective and may exceed ``mip_rel_gap`` by
        that overstatement.
        """
        if self.best_bound is None:
            self.gap = None
            return
        self.gap = _rel_gap(self.best_bound, self.objective)
        check = self.gap
        if relaxed_model and self.objective_planned is not None:
            check = _rel_gap(self.best_bound, self.objective_planned)
        # HiGHS measures its gap relative to the larger of bound and objective; ours is
        # relative to the objective, hence the 1 / (1 − g) and a rounding allowance.
        limit = mip_rel_gap / (1.0 - mip_rel_gap) + 1e-7
        if self.status == RouteStatus.OPTIMAL and check > limit:
            self.status = RouteStatus.FEASIBLE
            self.extra["unconfirmed_optimal_gap"] = check

    def to_json_dict(self) -> dict[str, Any]:
        """Plain dictionary for JSON output."""
        return {
            "status": self.status,
            "planner": self.planner,
            "objective": self.objective,
            "objective_planned": self.objective_planned,
            "best_bound": self.best_bound,
            "gap": self.gap,
            "wall_s": self.wall_s,
            "cpu_s": self.cpu_s,
            "n_vars": self.n_vars,
            "n_cons": self.n_cons,
            "fallback_reason": self.fallback_reason,
            "drone_status": list(self.drone_status),
            "routes": [[int(v) for v in r] for r in self.routes],
            "extra": self.extra,
        }


def _rel_gap(bound: float, value: float) -> float:
    return max(0.0, bound - value) / max(abs(value), 1e-9)
