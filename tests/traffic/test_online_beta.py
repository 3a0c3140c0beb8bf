"""Online β learning: known increments give known β; shrinkage; the information model update."""

from __future__ import annotations

import numpy as np
import pytest

from fleetwatch.information import InformationModel
from fleetwatch.network import RoadNetwork
from fleetwatch.traffic.online_beta import OnlineBeta, information_with_beta


def test_learner_follows_the_observed_drift() -> None:
    """Segment 1 drifts 2× faster than segment 0: with κ = 0 its β is 2× (the mean is kept)."""
    learner = OnlineBeta([1.0, 1.0], [100.0, 100.0], interval_s=60.0, kappa=0.0)
    for k in range(5):
        t = 60.0 * k
        learner.observe(0, t, 10.0 * (k % 2))
        learner.observe(1, t, 20.0 * (k % 2))
    beta = learner.beta()
    assert beta[1] / beta[0] == pytest.approx(2.0)
    assert beta.mean() == pytest.approx(1.0)


def test_shrinkage_toward_the_prior() -> None:
    """With κ pairs of prior strength and n pairs seen, β = (n β̂ + κ β⁰)/(n + κ)."""
    learner = OnlineBeta([1.0, 1.0], [1.0, 1.0], interval_s=60.0, kappa=2.0)
    for k in range(3):  # two pairs per segment
        learner.observe(0, 60.0 * k, 0.0)
        learner.observe(1, 60.0 * k, 30.0 * k)
    beta_hat = np.array([0.0, 2.0])  # rates 0 and √(900/60), scaled to mean 1 over both
    assert learner.beta() == pytest.approx((2 * beta_hat + 2 * 1.0) / 4.0)


def test_scans_within_one_interval_and_unseen_segments() -> None:
    """A second scan in the same interval adds no pair; an unscanned segment keeps its prior."""
    learner = OnlineBeta([1.0, 3.0], [1.0, 1.0], interval_s=60.0)
    learner.observe(0, 0.0, 5.0)
    learner.observe(0, 30.0, 50.0)
    assert learner.pairs[0] == 0
    assert learner.beta() == pytest.approx([1.0, 3.0])


def test_information_with_beta_keeps_the_saturation_time() -> None:
    """The rebuilt model has the new β and R^max = β ω τ_sat with the old τ_sat."""
    net = RoadNetwork.grid(1, 3, 100.0)
    info = InformationModel.from_network(net, 1e-3, saturation_s=1200.0)
    new = information_with_beta(info, [2e-3, 5e-4])
    assert new.beta == pytest.approx([2e-3, 5e-4])
    assert new.r_max == pytest.approx(new.beta * net.seg_length_m * 1200.0)


def test_scan_value_reads_the_interval_of_the_scan() -> None:
    """A scan at 130 s reads interval 2 of a 60 s truth; flow adds the two directions."""
    from fleetwatch.traffic.data import traffic_from_arrays
    from fleetwatch.traffic.online_beta import scan_value

    speed = np.full((4, 2), 10.0)
    dens = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0], [7.0, 8.0]])
    truth = traffic_from_arrays(speed, dens, interval_s=60.0, length_m=100.0)
    assert scan_value(truth, 0, 130.0) == pytest.approx((5.0 + 6.0) * 10.0 * 3.6)
    assert scan_value(truth, 0, 130.0, "density") == pytest.approx(11.0)
    assert scan_value(truth, 0, 1e6, "speed") == pytest.approx(10.0)
