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


def _path3(attrs: dict | None = None) -> RoadNetwork:
    """Three segments 10–11–12–13 of 100, 200 and 300 m, with optional segment attributes."""
    return RoadNetwork.from_edges(
        [10, 11, 12, 13],
        [[0, 0], [100, 0], [300, 0], [600, 0]],
        [10, 11, 12],
        [11, 12, 13],
        [100.0, 200.0, 300.0],
        seg_attrs=attrs,
    )


def test_r_max_is_beta_omega_tau_and_reward_is_capped_per_segment() -> None:
    """R^max = β ω τ_sat per segment; reward and reward_at are min(β ω age, R^max), age ≥ 0."""
    net = _path3()
    info = InformationModel.from_network(net, np.array([1.0, 2.0, 0.0]), saturation_s=10.0)
    np.testing.assert_array_equal(info.length_m, [100.0, 200.0, 300.0])
    np.testing.assert_array_equal(info.rate, [100.0, 400.0, 0.0])
    np.testing.assert_array_equal(info.r_max, [1000.0, 4000.0, 0.0])
    last = np.array([0.0, 5.0, 0.0])
    np.testing.assert_array_equal(info.reward(8.0, last), [800.0, 1200.0, 0.0])
    np.testing.assert_array_equal(info.reward(100.0, last), [1000.0, 4000.0, 0.0])  # capped
    np.testing.assert_array_equal(info.reward_at([1, 0, 1], [8.0, 30.0, 2.0], last), [1200.0, 1000.0, 0.0])
    assert info.n_segments == 3
    lv = info.initial_last_visit()
    assert lv.dtype == np.float64 and lv.tolist() == [0.0, 0.0, 0.0]


def test_from_network_rejects_bad_beta_arrays() -> None:
    """β arrays with a NaN, an infinity or a negative entry are ConfigErrors naming β."""
    net = _path3()
    for bad in ([1.0, np.nan, 1.0], [1.0, np.inf, 1.0], [1.0, -1e-9, 1.0]):
        with pytest.raises(ConfigError, match="β must be finite and non-negative"):
            InformationModel.from_network(net, np.array(bad))
    with pytest.raises(ConfigError, match="saturation time must be positive, got -5"):
        InformationModel.from_network(net, 1.0, saturation_s=-5.0)
    # A given β array is copied: changing it later does not change the model.
    beta = np.array([1.0, 1.0, 1.0])
    info = InformationModel.from_network(net, beta)
    beta[0] = 9.0
    assert info.beta[0] == 1.0


def test_street_class_reads_osm_highway_and_normalises_names() -> None:
    """Without street_type the OSM highway attribute is used; case and spaces are ignored;
    unknown classes get factor 1; a custom table replaces the default."""
    net = _path3({"highway": np.array(["  Avinguda ", "nonsense", "PASSATGE"])})
    np.testing.assert_array_equal(
        beta_street_class(net, 2.0),
        [2.0 * STREET_CLASS_FACTOR["avinguda"], 2.0, 2.0 * STREET_CLASS_FACTOR["passatge"]],
    )
    np.testing.assert_array_equal(beta_street_class(net, 1.0, table={"nonsense": 3.0}), [1.0, 3.0, 1.0])
    both = _path3({"highway": np.array(["x", "x", "x"]), "street_type": np.array(["avinguda"] * 3)})
    np.testing.assert_array_equal(beta_street_class(both, 1.0), [STREET_CLASS_FACTOR["avinguda"]] * 3)
    np.testing.assert_array_equal(beta_street_class(both, 1.0, attribute="highway"), [1.0, 1.0, 1.0])


def test_street_class_with_missing_named_attribute() -> None:
    """Naming an attribute the network lacks is a ConfigError naming the attribute."""
    with pytest.raises(ConfigError, match="the network has no segment attribute 'kind'"):
        beta_street_class(_path3(), 1.0, attribute="kind")


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "is empty; it needs a header and one row per segment"),
        ("segment,b\n0,1\n", "needs columns 'segment,beta' or 'u,v,beta'"),
        ("seg,beta\n0,1\n", "needs columns 'segment,beta' or 'u,v,beta'"),
        ("u,beta\n10,1\n", "needs columns 'segment,beta' or 'u,v,beta'"),
        ("segment,beta\n0,1\n1,1\n7,1\n", "line 4: no such segment in the network"),
        ("segment,beta\n0,1\n-1,1\n", "line 3: no such segment in the network"),
        ("segment,beta\n0,1\n3,1\n", "line 3: no such segment in the network"),  # one past the last
        ("u,v,beta\n10,11,1\n10,12,1\n", "line 3: no such segment in the network"),
        ("u,v,beta\n10,11,1\n99,12,1\n", "line 3: no such segment in the network"),
        ("u,v,beta\n10,11,1\n11,99,1\n", "line 3: no such segment in the network"),
        ("segment,beta\n0,1\n1,-2\n2,1\n", "β must be non-negative"),
        ("segment,beta\n0,1\n1, x\n2,1\n", "line 3: beta ' x' is not a number"),
    ],
)
def test_beta_csv_refusals_name_the_problem(tmp_path: Path, text: str, match: str) -> None:
    """Each malformed β CSV is a ConfigError naming its file, line and problem."""
    p = tmp_path / "b.csv"
    p.write_text(text)
    with pytest.raises(ConfigError, match=match) as exc:
        beta_from_csv(_path3(), p)
    assert str(p) in str(exc.value)


def test_beta_csv_by_node_ids_in_either_order(tmp_path: Path) -> None:
    """u,v rows may name a segment's ends in either order; the last row for a segment wins."""
    p = tmp_path / "b.csv"
    p.write_text("u,v,beta\n11,10,1.5\n12,11,2.5\n12,13,0\n13,12,3.5\n")
    np.testing.assert_array_equal(beta_from_csv(_path3(), p), [1.5, 2.5, 3.5])


def test_random_field_has_the_documented_moments_and_correlation() -> None:
    """Over many seeds, log β = σ z − σ²/2 with z of unit variance and correlation
    exp(−d²/2ℓ²) between points d apart (here d = ℓ: e^−½); base scales β."""
    net = RoadNetwork.grid(1, 3, 300.0)  # two segments, midpoints 300 m apart
    sigma = 0.5
    z = np.array(
        [
            (
                np.log(beta_random_field(net, np.random.default_rng(s), 1.0, correlation_m=300.0))
                + sigma**2 / 2
            )
            / sigma
            for s in range(400)
        ]
    )
    assert z.shape == (400, 2)
    assert np.mean(z) == pytest.approx(0.0, abs=0.15)
    assert np.var(z) == pytest.approx(1.0, abs=0.15)
    assert np.mean(z[:, 0] * z[:, 1]) == pytest.approx(np.exp(-0.5), abs=0.15)
    a = beta_random_field(net, np.random.default_rng(1), 1.0, sigma=0.2, n_features=64)
    b = beta_random_field(net, np.random.default_rng(1), 3.0, sigma=0.2, n_features=64)
    np.testing.assert_allclose(b, 3.0 * a, rtol=1e-12)
    flat = beta_random_field(net, np.random.default_rng(1), 2.5, sigma=0.0)
    np.testing.assert_allclose(flat, 2.5, rtol=1e-12)


def test_beta_from_spec_dispatches_every_source(tmp_path: Path) -> None:
    """uniform, street_class, random (seeded) and csv:PATH each give their own β."""
    net = _path3({"street_type": np.array(["avinguda", "carrer", "passatge"])})
    np.testing.assert_array_equal(beta_from_spec(net, "uniform", base=2.0), [2.0, 2.0, 2.0])
    np.testing.assert_array_equal(
        beta_from_spec(net, "street_class", base=2.0),
        2.0 * np.array([STREET_CLASS_FACTOR["avinguda"], 1.0, 0.5]),
    )
    r = beta_from_spec(net, "random", base=2.0, seed=4)
    np.testing.assert_array_equal(r, beta_random_field(net, np.random.default_rng(4), 2.0))
    assert not np.array_equal(r, beta_from_spec(net, "random", base=2.0, seed=5))
    p = tmp_path / "b.csv"
    p.write_text("segment,beta\n0,1\n1,2\n2,3\n")
    np.testing.assert_array_equal(beta_from_spec(net, f"csv:{p}"), [1.0, 2.0, 3.0])


def test_information_for_uses_the_information_section_and_seed() -> None:
    """information_for builds β from the spec, base and run seed, and R^max from τ_sat."""
    from fleetwatch.information import information_for
    from fleetwatch.params import Parameters

    net = _path3()
    params = Parameters(seed=9).replace(
        **{"information.beta": "random", "information.beta_base": 0.5, "information.saturation_s": 60.0}
    )
    info = information_for(net, params)
    np.testing.assert_array_equal(info.beta, beta_random_field(net, np.random.default_rng(9), 0.5))
    np.testing.assert_allclose(info.r_max, info.beta * info.length_m * 60.0, rtol=1e-15)


def test_random_field_defaults() -> None:
    """The defaults are base 1e-3, correlation 500 m, σ = 0.5 and 256 features."""
    net = RoadNetwork.grid(2, 3, 250.0)
    np.testing.assert_array_equal(
        beta_random_field(net, np.random.default_rng(2)),
        beta_random_field(
            net, np.random.default_rng(2), 1e-3, correlation_m=500.0, sigma=0.5, n_features=256
        ),
    )


def test_beta_csv_accepts_zero_and_fractional_beta(tmp_path: Path) -> None:
    """β = 0 (a street nobody cares about) and β below 1 are valid CSV values."""
    p = tmp_path / "b.csv"
    p.write_text("segment,beta\n0,0\n1,0.5\n2,1e-3\n")
    np.testing.assert_array_equal(beta_from_csv(_path3(), p), [0.0, 0.5, 1e-3])
