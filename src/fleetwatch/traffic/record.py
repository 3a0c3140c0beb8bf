"""SUMO ``edgeData`` → ``traffic.parquet``: the true traffic state per arc and interval.

One row per fleetwatch arc (segment and direction) and recording interval, the full
grid (an interval without cars is a row too). Columns (:data:`TRAFFIC_SCHEMA`):

=================  =======  ==========================================================
column             type     meaning
=================  =======  ==========================================================
``interval``       int64    interval index ``k`` (0 = the first after the warm-up)
``t_start_s``      float64  start of the interval on the drone clock (``k · Δ``)
``t_end_s``        float64  its end
``segment``        int64    fleetwatch segment
``direction``      int64    0: ``seg_u → seg_v`` (arc ``2s``), 1: back (arc ``2s+1``)
``arc``            int64    fleetwatch arc (``2·segment + direction``)
``speed_mps``      float64  space-mean speed = VKT / vehicle-hours; the speed limit
                            when no car was on the arc
``density_veh_km`` float64  mean number of cars per km of the arc (all lanes)
``occupancy_pct``  float64  share of lane length occupied by cars (SUMO ``occupancy``)
``flow_veh_h``     float64  space-mean flow ``q = k · v`` (cars per hour)
``vkt_km``         float64  vehicle-kilometres travelled on the arc in the interval
``entered``        int64    cars that entered the arc (SUMO ``entered``)
``left``           int64    cars that left it (``left``)
``departed``       int64    cars that started their trip on it
``arrived``        int64    cars that ended their trip on it
``free_speed_mps`` float64  speed limit of the arc
``length_m``       float64  SUMO length of the arc
=================  =======  ==========================================================

Times are on the drone clock: SUMO's clock minus the warm-up.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pyarrow as pa
import pyarrow.parquet as pq

from fleetwatch.traffic._sumo import TrafficError
from fleetwatch.traffic.bridge import SumoNetwork
from fleetwatch.traffic.settings import TrafficParams
from fleetwatch.traffic.streets import DEFAULT_PROFILE

__all__ = ["TRAFFIC_FILE", "TRAFFIC_SCHEMA", "edgedata_to_table", "write_traffic"]

TRAFFIC_FILE = "traffic.parquet"

_I, _F = pa.int64(), pa.float64()
TRAFFIC_SCHEMA = pa.schema(
    [
        ("interval", _I),
        ("t_start_s", _F),
        ("t_end_s", _F),
        ("segment", _I),
        ("direction", _I),
        ("arc", _I),
        ("speed_mps", _F),
        ("density_veh_km", _F),
        ("occupancy_pct", _F),
        ("flow_veh_h", _F),
        ("vkt_km", _F),
        ("entered", _I),
        ("left", _I),
        ("departed", _I),
        ("arrived", _I),
        ("free_speed_mps", _F),
        ("length_m", _F),
    ]
)
"""Columns of ``traffic.parquet``."""

_SUMS = ("sampledSeconds", "vkm", "occ_len", "entered", "left", "departed", "arrived")


def edgedata_to_table(edgedata: Path, net: SumoNetwork, params: TrafficParams) -> pa.Table:
    """Aggregate SUMO ``edgeData`` per fleetwatch arc and interval.

    Several SUMO edges of one arc (an OSM-built network) are pooled: vehicle-seconds
    and vehicle-kilometres add up, speed is their ratio, density is vehicle-seconds
    over interval × length.
    """
    n_int, n_arcs, dt = params.n_intervals, net.n_arcs, params.interval_s
    acc = {k: np.zeros((n_int, n_arcs)) for k in _SUMS}
    index = net.edge_index()
    k = -1
    for event, el in ET.iterparse(edgedata, events=("start", "end")):
        if event == "start":
            if el.tag == "interval":
                k = round((float(el.get("begin", "nan")) - params.warmup_s) / dt)
            continue
        if el.tag == "edge" and 0 <= k < n_int:
            row = index.get(str(el.get("id")))
            arc = int(net.edge_arc[row]) if row is not None else -1
            if row is not None and arc >= 0:
                sampled = float(el.get("sampledSeconds", "0"))
                speed = float(el.get("speed", "0") or 0.0)
                acc["sampledSeconds"][k, arc] += sampled
                acc["vkm"][k, arc] += sampled * speed / 1000.0
                acc["occ_len"][k, arc] += float(el.get("occupancy", "0")) * float(net.edge_length_m[row])
                for name in ("entered", "left", "departed", "arrived"):
                    acc[name][k, arc] += float(el.get(name, "0"))
        if el.tag in ("edge", "interval"):
            el.clear()
    return _table(acc, net, params, dt, n_int)


def _table(
    acc: dict[str, npt.NDArray[np.float64]], net: SumoNetwork, params: TrafficParams, dt: float, n_int: int
) -> pa.Table:
    n_arcs = net.n_arcs
    length = net.arc_length_m
    # An arc without a SUMO edge (an OSM-built network that dropped it) carries no
    # cars; it gets the default limit so that its state is defined.
    free = np.where(np.isfinite(net.arc_free_speed_mps), net.arc_free_speed_mps, DEFAULT_PROFILE.speed_mps)
    vhs = acc["sampledSeconds"]
    vkm = acc["vkm"]
    with np.errstate(invalid="ignore", divide="ignore"):
        speed = np.where(vhs > 0, vkm * 1000.0 / np.where(vhs > 0, vhs, 1.0), free[None, :])
        dens = np.where(length > 0, vhs / dt / (length / 1000.0), 0.0)
        occ = np.where(length > 0, acc["occ_len"] / np.where(length > 0, length, 1.0), 0.0)
    flow = dens * speed * 3.6
    kk, aa = np.meshgrid(np.arange(n_int), np.arange(n_arcs), indexing="ij")
    cols = {
        "interval": kk.ravel(),
        "t_start_s": kk.ravel() * dt,
        "t_end_s": (kk.ravel() + 1) * dt,
        "segment": aa.ravel() // 2,
        "direction": aa.ravel() % 2,
        "arc": aa.ravel(),
        "speed_mps": speed.ravel(),
        "density_veh_km": dens.ravel(),
        "occupancy_pct": occ.ravel(),
        "flow_veh_h": flow.ravel(),
        "vkt_km": vkm.ravel(),
        "entered": np.rint(acc["entered"]).astype(np.int64).ravel(),
        "left": np.rint(acc["left"]).astype(np.int64).ravel(),
        "departed": np.rint(acc["departed"]).astype(np.int64).ravel(),
        "arrived": np.rint(acc["arrived"]).astype(np.int64).ravel(),
        "free_speed_mps": np.broadcast_to(free, (n_int, n_arcs)).ravel(),
        "length_m": np.broadcast_to(length, (n_int, n_arcs)).ravel(),
    }
    return pa.Table.from_pydict(cols, schema=TRAFFIC_SCHEMA)


def write_traffic(table: pa.Table, folder: Path) -> Path:
    """Write ``traffic.parquet`` into ``folder``."""
    if table.schema != TRAFFIC_SCHEMA:
        raise TrafficError("traffic table does not have the traffic.parquet schema")
    path = folder / TRAFFIC_FILE
    pq.write_table(table, path)
    return path
