"""Run folders for the figure, animation and replay tests.

``fake_run``: a hand-made run on a 7 × 6 grid (4 drones, 6 parcels, three strategies,
one merge, a charge) written by :mod:`tests.viz.fakerun` — small enough to check by eye.
``real_run``: a tiny run of the real simulator (3 drones, 5 parcels, all four
strategies, fast planner) on the built-in Eixample network.
"""

from __future__ import annotations

import importlib
import os
from pathlib import Path
from types import ModuleType

import matplotlib
import pytest

from fleetwatch.runfolder import RunFolder, load_run

from .fakerun import write_fake_run

matplotlib.use("Agg")

IN_CI = os.environ.get("CI", "").lower() == "true"


def require(module: str, why: str) -> ModuleType:
    """Import ``module``; skip the test where it is missing, but fail under CI=true.

    CI installs every optional tool these tests need (``ci-install-viz.sh``), so a
    missing one there is a broken install, not a reason to skip.
    """
    try:
        return importlib.import_module(module)
    except ImportError:
        msg = f"{module} is not installed ({why}); run ci-install-viz.sh"
        if IN_CI:
            pytest.fail(f"CI=true but {msg}")
        pytest.skip(msg)


@pytest.fixture(scope="session")
def fake_run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Folder of the hand-made grid run."""
    return write_fake_run(tmp_path_factory.mktemp("viz") / "fake_run")


@pytest.fixture(scope="session")
def fake_run(fake_run_dir: Path) -> RunFolder:
    """The hand-made grid run, loaded."""
    return load_run(fake_run_dir)


@pytest.fixture(scope="session")
def real_run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Folder of a tiny run of the real simulator on the Eixample network."""
    from fleetwatch import Parameters
    from fleetwatch.sim import run

    params = Parameters().replace(
        **{
            "seed": 1,
            "fleet.n_drones": 3,
            "demand.n_parcels": 5,
            "planner.planner": "fast",
        }
    )
    out = tmp_path_factory.mktemp("viz") / "real_run"
    run(params, out_dir=out)
    return out


@pytest.fixture(scope="session")
def real_run(real_run_dir: Path) -> RunFolder:
    """The real simulator's tiny run, loaded."""
    return load_run(real_run_dir)
