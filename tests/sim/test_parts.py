"""Unit tests of the simulator's parts: dispatch, clusters, demand, configuration."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fleetwatch import ConfigError, Parameters
from fleetwatch.network import RoadNetwork
from fleetwatch.sim import simulate
from fleetwatch.sim.clusters import components, new_join_clusters
from fleetwatch.sim.demand import orders_from_csv, synthetic_orders
from fleetwatch.sim.dispatch import assign
from tests.sim.conftest import write_csv


def test_closest_dispatch_is_a_global_greedy() -> None:
    """Pairs are taken by increasing pickup distance; a taken drone or parcel is skipped.

    Drone 0 is 100 m from parcel 7 and 300 m from parcel 8; drone 1 is 150 m from 7
    and 400 m from 8: 0 takes 7 (100 m), then 1 takes 8 (400 m).
    """
    dec = assign(
        drones=np.array([0, 1]),
        drone_node=np.array([0, 0]),
        battery_pct=np.array([50.0, 50.0]),
        parcels=np.array([7, 8]),
        parcel_origin=np.array([0, 0]),
        need_pct_after_pickup=np.array([1.0, 1.0]),
        dist_m=np.array([[100.0, 300.0], [150.0, 400.0]]),
        pct_per_m=0.001,
    )
    assert dec.assignments == [(0, 7), (1, 8)] and dec.to_charge == []


def test_dispatch_battery_rule_sends_to_charge() -> None:
    """A drone that cannot finish any waiting parcel with its reserve goes to charge.

    Need for parcel 5: 1,000 m × 0.01 %/m + 20 % = 30 %: drone 0 (40 %) takes it; drone 1
    (25 %) cannot take parcel 6 (same need) and charges; a full drone never charges.
    """
    dec = assign(
        drones=np.array([0, 1, 2]),
        drone_node=np.array([0, 0, 0]),
        battery_pct=np.array([40.0, 25.0, 100.0]),
        parcels=np.array([5, 6]),
        parcel_origin=np.array([0, 0]),
        need_pct_after_pickup=np.array([20.0, 120.0]),
        dist_m=np.array([[1000.0, 1000.0], [1000.0, 1000.0], [1000.0, 1000.0]]),
        pct_per_m=0.01,
    )
    assert dec.assignments == [(0, 5)]
    assert dec.to_charge == [1]
    fifo = assign(
        np.array([1, 0]),
        np.zeros(2, dtype=np.int64),
        np.array([90.0, 90.0]),
        np.array([3, 4]),
        np.zeros(2, dtype=np.int64),
        np.zeros(2),
        np.array([[5.0, 1.0], [5.0, 1.0]]),
        0.01,
        rule="fifo",
    )
    assert fifo.assignments == [(0, 3), (1, 4)]  # drone order, earliest parcel first


def test_components_and_join_trigger() -> None:
    """Drones within range chain into one cluster; only gaining a member triggers."""
    pos = np.array([[0.0, 0.0], [250.0, 0.0], [500.0, 0.0], [2000.0, 0.0]])
    lab = components(pos, 300.0)
    assert lab.tolist() == [0, 0, 0, 1]  # 0–1–2 chained, 3 alone
    prev = np.array([0, 0, 1, 2])  # drone 2 was alone: it joined
    assert [c.tolist() for c in new_join_clusters(lab, prev)] == [[0, 1, 2]]
    assert new_join_clusters(lab, lab) == []  # nothing changed
    split = components(np.array([[0.0, 0.0], [1000.0, 0.0], [500.0, 0.0], [2000.0, 0.0]]), 300.0)
    assert new_join_clusters(split, lab) == []  # losing members does not trigger


def test_synthetic_trips_respect_the_length_band() -> None:
    """Synthetic orders: Poisson releases at the rate, trips within 1–3 km, seeded."""
    from fleetwatch.network import eixample_network

    net = eixample_network()
    d = Parameters().demand
    a = synthetic_orders(net, d, np.random.default_rng(1))
    b = synthetic_orders(net, d, np.random.default_rng(1))
    assert np.array_equal(a.origin, b.origin) and np.array_equal(a.release_s, b.release_s)
    lengths = np.array(
        [net.shortest_paths.dist_m(int(o), int(x)) for o, x in zip(a.origin, a.destination, strict=True)]
    )
    assert np.all((lengths >= 1000.0) & (lengths <= 3000.0))
    assert np.all(np.diff(a.release_s) > 0)
    assert a.release_s[-1] / a.n == pytest.approx(1 / 0.8, rel=0.25)


def test_csv_orders(tmp_path: Path, line4: RoadNetwork) -> None:
    """CSV orders are sorted by release, cut at n_parcels, and map original node ids."""
    csv = write_csv(tmp_path / "od.csv", [(3, 0, 9.0), (0, 2, 1.5), (1, 3, 4.0)])
    o = orders_from_csv(line4, csv, 2)
    assert o.release_s.tolist() == [1.5, 4.0]
    assert o.origin.tolist() == [0, 1] and o.destination.tolist() == [2, 3]


@pytest.mark.parametrize(
    ("rows", "match"),
    [
        ("origin,destination,release_s\n0,99,1\n", "line 2: node id not in the network"),
        ("origin,destination,release_s\n1,1,1\n", "origin equals destination"),
        ("origin,destination,release_s\n0,1,soon\n", "release_s is not a number"),
        ("a,b\n0,1\n", "needs a header origin,destination,release_s"),
    ],
)
def test_bad_csv_is_a_one_line_error(tmp_path: Path, line4: RoadNetwork, rows: str, match: str) -> None:
    """A malformed order CSV is a one-line ConfigError naming the line and the problem."""
    path = tmp_path / "bad.csv"
    path.write_text(rows)
    p = Parameters().replace(**{"demand.od_csv": str(path), "fleet.n_drones": 1})
    with pytest.raises(ConfigError, match=match) as info:
        simulate(p, "shortest", network=line4)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"simulation.strategies": ["fastest"]}, "unknown strategy 'fastest'"),
        ({"simulation.strategies": []}, "simulation.strategies is empty"),
        ({"simulation.chunk_size": 0}, r"simulation\.chunk_size = 0 is out of range"),
        ({"simulation.comm_tick_s": 2.0}, r"simulation\.comm_tick_s = 2\.0 is out of range"),
        ({"simulation.dispatch": "random"}, r"simulation\.dispatch = 'random' is unknown"),
        ({"planner.planner": "magic"}, r"planner\.planner = 'magic' is unknown"),
        ({"planner.node_limit": -3}, r"planner\.node_limit = -3 is out of range"),
        ({"demand.min_trip_m": 5000.0}, "min_trip_m is above"),
        ({"demand.od_csv": "/nonexistent/od.csv"}, "not found"),
    ],
)
def test_bad_config_values_are_one_line_errors(
    line4: RoadNetwork, change: dict[str, object], match: str
) -> None:
    """Bad simulation/planner/demand values are one-line ConfigErrors naming the key."""
    with pytest.raises(ConfigError, match=match) as info:
        p = Parameters().replace(**change)
        simulate(p, "shortest", network=line4)
    assert "\n" not in str(info.value)


def test_unknown_strategy_in_api(line4: RoadNetwork) -> None:
    """simulate() with an unknown strategy is a one-line ConfigError."""
    with pytest.raises(ConfigError, match="unknown strategy 'best'"):
        simulate(Parameters(), "best", network=line4)
