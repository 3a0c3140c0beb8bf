"""Build a traffic study: SUMO network, demand, simulation, ``traffic.parquet``.

The study folder holds ``network.{nod,edg,net}.xml``, ``routes.rou.xml``,
``recording.add.xml``, SUMO's ``edgedata.xml`` and ``sumo.log``, the recorded
``traffic.parquet`` and ``traffic.json`` (parameters, network, counts and wall times).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from fleetwatch.network import RoadNetwork
from fleetwatch.traffic._sumo import sumo_version
from fleetwatch.traffic.bridge import sumo_network, sumo_network_from_osm
from fleetwatch.traffic.data import META_FILE, TrafficData, load_traffic
from fleetwatch.traffic.demand import make_trips, write_trips
from fleetwatch.traffic.record import edgedata_to_table, write_traffic
from fleetwatch.traffic.routes import fastest_routes
from fleetwatch.traffic.settings import TrafficParams
from fleetwatch.traffic.simulate import run_sumo
from fleetwatch.traffic.streets import DEFAULT_PROFILE

__all__ = ["build_traffic"]


def build_traffic(
    network: RoadNetwork,
    out_dir: str | Path,
    params: TrafficParams | None = None,
    *,
    network_spec: str | None = None,
    osm_file: str | Path | None = None,
    progress: bool = False,
) -> TrafficData:
    """Simulate the car traffic of ``network`` with SUMO and record it.

    Parameters
    ----------
    network
        The fleetwatch road network.
    out_dir
        Study folder (created).
    params
        Demand and simulation parameters (default :class:`TrafficParams`).
    network_spec
        The network spec to note in ``traffic.json`` (what ``--network`` was).
    osm_file
        Build the SUMO network from this ``.osm`` file (``netconvert --osm-files``)
        instead of from ``network``'s segments; ``network`` must be loaded from it.
    progress
        Show a progress bar of the SUMO run.

    Returns
    -------
    TrafficData
        The recorded truth (also in ``out_dir/traffic.parquet``).
    """
    p = params or TrafficParams()
    d = Path(out_dir).resolve()  # SUMO runs with the study folder as its cwd
    d.mkdir(parents=True, exist_ok=True)
    wall: dict[str, float] = {}
    t0 = time.perf_counter()
    net = (
        sumo_network_from_osm(osm_file, network, d)
        if osm_file is not None
        else sumo_network(network, d, junction_type=p.junction_type)
    )
    wall["netconvert_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    trips = make_trips(network, p)
    speed = np.asarray(net.arc_free_speed_mps[0::2], dtype=np.float64)
    speed = np.where(np.isfinite(speed) & (speed > 0), speed, DEFAULT_PROFILE.speed_mps)
    routes = fastest_routes(network, speed, trips.origin, trips.destination)
    trips_file = write_trips(trips, routes, d / "routes.rou.xml", offset_s=p.warmup_s)
    wall["demand_s"] = time.perf_counter() - t0
    edgedata, wall["sumo_s"], summary = run_sumo(net.net_file, trips_file, d, p, progress=progress)
    t0 = time.perf_counter()
    table = edgedata_to_table(edgedata, net, p)
    write_traffic(table, d)
    wall["record_s"] = time.perf_counter() - t0
    meta: dict[str, Any] = {
        "params": p.as_dict(),
        "network": network_spec or network.name,
        "n_segments": network.n_segments,
        "n_arcs": network.n_arcs,
        "sumo_edges": len(net.edge_ids),
        "sumo_edges_unmapped": int((net.edge_arc < 0).sum()),
        "trips": trips.n,
        "commute_trips": int(trips.commute.sum()),
        "sumo": sumo_version(),
        "sumo_summary": summary,
        "wall_s": wall,
    }
    (d / META_FILE).write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
    return load_traffic(d)
