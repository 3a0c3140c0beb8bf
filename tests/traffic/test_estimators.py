"""The traffic-map estimators on hand-made truths with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from fleetwatch.network import RoadNetwork
from fleetwatch.traffic.estimators import (
    KalmanEstimator,
    RelaxationEstimator,
    VariablePrior,
    arc_neighbours,
    calibrate_prior,
)


def test_relaxation_decays_toward_the_mean() -> None:
    """Seen 20 at t=0 with mean 10 and τ=100 s: 10 + 10/e at t=100; the mean where unseen."""
    est = RelaxationEstimator([10.0, 5.0], tau_s=100.0)
    est.observe([0], [20.0], [0.0])
    x = est.estimate(100.0)
    assert x[0] == pytest.approx(10.0 + 10.0 * np.exp(-1.0))
    assert x[1] == 5.0
    assert est.estimate(0.0)[0] == pytest.approx(20.0)


def test_relaxation_keeps_the_latest_scan() -> None:
    """Two scans of one arc: the later one counts, whatever the order they are given in."""
    est = RelaxationEstimator([0.0], tau_s=50.0)
    est.observe([0, 0], [4.0, 2.0], [30.0, 10.0])
    assert est.estimate(30.0)[0] == pytest.approx(4.0)


def _prior(
    n: int, *, var: float = 4.0, fast: float = 0.0, tau: float = 60.0, rho: float = 0.0
) -> VariablePrior:
    return VariablePrior(
        mean=np.full(n, 10.0), var=np.full(n, var), fast_var=np.full(n, fast), tau_s=tau, rho=rho
    )


def test_kalman_exact_scan_then_ar1_decay() -> None:
    """An exact scan without fast part shows the scanned value; one step later m + φ (y − m)."""
    kf = KalmanEstimator(_prior(2), 60.0)
    kf.observe([0], [14.0])
    assert kf.estimate()[0] == pytest.approx(14.0)
    assert kf.estimate()[1] == pytest.approx(10.0)
    kf.predict()
    assert kf.estimate()[0] == pytest.approx(10.0 + np.exp(-1.0) * 4.0, rel=1e-5)


def test_kalman_fast_part_shrinks_the_carried_state() -> None:
    """With equal slow and fast variance a scan shows its value now, then carries half of it."""
    kf = KalmanEstimator(_prior(1, var=1.0, fast=1.0, tau=1e9), 60.0)
    kf.observe([0], [12.0])
    assert kf.estimate()[0] == pytest.approx(12.0)
    kf.predict()
    assert kf.estimate()[0] == pytest.approx(11.0, rel=1e-4)


def test_kalman_noisy_scans_average() -> None:
    """Two scans with noise variance equal to the prior's: posterior mean = (0 + y1 + y2)/3."""
    kf = KalmanEstimator(_prior(1, var=1.0, tau=1e9), 60.0, noise_var=1.0)
    kf.observe([0, 0], [13.0, 16.0])
    kf.predict()  # φ ≈ 1: the slow state carries the posterior
    assert kf.estimate()[0] == pytest.approx(10.0 + (3.0 + 6.0) / 3.0, rel=1e-4)


def test_neighbour_smoothing_is_the_gaussian_conditional() -> None:
    """An exact scan of arc 0 moves its unseen neighbour to ρ σ_n/σ_a · y, variance σ_n²(1 − ρ²)."""
    prior = VariablePrior(
        mean=np.zeros(2), var=np.array([4.0, 9.0]), fast_var=np.zeros(2), tau_s=1e9, rho=0.5
    )
    nb = (np.array([0]), np.array([1]))
    kf = KalmanEstimator(prior, 60.0, neighbours=nb)
    kf.observe([0], [2.0])
    assert kf.estimate()[1] == pytest.approx(0.5 * 3.0 / 2.0 * 2.0, rel=1e-4)
    assert kf.p[1] == pytest.approx(9.0 * (1 - 0.25), rel=1e-4)
    plain = KalmanEstimator(prior, 60.0)
    plain.observe([0], [2.0])
    assert plain.estimate()[1] == 0.0


def test_arc_neighbours_on_a_path() -> None:
    """On a 3-node path, arc 0→1 has the downstream arc 1→2 and no other neighbour but its upstream."""
    net = RoadNetwork.grid(1, 3)
    src, dst = arc_neighbours(net)
    pairs = set(zip(src.tolist(), dst.tolist(), strict=True))
    a01, a12 = net.arc_between(0, 1), net.arc_between(1, 2)
    a21, a10 = net.arc_between(2, 1), net.arc_between(1, 0)
    assert (a01, a12) in pairs and (a21, a10) in pairs
    assert all(s // 2 != d // 2 for s, d in pairs)


def test_calibration_recovers_an_ar1_with_fast_noise() -> None:
    """A long AR(1) with φ = 0.9 plus white noise of equal variance: τ, slow share and mean recovered."""
    rng = np.random.default_rng(0)
    n, arcs, phi = 4000, 6, 0.9
    x = np.zeros((n, arcs))
    for k in range(1, n):
        x[k] = phi * x[k - 1] + rng.normal(0, np.sqrt(1 - phi**2), arcs)
    values = 5.0 + x + rng.normal(0, 1.0, (n, arcs))
    prior = calibrate_prior(values, 60.0, (np.array([0]), np.array([1])))
    assert prior.tau_s == pytest.approx(-60.0 / np.log(phi), rel=0.2)
    share = prior.var.sum() / (prior.var.sum() + prior.fast_var.sum())
    assert share == pytest.approx(0.5, abs=0.07)
    assert np.allclose(prior.mean, 5.0, atol=0.3)
    assert prior.rho < 0.1  # independent arcs


def test_tuned_rho_follows_the_spatial_structure() -> None:
    """Replaying a history: independent arcs pick ρ = 0, arcs sharing one slow state a high ρ."""
    from fleetwatch.traffic.tuning import tune_rho

    net = RoadNetwork.grid(1, 6)  # 5 segments, 10 arcs on a path
    nb = arc_neighbours(net)
    rng = np.random.default_rng(1)
    n, phi = 300, 0.95
    common = np.zeros(n)
    for k in range(1, n):
        common[k] = phi * common[k - 1] + rng.normal(0, np.sqrt(1 - phi**2))
    shared = 10.0 + np.repeat(common[:, None], net.n_arcs, axis=1)
    independent = 10.0 + rng.normal(0, 1.0, (n, net.n_arcs))
    for values, expect_high in ((shared, True), (independent, False)):
        prior = calibrate_prior(values, 60.0, nb)
        rho = tune_rho(values, prior, 60.0, nb, np.ones(net.n_arcs), scans_per_interval=1, rng=rng)
        assert (rho >= 0.7) if expect_high else (rho == 0.0)
