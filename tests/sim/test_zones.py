"""The zone-based gravity demand model."""

from __future__ import annotations

import numpy as np
import pytest

from fleetwatch import ConfigError, Parameters
from fleetwatch.network import RoadNetwork
from fleetwatch.sim.demand import make_orders
from fleetwatch.sim.zones import top_zone_share, zone_model, zone_orders
from tests.conftest import grid_network


@pytest.fixture(scope="module")
def grid12() -> RoadNetwork:
    """A 12 × 12 grid of 150 m blocks (room for 20 zones and 1–3 km trips)."""
    return grid_network(12, 12, 150.0)


def _demand(**kw: object) -> Parameters:
    return Parameters().replace(**{"demand.n_zones": 20, **{f"demand.{k}": v for k, v in kw.items()}})


def test_same_seed_same_orders(grid12: RoadNetwork) -> None:
    """The same seed draws the same zones and orders, bit for bit; another seed differs."""
    d = _demand().demand
    a = zone_orders(grid12, d, np.random.default_rng(4))
    b = zone_orders(grid12, d, np.random.default_rng(4))
    c = zone_orders(grid12, d, np.random.default_rng(5))
    for x, y in zip(a[:3], b[:3], strict=True):
        assert np.array_equal(x, y)
    assert not np.array_equal(a[1], c[1]) or not np.array_equal(a[2], c[2])


def test_orders_start_and_end_at_distinct_centroids_within_band(grid12: RoadNetwork) -> None:
    """Every trip joins two different centroid nodes whose road distance lies in the trip band."""
    d = _demand().demand
    release, o, dest, model = zone_orders(grid12, d, np.random.default_rng(0))
    assert np.all(np.diff(release) >= 0)
    assert np.isin(o, model.centroid).all() and np.isin(dest, model.centroid).all()
    assert np.all(o != dest)
    sp = grid12.shortest_paths
    trip = np.array([sp.dist_m(int(a), int(b)) for a, b in zip(o, dest, strict=True)])
    assert trip.min() >= d.min_trip_m and trip.max() <= d.max_trip_m


def test_od_probabilities_follow_gravity(grid12: RoadNetwork) -> None:
    """OD probabilities are ∝ A_i A_j exp(-d_ij/d0) inside the band, zero on the diagonal, sum 1."""
    d = _demand().demand
    m = zone_model(grid12, d, np.random.default_rng(2))
    assert m.od_prob.sum() == pytest.approx(1.0)
    assert np.all(np.diag(m.od_prob) == 0.0)
    sp = grid12.shortest_paths
    dist = np.stack([sp.row_m(int(c))[m.centroid] for c in m.centroid])
    inside = (dist >= d.min_trip_m) & (dist <= d.max_trip_m)
    expect = np.outer(m.attraction, m.attraction) * np.exp(-dist / d.zone_deterrence_m) * inside
    np.fill_diagonal(expect, 0.0)
    assert np.allclose(m.od_prob, expect / expect.sum())


def test_demand_is_concentrated(grid12: RoadNetwork) -> None:
    """Trips concentrate on the most attractive zones: the top 10 % of zones touch more
    trips than under equal attraction (about 19 % on this grid)."""
    d = _demand(n_parcels=2000).demand
    _, o, dest, m = zone_orders(grid12, d, np.random.default_rng(1))
    share = top_zone_share(m, o, dest)
    assert share > 0.25
    # Without the field and the centre decay (equal attraction) the share drops.
    flat = _demand(n_parcels=2000, activity_sigma=0.0, centre_decay_m=1e9).demand
    _, o2, d2, m2 = zone_orders(grid12, flat, np.random.default_rng(1))
    assert top_zone_share(m2, o2, d2) < share - 0.05


def test_make_orders_selects_the_model(grid12: RoadNetwork) -> None:
    """demand.model chooses zones (default, few distinct nodes) or dispersed (many)."""
    zones = make_orders(grid12, _demand(n_parcels=200).demand, np.random.default_rng(3))
    dispersed = make_orders(
        grid12, _demand(n_parcels=200, model="dispersed").demand, np.random.default_rng(3)
    )
    assert len(set(zones.origin) | set(zones.destination)) <= 20
    assert len(set(dispersed.origin) | set(dispersed.destination)) > 40


def test_unknown_model_is_rejected() -> None:
    """An unknown demand.model names the choices."""
    with pytest.raises(ConfigError, match=r"demand\.model"):
        Parameters().replace(**{"demand.model": "uniform"})
