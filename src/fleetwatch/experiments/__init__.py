"""Experiments at scale: parameter sweeps, a resumable results store, statistics, reports.

- :mod:`~fleetwatch.experiments.sweepfile` — read ``SWEEP.toml`` (grid and/or explicit
  points of dotted parameter keys, strategies, seeds) into fully resolved runs;
- :mod:`~fleetwatch.experiments.runner` — run them in parallel (local processes or Ray),
  skipping finished runs, recording failures;
- :mod:`~fleetwatch.experiments.store` — the Parquet results store, one file per run;
- :mod:`~fleetwatch.experiments.stats` — means with t confidence intervals and paired
  tests on common seeds;
- :mod:`~fleetwatch.experiments.report` — Markdown/LaTeX tables and plots.

See ``docs/experiments.md``.
"""

from __future__ import annotations

from fleetwatch.experiments.report import ReportFiles, build_report
from fleetwatch.experiments.runner import RunFunction, SweepOutcome, execute_run, run_sweep, simulate_metrics
from fleetwatch.experiments.stats import MeanCI, mean_ci, paired_comparisons, paired_tests, summarize
from fleetwatch.experiments.store import METRICS, TABLE1_METRICS, load_results
from fleetwatch.experiments.sweepfile import RunSpec, Sweep, load_sweep, parse_sweep, run_id

__all__ = [
    "METRICS",
    "TABLE1_METRICS",
    "MeanCI",
    "ReportFiles",
    "RunFunction",
    "RunSpec",
    "Sweep",
    "SweepOutcome",
    "build_report",
    "execute_run",
    "load_results",
    "load_sweep",
    "mean_ci",
    "paired_comparisons",
    "paired_tests",
    "parse_sweep",
    "run_id",
    "run_sweep",
    "simulate_metrics",
    "summarize",
]
