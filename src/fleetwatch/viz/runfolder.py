"""Read a run folder (``fleetwatch run --out RUN_DIR``) into typed column frames.

Everything the figures, the animation and the replay page show comes from here; nothing
is simulated again. The folder layout is documented in ``docs/figures.md`` and written
by :mod:`fleetwatch.sim`:

- ``config.toml``, ``summary.json``, ``stations.json`` at the top;
- one folder per strategy with ``trajectory.parquet`` (one row per arc traversal),
  ``events.parquet``, ``planner_calls.parquet``, ``plans.parquet``, ``parcels.parquet``,
  ``drones.parquet`` and ``metrics.json``.

Positions are not stored: a drone flies the arc ``from_node → to_node`` at constant
speed between ``t_start_s`` and ``t_end_s`` and waits (or charges) at its node between
arcs. :meth:`StrategyRun.state_at` interpolates them, with battery and parcel; the
replay page's JavaScript uses the same rules (``tests/viz`` checks they agree).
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

from fleetwatch._errors import FleetwatchError
from fleetwatch.information import InformationModel, beta_from_spec
from fleetwatch.network import RoadNetwork
from fleetwatch.params import Parameters

__all__ = [
    "LEGS",
    "SCHEMAS",
    "STRATEGY_ORDER",
    "DroneStates",
    "Frame",
    "RunFolder",
    "RunFolderError",
    "StrategyRun",
    "load_run",
]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

STRATEGY_ORDER = ("shortest", "distributed", "decentralized", "centralized")
"""The paper's strategies, in the order of its Table I."""
LEGS = ("pickup", "deliver", "charge")
"""Trajectory legs: flying to a pickup, delivering, flying to a charger."""

# Column kinds: "i" integer, "f" float, "s" string.
SCHEMAS: dict[str, dict[str, str]] = {
    "trajectory": {
        "drone": "i",
        "t_start_s": "f",
        "t_end_s": "f",
        "from_node": "i",
        "to_node": "i",
        "segment": "i",
        "leg": "s",
        "battery_pct": "f",
        "parcel": "i",
        "info_gain": "f",
    },
    "events": {"time_s": "f", "drone": "i", "kind": "s", "parcel": "i", "node": "i", "cluster": "s"},
    "planner_calls": {
        "call_id": "i",
        "time_s": "f",
        "trigger": "s",
        "members": "s",
        "k": "i",
        "planner": "s",
        "status": "s",
        "objective": "f",
        "objective_shortest": "f",
        "gap": "f",
        "cpu_s": "f",
        "wall_s": "f",
        "fallback_reason": "s",
    },
    "plans": {"call_id": "i", "drone": "i", "kind": "s", "seq": "i", "node": "i", "t_s": "f"},
    "parcels": {
        "parcel": "i",
        "release_s": "f",
        "origin": "i",
        "destination": "i",
        "drone": "i",
        "pickup_s": "f",
        "delivered_s": "f",
        "shortest_s": "f",
        "flown_s": "f",
        "delay_pct": "f",
    },
    "drones": {"drone": "i", "start_node": "i", "start_battery_pct": "f"},
}
"""Required columns of every parquet table of a strategy folder, with their kinds."""

# Tables a figure can do without (an old or partial run): read as empty frames.
_OPTIONAL = frozenset({"events", "planner_calls", "plans", "parcels"})


class RunFolderError(FleetwatchError):
    """A run folder is missing, incomplete or inconsistent."""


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
    def empty(cls, schema: Mapping[str, str]) -> Frame:
        """Return a frame with the columns of ``schema`` and no rows."""
        dt = {"i": np.int64, "f": np.float64, "s": np.str_}
        return cls({k: np.empty(0, dtype=dt[kind]) for k, kind in schema.items()})


@dataclass(frozen=True)
class DroneStates:
    """Where every drone is at one instant, and what it is doing.

    Attributes
    ----------
    time_s
        The instant.
    drone
        Drone ids.
    xy
        ``(n, 2)`` positions in network metres.
    state
        ``pickup``, ``deliver``, ``charge`` (flying that leg), ``charging`` (at a
        station) or ``idle`` (waiting at a node).
    battery_pct
        Battery charge, linear between the values logged at arc ends.
    parcel
        Parcel carried or about to be carried (``-1`` if none).
    node
        Node the drone is at, or the node it flies towards.
    """

    time_s: float
    drone: IntArray
    xy: FloatArray
    state: npt.NDArray[np.str_]
    battery_pct: FloatArray
    parcel: IntArray
    node: IntArray


def _read_parquet(path: Path, schema: Mapping[str, str], where: str) -> Frame:
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
    except Exception as exc:
        raise RunFolderError(
            f"{path} is not a readable parquet file ({exc}); run the simulation again"
        ) from None
    missing = [c for c in schema if c not in table.column_names]
    if missing:
        raise RunFolderError(
            f"{path} lacks column(s) {', '.join(missing)}; it was not written by this "
            f"fleetwatch version — run `fleetwatch run` again ({where})"
        )
    cols: dict[str, npt.NDArray[Any]] = {}
    for name, kind in schema.items():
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
        The tables (see :data:`SCHEMAS`); ``trajectory`` is sorted by drone then time.
    metrics
        ``metrics.json`` as a dictionary.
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
    consumption_pct_per_min: float = 1.68
    _index: dict[str, Any] = field(default_factory=dict, repr=False)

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

    def _drone_index(self) -> dict[int, Any]:
        if "drones" in self._index:
            return self._index["drones"]
        tr = self.trajectory
        start = {
            int(d): (int(n), float(b))
            for d, n, b in zip(
                self.drones["drone"], self.drones["start_node"], self.drones["start_battery_pct"], strict=True
            )
        }
        ev = self.events
        out: dict[int, Any] = {}
        for d in self.drone_ids:
            d = int(d)
            rows = np.flatnonzero(tr["drone"] == d)
            rows = rows[np.argsort(tr["t_start_s"][rows], kind="stable")]
            ts = tr["t_start_s"][rows]
            te = tr["t_end_s"][rows]
            b1 = tr["battery_pct"][rows]
            b0 = np.minimum(b1 + self.consumption_pct_per_min * (te - ts) / 60.0, 100.0)
            mine = ev["drone"] == d
            cs = np.sort(ev["time_s"][mine & (ev["kind"] == "charge_start")])
            ce = np.sort(ev["time_s"][mine & (ev["kind"] == "charge_end")])
            node0, bat0 = start.get(d, (int(tr["from_node"][rows[0]]) if rows.size else -1, 100.0))
            out[d] = {
                "rows": rows,
                "ts": ts,
                "te": te,
                "b0": b0,
                "b1": b1,
                "cs": cs,
                "ce": ce,
                "node0": node0,
                "bat0": bat0,
            }
        self._index["drones"] = out
        return out

    def state_at(self, t: float, xy: FloatArray) -> DroneStates:
        """Interpolate every drone's position, state, battery and parcel at time ``t``.

        Parameters
        ----------
        t
            Time in seconds from the start of the run.
        xy
            Node coordinates of the run's network (``RoadNetwork.xy``).

        Returns
        -------
        DroneStates
            One entry per drone, in :attr:`drone_ids` order.
        """
        tr = self.trajectory
        idx = self._drone_index()
        ids = self.drone_ids
        n = ids.shape[0]
        pos = np.zeros((n, 2))
        state = np.full(n, "idle", dtype="<U8")
        bat = np.zeros(n)
        parcel = np.full(n, -1, dtype=np.int64)
        node = np.full(n, -1, dtype=np.int64)
        for k, d in enumerate(ids):
            info = idx[int(d)]
            rows, ts, te = info["rows"], info["ts"], info["te"]
            i = int(np.searchsorted(ts, t, side="right")) - 1
            if i < 0:  # before its first arc: at the start node
                node[k] = info["node0"]
                pos[k] = xy[info["node0"]] if info["node0"] >= 0 else np.nan
                bat[k] = info["bat0"]
                if rows.size and tr["leg"][rows[0]] == "deliver":
                    parcel[k] = tr["parcel"][rows[0]]
                continue
            r = rows[i]
            a, b = int(tr["from_node"][r]), int(tr["to_node"][r])
            if t < te[i]:  # flying the arc
                dur = te[i] - ts[i]
                f = (t - ts[i]) / dur if dur > 0 else 1.0
                pos[k] = xy[a] + f * (xy[b] - xy[a])
                state[k] = tr["leg"][r]
                bat[k] = info["b0"][i] + f * (info["b1"][i] - info["b0"][i])
                parcel[k] = tr["parcel"][r]
                node[k] = b
                continue
            pos[k] = xy[b]
            node[k] = b
            bat[k] = info["b1"][i]
            nxt = i + 1 if i + 1 < rows.size else -1
            cs, ce = info["cs"], info["ce"]
            j = int(np.searchsorted(cs, t, side="right")) - 1
            if j >= 0 and cs[j] >= te[i] and (j >= ce.size or t < ce[j]):
                state[k] = "charging"
                # Charge linearly from the arrival charge to the next departure's.
                end = ce[j] if j < ce.size else np.inf
                target = info["b0"][nxt] if nxt >= 0 else 100.0
                if np.isfinite(end) and end > cs[j]:
                    g = min(max((t - cs[j]) / (end - cs[j]), 0.0), 1.0)
                    bat[k] = info["b1"][i] + g * (target - info["b1"][i])
            if nxt >= 0 and tr["leg"][rows[nxt]] == "deliver":
                parcel[k] = tr["parcel"][rows[nxt]]
        return DroneStates(float(t), ids.astype(np.int64), pos, state, bat, parcel, node)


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
        info = self.params.information
        beta = beta_from_spec(self.network, info.beta, base=info.beta_base, seed=self.params.seed)
        return InformationModel.from_network(self.network, beta, saturation_s=info.saturation_s)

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

    Raises
    ------
    RunFolderError
        The folder, ``config.toml`` or every strategy folder is missing, or a table
        lacks a column.
    """
    root = Path(path)
    if not root.is_dir():
        raise RunFolderError(f"run folder {root} not found; give the --out folder of `fleetwatch run`")
    cfg = root / "config.toml"
    if not cfg.is_file():
        raise RunFolderError(
            f"{root} has no config.toml, so it is not a run folder; give the --out folder of `fleetwatch run`"
        )
    params = Parameters.from_toml(cfg)
    summary = _read_json(root / "summary.json") if (root / "summary.json").is_file() else {}
    stations_file = root / "stations.json"
    stations = np.asarray(
        _read_json(stations_file).get("nodes", []) if stations_file.is_file() else [], dtype=np.int64
    )
    names = [str(s) for s in summary.get("strategies", [])]
    found = sorted(p.name for p in root.iterdir() if (p / "trajectory.parquet").is_file())
    names = [s for s in names if s in found] + [s for s in found if s not in names]
    names.sort(key=lambda s: STRATEGY_ORDER.index(s) if s in STRATEGY_ORDER else len(STRATEGY_ORDER))
    if not names:
        raise RunFolderError(
            f"{root} has no strategy folder with a trajectory.parquet; the run did not finish — "
            "run `fleetwatch run` again"
        )
    runs: dict[str, StrategyRun] = {}
    for name in names:
        folder = root / name
        tables: dict[str, Frame] = {}
        for table, schema in SCHEMAS.items():
            f = folder / f"{table}.parquet"
            if f.is_file():
                tables[table] = _read_parquet(f, schema, f"strategy {name}")
            elif table in _OPTIONAL or table == "drones":
                tables[table] = Frame.empty(schema)
            else:
                raise RunFolderError(f"{f} is missing; run `fleetwatch run` again")
        metrics_file = folder / "metrics.json"
        if metrics_file.is_file():
            metrics = _read_json(metrics_file)
        else:
            metrics = summary.get("table", {}).get(name, {})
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
            metrics=dict(metrics),
            consumption_pct_per_min=params.fleet.consumption_pct_per_min,
        )
    return RunFolder(
        path=root, params=params, summary=dict(summary), stations=stations, runs=runs, _network=network
    )
