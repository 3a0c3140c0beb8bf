"""Tests of the built-in synthetic Eixample: the paper's size bands, connectivity, determinism."""

from __future__ import annotations

import numpy as np

from fleetwatch.network import eixample_network


def test_size_is_inside_the_papers_bands() -> None:
    """805 ± 5 % nodes, 1,397 ± 5 % segments, 7.6 ± 0.5 km², in+out degree 6.9 ± 0.3, connected."""
    s = eixample_network().summary()
    assert 765 <= s.nodes <= 845
    assert 1327 <= s.segments <= 1467
    assert 7.1 <= s.area_km2 <= 8.1
    assert 6.6 <= s.mean_degree_in_out <= 7.2
    assert s.components == 1


def test_cerda_pitch_and_avenues() -> None:
    """Most segments are one 133.3 m block long and the named avenues are present."""
    net = eixample_network()
    assert abs(float(np.median(net.seg_length_m[net.seg_attrs["street_type"] == "Carrer"])) - 133.3) < 1.0
    names = set(net.seg_attrs["name"])
    for avenue in (
        "Avinguda Diagonal",
        "Gran Via de les Corts Catalanes",
        "Avinguda Meridiana",
        "Passeig de Gràcia",
    ):
        assert avenue in names


def test_grid_is_rotated_45_degrees() -> None:
    """Carrer segments run at ±45° from north (the Cerdà grid's orientation)."""
    net = eixample_network()
    mask = net.seg_attrs["street_type"] == "Carrer"
    d = net.xy[net.seg_v[mask]] - net.xy[net.seg_u[mask]]
    angle = np.degrees(np.arctan2(d[:, 1], d[:, 0])) % 90.0
    assert np.mean(np.abs(angle - 45.0) < 2.0) > 0.95


def test_deterministic() -> None:
    """Two independent builds give identical arrays (no hidden randomness)."""
    a = eixample_network()
    eixample_network.cache_clear()
    c = eixample_network()
    assert a is not c
    np.testing.assert_array_equal(a.xy, c.xy)
    np.testing.assert_array_equal(a.seg_u, c.seg_u)
    np.testing.assert_array_equal(a.seg_v, c.seg_v)
    np.testing.assert_array_equal(a.seg_length_m, c.seg_length_m)
    assert list(a.seg_attrs["name"]) == list(c.seg_attrs["name"])
