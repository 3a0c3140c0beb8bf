"""Small networks and parameters for the simulator tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fleetwatch import Parameters
from fleetwatch.network import RoadNetwork
from tests.conftest import grid_network


def line_network(n: int = 4, pitch: float = 100.0) -> RoadNetwork:
    """Nodes 0..n-1 on a straight line, ``pitch`` metres apart (the only paths are straight)."""
    ids = np.arange(n)
    xy = np.stack([ids * pitch, np.zeros(n)], axis=1).astype(float)
    return RoadNetwork.from_edges(ids, xy, ids[:-1], ids[1:], np.full(n - 1, pitch), name="line")


def write_csv(path: Path, rows: list[tuple[int, int, float]]) -> Path:
    """Write an origin,destination,release_s CSV."""
    path.write_text("origin,destination,release_s\n" + "".join(f"{o},{d},{t}\n" for o, d, t in rows))
    return path


@pytest.fixture
def line4() -> RoadNetwork:
    """Four nodes on a line, 100 m apart (3 segments)."""
    return line_network(4)


@pytest.fixture(scope="module")
def grid6() -> RoadNetwork:
    """A 6 × 6 grid of 150 m blocks (36 nodes, 60 segments).

    Going round a block adds 300 m, so trips of 1,000–1,500 m (budget +300–450 m at
    α = 0.3) have real detours to choose from.
    """
    return grid_network(6, 6, 150.0)


@pytest.fixture
def small_params() -> Parameters:
    """3 drones, 5 parcels, trips of 1,000–1,500 m (fit the 6 × 6 grid), random β."""
    return Parameters().replace(
        **{
            "seed": 11,
            "network": "grid6x6",
            "fleet.n_drones": 3,
            "demand.n_parcels": 5,
            "demand.min_trip_m": 1000.0,
            "demand.max_trip_m": 1500.0,
            "information.beta": "random",
        }
    )
