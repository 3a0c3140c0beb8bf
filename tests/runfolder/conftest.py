"""A small network and a small real run for the run-folder tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from fleetwatch import Parameters
from fleetwatch.network import RoadNetwork
from fleetwatch.runfolder import RunFolder, load_run
from fleetwatch.sim import run
from tests.conftest import grid_network
from tests.viz.fakerun import write_fake_run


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


@pytest.fixture(scope="session")
def fake_run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Folder of the hand-made grid run (:mod:`tests.viz.fakerun`)."""
    return write_fake_run(tmp_path_factory.mktemp("runfolder") / "fake_run")


@pytest.fixture(scope="session")
def fake_run(fake_run_dir: Path) -> RunFolder:
    """The hand-made grid run, loaded."""
    return load_run(fake_run_dir)


@pytest.fixture(scope="module")
def real_run_dir(tmp_path_factory: pytest.TempPathFactory, grid6: RoadNetwork) -> Path:
    """All four strategies of the real simulator on the 6 × 6 grid (3 drones, 6 parcels)."""
    out = tmp_path_factory.mktemp("runfolder") / "real_run"
    params = Parameters().replace(
        **{
            "seed": 3,
            "fleet.n_drones": 3,
            "demand.n_parcels": 6,
            "demand.min_trip_m": 1000.0,
            "demand.max_trip_m": 1500.0,
            "planning.comm_range_m": 500.0,
        }
    )
    run(params, out_dir=out, network=grid6, strict=True)
    return out


@pytest.fixture(scope="module")
def real_run(real_run_dir: Path, grid6: RoadNetwork) -> RunFolder:
    """The real run, loaded with its network."""
    return load_run(real_run_dir, network=grid6)
