"""Write every figure of a run folder (``fleetwatch plot``)."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from fleetwatch._errors import ConfigError, FleetwatchWarning, RunFolderError
from fleetwatch.runfolder.read import RunFolder
from fleetwatch.viz.coverage import plot_aoi, plot_coverage
from fleetwatch.viz.info_gain import plot_info_gain
from fleetwatch.viz.snapshot import plot_snapshot
from fleetwatch.viz.spacetime import choose_call, plot_spacetime
from fleetwatch.viz.summary import plot_summary

__all__ = ["FIGURES", "write_figures"]

FIGURES = ("info_gain", "snapshot", "spacetime", "coverage", "aoi", "summary")
"""File stems written by :func:`write_figures`, in order."""


def _save(fig: Figure, path: Path, dpi: int) -> Path:
    fig.savefig(path, dpi=dpi, metadata={"Software": "fleetwatch"} if path.suffix == ".png" else None)
    return path


def write_figures(
    run: RunFolder,
    out_dir: str | Path,
    *,
    fmt: str = "png",
    strategy: str | None = None,
    time_s: float | None = None,
    call_id: int | None = None,
    dpi: int = 150,
) -> list[Path]:
    """Draw all figures of a run and save them as ``out_dir/<name>.<fmt>``.

    Parameters
    ----------
    run
        The run folder.
    out_dir
        Folder to write into (created).
    fmt
        ``png`` (raster, ``dpi``) or ``pdf`` (vector).
    strategy
        Strategy of the snapshot and the 3D view (default: ``decentralized`` if present).
    time_s
        Time of the snapshot (default: the time of the 3D view's planner call, so the
        snapshot shows that cluster forming; half the horizon if there is none).
    call_id
        Planner call of the 3D view (default: chosen by :func:`choose_call`).
    dpi
        Resolution of PNG files.

    Returns
    -------
    list of pathlib.Path
        Files written, in :data:`FIGURES` order. The 3D view is skipped with a warning
        when the strategy logged no plans and no call was asked for.
    """
    if fmt not in ("png", "pdf"):
        raise ConfigError(f"figure format {fmt!r} is unknown; use png or pdf")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sr = run.strategy(strategy)
    cid = call_id
    if cid is None:
        try:
            cid = choose_call(sr)
        except RunFolderError as exc:
            warnings.warn(f"no spatiotemporal figure: {exc}", FleetwatchWarning, stacklevel=2)
    t = time_s
    if t is None and cid is not None:
        hit = np.flatnonzero(sr.planner_calls["call_id"] == cid)
        t = float(sr.planner_calls["time_s"][hit[0]]) if hit.size else None
    written = [
        _save(plot_info_gain(run), out / f"info_gain.{fmt}", dpi),
        _save(plot_snapshot(run, sr.name, t), out / f"snapshot.{fmt}", dpi),
    ]
    if cid is not None:
        written.append(_save(plot_spacetime(run, sr.name, cid), out / f"spacetime.{fmt}", dpi))
    written.append(_save(plot_coverage(run), out / f"coverage.{fmt}", dpi))
    written.append(_save(plot_aoi(run), out / f"aoi.{fmt}", dpi))
    written.append(_save(plot_summary(run), out / f"summary.{fmt}", dpi))
    return written
