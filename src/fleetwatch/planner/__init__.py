"""Cooperative detour planning (paper Section II-C and Algorithm 1).

The face of the planner package: :func:`plan` (:mod:`fleetwatch.planner.plan`) is the
one entry point; :class:`PlannerOptions` (:mod:`fleetwatch.planner.options`) says how to
plan; :class:`PlanningInstance` and :class:`DroneTask` describe a cluster; every result
is a :class:`PlanResult` whose routes the independent validator
(:mod:`fleetwatch.planner.validate`) has checked.
"""

from __future__ import annotations

from fleetwatch.planner._ellipse import shortest_routes as shortest_routes
from fleetwatch.planner.instance import DroneTask as DroneTask
from fleetwatch.planner.instance import PlanningInstance as PlanningInstance
from fleetwatch.planner.options import PLANNERS as PLANNERS
from fleetwatch.planner.options import FastSettings as FastSettings
from fleetwatch.planner.options import MilpSettings as MilpSettings
from fleetwatch.planner.options import PlannerOptions as PlannerOptions
from fleetwatch.planner.plan import plan as plan
from fleetwatch.planner.result import PlanResult as PlanResult
from fleetwatch.planner.result import RouteStatus as RouteStatus
from fleetwatch.planner.validate import evaluate_routes as evaluate_routes
from fleetwatch.planner.validate import validate_routes as validate_routes

__all__ = [
    "PLANNERS",
    "DroneTask",
    "FastSettings",
    "MilpSettings",
    "PlanResult",
    "PlannerOptions",
    "PlanningInstance",
    "RouteStatus",
    "evaluate_routes",
    "plan",
    "shortest_routes",
    "validate_routes",
]
