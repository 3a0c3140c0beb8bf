"""The true traffic state of a study as dense ``(interval, arc)`` arrays.

:func:`load_traffic` reads ``traffic.parquet`` (a file or the folder holding it, see
:mod:`fleetwatch.traffic.record`) and ``traffic.json`` beside it. Only pyarrow is
needed, not SUMO: a built study can be evaluated, and used as a β source, anywhere.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from fleetwatch.traffic._sumo import TrafficError
from fleetwatch.traffic.record import TRAFFIC_FILE, TRAFFIC_SCHEMA

__all__ = ["META_FILE", "TrafficData", "load_traffic", "save_traffic", "traffic_from_arrays"]

FloatArray = npt.NDArray[np.float64]
META_FILE = "traffic.json"


@dataclass(frozen=True, eq=False)
class TrafficData:
    """True traffic per interval and arc (arrays of shape ``(n_intervals, n_arcs)``).

    Attributes
    ----------
    interval_s
        Length of an interval (s); interval ``k`` spans ``[k Δ, (k+1) Δ)``.
    speed_mps, density_veh_km, flow_veh_h, vkt_km
        Space-mean speed, density, flow and vehicle-km per interval and arc.
    free_speed_mps, length_m
        Speed limit and length per arc.
    meta
        ``traffic.json`` (parameters, network, timings), empty if absent.
    """

    interval_s: float
    speed_mps: FloatArray
    density_veh_km: FloatArray
    flow_veh_h: FloatArray
    vkt_km: FloatArray
    free_speed_mps: FloatArray
    length_m: FloatArray
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def n_intervals(self) -> int:
        """Number of intervals."""
        return int(self.speed_mps.shape[0])

    @property
    def n_arcs(self) -> int:
        """Number of arcs (twice the segments)."""
        return int(self.speed_mps.shape[1])

    @property
    def n_segments(self) -> int:
        """Number of segments."""
        return self.n_arcs // 2

    @property
    def horizon_s(self) -> float:
        """End of the last interval (s)."""
        return self.n_intervals * self.interval_s

    @property
    def t_end_s(self) -> FloatArray:
        """End of every interval (s)."""
        return np.arange(1, self.n_intervals + 1, dtype=np.float64) * self.interval_s

    def segment_vkt_km(self) -> FloatArray:
        """Vehicle-km per interval and segment (both directions), ``(n_intervals, n_segments)``."""
        return self.vkt_km[:, 0::2] + self.vkt_km[:, 1::2]


def traffic_from_arrays(
    speed_mps: npt.ArrayLike,
    density_veh_km: npt.ArrayLike,
    *,
    interval_s: float,
    length_m: npt.ArrayLike,
    free_speed_mps: npt.ArrayLike | None = None,
    meta: dict[str, Any] | None = None,
) -> TrafficData:
    """Build :class:`TrafficData` from speed and density arrays (flow and VKT follow).

    ``flow = density · speed`` and ``VKT = density · length · interval · speed``; this is
    how hand-made truths for tests and examples are written.
    """
    v = np.atleast_2d(np.asarray(speed_mps, dtype=np.float64))
    k = np.atleast_2d(np.asarray(density_veh_km, dtype=np.float64))
    if v.shape != k.shape or v.shape[1] % 2:
        raise TrafficError("speed and density need the same (interval, arc) shape with an even arc count")
    length = np.broadcast_to(np.asarray(length_m, dtype=np.float64), (v.shape[1],)).copy()
    free = v.max(axis=0) if free_speed_mps is None else np.asarray(free_speed_mps, dtype=np.float64)
    flow = k * v * 3.6
    vkt = k * (length / 1000.0) * (v * interval_s / 1000.0)
    return TrafficData(
        float(interval_s),
        v,
        k,
        flow,
        vkt,
        np.broadcast_to(free, (v.shape[1],)).copy(),
        length,
        dict(meta or {}),
    )


def load_traffic(path: str | Path) -> TrafficData:
    """Read a traffic study (its folder or its ``traffic.parquet``).

    Raises
    ------
    TrafficError
        The file is missing, unreadable, lacks columns or is not a full grid.
    """
    import pyarrow.parquet as pq

    p = Path(path)
    file = p / TRAFFIC_FILE if p.is_dir() else p
    if not file.is_file():
        raise TrafficError(f"no {TRAFFIC_FILE} at {p}; build one with `fleetwatch traffic build --out DIR`")
    try:
        table = pq.read_table(file)
    except Exception as exc:
        raise TrafficError(
            f"{file} is not a readable parquet file ({exc}); build the traffic again"
        ) from None
    missing = [c for c in TRAFFIC_SCHEMA.names if c not in table.column_names]
    if missing:
        raise TrafficError(f"{file} lacks column(s) {', '.join(missing)}; build the traffic again")
    col = {c: table.column(c).to_numpy() for c in ("interval", "arc", "t_start_s", "t_end_s")}
    n_int = int(col["interval"].max()) + 1 if table.num_rows else 0
    n_arcs = int(col["arc"].max()) + 1 if table.num_rows else 0
    if n_int == 0 or table.num_rows != n_int * n_arcs:
        raise TrafficError(f"{file} is not a full interval × arc grid; build the traffic again")
    order = np.lexsort((col["arc"], col["interval"]))

    def grid(name: str) -> FloatArray:
        return np.asarray(table.column(name).to_numpy(), dtype=np.float64)[order].reshape(n_int, n_arcs)

    interval_s = float(col["t_end_s"][order][0] - col["t_start_s"][order][0])
    meta_file = file.parent / META_FILE
    meta = json.loads(meta_file.read_text(encoding="utf-8")) if meta_file.is_file() else {}
    return TrafficData(
        interval_s=interval_s,
        speed_mps=grid("speed_mps"),
        density_veh_km=grid("density_veh_km"),
        flow_veh_h=grid("flow_veh_h"),
        vkt_km=grid("vkt_km"),
        free_speed_mps=grid("free_speed_mps")[0],
        length_m=grid("length_m")[0],
        meta=meta,
    )


def save_traffic(truth: TrafficData, folder: str | Path) -> Path:
    """Write ``truth`` as ``traffic.parquet`` (and ``traffic.json``) into ``folder``.

    The counts SUMO records (``entered``, ``left``, ``departed``, ``arrived``) are not
    part of :class:`TrafficData` and are written as 0; occupancy is written as NaN.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    d = Path(folder)
    d.mkdir(parents=True, exist_ok=True)
    n_int, n_arcs, dt = truth.n_intervals, truth.n_arcs, truth.interval_s
    kk, aa = np.meshgrid(np.arange(n_int), np.arange(n_arcs), indexing="ij")
    k, a = kk.ravel(), aa.ravel()
    zeros = np.zeros(k.shape[0], dtype=np.int64)
    cols = {
        "interval": k,
        "t_start_s": k * dt,
        "t_end_s": (k + 1) * dt,
        "segment": a // 2,
        "direction": a % 2,
        "arc": a,
        "speed_mps": truth.speed_mps.ravel(),
        "density_veh_km": truth.density_veh_km.ravel(),
        "occupancy_pct": np.full(k.shape[0], np.nan),
        "flow_veh_h": truth.flow_veh_h.ravel(),
        "vkt_km": truth.vkt_km.ravel(),
        "entered": zeros,
        "left": zeros,
        "departed": zeros,
        "arrived": zeros,
        "free_speed_mps": np.broadcast_to(truth.free_speed_mps, (n_int, n_arcs)).ravel(),
        "length_m": np.broadcast_to(truth.length_m, (n_int, n_arcs)).ravel(),
    }
    path = d / TRAFFIC_FILE
    pq.write_table(pa.Table.from_pydict(cols, schema=TRAFFIC_SCHEMA), path)
    (d / META_FILE).write_text(json.dumps(truth.meta, indent=2) + "\n", encoding="utf-8")
    return path
