"""Offline evaluation: known answers on a hand-made truth, and a real run against a SUMO study."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from fleetwatch.network import RoadNetwork
from fleetwatch.traffic._scans import Scans, read_scans
from fleetwatch.traffic.data import load_traffic, traffic_from_arrays
from fleetwatch.traffic.estimators import arc_neighbours, calibrate_prior
from fleetwatch.traffic.evaluate import (
    ERROR_FILE,
    ERROR_SCHEMA,
    SUMMARY_FILE,
    EvaluationOptions,
    evaluate_run_scans,
    evaluate_scans,
    weighted_errors,
)


def test_weighted_errors() -> None:
    """Errors 1 and 3 with weights 3 and 1: RMSE √3, MAE 1.5."""
    rmse, mae = weighted_errors(np.array([1.0, 3.0]), np.zeros(2), np.array([3.0, 1.0]))
    assert rmse == pytest.approx(np.sqrt(3.0)) and mae == pytest.approx(1.5)


def _hand_truth() -> tuple[RoadNetwork, object]:
    net = RoadNetwork.grid(1, 3, 100.0)  # 2 segments, 4 arcs
    rng = np.random.default_rng(3)
    speed = 8.0 + rng.normal(0, 1.0, (12, 4))
    dens = 20.0 + rng.normal(0, 3.0, (12, 4))
    return net, traffic_from_arrays(speed, dens, interval_s=60.0, length_m=100.0)


def _priors(truth):  # type: ignore[no-untyped-def]
    nb = (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64))
    return {
        "speed": calibrate_prior(truth.speed_mps, 60.0, nb),
        "density": calibrate_prior(truth.density_veh_km, 60.0, nb),
    }


def test_scanning_everything_every_interval_gives_zero_error() -> None:
    """Exact scans of every segment in every interval: relaxation and Kalman maps equal the truth."""
    net, truth = _hand_truth()
    k = np.repeat(np.arange(12), 2)
    scans = Scans(segment=np.tile([0, 1], 12), t_s=k * 60.0 + 30.0, horizon_s=720.0)
    ev = evaluate_scans(
        truth,
        scans,
        net,
        n_intervals=12,
        priors=_priors(truth),
        prior_beta=np.full(2, 1e-3),
        options=EvaluationOptions(),
    )
    s = ev.summary
    assert s["relaxation_speed_rmse_mps"] == pytest.approx(0.0, abs=1e-9)
    assert s["kalman_density_rmse_veh_km"] == pytest.approx(0.0, abs=1e-6)
    assert s["prior_speed_rmse_mps"] > 0.3
    assert set(ev.table) == set(ERROR_SCHEMA.names)
    assert len(ev.table["interval"]) == 12 * 3


def test_no_scans_gives_the_prior_error() -> None:
    """Without scans every map is the historical mean: all estimators have the prior's error."""
    net, truth = _hand_truth()
    scans = Scans(segment=np.zeros(0, dtype=np.int64), t_s=np.zeros(0), horizon_s=720.0)
    s = evaluate_scans(
        truth,
        scans,
        net,
        n_intervals=12,
        priors=_priors(truth),
        prior_beta=np.full(2, 1e-3),
        options=EvaluationOptions(),
    ).summary
    for e in ("relaxation", "kalman"):
        assert s[f"{e}_speed_rmse_mps"] == pytest.approx(s["prior_speed_rmse_mps"])
        assert s[f"{e}_density_mae_veh_km"] == pytest.approx(s["prior_density_mae_veh_km"])
    assert s["seen_vkt_pct"] == 0.0


def test_noise_is_seeded() -> None:
    """Noisy scans: the same seed gives the same errors, another seed others."""
    net, truth = _hand_truth()
    k = np.arange(12)
    scans = Scans(segment=k % 2, t_s=k * 60.0 + 1.0, horizon_s=720.0)

    def run(seed: int) -> float:
        return evaluate_scans(
            truth,
            scans,
            net,
            n_intervals=12,
            priors=_priors(truth),
            prior_beta=np.full(2, 1e-3),
            options=EvaluationOptions(noise_speed_mps=1.0, seed=seed),
        ).summary["relaxation_speed_rmse_mps"]

    assert run(1) == run(1) != run(2)


def test_real_run_against_a_sumo_study(tiny_run: Path, tiny_study: Path) -> None:
    """A fleet run on the study's network: error tables per strategy, summary, scans seen."""
    truth = load_traffic(tiny_study)
    scans = read_scans(tiny_run)
    out = evaluate_run_scans(truth, scans)
    assert set(out) == {"shortest", "distributed", "decentralized", "centralized"}
    doc = json.loads((tiny_run / SUMMARY_FILE).read_text(encoding="utf-8"))
    assert set(doc["strategies"]) == set(out)
    for name, ev in out.items():
        table = pq.read_table(tiny_run / name / ERROR_FILE)
        assert table.schema.names == ERROR_SCHEMA.names
        assert ev.summary["scans"] > 0
        assert np.all(np.isfinite(table.column("speed_rmse_mps").to_numpy()))
        # Scans can only help a map that starts from the historical mean and sees exact values.
        assert ev.summary["relaxation_density_rmse_veh_km"] <= ev.summary["prior_density_rmse_veh_km"] + 1e-9
    assert arc_neighbours(scans.network)[0].size > 0


def test_network_mismatch_is_an_error(tiny_run: Path) -> None:
    """A truth of another network is a one-line error naming the fix."""
    from fleetwatch.traffic._sumo import TrafficError

    _, truth = _hand_truth()
    with pytest.raises(TrafficError, match="--network"):
        evaluate_run_scans(truth, read_scans(tiny_run), write=False)


def test_run_traffic_study_defaults_cover_the_run(tiny_run: Path, need_sumo: None) -> None:
    """Without parameters the study takes the run's seed and a horizon covering every strategy."""
    from fleetwatch.traffic.study import run_traffic_study

    from .conftest import tiny_grid

    summary = run_traffic_study(tiny_run, tiny_grid(), reuse=False)
    meta = json.loads((tiny_run / "traffic" / "traffic.json").read_text(encoding="utf-8"))
    horizon = max(json.loads((tiny_run / n / "metrics.json").read_text())["horizon_s"] for n in summary)
    assert meta["params"]["seed"] == 1
    assert horizon <= meta["params"]["horizon_s"] < horizon + 60.0
    assert set(summary) == {"shortest", "distributed", "decentralized", "centralized"}


def test_bad_options_are_one_line_errors() -> None:
    """Negative noise, a non-positive time constant or ρ outside [0, 1) are rejected."""
    from fleetwatch.traffic._sumo import TrafficError

    for bad in ({"noise_speed_mps": -1.0}, {"relax_tau_s": 0.0}, {"smoothing_rho": 1.0}):
        with pytest.raises(TrafficError):
            EvaluationOptions(**bad)  # type: ignore[arg-type]
