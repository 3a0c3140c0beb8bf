"""Tests of the built-in networks: real Barcelona as the default, the synthetic grid by name."""

from __future__ import annotations

import csv
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

import fleetwatch
from fleetwatch import NetworkError, Parameters
from fleetwatch.commands.network import DEFAULT_NETWORK as CLI_DEFAULT
from fleetwatch.network import DEFAULT_NETWORK, builtin_network, eixample_network, load_network
from fleetwatch.network.io import DEFAULT_SPEC
from tests.conftest import BARCELONA

REPO = Path(__file__).resolve().parents[2]
PACKAGED = resources.files("fleetwatch") / "data" / "barcelona"
ATTRIBUTION = "Ajuntament de Barcelona"


def test_real_eixample_is_the_default_everywhere() -> None:
    """Parameters, load_network, the CLI option and the package face agree on barcelona-eixample."""
    assert DEFAULT_NETWORK == DEFAULT_SPEC == CLI_DEFAULT == "barcelona-eixample"
    assert Parameters().network == "barcelona-eixample"
    assert load_network() is builtin_network() is load_network("")
    assert fleetwatch.builtin_network is builtin_network


def test_real_eixample_size_and_crs() -> None:
    """barcelona-eixample loads as 641 nodes and 1,119 segments in EPSG:25831, 129.2 km of road."""
    net = load_network("barcelona-eixample")
    assert (net.n_nodes, net.n_segments) == (641, 1119)
    assert net.name == "barcelona-eixample" and net.crs == "EPSG:25831"
    summary = net.summary()
    assert summary.components == 1
    assert summary.total_length_km == pytest.approx(129.2, abs=0.05)
    assert {"name", "street_type", "tram"} <= set(net.seg_attrs)
    assert {"lat", "lon"} <= set(net.node_attrs)


def test_real_eixample_chords_longer_than_segments() -> None:
    """21 segments are shorter than their chord (merged nodes), by at most 23 % of the chord length."""
    net = load_network("barcelona-eixample")
    chord = np.hypot(*(net.xy[net.seg_u] - net.xy[net.seg_v]).T)
    # 1 cm: the lengths are published to the centimetre, the coordinates to the millimetre.
    shorter = chord > net.seg_length_m + 0.01
    assert int(shorter.sum()) == 21
    assert float((chord / net.seg_length_m).max()) == pytest.approx(1.23, abs=0.005)


def test_real_city_size() -> None:
    """barcelona-city (gzip CSV pair) loads as 9,030 nodes and 14,296 segments."""
    net = load_network("barcelona-city")
    assert (net.n_nodes, net.n_segments) == (9030, 14296)
    assert net.crs == "EPSG:25831"
    assert not net.shortest_paths.dense


def test_synthetic_grid_keeps_its_names() -> None:
    """eixample and eixample-synthetic are the synthetic grid, not the real district."""
    synthetic = eixample_network()
    assert load_network("eixample") is synthetic
    assert load_network("EIXAMPLE-synthetic") is synthetic
    assert builtin_network("eixample") is synthetic
    assert synthetic.n_nodes == 805


def test_unknown_builtin_name_is_one_line() -> None:
    """builtin_network with a wrong name lists the names that exist."""
    with pytest.raises(NetworkError, match=r"unknown built-in network 'gracia'; choose one of") as exc:
        builtin_network("gracia")
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("stem", ["eixample", "city"])
def test_packaged_files_are_the_published_ones(stem: str) -> None:
    """The shipped pairs equal the project's reference copy of the data (when it is present)."""
    if not (BARCELONA / f"{stem}_edges.csv").is_file():
        pytest.skip("real Barcelona data not present")
    import gzip

    for part in ("nodes", "edges"):
        ref = (BARCELONA / f"{stem}_{part}.csv").read_bytes()
        shipped = PACKAGED / (f"{stem}_{part}.csv" + ("" if stem == "eixample" else ".gz"))
        data = shipped.read_bytes()
        assert (data if stem == "eixample" else gzip.decompress(data)) == ref


def test_attribution_is_shipped_and_documented() -> None:
    """CC BY 4.0 attribution: in the package data README, the project README and docs/networks.md."""
    readme = (PACKAGED / "README.md").read_text(encoding="utf-8")
    assert ATTRIBUTION in readme and "CC BY 4.0" in readme and "Open Data BCN" in readme
    for doc in (REPO / "README.md", REPO / "docs" / "networks.md"):
        text = doc.read_text(encoding="utf-8")
        assert ATTRIBUTION in text and "CC BY 4.0" in text, doc


def test_pyproject_ships_the_data() -> None:
    """pyproject's package-data includes the Barcelona pairs and their README."""
    import tomllib

    data = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    globs = data["tool"]["setuptools"]["package-data"]["fleetwatch"]
    for name in ("eixample_nodes.csv", "city_edges.csv.gz", "README.md"):
        assert any(Path("data/barcelona", name).match(g) for g in globs), name


def test_gzip_pair_loads_like_plain(tmp_path: Path) -> None:
    """A .csv.gz pair (given as a file or as its folder) loads like the plain .csv pair."""
    import gzip

    nodes = "id,x,y\n1,0,0\n2,100,0\n3,100,100\n"
    edges = "u,v,length_m\n1,2,100\n2,3,100\n"
    for name, text in (("g_nodes.csv.gz", nodes), ("g_edges.csv.gz", edges)):
        (tmp_path / name).write_bytes(gzip.compress(text.encode()))
    a = load_network(str(tmp_path / "g_edges.csv.gz"))
    b = load_network(str(tmp_path))
    assert a.name == b.name == "g"
    assert (a.n_nodes, a.n_segments) == (b.n_nodes, b.n_segments) == (3, 2)


def test_damaged_gzip_is_one_line(tmp_path: Path) -> None:
    """A .csv.gz that is not gzip data gives a one-line NetworkError naming the file."""
    (tmp_path / "nodes.csv.gz").write_bytes(b"id,x,y\n1,0,0\n")
    (tmp_path / "edges.csv.gz").write_bytes(b"\x1f\x8b\x08garbage")
    with pytest.raises(NetworkError, match=r"nodes file .*nodes.csv.gz cannot be read") as exc:
        load_network(str(tmp_path / "edges.csv.gz"))
    assert "\n" not in str(exc.value)


def test_info_says_real_or_synthetic(capsys: pytest.CaptureFixture[str]) -> None:
    """``network info`` prints whether a built-in network is real or synthetic."""
    from fleetwatch.cli import main

    assert main(["network", "info"]) == 0
    out = capsys.readouterr().out
    assert "network          barcelona-eixample" in out and "about            real:" in out
    assert main(["network", "info", "--network", "eixample-synthetic"]) == 0
    assert "about            synthetic:" in capsys.readouterr().out


def test_packaged_csv_header() -> None:
    """The shipped Eixample edges keep the published columns (u,v,length_m,name,street_type,tram)."""
    with (PACKAGED / "eixample_edges.csv").open(encoding="utf-8") as fh:
        assert next(csv.reader(fh)) == ["u", "v", "length_m", "name", "street_type", "tram"]
