"""GraphML files and networkx graphs (osmnx or plain) → :class:`RoadNetwork` (internal)."""

from __future__ import annotations

import ast
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from fleetwatch._errors import NetworkError, NetworkWarning
from fleetwatch.network._common import (
    crs_text,
    first_line,
    infer_column,
    is_geographic,
    parse_ids,
    project_lonlat,
)
from fleetwatch.network.graph import RoadNetwork

__all__ = ["load_graphml", "network_from_networkx"]

# Edge attributes of osmnx graphs that are bookkeeping or geometry, not road properties.
_DROP_EDGE_ATTRS = frozenset({"geometry", "osmid", "reversed", "oneway", "length", "key", "id", "from", "to"})
_DROP_NODE_ATTRS = frozenset({"x", "y", "osmid", "street_count", "id", "node_id"})


def _scalar(value: Any) -> Any:
    """osmnx stores merged tags as lists (or their string form): keep one element.

    osmnx builds those lists from sets, so their order varies between runs; the
    smallest element (as a string) is kept so that loading is deterministic.
    """
    if isinstance(value, str) and value.startswith("[") and value.endswith("]"):
        try:
            value = ast.literal_eval(value)
        except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
            # Not a literal list after all (or a pathological one): keep the text.
            return value
    if isinstance(value, list | tuple):
        return min((str(v) for v in value), default="")
    return value


def load_graphml(path: Path) -> RoadNetwork:
    import networkx as nx

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            g = nx.read_graphml(path)
    except Exception as exc:  # ElementTree ParseError, NetworkXError, KeyError …
        raise NetworkError(
            f"{path} is not a readable GraphML file ({first_line(exc)}); fix or re-export it"
        ) from None
    # networkx warns about odd but readable files (a key without a type); say which file,
    # on one line, as a fleetwatch warning.
    for w in caught:
        warnings.warn(f"{path}: {first_line(Exception(w.message))}", NetworkWarning, stacklevel=3)
    name = str(g.graph.get("name") or path.name.removesuffix(".graphml"))
    return network_from_networkx(g, name=name, source=str(path))


def network_from_networkx(graph: Any, *, name: str = "network", source: str | None = None) -> RoadNetwork:
    """Convert a networkx graph (osmnx or plain) with node ``x``/``y`` to a network.

    Directed and multi-graphs are made undirected: all edges between two nodes, in
    either direction, are collapsed into one segment with the shortest length (and
    that edge's attributes). A geographic ``graph.graph['crs']`` is projected to the
    local UTM zone; no ``crs`` means ``x``/``y`` are metres. Edges without ``length``
    get the straight-line distance between their ends.

    Parameters
    ----------
    graph
        A ``networkx`` graph of any kind.
    name
        Name of the network.
    source
        What to name in error messages (default ``name``).

    Returns
    -------
    RoadNetwork
        The validated network.
    """
    where = source or name
    nodes = list(graph.nodes(data=True))
    if not nodes:
        raise NetworkError(f"{where}: the graph has no nodes; give a graph with at least one edge")
    xs = np.empty(len(nodes))
    ys = np.empty(len(nodes))
    for k, (nid, data) in enumerate(nodes):
        try:
            xs[k] = float(data["x"])
            ys[k] = float(data["y"])
        except KeyError:
            raise NetworkError(
                f"{where}: node {nid!r} has no x/y attribute; every node needs x and y coordinates"
            ) from None
        except (TypeError, ValueError, OverflowError):
            raise NetworkError(f"{where}: node {nid!r} has a non-numeric x/y; fix its coordinates") from None
    crs = crs_text(graph.graph.get("crs"))
    node_attr_names = _common_keys((d for _, d in nodes), _DROP_NODE_ATTRS)
    node_attrs = {k: infer_column([_scalar(d[k]) for _, d in nodes]) for k in sorted(node_attr_names)}
    xy = np.column_stack([xs, ys])
    if crs is not None and is_geographic(crs, where):
        xy, crs = project_lonlat(xs, ys, f"{where} (crs {crs})")
        node_attrs.setdefault("lat", ys.copy())
        node_attrs.setdefault("lon", xs.copy())
    ids = parse_ids([str(n) for n, _ in nodes])
    index = {n: k for k, (n, _) in enumerate(nodes)}

    edges = list(graph.edges(data=True))
    if not edges:
        raise NetworkError(f"{where}: the graph has no edges; give a graph with at least one edge")
    eu = np.array([index[u] for u, _, _ in edges], dtype=np.int64)
    ev = np.array([index[v] for _, v, _ in edges], dtype=np.int64)
    lengths = np.empty(len(edges))
    for k, (u, v, data) in enumerate(edges):
        raw = data.get("length")
        if raw is None or raw == "":
            # No stored length: straight line between the (projected) ends.
            lengths[k] = float(np.hypot(*(xy[index[u]] - xy[index[v]])))
            continue
        try:
            lengths[k] = float(_scalar(raw))
        except (TypeError, ValueError, OverflowError):
            raise NetworkError(
                f"{where}: edge {u!r}-{v!r} has length {raw!r}, not a number; fix it (metres)"
            ) from None
    edge_keys: set[str] = set()
    for _, _, d in edges:
        edge_keys.update(k for k in d if k not in _DROP_EDGE_ATTRS)
    seg_attrs = {k: infer_column([_scalar(d.get(k, "")) for _, _, d in edges]) for k in sorted(edge_keys)}
    if graph.is_directed() or graph.is_multigraph():
        # Both directions of a street (and osmnx's parallel edges) are one segment to a
        # drone: collapse them here, silently, so from_edges warns only on real repairs.
        keep = _shortest_per_pair(eu, ev, lengths)
        eu, ev, lengths = eu[keep], ev[keep], lengths[keep]
        seg_attrs = {k: v[keep] for k, v in seg_attrs.items()}
    return RoadNetwork.from_edges(
        ids,
        xy,
        ids[eu],
        ids[ev],
        lengths,
        seg_attrs=seg_attrs,
        node_attrs=node_attrs,
        name=name,
        crs=crs,
        source=where,
    )


def _common_keys(dicts: Iterable[Mapping[str, Any]], drop: frozenset[str]) -> set[str]:
    common: set[str] | None = None
    for d in dicts:
        keys = {k for k in d if k not in drop}
        common = keys if common is None else common & keys
    return common or set()


def _shortest_per_pair(
    eu: npt.NDArray[np.int64], ev: npt.NDArray[np.int64], lengths: npt.NDArray[np.float64]
) -> npt.NDArray[np.int64]:
    """Indices of the shortest edge of every unordered node pair (self-loops kept)."""
    a, b = np.minimum(eu, ev), np.maximum(eu, ev)
    order = np.lexsort((lengths, b, a))
    first = np.ones(order.shape[0], dtype=bool)
    first[1:] = (a[order][1:] != a[order][:-1]) | (b[order][1:] != b[order][:-1])
    return np.sort(order[first])
