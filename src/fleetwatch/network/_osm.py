"""OpenStreetMap sources (internal): ``.osm`` XML files and ``place:`` downloads with cache.

Both need the ``osm`` extra (osmnx, pyproj), imported lazily here only.
"""

from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path
from typing import Any

from fleetwatch._errors import MissingExtraError, NetworkError
from fleetwatch.network._common import first_line
from fleetwatch.network._graphml import network_from_networkx
from fleetwatch.network.graph import RoadNetwork

__all__ = ["load_osm", "load_place", "place_cache_path"]


def _import_osmnx(what: str) -> Any:
    try:
        import osmnx
    except ImportError:
        raise MissingExtraError(what, "osm") from None
    return osmnx


def load_osm(path: Path) -> RoadNetwork:
    """Read an OpenStreetMap XML file: its ``highway=*`` ways, simplified and projected."""
    ox = _import_osmnx(f"reading OpenStreetMap XML ({path.name})")
    try:
        raw = ox.graph_from_xml(path, simplify=False, retain_all=True)
    except Exception as exc:  # osmnx raises many types for bad or empty files
        raise NetworkError(
            f"{path}: could not build a road graph from this OpenStreetMap file ({first_line(exc)}); "
            "check that it holds roads (highway=* ways) or export it again"
        ) from None
    # osmnx turns every way of a file into edges, buildings and rivers included; a
    # drone follows roads only.
    raw.remove_edges_from([(u, v, k) for u, v, k, d in raw.edges(keys=True, data=True) if "highway" not in d])
    raw.remove_nodes_from([n for n, deg in list(raw.degree()) if deg == 0])
    if raw.number_of_edges() == 0:
        raise NetworkError(
            f"no highway ways in {path}: an OpenStreetMap file needs roads (ways tagged highway=*); "
            "export the area again with its roads"
        )
    try:
        g = ox.truncate.largest_component(raw)
        g = ox.simplify_graph(g)
        _keep_lonlat(g)
        g = ox.project_graph(g)
        g = ox.convert.to_undirected(g)
    except Exception as exc:  # osmnx raises many types for odd geometry
        raise NetworkError(
            f"{path}: could not build a road graph from this OpenStreetMap file ({first_line(exc)}); "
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


def load_place(query: str, cache_dir: Path | None) -> RoadNetwork:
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
        first = first_line(exc)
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
