"""Offline coupling: replay a run's scans against the SUMO truth and score each traffic map.

Drones do not affect cars, so SUMO runs first and the fleet's scans are evaluated
afterwards: a scan of segment ``s`` at time ``t`` observes the true state of both of its
directions in the recording interval holding ``t`` (plus optional seeded Gaussian noise).
Per strategy every estimator (:mod:`fleetwatch.traffic.estimators`) keeps a traffic
map; after the scans of interval ``k`` its map is compared with the truth of ``k``.

Errors are weighted by each arc's mean VKT over the study (busy streets matter more;
an arc that never carries a car does not count):

    RMSE_k = sqrt(Σ_a w_a (x̂_a − x_a)² / Σ_a w_a),   MAE_k = Σ_a w_a |x̂_a − x_a| / Σ_a w_a.

All strategies are scored over the same window, the intervals that end before both the
traffic horizon and the shortest strategy horizon, so their time means compare.
``traffic_error.parquet`` (:data:`ERROR_SCHEMA`, one per strategy folder) holds one row
per interval and estimator; ``traffic_summary.json`` the time means.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pyarrow as pa
import pyarrow.parquet as pq

from fleetwatch.network import RoadNetwork
from fleetwatch.traffic._scans import RunScans, Scans
from fleetwatch.traffic._sumo import TrafficError
from fleetwatch.traffic.beta import beta_from_traffic_data
from fleetwatch.traffic.data import TrafficData
from fleetwatch.traffic.estimators import (
    KalmanEstimator,
    RelaxationEstimator,
    VariablePrior,
    arc_neighbours,
    calibrate_prior,
)
from fleetwatch.traffic.online_beta import OnlineBeta, segment_values
from fleetwatch.traffic.tuning import tune_rho

__all__ = [
    "ERROR_FILE",
    "ERROR_SCHEMA",
    "ESTIMATORS",
    "SUMMARY_FILE",
    "EvaluationOptions",
    "StrategyEvaluation",
    "evaluate_run_scans",
    "evaluate_scans",
    "weighted_errors",
]

FloatArray = npt.NDArray[np.float64]

ERROR_FILE = "traffic_error.parquet"
SUMMARY_FILE = "traffic_summary.json"
ESTIMATORS = ("prior", "relaxation", "kalman")
"""Scored maps: the historical mean alone (no scans), the relaxation, the Kalman filter."""

_I, _F, _S = pa.int64(), pa.float64(), pa.string()
ERROR_SCHEMA = pa.schema(
    [
        ("interval", _I),
        ("t_end_s", _F),
        ("estimator", _S),
        ("speed_rmse_mps", _F),
        ("speed_mae_mps", _F),
        ("density_rmse_veh_km", _F),
        ("density_mae_veh_km", _F),
        ("scans", _I),
        ("seen_vkt_pct", _F),
    ]
)
"""Columns of ``traffic_error.parquet``: interval, its end, estimator, the four errors,
the scans taken in the interval and the VKT-weighted share of arcs seen so far."""


@dataclass(frozen=True)
class EvaluationOptions:
    """Options of the offline evaluation (defaults in ``docs/traffic.md``).

    Attributes
    ----------
    noise_speed_mps, noise_density_veh_km
        Standard deviation of the Gaussian observation noise (0: exact scans).
    seed
        Seed of the noise draws.
    relax_tau_s
        Time constant of the relaxation estimator; ``None``: the calibrated
        decorrelation time of each variable.
    smoothing
        Spatial smoothing of the Kalman filter over neighbouring arcs.
    smoothing_rho
        Neighbour correlation ρ of the smoothing; ``None``: chosen by replaying the
        history with random scans (:mod:`fleetwatch.traffic.tuning`).
    kappa
        Prior strength of the online β learner (pairs).
    """

    noise_speed_mps: float = 0.0
    noise_density_veh_km: float = 0.0
    seed: int = 0
    relax_tau_s: float | None = None
    smoothing: bool = True
    smoothing_rho: float | None = None
    kappa: float = 3.0

    def __post_init__(self) -> None:
        if self.noise_speed_mps < 0 or self.noise_density_veh_km < 0:
            raise TrafficError("observation noise must be non-negative")
        if self.relax_tau_s is not None and not self.relax_tau_s > 0:
            raise TrafficError("relax_tau_s must be positive")
        if self.smoothing_rho is not None and not 0 <= self.smoothing_rho < 1:
            raise TrafficError("smoothing_rho must be in [0, 1)")


@dataclass(frozen=True)
class StrategyEvaluation:
    """One strategy's error table (columns of :data:`ERROR_SCHEMA`) and time means."""

    table: dict[str, npt.NDArray[Any]]
    summary: dict[str, float]
    learned_beta: FloatArray


def weighted_errors(estimate: FloatArray, truth: FloatArray, weight: FloatArray) -> tuple[float, float]:
    """Weighted RMSE and MAE of ``estimate`` against ``truth``."""
    w = weight / weight.sum()
    e = estimate - truth
    return float(np.sqrt(np.sum(w * e * e))), float(np.sum(w * np.abs(e)))


def _weighted_corr(a: FloatArray, b: FloatArray, w: FloatArray) -> float:
    w = w / w.sum()
    da, db = a - np.sum(w * a), b - np.sum(w * b)
    den = np.sqrt(np.sum(w * da * da) * np.sum(w * db * db))
    return float(np.sum(w * da * db) / den) if den > 0 else float("nan")


def evaluate_scans(
    truth: TrafficData,
    scans: Scans,
    network: RoadNetwork,
    *,
    n_intervals: int,
    priors: Mapping[str, VariablePrior],
    prior_beta: FloatArray,
    options: EvaluationOptions,
    neighbours: tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]] | None = None,
) -> StrategyEvaluation:
    """Score one strategy's scans over the first ``n_intervals`` intervals.

    Parameters
    ----------
    truth
        SUMO truth.
    scans
        The strategy's scans.
    network
        The run's network (lengths, neighbours).
    n_intervals
        Intervals scored (the common window).
    priors
        ``{"speed": …, "density": …}`` historical statistics.
    prior_beta
        The run's β (the online learner's prior).
    options
        Noise, time constants, smoothing.
    neighbours
        Arc neighbour pairs (computed if not given).

    Returns
    -------
    StrategyEvaluation
    """
    if n_intervals < 1:
        raise TrafficError(
            "the run and the traffic share no full interval; build the traffic for a longer horizon"
        )
    dt = truth.interval_s
    nb = neighbours if neighbours is not None else arc_neighbours(network)
    weight = truth.vkt_km.mean(axis=0)
    if not weight.sum() > 0:
        raise TrafficError("the traffic has no cars; build it with a positive demand")
    rng = np.random.default_rng(options.seed)
    values = {"speed": truth.speed_mps, "density": truth.density_veh_km}
    noise = {"speed": options.noise_speed_mps, "density": options.noise_density_veh_km}
    relax = {v: RelaxationEstimator(priors[v].mean, options.relax_tau_s or priors[v].tau_s) for v in values}
    kalman = {
        v: KalmanEstimator(
            priors[v] if options.smoothing_rho is None else replace(priors[v], rho=options.smoothing_rho),
            dt,
            neighbours=nb if options.smoothing else None,
            noise_var=noise[v] ** 2,
        )
        for v in values
    }
    learner = OnlineBeta(prior_beta, network.seg_length_m, interval_s=dt, kappa=options.kappa)
    seg_flow = segment_values(truth, "flow")
    k_of = np.floor(scans.t_s / dt).astype(np.int64)
    keep = (k_of >= 0) & (k_of < n_intervals)
    seg, t, k_of = scans.segment[keep], scans.t_s[keep], k_of[keep]
    if seg.size and int(seg.max()) >= truth.n_segments:
        raise TrafficError(
            "the run scans segments the traffic does not have; build the traffic on the run's network"
        )
    bounds = np.searchsorted(k_of, np.arange(n_intervals + 1))
    seen = np.zeros(truth.n_arcs, dtype=bool)
    rows: dict[str, list[Any]] = {c: [] for c in ERROR_SCHEMA.names}
    for k in range(n_intervals):
        lo, hi = int(bounds[k]), int(bounds[k + 1])
        s, ts = seg[lo:hi], t[lo:hi]
        arcs = np.concatenate([2 * s, 2 * s + 1])
        # A scan describes its whole interval (it sees the interval's mean state), so ages
        # are counted in intervals, as in the Kalman filter.
        t_arcs = np.full(arcs.shape[0], k * dt)
        seen[arcs] = True
        learner.observe_many(s, ts, seg_flow[k, s])
        maps: dict[str, dict[str, FloatArray]] = {e: {} for e in ESTIMATORS}
        for v, x in values.items():
            obs = x[k, arcs] + (rng.normal(0.0, noise[v], arcs.shape[0]) if noise[v] > 0 else 0.0)
            relax[v].observe(arcs, obs, t_arcs)
            if k > 0:
                kalman[v].predict()
            kalman[v].observe(arcs, obs)
            maps["prior"][v] = priors[v].mean
            maps["relaxation"][v] = relax[v].estimate(k * dt)
            maps["kalman"][v] = kalman[v].estimate()
        seen_pct = 100.0 * float(weight[seen].sum() / weight.sum())
        for e in ESTIMATORS:
            sp = weighted_errors(maps[e]["speed"], truth.speed_mps[k], weight)
            de = weighted_errors(maps[e]["density"], truth.density_veh_km[k], weight)
            for col, val in zip(
                ERROR_SCHEMA.names,
                [k, (k + 1) * dt, e, sp[0], sp[1], de[0], de[1], int(hi - lo), seen_pct],
                strict=True,
            ):
                rows[col].append(val)
    table = {c: np.asarray(v) for c, v in rows.items()}
    summary: dict[str, float] = {}
    for e in ESTIMATORS:
        m = table["estimator"] == e
        for col in ("speed_rmse_mps", "speed_mae_mps", "density_rmse_veh_km", "density_mae_veh_km"):
            summary[f"{e}_{col}"] = float(np.mean(table[col][m]))
    summary["scans"] = float(seg.size)
    summary["seen_vkt_pct"] = float(table["seen_vkt_pct"][-1])
    beta_true = beta_from_traffic_data(truth, network.seg_length_m, base=float(np.mean(prior_beta)))
    learned = learner.beta()
    w_seg = network.seg_length_m
    summary["beta_prior_corr"] = _weighted_corr(prior_beta, beta_true, w_seg)
    summary["beta_online_corr"] = _weighted_corr(learned, beta_true, w_seg)
    return StrategyEvaluation(table=table, summary=summary, learned_beta=learned)


def evaluate_run_scans(
    truth: TrafficData,
    run: RunScans,
    *,
    options: EvaluationOptions | None = None,
    history: TrafficData | None = None,
    write: bool = True,
) -> dict[str, StrategyEvaluation]:
    """Evaluate every strategy of a run; write ``traffic_error.parquet`` and the summary.

    Parameters
    ----------
    truth
        SUMO truth (built on the run's network).
    run
        The run's scans (:func:`fleetwatch.traffic._scans.read_scans`).
    options
        Evaluation options.
    history
        A study whose statistics are the estimators' historical prior (e.g. another
        demand seed); by default the truth's own (an optimistic prior).
    write
        Write the files into the run folder.

    Returns
    -------
    dict
        Strategy → :class:`StrategyEvaluation`.
    """
    opts = options or EvaluationOptions()
    net = run.network
    if truth.n_segments != net.n_segments:
        raise TrafficError(
            f"the traffic has {truth.n_segments} segments but the run's network {net.n_segments}; "
            "build the traffic with the run's --network"
        )
    hist = history if history is not None else truth
    if hist.n_arcs != truth.n_arcs:
        raise TrafficError(
            "the history study has another network than the traffic; build both on one network"
        )
    nb = arc_neighbours(net)
    # Pool the statistics with the weight each arc has in the squared error (mean VKT ×
    # variance), so the fitted dynamics are those of the arcs the errors measure.
    w_hist = hist.vkt_km.mean(axis=0)
    priors = {
        "speed": calibrate_prior(
            hist.speed_mps, hist.interval_s, nb, weight=w_hist * hist.speed_mps.var(axis=0)
        ),
        "density": calibrate_prior(
            hist.density_veh_km, hist.interval_s, nb, weight=w_hist * hist.density_veh_km.var(axis=0)
        ),
    }
    horizon = min([truth.horizon_s, *(s.horizon_s for s in run.scans.values())])
    n_int = int(horizon // truth.interval_s)
    if opts.smoothing and opts.smoothing_rho is None:
        # The replay scans as many segments per interval as the fleet does on average.
        per_interval = float(
            np.mean([np.sum(s.t_s < n_int * truth.interval_s) for s in run.scans.values()])
        ) / max(n_int, 1)
        rng = np.random.default_rng([opts.seed, 1])
        priors = {
            v: replace(
                p,
                rho=tune_rho(
                    hist.speed_mps if v == "speed" else hist.density_veh_km,
                    p,
                    hist.interval_s,
                    nb,
                    w_hist,
                    scans_per_interval=round(per_interval),
                    rng=rng,
                ),
            )
            for v, p in priors.items()
        }
    out = {
        name: evaluate_scans(
            truth,
            sc,
            net,
            n_intervals=n_int,
            priors=priors,
            prior_beta=run.beta,
            options=opts,
            neighbours=nb,
        )
        for name, sc in run.scans.items()
    }
    if write:
        for name, ev in out.items():
            pq.write_table(pa.Table.from_pydict(ev.table, schema=ERROR_SCHEMA), run.path / name / ERROR_FILE)
        doc = {
            "options": asdict(opts),
            "window_s": n_int * truth.interval_s,
            "prior": {v: {"tau_s": p.tau_s, "rho": p.rho} for v, p in priors.items()},
            "history": "own" if history is None else str(history.meta.get("network", "given")),
            "strategies": {name: ev.summary for name, ev in out.items()},
        }
        (Path(run.path) / SUMMARY_FILE).write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    return out
