"""Road-network sources: one spec string → a validated :class:`RoadNetwork`.

:func:`load_network` understands

- ``eixample`` — the built-in *synthetic* Eixample (:func:`fleetwatch.eixample_network`);
- a ``nodes.csv`` + ``edges.csv`` pair (or ``X_nodes.csv`` + ``X_edges.csv``), given as
  either file or as the folder holding exactly one such pair;
- a GraphML file (``.graphml``; as written by osmnx ``save_graphml`` or networkx
  ``write_graphml``);
- an OpenStreetMap XML file (``.osm`` / ``.osm.xml``; needs the ``osm`` extra);
- ``place:QUERY`` — downloaded with osmnx and cached on disk (needs the ``osm`` extra).

Every source ends in :meth:`RoadNetwork.from_edges`, which validates and repairs the
graph. The readers here add the file-level checks (missing or empty file, missing
column, a value that is not a number) with one-line messages that name the file, the
line or column and the fix. ``docs/networks.md`` documents the formats.

osmnx and pyproj are imported lazily and only by the sources that need them, so the
base install reads the built-in network, CSV pairs and projected GraphML files.
"""

from __future__ import annotations

import ast
import csv
import hashlib
import math
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from fleetwatch._errors import MissingExtraError, NetworkError
from fleetwatch.network import RoadNetwork

__all__ = [
    "DEFAULT_SPEC",
    "load_network",
    "network_from_networkx",
    "place_cache_path",
    "save_network_csv",
    "save_network_graphml",
]

DEFAULT_SPEC = "eixample"
"""The network used when none is given."""

_FILE_HINT = (
    "use --network path/to/edges.csv (a nodes/edges CSV pair), a .graphml file, a .osm file or eixample"
)
_UNKNOWN_SPEC = (
    "unknown network spec {spec!r}; use eixample, a nodes/edges CSV pair or folder, "
    "a .graphml or .osm file, or place:QUERY"
)
# Edge attributes of osmnx graphs that are bookkeeping or geometry, not road properties.
_DROP_EDGE_ATTRS = frozenset({"geometry", "osmid", "reversed", "oneway", "length", "key", "id", "from", "to"})
_DROP_NODE_ATTRS = frozenset({"x", "y", "osmid", "street_count", "id", "node_id"})


# ====================================================================== dispatch
def load_network(spec: str = DEFAULT_SPEC, *, cache_dir: Path | None = None) -> RoadNetwork:
    """Load a road network from a spec string.

    Parameters
    ----------
    spec
        ``eixample`` (default); a ``nodes.csv``/``edges.csv`` pair given as either file
        or as its folder; a ``.graphml`` file; a ``.osm``/``.osm.xml`` file; or
        ``place:QUERY`` (e.g. ``place:Eixample, Barcelona, Spain``).
    cache_dir
        Where ``place:`` downloads are cached as GraphML. Default: ``$FLEETWATCH_CACHE``
        if set, else ``~/.cache/fleetwatch/osm``.

    Returns
    -------
    RoadNetwork
        The validated network (largest connected component, metres).

    Raises
    ------
    NetworkError
        The spec or the file is unusable (the message names the problem and the fix).
    MissingExtraError
        The source needs osmnx/pyproj (``pip install 'fleetwatch[osm]'``).
    """
    text = str(spec).strip()
    if text.lower() in ("", DEFAULT_SPEC):
        from fleetwatch.eixample import eixample_network

        return eixample_network()
    if text.lower().startswith("place:"):
        query = text[len("place:") :].strip()
        if not query:
            raise NetworkError("place: needs a query, e.g. --network 'place:Eixample, Barcelona, Spain'")
        return _load_place(query, cache_dir)
    path = Path(text).expanduser()
    lower = path.name.lower()
    if path.is_dir():
        nodes, edges = _pair_in_folder(path)
        return _load_csv_pair(nodes, edges)
    if lower.endswith(".graphml"):
        _require_file(path)
        return _load_graphml(path)
    if lower.endswith((".osm", ".osm.xml")):
        _require_file(path)
        return _load_osm(path)
    if lower.endswith(".csv"):
        nodes, edges = _pair_of_file(path)
        return _load_csv_pair(nodes, edges)
    raise NetworkError(_UNKNOWN_SPEC.format(spec=text))


def _require_file(path: Path) -> None:
    if not path.exists():
        raise NetworkError(f"network file {path} not found; check the path, or {_FILE_HINT}")
    if not path.is_file():
        raise NetworkError(f"{path} is not a file; give a network file or a folder with a CSV pair")
    if path.stat().st_size == 0:
        raise NetworkError(f"network file {path} is empty; give a file with nodes and edges")


# ====================================================================== CSV pairs
def _pair_in_folder(folder: Path) -> tuple[Path, Path]:
    plain_nodes, plain_edges = folder / "nodes.csv", folder / "edges.csv"
    if plain_nodes.is_file() or plain_edges.is_file():
        return _pair_of_file(plain_nodes if plain_nodes.is_file() else plain_edges)
    prefixes = sorted(p.name[: -len("_nodes.csv")] for p in folder.glob("*_nodes.csv") if p.is_file())
    pairs = [x for x in prefixes if (folder / f"{x}_edges.csv").is_file()]
    if len(pairs) == 1:
        return folder / f"{pairs[0]}_nodes.csv", folder / f"{pairs[0]}_edges.csv"
    if not pairs:
        raise NetworkError(
            f"folder {folder} holds no nodes.csv/edges.csv or X_nodes.csv/X_edges.csv pair; {_FILE_HINT}"
        )
    raise NetworkError(
        f"folder {folder} holds {len(pairs)} CSV pairs ({', '.join(pairs)}); name one file, "
        f"e.g. --network {folder / (pairs[0] + '_edges.csv')}"
    )


def _pair_of_file(path: Path) -> tuple[Path, Path]:
    name = path.name
    low = name.lower()
    for mine, other in (("nodes.csv", "edges.csv"), ("edges.csv", "nodes.csv")):
        if low == mine or low.endswith("_" + mine):
            partner = path.with_name(name[: len(name) - len(mine)] + other)
            break
    else:
        raise NetworkError(
            f"cannot tell which file pairs with {path}; name the files nodes.csv/edges.csv "
            "or X_nodes.csv/X_edges.csv"
        )
    nodes, edges = (path, partner) if low.endswith("nodes.csv") else (partner, path)
    for p in (path, partner):
        if not p.exists():
            which = "nodes" if p is nodes else "edges"
            raise NetworkError(
                f"{which} file {p} not found (a CSV network needs {nodes.name} and "
                f"{edges.name} side by side); check the path, or {_FILE_HINT}"
            )
    return nodes, edges


Row = tuple[int, list[str]]
"""A CSV data row: its line number (for messages) and its stripped fields."""


def _read_table(path: Path, required: Sequence[Sequence[str]], what: str) -> tuple[list[str], list[Row]]:
    """Read a CSV file; return its lower-cased header and its numbered rows.

    ``required`` lists column groups; each group is a column and its accepted aliases.
    ``what`` is ``"nodes"`` or ``"edges"`` (for messages).
    """
    if not path.is_file():
        raise NetworkError(f"{what} file {path} not found; check the path, or {_FILE_HINT}")
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:
            rows = list(csv.reader(fh))
    except UnicodeDecodeError:
        raise NetworkError(f"{what} file {path} is not UTF-8 text; save it as UTF-8 CSV") from None
    except csv.Error as exc:
        raise NetworkError(f"{what} file {path} is not valid CSV ({exc}); fix the file") from None
    # Blank lines carry no data; keep the others' line numbers for messages.
    numbered = [(k, row) for k, row in enumerate(rows, start=1) if any(c.strip() for c in row)]
    columns = ",".join(g[0] for g in required)
    if not numbered:
        raise NetworkError(
            f"{what} file {path} is empty; it needs a header line ({columns}) and one row per {what[:-1]}"
        )
    header = [c.strip().lower() for c in numbered[0][1]]
    for group in required:
        if not any(alias in header for alias in group):
            raise NetworkError(
                f"{what} file {path} has no column '{group[0]}' (columns: {', '.join(header)}); "
                f"the header must include {columns}"
            )
    if len(numbered) == 1:
        raise NetworkError(f"{what} file {path} has a header but no rows; add one row per {what[:-1]}")
    out: list[Row] = []
    width = len(header)
    for lineno, row in numbered[1:]:
        if len(row) != width:
            raise NetworkError(
                f"{what} file {path} line {lineno}: {len(row)} fields but the header has {width}; fix the row"
            )
        out.append((lineno, [c.strip() for c in row]))
    return header, out


def _col(header: list[str], *names: str) -> int:
    for n in names:
        if n in header:
            return header.index(n)
    return -1


def _floats(path: Path, rows: list[Row], col: int, name: str, *, positive: bool) -> npt.NDArray[np.float64]:
    out = np.empty(len(rows), dtype=np.float64)
    for k, (lineno, fields) in enumerate(rows):
        raw = fields[col]
        if not raw:
            raise NetworkError(f"{path} line {lineno}: column {name} is empty; give a number")
        try:
            val = float(raw)
        except ValueError:
            unit = " in metres" if positive else ""
            raise NetworkError(
                f"{path} line {lineno}: {name} {raw!r} is not a number; give {name}{unit}"
            ) from None
        if not math.isfinite(val) or (positive and val <= 0):
            need = "finite and positive (metres); fix or remove the edge" if positive else "finite"
            raise NetworkError(f"{path} line {lineno}: {name} {raw} must be {need}")
        out[k] = val
    return out


def _ids(values: Sequence[str]) -> npt.NDArray[Any]:
    """Identifiers: integers when every one is an integer, else strings."""
    try:
        return np.array([int(v) for v in values], dtype=np.int64)
    except (ValueError, OverflowError):
        return np.array(list(values), dtype=str)


def _infer_column(values: Sequence[Any]) -> npt.NDArray[Any]:
    """Attribute column: int64 if all integers, float64 if all numbers, else strings."""
    texts = ["" if v is None else str(v) for v in values]
    for kind in (int, float):
        try:
            conv = [kind(t) for t in texts]
        except (ValueError, OverflowError):
            continue
        return np.array(conv, dtype=np.int64 if kind is int else np.float64)
    return np.array(texts, dtype=object)


def _load_csv_pair(nodes_path: Path, edges_path: Path) -> RoadNetwork:
    nh, nrows = _read_table(nodes_path, [["id"]], "nodes")
    ix, iy = _col(nh, "x"), _col(nh, "y")
    ilat, ilon = _col(nh, "lat", "latitude"), _col(nh, "lon", "lng", "longitude")
    id_col = _col(nh, "id")
    crs: str | None = None
    node_attrs: dict[str, npt.NDArray[Any]] = {}
    if ix >= 0 and iy >= 0:
        xy = np.column_stack(
            [
                _floats(nodes_path, nrows, ix, "x", positive=False),
                _floats(nodes_path, nrows, iy, "y", positive=False),
            ]
        )
        # With x/y given, lat/lon are mere attributes: no need to be complete.
        for attr, col in (("lat", ilat), ("lon", ilon)):
            if col >= 0:
                node_attrs[attr] = _infer_column([f[col] for _, f in nrows])
    elif ilat >= 0 and ilon >= 0:
        lat = _floats(nodes_path, nrows, ilat, "lat", positive=False)
        lon = _floats(nodes_path, nrows, ilon, "lon", positive=False)
        xy, crs = _project_lonlat(lon, lat, f"{nodes_path} (lat/lon coordinates)")
        node_attrs["lat"], node_attrs["lon"] = lat, lon
    else:
        missing = "x" if ix < 0 else "y"
        raise NetworkError(
            f"nodes file {nodes_path} has no column '{missing}' (columns: {', '.join(nh)}); "
            "the header must include id,x,y (metres) or id,lat,lon (degrees)"
        )
    node_ids = _ids([f[id_col] for _, f in nrows])

    eh, erows = _read_table(edges_path, [["u"], ["v"], ["length_m", "length"]], "edges")
    iu, iv, il = _col(eh, "u"), _col(eh, "v"), _col(eh, "length_m", "length")
    length = _floats(edges_path, erows, il, eh[il], positive=True)
    # Edge ends take the node ids' type; name the line of the first unknown end
    # (from_edges, which sees arrays, could not).
    known = set(node_ids.tolist())
    as_int = node_ids.dtype.kind == "i"
    ends: list[list[Any]] = [[], []]
    for lineno, fields in erows:
        for side, col in enumerate((iu, iv)):
            raw = fields[col]
            key: Any = raw
            if as_int:
                try:
                    key = int(raw)
                except ValueError:
                    key = None
            if key not in known:
                raise NetworkError(
                    f"{edges_path} line {lineno}: edge names unknown node {raw!r}; add it to "
                    f"{nodes_path.name} or remove the edge"
                )
            ends[side].append(key)
    seg_attrs = {
        name: _infer_column([f[c] for _, f in erows]) for c, name in enumerate(eh) if c not in (iu, iv, il)
    }
    node_attrs.update(
        {
            name: _infer_column([f[c] for _, f in nrows])
            for c, name in enumerate(nh)
            if c not in (id_col, ix, iy, ilat, ilon)
        }
    )
    return RoadNetwork.from_edges(
        node_ids,
        xy,
        np.asarray(ends[0], dtype=node_ids.dtype),
        np.asarray(ends[1], dtype=node_ids.dtype),
        length,
        seg_attrs=seg_attrs,
        node_attrs=node_attrs,
        name=_pair_name(nodes_path),
        crs=crs,
        source=str(edges_path),
    )


def _pair_name(nodes_path: Path) -> str:
    stem = nodes_path.name[: -len("nodes.csv")].rstrip("_")
    return stem or nodes_path.resolve().parent.name or "network"


# ====================================================================== projection
def _utm_epsg(lon: npt.NDArray[np.float64], lat: npt.NDArray[np.float64]) -> int:
    """EPSG code of the WGS84 UTM zone holding the points' mean position."""
    lon0, lat0 = float(np.mean(lon)), float(np.mean(lat))
    zone = min(60, max(1, math.floor((lon0 + 180.0) / 6.0) + 1))
    return (32600 if lat0 >= 0 else 32700) + zone


def _project_lonlat(
    lon: npt.NDArray[np.float64], lat: npt.NDArray[np.float64], what: str
) -> tuple[npt.NDArray[np.float64], str]:
    """Project WGS84 lon/lat to the local UTM zone; return ``(xy, crs)``."""
    if np.any(np.abs(lat) > 90) or np.any(np.abs(lon) > 180):
        raise NetworkError(f"{what}: latitudes/longitudes out of range; give WGS84 degrees")
    try:
        from pyproj import Transformer
    except ImportError:
        raise MissingExtraError(f"projecting {what} to metres", "osm") from None
    epsg = _utm_epsg(lon, lat)
    tr = Transformer.from_crs("EPSG:4326", f"EPSG:{epsg}", always_xy=True)
    x, y = tr.transform(np.asarray(lon, dtype=np.float64), np.asarray(lat, dtype=np.float64))
    return np.column_stack([np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)]), f"EPSG:{epsg}"


def _crs_text(crs: Any) -> str | None:
    if crs is None or crs == "":
        return None
    to_epsg = getattr(crs, "to_epsg", None)
    if callable(to_epsg):
        code = to_epsg()
        return f"EPSG:{code}" if code else str(crs.to_string())
    text = str(crs).strip()
    m = re.fullmatch(r"(?i)epsg:(\d+)", text)
    return f"EPSG:{m.group(1)}" if m else text


def _is_geographic(crs: str, where: str) -> bool:
    try:
        from pyproj import CRS
    except ImportError:
        # Without pyproj recognise the usual lat/lon spellings; treat anything else as
        # projected metres (projecting needs pyproj anyway).
        low = crs.lower().replace(" ", "")
        return low in ("epsg:4326", "wgs84", "ogc:crs84") or "longlat" in low or "latlong" in low
    try:
        return bool(CRS.from_user_input(crs).is_geographic)
    except Exception:  # pyproj raises CRSError (and others for odd input)
        raise NetworkError(f"{where}: unknown crs {crs!r}; give an EPSG code such as EPSG:4326") from None


# ====================================================================== GraphML / networkx
def _scalar(value: Any) -> Any:
    """osmnx stores merged tags as lists (or their string form): keep one element.

    osmnx builds those lists from sets, so their order varies between runs; the
    smallest element (as a string) is kept so that loading is deterministic.
    """
    if isinstance(value, str) and value.startswith("[") and value.endswith("]"):
        try:
            value = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            return value
    if isinstance(value, list | tuple):
        return min((str(v) for v in value), default="")
    return value


def _load_graphml(path: Path) -> RoadNetwork:
    import networkx as nx

    try:
        g = nx.read_graphml(path)
    except Exception as exc:  # ElementTree ParseError, NetworkXError, KeyError …
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise NetworkError(f"{path} is not a readable GraphML file ({first}); fix or re-export it") from None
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
        except (TypeError, ValueError):
            raise NetworkError(f"{where}: node {nid!r} has a non-numeric x/y; fix its coordinates") from None
    crs = _crs_text(graph.graph.get("crs"))
    node_attr_names = _common_keys((d for _, d in nodes), _DROP_NODE_ATTRS)
    node_attrs = {k: _infer_column([_scalar(d[k]) for _, d in nodes]) for k in sorted(node_attr_names)}
    xy = np.column_stack([xs, ys])
    if crs is not None and _is_geographic(crs, where):
        xy, crs = _project_lonlat(xs, ys, f"{where} (crs {crs})")
        node_attrs.setdefault("lat", ys.copy())
        node_attrs.setdefault("lon", xs.copy())
    ids = _ids([str(n) for n, _ in nodes])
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
        except (TypeError, ValueError):
            raise NetworkError(
                f"{where}: edge {u!r}-{v!r} has length {raw!r}, not a number; fix it (metres)"
            ) from None
    edge_keys: set[str] = set()
    for _, _, d in edges:
        edge_keys.update(k for k in d if k not in _DROP_EDGE_ATTRS)
    seg_attrs = {k: _infer_column([_scalar(d.get(k, "")) for _, _, d in edges]) for k in sorted(edge_keys)}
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


# ====================================================================== osmnx sources
def _import_osmnx(what: str) -> Any:
    try:
        import osmnx
    except ImportError:
        raise MissingExtraError(what, "osm") from None
    return osmnx


def _load_osm(path: Path) -> RoadNetwork:
    ox = _import_osmnx(f"reading OpenStreetMap XML ({path.name})")
    try:
        g = ox.graph_from_xml(path, simplify=True, retain_all=False)
        _keep_lonlat(g)
        g = ox.project_graph(g)
        g = ox.convert.to_undirected(g)
    except Exception as exc:  # osmnx raises many types for bad or empty files
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise NetworkError(
            f"{path}: could not build a road graph from this OpenStreetMap file ({first}); "
            "check that it holds roads (highway=* ways) or export it again"
        ) from None
    name = path.name.removesuffix(".xml").removesuffix(".osm")
    return network_from_networkx(g, name=name, source=str(path))


def _keep_lonlat(graph: Any) -> None:
    """Store an unprojected osmnx graph's x/y as node attributes lon/lat."""
    for _, data in graph.nodes(data=True):
        data["lon"], data["lat"] = data["x"], data["y"]


def _default_cache_dir() -> Path:
    env = os.environ.get("FLEETWATCH_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "fleetwatch" / "osm"


def place_cache_path(query: str, cache_dir: Path | None = None) -> Path:
    """Cache file of a ``place:`` query: ``<cache_dir>/<slug>-<hash>.graphml``.

    Parameters
    ----------
    query
        The place query (the part after ``place:``).
    cache_dir
        Cache folder; default ``$FLEETWATCH_CACHE`` or ``~/.cache/fleetwatch/osm``.

    Returns
    -------
    pathlib.Path
        Where the downloaded graph is (or will be) stored.
    """
    folder = cache_dir if cache_dir is not None else _default_cache_dir()
    slug = re.sub(r"[^a-z0-9]+", "-", query.lower()).strip("-")[:60] or "place"
    digest = hashlib.sha256(f"drive|{query.strip()}".encode()).hexdigest()[:10]
    return Path(folder) / f"{slug}-{digest}.graphml"


def _is_network_failure(exc: BaseException) -> bool:
    """True for connection problems (offline, DNS, timeouts), whoever raised them."""
    try:
        import requests

        if isinstance(exc, requests.exceptions.ConnectionError | requests.exceptions.Timeout):
            return True
    except ImportError:  # pragma: no cover - osmnx depends on requests
        pass
    return isinstance(exc, ConnectionError | TimeoutError | OSError)


def _load_place(query: str, cache_dir: Path | None) -> RoadNetwork:
    cache = place_cache_path(query, cache_dir)
    name = f"place:{query}"
    if cache.is_file():
        g = _read_cached(cache)
        return network_from_networkx(g, name=name, source=f"{name} (cache {cache})")
    ox = _import_osmnx(f"downloading place:{query}")
    old_folder = ox.settings.cache_folder
    try:
        # Keep osmnx's HTTP cache beside ours, not in the current directory.
        ox.settings.cache_folder = str(cache.parent / "http")
        g = ox.graph_from_place(query, network_type="drive")
    except Exception as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if _is_network_failure(exc):
            raise NetworkError(
                f"cannot download place:{query} (no connection to OpenStreetMap: {first[:120]}); "
                f"work offline with a file: --network path/to/edges.csv, a .graphml or a .osm file"
            ) from None
        raise NetworkError(
            f"OpenStreetMap has no drivable road graph for place:{query} ({first[:160]}); "
            "check the place name, or use a .graphml/.osm file or a nodes/edges CSV pair"
        ) from None
    finally:
        ox.settings.cache_folder = old_folder
    cache.parent.mkdir(parents=True, exist_ok=True)
    ox.save_graphml(g, cache)
    return network_from_networkx(g, name=name, source=name)


def _read_cached(cache: Path) -> Any:
    import networkx as nx

    try:
        return nx.read_graphml(cache)
    except Exception:
        raise NetworkError(
            f"the cached download {cache} is damaged; delete it and run again to re-download"
        ) from None


# ====================================================================== writers
def _text(value: Any) -> str:
    if isinstance(value, np.generic):
        value = value.item()
    return repr(value) if isinstance(value, float) else str(value)


def save_network_csv(network: RoadNetwork, folder_or_prefix: str | Path) -> tuple[Path, Path]:
    """Write ``network`` as a nodes/edges CSV pair readable by :func:`load_network`.

    Parameters
    ----------
    network
        The network to write.
    folder_or_prefix
        An existing folder, or a path ending in ``/``, gets ``nodes.csv`` and
        ``edges.csv``; any other path ``P`` is a prefix: ``P_nodes.csv``, ``P_edges.csv``.

    Returns
    -------
    tuple of pathlib.Path
        The nodes and edges files written.
    """
    text = str(folder_or_prefix)
    target = Path(text).expanduser()
    if target.is_dir() or text.endswith(("/", os.sep)):
        target.mkdir(parents=True, exist_ok=True)
        nodes, edges = target / "nodes.csv", target / "edges.csv"
    else:
        target.parent.mkdir(parents=True, exist_ok=True)
        nodes = target.with_name(target.name + "_nodes.csv")
        edges = target.with_name(target.name + "_edges.csv")
    nkeys = [k for k in network.node_attrs if k not in ("id", "x", "y")]
    with nodes.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["id", "x", "y", *nkeys])
        cols = [network.node_attrs[k] for k in nkeys]
        for i in range(network.n_nodes):
            w.writerow(
                [
                    _text(network.node_ids[i]),
                    repr(float(network.xy[i, 0])),
                    repr(float(network.xy[i, 1])),
                    *(_text(c[i]) for c in cols),
                ]
            )
    skeys = [k for k in network.seg_attrs if k not in ("u", "v", "length_m", "length")]
    with edges.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["u", "v", "length_m", *skeys])
        cols = [network.seg_attrs[k] for k in skeys]
        ids = network.node_ids
        for s in range(network.n_segments):
            w.writerow(
                [
                    _text(ids[network.seg_u[s]]),
                    _text(ids[network.seg_v[s]]),
                    repr(float(network.seg_length_m[s])),
                    *(_text(c[s]) for c in cols),
                ]
            )
    return nodes, edges


def save_network_graphml(network: RoadNetwork, path: str | Path) -> Path:
    """Write ``network`` as an undirected GraphML file readable by :func:`load_network`.

    Nodes carry ``x``, ``y`` (metres) and the node attributes; edges carry ``length``
    (metres) and the segment attributes; the graph carries ``name`` and ``crs`` (when
    known).

    Parameters
    ----------
    network
        The network to write.
    path
        Output file (``.graphml``).

    Returns
    -------
    pathlib.Path
        The file written.
    """
    import networkx as nx

    out = Path(path).expanduser()
    g = nx.Graph(name=network.name)
    if network.crs:
        g.graph["crs"] = network.crs
    for i in range(network.n_nodes):
        attrs = {k: _plain(v[i]) for k, v in network.node_attrs.items() if k not in ("x", "y")}
        g.add_node(
            _text(network.node_ids[i]),
            x=float(network.xy[i, 0]),
            y=float(network.xy[i, 1]),
            **attrs,
        )
    ids = [_text(v) for v in network.node_ids]
    for s in range(network.n_segments):
        attrs = {k: _plain(v[s]) for k, v in network.seg_attrs.items() if k != "length"}
        g.add_edge(
            ids[network.seg_u[s]],
            ids[network.seg_v[s]],
            length=float(network.seg_length_m[s]),
            **attrs,
        )
    out.parent.mkdir(parents=True, exist_ok=True)
    nx.write_graphml(g, out)
    return out


def _plain(value: Any) -> Any:
    """A GraphML-storable value: bool/int/float/str (numpy scalars unwrapped)."""
    if isinstance(value, np.generic):
        value = value.item()
    return value if isinstance(value, bool | int | float | str) else str(value)
