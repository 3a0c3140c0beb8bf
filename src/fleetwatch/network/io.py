"""Road-network sources: one spec string → a validated :class:`RoadNetwork`, and writers.

:func:`load_network` understands

- a built-in network (:mod:`fleetwatch.network.builtin`): ``barcelona-eixample`` (real,
  the default), ``barcelona-city`` (real), ``eixample`` / ``eixample-synthetic`` (the
  synthetic Cerdà grid);
- a ``nodes.csv`` + ``edges.csv`` pair (or ``X_nodes.csv`` + ``X_edges.csv``, either
  possibly ``.csv.gz``), given as either file or as the folder holding exactly one pair;
- a GraphML file (``.graphml``; as written by osmnx ``save_graphml`` or networkx
  ``write_graphml``);
- an OpenStreetMap XML file (``.osm`` / ``.osm.xml``; needs the ``osm`` extra);
- ``place:QUERY`` — downloaded with osmnx and cached on disk (needs the ``osm`` extra).

Every source ends in :meth:`RoadNetwork.from_edges`, which validates and repairs the
graph. The readers (private ``_csv``, ``_graphml``, ``_osm``) add the file-level checks
(missing or empty file, missing column, a value that is not a number) with one-line
messages that name the file, the line or column and the fix. ``docs/networks.md``
documents the formats.

osmnx and pyproj are imported lazily and only by the sources that need them, so the
base install reads the built-in networks, CSV pairs and projected GraphML files.
"""

from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import Any

import numpy as np

from fleetwatch._errors import NetworkError
from fleetwatch.network._common import require_file
from fleetwatch.network._csv import is_csv, load_csv_pair, pair_in_folder, pair_of_file
from fleetwatch.network._graphml import load_graphml, network_from_networkx
from fleetwatch.network._osm import load_osm, load_place, place_cache_path
from fleetwatch.network.builtin import DEFAULT_NETWORK, builtin_network, is_builtin
from fleetwatch.network.graph import RoadNetwork

__all__ = [
    "DEFAULT_SPEC",
    "load_network",
    "network_from_networkx",
    "place_cache_path",
    "save_network_csv",
    "save_network_graphml",
]

DEFAULT_SPEC = DEFAULT_NETWORK
"""The network used when none is given (``barcelona-eixample``, the real district)."""

_UNKNOWN_SPEC = (
    "unknown network spec {spec!r}; use barcelona-eixample, barcelona-city, eixample, "
    "a nodes/edges CSV pair or folder, a .graphml or .osm file, or place:QUERY"
)


def load_network(spec: str = DEFAULT_SPEC, *, cache_dir: Path | None = None) -> RoadNetwork:
    """Load a road network from a spec string.

    Parameters
    ----------
    spec
        A built-in name: ``barcelona-eixample`` (default; real), ``barcelona-city``
        (real), ``eixample`` or ``eixample-synthetic`` (synthetic); a
        ``nodes.csv``/``edges.csv`` pair (``.csv`` or ``.csv.gz``) given as either file
        or as its folder; a ``.graphml`` file; a ``.osm``/``.osm.xml`` file; or
        ``place:QUERY`` (e.g. ``place:Eixample, Barcelona, Spain``). An empty spec
        means the default.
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
    if not text:
        return builtin_network(DEFAULT_SPEC)
    if is_builtin(text):
        return builtin_network(text)
    if text.lower().startswith("place:"):
        query = text[len("place:") :].strip()
        if not query:
            raise NetworkError("place: needs a query, e.g. --network 'place:Eixample, Barcelona, Spain'")
        return load_place(query, cache_dir)
    return _load_path(text)


def _load_path(text: str) -> RoadNetwork:
    path = Path(text).expanduser()
    lower = path.name.lower()
    if path.is_dir():
        return load_csv_pair(*pair_in_folder(path))
    if lower.endswith(".graphml"):
        require_file(path)
        return load_graphml(path)
    if lower.endswith((".osm", ".osm.xml")):
        require_file(path)
        return load_osm(path)
    if is_csv(path):
        return load_csv_pair(*pair_of_file(path))
    raise NetworkError(_UNKNOWN_SPEC.format(spec=text))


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
