"""The run-folder contract: every file ``fleetwatch run --out RUN_DIR`` writes.

Layout (``docs/simulation.md``, section *Run folder*)::

    RUN_DIR/runfolder.json        {"format_version": FORMAT_VERSION}
    RUN_DIR/config.toml           the resolved parameters (Parameters.from_toml reads it)
    RUN_DIR/summary.json          strategies, metrics per strategy, version, seed, network
    RUN_DIR/table.md              Table I and the run facts (Markdown)
    RUN_DIR/stations.json         {"nodes": [charging-station node indices]}
    RUN_DIR/<strategy>/metrics.json   the deterministic metrics (METRIC_KEYS), the
                                      common-horizon ones (COMMON_METRIC_KEYS) and the
                                      AoI normalisation text (AOI_NORMALISATION_KEY)
    RUN_DIR/<strategy>/metrics.csv    the same, one header row and one value row
    RUN_DIR/<strategy>/timing.json    what the machine measured (TIMING_FIELDS)
    RUN_DIR/<strategy>/<table>.parquet  the logs (TABLES)
    RUN_DIR/<strategy>/violations.txt   invariant violations, one a line (only if any)

With ``fleetwatch run --traffic sumo`` (``docs/traffic.md``) also::

    RUN_DIR/traffic/                  the SUMO study (traffic.parquet, traffic.json, inputs)
    RUN_DIR/traffic_summary.json      time-mean traffic-map errors per strategy
    RUN_DIR/<strategy>/traffic_error.parquet  the errors per interval and estimator
    RUN_DIR/table.md                  … ends with the "Traffic knowledge" table

Everything but ``timing.json`` is a function of the parameters and the seed: two runs
with one seed give identical bytes. Folders written before ``runfolder.json`` existed
carry no marker; they are read as version 1 (timings inside ``metrics.json`` and as
``cpu_s``/``wall_s`` columns of ``planner_calls.parquet``).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import pyarrow as pa

__all__ = [
    "ALL_METRIC_KEYS",
    "AOI_NORMALISATION_KEY",
    "CALL_TIMING_COLUMNS",
    "COMMON_METRIC_KEYS",
    "COMMON_METRIC_LABELS",
    "FORMAT_VERSION",
    "LEGS",
    "METRIC_KEYS",
    "METRIC_LABELS",
    "SAVED_METRIC_KEYS",
    "STRATEGY_NAMES",
    "STRATEGY_ORDER",
    "TABLE1_KEYS",
    "TABLES",
    "TIMING_FIELDS",
    "TIMING_KEYS",
    "Column",
    "display_name",
    "in_table_order",
    "pyarrow_schema",
]

FORMAT_VERSION = 2
"""Version of the run-folder layout, written to ``runfolder.json``.

1: no marker; timings inside ``metrics.json`` and ``planner_calls.parquet``.
2: ``runfolder.json``; timings in ``timing.json`` only.
"""


@dataclass(frozen=True)
class Column:
    """One column of a log table: name, kind (``i`` int64, ``f`` float64, ``s`` string),
    unit and meaning."""

    name: str
    kind: str
    unit: str
    meaning: str


def _t(*cols: tuple[str, str, str, str]) -> tuple[Column, ...]:
    return tuple(Column(*c) for c in cols)


TABLES: dict[str, tuple[Column, ...]] = {
    "trajectory": _t(
        ("drone", "i", "", "drone id"),
        ("t_start_s", "f", "s", "start of the arc traversal"),
        ("t_end_s", "f", "s", "end of the arc traversal (the scan time of its segment)"),
        ("from_node", "i", "", "node index the arc leaves"),
        ("to_node", "i", "", "node index the arc reaches"),
        ("segment", "i", "", "segment scanned (arc // 2)"),
        ("leg", "s", "", "pickup, deliver or charge"),
        ("battery_pct", "f", "%", "charge at the arc end"),
        ("parcel", "i", "", "parcel assigned on pickup and deliver legs, -1 to a charger"),
        ("info_gain", "f", "units", "eq. 1 reward collected by the scan"),
    ),
    "events": _t(
        ("time_s", "f", "s", "time of the event"),
        ("drone", "i", "", "drone id, -1 for fleet events"),
        ("kind", "s", "", "order, refused, pickup, delivery, replan, merge, charge_start, charge_end"),
        ("parcel", "i", "", "parcel concerned, -1 if none"),
        ("node", "i", "", "node index, -1 if none"),
        ("cluster", "s", "", "';'-joined drone ids of a merge or replan"),
    ),
    "planner_calls": _t(
        ("call_id", "i", "", "row number of the call"),
        ("time_s", "f", "s", "simulated time of the call"),
        ("trigger", "s", "", "pickup, merge or centralized"),
        ("members", "s", "", "';'-joined drone ids planned together"),
        ("k", "i", "", "number of drones planned"),
        ("planner", "s", "", "planner that produced the routes"),
        ("status", "s", "", "planner status"),
        ("objective", "f", "units", "planned reward"),
        ("objective_shortest", "f", "units", "reward of the shortest routes"),
        ("gap", "f", "", "MILP relative gap, NaN if none"),
        ("fallback_reason", "s", "", "why the planner fell back, empty if it did not"),
    ),
    "plans": _t(
        ("call_id", "i", "", "planner call"),
        ("drone", "i", "", "drone id"),
        ("kind", "s", "", "planned or shortest"),
        ("seq", "i", "", "position of the node in the route"),
        ("node", "i", "", "node index"),
        ("t_s", "f", "s", "planned arrival time"),
    ),
    "parcels": _t(
        ("parcel", "i", "", "parcel id"),
        ("release_s", "f", "s", "release time"),
        ("origin", "i", "", "pickup node index"),
        ("destination", "i", "", "delivery node index"),
        ("drone", "i", "", "drone assigned, -1 if none"),
        ("pickup_s", "f", "s", "pickup time, NaN if not picked up"),
        ("delivered_s", "f", "s", "delivery time, NaN if not delivered"),
        ("shortest_s", "f", "s", "shortest pickup-to-destination flight time"),
        ("flown_s", "f", "s", "delivery minus pickup time, NaN if not delivered"),
        ("delay_pct", "f", "%", "100 (flown - shortest) / shortest, NaN if not delivered"),
        ("refused", "i", "", "1 if refused at release (no drone could ever fly it), else 0"),
    ),
    "drones": _t(
        ("drone", "i", "", "drone id"),
        ("start_node", "i", "", "node index at t = 0"),
        ("start_battery_pct", "f", "%", "charge at t = 0"),
    ),
}
"""Columns of every Parquet log of a strategy folder, in file order."""

CALL_TIMING_COLUMNS = ("cpu_s", "wall_s")
"""Per-call measured times: columns of the simulator's in-memory planner log that are
written to ``timing.json`` (``call_cpu_s``, ``call_wall_s``), not to the Parquet file."""

METRIC_LABELS: dict[str, str] = {
    "total_info_gain": "Total info gain",
    "coverage_pct": "Spatial coverage (%)",
    "aoi_pct": "Avg. AoI (%)",
    "delivery_delay_pct": "Avg. delivery delay (%)",
    "planner_calls": "Total planner calls",
    "cpu_s_per_call": "Avg. CPU time (s)",
    "parcels_delivered": "Parcels delivered",
    "parcels_refused": "Parcels refused",
    "horizon_s": "Horizon (s)",
    "horizon_cap_hit": "Horizon cap hit",
    "fallbacks": "Fallbacks",
    "largest_cluster": "Largest cluster",
    "min_battery_pct": "Lowest battery (%)",
    "mean_last_visit_s": "Mean last visit (s)",
    "wall_s": "Wall time (s)",
    "budget_overruns": "Budget overruns",
    "invariant_violations": "Invariant violations",
}
"""Every metric of a strategy's run, in the simulator's order, with its heading (the
six of Table I in the paper's wording). Definitions: ``docs/simulation.md``."""

COMMON_METRIC_LABELS: dict[str, str] = {
    "horizon_common_s": "Common horizon T* (s)",
    "aoi_common_pct": "Avg. AoI at T* (%)",
}
"""Metrics of a strategy at the run's common horizon, with their headings: ``T*`` (s),
the latest own horizon ``horizon_s`` over the strategies of the run (the slowest
strategy's last delivery), and the AoI normalised by it, ``100 × (1 −
mean_last_visit_s / T*)`` (%) — a strategy's drones scan nothing after its own end.
Coverage and info gain need no second value (no scan after the own end). Written to
``metrics.json`` (with :data:`AOI_NORMALISATION_KEY`) by ``fleetwatch.sim.run``, not by
a single strategy's ``simulate``; ``fleetwatch report`` computes them per seed."""

COMMON_METRIC_KEYS = tuple(COMMON_METRIC_LABELS)
"""Keys of :data:`COMMON_METRIC_LABELS`, in ``metrics.json`` order."""

AOI_NORMALISATION_KEY = "aoi_normalisation"
"""Text key of ``metrics.json`` that states how ``aoi_pct`` and ``aoi_common_pct`` are
normalised (own horizon, common horizon ``T*`` in seconds and the strategies it spans)."""

ALL_METRIC_KEYS = tuple(METRIC_LABELS)
"""Every metric a strategy's run computes, in the simulator's order."""

TIMING_KEYS = ("cpu_s_per_call", "wall_s")
"""Metrics measured on the machine: mean planner CPU time per call (s) and the wall
time of the strategy's run (s); in ``timing.json``, not ``metrics.json``."""

TIMING_FIELDS = (*TIMING_KEYS, "call_cpu_s", "call_wall_s")
"""Keys of ``timing.json``: :data:`TIMING_KEYS` and the CPU and wall time (s) of every
planner call, in ``call_id`` order."""

METRIC_KEYS = tuple(k for k in ALL_METRIC_KEYS if k not in TIMING_KEYS)
"""Keys of ``metrics.json`` / columns of ``metrics.csv``, in order (no timings)."""

SAVED_METRIC_KEYS = (*METRIC_KEYS, *COMMON_METRIC_KEYS, AOI_NORMALISATION_KEY)
"""Keys of the ``metrics.json`` of a strategy in a run folder written by ``write_run``:
:data:`METRIC_KEYS`, then the common-horizon metrics and the AoI normalisation text."""

TABLE1_KEYS = tuple(ALL_METRIC_KEYS[:6])
"""The six metrics of the paper's Table I, in its column order."""

STRATEGY_ORDER = ("shortest", "distributed", "centralized", "decentralized")
"""The strategies in the row order of the paper's Table I (the proposed one last)."""

STRATEGY_NAMES: dict[str, str] = {
    "shortest": "Shortest",
    "distributed": "Distributed",
    "centralized": "Centralized",
    "decentralized": "Decentralized (proposed)",
}
"""Display names of the strategies (Table I's "Method" column)."""

LEGS = ("pickup", "deliver", "charge")
"""Trajectory legs: flying to a pickup, delivering, flying to a charger."""

_ARROW = {"i": pa.int64(), "f": pa.float64(), "s": pa.string()}


def pyarrow_schema(table: str) -> pa.Schema:
    """The Arrow schema of log ``table`` (a key of :data:`TABLES`)."""
    return pa.schema([(c.name, _ARROW[c.kind]) for c in TABLES[table]])


def display_name(strategy: str) -> str:
    """The Table I name of ``strategy`` (the name itself if unknown)."""
    return STRATEGY_NAMES.get(strategy, strategy)


def in_table_order(strategies: Iterable[str]) -> list[str]:
    """``strategies`` sorted in :data:`STRATEGY_ORDER`, unknown names last (kept in order)."""
    names = list(dict.fromkeys(strategies))
    return [s for s in STRATEGY_ORDER if s in names] + [s for s in names if s not in STRATEGY_ORDER]
