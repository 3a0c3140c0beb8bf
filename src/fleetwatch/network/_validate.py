"""Checks and repairs behind :meth:`RoadNetwork.from_edges` (internal).

Each step is one small function; :func:`validate_edges` chains them and returns the
arrays of the validated network. Problems the user must fix raise a one-line
:class:`NetworkError`; repairs that are safe to make (self-loops, duplicate segments,
disconnected pieces) are made and reported in one :class:`NetworkWarning`.

This module imports nothing of :mod:`fleetwatch.network.graph`, so the graph module
can use it without an import circle; :func:`invariant_violations` states, for tests,
what every validated network satisfies.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
from scipy import sparse
from scipy.sparse import csgraph

from fleetwatch._errors import NetworkError, NetworkWarning

if TYPE_CHECKING:
    from fleetwatch.network.graph import RoadNetwork

__all__ = ["Validated", "invariant_violations", "py_scalar", "validate_edges"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
Attrs = dict[str, npt.NDArray[Any]]


@dataclass(frozen=True)
class Validated:
    """The arrays of a validated network, ready for the :class:`RoadNetwork` constructor."""

    xy: FloatArray
    seg_u: IntArray
    seg_v: IntArray
    seg_length_m: FloatArray
    node_ids: npt.NDArray[Any]
    seg_attrs: Attrs
    node_attrs: Attrs


@dataclass(frozen=True)
class _Segments:
    """Segments as node indices ``a < b`` with their lengths and attribute columns."""

    a: IntArray
    b: IntArray
    length: FloatArray
    attrs: Attrs

    def take(self, mask: npt.NDArray[Any]) -> _Segments:
        return _Segments(
            self.a[mask], self.b[mask], self.length[mask], {k: v[mask] for k, v in self.attrs.items()}
        )


def py_scalar(value: Any) -> Any:
    """Numpy scalar → plain Python value (for messages, networkx and JSON)."""
    return value.item() if isinstance(value, np.generic) else value


def validate_edges(
    node_ids: npt.ArrayLike,
    xy: npt.ArrayLike,
    edges: tuple[npt.ArrayLike, npt.ArrayLike, npt.ArrayLike],
    seg_attrs: Mapping[str, npt.ArrayLike] | None,
    node_attrs: Mapping[str, npt.ArrayLike] | None,
    where: str,
) -> Validated:
    """Validate and repair node and edge tables (see :meth:`RoadNetwork.from_edges`).

    Parameters
    ----------
    node_ids, xy
        Node identifiers and ``(n, 2)`` coordinates in metres.
    edges
        ``(edge_u, edge_v, length_m)``: edge ends (node identifiers) and lengths (m).
    seg_attrs, node_attrs
        Attribute columns aligned with the edges / nodes given.
    where
        What to name in messages (a file, a spec).

    Returns
    -------
    Validated
        The arrays of the network (largest component, canonical segment order).
    """
    ids, coords = _check_nodes(node_ids, xy, where)
    eu, ev, lengths = _edge_columns(edges, where)
    iu, iv = _edge_indices(ids, eu, ev, where)
    _check_lengths(eu, ev, lengths, where)
    attrs = _edge_attrs(seg_attrs, eu.shape[0], where)
    segs, n_loops = _drop_self_loops(iu, iv, lengths, attrs, where)
    segs, n_dups = _collapse_duplicates(segs)
    repairs = []
    if n_loops:
        repairs.append(f"dropped {n_loops} self-loop(s)")
    if n_dups:
        repairs.append(f"collapsed {n_dups} duplicate segment(s) (kept the shortest)")
    keep_nodes, component_note = _largest_component(segs, ids.shape[0])
    if component_note:
        repairs.append(component_note)
    if repairs:
        # stacklevel 3: the caller of from_edges (validate_edges ← from_edges ← caller).
        warnings.warn(f"{where}: " + "; ".join(repairs), NetworkWarning, stacklevel=3)
    return _renumber(ids, coords, segs, keep_nodes, node_attrs)


def _check_nodes(
    node_ids: npt.ArrayLike, xy: npt.ArrayLike, where: str
) -> tuple[npt.NDArray[Any], FloatArray]:
    ids = np.asarray(node_ids)
    coords = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    if ids.ndim != 1 or ids.shape[0] != coords.shape[0]:
        raise NetworkError(f"{where}: {ids.shape[0]} node ids but {coords.shape[0]} coordinates")
    if ids.shape[0] == 0:
        raise NetworkError(f"{where}: the network has no nodes; give a file with at least one edge")
    finite = np.all(np.isfinite(coords), axis=1)
    if not np.all(finite):
        bad = ids[~finite][0]
        raise NetworkError(f"{where}: node {py_scalar(bad)!r} has a non-finite coordinate; fix its x/y")
    uniq, first = np.unique(ids, return_index=True)
    if uniq.shape[0] != ids.shape[0]:
        dup = ids[np.setdiff1d(np.arange(ids.shape[0]), first)][0]
        raise NetworkError(f"{where}: node id {py_scalar(dup)!r} appears twice; node ids must be unique")
    return ids, coords


def _edge_columns(
    edges: tuple[npt.ArrayLike, npt.ArrayLike, npt.ArrayLike], where: str
) -> tuple[npt.NDArray[Any], npt.NDArray[Any], FloatArray]:
    eu, ev = np.asarray(edges[0]), np.asarray(edges[1])
    lengths = np.asarray(edges[2], dtype=np.float64)
    if not (eu.shape == ev.shape == lengths.shape) or eu.ndim != 1:
        raise NetworkError(f"{where}: edge columns have different lengths")
    if eu.shape[0] == 0:
        raise NetworkError(f"{where}: the network has no edges; give a file with at least one edge")
    return eu, ev, lengths


def _edge_indices(
    ids: npt.NDArray[Any], eu: npt.NDArray[Any], ev: npt.NDArray[Any], where: str
) -> tuple[IntArray, IntArray]:
    """Node indices of the edge ends; an unknown identifier is an error."""
    order = np.argsort(ids, kind="stable")
    sorted_ids = ids[order]
    iu = _lookup(sorted_ids, order, eu)
    iv = _lookup(sorted_ids, order, ev)
    for arr, ends in ((iu, eu), (iv, ev)):
        if np.any(arr < 0):
            bad = ends[arr < 0][0]
            raise NetworkError(
                f"{where}: an edge names unknown node {py_scalar(bad)!r}; add it to the nodes table "
                "or remove the edge"
            )
    return iu, iv


def _lookup(sorted_ids: npt.NDArray[Any], order: IntArray, query: npt.NDArray[Any]) -> IntArray:
    """Indices of ``query`` identifiers in the node table, ``-1`` where absent."""
    try:
        pos = np.searchsorted(sorted_ids, query)
    except TypeError:  # mixed types (e.g. str ids vs int edges): compare as strings
        return _lookup(sorted_ids.astype(str), order, query.astype(str))
    pos = np.clip(pos, 0, sorted_ids.shape[0] - 1)
    found = sorted_ids[pos] == query
    return np.where(found, order[pos], -1).astype(np.int64)


def _check_lengths(eu: npt.NDArray[Any], ev: npt.NDArray[Any], lengths: FloatArray, where: str) -> None:
    bad = ~np.isfinite(lengths) | (lengths <= 0)
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise NetworkError(
            f"{where}: edge {py_scalar(eu[k])!r}-{py_scalar(ev[k])!r} has length {float(lengths[k])!r}; "
            "lengths must be finite and positive (metres)"
        )


def _edge_attrs(seg_attrs: Mapping[str, npt.ArrayLike] | None, n_edges: int, where: str) -> Attrs:
    attrs = {k: np.asarray(v) for k, v in (seg_attrs or {}).items()}
    for key, v in attrs.items():
        if v.ndim != 1 or v.shape[0] != n_edges:
            raise NetworkError(f"{where}: edge attribute {key!r} has the wrong length")
    return attrs


def _drop_self_loops(
    iu: IntArray, iv: IntArray, lengths: FloatArray, attrs: Attrs, where: str
) -> tuple[_Segments, int]:
    keep = iu != iv
    if not keep.any():
        raise NetworkError(
            f"{where}: every edge is a self-loop, so there is no road to fly; "
            "check the edge table's u/v columns"
        )
    segs = _Segments(np.minimum(iu, iv), np.maximum(iu, iv), lengths, attrs).take(keep)
    return segs, int((~keep).sum())


def _collapse_duplicates(segs: _Segments) -> tuple[_Segments, int]:
    """Keep the shortest segment of every node pair (sort by pair, then length)."""
    order = np.lexsort((segs.length, segs.b, segs.a))
    segs = segs.take(order)
    first = np.ones(segs.a.shape[0], dtype=bool)
    first[1:] = (segs.a[1:] != segs.a[:-1]) | (segs.b[1:] != segs.b[:-1])
    return segs.take(first), int((~first).sum())


def _largest_component(segs: _Segments, n: int) -> tuple[npt.NDArray[np.bool_], str]:
    """Nodes of the largest connected component (isolated nodes dropped) and a repair note."""
    adj = sparse.coo_matrix((np.ones(segs.a.shape[0]), (segs.a, segs.b)), shape=(n, n)).tocsr()
    n_comp, labels = csgraph.connected_components(adj, directed=False)
    used = np.zeros(n, dtype=bool)
    used[segs.a] = True
    used[segs.b] = True
    if n_comp == 1:
        return used, ""
    sizes = np.bincount(labels[segs.a], minlength=n_comp)
    keep = (labels == int(np.argmax(sizes))) & used
    n_real = int(np.unique(labels[used]).shape[0])
    if n_real == 1:  # only isolated nodes were dropped
        return keep, ""
    note = (
        f"the graph has {n_real} connected components; kept the largest "
        f"({int(keep.sum())} of {int(used.sum())} nodes)"
    )
    return keep, note


def _renumber(
    ids: npt.NDArray[Any],
    coords: FloatArray,
    segs: _Segments,
    keep_nodes: npt.NDArray[np.bool_],
    node_attrs: Mapping[str, npt.ArrayLike] | None,
) -> Validated:
    """Number the kept nodes 0..n-1 and order segments by ``(u, v)``."""
    new_index = np.full(ids.shape[0], -1, dtype=np.int64)
    new_index[keep_nodes] = np.arange(int(keep_nodes.sum()))
    segs = segs.take(keep_nodes[segs.a])
    su, sv = new_index[segs.a], new_index[segs.b]
    order = np.lexsort((sv, su))
    nattrs = {k: np.asarray(v)[keep_nodes] for k, v in (node_attrs or {}).items()}
    return Validated(
        xy=coords[keep_nodes].copy(),
        seg_u=su[order].astype(np.int64),
        seg_v=sv[order].astype(np.int64),
        seg_length_m=segs.length[order].astype(np.float64),
        node_ids=ids[keep_nodes],
        seg_attrs={k: v[order] for k, v in segs.attrs.items()},
        node_attrs=nattrs,
    )


def invariant_violations(network: RoadNetwork) -> list[str]:
    """What a network built by :meth:`RoadNetwork.from_edges` breaks of its promises.

    Empty for every validated network: at least one segment, finite coordinates,
    unique node ids, ``0 <= seg_u < seg_v < n_nodes``, finite positive lengths, no
    duplicate segment, one connected component without isolated nodes, attribute
    columns aligned with nodes / segments.

    Parameters
    ----------
    network
        The network to check.

    Returns
    -------
    list of str
        One line per broken promise.
    """
    out: list[str] = []
    n, m = network.n_nodes, network.n_segments
    if m == 0:
        return ["no segment"]
    if network.xy.shape != (n, 2) or not np.all(np.isfinite(network.xy)):
        out.append("coordinates not an (n, 2) array of finite numbers")
    if network.node_ids.shape != (n,) or np.unique(network.node_ids).shape[0] != n:
        out.append("node ids not unique or not one per node")
    u, v = network.seg_u, network.seg_v
    if not (np.all(u >= 0) and np.all(u < v) and np.all(v < n)):
        out.append("segment ends not 0 <= u < v < n_nodes")
    lengths = network.seg_length_m
    if lengths.shape != (m,) or not np.all(np.isfinite(lengths)) or np.any(lengths <= 0):
        out.append("segment lengths not finite and positive")
    if np.unique(u * n + v).shape[0] != m:
        out.append("duplicate segments")
    if np.any(np.bincount(np.concatenate([u, v]), minlength=n) == 0):
        out.append("isolated nodes")
    if csgraph.connected_components(network.length_matrix, directed=False)[0] != 1:
        out.append("more than one connected component")
    for kind, attrs, size in (("node", network.node_attrs, n), ("segment", network.seg_attrs, m)):
        out.extend(f"{kind} attribute {k!r} misaligned" for k, a in attrs.items() if a.shape[0] != size)
    return out
