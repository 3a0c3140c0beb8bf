"""β from traffic: known volume and variability give known β; the β source ``traffic:PATH``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fleetwatch.information import beta_from_spec
from fleetwatch.network import RoadNetwork
from fleetwatch.traffic.beta import beta_from_traffic_data, traffic_variability
from fleetwatch.traffic.data import TrafficData, load_traffic, save_traffic


def _synthetic(interval_s: float = 60.0) -> tuple[RoadNetwork, TrafficData]:
    """Three 100 m segments: steady 600 veh/h, alternating 300/900 veh/h, empty."""
    net = RoadNetwork.grid(1, 4, 100.0)
    n_int = 10
    flow_seg = np.zeros((n_int, 3))
    flow_seg[:, 0] = 600.0
    flow_seg[:, 1] = np.where(np.arange(n_int) % 2 == 0, 300.0, 900.0)
    flow = np.repeat(flow_seg / 2.0, 2, axis=1)  # half of each segment's flow per direction
    speed = np.full_like(flow, 10.0)
    length = np.full(6, 100.0)
    hours = interval_s / 3600.0
    vkt = flow * (length / 1000.0) * hours
    truth = TrafficData(
        interval_s=interval_s,
        speed_mps=speed,
        density_veh_km=flow / (speed * 3.6),
        flow_veh_h=flow,
        vkt_km=vkt,
        free_speed_mps=np.full(6, 13.89),
        length_m=length,
    )
    return net, truth


def test_variability_of_known_series() -> None:
    """Volumes 600, 600, 0 veh/h; variability 0, 600, 0 veh/h (RMS interval-to-interval change)."""
    _, truth = _synthetic()
    volume, variability = traffic_variability(truth)
    assert volume == pytest.approx([600.0, 600.0, 0.0])
    assert variability == pytest.approx([0.0, 600.0, 0.0])


def test_beta_is_the_normalised_geometric_mean_with_a_floor() -> None:
    """g = √(m σ) = (0, 600, 0): β = base·max(g/ḡ, f_min) with ḡ the length-weighted mean."""
    net, truth = _synthetic()
    beta = beta_from_traffic_data(truth, net.seg_length_m, base=1.0, min_factor=0.05)
    assert beta == pytest.approx([0.05, 3.0, 0.05])


def test_beta_source_traffic_path(tmp_path: Path) -> None:
    """``traffic:PATH`` reads a saved study; a study of another network is a one-line error."""
    net, truth = _synthetic()
    save_traffic(truth, tmp_path)
    again = load_traffic(tmp_path)
    assert np.allclose(again.flow_veh_h, truth.flow_veh_h)
    beta = beta_from_spec(net, f"traffic:{tmp_path}", base=2e-3)
    assert beta == pytest.approx([1e-4, 6e-3, 1e-4])
    from fleetwatch._errors import FleetwatchError

    with pytest.raises(FleetwatchError, match="segments"):
        beta_from_spec(RoadNetwork.grid(2, 2), f"traffic:{tmp_path}")
    with pytest.raises(FleetwatchError, match="fleetwatch traffic build"):
        beta_from_spec(net, f"traffic:{tmp_path / 'nowhere'}")


def test_beta_from_a_sumo_study(tiny_study: Path) -> None:
    """β of a real SUMO study is positive, has the base as length-weighted mean before the floor."""
    from .conftest import tiny_grid

    net = tiny_grid()
    beta = beta_from_spec(net, f"traffic:{tiny_study}", base=1e-3)
    assert beta.shape == (net.n_segments,) and np.all(beta > 0)
    assert np.sum(beta * net.seg_length_m) / net.seg_length_m.sum() == pytest.approx(1e-3, rel=0.1)
