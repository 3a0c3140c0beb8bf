"""The outcome of one strategy's run: its tables and its metrics (Table I)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from fleetwatch.sim.state import DELIVERED, REFUSED, ParcelState

__all__ = ["StrategyResult", "parcel_outcomes"]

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
        :func:`fleetwatch.runfolder.write_strategy`).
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


def parcel_outcomes(parcels: ParcelState, speed_mps: float) -> dict[str, list[Any]]:
    """The outcome columns of the ``parcels`` table (``drone`` … ``refused``)."""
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
        "refused": (parcels.status == REFUSED).astype(np.int64).tolist(),
    }


def _reason_key(reason: str) -> str:
    """Fallback reason without drone-specific details (for counting)."""
    return reason.split(":")[0].strip()
