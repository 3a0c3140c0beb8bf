"""Table I metrics recomputed from a run folder's saved logs only.

This code is deliberately independent of the simulator's and of
:func:`~fleetwatch.runfolder.metrics.metrics_from_logs`: it is a check on both.

The simulator reports its metrics from its live state; :func:`recompute_metrics`
recomputes every one of them (except the wall time and the invariant count, which no
log can give) from ``trajectory.parquet``, ``parcels.parquet``,
``planner_calls.parquet``, ``events.parquet``, ``drones.parquet`` and the run's
``config.toml``, by independent code: the information gain is obtained by replaying
the scans of the trajectory against ``β``, ``ω`` and ``R^max`` rebuilt from the config.

Definitions (``docs/simulation.md``):

- ``total_info_gain``: Σ over scans of ``min(β ω (t − T^last), R^max)``, true global
  ``T^last`` (starting at 0), scans in trajectory order;
- ``coverage_pct``: 100 × share of segments scanned at least once;
- ``aoi_pct``: 100 × mean over segments of ``(T_end − T^last) / T_end`` at the end,
  ``T^last = 0`` for never-scanned segments; ``T_end`` = the last delivery (or the
  horizon cap when it is hit);
- ``delivery_delay_pct``: mean over delivered parcels of
  ``100 × (flown − shortest) / shortest``, flown = delivery − pickup time, shortest =
  shortest pickup→destination time;
- ``planner_calls``, ``cpu_s_per_call``: rows of the planner log and the mean of the
  per-call CPU times of ``timing.json``;
- ``largest_cluster``: most drones merged or planned together in one event (1 when
  no event);
- ``min_battery_pct``: lowest charge, over the start and every arc end;
- ``mean_last_visit_s``: mean over segments of ``T^last`` at the end (0 if never
  scanned);
- ``budget_overruns``: deliveries longer than ``(1+α) × shortest`` (+1 µs).
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from fleetwatch.information import information_for
from fleetwatch.network import RoadNetwork
from fleetwatch.params import Parameters
from fleetwatch.planner.validate import BUDGET_TOL_S
from fleetwatch.runfolder.read import Frame, folder_version, read_frame
from fleetwatch.runfolder.schema import ALL_METRIC_KEYS

__all__ = ["RECOMPUTED_KEYS", "recompute_metrics"]

RECOMPUTED_KEYS = tuple(k for k in ALL_METRIC_KEYS if k not in ("wall_s", "invariant_violations"))
"""The metrics :func:`recompute_metrics` returns (all but ``wall_s`` and
``invariant_violations``)."""


def recompute_metrics(run_strategy_dir: str | Path, *, network: RoadNetwork | None = None) -> dict[str, Any]:
    """Recompute a strategy's metrics from its saved logs and the run's config.

    Parameters
    ----------
    run_strategy_dir
        ``RUN_DIR/<strategy>`` (``config.toml`` is read from ``RUN_DIR``).
    network
        The run's network; default ``load_network(params.network)`` (pass it when the
        run used a network given in memory).

    Returns
    -------
    dict
        The keys of :data:`RECOMPUTED_KEYS`.
    """
    d = Path(run_strategy_dir)
    version = folder_version(d.parent)
    params = Parameters.from_toml(d.parent / "config.toml")
    if network is not None:
        net = network
    else:
        from fleetwatch.network import load_network

        net = load_network(params.network)
    info = information_for(net, params)
    traj = read_frame(d / "trajectory.parquet", "trajectory")
    parcels = read_frame(d / "parcels.parquet", "parcels")
    calls = read_frame(d / "planner_calls.parquet", "planner_calls", extra=("cpu_s",))
    events = read_frame(d / "events.parquet", "events")
    drones = read_frame(d / "drones.parquet", "drones")
    cpu = _call_cpu(d, version, calls)

    delivered = np.isfinite(parcels["delivered_s"])
    refused = np.asarray(parcels["refused"], dtype=np.int64) != 0
    capped = not bool((delivered | refused).all())
    done_s = np.where(delivered, parcels["delivered_s"], 0.0)
    t_end = params.simulation.horizon_cap_s if capped else float(np.max(done_s, initial=0.0))

    last = np.zeros(net.n_segments)
    rate, r_max = info.beta * info.length_m, info.r_max
    total = 0.0
    scans = params.simulation.scan_legs == "all"
    for seg, t, leg in zip(traj["segment"], traj["t_end_s"], traj["leg"], strict=True):
        if not (scans or leg == "deliver"):
            continue
        total += min(rate[seg] * max(t - last[seg], 0.0), r_max[seg])
        last[seg] = t

    sp = net.shortest_paths
    speed = params.fleet.speed_mps
    short = (
        np.array(
            [
                sp.dist_m(int(o), int(x))
                for o, x in zip(parcels["origin"], parcels["destination"], strict=True)
            ]
        )
        / speed
    )
    flown = parcels["delivered_s"] - parcels["pickup_s"]
    delay = 100.0 * (flown[delivered] - short[delivered]) / short[delivered]
    limit = (1.0 + params.planning.detour_alpha) * short
    overruns = int(np.sum(flown[delivered] > limit[delivered] + BUDGET_TOL_S))

    reasons = Counter(str(r).split(":")[0].strip() for r in calls["fallback_reason"] if r)
    sizes = [
        len(str(c).split(";"))
        for c, kind in zip(events["cluster"], events["kind"], strict=True)
        if kind in ("merge", "replan") and c
    ]
    batteries = np.concatenate([traj["battery_pct"], drones["start_battery_pct"]])
    return {
        "total_info_gain": float(total),
        "coverage_pct": float(100.0 * np.mean(last > 0)),
        "aoi_pct": float(100.0 * np.mean((t_end - last) / max(t_end, 1e-9))),
        "delivery_delay_pct": float(delay.mean()) if delay.size else 0.0,
        "planner_calls": len(calls),
        "cpu_s_per_call": float(cpu.mean()) if cpu.size else 0.0,
        "parcels_delivered": int(delivered.sum()),
        "parcels_refused": int(refused.sum()),
        "horizon_s": float(t_end),
        "horizon_cap_hit": capped,
        "fallbacks": dict(sorted(reasons.items())),
        "largest_cluster": max(sizes, default=1),
        "min_battery_pct": float(batteries.min()),
        "mean_last_visit_s": float(last.mean()) if last.size else 0.0,
        "budget_overruns": overruns,
    }


def _call_cpu(folder: Path, version: int, calls: Frame) -> np.ndarray:
    if version == 1:
        return np.asarray(calls["cpu_s"], dtype=np.float64)
    timing = json.loads((folder / "timing.json").read_text(encoding="utf-8"))
    return np.asarray(timing["call_cpu_s"], dtype=np.float64)
