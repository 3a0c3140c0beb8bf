"""Planner options and results."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from fleetwatch._errors import ConfigError

__all__ = ["PLANNERS", "PlanResult", "PlannerOptions", "RouteStatus"]

PLANNERS = ("milp", "fast", "shortest", "exact")
TIMINGS = ("paper", "exact")
FALLBACKS = ("paper", "incumbent")
FAST_EFFORTS = ("default", "thorough")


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


@dataclass(frozen=True)
class PlannerOptions:
    """How to plan.

    Attributes
    ----------
    planner
        ``milp`` (the paper's MILP on HiGHS), ``fast`` (heuristic) or ``shortest``.
    timing
        MILP arrival-time model: ``exact`` (arrival = flown time) or ``paper``
        (only bounded below, as written in the paper).
    time_limit_s
        Wall-clock limit of one MILP solve.
    mip_rel_gap
        Relative gap at which HiGHS stops and reports optimal.
    threads
        HiGHS threads.
    node_limit
        Deterministic work limit (branch-and-bound nodes); ``None`` for none.
    fallback
        ``paper``: shortest paths unless proven optimal (Algorithm 1);
        ``incumbent``: best feasible solution found, else shortest paths.
    warm_start
        Give the MILP a starting solution (the fast planner's).
    seed
        Seed of any randomised choice in a planner.
    fast_effort
        Fast planner effort: ``default`` (the benchmarked ≤ 50 ms setting) or
        ``thorough`` (for K = 3 also a reversed drone order and a kick; about twice the
        time, p90 gap to the MILP 2.3 % → 0.25 % on the 805-node grid; see
        ``docs/fast-planner.md``).
    """

    planner: str = "fast"
    timing: str = "exact"
    time_limit_s: float = 30.0
    mip_rel_gap: float = 1e-4
    threads: int = 1
    node_limit: int | None = None
    fallback: str = "incumbent"
    warm_start: bool = True
    seed: int = 0
    fast_effort: str = "default"

    def __post_init__(self) -> None:
        if self.fast_effort not in FAST_EFFORTS:
            raise ConfigError(f"unknown fast_effort {self.fast_effort!r}; use default or thorough")
        if self.planner not in PLANNERS:
            raise ConfigError(f"unknown planner {self.planner!r}; use one of {', '.join(PLANNERS)}")
        if self.timing not in TIMINGS:
            raise ConfigError(f"unknown timing {self.timing!r}; use paper or exact")
        if self.fallback not in FALLBACKS:
            raise ConfigError(f"unknown fallback {self.fallback!r}; use paper or incumbent")
        if not self.time_limit_s > 0:
            raise ConfigError(f"time limit must be positive, got {self.time_limit_s}")
        if not 0 <= self.mip_rel_gap < 1:
            raise ConfigError(f"mip_rel_gap must be in [0, 1), got {self.mip_rel_gap}")
        if self.threads < 1:
            raise ConfigError(f"threads must be ≥ 1, got {self.threads}")
        if self.node_limit is not None and self.node_limit < 1:
            raise ConfigError(f"node_limit must be ≥ 1, got {self.node_limit}")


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
