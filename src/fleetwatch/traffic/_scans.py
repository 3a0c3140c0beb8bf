"""The fleet's scans (segment, time) per strategy, read from a run folder (internal).

The only module of :mod:`fleetwatch.traffic` that reads run folders: every scan is an
arc traversal of ``trajectory.parquet`` (the drone scans the arc's segment at the
arc's end time ``t_end_s``, ``docs/simulation.md``, "Sensing").
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from fleetwatch.network import RoadNetwork
from fleetwatch.runfolder import RunFolder, load_run

__all__ = ["RunScans", "Scans", "read_scans"]


@dataclass(frozen=True)
class Scans:
    """One strategy's scans, sorted by time.

    Attributes
    ----------
    segment
        Scanned segment.
    t_s
        Scan time (s, drone clock).
    horizon_s
        End of the strategy's run.
    """

    segment: npt.NDArray[np.int64]
    t_s: npt.NDArray[np.float64]
    horizon_s: float


@dataclass(frozen=True, eq=False)
class RunScans:
    """A run folder's scans per strategy, with the run's network, β and seed."""

    path: Path
    network: RoadNetwork
    beta: npt.NDArray[np.float64]
    scans: dict[str, Scans]
    seed: int = 0

    @property
    def horizon_s(self) -> float:
        """The longest strategy horizon."""
        return max((s.horizon_s for s in self.scans.values()), default=0.0)


def read_scans(run_folder: str | Path, *, network: RoadNetwork | None = None) -> RunScans:
    """Read the scans of every strategy of a run folder.

    Parameters
    ----------
    run_folder
        The ``--out`` folder of ``fleetwatch run``.
    network
        The run's network if already loaded (else rebuilt from ``config.toml``).

    Returns
    -------
    RunScans
    """
    run: RunFolder = load_run(run_folder, network=network)
    out: dict[str, Scans] = {}
    for name in run.strategies:
        sr = run.strategy(name)
        tr = sr.trajectory
        order = np.argsort(tr["t_end_s"], kind="stable")
        out[name] = Scans(
            segment=np.asarray(tr["segment"][order], dtype=np.int64),
            t_s=np.asarray(tr["t_end_s"][order], dtype=np.float64),
            horizon_s=float(sr.horizon_s),
        )
    return RunScans(
        path=Path(run_folder),
        network=run.network,
        beta=run.information.beta,
        scans=out,
        seed=int(run.params.seed),
    )
