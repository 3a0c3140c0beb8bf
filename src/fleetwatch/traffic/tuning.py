"""Choose the Kalman filter's neighbour correlation ρ by replaying the history.

The ρ that :func:`~fleetwatch.traffic.estimators.calibrate_prior` measures is mostly
the network-wide common mode (the peak lifts every street together), and a scan's
pseudo-observations of it recur interval after interval, which makes the filter
overconfident. So ρ is chosen for what it is used for: the filter runs over the
*history* with seeded random scans (each interval, ``scans_per_interval`` segments
drawn uniformly, both directions seen exactly), once per ρ of a grid, and the ρ with
the smallest time-mean weighted RMSE wins. The fleet's own scans are never used.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import numpy.typing as npt

from fleetwatch.traffic.estimators import KalmanEstimator, VariablePrior

__all__ = ["RHO_GRID", "tune_rho"]

RHO_GRID = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)
"""Candidate neighbour correlations."""


def tune_rho(
    history: npt.ArrayLike,
    prior: VariablePrior,
    interval_s: float,
    neighbours: tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]],
    weight: npt.ArrayLike,
    *,
    scans_per_interval: int,
    rng: np.random.Generator,
    grid: tuple[float, ...] = RHO_GRID,
) -> float:
    """The ρ of ``grid`` whose filter best tracks ``history`` under random scans.

    Parameters
    ----------
    history
        ``(n_intervals, n_arcs)`` history of the variable.
    prior
        The calibrated prior (its ρ is replaced).
    interval_s
        Interval length (s).
    neighbours
        Arc pairs of the smoothing.
    weight
        Error weight per arc (mean VKT).
    scans_per_interval
        Segments scanned per interval in the replay (the fleet's mean rate).
    rng
        Generator of the random scans (the same scans for every ρ).

    Returns
    -------
    float
        The chosen ρ.
    """
    x = np.asarray(history, dtype=np.float64)
    w = np.asarray(weight, dtype=np.float64)
    w = w / w.sum()
    n_int, n_arcs = x.shape
    n_seg = n_arcs // 2
    k_scan = min(max(int(scans_per_interval), 1), n_seg)
    picks = [rng.choice(n_seg, size=k_scan, replace=False) for _ in range(n_int)]
    best, best_err = float(grid[0]), np.inf
    for rho in grid:
        kf = KalmanEstimator(dataclasses.replace(prior, rho=float(rho)), interval_s, neighbours=neighbours)
        err = 0.0
        for k in range(n_int):
            if k > 0:
                kf.predict()
            arcs = np.concatenate([2 * picks[k], 2 * picks[k] + 1])
            kf.observe(arcs, x[k, arcs])
            e = kf.estimate() - x[k]
            err += float(np.sqrt(np.sum(w * e * e)))
        if err < best_err - 1e-12:
            best, best_err = float(rho), err
    return best
