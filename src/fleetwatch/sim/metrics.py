"""Table I metrics recomputed from a run folder's saved logs only.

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
- ``planner_calls``, ``cpu_s_per_call``: rows of the planner log and their mean CPU;
- ``largest_cluster``: most drones merged or planned together in one event (1 when
  no event);
- ``min_battery_pct``: lowest charge, over the start and every arc end;
- ``budget_overruns``: deliveries longer than ``(1+α) × shortest`` (+1 µs).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from fleetwatch.network import RoadNetwork
from fleetwatch.params import Parameters
from fleetwatch.sim.outputs import METRIC_KEYS, read_table
from fleetwatch.sim.simulator import BUDGET_TOL_S, build_information, load_run_network

__all__ = ["RECOMPUTED_KEYS", "recompute_metrics"]

RECOMPUTED_KEYS = tuple(k for k in METRIC_KEYS if k not in ("wall_s", "invariant_violations"))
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
    params = Parameters.from_toml(d.parent / "config.toml")
    net = network if network is not None else load_run_network(params.network)
    info = build_information(net, params)
    traj = read_table(d, "trajectory")
    parcels = read_table(d, "parcels")
    calls = read_table(d, "planner_calls")
    events = read_table(d, "events")
    drones = read_table(d, "drones")

    delivered = np.isfinite(parcels["delivered_s"])
    capped = not bool(delivered.all())
    t_end = params.simulation.horizon_cap_s if capped else float(parcels["delivered_s"].max())

    last = np.zeros(net.n_segments)
    rate, r_max = info.beta * info.length_m, info.r_max
    total = 0.0
    for seg, t in zip(traj["segment"], traj["t_end_s"], strict=True):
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
        "planner_calls": int(calls["call_id"].shape[0]),
        "cpu_s_per_call": float(calls["cpu_s"].mean()) if calls["cpu_s"].size else 0.0,
        "parcels_delivered": int(delivered.sum()),
        "horizon_s": float(t_end),
        "horizon_cap_hit": capped,
        "fallbacks": dict(sorted(reasons.items())),
        "largest_cluster": max(sizes, default=1),
        "min_battery_pct": float(batteries.min()),
        "budget_overruns": overruns,
    }
