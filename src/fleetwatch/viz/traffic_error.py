"""Traffic estimation error over time, one line per strategy (``fleetwatch traffic plot``)."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from fleetwatch.traffic._sumo import TrafficError
from fleetwatch.traffic.evaluate import ERROR_FILE, ESTIMATORS, SUMMARY_FILE
from fleetwatch.viz._draw import new_figure
from fleetwatch.viz.palette import strategy_color

__all__ = ["METRIC_LABELS", "plot_traffic_error"]

METRIC_LABELS = {
    "speed_rmse_mps": "speed RMSE (m/s)",
    "speed_mae_mps": "speed MAE (m/s)",
    "density_rmse_veh_km": "density RMSE (veh/km)",
    "density_mae_veh_km": "density MAE (veh/km)",
}
"""Axis label of every error column of ``traffic_error.parquet``."""


def plot_traffic_error(
    run_folder: str | Path,
    *,
    metric: str = "speed_rmse_mps",
    estimator: str = "kalman",
    strategies: Sequence[str] | None = None,
    show_prior: bool = True,
) -> Figure:
    """Plot one VKT-weighted error against time for every evaluated strategy.

    Parameters
    ----------
    run_folder
        A run folder after ``fleetwatch traffic evaluate`` (its strategies hold
        ``traffic_error.parquet``).
    metric
        Error column (a key of :data:`METRIC_LABELS`).
    estimator
        Which traffic map: ``prior``, ``relaxation`` or ``kalman``.
    strategies
        Strategies to draw (default: those of ``traffic_summary.json``, in its order).
    show_prior
        Also draw the historical-mean map (no scans) as a grey dashed reference.

    Returns
    -------
    matplotlib.figure.Figure
        One axes, time in minutes.
    """
    import pyarrow.parquet as pq

    if metric not in METRIC_LABELS:
        raise TrafficError(f"unknown error metric {metric!r}; use one of {', '.join(METRIC_LABELS)}")
    if estimator not in ESTIMATORS:
        raise TrafficError(f"unknown estimator {estimator!r}; use one of {', '.join(ESTIMATORS)}")
    root = Path(run_folder)
    if strategies is None:
        summary = root / SUMMARY_FILE
        if not summary.is_file():
            raise TrafficError(f"{root} has no {SUMMARY_FILE}; run `fleetwatch traffic evaluate` on it first")
        strategies = list(json.loads(summary.read_text(encoding="utf-8"))["strategies"])
    fig = new_figure(6.4, 4.0)
    ax = fig.add_subplot()
    prior_drawn = False
    for k, name in enumerate(strategies):
        f = root / name / ERROR_FILE
        if not f.is_file():
            raise TrafficError(f"{f} is missing; run `fleetwatch traffic evaluate` on {root}")
        t = pq.read_table(f)
        est = np.asarray(t.column("estimator").to_pylist())
        minutes = t.column("t_end_s").to_numpy() / 60.0
        values = t.column(metric).to_numpy()
        m = est == estimator
        mean = float(np.mean(values[m]))
        ax.plot(
            minutes[m],
            values[m],
            color=strategy_color(name, k),
            lw=1.6,
            label=f"{name} (mean {mean:.3g})",
            gid=f"traffic-error-{name}",
        )
        if show_prior and not prior_drawn and estimator != "prior":
            p = est == "prior"
            ax.plot(minutes[p], values[p], color="0.55", lw=1.2, ls="--", label="historical mean only")
            prior_drawn = True
    ax.set_xlabel("time (min)")
    ax.set_ylabel(METRIC_LABELS[metric])
    ax.set_xlim(left=0.0)
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(title="strategy", loc="best", fontsize="small")
    ax.set_title(f"Traffic estimation error ({estimator}, VKT-weighted)")
    return fig
