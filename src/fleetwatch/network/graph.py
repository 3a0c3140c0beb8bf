"""Road networks: nodes in planar metres, undirected segments, both arc directions.

A :class:`RoadNetwork` is immutable. Nodes are indexed ``0 .. n_nodes-1`` (the
original identifiers are kept in :attr:`RoadNetwork.node_ids`); segments are indexed
``0 .. n_segments-1`` with ``seg_u < seg_v``. Drones fly both ways along a segment
(paper IV-A), so every segment ``s`` gives two arcs: ``2*s`` from ``seg_u`` to
``seg_v`` and ``2*s + 1`` back. ``arc // 2`` is always the arc's segment.

Build networks with :meth:`RoadNetwork.from_edges`, which validates and repairs the
input (see its docstring), or load one with :func:`fleetwatch.load_network`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import sparse
from scipy.sparse import csgraph
from scipy.spatial import ConvexHull, cKDTree

from fleetwatch._errors import NetworkError
from fleetwatch.network._validate import py_scalar as _py
from fleetwatch.network._validate import validate_edges
from fleetwatch.network.paths import ShortestPaths

__all__ = ["NetworkSummary", "RoadNetwork"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True)
class NetworkSummary:
    """Size and shape figures of a network, as printed by ``fleetwatch network info``."""

    name: str
    nodes: int
    segments: int
    total_length_km: float
    area_km2: float
    mean_degree_in_out: float
    components: int
    segment_length_min_m: float
    segment_length_median_m: float
    segment_length_max_m: float

    def as_dict(self) -> dict[str, Any]:
        """Return the summary as a plain, JSON-serialisable dictionary."""
        return dict(self.__dict__)


@dataclass(frozen=True, eq=False)
class RoadNetwork:
    """An undirected road network with planar coordinates in metres.

    Parameters
    ----------
    xy
        ``(n_nodes, 2)`` node coordinates in metres (a projected CRS).
    seg_u, seg_v
        Segment end nodes (internal indices), ``seg_u < seg_v``.
    seg_length_m
        Segment length ω in metres, finite and positive.
    node_ids
        Original node identifiers, one per node.
    seg_attrs
        Optional per-segment attribute arrays (e.g. ``name``, ``street_type``).
    node_attrs
        Optional per-node attribute arrays (e.g. ``lat``, ``lon``).
    name
        Human-readable name of the network (its source).
    crs
        Coordinate reference system of ``xy`` if known (e.g. ``"EPSG:25831"``).

    Notes
    -----
    Use :meth:`from_edges` rather than the constructor: it validates the input.
    """

    xy: FloatArray
    seg_u: IntArray
    seg_v: IntArray
    seg_length_m: FloatArray
    node_ids: npt.NDArray[Any]
    seg_attrs: Mapping[str, npt.NDArray[Any]] = field(default_factory=dict)
    node_attrs: Mapping[str, npt.NDArray[Any]] = field(default_factory=dict)
    name: str = "network"
    crs: str | None = None

    # ------------------------------------------------------------------ building
    @classmethod
    def from_edges(
        cls,
        node_ids: npt.ArrayLike,
        xy: npt.ArrayLike,
        edge_u: npt.ArrayLike,
        edge_v: npt.ArrayLike,
        length_m: npt.ArrayLike,
        *,
        seg_attrs: Mapping[str, npt.ArrayLike] | None = None,
        node_attrs: Mapping[str, npt.ArrayLike] | None = None,
        name: str = "network",
        crs: str | None = None,
        source: str | None = None,
    ) -> RoadNetwork:
        """Validate and build a network from node and edge tables.

        Edges refer to nodes by their original identifiers. Validation:

        - every edge end must name a known node, every length must be finite and
          positive, node coordinates must be finite (else :class:`NetworkError`);
        - self-loops are dropped; duplicate segments (either direction) are collapsed,
          keeping the shortest (a :class:`NetworkWarning` says how many);
        - if the graph is disconnected, only the largest component is kept (warning);
        - a graph with no segment left is an error.

        The checks and repairs are the small functions of
        :mod:`fleetwatch.network._validate`.

        Parameters
        ----------
        node_ids, xy
            Node identifiers and ``(n, 2)`` coordinates in metres.
        edge_u, edge_v, length_m
            Edge end identifiers and lengths in metres.
        seg_attrs, node_attrs
            Optional attribute columns, aligned with the edges / nodes given.
        name, crs
            Name of the network and CRS of the coordinates.
        source
            What to name in error messages (a file path, a spec); defaults to ``name``.

        Returns
        -------
        RoadNetwork
            The validated network.
        """
        v = validate_edges(node_ids, xy, (edge_u, edge_v, length_m), seg_attrs, node_attrs, source or name)
        return cls(
            xy=v.xy,
            seg_u=v.seg_u,
            seg_v=v.seg_v,
            seg_length_m=v.seg_length_m,
            node_ids=v.node_ids,
            seg_attrs=v.seg_attrs,
            node_attrs=v.node_attrs,
            name=name,
            crs=crs,
        )

    @classmethod
    def grid(
        cls,
        rows: int,
        cols: int,
        pitch_m: float = 100.0,
        *,
        origin_xy: tuple[float, float] = (0.0, 0.0),
        name: str | None = None,
    ) -> RoadNetwork:
        """A ``rows × cols`` square grid, handy for small hand-checkable examples.

        Node ``r * cols + c`` sits at ``origin + (c, r) · pitch_m``; every pair of
        horizontal or vertical neighbours is joined by a segment of ``pitch_m``.

        Parameters
        ----------
        rows, cols
            Grid size (at least 1 × 2).
        pitch_m
            Distance between neighbouring crossings (m).
        origin_xy
            Coordinates of node 0 (m).
        name
            Network name (default ``"grid{rows}x{cols}"``).

        Returns
        -------
        RoadNetwork
        """
        ids = np.arange(rows * cols)
        r, c = ids // cols, ids % cols
        xy = np.stack([origin_xy[0] + c * pitch_m, origin_xy[1] + r * pitch_m], axis=1).astype(float)
        right = ids[c + 1 < cols]
        up = ids[r + 1 < rows]
        u = np.concatenate([right, up])
        v = np.concatenate([right + 1, up + cols])
        return cls.from_edges(
            ids, xy, u, v, np.full(u.shape[0], float(pitch_m)), name=name or f"grid{rows}x{cols}"
        )

    # ------------------------------------------------------------------ sizes
    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return int(self.xy.shape[0])

    @property
    def n_segments(self) -> int:
        """Number of undirected road segments."""
        return int(self.seg_u.shape[0])

    @property
    def n_arcs(self) -> int:
        """Number of directed arcs (two per segment)."""
        return 2 * self.n_segments

    @cached_property
    def _index_by_id(self) -> dict[str, int]:
        return {str(v): i for i, v in enumerate(self.node_ids.tolist())}

    def index_of(self, node_id: Any) -> int | None:
        """Internal index of the node with original identifier ``node_id``, ``None`` if absent.

        Identifiers compare as text, so ``"42"`` and ``42`` name the same node (files
        and TOML give identifiers as either).
        """
        return self._index_by_id.get(str(node_id).strip())

    # ------------------------------------------------------------------ arcs
    @cached_property
    def arc_tail(self) -> IntArray:
        """Tail node of every arc (arc ``2s`` is ``u→v``, ``2s+1`` is ``v→u``)."""
        out = np.empty(self.n_arcs, dtype=np.int64)
        out[0::2] = self.seg_u
        out[1::2] = self.seg_v
        return out

    @cached_property
    def arc_head(self) -> IntArray:
        """Head node of every arc."""
        out = np.empty(self.n_arcs, dtype=np.int64)
        out[0::2] = self.seg_v
        out[1::2] = self.seg_u
        return out

    @cached_property
    def arc_length_m(self) -> FloatArray:
        """Length of every arc in metres (that of its segment)."""
        return np.repeat(self.seg_length_m, 2)

    @cached_property
    def arc_segment(self) -> IntArray:
        """Segment of every arc (``arc // 2``)."""
        return np.arange(self.n_arcs, dtype=np.int64) // 2

    @cached_property
    def _out_csr(self) -> sparse.csr_matrix:
        # data holds arc index + 1 so that arc 0 is not an implicit zero.
        m = sparse.csr_matrix(
            (np.arange(1, self.n_arcs + 1, dtype=np.int64), (self.arc_tail, self.arc_head)),
            shape=(self.n_nodes, self.n_nodes),
        )
        m.sort_indices()
        return m

    @cached_property
    def out_arcs(self) -> IntArray:
        """Arc indices grouped by tail node (those of node ``i`` are :meth:`arcs_out_of` ``(i)``)."""
        return np.asarray(self._out_csr.data, dtype=np.int64) - 1

    def arcs_out_of(self, node: int) -> IntArray:
        """Return the arcs leaving ``node``."""
        p = self._out_csr.indptr
        return self.out_arcs[p[node] : p[node + 1]]

    @cached_property
    def _arc_keys(self) -> tuple[IntArray, IntArray]:
        # Sorted (tail * n + head) keys for vectorised arc lookup by binary search.
        keys = self.arc_tail * self.n_nodes + self.arc_head
        order = np.argsort(keys, kind="stable")
        return keys[order], order.astype(np.int64)

    def arc_between(self, i: int, j: int) -> int:
        """Return the arc ``i → j``, or ``-1`` if ``i`` and ``j`` are not adjacent."""
        return int(self.arcs_between([i], [j])[0])

    def arcs_between(self, i: npt.ArrayLike, j: npt.ArrayLike) -> IntArray:
        """Vectorised :meth:`arc_between`: arc index per pair, ``-1`` where not adjacent."""
        ii = np.asarray(i, dtype=np.int64).ravel()
        jj = np.asarray(j, dtype=np.int64).ravel()
        keys, order = self._arc_keys
        if ii.size == 0:
            return np.empty(0, dtype=np.int64)
        valid = (ii >= 0) & (ii < self.n_nodes) & (jj >= 0) & (jj < self.n_nodes)
        q = np.where(valid, ii * self.n_nodes + jj, -1)
        pos = np.clip(np.searchsorted(keys, q), 0, keys.shape[0] - 1)
        found = valid & (keys[pos] == q)
        return np.where(found, order[pos], -1).astype(np.int64)

    def segment_between(self, i: int, j: int) -> int:
        """Return the segment joining ``i`` and ``j``, or ``-1`` if there is none."""
        a = self.arc_between(i, j)
        return a // 2 if a >= 0 else -1

    @cached_property
    def degree(self) -> IntArray:
        """Number of segments at each node."""
        return np.bincount(np.concatenate([self.seg_u, self.seg_v]), minlength=self.n_nodes)

    @cached_property
    def length_matrix(self) -> sparse.csr_matrix:
        """Symmetric sparse matrix of segment lengths (metres)."""
        m = sparse.csr_matrix(
            (self.arc_length_m, (self.arc_tail, self.arc_head)),
            shape=(self.n_nodes, self.n_nodes),
        )
        m.sort_indices()
        return m

    # ------------------------------------------------------------------ geometry
    @cached_property
    def _kdtree(self) -> cKDTree:
        return cKDTree(self.xy)

    def nearest_node(self, x: float, y: float) -> int:
        """Return the node closest (straight line) to the point ``(x, y)`` in metres."""
        _, idx = self._kdtree.query([x, y])
        return int(idx)

    def nearest_nodes(self, points: npt.ArrayLike) -> IntArray:
        """Vectorised :meth:`nearest_node` for an ``(m, 2)`` array of points."""
        _, idx = self._kdtree.query(np.asarray(points, dtype=np.float64).reshape(-1, 2))
        return np.asarray(idx, dtype=np.int64)

    @cached_property
    def segment_midpoints(self) -> FloatArray:
        """``(n_segments, 2)`` midpoints of the straight lines between segment ends."""
        return 0.5 * (self.xy[self.seg_u] + self.xy[self.seg_v])

    def path_length_m(self, path: npt.ArrayLike) -> float:
        """Length in metres of a node path; raises :class:`NetworkError` on a missing arc."""
        p = np.asarray(path, dtype=np.int64)
        if p.shape[0] < 2:
            return 0.0
        arcs = self.arcs_between(p[:-1], p[1:])
        if np.any(arcs < 0):
            k = int(np.flatnonzero(arcs < 0)[0])
            raise NetworkError(f"path uses a missing arc {int(p[k])}->{int(p[k + 1])}")
        return float(self.arc_length_m[arcs].sum())

    # ------------------------------------------------------------------ paths
    @cached_property
    def shortest_paths(self) -> ShortestPaths:
        """Shortest-path engine of this network (all-pairs or cached rows by size)."""
        return ShortestPaths(self.length_matrix)

    def path_arcs(self, i: int, j: int) -> IntArray:
        """Arc sequence of the shortest path from ``i`` to ``j`` (empty when ``i == j``)."""
        p = self.shortest_paths.path(i, j)
        return self.arcs_between(p[:-1], p[1:])

    # ------------------------------------------------------------------ summary
    def summary(self) -> NetworkSummary:
        """Return size and shape figures (area is the convex hull of the nodes)."""
        n_comp, _ = csgraph.connected_components(self.length_matrix, directed=False)
        if self.n_nodes >= 3:
            try:
                area = float(ConvexHull(self.xy).volume) / 1e6
            except Exception:  # collinear points: no 2-D hull
                area = 0.0
        else:
            area = 0.0
        return NetworkSummary(
            name=self.name,
            nodes=self.n_nodes,
            segments=self.n_segments,
            total_length_km=float(self.seg_length_m.sum()) / 1000.0,
            area_km2=area,
            mean_degree_in_out=2.0 * self.n_arcs / self.n_nodes,
            components=int(n_comp),
            segment_length_min_m=float(self.seg_length_m.min()),
            segment_length_median_m=float(np.median(self.seg_length_m)),
            segment_length_max_m=float(self.seg_length_m.max()),
        )

    def to_networkx(self) -> Any:
        """Return an undirected ``networkx.Graph`` (nodes are internal indices)."""
        import networkx as nx

        g = nx.Graph(name=self.name, crs=self.crs)
        for i in range(self.n_nodes):
            attrs = {k: _py(v[i]) for k, v in self.node_attrs.items()}
            g.add_node(
                i,
                x=float(self.xy[i, 0]),
                y=float(self.xy[i, 1]),
                node_id=_py(self.node_ids[i]),
                **attrs,
            )
        for s in range(self.n_segments):
            attrs = {k: _py(v[s]) for k, v in self.seg_attrs.items()}
            g.add_edge(int(self.seg_u[s]), int(self.seg_v[s]), length=float(self.seg_length_m[s]), **attrs)
        return g
