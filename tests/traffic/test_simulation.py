"""A tiny SUMO run: recorded states make physical sense, and a seed fixes them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from fleetwatch.network import RoadNetwork
from fleetwatch.traffic import TrafficParams, build_traffic, demand_rate, load_traffic, make_trips

from .conftest import tiny_grid


def test_tiny_study_is_physical(tiny_study: Path) -> None:
    """Speeds within the limits, non-negative densities and flows, q = k·v, traffic present."""
    t = load_traffic(tiny_study)
    assert t.n_intervals == 15 and t.n_arcs == 2 * tiny_grid().n_segments
    assert np.all(t.speed_mps >= 0) and np.all(t.speed_mps <= t.free_speed_mps[None, :] + 1e-6)
    assert np.all(t.density_veh_km >= 0) and np.all(t.flow_veh_h >= 0)
    assert np.allclose(t.flow_veh_h, t.density_veh_km * t.speed_mps * 3.6)
    assert t.vkt_km.sum() > 0
    assert t.meta["trips"] > 0 and t.meta["n_segments"] == tiny_grid().n_segments


def test_cars_are_conserved_at_every_node(tiny_study: Path) -> None:
    """At every node, cars leaving incoming arcs ≈ cars entering outgoing arcs over the run."""
    net = tiny_grid()
    tab = pq.read_table(tiny_study / "traffic.parquet").to_pydict()
    arc = np.asarray(tab["arc"])
    left = np.bincount(arc, np.asarray(tab["left"], dtype=float), minlength=net.n_arcs)
    entered = np.bincount(arc, np.asarray(tab["entered"], dtype=float), minlength=net.n_arcs)
    into = np.bincount(net.arc_head, left, minlength=net.n_nodes)
    out_of = np.bincount(net.arc_tail, entered, minlength=net.n_nodes)
    assert into.sum() > 50
    # A car crossing a node in the last second of an interval may be counted on either
    # side of the boundary of the recording, so allow one car per node and interval edge.
    assert np.all(np.abs(into - out_of) <= 2)


def test_corridor_conserves_vehicles(tmp_path: Path, need_sumo: None) -> None:
    """On a 1 × 5 corridor, the cars that entered it equal those that left it plus those still on it."""
    net = RoadNetwork.grid(1, 5, 250.0)
    params = TrafficParams(seed=2, horizon_s=600.0, warmup_s=0.0, trips_per_km_h=200.0, min_trip_m=400.0)
    build_traffic(net, tmp_path, params)
    tab = pq.read_table(tmp_path / "traffic.parquet").to_pydict()
    departed, arrived = sum(tab["departed"]), sum(tab["arrived"])
    assert departed > 20
    log = (tmp_path / "sumo.log").read_text(encoding="utf-8")
    running = int(log.split("Running:")[1].split()[0]) if "Running:" in log else 0
    assert departed == arrived + running


def test_same_seed_same_traffic(tmp_path: Path, tiny_study: Path, tiny_params: TrafficParams) -> None:
    """The same seed gives an identical traffic.parquet; another seed gives other traffic."""
    again = tmp_path / "again"
    build_traffic(tiny_grid(), again, tiny_params)
    a = pq.read_table(tiny_study / "traffic.parquet")
    b = pq.read_table(again / "traffic.parquet")
    assert a.equals(b)
    other = TrafficParams(**{**tiny_params.as_dict(), "seed": 5})
    assert make_trips(tiny_grid(), other).n != make_trips(tiny_grid(), tiny_params).n or not np.array_equal(
        make_trips(tiny_grid(), other).origin, make_trips(tiny_grid(), tiny_params).origin
    )


def test_peak_profile() -> None:
    """The demand rate is the off-peak rate far from the peak and F times it at the peak."""
    p = TrafficParams(horizon_s=3600.0, trips_per_km_h=36.0, peak_factor=3.0)
    base = 36.0 * 10.0 / 3600.0
    assert demand_rate(1800.0, p, 10.0) == pytest.approx(3.0 * base)
    assert demand_rate(-20000.0, p, 10.0) == pytest.approx(base)


def test_trips_are_seeded_and_keep_their_distance() -> None:
    """Same seed, same trips; every trip ends at least min_trip_m from its start; peak trips commute."""
    net = tiny_grid()
    p = TrafficParams(seed=4, horizon_s=1200.0, warmup_s=0.0, min_trip_m=300.0, trips_per_km_h=100.0)
    a, b = make_trips(net, p), make_trips(net, p)
    assert np.array_equal(a.depart_s, b.depart_s) and np.array_equal(a.destination, b.destination)
    dist = np.hypot(*(net.xy[a.origin] - net.xy[a.destination]).T)
    assert np.all(dist >= 300.0)
    assert 0 < a.commute.sum() < a.n
    assert np.all(np.diff(a.depart_s) >= 0)
