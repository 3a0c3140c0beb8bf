"""Shared fixtures: tiny hand-checkable networks and the location of the real data."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

from fleetwatch.network import RoadNetwork

# ---- hypothesis profiles (shared by every property test) -------------------------
# ci: a fixed, reproducible set of examples (derandomize) and no per-example deadline
# (the machine is shared); soak: a long random search, run by hand. Pick one with
# HYPOTHESIS_PROFILE=ci|soak (default ci).
settings.register_profile(
    "ci",
    max_examples=100,
    deadline=None,
    derandomize=True,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "soak",
    max_examples=2000,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
# ---- end of hypothesis profiles ----------------------------------------------------

REPO = Path(__file__).resolve().parents[1]
SHARED_DATA = REPO.parent / "shared" / "data"
BARCELONA = SHARED_DATA / "barcelona"


def grid_network(rows: int, cols: int, pitch: float = 100.0) -> RoadNetwork:
    """A rows × cols square grid with node ids ``r*cols + c`` (``RoadNetwork.grid``)."""
    return RoadNetwork.grid(rows, cols, pitch)


@pytest.fixture
def square_with_diagonal() -> RoadNetwork:
    """Four nodes on a 100 m square plus one 150 m diagonal 0–2.

    Shortest 0→2 is the diagonal (150 m) rather than around the square (200 m).
    """
    xy = [[0, 0], [100, 0], [100, 100], [0, 100]]
    return RoadNetwork.from_edges(
        [10, 11, 12, 13],
        xy,
        [10, 11, 12, 13, 10],
        [11, 12, 13, 10, 12],
        [100.0, 100.0, 100.0, 100.0, 150.0],
        name="square",
    )


@pytest.fixture
def grid3() -> RoadNetwork:
    """A 3 × 3 grid of 100 m blocks (9 nodes, 12 segments)."""
    return grid_network(3, 3)
