"""Tests of RoadNetwork: building, validation and repair, arcs, geometry, summary."""

from __future__ import annotations

import numpy as np
import pytest

from fleetwatch import NetworkError, NetworkWarning, RoadNetwork


def test_arcs_come_in_pairs_per_segment(square_with_diagonal: RoadNetwork) -> None:
    """Every segment s gives arc 2s (u→v) and arc 2s+1 (v→u), both mapping back to s."""
    net = square_with_diagonal
    assert net.n_segments == 5
    assert net.n_arcs == 10
    s = np.arange(net.n_segments)
    assert np.array_equal(net.arc_tail[2 * s], net.seg_u)
    assert np.array_equal(net.arc_head[2 * s], net.seg_v)
    assert np.array_equal(net.arc_tail[2 * s + 1], net.seg_v)
    assert np.array_equal(net.arc_segment, np.arange(net.n_arcs) // 2)
    for a in range(net.n_arcs):
        assert net.arc_between(int(net.arc_tail[a]), int(net.arc_head[a])) == a


def test_node_ids_are_kept_and_segments_use_indices(square_with_diagonal: RoadNetwork) -> None:
    """Original ids survive in node_ids; segments refer to internal indices with u < v."""
    net = square_with_diagonal
    assert list(net.node_ids) == [10, 11, 12, 13]
    assert np.all(net.seg_u < net.seg_v)
    assert net.segment_between(0, 2) >= 0
    assert net.segment_between(1, 3) == -1
    assert net.arc_between(1, 3) == -1


def test_out_arcs_csr_lists_each_nodes_arcs(grid3: RoadNetwork) -> None:
    """The CSR out-arc structure lists exactly the arcs whose tail is the node."""
    net = grid3
    for i in range(net.n_nodes):
        arcs = net.arcs_out_of(i)
        assert np.all(net.arc_tail[arcs] == i)
        assert arcs.shape[0] == net.degree[i]
    assert net.degree[4] == 4  # the centre of a 3×3 grid


def test_nearest_node(grid3: RoadNetwork) -> None:
    """The nearest node to a point is the grid node closest to it."""
    assert grid3.nearest_node(190.0, 110.0) == 5
    assert list(grid3.nearest_nodes([[0, 0], [210, 210]])) == [0, 8]


def test_duplicates_collapse_to_the_shortest_with_a_warning() -> None:
    """A segment given twice (either direction) is collapsed, keeping the shorter length."""
    with pytest.warns(NetworkWarning, match="collapsed 1 duplicate"):
        net = RoadNetwork.from_edges(
            [0, 1, 2], [[0, 0], [1, 0], [2, 0]], [0, 1, 1], [1, 0, 2], [5.0, 3.0, 4.0]
        )
    assert net.n_segments == 2
    assert net.seg_length_m[net.segment_between(0, 1)] == 3.0


def test_self_loops_dropped_with_warning() -> None:
    """Self-loops are dropped (with a warning) and the rest is kept."""
    with pytest.warns(NetworkWarning, match="self-loop"):
        net = RoadNetwork.from_edges([0, 1], [[0, 0], [1, 0]], [0, 0], [0, 1], [2.0, 1.0])
    assert net.n_segments == 1


def test_self_loop_only_graph_is_an_error() -> None:
    """A graph of self-loops only has no road: a NetworkError that says so."""
    with pytest.raises(NetworkError, match="self-loop"):
        RoadNetwork.from_edges([0, 1], [[0, 0], [1, 0]], [0, 1], [0, 1], [2.0, 1.0])


def test_disconnected_graph_keeps_largest_component() -> None:
    """With two components, the larger is kept and a warning names the counts."""
    with pytest.warns(NetworkWarning, match="2 connected components"):
        net = RoadNetwork.from_edges(
            list("abcde"),
            [[0, 0], [1, 0], [2, 0], [9, 9], [9, 8]],
            list("abd"),
            list("bce"),
            [1.0, 1.0, 1.0],
        )
    assert list(net.node_ids) == ["a", "b", "c"]
    assert net.summary().components == 1


@pytest.mark.parametrize("length", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_lengths_are_errors(length: float) -> None:
    """Zero, negative and non-finite lengths are rejected with a message naming the edge."""
    with pytest.raises(NetworkError, match="finite and positive"):
        RoadNetwork.from_edges([0, 1], [[0, 0], [1, 0]], [0], [1], [length])


def test_unknown_node_is_an_error() -> None:
    """An edge naming a node that is not in the node table is an error naming the node."""
    with pytest.raises(NetworkError, match="unknown node 7"):
        RoadNetwork.from_edges([0, 1], [[0, 0], [1, 0]], [0], [7], [1.0])


def test_duplicate_node_ids_are_an_error() -> None:
    """Two nodes with the same id are rejected."""
    with pytest.raises(NetworkError, match="appears twice"):
        RoadNetwork.from_edges([0, 0], [[0, 0], [1, 0]], [0], [0], [1.0])


def test_summary_of_a_square(square_with_diagonal: RoadNetwork) -> None:
    """Summary figures of the 100 m square with a diagonal, checked by hand."""
    s = square_with_diagonal.summary()
    assert s.nodes == 4 and s.segments == 5
    assert s.total_length_km == pytest.approx(0.55)
    assert s.area_km2 == pytest.approx(0.01)
    assert s.mean_degree_in_out == pytest.approx(4 * 5 / 4)
    assert s.components == 1


def test_path_length(square_with_diagonal: RoadNetwork) -> None:
    """Path length sums arc lengths; a missing arc is an error."""
    net = square_with_diagonal
    assert net.path_length_m([0, 1, 2]) == pytest.approx(200.0)
    with pytest.raises(NetworkError, match="missing arc"):
        net.path_length_m([1, 3])


def test_to_networkx_preserves_structure(grid3: RoadNetwork) -> None:
    """The networkx export has the same nodes, edges and lengths."""
    g = grid3.to_networkx()
    assert g.number_of_nodes() == 9 and g.number_of_edges() == 12
    assert all(d["length"] == 100.0 for _, _, d in g.edges(data=True))


def test_grid_builder_counts_and_positions() -> None:
    """A 3 × 4 grid has 12 nodes and 3·3 + 2·4 = 17 segments of the pitch; node r*cols+c
    sits at (c, r) · pitch from the origin."""
    net = RoadNetwork.grid(3, 4, 50.0, origin_xy=(10.0, 20.0))
    assert (net.n_nodes, net.n_segments) == (12, 17)
    assert np.all(net.seg_length_m == 50.0)
    assert tuple(net.xy[6]) == (10.0 + 2 * 50.0, 20.0 + 1 * 50.0)
    assert net.segment_between(5, 6) >= 0 and net.segment_between(5, 9) >= 0
    assert net.segment_between(3, 4) == -1  # end of row 0 to start of row 1


def test_index_of_maps_original_ids(square_with_diagonal: RoadNetwork) -> None:
    """index_of maps an original node id (int or its text) to the internal index, else None."""
    net = square_with_diagonal
    for i, nid in enumerate(net.node_ids.tolist()):
        assert net.index_of(nid) == i
        assert net.index_of(f" {nid} ") == i
    assert net.index_of(99) is None
    assert net.index_of("x") is None


def test_invariant_checker_sees_broken_networks(grid3: RoadNetwork) -> None:
    """invariant_violations is empty for a validated network and names each broken promise."""
    from dataclasses import replace

    import numpy as np

    from fleetwatch.network._validate import invariant_violations

    assert invariant_violations(grid3) == []
    bad_length = replace(grid3, seg_length_m=np.where(np.arange(grid3.n_segments) == 0, -1.0, 100.0))
    assert invariant_violations(bad_length) == ["segment lengths not finite and positive"]
    swapped = replace(grid3, seg_u=grid3.seg_v.copy(), seg_v=grid3.seg_u.copy())
    assert "segment ends not 0 <= u < v < n_nodes" in invariant_violations(swapped)
    dup = replace(
        grid3,
        seg_u=np.append(grid3.seg_u, grid3.seg_u[0]),
        seg_v=np.append(grid3.seg_v, grid3.seg_v[0]),
        seg_length_m=np.append(grid3.seg_length_m, 50.0),
    )
    assert "duplicate segments" in invariant_violations(dup)
    cut = replace(grid3, seg_u=grid3.seg_u[:1], seg_v=grid3.seg_v[:1], seg_length_m=grid3.seg_length_m[:1])
    assert {"isolated nodes", "more than one connected component"} <= set(invariant_violations(cut))
