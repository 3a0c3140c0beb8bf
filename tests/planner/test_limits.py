"""Solver limits: the MILP's time limit covers the whole call, the warm start stops at
the deadline, a HiGHS solve past its limit is abandoned, and a node limit is
deterministic (docs/planner.md, "Time and work limits")."""

from __future__ import annotations

import importlib
import subprocess
import sys
import threading
import time
from typing import Any

import numpy as np
import pytest

from fleetwatch.network import eixample_network
from fleetwatch.planner import PlannerOptions, plan
from fleetwatch.planner.examples import random_cluster_instance
from fleetwatch.planner.fast import solve_fast
from fleetwatch.planner.instance import PlanningInstance
from fleetwatch.planner.milp import POST_RESERVE_S, solve_milp
from fleetwatch.planner.result import RouteStatus
from fleetwatch.planner.validate import validate_routes

MILP = PlannerOptions(planner="milp", time_limit_s=20.0)
MILP_MODULE = importlib.import_module("fleetwatch.planner.milp")


def _assert_valid(inst: PlanningInstance, routes: list[Any]) -> None:
    assert all(c.ok for c in validate_routes(inst, routes))


def test_highs_gets_what_the_build_and_warm_start_leave(eixample_cluster2: PlanningInstance) -> None:
    """The time HiGHS is given shrinks by the build and warm-start time, and the call
    ends near its limit (generous margin: the timing goal is in the benchmarks)."""
    limit = 0.2
    t = time.perf_counter()
    res = plan(eixample_cluster2, PlannerOptions(planner="milp", time_limit_s=limit))
    wall = time.perf_counter() - t
    e = res.extra
    assert e["highs_time_limit_s"] <= limit - e["build_s"] - e["warm_start_s"] - POST_RESERVE_S + 1e-9
    assert wall <= limit + 1.0
    assert res.status in (RouteStatus.FEASIBLE, RouteStatus.OPTIMAL)
    _assert_valid(eixample_cluster2, res.routes)


def test_no_time_left_skips_highs_and_flies_the_warm_start(tiny2: PlanningInstance) -> None:
    """A limit already used up: no beam search, no HiGHS, an honest status and reason."""
    for t in threading.enumerate():  # a solve abandoned by an earlier test would be reported first
        if t.name == "fleetwatch-highs":
            t.join(timeout=60.0)
    res = solve_milp(tiny2, MILP, started=time.perf_counter() - 30.0)
    assert res.extra["highs_status"] == "Not run: no time left"
    assert res.extra["highs_time_limit_s"] == 0.0
    assert res.status == RouteStatus.FEASIBLE and res.extra["chosen"] in ("warm_start", "shortest")
    assert "not run" in res.extra["milp_problem"]
    _assert_valid(tiny2, res.routes)
    paper = solve_milp(
        tiny2, PlannerOptions(planner="milp", fallback="paper"), started=time.perf_counter() - 30.0
    )
    assert paper.status == RouteStatus.FALLBACK and "no time left" in (paper.fallback_reason or "")


def test_fast_planner_stops_at_its_deadline(eixample_cluster2: PlanningInstance) -> None:
    """With a deadline in the past the fast planner runs no beam search and returns
    valid routes; without one its search runs and says it was not stopped."""
    stopped = solve_fast(eixample_cluster2, deadline=time.perf_counter() - 1.0)
    assert stopped.extra["stopped_at_deadline"] and stopped.extra["beam_passes"] == 0
    _assert_valid(eixample_cluster2, stopped.routes)
    free = solve_fast(eixample_cluster2)
    assert not free.extra["stopped_at_deadline"] and free.extra["beam_passes"] > 0
    assert free.objective >= stopped.objective


class _SlowHighs:
    """A HiGHS double whose ``run`` ignores the time limit (sleeps, like a long
    uninterruptible presolve)."""

    def __init__(self, real: Any, sleep_s: float) -> None:
        self._real = real
        self._sleep_s = sleep_s

    def __getattr__(self, name: str) -> Any:
        return getattr(self._real, name)

    def run(self) -> Any:
        time.sleep(self._sleep_s)
        return self._real.run()


def test_a_solve_past_its_limit_is_abandoned(
    tiny2: PlanningInstance, monkeypatch: pytest.MonkeyPatch
) -> None:
    """HiGHS not back by its limit: the call returns anyway, with the warm start and
    the status saying so; nothing of the abandoned solve is used, and the next call
    starts no second solve beside it."""
    real = MILP_MODULE._new_highs
    monkeypatch.setattr(MILP_MODULE, "_new_highs", lambda: _SlowHighs(real(), 1.5))
    t = time.perf_counter()
    res = plan(tiny2, PlannerOptions(planner="milp", time_limit_s=0.3))
    assert time.perf_counter() - t < 1.2
    assert res.extra["highs_status"] == "Abandoned at the time limit"
    assert res.extra["mip_nodes"] is None and res.best_bound is None
    assert res.status == RouteStatus.FEASIBLE and res.extra["chosen"] in ("warm_start", "shortest")
    _assert_valid(tiny2, res.routes)
    nxt = plan(tiny2, PlannerOptions(planner="milp", time_limit_s=0.3))
    assert nxt.extra["highs_status"] == "Not run: an abandoned solve is still running"
    _assert_valid(tiny2, nxt.routes)
    for t in threading.enumerate():  # leave no solve running for the next test
        if t.name == "fleetwatch-highs":
            t.join()


def test_node_limit_one_returns_within_the_time_limit(eixample_cluster2: PlanningInstance) -> None:
    """Node limit 1 with a short time limit: back near the limit (HiGHS's root is not
    bounded by the node count, the time limit bounds it), valid routes, honest status."""
    t = time.perf_counter()
    res = plan(eixample_cluster2, PlannerOptions(planner="milp", node_limit=1, time_limit_s=1.0))
    assert time.perf_counter() - t <= 1.0 + 1.0
    _assert_valid(eixample_cluster2, res.routes)
    assert res.status in (RouteStatus.FEASIBLE, RouteStatus.OPTIMAL)
    if res.status == RouteStatus.FEASIBLE:
        assert res.extra["highs_status"] != "Optimal" or res.extra.get("objective_mismatch")
    else:
        assert res.gap is not None and res.gap <= 1e-4 + 1e-9


def _signature(res: Any) -> tuple[Any, ...]:
    return (
        [list(map(int, r)) for r in res.routes],
        res.objective,
        res.objective_planned,
        res.best_bound,
        res.extra["mip_nodes"],
        res.extra["highs_status"],
    )


def test_node_limit_results_do_not_depend_on_load() -> None:
    """The same MILP under a node limit (time limit far away) twice, the second time
    while another process keeps a core busy: identical routes, objective and bound."""
    inst = random_cluster_instance(eixample_network(), np.random.default_rng(1), k=2, trip_m=(500.0, 900.0))
    opts = PlannerOptions(planner="milp", node_limit=2, time_limit_s=120.0)
    first = plan(inst, opts, seed=3)
    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        second = plan(inst, opts, seed=3)
    finally:
        busy.kill()
        busy.wait()
    assert first.extra["highs_status"] not in ("Time limit reached", "Abandoned at the time limit")
    assert _signature(first) == _signature(second)
