"""One call for a whole traffic study of a fleet run: build (or reuse) the SUMO truth,
then evaluate every strategy's scans against it."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from fleetwatch.network import RoadNetwork
from fleetwatch.traffic._scans import read_scans
from fleetwatch.traffic.build import build_traffic
from fleetwatch.traffic.data import load_traffic
from fleetwatch.traffic.evaluate import EvaluationOptions, StrategyEvaluation, evaluate_run_scans
from fleetwatch.traffic.record import TRAFFIC_FILE
from fleetwatch.traffic.settings import TrafficParams

__all__ = ["TRAFFIC_DIR", "run_traffic_study", "summary_columns"]

TRAFFIC_DIR = "traffic"
"""Folder of the SUMO study inside a run folder (``fleetwatch run --traffic sumo``)."""


def summary_columns(evaluations: dict[str, StrategyEvaluation]) -> dict[str, dict[str, float]]:
    """Per strategy the time-mean errors and β correlations (new Table I columns)."""
    return {name: dict(ev.summary) for name, ev in evaluations.items()}


def run_traffic_study(
    run_folder: str | Path,
    network: RoadNetwork,
    params: TrafficParams | None = None,
    *,
    traffic_dir: str | Path | None = None,
    network_spec: str | None = None,
    options: EvaluationOptions | None = None,
    reuse: bool = True,
    progress: bool = False,
) -> dict[str, dict[str, float]]:
    """Build the SUMO truth for a run and score its strategies' traffic maps.

    Parameters
    ----------
    run_folder
        The run folder (``fleetwatch run --out``).
    network
        The run's network.
    params
        Traffic parameters; by default :class:`TrafficParams` with the run's seed and a
        horizon covering the longest strategy (rounded up to whole intervals).
    traffic_dir
        Where the study lives (default ``RUN_FOLDER/traffic``).
    network_spec
        The network spec, noted in ``traffic.json``.
    options
        Evaluation options (noise, time constants).
    reuse
        Reuse an existing ``traffic.parquet`` in ``traffic_dir`` instead of running SUMO.
    progress
        Progress bar on the SUMO phase.

    Returns
    -------
    dict
        Strategy → summary numbers (:func:`summary_columns`); the error tables are in
        ``RUN_FOLDER/STRATEGY/traffic_error.parquet``.
    """
    run = Path(run_folder)
    tdir = Path(traffic_dir) if traffic_dir is not None else run / TRAFFIC_DIR
    scans = read_scans(run, network=network)
    if params is None:
        dflt = TrafficParams()
        steps = max(1, math.ceil(scans.horizon_s / dflt.interval_s))
        params = dataclasses.replace(dflt, seed=scans.seed, horizon_s=steps * dflt.interval_s)
    if reuse and (tdir / TRAFFIC_FILE).is_file():
        truth = load_traffic(tdir)
    else:
        truth = build_traffic(network, tdir, params, network_spec=network_spec, progress=progress)
    return summary_columns(evaluate_run_scans(truth, scans, options=options))
