"""Shared fixtures of the planner tests: tiny hand-checkable instances and one
Eixample-sized cluster."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fleetwatch.planner.examples import random_cluster_instance, tiny_grid_instance
from fleetwatch.planner.instance import PlanningInstance

DATA_DIR = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "barcelona"


@pytest.fixture
def tiny1() -> PlanningInstance:
    """One drone, 3 × 4 grid (12 nodes, 17 segments), along the middle row, α = 0.7."""
    return tiny_grid_instance(1)


@pytest.fixture
def tiny2() -> PlanningInstance:
    """Two drones on the 3 × 4 grid (4→7 and 0→3, offsets 0 and 5 s), α = 0.7."""
    return tiny_grid_instance(2)


@pytest.fixture
def tiny3() -> PlanningInstance:
    """Three drones on the 3 × 4 grid (4→7, 0→3, 8→11), α = 0.7."""
    return tiny_grid_instance(3)


@pytest.fixture(params=[0, 1, 2, 3])
def tiny_seeded(request: pytest.FixtureRequest) -> PlanningInstance:
    """Two drones on the 3 × 4 grid with four different beliefs."""
    return tiny_grid_instance(2, seed=int(request.param))


@pytest.fixture(scope="session")
def eixample_cluster2() -> PlanningInstance:
    """A two-drone cluster on the synthetic Eixample (seed 7)."""
    from fleetwatch.network import eixample_network

    return random_cluster_instance(eixample_network(), np.random.default_rng(7), k=2)
