"""Write run folders (the contract of :mod:`fleetwatch.runfolder.schema`).

The simulator writes through :func:`write_run`; the tests' stand-in runs too, so every
run folder has one layout. Every file but ``timing.json`` depends only on the
parameters and the seed (fixed key order, ``repr`` floats, Parquet without timestamps).
"""

from __future__ import annotations

import csv
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt
import pyarrow as pa
import pyarrow.parquet as pq

from fleetwatch.params import Parameters
from fleetwatch.runfolder.horizon import common_horizon_metrics
from fleetwatch.runfolder.schema import (
    AOI_NORMALISATION_KEY,
    CALL_TIMING_COLUMNS,
    COMMON_METRIC_KEYS,
    FORMAT_VERSION,
    METRIC_KEYS,
    TABLES,
    TIMING_KEYS,
    pyarrow_schema,
)
from fleetwatch.runfolder.table import format_markdown

__all__ = ["StrategyOutput", "write_run", "write_strategy"]


class StrategyOutput(Protocol):
    """What a strategy's run hands to the writer (``fleetwatch.sim.StrategyResult`` is one).

    ``metrics`` holds every key of :data:`~fleetwatch.runfolder.schema.ALL_METRIC_KEYS`;
    ``tables`` the logs of :data:`~fleetwatch.runfolder.schema.TABLES` as column lists
    (``planner_calls`` with the extra columns of
    :data:`~fleetwatch.runfolder.schema.CALL_TIMING_COLUMNS`).
    """

    @property
    def metrics(self) -> Mapping[str, Any]: ...

    @property
    def tables(self) -> Mapping[str, Mapping[str, Sequence[Any]]]: ...

    @property
    def stations(self) -> npt.ArrayLike: ...

    @property
    def violations(self) -> Sequence[str]: ...


def _json(obj: Any) -> str:
    # Insertion order is the schema's order; json writes floats with repr, which is
    # exact and the same on every platform.
    return json.dumps(obj, indent=2) + "\n"


def _write_parquet(path: Path, name: str, columns: Mapping[str, Sequence[Any]]) -> None:
    schema = pyarrow_schema(name)
    table = pa.Table.from_pydict({c.name: list(columns[c.name]) for c in TABLES[name]}, schema=schema)
    pq.write_table(table, path)


def _saved_metrics(metrics: Mapping[str, Any], common: Mapping[str, Any] | None) -> dict[str, Any]:
    """``metrics.json`` of a strategy: :data:`METRIC_KEYS`, then the common-horizon block."""
    out = {k: metrics[k] for k in METRIC_KEYS}
    extra = common if common is not None else metrics
    for k in (*COMMON_METRIC_KEYS, AOI_NORMALISATION_KEY):
        if k in extra:
            out[k] = extra[k]
    return out


def write_strategy(
    folder: str | Path, result: StrategyOutput, *, common: Mapping[str, Any] | None = None
) -> Path:
    """Write one strategy's folder: metrics, timing, Parquet logs, violations.

    Parameters
    ----------
    folder
        ``RUN_DIR/<strategy>`` (created).
    result
        The strategy's metrics and log tables.
    common
        The strategy's common-horizon metrics of its run
        (:func:`~fleetwatch.runfolder.horizon.common_horizon_metrics`); by default those
        already in ``result.metrics``, if any.

    Returns
    -------
    pathlib.Path
        ``folder``.
    """
    d = Path(folder)
    d.mkdir(parents=True, exist_ok=True)
    metrics = _saved_metrics(result.metrics, common)
    (d / "metrics.json").write_text(_json(metrics), encoding="utf-8")
    with (d / "metrics.csv").open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(list(metrics))
        w.writerow([json.dumps(v) if isinstance(v, dict) else v for v in metrics.values()])
    calls = result.tables["planner_calls"]
    timing: dict[str, Any] = {k: result.metrics[k] for k in TIMING_KEYS}
    for col in CALL_TIMING_COLUMNS:
        timing[f"call_{col}"] = [float(v) for v in calls.get(col, [])]
    (d / "timing.json").write_text(_json(timing), encoding="utf-8")
    for name in TABLES:
        _write_parquet(d / f"{name}.parquet", name, result.tables[name])
    if result.violations:
        (d / "violations.txt").write_text("\n".join(result.violations) + "\n", encoding="utf-8")
    return d


def write_run(out_dir: str | Path, params: Parameters, results: Mapping[str, StrategyOutput]) -> Path:
    """Write a whole run folder.

    Parameters
    ----------
    out_dir
        The run folder (created).
    params
        The run's parameters (written as ``config.toml``).
    results
        One output per strategy, in run order.

    Returns
    -------
    pathlib.Path
        ``out_dir``, holding ``runfolder.json``, ``config.toml``, ``summary.json``,
        ``table.md``, ``stations.json`` and one folder per strategy.
    """
    from fleetwatch import __version__

    d = Path(out_dir)
    d.mkdir(parents=True, exist_ok=True)
    # A run in which a strategy broke an invariant is still written, marked failed.
    broken = {s: list(r.violations) for s, r in results.items() if r.violations}
    marker: dict[str, Any] = {"format_version": FORMAT_VERSION, "status": "failed" if broken else "ok"}
    if broken:
        marker["violations"] = broken
    (d / "runfolder.json").write_text(_json(marker), encoding="utf-8")
    (d / "config.toml").write_text(params.to_toml(), encoding="utf-8")
    common = common_horizon_metrics({s: r.metrics for s, r in results.items()})
    metrics = {s: _saved_metrics(r.metrics, common[s]) for s, r in results.items()}
    summary = {
        "strategies": list(results),
        "table": metrics,
        "fleetwatch_version": __version__,
        "seed": params.seed,
        "network": params.network,
    }
    (d / "summary.json").write_text(_json(summary), encoding="utf-8")
    shown = {s: {**r.metrics, **common[s]} for s, r in results.items()}
    (d / "table.md").write_text(format_markdown(shown), encoding="utf-8")
    first = next(iter(results.values()), None)
    stations = [int(v) for v in np.asarray(first.stations).ravel()] if first is not None else []
    (d / "stations.json").write_text(json.dumps({"nodes": stations}) + "\n", encoding="utf-8")
    for s, r in results.items():
        write_strategy(d / s, r, common=common[s])
    return d
