"""The road-network layer: graphs, shortest paths, built-in networks and file sources.

- :class:`RoadNetwork` (``graph.py``): nodes, segments, arcs, geometry, summary;
  built with :meth:`RoadNetwork.from_edges`, whose checks and repairs live in
  ``_validate.py``;
- :class:`ShortestPaths` (``paths.py``): distances and paths over the sparse length
  matrix;
- :func:`builtin_network` (``builtin.py``): ``barcelona-eixample`` (real, the
  default), ``barcelona-city`` (real), ``eixample`` / ``eixample-synthetic``
  (:func:`eixample_network`, the synthetic Cerdà grid of ``eixample.py``);
- :func:`load_network` and the writers (``io.py``), with private readers for CSV
  pairs, GraphML and OpenStreetMap.
"""

from __future__ import annotations

from fleetwatch.network.builtin import BUILTIN_NETWORKS as BUILTIN_NETWORKS
from fleetwatch.network.builtin import DEFAULT_NETWORK as DEFAULT_NETWORK
from fleetwatch.network.builtin import builtin_network as builtin_network
from fleetwatch.network.eixample import eixample_network as eixample_network
from fleetwatch.network.graph import NetworkSummary as NetworkSummary
from fleetwatch.network.graph import RoadNetwork as RoadNetwork
from fleetwatch.network.io import load_network as load_network
from fleetwatch.network.io import network_from_networkx as network_from_networkx
from fleetwatch.network.io import place_cache_path as place_cache_path
from fleetwatch.network.io import save_network_csv as save_network_csv
from fleetwatch.network.io import save_network_graphml as save_network_graphml
from fleetwatch.network.paths import ShortestPaths as ShortestPaths

__all__ = [
    "BUILTIN_NETWORKS",
    "DEFAULT_NETWORK",
    "NetworkSummary",
    "RoadNetwork",
    "ShortestPaths",
    "builtin_network",
    "eixample_network",
    "load_network",
    "network_from_networkx",
    "place_cache_path",
    "save_network_csv",
    "save_network_graphml",
]
