"""Fixtures of the traffic tests: a tiny SUMO study and a tiny fleet run on one grid.

Everything that runs SUMO skips cleanly when the ``traffic`` extra is missing (and
fails under ``CI=true``, where the ``dev`` extra installs it).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from fleetwatch.network import RoadNetwork

BARCELONA = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "barcelona"
IN_CI = os.environ.get("CI", "").lower() == "true"


def require_sumo() -> None:
    """Skip without Eclipse SUMO; under CI=true fail instead (CI installs the extra)."""
    try:
        import sumo  # noqa: F401
    except ModuleNotFoundError:
        if IN_CI:
            pytest.fail("CI=true but the traffic extra (eclipse-sumo) is not installed")
        pytest.skip("Eclipse SUMO is not installed (pip install 'fleetwatch[traffic]')")


def tiny_grid() -> RoadNetwork:
    """A 5 × 6 grid of 200 m blocks (30 nodes, 49 segments): the run's and SUMO's network."""
    return RoadNetwork.grid(5, 6, 200.0)


@pytest.fixture
def need_sumo() -> None:
    """Skip the test when Eclipse SUMO (the ``traffic`` extra) is not installed."""
    require_sumo()


@pytest.fixture(scope="session")
def tiny_params():  # type: ignore[no-untyped-def]
    """Traffic parameters of the tiny study: 15 min recorded after 2 min of warm-up."""
    from fleetwatch.traffic import TrafficParams

    return TrafficParams(seed=1, horizon_s=900.0, warmup_s=120.0, trips_per_km_h=150.0, peak_factor=2.0)


@pytest.fixture(scope="session")
def tiny_study(tmp_path_factory: pytest.TempPathFactory, tiny_params) -> Path:  # type: ignore[no-untyped-def]
    """Folder of a SUMO study on :func:`tiny_grid` (skipped without SUMO)."""
    require_sumo()
    from fleetwatch.traffic import build_traffic

    out = tmp_path_factory.mktemp("traffic") / "study"
    build_traffic(tiny_grid(), out, tiny_params, network_spec="grid5x6")
    return out


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real fleet run (3 drones, 6 parcels, all strategies) on :func:`tiny_grid`."""
    from fleetwatch import Parameters
    from fleetwatch.network import save_network_csv
    from fleetwatch.sim import run

    root = tmp_path_factory.mktemp("traffic") / "run"
    nodes, _ = save_network_csv(tiny_grid(), root.parent / "net" / "grid")
    params = Parameters().replace(
        **{
            "network": str(nodes),
            "seed": 1,
            "fleet.n_drones": 3,
            "demand.n_parcels": 6,
            "planner.planner": "fast",
            "fleet.n_charging_stations": 1,
        }
    )
    run(params, out_dir=root)
    return root


@pytest.fixture
def eixample_edges() -> Path:
    """The real Eixample edges file (skipped where the data is absent)."""
    p = BARCELONA / "eixample_edges.csv"
    if not p.is_file():
        pytest.skip("the real Barcelona street graph is not available")
    return p
