"""Read a run folder (``fleetwatch run --out RUN_DIR``) into typed column frames.

Everything the figures, the animation, the replay page, the report and the recompute
show comes from here; nothing is simulated again. The layout is
:mod:`fleetwatch.runfolder.schema` (``docs/simulation.md``). Drone positions are not
stored; :mod:`fleetwatch.viz.states` interpolates them from the trajectory.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from fleetwatch._errors import RunFolderError
from fleetwatch.information import InformationModel, information_for
from fleetwatch.network import RoadNetwork
from fleetwatch.params import Parameters
from fleetwatch.runfolder.schema import (
    ALL_METRIC_KEYS,
    CALL_TIMING_COLUMNS,
    FORMAT_VERSION,
    TABLES,
    TIMING_KEYS,
    Column,
    in_table_order,
)

__all__ = ["Frame", "RunFolder", "StrategyRun", "folder_version", "load_run", "read_frame"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

# Tables a figure can do without (an old or partial run): read as empty frames.
_OPTIONAL = frozenset({"events", "planner_calls", "plans", "parcels", "drones"})


@dataclass(frozen=True)
class Frame:
    """Columns of one table as numpy arrays of equal length.

    Integers are ``int64``, floats ``float64`` and strings numpy unicode arrays.
    """

    columns: Mapping[str, npt.NDArray[Any]]

    def __getitem__(self, name: str) -> npt.NDArray[Any]:
        return self.columns[name]

    def __len__(self) -> int:
        return int(next(iter(self.columns.values())).shape[0]) if self.columns else 0

    def __iter__(self) -> Iterator[str]:
        return iter(self.columns)

    def take(self, rows: npt.ArrayLike) -> Frame:
        """Return the rows selected by a boolean mask or an index array."""
        idx = np.asarray(rows)
        return Frame({k: v[idx] for k, v in self.columns.items()})

    @classmethod
    def empty(cls, table: str) -> Frame:
        """Return a frame with the columns of log ``table`` and no rows."""
        return cls({c.name: np.empty(0, dtype=_DTYPES[c.kind]) for c in TABLES[table]})


_DTYPES: dict[str, Any] = {"i": np.int64, "f": np.float64, "s": np.str_}


def read_frame(path: str | Path, table: str, *, extra: tuple[str, ...] = ()) -> Frame:
    """Read one Parquet log of a strategy folder, typed as :data:`~fleetwatch.runfolder.schema.TABLES` says.

    Parameters
    ----------
    path
        The ``.parquet`` file.
    table
        Its table name (a key of ``TABLES``).
    extra
        Further float columns to read when present (version 1 timing columns).

    Returns
    -------
    Frame

    Raises
    ------
    RunFolderError
        The file is unreadable or lacks a column.
    """
    p = Path(path)
    return _read_parquet(p, TABLES[table], f"strategy {p.parent.name}", extra)


def _read_parquet(path: Path, schema: tuple[Column, ...], where: str, extra: tuple[str, ...] = ()) -> Frame:
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
    except Exception as exc:
        raise RunFolderError(
            f"{path} is not a readable parquet file ({exc}); run the simulation again"
        ) from None
    missing = [c.name for c in schema if c.name not in table.column_names]
    if missing:
        raise RunFolderError(
            f"{path} lacks column(s) {', '.join(missing)}; it was not written by this "
            f"fleetwatch version — run `fleetwatch run` again ({where})"
        )
    cols: dict[str, npt.NDArray[Any]] = {}
    kinds = [(c.name, c.kind) for c in schema] + [(x, "f") for x in extra if x in table.column_names]
    for name, kind in kinds:
        raw = table.column(name).to_numpy(zero_copy_only=False)
        if kind == "i":
            cols[name] = np.asarray(raw, dtype=np.int64)
        elif kind == "f":
            cols[name] = np.asarray(raw, dtype=np.float64)
        else:
            cols[name] = np.asarray(["" if v is None else str(v) for v in raw], dtype=np.str_)
    return Frame(cols)


@dataclass(frozen=True, eq=False)
class StrategyRun:
    """The logs of one strategy in a run folder.

    Attributes
    ----------
    name
        Strategy name (the folder's name).
    trajectory, events, planner_calls, plans, parcels, drones
        The tables (see :data:`~fleetwatch.runfolder.schema.TABLES`); ``trajectory`` is
        sorted by drone then time.
    metrics
        ``metrics.json`` as a dictionary.
    timing
        ``timing.json`` as a dictionary (``{}`` when absent).
    consumption_pct_per_min
        Battery use while flying, to estimate the charge at the start of an arc.
    """

    name: str
    trajectory: Frame
    events: Frame
    planner_calls: Frame
    plans: Frame
    parcels: Frame
    drones: Frame
    metrics: dict[str, Any]
    consumption_pct_per_min: float
    timing: dict[str, Any] = field(default_factory=dict)

    @property
    def all_metrics(self) -> dict[str, Any]:
        """``metrics`` and the timing metrics in one dictionary (Table I's six included)."""
        both = {**self.metrics, **{k: self.timing[k] for k in TIMING_KEYS if k in self.timing}}
        return {k: both[k] for k in ALL_METRIC_KEYS if k in both} | both

    # ------------------------------------------------------------------ time
    @property
    def horizon_s(self) -> float:
        """End of the run: ``metrics.horizon_s`` or the last arc's end."""
        h = self.metrics.get("horizon_s")
        t_last = float(self.trajectory["t_end_s"].max()) if len(self.trajectory) else 0.0
        if isinstance(h, int | float) and np.isfinite(h) and h > 0:
            return max(float(h), t_last)
        return t_last

    @cached_property
    def _by_end(self) -> IntArray:
        return np.argsort(self.trajectory["t_end_s"], kind="stable")

    def cumulative_info_gain(self) -> tuple[FloatArray, FloatArray]:
        """Return ``(t_s, gain)``: the running sum of ``info_gain`` at each arc end.

        The curve starts at ``(0, 0)``; it is a step function (constant between arcs).
        """
        order = self._by_end
        t = np.concatenate([[0.0], self.trajectory["t_end_s"][order]])
        g = np.concatenate([[0.0], np.cumsum(self.trajectory["info_gain"][order])])
        return t, g

    def last_visit(self, t: float, n_segments: int) -> FloatArray:
        """Last-visit time of every segment at time ``t`` (``-inf``: not yet visited)."""
        tr = self.trajectory
        done = tr["t_end_s"] <= t
        seg = tr["segment"][done]
        if seg.size and int(seg.max()) >= n_segments:
            raise RunFolderError(
                f"{self.name}/trajectory.parquet names segment {int(seg.max())} but the network "
                f"has {n_segments}; config.toml names another network than the run used"
            )
        out = np.full(n_segments, -np.inf)
        np.maximum.at(out, seg, tr["t_end_s"][done])
        return out

    def visit_counts(self, t: float, n_segments: int) -> IntArray:
        """Number of traversals of every segment completed by time ``t``."""
        tr = self.trajectory
        seg = tr["segment"][tr["t_end_s"] <= t]
        return np.bincount(seg, minlength=n_segments).astype(np.int64)[:n_segments]

    # ------------------------------------------------------------------ drones
    def cluster_events(self) -> npt.NDArray[np.bool_]:
        """Mask of events that mark a cluster forming: ``merge``, or a ``replan`` of ≥ 2 drones."""
        ev = self.events
        joint = np.char.find(ev["cluster"].astype(str), ";") >= 0
        return np.asarray((ev["kind"] == "merge") | ((ev["kind"] == "replan") & joint))

    @property
    def drone_ids(self) -> IntArray:
        """Ids of all drones (from ``drones.parquet``, else the trajectory)."""
        if len(self.drones):
            return np.sort(self.drones["drone"])
        return np.unique(self.trajectory["drone"])


@dataclass(frozen=True, eq=False)
class RunFolder:
    """A run folder: parameters, summary, stations and one :class:`StrategyRun` each.

    Build it with :func:`load_run`. The network and the information model are rebuilt
    on first use from ``config.toml`` (unless a network was passed to :func:`load_run`).
    """

    path: Path
    params: Parameters
    summary: dict[str, Any]
    stations: IntArray
    runs: dict[str, StrategyRun]
    _network: RoadNetwork | None = None

    @property
    def strategies(self) -> list[str]:
        """Strategy names present, in Table I order (unknown names last)."""
        return list(self.runs)

    def strategy(self, name: str | None = None) -> StrategyRun:
        """Return strategy ``name``; by default the proposed one (``decentralized``) if present.

        Raises
        ------
        RunFolderError
            The run has no such strategy (the message lists those it has).
        """
        if name is None:
            name = "decentralized" if "decentralized" in self.runs else self.strategies[-1]
        if name not in self.runs:
            raise RunFolderError(
                f"run {self.path} has no strategy {name!r}; choose one of {', '.join(self.runs)}"
            )
        return self.runs[name]

    @cached_property
    def network(self) -> RoadNetwork:
        """The road network the run used, rebuilt from ``config.toml``."""
        if self._network is not None:
            return self._network
        spec = self.params.network
        p = Path(spec).expanduser()
        if not p.is_absolute() and not p.exists() and (self.path / p).exists():
            spec = str(self.path / p)  # a path written relative to the run folder
        from fleetwatch.network import load_network

        return load_network(spec)

    @cached_property
    def information(self) -> InformationModel:
        """β, ω and R^max of the run (from ``config.toml``)."""
        return information_for(self.network, self.params)

    @property
    def comm_range_m(self) -> float:
        """Communication range R_c in metres (``planning.comm_range_m``)."""
        return float(self.params.planning.comm_range_m)

    @property
    def horizon_s(self) -> float:
        """The longest horizon over the strategies."""
        return max(r.horizon_s for r in self.runs.values())


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise RunFolderError(f"{path} is not valid JSON ({exc}); run the simulation again") from None


def folder_version(root: str | Path) -> int:
    """The format version of the run folder ``root``.

    ``runfolder.json`` names it; a folder without that file was written before the
    marker existed and is version 1.

    Raises
    ------
    RunFolderError
        The version is not one this fleetwatch reads (newer, or not a positive integer).
    """
    marker = Path(root) / "runfolder.json"
    if not marker.is_file():
        return 1
    raw = _read_json(marker)
    v = raw.get("format_version") if isinstance(raw, dict) else None
    if not isinstance(v, int) or isinstance(v, bool) or not 1 <= v <= FORMAT_VERSION:
        raise RunFolderError(
            f"{marker} has format version {v!r}, which this fleetwatch does not read (it reads 1 to "
            f"{FORMAT_VERSION}); upgrade fleetwatch (pip install -U fleetwatch) or run `fleetwatch run` again"
        )
    return v


def _timing(folder: Path, version: int, metrics: dict[str, Any], calls: Frame) -> dict[str, Any]:
    if version >= 2:
        f = folder / "timing.json"
        return dict(_read_json(f)) if f.is_file() else {}
    # Version 1 kept the timings among the metrics and in the planner log.
    out: dict[str, Any] = {k: metrics.pop(k) for k in TIMING_KEYS if k in metrics}
    for col in CALL_TIMING_COLUMNS:
        if col in calls.columns:
            out[f"call_{col}"] = [float(v) for v in calls[col]]
    return out


def load_run(path: str | Path, *, network: RoadNetwork | None = None) -> RunFolder:
    """Read a run folder written by ``fleetwatch run --out``.

    Parameters
    ----------
    path
        The run folder.
    network
        The network the run used; by default it is rebuilt from ``config.toml``.

    Returns
    -------
    RunFolder
        Strategies in the paper's Table I order.

    Raises
    ------
    RunFolderError
        The folder, ``config.toml`` or every strategy folder is missing, a table lacks
        a column, or the format version is unknown.
    """
    root = Path(path)
    if not root.is_dir():
        raise RunFolderError(f"run folder {root} not found; give the --out folder of `fleetwatch run`")
    cfg = root / "config.toml"
    if not cfg.is_file():
        raise RunFolderError(
            f"{root} has no config.toml, so it is not a run folder; give the --out folder of `fleetwatch run`"
        )
    version = folder_version(root)
    params = Parameters.from_toml(cfg)
    summary = _read_json(root / "summary.json") if (root / "summary.json").is_file() else {}
    stations_file = root / "stations.json"
    stations = np.asarray(
        _read_json(stations_file).get("nodes", []) if stations_file.is_file() else [], dtype=np.int64
    )
    names = [str(s) for s in summary.get("strategies", [])]
    found = sorted(p.name for p in root.iterdir() if (p / "trajectory.parquet").is_file())
    names = in_table_order([s for s in names if s in found] + [s for s in found if s not in names])
    if not names:
        raise RunFolderError(
            f"{root} has no strategy folder with a trajectory.parquet; the run did not finish — "
            "run `fleetwatch run` again"
        )
    extra = CALL_TIMING_COLUMNS if version == 1 else ()
    runs: dict[str, StrategyRun] = {}
    for name in names:
        folder = root / name
        tables: dict[str, Frame] = {}
        for table, schema in TABLES.items():
            f = folder / f"{table}.parquet"
            if f.is_file():
                tables[table] = _read_parquet(
                    f, schema, f"strategy {name}", extra if table == "planner_calls" else ()
                )
            elif table in _OPTIONAL:
                tables[table] = Frame.empty(table)
            else:
                raise RunFolderError(f"{f} is missing; run `fleetwatch run` again")
        metrics_file = folder / "metrics.json"
        if metrics_file.is_file():
            metrics = dict(_read_json(metrics_file))
        else:
            metrics = dict(summary.get("table", {}).get(name, {}))
        timing = _timing(folder, version, metrics, tables["planner_calls"])
        tr = tables["trajectory"]
        order = np.lexsort((tr["t_start_s"], tr["drone"]))
        runs[name] = StrategyRun(
            name=name,
            trajectory=tr.take(order),
            events=tables["events"],
            planner_calls=tables["planner_calls"],
            plans=tables["plans"],
            parcels=tables["parcels"],
            drones=tables["drones"],
            metrics=metrics,
            timing=timing,
            consumption_pct_per_min=params.fleet.consumption_pct_per_min,
        )
    return RunFolder(
        path=root, params=params, summary=dict(summary), stations=stations, runs=runs, _network=network
    )
