"""The results store of a sweep: a Parquet dataset with one file per finished run.

Layout of a sweep's output folder ``OUT``::

    OUT/sweep.toml           the sweep file, as last run
    OUT/plan.json            the planned runs (id, strategy, swept values)
    OUT/runs/<run_id>.parquet  one row per finished run (ok, failed or crashed)

Each run file is written to a hidden temporary name and renamed into place, so a
sweep killed at any moment leaves only complete files; a restarted sweep skips every
run whose file exists. Read the whole store with :func:`load_results` or directly
with ``pandas.read_parquet("OUT/runs")`` (every file has the same schema).

Columns of a row:

- ``run_id``, ``sweep``, ``strategy``, ``status`` (``ok`` | ``failed`` | ``crashed``),
  ``error`` (one line, ``""`` if ok), ``traceback``;
- every parameter as a dotted column (``seed``, ``network``, ``fleet.n_drones``,
  ``planner.planner``…; list values as JSON text) and ``config_toml`` (the resolved
  config, loadable with ``Parameters.from_toml``);
- ``point`` (JSON of the swept values) and ``swept`` (JSON list of swept keys);
- every standard metric (:data:`METRICS`) as float64 (NaN when the run did not
  finish), ``fallbacks`` (JSON) and ``metrics_json`` (the run's whole metrics dict);
- ``fleetwatch_version``, ``host``, ``started_at``, ``finished_at`` (UTC ISO 8601),
  ``run_wall_s`` (wall time of the whole run in its worker).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import math
import os
import uuid
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from fleetwatch._errors import FleetwatchError
from fleetwatch.experiments.sweepfile import RunSpec, flatten
from fleetwatch.runfolder.schema import ALL_METRIC_KEYS, TABLE1_KEYS, TIMING_KEYS

__all__ = [
    "METRICS",
    "RUNS_DIR",
    "STATUSES",
    "TABLE1_METRICS",
    "TIMING_METRICS",
    "finished_runs",
    "load_results",
    "lock_store",
    "make_row",
    "remove_stale_tmp",
    "write_row",
]

RUNS_DIR = "runs"
"""Sub-folder of a sweep's output folder that holds one Parquet file per run."""

TABLE1_METRICS = TABLE1_KEYS
"""The six metrics of the paper's Table I, in its column order."""

METRICS = (*TABLE1_KEYS, *(k for k in ALL_METRIC_KEYS if k not in TABLE1_KEYS and k != "fallbacks"))
"""Numeric metrics stored as float64 columns (NaN if the run did not finish)."""

TIMING_METRICS = (*TIMING_KEYS, "run_wall_s")
"""Columns that measure time on the machine: they differ between identical runs."""

STATUSES = ("ok", "failed", "crashed")
"""``ok``: finished; ``failed``: the run raised (recorded, not retried on resume);
``crashed``: the worker died or timed out without a result (retried on resume)."""


def make_row(
    spec: RunSpec,
    *,
    status: str,
    metrics: Mapping[str, Any] | None = None,
    error: str = "",
    traceback: str = "",
    started_at: str = "",
    finished_at: str = "",
    run_wall_s: float = math.nan,
) -> dict[str, Any]:
    """The store row of one run.

    Parameters
    ----------
    spec
        The run.
    status
        One of :data:`STATUSES`.
    metrics
        The run's metrics (``None`` unless ``status == "ok"``).
    error, traceback
        What went wrong (empty if ok).
    started_at, finished_at
        UTC ISO 8601 times.
    run_wall_s
        Wall time of the run.

    Returns
    -------
    dict
        Column → scalar value; the same columns for every run of a parameter layout.
    """
    from fleetwatch import __version__

    if status not in STATUSES:
        raise ValueError(f"status must be one of {STATUSES}, got {status!r}")
    metrics = dict(metrics or {})
    row: dict[str, Any] = {
        "run_id": spec.run_id,
        "sweep": spec.sweep,
        "strategy": spec.strategy,
        "status": status,
        "error": error,
        "traceback": traceback,
    }
    for key, value in flatten(spec.params.to_dict()).items():
        row[key] = _json_text(value) if isinstance(value, list | tuple | dict) else value
    row["config_toml"] = spec.params.to_toml()
    row["point"] = _json_text(spec.point)
    row["swept"] = _json_text([k for k in spec.point])
    for name in METRICS:
        row[name] = _as_float(metrics.get(name))
    row["fallbacks"] = _json_text(metrics.get("fallbacks", {}))
    row["metrics_json"] = _json_text(metrics)
    row["fleetwatch_version"] = __version__
    row["host"] = os.uname().nodename
    row["started_at"] = started_at
    row["finished_at"] = finished_at
    row["run_wall_s"] = float(run_wall_s)
    return row


def write_row(out_dir: str | Path, row: Mapping[str, Any]) -> Path:
    """Write one run's row atomically to ``OUT/runs/<run_id>.parquet``.

    The file is written under a hidden temporary name, flushed to disk and renamed, so
    readers and restarted sweeps never see a partial file. Writing the same run again
    replaces its file (a run id has at most one file).

    Parameters
    ----------
    out_dir
        The sweep's output folder.
    row
        From :func:`make_row`.

    Returns
    -------
    Path
        The run's file.
    """
    runs = Path(out_dir) / RUNS_DIR
    runs.mkdir(parents=True, exist_ok=True)
    final = runs / f"{row['run_id']}.parquet"
    tmp = runs / f".{row['run_id']}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp"
    table = pa.Table.from_pylist([dict(row)], schema=_schema(row))
    try:
        with tmp.open("wb") as fh:
            pq.write_table(table, fh)
            fh.flush()
            os.fsync(fh.fileno())
        tmp.replace(final)
    finally:
        tmp.unlink(missing_ok=True)
    return final


def finished_runs(out_dir: str | Path) -> dict[str, str]:
    """Run id → status of every run file in a sweep's output folder."""
    runs = Path(out_dir) / RUNS_DIR
    if not runs.is_dir():
        return {}
    out: dict[str, str] = {}
    for path in sorted(runs.glob("[!.]*.parquet")):
        try:
            status = pq.read_table(path, columns=["status"]).column("status")[0].as_py()
        except (OSError, pa.ArrowException, KeyError):
            continue  # not one of ours (or damaged): the run is done again
        out[path.stem] = str(status)
    return out


def remove_stale_tmp(out_dir: str | Path) -> int:
    """Delete temporary files left by writers that were killed; return how many."""
    runs = Path(out_dir) / RUNS_DIR
    n = 0
    for path in runs.glob(".*.tmp") if runs.is_dir() else ():
        path.unlink(missing_ok=True)
        n += 1
    return n


@contextlib.contextmanager
def lock_store(out_dir: str | Path) -> Iterator[None]:
    """Hold an exclusive lock on a sweep's output folder (one sweep writes at a time).

    The lock is an ``flock`` on ``OUT/.lock``; the operating system releases it when the
    process ends, however it ends, so a killed sweep never leaves a stale lock.

    Raises
    ------
    FleetwatchError
        Another sweep is writing to the folder.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with (out / ".lock").open("a") as fh:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise FleetwatchError(
                f"another sweep is writing to {out}; wait for it or use another --out folder"
            ) from None
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def load_results(path: str | Path) -> pd.DataFrame:
    """Read a results store into one DataFrame (one row per run).

    Parameters
    ----------
    path
        A sweep's output folder, its ``runs/`` folder or one run's ``.parquet`` file.

    Returns
    -------
    pandas.DataFrame
        Rows sorted by ``run_id``.

    Raises
    ------
    FleetwatchError
        Nothing to read at ``path``.
    """
    p = Path(path)
    if p.is_file():
        files = [p]
    elif (p / RUNS_DIR).is_dir():
        files = sorted((p / RUNS_DIR).glob("[!.]*.parquet"))
    elif p.is_dir():
        files = sorted(p.glob("[!.]*.parquet"))
    else:
        raise FleetwatchError(f"results {p} not found; give the --out folder of a fleetwatch sweep")
    if not files:
        raise FleetwatchError(f"no run results in {p}; run fleetwatch sweep first")
    frames = []
    for f in files:
        try:
            frames.append(pq.read_table(f).to_pandas())
        except (OSError, pa.ArrowException) as exc:
            raise FleetwatchError(f"cannot read results file {f} ({exc}); delete it and rerun") from None
    df = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
    return df.sort_values("run_id", kind="stable").reset_index(drop=True)


def _schema(row: Mapping[str, Any]) -> pa.Schema:
    """An explicit schema, so that every run file has the same column types."""
    fields = []
    for key, value in row.items():
        if isinstance(value, bool):
            t = pa.bool_()
        elif isinstance(value, int):
            t = pa.int64()
        elif isinstance(value, float):
            t = pa.float64()
        else:
            t = pa.string()
        fields.append(pa.field(key, t))
    return pa.schema(fields)


def _as_float(value: Any) -> float:
    if value is None:
        return math.nan
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _json_text(value: Any) -> str:
    return json.dumps(value, sort_keys=True, default=_json_default)


def _json_default(value: Any) -> Any:
    # numpy scalars and arrays arrive from the simulator's metrics.
    if hasattr(value, "tolist"):
        return value.tolist()
    return str(value)
