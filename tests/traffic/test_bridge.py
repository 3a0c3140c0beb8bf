"""The network bridge: segments ↔ SUMO edges, and lanes and speeds by street class."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fleetwatch.network import RoadNetwork
from fleetwatch.traffic.bridge import SumoNetwork, arc_edge_id
from fleetwatch.traffic.streets import DEFAULT_PROFILE, STREET_PROFILES, street_profiles


def _with_classes(classes: list[str]) -> RoadNetwork:
    net = RoadNetwork.grid(1, len(classes) + 1)
    return RoadNetwork.from_edges(
        net.node_ids, net.xy, net.seg_u, net.seg_v, net.seg_length_m, seg_attrs={"street_type": classes}
    )


def test_street_profiles_follow_the_table_and_default() -> None:
    """Avenues get 3 lanes at 50 km/h, streets 2, an unknown class the default profile."""
    net = _with_classes(["Avinguda", "Carrer", "Somewhere"])
    lanes, speed = street_profiles(net)
    assert lanes.tolist() == [3, 2, DEFAULT_PROFILE.lanes]
    assert speed == pytest.approx([50 / 3.6, 50 / 3.6, DEFAULT_PROFILE.speed_mps])
    assert STREET_PROFILES["gran via"].lanes > STREET_PROFILES["carrer"].lanes


def test_network_without_classes_gets_the_default() -> None:
    """A grid has no street class: every segment gets the default profile."""
    lanes, speed = street_profiles(RoadNetwork.grid(2, 2))
    assert set(lanes.tolist()) == {DEFAULT_PROFILE.lanes}
    assert np.allclose(speed, DEFAULT_PROFILE.speed_mps)


def test_arc_edge_ids_name_segment_and_direction() -> None:
    """Arc 2s is ``s{s}f`` (seg_u → seg_v), arc 2s+1 is ``s{s}b``."""
    assert [arc_edge_id(a) for a in range(4)] == ["s0f", "s0b", "s1f", "s1b"]


def _round_trip(net: RoadNetwork, folder: Path) -> SumoNetwork:
    from fleetwatch.traffic.bridge import sumo_network

    sn = sumo_network(net, folder)
    assert len(sn.edge_ids) == 2 * net.n_segments
    for s in range(net.n_segments):
        fwd, back = sn.edges_of_segment(s)
        assert len(fwd) == 1 and len(back) == 1
        assert sn.arc_of_edge(fwd[0]) == 2 * s and sn.arc_of_edge(back[0]) == 2 * s + 1
        assert sn.segment_of_edge(fwd[0]) == s == sn.segment_of_edge(back[0])
    # The SUMO edges keep the official lengths and join the right nodes.
    assert np.allclose(sn.arc_length_m, net.arc_length_m, atol=0.01)
    text = sn.net_file.read_text(encoding="utf-8")
    assert f'id="s0f" from="n{net.seg_u[0]}" to="n{net.seg_v[0]}"' in text
    return sn


@pytest.mark.usefixtures("need_sumo")
def test_round_trip_on_a_grid(tmp_path: Path) -> None:
    """Every segment of a 3 × 4 grid maps to its two SUMO edges and back."""
    _round_trip(RoadNetwork.grid(3, 4, 120.0), tmp_path)


@pytest.mark.usefixtures("need_sumo")
def test_round_trip_on_the_real_eixample(tmp_path: Path, eixample_edges: Path) -> None:
    """Every segment of the real Eixample graph maps to SUMO edges and back, with lanes by class."""
    from fleetwatch.network import load_network

    net = load_network(str(eixample_edges))
    sn = _round_trip(net, tmp_path)
    lanes, _ = street_profiles(net)
    assert np.array_equal(sn.edge_lanes[0::2], lanes)


@pytest.mark.usefixtures("need_sumo")
def test_osm_network_maps_by_geometry(tmp_path: Path) -> None:
    """netconvert --osm-files on the tiny OSM grid: edges chained through simplified nodes map to arcs."""
    pytest.importorskip("osmnx")
    from fleetwatch.network import load_network
    from fleetwatch.traffic.bridge import sumo_network_from_osm

    osm = Path(__file__).resolve().parents[1] / "data" / "tiny.osm"
    net = load_network(str(osm))
    sn = sumo_network_from_osm(osm, net, tmp_path)
    mapped = np.unique(sn.edge_arc[sn.edge_arc >= 0])
    assert mapped.size >= 0.8 * net.n_arcs
    # A chained arc is as long as its segment, less what SUMO keeps for the junctions.
    ratio = sn.arc_length_m[mapped] / net.arc_length_m[mapped]
    assert np.all((ratio > 0.7) & (ratio <= 1.01))
    for k in np.flatnonzero(sn.edge_arc >= 0):
        assert sn.segment_of_edge(sn.edge_ids[k]) == sn.edge_arc[k] // 2
