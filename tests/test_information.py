"""Tests of the traffic-information model (paper eq. 1) and the β sources."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fleetwatch import ConfigError, InformationModel, RoadNetwork, eixample_network
from fleetwatch.information import (
    STREET_CLASS_FACTOR,
    beta_from_csv,
    beta_from_spec,
    beta_random_field,
    beta_street_class,
)


def test_reward_grows_linearly_then_saturates(square_with_diagonal: RoadNetwork) -> None:
    """R = min(β ω (t − T_last), R_max): 0.01·100·50 = 50 before the 100 cap, cap after."""
    info = InformationModel.from_network(square_with_diagonal, 0.01, saturation_s=100.0)
    last = np.zeros(5)
    r = info.reward(50.0, last)
    assert r[0] == pytest.approx(0.01 * 100 * 50)
    assert info.r_max[0] == pytest.approx(0.01 * 100 * 100)
    assert info.reward(1e6, last)[0] == pytest.approx(info.r_max[0])


def test_future_belief_gives_zero_not_negative(square_with_diagonal: RoadNetwork) -> None:
    """A last visit in the future (another drone's planned visit) is worth 0, never negative."""
    info = InformationModel.from_network(square_with_diagonal, 0.01)
    assert np.all(info.reward(10.0, np.full(5, 20.0)) == 0.0)
    assert info.reward_at([0, 4], [30.0, 5.0], np.full(5, 20.0)).tolist() == [
        pytest.approx(0.01 * 100 * 10),
        0.0,
    ]


def test_bad_parameters_are_config_errors(square_with_diagonal: RoadNetwork) -> None:
    """Negative β or a non-positive saturation time is a ConfigError."""
    with pytest.raises(ConfigError):
        InformationModel.from_network(square_with_diagonal, -1.0)
    with pytest.raises(ConfigError):
        InformationModel.from_network(square_with_diagonal, 1.0, saturation_s=0.0)


def test_street_class_table_orders_avenues_above_streets() -> None:
    """On the built-in network, avenues get 2× the base β, passages 0.5×, streets 1×."""
    net = eixample_network()
    beta = beta_street_class(net, 1.0)
    kinds = net.seg_attrs["street_type"]
    assert np.all(beta[kinds == "Avinguda"] == STREET_CLASS_FACTOR["avinguda"])
    assert np.all(beta[kinds == "Carrer"] == 1.0)
    assert np.all(beta[kinds == "Passatge"] == 0.5)


def test_street_class_without_attribute_is_uniform(grid3: RoadNetwork) -> None:
    """A network with no class attribute gets the base β everywhere."""
    assert np.all(beta_street_class(grid3, 2.0) == 2.0)


def test_random_field_is_seeded_and_smooth() -> None:
    """Same seed ⇒ same β; different seed ⇒ different; mean ≈ base; neighbours correlated."""
    net = eixample_network()
    a = beta_random_field(net, np.random.default_rng(5), 1.0)
    b = beta_random_field(net, np.random.default_rng(5), 1.0)
    c = beta_random_field(net, np.random.default_rng(6), 1.0)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert 0.7 < a.mean() < 1.3
    assert np.all(a > 0)
    # Segments sharing a node have similar β (correlation length 500 m ≫ 133 m).
    la = np.log(a)
    same_node = net.seg_u[:-1] == net.seg_u[1:]
    assert np.corrcoef(la[:-1][same_node], la[1:][same_node])[0, 1] > 0.8


def test_beta_csv_by_segment_and_by_nodes(tmp_path: Path, square_with_diagonal: RoadNetwork) -> None:
    """β CSVs by segment index or by original node ids give the same array."""
    net = square_with_diagonal
    p1 = tmp_path / "b1.csv"
    p1.write_text("segment,beta\n" + "".join(f"{s},{s + 1}\n" for s in range(5)))
    p2 = tmp_path / "b2.csv"
    p2.write_text(
        "u,v,beta\n"
        + "".join(f"{net.node_ids[net.seg_v[s]]},{net.node_ids[net.seg_u[s]]},{s + 1}\n" for s in range(5))
    )
    np.testing.assert_array_equal(beta_from_csv(net, p1), np.arange(1, 6))
    np.testing.assert_array_equal(beta_from_spec(net, f"csv:{p2}"), np.arange(1, 6))


def test_beta_csv_errors(tmp_path: Path, square_with_diagonal: RoadNetwork) -> None:
    """Missing file, missing rows and bad numbers in a β CSV are one-line ConfigErrors."""
    with pytest.raises(ConfigError, match="not found"):
        beta_from_csv(square_with_diagonal, tmp_path / "none.csv")
    p = tmp_path / "b.csv"
    p.write_text("segment,beta\n0,1\n")
    with pytest.raises(ConfigError, match="no β for 4"):
        beta_from_csv(square_with_diagonal, p)
    p.write_text("segment,beta\n0,abc\n")
    with pytest.raises(ConfigError, match="not a number"):
        beta_from_csv(square_with_diagonal, p)


def test_unknown_beta_spec(grid3: RoadNetwork) -> None:
    """An unknown β source names the valid ones."""
    with pytest.raises(ConfigError, match="uniform, street_class, random or csv:PATH"):
        beta_from_spec(grid3, "fancy")
