"""Shortest paths over a road network's sparse, symmetric length matrix.

The paper computes all-pairs shortest paths with Floyd–Warshall. We use Dijkstra from
``scipy.sparse.csgraph`` (same distances, far faster on sparse road graphs):

- networks up to ``dense_max_nodes`` nodes (default 3,000 — the ~800-node Eixample
  takes ~0.1 s and 8 MB) keep the full all-pairs distance and predecessor matrices;
- larger networks (a 9,000-node city) compute one source row on demand and keep the
  most recently used rows in a cache bounded by ``cache_bytes`` (default 256 MB).

Segments are undirected, so ``d(i, j) == d(j, i)`` and the row of ``j`` also gives
distances *to* ``j``.

The engine sees only the length matrix (:attr:`RoadNetwork.length_matrix`), so this
module imports nothing of :mod:`fleetwatch.network.graph`; build one with
``ShortestPaths(network.length_matrix)`` or use the network's cached
:attr:`RoadNetwork.shortest_paths`.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import sparse
from scipy.sparse import csgraph

__all__ = ["ShortestPaths"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


class ShortestPaths:
    """Distances (m), times (s) and paths between nodes of one network.

    Parameters
    ----------
    lengths
        ``(n, n)`` sparse matrix of segment lengths in metres (symmetric; an implicit
        zero means "no segment"), e.g. :attr:`RoadNetwork.length_matrix`.
    dense_max_nodes
        Keep all-pairs matrices when the network has at most this many nodes.
    cache_bytes
        Memory bound of the per-source row cache used for larger networks.
    """

    def __init__(
        self,
        lengths: Any,
        *,
        dense_max_nodes: int = 3000,
        cache_bytes: int = 256 * 2**20,
    ) -> None:
        graph = sparse.csr_matrix(lengths)
        if graph.shape[0] != graph.shape[1]:
            raise ValueError(f"the length matrix must be square, not {graph.shape}")
        self._graph = graph
        n = int(graph.shape[0])
        self._n = n
        self.dense = n <= dense_max_nodes
        self._rows: OrderedDict[int, tuple[FloatArray, npt.NDArray[np.int32]]] = OrderedDict()
        self._max_rows = max(16, cache_bytes // max(1, n * 12))
        if self.dense:
            dist, pred = csgraph.shortest_path(
                self._graph, method="D", directed=False, return_predecessors=True
            )
            self._dist: FloatArray | None = np.asarray(dist, dtype=np.float64)
            self._pred: npt.NDArray[np.int32] | None = np.asarray(pred, dtype=np.int32)
        else:
            self._dist = None
            self._pred = None

    @property
    def n_nodes(self) -> int:
        """Number of nodes of the network."""
        return self._n

    def _row(self, source: int) -> tuple[FloatArray, npt.NDArray[np.int32]]:
        if self._dist is not None and self._pred is not None:
            return self._dist[source], self._pred[source]
        hit = self._rows.get(source)
        if hit is not None:
            self._rows.move_to_end(source)
            return hit
        dist, pred = csgraph.dijkstra(self._graph, directed=False, indices=source, return_predecessors=True)
        entry = (np.asarray(dist, dtype=np.float64), np.asarray(pred, dtype=np.int32))
        entry[0].setflags(write=False)
        self._rows[source] = entry
        if len(self._rows) > self._max_rows:
            self._rows.popitem(last=False)
        return entry

    def row_m(self, source: int) -> FloatArray:
        """Distances in metres from ``source`` to every node (read-only)."""
        return self._row(int(source))[0]

    def rows_m(self, sources: npt.ArrayLike) -> FloatArray:
        """``(len(sources), n_nodes)`` distances in metres from several sources."""
        src = np.asarray(sources, dtype=np.int64).ravel()
        if self._dist is not None:
            return self._dist[src]
        return np.vstack([self.row_m(int(s)) for s in src]) if src.size else np.empty((0, self.n_nodes))

    @property
    def matrix_m(self) -> FloatArray:
        """All-pairs distance matrix in metres (dense networks only)."""
        if self._dist is None:
            raise ValueError("all-pairs matrix not kept for large networks; use row_m()")
        return self._dist

    def dist_m(self, i: int, j: int) -> float:
        """Shortest distance in metres from ``i`` to ``j`` (``inf`` if unreachable)."""
        return float(self.row_m(int(i))[int(j)])

    def time_s(self, i: int, j: int, speed_mps: float) -> float:
        """Shortest flight time in seconds from ``i`` to ``j`` at ``speed_mps``."""
        return self.dist_m(i, j) / speed_mps

    def path(self, i: int, j: int) -> IntArray:
        """Node sequence of a shortest path from ``i`` to ``j`` (``[i]`` when equal).

        Raises
        ------
        ValueError
            If ``j`` is unreachable from ``i``.
        """
        i, j = int(i), int(j)
        if i == j:
            return np.array([i], dtype=np.int64)
        pred = self._row(i)[1]
        if pred[j] < 0:
            raise ValueError(f"node {j} is unreachable from node {i}")
        out = [j]
        cur = j
        while cur != i:
            cur = int(pred[cur])
            out.append(cur)
        return np.array(out[::-1], dtype=np.int64)
