"""Test doubles for the sweep runner: cheap, deterministic stand-ins for the simulator.

They are module-level functions so that worker processes (forkserver, Ray) can import
them by name. None of them simulates anything: the "metrics" are arithmetic on the seed
and the strategy, chosen so that means and intervals can be computed by hand.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path
from typing import Any

from fleetwatch.params import STRATEGIES, Parameters

__all__ = ["CRASH_MARKER_ENV", "crash_once_run", "failing_run", "fake_run", "slow_run"]

CRASH_MARKER_ENV = "FLEETWATCH_TEST_CRASH_MARKER"
"""Environment variable naming the marker file of :func:`crash_once_run`."""


def fake_run(params: Parameters, strategy: str) -> dict[str, Any]:
    """Metrics from the seed: ``total_info_gain = 1000 + 100·strategy index + 10·seed``, etc.

    ``coverage_pct = 40 + 5·strategy index + seed²`` (a non-constant difference between
    strategies) and ``planner_calls = n_drones·(strategy index)``.
    """
    i = STRATEGIES.index(strategy)
    s = params.seed
    return {
        "total_info_gain": 1000.0 + 100.0 * i + 10.0 * s,
        "coverage_pct": 40.0 + 5.0 * i + float(s * s),
        "aoi_pct": 70.0 - 2.0 * i,
        "delivery_delay_pct": 0.0 if i == 0 else 20.0 + i + 0.5 * s,
        "planner_calls": params.fleet.n_drones * i,
        "cpu_s_per_call": 0.0,
        "parcels_delivered": params.demand.n_parcels,
        "parcels_refused": 0,
        "horizon_s": 3600.0,
        "horizon_cap_hit": False,
        "fallbacks": {"time_limit": i} if i else {},
        "largest_cluster": 1,
        "min_battery_pct": 20.0,
        "wall_s": 0.0,
        "budget_overruns": 0,
        "invariant_violations": 0,
    }


def failing_run(params: Parameters, strategy: str) -> dict[str, Any]:
    """Like :func:`fake_run` but raises ``ValueError`` for seed 2."""
    if params.seed == 2:
        raise ValueError(f"planted failure for seed 2 ({strategy})")
    return fake_run(params, strategy)


def slow_run(params: Parameters, strategy: str) -> dict[str, Any]:
    """:func:`fake_run` after sleeping 0.4 s (long enough to be interrupted)."""
    time.sleep(0.4)
    return fake_run(params, strategy)


def crash_once_run(params: Parameters, strategy: str) -> dict[str, Any]:
    """Kill its own worker process (SIGKILL) for seed 3 while the marker file is absent.

    The marker (path in ``$FLEETWATCH_TEST_CRASH_MARKER``) is created before dying, so
    the run succeeds when the sweep is resumed. Without the variable it never crashes.
    """
    marker = os.environ.get(CRASH_MARKER_ENV)
    if marker and params.seed == 3 and not Path(marker).exists():
        Path(marker).write_text("crashed once\n", encoding="utf-8")
        os.kill(os.getpid(), signal.SIGKILL)
    return fake_run(params, strategy)
