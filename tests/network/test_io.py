"""Tests of fleetwatch.network.io: network sources, writers and their error messages."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from fleetwatch._errors import MissingExtraError, NetworkError, NetworkWarning
from fleetwatch.network import (
    RoadNetwork,
    load_network,
    network_from_networkx,
    place_cache_path,
    save_network_csv,
    save_network_graphml,
)
from tests.conftest import BARCELONA

DATA = Path(__file__).resolve().parents[1] / "data"
TINY_EDGES = DATA / "tiny_edges.csv"
TINY_OSM = DATA / "tiny.osm"


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def _pair(tmp_path: Path, nodes: str, edges: str, prefix: str = "") -> Path:
    _write(tmp_path / f"{prefix}nodes.csv", nodes)
    return _write(tmp_path / f"{prefix}edges.csv", edges)


def _same(a: RoadNetwork, b: RoadNetwork) -> None:
    """Assert two networks are the same graph (ids, coordinates, segments, attributes)."""
    np.testing.assert_array_equal(a.node_ids, b.node_ids)
    np.testing.assert_array_equal(a.xy, b.xy)
    np.testing.assert_array_equal(a.seg_u, b.seg_u)
    np.testing.assert_array_equal(a.seg_v, b.seg_v)
    np.testing.assert_array_equal(a.seg_length_m, b.seg_length_m)
    assert set(a.seg_attrs) == set(b.seg_attrs)
    for k in a.seg_attrs:
        np.testing.assert_array_equal(a.seg_attrs[k], b.seg_attrs[k])
    assert set(a.node_attrs) == set(b.node_attrs)
    for k in a.node_attrs:
        np.testing.assert_array_equal(a.node_attrs[k], b.node_attrs[k])


def _tiny_with_attrs() -> RoadNetwork:
    """A hand-made network with string and numeric attributes and lat/lon node attrs."""
    return RoadNetwork.from_edges(
        [3, 5, 7, 9],
        [[0.0, 0.0], [100.25, 0.0], [100.25, 80.125], [0.0, 80.125]],
        [3, 5, 7, 9, 3],
        [5, 7, 9, 3, 7],
        [100.25, 80.125, 100.25, 80.125, 128.33],
        seg_attrs={
            "name": np.array(["Carrer A", "Carrer, B", 'Via "C"', "Carrer D", "Diagonal"], dtype=object),
            "lanes": np.array([1, 2, 1, 2, 4]),
            "speed": np.array([30.0, 50.5, 30.0, 50.5, 70.25]),
        },
        node_attrs={"lat": np.array([41.1, 41.2, 41.3, 41.4]), "lon": np.array([2.1, 2.2, 2.3, 2.4])},
        name="square",
        crs="EPSG:25831",
    )


# ---------------------------------------------------------------------- CSV pairs
def test_tiny_csv_pair_loads_with_attributes_and_shortest_path() -> None:
    """The hand-made CSV pair loads: sizes, typed attributes, and a known shortest path."""
    net = load_network(str(TINY_EDGES))
    assert (net.n_nodes, net.n_segments) == (6, 7)
    assert net.name == "tiny"
    assert net.crs is None
    assert net.seg_attrs["lanes"].dtype == np.int64
    assert set(net.seg_attrs["street_type"]) == {"Carrer", "Passatge", "Avinguda"}
    i10, i15 = (int(np.flatnonzero(net.node_ids == k)[0]) for k in (10, 15))
    assert net.shortest_paths.dist_m(i10, i15) == pytest.approx(300.0)
    rung = net.segment_between(*(int(np.flatnonzero(net.node_ids == k)[0]) for k in (11, 14)))
    assert net.seg_length_m[rung] == 120.5


def test_either_file_or_folder_of_a_pair(tmp_path: Path) -> None:
    """A pair is found from its nodes file, its edges file, or its folder (plain names too)."""
    via_edges = load_network(str(TINY_EDGES))
    via_nodes = load_network(str(DATA / "tiny_nodes.csv"))
    _same(via_edges, via_nodes)
    plain = tmp_path / "plain"
    plain.mkdir()
    _write(plain / "nodes.csv", (DATA / "tiny_nodes.csv").read_text())
    _write(plain / "edges.csv", TINY_EDGES.read_text())
    for spec in (plain, plain / "nodes.csv", plain / "edges.csv"):
        _same(load_network(str(spec)), via_edges)
    assert load_network(str(plain)).name == "plain"
    # A folder with exactly one X_ pair.
    one = tmp_path / "one"
    one.mkdir()
    _write(one / "grid_nodes.csv", (DATA / "tiny_nodes.csv").read_text())
    _write(one / "grid_edges.csv", TINY_EDGES.read_text())
    assert load_network(str(one)).name == "grid"


def test_folder_with_two_pairs_or_none_is_an_error(tmp_path: Path) -> None:
    """A folder must hold exactly one pair; otherwise the message lists the choices."""
    for prefix in ("a", "b"):
        _write(tmp_path / f"{prefix}_nodes.csv", (DATA / "tiny_nodes.csv").read_text())
        _write(tmp_path / f"{prefix}_edges.csv", TINY_EDGES.read_text())
    with pytest.raises(NetworkError, match=r"2 CSV pairs \(a, b\); name one file"):
        load_network(str(tmp_path))
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(NetworkError, match=r"holds no nodes.csv/edges.csv"):
        load_network(str(empty))


def test_unpaired_csv_name_and_missing_partner(tmp_path: Path) -> None:
    """A CSV not named *nodes.csv/*edges.csv, or without its partner, is a clear error."""
    with pytest.raises(NetworkError, match="cannot tell which file pairs"):
        load_network(str(_write(tmp_path / "roads.csv", "u,v,length_m\n1,2,3\n")))
    _write(tmp_path / "x_edges.csv", "u,v,length_m\n1,2,3\n")
    with pytest.raises(NetworkError, match=r"nodes file .*x_nodes.csv not found"):
        load_network(str(tmp_path / "x_edges.csv"))


def test_length_alias_and_string_ids(tmp_path: Path) -> None:
    """``length`` is accepted for ``length_m``; non-integer node ids stay strings."""
    spec = _pair(
        tmp_path,
        "id,x,y\na,0,0\nb,3,4\nc,3,0\n",
        "u,v,length\na,b,5\nb,c,4\nc,a,3\n",
    )
    net = load_network(str(spec))
    assert net.node_ids.dtype.kind == "U"
    assert sorted(net.seg_length_m.tolist()) == [3.0, 4.0, 5.0]


def test_csv_round_trip(tmp_path: Path) -> None:
    """save_network_csv then load_network gives the same graph (prefix and folder forms)."""
    net = _tiny_with_attrs()
    nodes, edges = save_network_csv(net, tmp_path / "sq")
    assert (nodes.name, edges.name) == ("sq_nodes.csv", "sq_edges.csv")
    back = load_network(str(edges))
    _same(net, back)
    assert back.seg_attrs["lanes"].dtype == np.int64
    assert back.seg_attrs["speed"].dtype == np.float64
    folder = tmp_path / "out"
    save_network_csv(net, f"{folder}/")
    _same(net, load_network(str(folder)))


def test_real_eixample_csv_round_trip(tmp_path: Path) -> None:
    """The real Eixample files survive a CSV and a GraphML round trip unchanged."""
    src = BARCELONA
    if not (src / "eixample_edges.csv").is_file():
        pytest.skip("real Barcelona data not present")
    net = load_network(str(src / "eixample_edges.csv"))
    _, edges = save_network_csv(net, tmp_path / "eix")
    _same(net, load_network(str(edges)))
    back = load_network(str(save_network_graphml(net, tmp_path / "eix.graphml")))
    _same(net, back)


# ---------------------------------------------------------------------- lat/lon
def test_latlon_nodes_are_projected_to_utm(tmp_path: Path) -> None:
    """Nodes with only lat/lon are projected to the local UTM zone (31N at Barcelona)."""
    spec = _pair(
        tmp_path,
        "id,lat,lon\n1,41.3900,2.1700\n2,41.3910,2.1700\n3,41.3910,2.1712\n",
        "u,v,length_m\n1,2,111.2\n2,3,100.2\n1,3,149.5\n",
    )
    net = load_network(str(spec))
    assert net.crs == "EPSG:32631"
    # 0.001° of latitude is about 111.1 m on the ground.
    d = float(np.hypot(*(net.xy[0] - net.xy[1])))
    assert d == pytest.approx(111.1, abs=0.5)
    np.testing.assert_allclose(net.node_attrs["lat"], [41.39, 41.391, 41.391])
    assert 400_000 < net.xy[0, 0] < 450_000  # easting near Barcelona


def test_latlon_without_pyproj_names_the_extra(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Without pyproj a lat/lon file raises MissingExtraError naming fleetwatch[osm]."""
    monkeypatch.setitem(sys.modules, "pyproj", None)
    spec = _pair(tmp_path, "id,lat,lon\n1,41.39,2.17\n2,41.391,2.17\n", "u,v,length_m\n1,2,111\n")
    with pytest.raises(MissingExtraError, match=r"fleetwatch\[osm\]"):
        load_network(str(spec))


# ---------------------------------------------------------------------- GraphML
def test_graphml_round_trip(tmp_path: Path) -> None:
    """save_network_graphml then load_network gives the same graph, crs and name."""
    net = _tiny_with_attrs()
    path = save_network_graphml(net, tmp_path / "sq.graphml")
    back = load_network(str(path))
    _same(net, back)
    assert back.crs == "EPSG:25831"
    assert back.name == "square"


def test_graphml_without_length_uses_straight_line(tmp_path: Path) -> None:
    """A plain networkx GraphML without ``length`` gets Euclidean segment lengths."""
    g = nx.Graph()
    g.add_node("p", x=0.0, y=0.0)
    g.add_node("q", x=30.0, y=40.0)
    g.add_node("r", x=30.0, y=0.0)
    g.add_edge("p", "q")
    g.add_edge("q", "r", length=41.0)
    nx.write_graphml(g, tmp_path / "g.graphml")
    net = load_network(str(tmp_path / "g.graphml"))
    assert sorted(net.seg_length_m.tolist()) == [41.0, 50.0]


def _osmnx_style_graph() -> nx.MultiDiGraph:
    """An unprojected osmnx-like MultiDiGraph: both directions, a parallel edge, lists."""
    g = nx.MultiDiGraph(crs="epsg:4326")
    for nid, (lat, lon) in {1: (41.390, 2.170), 2: (41.391, 2.170), 3: (41.391, 2.1712)}.items():
        g.add_node(nid, x=lon, y=lat, street_count=2)
    for u, v in ((1, 2), (2, 1)):
        g.add_edge(u, v, length=111.2, highway="residential", name="Carrer A", oneway=False)
    # A parallel road 2-3: a short one and a long detour; the short one must be kept.
    g.add_edge(2, 3, length=100.0, highway=["secondary", "primary"], name="Via B", oneway=True)
    g.add_edge(3, 2, length=180.0, highway="service", name="Passatge C", oneway=True)
    g.add_edge(1, 3, length=150.0, highway="tertiary", name="Carrer D", oneway=False)
    return g


def test_osmnx_graphml_is_projected_and_collapsed(tmp_path: Path) -> None:
    """An osmnx GraphML in lat/lon is projected; directions/parallels collapse, no warning."""
    ox = pytest.importorskip("osmnx")
    path = tmp_path / "osm.graphml"
    ox.save_graphml(_osmnx_style_graph(), path)
    net = load_network(str(path))  # warnings are errors: nothing may be warned here
    assert net.crs == "EPSG:32631"
    assert net.n_segments == 3
    s23 = net.segment_between(1, 2)  # internal indices of nodes 2 and 3
    assert net.seg_length_m[s23] == 100.0
    assert net.seg_attrs["name"][s23] == "Via B"
    assert net.seg_attrs["highway"][s23] == "primary"  # list → smallest element, deterministic
    assert "oneway" not in net.seg_attrs and "geometry" not in net.seg_attrs
    np.testing.assert_allclose(net.node_attrs["lat"], [41.390, 41.391, 41.391])


def test_networkx_conversion_rejects_missing_coordinates() -> None:
    """A graph node without x/y is a one-line error naming the node."""
    g = nx.Graph()
    g.add_node("a", x=0.0, y=0.0)
    g.add_node("b", x=1.0)
    g.add_edge("a", "b", length=1.0)
    with pytest.raises(NetworkError, match="node 'b' has no x/y"):
        network_from_networkx(g, name="g")


def test_broken_graphml_is_a_network_error(tmp_path: Path) -> None:
    """A file that is not GraphML gives a NetworkError, not a parser traceback."""
    path = _write(tmp_path / "bad.graphml", "<graphml><graph><node id='1'>")
    with pytest.raises(NetworkError, match="not a readable GraphML file"):
        load_network(str(path))


# ---------------------------------------------------------------------- OSM XML
def test_osm_xml_is_simplified_and_projected() -> None:
    """The tiny .osm grid: simplified to 7 nodes / 10 segments, UTM 31N, ~111 m blocks."""
    pytest.importorskip("osmnx")
    net = load_network(str(TINY_OSM))
    assert (net.n_nodes, net.n_segments) == (7, 10)
    assert net.crs == "EPSG:32631"
    assert net.seg_length_m.min() == pytest.approx(110.9, abs=0.5)
    assert {"highway", "name"} <= set(net.seg_attrs)
    assert "primary" in set(net.seg_attrs["highway"])
    assert net.summary().components == 1


_BUILDING_ONLY = """<?xml version="1.0" encoding="UTF-8"?>
<osm version="0.6" generator="hand">
  <node id="1" lat="41.3900" lon="2.1700"/>
  <node id="2" lat="41.3900" lon="2.1710"/>
  <node id="3" lat="41.3910" lon="2.1710"/>
  <way id="10">
    <nd ref="1"/><nd ref="2"/><nd ref="3"/><nd ref="1"/>
    <tag k="building" v="yes"/>
  </way>
</osm>
"""


def test_osm_without_highway_ways_is_an_error(tmp_path: Path) -> None:
    """A .osm file whose only way is a building is no road network: one-line NetworkError."""
    pytest.importorskip("osmnx")
    path = _write(tmp_path / "house.osm", _BUILDING_ONLY)
    with pytest.raises(NetworkError, match=r"^no highway ways in .*house\.osm") as exc:
        load_network(str(path))
    assert "\n" not in str(exc.value)


def test_osm_buildings_beside_roads_are_not_roads(tmp_path: Path) -> None:
    """Non-highway ways of a .osm file (a building next to the roads) are left out."""
    pytest.importorskip("osmnx")
    text = TINY_OSM.read_text(encoding="utf-8")
    extra = """  <node id="900" lat="41.3900" lon="2.1690"/>
  <node id="901" lat="41.3905" lon="2.1690"/>
  <way id="90"><nd ref="100"/><nd ref="900"/><nd ref="901"/><nd ref="100"/>
    <tag k="building" v="yes"/></way>
</osm>"""
    path = _write(tmp_path / "with-house.osm", text.replace("</osm>", extra))
    net = load_network(str(path))
    assert (net.n_nodes, net.n_segments) == (7, 10)


def test_osm_without_osmnx_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without osmnx, a .osm file raises MissingExtraError with the pip command."""
    monkeypatch.setitem(sys.modules, "osmnx", None)
    with pytest.raises(MissingExtraError, match=r"pip install 'fleetwatch\[osm\]'"):
        load_network(str(TINY_OSM))


# ---------------------------------------------------------------------- place:
def test_place_cache_hit_needs_no_download(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A cached place GraphML is read without calling osmnx."""
    ox = pytest.importorskip("osmnx")

    def no_download(*args: object, **kwargs: object) -> None:
        raise AssertionError("graph_from_place must not be called on a cache hit")

    monkeypatch.setattr(ox, "graph_from_place", no_download)
    cache = place_cache_path("Tiny Town", tmp_path)
    cache.parent.mkdir(parents=True, exist_ok=True)
    ox.save_graphml(_osmnx_style_graph(), cache)
    net = load_network("place:Tiny Town", cache_dir=tmp_path)
    assert net.n_segments == 3
    assert net.name == "place:Tiny Town"


def test_place_download_is_cached(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A successful download is saved under $FLEETWATCH_CACHE and reused next time."""
    ox = pytest.importorskip("osmnx")
    calls: list[str] = []

    def fake_download(query: str, network_type: str) -> nx.MultiDiGraph:
        calls.append(f"{query}|{network_type}")
        return _osmnx_style_graph()

    monkeypatch.setattr(ox, "graph_from_place", fake_download)
    monkeypatch.setenv("FLEETWATCH_CACHE", str(tmp_path / "c"))
    first = load_network("place:Tiny Town, Nowhere")
    assert calls == ["Tiny Town, Nowhere|drive"]
    assert place_cache_path("Tiny Town, Nowhere").is_file()
    assert place_cache_path("Tiny Town, Nowhere").parent == tmp_path / "c"
    second = load_network("place:Tiny Town, Nowhere")
    assert len(calls) == 1
    _same(first, second)


def test_place_offline_suggests_files(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A connection error becomes a one-line NetworkError that suggests the file options."""
    ox = pytest.importorskip("osmnx")
    import requests

    def offline(*args: object, **kwargs: object) -> None:
        raise requests.exceptions.ConnectionError("Max retries exceeded\nwith url: nominatim")

    monkeypatch.setattr(ox, "graph_from_place", offline)
    with pytest.raises(NetworkError) as info:
        load_network("place:Eixample, Barcelona, Spain", cache_dir=tmp_path)
    msg = str(info.value)
    assert "\n" not in msg
    assert "no connection" in msg and "--network path/to/edges.csv" in msg and ".osm" in msg


def test_place_unknown_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A geocoding failure (not a connection error) says to check the place name."""
    ox = pytest.importorskip("osmnx")

    def not_found(*args: object, **kwargs: object) -> None:
        raise ValueError("Nominatim could not geocode query 'Atlantis'")

    monkeypatch.setattr(ox, "graph_from_place", not_found)
    with pytest.raises(NetworkError, match="check the place name"):
        load_network("place:Atlantis", cache_dir=tmp_path)


def test_place_cache_path_is_stable_and_distinct(tmp_path: Path) -> None:
    """Cache names are deterministic, readable and differ between queries."""
    a = place_cache_path("Eixample, Barcelona, Spain", tmp_path)
    assert a == place_cache_path("Eixample, Barcelona, Spain", tmp_path)
    assert a.name.startswith("eixample-barcelona-spain-") and a.suffix == ".graphml"
    assert a != place_cache_path("Eixample, Barcelona", tmp_path)


# ---------------------------------------------------------------------- bad input (API)
NODES = "id,x,y\n1,0,0\n2,100,0\n3,100,100\n"


@pytest.mark.parametrize(
    ("nodes", "edges", "pattern"),
    [
        ("", "u,v,length_m\n1,2,100\n", r"nodes file .* is empty; it needs a header line"),
        (NODES, "", r"edges file .* is empty"),
        (NODES, "u,v,length_m\n", r"has a header but no rows"),
        (NODES, "u,v,name\n1,2,A\n", r"has no column 'length_m' \(columns: u, v, name\)"),
        ("id,x\n1,0\n2,1\n", "u,v,length_m\n1,2,1\n", r"has no column 'y'"),
        (NODES, "u,v,length_m\n1,2,100\n2,3,abc\n", r"line 3: length_m 'abc' is not a number"),
        (NODES, "u,v,length_m\n1,2,100\n2,3,\n", r"line 3: column length_m is empty"),
        (NODES, "u,v,length_m\n1,2,0\n", r"line 2: length_m 0 must be finite and positive"),
        (NODES, "u,v,length_m\n1,2,-5\n", r"line 2: length_m -5 must be finite and positive"),
        (NODES, "u,v,length_m\n1,2,inf\n", r"line 2: length_m inf must be finite"),
        (NODES, "u,v,length_m\n1,2,100\n2,9,100\n", r"line 3: edge names unknown node '9'"),
        (NODES, "u,v,length_m\n1,1,100\n2,2,5\n", r"every edge is a self-loop"),
        ("id,x,y\n1,0,zero\n", "u,v,length_m\n1,1,1\n", r"line 2: y 'zero' is not a number"),
        (NODES, "u,v,length_m\n1,2\n", r"line 2: 2 fields but the header has 3"),
        ("id,x,y\n1,0,0\n1,5,5\n", "u,v,length_m\n1,1,1\n", r"node id 1 appears twice"),
    ],
)
def test_bad_csv_input(tmp_path: Path, nodes: str, edges: str, pattern: str) -> None:
    """Each malformed CSV raises a one-line NetworkError naming the file, line and fix."""
    spec = _pair(tmp_path, nodes, edges)
    with pytest.raises(NetworkError, match=pattern) as info:
        load_network(str(spec))
    assert "\n" not in str(info.value)


def test_missing_files_and_unknown_spec(tmp_path: Path) -> None:
    """Missing files and unknown specs give their own one-line messages."""
    with pytest.raises(NetworkError, match=r"edges file .*edges.csv not found"):
        load_network(str(tmp_path / "edges.csv"))
    with pytest.raises(NetworkError, match=r"network file .*none.graphml not found"):
        load_network(str(tmp_path / "none.graphml"))
    with pytest.raises(NetworkError, match=r"network file .*empty.osm is empty"):
        load_network(str(_write(tmp_path / "empty.osm", "")))
    with pytest.raises(
        NetworkError,
        match=r"unknown network spec 'manhattan'; use barcelona-eixample, barcelona-city, eixample",
    ):
        load_network("manhattan")
    with pytest.raises(NetworkError, match="place: needs a query"):
        load_network("place:  ")


def test_disconnected_csv_keeps_largest_component(tmp_path: Path) -> None:
    """A disconnected graph loads with a NetworkWarning and only its largest component."""
    spec = _pair(
        tmp_path,
        NODES + "7,500,500\n8,600,500\n",
        "u,v,length_m\n1,2,100\n2,3,100\n7,8,100\n",
    )
    with pytest.warns(NetworkWarning, match="2 connected components; kept the largest"):
        net = load_network(str(spec))
    assert sorted(net.node_ids.tolist()) == [1, 2, 3]


def test_eixample_spec_is_the_builtin() -> None:
    """``eixample`` and ``eixample-synthetic`` give the built-in synthetic network."""
    net = load_network("eixample")
    assert net.name.startswith("eixample")
    assert load_network(" Eixample-Synthetic ") is net
    assert math.isclose(net.summary().mean_degree_in_out, 6.9, abs_tol=0.3)
