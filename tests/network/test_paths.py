"""Tests of shortest paths: distances, times, reconstruction, dense vs on-demand rows."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from fleetwatch import RoadNetwork
from fleetwatch.network import ShortestPaths
from tests.conftest import grid_network


def test_diagonal_beats_the_square(square_with_diagonal: RoadNetwork) -> None:
    """0→2 takes the 150 m diagonal, not the 200 m way round; both directions agree."""
    sp = square_with_diagonal.shortest_paths
    assert sp.dist_m(0, 2) == pytest.approx(150.0)
    assert sp.dist_m(2, 0) == pytest.approx(150.0)
    assert list(sp.path(0, 2)) == [0, 2]
    assert sp.dist_m(1, 3) == pytest.approx(200.0)
    assert sp.time_s(0, 2, 8.0) == pytest.approx(150.0 / 8.0)


def test_path_to_self(square_with_diagonal: RoadNetwork) -> None:
    """A path from a node to itself is just that node, of length 0."""
    sp = square_with_diagonal.shortest_paths
    assert list(sp.path(3, 3)) == [3]
    assert sp.dist_m(3, 3) == 0.0
    assert square_with_diagonal.path_arcs(3, 3).size == 0


def test_grid_paths_are_manhattan(grid3: RoadNetwork) -> None:
    """On a 3×3 grid of 100 m blocks, corner to corner is 400 m along 4 arcs."""
    sp = grid3.shortest_paths
    p = sp.path(0, 8)
    assert p[0] == 0 and p[-1] == 8 and len(p) == 5
    assert grid3.path_length_m(p) == pytest.approx(400.0)
    arcs = grid3.path_arcs(0, 8)
    assert np.all(grid3.arc_tail[arcs] == p[:-1])


def test_on_demand_rows_match_dense() -> None:
    """The per-source cached engine gives the same distances and path lengths as all-pairs."""
    net = grid_network(6, 7, pitch=50.0)
    dense = ShortestPaths(net.length_matrix)
    lazy = ShortestPaths(net.length_matrix, dense_max_nodes=10, cache_bytes=1)
    assert dense.dense and not lazy.dense
    for i in (0, 5, 17, 41):
        np.testing.assert_allclose(lazy.row_m(i), dense.row_m(i))
        j = 41 - i
        assert net.path_length_m(lazy.path(i, j)) == pytest.approx(dense.dist_m(i, j))
    np.testing.assert_allclose(lazy.rows_m([1, 2]), dense.rows_m([1, 2]))
    with pytest.raises(ValueError, match="large networks"):
        _ = lazy.matrix_m


def test_against_networkx_on_irregular_graph() -> None:
    """Distances equal networkx's Dijkstra on a random planar-ish graph."""
    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 1000, size=(40, 2))
    g = nx.random_geometric_graph(40, 0.35, seed=3)
    edges = np.array(list(g.edges()))
    lengths = np.linalg.norm(xy[edges[:, 0]] - xy[edges[:, 1]], axis=1) + 1.0
    net = RoadNetwork.from_edges(np.arange(40), xy, edges[:, 0], edges[:, 1], lengths)
    gx = net.to_networkx()
    ref = nx.single_source_dijkstra_path_length(gx, 0, weight="length")
    row = net.shortest_paths.row_m(0)
    for node, d in ref.items():
        assert row[node] == pytest.approx(d)


def test_paths_module_does_not_import_the_graph_module() -> None:
    """paths.py stands on the sparse matrix alone: no import of fleetwatch.network.graph."""
    import ast
    import inspect

    import fleetwatch.network.paths as paths

    tree = ast.parse(inspect.getsource(paths))
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    imported |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert not any(m and m.startswith("fleetwatch") for m in imported), imported


def test_non_square_matrix_is_refused() -> None:
    """A length matrix that is not square cannot be a graph."""
    from scipy import sparse

    with pytest.raises(ValueError, match="square"):
        ShortestPaths(sparse.csr_matrix((3, 4)))
