"""Pinned results: a small scenario's exact metrics and logs, recorded from the simulator
before it was split into state, loop, strategies and recorder.

Any change to these values is a change in behaviour, not a refactoring: re-pin only
together with a documented behaviour change.

Re-pinned once (2026-12-16) because the fast planner changed: two-drone clusters are
now planned from both drone orders (``FastSettings.n_orders_k2 = 2``,
``docs/fast-planner.md``), which changes some of its routes. ``decentralized``: total
info gain 3135.5070947645286 → 2947.9062052251766, AoI 36.3803192867563 % →
40.00071116432694 %, planner calls 32 → 33, log digest 02c26b35… → 4db9af9d…;
``centralized``: same metrics, log digest a6b28fa0… → 756d9fb0…; ``shortest`` and
``distributed`` (one-drone clusters) unchanged. The beam's speed-ups alone leave every
value here unchanged (checked with ``n_orders_k2 = 1``).
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np
import pytest

from fleetwatch import Parameters
from fleetwatch.network import RoadNetwork
from fleetwatch.params import STRATEGIES
from fleetwatch.sim import simulate

TIMING_COLUMNS = {("planner_calls", "cpu_s"), ("planner_calls", "wall_s")}
# Columns added after the values were pinned (checked separately below).
NEW_COLUMNS = {("parcels", "refused")}

PINNED: dict[str, tuple[dict[str, Any], str]] = {
    "shortest": (
        {
            "total_info_gain": 1780.9440864842693,
            "coverage_pct": 73.33333333333333,
            "aoi_pct": 57.619341637917344,
            "delivery_delay_pct": -3.609105959416382e-15,
            "planner_calls": 0,
            "parcels_delivered": 12,
            "horizon_s": 526.0374944088361,
            "largest_cluster": 1,
            "min_battery_pct": 20.59754446671255,
        },
        "c30a79e10ceed1eb61e51548045b19d8b30e885213c4b48079f4fc95a2d7ed4b",
    ),
    "distributed": (
        {
            "total_info_gain": 2624.8684827555894,
            "coverage_pct": 83.33333333333334,
            "aoi_pct": 48.32908639132973,
            "delivery_delay_pct": 23.41269841269842,
            "planner_calls": 12,
            "parcels_delivered": 12,
            "horizon_s": 601.0374944088361,
            "largest_cluster": 1,
            "min_battery_pct": 18.497544466712554,
        },
        "fca378b41f9231c52250e5d667470a2bb746f7ae789e9f25c0a3b3a3746d87e1",
    ),
    "decentralized": (
        {
            "total_info_gain": 2947.9062052251766,
            "coverage_pct": 100.0,
            "aoi_pct": 40.00071116432694,
            "delivery_delay_pct": 23.41269841269842,
            "planner_calls": 33,
            "parcels_delivered": 12,
            "horizon_s": 601.0374944088361,
            "largest_cluster": 6,
            "min_battery_pct": 18.497544466712554,
        },
        "4db9af9dac4c8d82b4d6ff1c2d2af577ef7689181e8c3cda872e48f643830a61",
    ),
    "centralized": (
        {
            "total_info_gain": 3092.9876026218926,
            "coverage_pct": 98.33333333333333,
            "aoi_pct": 37.470931262915,
            "delivery_delay_pct": 23.41269841269842,
            "planner_calls": 19,
            "parcels_delivered": 12,
            "horizon_s": 601.0374944088361,
            "largest_cluster": 6,
            "min_battery_pct": 18.497544466712554,
        },
        "756d9fb00a11f1e29eb54a77e388c44be9106a0167dfae9f62fe51a557064dcd",
    ),
}


def tables_digest(tables: dict[str, dict[str, Any]]) -> str:
    """SHA-256 of every log column (measured timings left out), by table and column name."""
    h = hashlib.sha256()
    for name in sorted(tables):
        for col in sorted(tables[name]):
            if (name, col) in TIMING_COLUMNS | NEW_COLUMNS:
                continue
            values = np.asarray(tables[name][col])
            h.update(f"{name}.{col}:{values.shape}:".encode())
            if values.dtype.kind in "iu":
                h.update(values.astype(np.int64).tobytes())
            elif values.dtype.kind == "f":
                h.update(values.astype(np.float64).tobytes())
            else:
                h.update("\x1f".join(str(v) for v in values).encode())
    return h.hexdigest()


@pytest.fixture(scope="module")
def pinned_params() -> Parameters:
    """6 drones, 12 parcels on the 6 × 6 grid, seed 7, random β, the dispersed demand model
    and the cluster and replan rules of the time (the defaults when the values were
    pinned: every drone clusters, merges chunked by 3, the older centralized rule)."""
    return Parameters().replace(
        **{
            "seed": 7,
            "network": "grid6x6",
            "fleet.n_drones": 6,
            "demand.n_parcels": 12,
            "demand.model": "dispersed",
            "demand.min_trip_m": 1000.0,
            "demand.max_trip_m": 1500.0,
            "information.beta": "random",
            "simulation.cluster_members": "all",
            "simulation.decentralized_chunk_size": 3,
            "simulation.centralized_replan": "pickup-delivering",
        }
    )


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_pinned_metrics_and_logs(grid6: RoadNetwork, pinned_params: Parameters, strategy: str) -> None:
    """Every pinned metric is exactly (``==``) the recorded value, and the logs hash the same."""
    res = simulate(pinned_params, strategy, network=grid6, strict=True)
    metrics, digest = PINNED[strategy]
    assert {k: res.metrics[k] for k in metrics} == metrics
    assert res.metrics["budget_overruns"] == 0
    assert res.metrics["invariant_violations"] == 0
    assert res.metrics["fallbacks"] == {}
    assert tables_digest(res.tables) == digest
    assert set(res.tables["parcels"]["refused"]) == {0}
