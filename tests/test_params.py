"""Tests of the parameters object: defaults, TOML loading, validation."""

from __future__ import annotations

from pathlib import Path

import pytest

from fleetwatch import ConfigError, Parameters


def test_empty_file_gives_the_papers_defaults(tmp_path: Path) -> None:
    """An empty TOML file gives the defaults, which are the paper's values (IV-A)."""
    p = tmp_path / "empty.toml"
    p.write_text("")
    params = Parameters.from_toml(p)
    assert params == Parameters()
    assert params.fleet.speed_mps == 8.0
    assert params.planning.detour_alpha == 0.3
    assert params.planning.comm_range_m == 300.0
    assert (params.fleet.battery_init_min_pct, params.fleet.battery_init_max_pct) == (30.0, 90.0)
    assert params.fleet.consumption_pct_per_min == 1.68
    assert params.fleet.charging_pct_per_min == 4.8
    assert params.fleet.n_charging_stations == 2
    assert params.demand.order_rate_per_s == 0.8
    assert params.fleet.n_drones == 30
    assert params.demand.n_parcels == 150


def test_values_are_read(tmp_path: Path) -> None:
    """Keys in sections override the defaults; integers are accepted for floats."""
    p = tmp_path / "c.toml"
    p.write_text('seed = 4\nnetwork = "x.graphml"\n[fleet]\nn_drones = 3\nspeed_mps = 10\n')
    params = Parameters.from_toml(p)
    assert params.seed == 4 and params.network == "x.graphml"
    assert params.fleet.n_drones == 3 and params.fleet.speed_mps == 10.0


def test_round_trip_through_toml(tmp_path: Path) -> None:
    """to_toml() writes a file from_toml() reads back to the same parameters."""
    params = Parameters().replace(**{"fleet.n_drones": 7, "information.beta": "random"})
    p = tmp_path / "rt.toml"
    p.write_text(params.to_toml())
    assert Parameters.from_toml(p) == params


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("[fleet]\nsped_mps = 3\n", r"unknown key 'fleet\.sped_mps'"),
        ("colour = 1\n", "unknown key 'colour'"),
        ("[fleet]\nspeed_mps = -8\n", r"fleet\.speed_mps = -8\.0 is out of range"),
        ("[fleet]\nn_drones = 2.5\n", r"fleet\.n_drones = 2\.5 must be of type int"),
        ("[fleet]\nbattery_init_min_pct = 95\n", "battery_init_min_pct is above"),
        ("[information]\nbeta = 'fancy'\n", "information.beta = 'fancy' is unknown"),
        ("[fleet\n", "not valid TOML"),
    ],
)
def test_bad_files_are_one_line_errors(tmp_path: Path, text: str, match: str) -> None:
    """Unknown keys, wrong types, out-of-range values and bad syntax name the key and fix."""
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(ConfigError, match=match) as info:
        Parameters.from_toml(p)
    assert "\n" not in str(info.value)


def test_missing_file() -> None:
    """A missing config file is a ConfigError naming the path."""
    with pytest.raises(ConfigError, match="not found"):
        Parameters.from_toml("/nonexistent/config.toml")
