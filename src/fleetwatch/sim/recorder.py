"""The logs of a run (Mesa's ``DataCollector`` beside the model): one column list per
field of the run-folder tables, appended row by row while the loop runs."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from fleetwatch.planner import PlanResult
from fleetwatch.runfolder.schema import CALL_TIMING_COLUMNS, TABLES
from fleetwatch.sim.demand import Orders
from fleetwatch.sim.fleet import FleetStart

__all__ = ["LOGGED_TABLES", "Recorder"]

FloatArray = npt.NDArray[np.float64]
Table = dict[str, list[Any]]

LOGGED_TABLES = ("trajectory", "events", "planner_calls", "plans")
"""The tables appended during a run (``parcels`` and ``drones`` are built at the end)."""


def _columns(table: str) -> list[str]:
    """In-memory columns of a logged table: the schema's, then the planner's timings."""
    names = [c.name for c in TABLES[table]]
    return [*names, *CALL_TIMING_COLUMNS] if table == "planner_calls" else names


class Recorder:
    """Column lists of the run-folder tables; names and order from the schema."""

    def __init__(self) -> None:
        # The planner log also keeps each call's measured times (written to timing.json).
        self.tables: dict[str, Table] = {name: {c: [] for c in _columns(name)} for name in LOGGED_TABLES}

    def add(self, table: str, *row: Any) -> None:
        """Append one row, values in the schema's column order."""
        for column, value in zip(self.tables[table].values(), row, strict=True):
            column.append(value)

    def event(
        self, t: float, kind: str, drone: int = -1, parcel: int = -1, node: int = -1, cluster: str = ""
    ) -> None:
        """Append an ``events`` row (``cluster``: drone ids joined by ``;``)."""
        self.add("events", t, int(drone), kind, int(parcel), int(node), cluster)

    def planner_call(
        self, t: float, trigger: str, drones: Sequence[int], result: PlanResult, shortest: float
    ) -> int:
        """Append a ``planner_calls`` row; returns its ``call_id``."""
        call_id = len(self.tables["planner_calls"]["call_id"])
        self.add(
            "planner_calls",
            call_id,
            t,
            trigger,
            ";".join(str(k) for k in drones),
            len(drones),
            result.planner,
            result.status,
            float(result.objective),
            float(shortest),
            float(result.gap) if result.gap is not None else float("nan"),
            result.fallback_reason or "",
            float(result.cpu_s),
            float(result.wall_s),
        )
        return call_id

    def plan(
        self, call_id: int, drone: int, kind: str, nodes: npt.NDArray[np.int64], t_s: FloatArray
    ) -> None:
        """Append the ``plans`` rows of one route (``kind``: planned or shortest)."""
        pl = self.tables["plans"]
        m = nodes.shape[0]
        pl["call_id"].extend([call_id] * m)
        pl["drone"].extend([drone] * m)
        pl["kind"].extend([kind] * m)
        pl["seq"].extend(range(m))
        pl["node"].extend(int(v) for v in nodes)
        pl["t_s"].extend(float(tv) for tv in t_s)

    def all_tables(
        self, orders: Orders, fleet: FleetStart, parcel_columns: dict[str, list[Any]]
    ) -> dict[str, Table]:
        """Every table of the run folder: the logs, ``parcels`` and ``drones``.

        ``parcel_columns`` holds the per-parcel outcome columns (``drone`` … ``delay_pct``).
        """
        parcels = {
            "parcel": list(range(orders.n)),
            "release_s": orders.release_s.tolist(),
            "origin": orders.origin.tolist(),
            "destination": orders.destination.tolist(),
            **parcel_columns,
        }
        drones = {
            "drone": list(range(fleet.start_node.shape[0])),
            "start_node": fleet.start_node.tolist(),
            "start_battery_pct": fleet.start_battery_pct.tolist(),
        }
        out = {**self.tables, "parcels": parcels, "drones": drones}
        for name in ("parcels", "drones"):
            if list(out[name]) != [c.name for c in TABLES[name]]:
                raise RuntimeError(f"{name}: columns {list(out[name])} differ from the run-folder schema")
        return out
