"""A small network and a small real run for the run-folder tests."""

from __future__ import annotations

import pytest

from fleetwatch import Parameters
from fleetwatch.network import RoadNetwork
from tests.conftest import grid_network


@pytest.fixture(scope="module")
def grid6() -> RoadNetwork:
    """A 6 × 6 grid of 150 m blocks (36 nodes, 60 segments): real detours at α = 0.3."""
    return grid_network(6, 6, 150.0)


@pytest.fixture
def small_params() -> Parameters:
    """3 drones, 6 parcels, trips of 1,000–1,500 m (fit the 6 × 6 grid), random β, merges."""
    return Parameters().replace(
        **{
            "seed": 3,
            "fleet.n_drones": 3,
            "demand.n_parcels": 6,
            "demand.min_trip_m": 1000.0,
            "demand.max_trip_m": 1500.0,
            "planning.comm_range_m": 500.0,
            "information.beta": "random",
        }
    )
