"""Run folders (the contract in ``docs/simulation.md``): config, summary, Table I, and
per strategy the metrics and the Parquet logs."""

from __future__ import annotations

import csv
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from fleetwatch.params import Parameters
from fleetwatch.sim.simulator import StrategyResult
from fleetwatch.sim.table import format_markdown

__all__ = ["METRIC_KEYS", "SCHEMAS", "read_table", "write_run", "write_strategy"]

METRIC_KEYS = (
    "total_info_gain",
    "coverage_pct",
    "aoi_pct",
    "delivery_delay_pct",
    "planner_calls",
    "cpu_s_per_call",
    "parcels_delivered",
    "horizon_s",
    "horizon_cap_hit",
    "fallbacks",
    "largest_cluster",
    "min_battery_pct",
    "wall_s",
    "budget_overruns",
    "invariant_violations",
)
"""Keys of ``metrics.json`` / columns of ``metrics.csv``, in order."""

_I, _F, _S = pa.int64(), pa.float64(), pa.string()
SCHEMAS: dict[str, pa.Schema] = {
    "trajectory": pa.schema(
        [
            ("drone", _I),
            ("t_start_s", _F),
            ("t_end_s", _F),
            ("from_node", _I),
            ("to_node", _I),
            ("segment", _I),
            ("leg", _S),
            ("battery_pct", _F),
            ("parcel", _I),
            ("info_gain", _F),
        ]
    ),
    "events": pa.schema(
        [("time_s", _F), ("drone", _I), ("kind", _S), ("parcel", _I), ("node", _I), ("cluster", _S)]
    ),
    "planner_calls": pa.schema(
        [
            ("call_id", _I),
            ("time_s", _F),
            ("trigger", _S),
            ("members", _S),
            ("k", _I),
            ("planner", _S),
            ("status", _S),
            ("objective", _F),
            ("objective_shortest", _F),
            ("gap", _F),
            ("cpu_s", _F),
            ("wall_s", _F),
            ("fallback_reason", _S),
        ]
    ),
    "plans": pa.schema(
        [("call_id", _I), ("drone", _I), ("kind", _S), ("seq", _I), ("node", _I), ("t_s", _F)]
    ),
    "parcels": pa.schema(
        [
            ("parcel", _I),
            ("release_s", _F),
            ("origin", _I),
            ("destination", _I),
            ("drone", _I),
            ("pickup_s", _F),
            ("delivered_s", _F),
            ("shortest_s", _F),
            ("flown_s", _F),
            ("delay_pct", _F),
        ]
    ),
    "drones": pa.schema([("drone", _I), ("start_node", _I), ("start_battery_pct", _F)]),
}
"""Column types of every Parquet log."""


def write_strategy(folder: str | Path, result: StrategyResult) -> Path:
    """Write one strategy's ``metrics.json``, ``metrics.csv`` and Parquet logs."""
    d = Path(folder)
    d.mkdir(parents=True, exist_ok=True)
    metrics = {k: result.metrics[k] for k in METRIC_KEYS}
    (d / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n", encoding="utf-8")
    with (d / "metrics.csv").open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(METRIC_KEYS)
        w.writerow([json.dumps(v) if isinstance(v, dict) else v for v in metrics.values()])
    for name, schema in SCHEMAS.items():
        table = pa.Table.from_pydict(result.tables[name], schema=schema)
        pq.write_table(table, d / f"{name}.parquet")
    if result.violations:
        (d / "violations.txt").write_text("\n".join(result.violations) + "\n", encoding="utf-8")
    return d


def write_run(
    out_dir: str | Path,
    params: Parameters,
    results: Mapping[str, StrategyResult],
) -> Path:
    """Write a whole run folder: ``config.toml``, ``summary.json``, ``table.md``,
    ``stations.json`` and one folder per strategy."""
    from fleetwatch import __version__

    d = Path(out_dir)
    d.mkdir(parents=True, exist_ok=True)
    (d / "config.toml").write_text(params.to_toml(), encoding="utf-8")
    metrics = {s: {k: r.metrics[k] for k in METRIC_KEYS} for s, r in results.items()}
    summary = {
        "strategies": list(results),
        "table": metrics,
        "fleetwatch_version": __version__,
        "seed": params.seed,
        "network": params.network,
    }
    (d / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    (d / "table.md").write_text(format_markdown(metrics), encoding="utf-8")
    first = next(iter(results.values()), None)
    stations = [int(v) for v in first.stations] if first is not None else []
    (d / "stations.json").write_text(json.dumps({"nodes": stations}) + "\n", encoding="utf-8")
    for s, r in results.items():
        write_strategy(d / s, r)
    return d


def read_table(folder: str | Path, name: str) -> dict[str, Any]:
    """Read one Parquet log of a strategy folder as a dict of numpy arrays."""
    t = pq.read_table(Path(folder) / f"{name}.parquet")
    return {c: t.column(c).to_numpy(zero_copy_only=False) for c in t.column_names}
