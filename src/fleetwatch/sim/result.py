"""The outcome of one strategy's run: its tables, its tallies and its metrics (Table I)."""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from fleetwatch.sim.state import DELIVERED, ParcelState

__all__ = ["StrategyResult", "Tallies", "parcel_outcomes", "run_metrics"]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]


@dataclass
class StrategyResult:
    """The outcome of one strategy's run.

    Attributes
    ----------
    strategy
        The strategy name.
    metrics
        Table I metrics and the extra figures (``docs/simulation.md``).
    tables
        Logs as column dictionaries: ``trajectory``, ``events``, ``planner_calls``,
        ``plans``, ``parcels``, ``drones`` (written to Parquet by
        :func:`fleetwatch.sim.outputs.write_strategy`).
    stations
        Charging-station nodes (internal indices).
    violations
        Invariant violations (empty in a correct run).
    """

    strategy: str
    metrics: dict[str, Any]
    tables: dict[str, dict[str, list[Any]]]
    stations: IntArray
    violations: list[str] = field(default_factory=list)


@dataclass
class Tallies:
    """Running figures of a run that its logs do not hold."""

    total_gain: float = 0.0
    min_battery: float = 100.0
    largest_cluster: int = 1
    budget_overruns: int = 0
    violations: list[str] = field(default_factory=list)


def parcel_outcomes(parcels: ParcelState, speed_mps: float) -> dict[str, list[Any]]:
    """The outcome columns of the ``parcels`` table (``drone`` … ``delay_pct``)."""
    delivered = parcels.status == DELIVERED
    short_s = parcels.short_m / speed_mps
    flown = parcels.delivered_s - parcels.pickup_s
    delay = np.where(delivered, 100.0 * (flown - short_s) / short_s, np.nan)
    return {
        "drone": parcels.drone.tolist(),
        "pickup_s": parcels.pickup_s.tolist(),
        "delivered_s": parcels.delivered_s.tolist(),
        "shortest_s": short_s.tolist(),
        "flown_s": np.where(delivered, flown, np.nan).tolist(),
        "delay_pct": delay.tolist(),
    }


def _reason_key(reason: str) -> str:
    """Fallback reason without drone-specific details (for counting)."""
    return reason.split(":")[0].strip()


def run_metrics(
    tables: Mapping[str, Mapping[str, list[Any]]],
    true_last: FloatArray,
    tallies: Tallies,
    t_end: float,
    capped: bool,
    wall_s: float,
) -> dict[str, Any]:
    """Table I metrics and the run facts of one strategy (``docs/simulation.md``).

    Parameters
    ----------
    tables
        The run's tables (:meth:`fleetwatch.sim.recorder.Recorder.all_tables`).
    true_last
        The true last-visit time per segment at the end.
    tallies
        The running figures of the run.
    t_end, capped, wall_s
        The end of the run, whether the horizon cap stopped it, its wall time.

    Returns
    -------
    dict
        The ``metrics.json`` values.
    """
    parcels = tables["parcels"]
    delivered = ~np.isnan(np.asarray(parcels["delivered_s"], dtype=np.float64))
    delay = np.asarray(parcels["delay_pct"], dtype=np.float64)
    cpu = tables["planner_calls"]["cpu_s"]
    fallbacks = Counter(_reason_key(r) for r in tables["planner_calls"]["fallback_reason"] if r)
    horizon = max(t_end, 1e-9)
    return {
        "total_info_gain": float(tallies.total_gain),
        "coverage_pct": float(100.0 * np.mean(true_last > 0)),
        "aoi_pct": float(100.0 * np.mean((t_end - true_last) / horizon)),
        "delivery_delay_pct": float(np.mean(delay[delivered])) if delivered.any() else 0.0,
        "planner_calls": len(cpu),
        "cpu_s_per_call": float(np.mean(cpu)) if cpu else 0.0,
        "parcels_delivered": int(delivered.sum()),
        "horizon_s": float(t_end),
        "horizon_cap_hit": bool(capped),
        "fallbacks": dict(sorted(fallbacks.items())),
        "largest_cluster": int(tallies.largest_cluster),
        "min_battery_pct": float(tallies.min_battery),
        "wall_s": float(wall_s),
        "budget_overruns": int(tallies.budget_overruns),
        "invariant_violations": len(tallies.violations),
    }
