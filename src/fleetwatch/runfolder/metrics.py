"""The metrics of a strategy's run computed from its log tables (in memory).

:func:`metrics_from_logs` is the one definition of the metrics the simulator reports
(``docs/simulation.md``): it reads the tables the run recorded, in the run-folder
schema, and gives the same floats as summing and counting during the run would.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from fleetwatch.network import RoadNetwork
from fleetwatch.params import Parameters
from fleetwatch.planner.validate import BUDGET_TOL_S

__all__ = ["metrics_from_logs"]


def _reason_key(reason: str) -> str:
    """Fallback reason without drone-specific details (for counting)."""
    return reason.split(":")[0].strip()


def metrics_from_logs(
    tables: Mapping[str, Mapping[str, Sequence[Any]]],
    *,
    network: RoadNetwork,
    params: Parameters,
    wall_s: float,
    violations: Sequence[str] = (),
    end_s: float | None = None,
    capped: bool | None = None,
) -> dict[str, Any]:
    """Every metric of a strategy's run, from the tables it recorded.

    Parameters
    ----------
    tables
        The logs as column sequences (``trajectory``, ``events``, ``planner_calls``
        with its ``cpu_s`` column, ``parcels``, ``drones``), rows in recording order.
    network
        The run's road network (shortest distances of the detour budgets, segments).
    params
        The run's parameters (speed, detour factor α, horizon cap).
    wall_s
        Wall time of the run (no log holds it).
    violations
        The run's invariant violations.
    end_s, capped
        Simulated time at which the run stopped and whether the horizon cap stopped
        it. By default they follow from the parcels: the last delivery when all were
        delivered or refused, else the cap; a run that stalls (an invariant violation) must pass
        them.

    Returns
    -------
    dict
        The keys of :data:`~fleetwatch.runfolder.schema.ALL_METRIC_KEYS`, in order.
    """
    traj, calls, events = tables["trajectory"], tables["planner_calls"], tables["events"]
    parcels, drones = tables["parcels"], tables["drones"]
    delivered_s = np.asarray(parcels["delivered_s"], dtype=np.float64)
    delivered = np.isfinite(delivered_s)
    refused = np.asarray(parcels["refused"], dtype=np.int64) != 0
    if capped is None:
        capped = not bool((delivered | refused).all())
    if end_s is None:
        if capped:
            end_s = float(params.simulation.horizon_cap_s)
        else:
            end_s = float(np.max(np.where(delivered, delivered_s, 0.0), initial=0.0))

    # Sequential sum in recording order, as the run adds its scans.
    total = 0.0
    for g in traj["info_gain"]:
        total += float(g)
    last = np.zeros(network.n_segments)
    seg = np.asarray(traj["segment"], dtype=np.int64)
    t_end = np.asarray(traj["t_end_s"], dtype=np.float64)
    if params.simulation.scan_legs != "all":
        # Only delivery legs scan: the other arcs flown visit nothing.
        scanned = np.asarray(traj["leg"]) == "deliver"
        seg, t_end = seg[scanned], t_end[scanned]
    if seg.size:
        # The last scan of each segment sets its last-visit time.
        rev_seg, rev_at = np.unique(seg[::-1], return_index=True)
        last[rev_seg] = t_end[::-1][rev_at]

    delay = np.asarray(parcels["delay_pct"], dtype=np.float64)
    sp = network.shortest_paths
    short_m = np.array(
        [sp.dist_m(int(o), int(d)) for o, d in zip(parcels["origin"], parcels["destination"], strict=True)]
    )
    speed = params.fleet.speed_mps
    flown = delivered_s - np.asarray(parcels["pickup_s"], dtype=np.float64)
    limit = (1.0 + params.planning.detour_alpha) * short_m / speed + BUDGET_TOL_S
    overruns = int(np.sum(flown[delivered] > limit[delivered]))

    cpu = [float(v) for v in calls["cpu_s"]]
    fallbacks = Counter(_reason_key(str(r)) for r in calls["fallback_reason"] if r)
    sizes = [
        len(str(c).split(";"))
        for c, kind in zip(events["cluster"], events["kind"], strict=True)
        if kind in ("merge", "replan") and c
    ]
    batteries = [float(b) for b in drones["start_battery_pct"]] + [float(b) for b in traj["battery_pct"]]
    horizon = max(end_s, 1e-9)
    return {
        "total_info_gain": float(total),
        "coverage_pct": float(100.0 * np.mean(last > 0)),
        "aoi_pct": float(100.0 * np.mean((end_s - last) / horizon)),
        "delivery_delay_pct": float(np.mean(delay[delivered])) if delivered.any() else 0.0,
        "planner_calls": len(cpu),
        "cpu_s_per_call": float(np.mean(cpu)) if cpu else 0.0,
        "parcels_delivered": int(delivered.sum()),
        "parcels_refused": int(refused.sum()),
        "horizon_s": float(end_s),
        "horizon_cap_hit": bool(capped),
        "fallbacks": dict(sorted(fallbacks.items())),
        "largest_cluster": int(max(sizes, default=1)),
        "min_battery_pct": float(min(batteries, default=100.0)),
        # AoI at any horizon T ≥ end_s is 100 (1 − mean_last_visit / T): what the
        # common horizon of a run (runfolder.horizon) needs.
        "mean_last_visit_s": float(np.mean(last)) if last.size else 0.0,
        "wall_s": float(wall_s),
        "budget_overruns": overruns,
        "invariant_violations": len(violations),
    }
