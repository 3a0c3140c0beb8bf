"""Fastest routes of the car trips on the empty network, computed before SUMO runs.

SUMO can route trips itself when they depart, but on a city network that routing takes
about half of a mesoscopic run. The routes are the same kind (fastest path at the
speed limits), so fleetwatch computes them once with scipy's Dijkstra — one search per
distinct origin node, in batches — and hands SUMO complete routes.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy import sparse
from scipy.sparse import csgraph

from fleetwatch.network import RoadNetwork
from fleetwatch.traffic._sumo import TrafficError

__all__ = ["fastest_routes"]

IntArray = npt.NDArray[np.int64]

_BATCH = 256  # origins per Dijkstra call: bounds the predecessor matrix's memory


def fastest_routes(
    network: RoadNetwork, speed_mps: npt.ArrayLike, origins: npt.ArrayLike, destinations: npt.ArrayLike
) -> list[IntArray]:
    """Arc sequence of the fastest path of every (origin, destination) node pair.

    Parameters
    ----------
    network
        The road network.
    speed_mps
        Speed limit per segment (the travel time of a segment is ``ω / speed``).
    origins, destinations
        Node indices, one pair per trip (origin ≠ destination).

    Returns
    -------
    list of numpy.ndarray
        Arc indices from the origin to the destination, one array per trip.
    """
    o = np.asarray(origins, dtype=np.int64)
    d = np.asarray(destinations, dtype=np.int64)
    if np.any(o == d):
        raise TrafficError("a trip starts and ends at the same node; draw trips with distinct ends")
    speed = np.asarray(speed_mps, dtype=np.float64)
    cost = network.arc_length_m / speed[network.arc_segment]
    graph = sparse.csr_matrix((cost, (network.arc_tail, network.arc_head)), shape=(network.n_nodes,) * 2)
    out: list[IntArray] = [np.empty(0, dtype=np.int64)] * o.shape[0]
    uniq = np.unique(o)
    for start in range(0, uniq.shape[0], _BATCH):
        batch = uniq[start : start + _BATCH]
        _, pred = csgraph.dijkstra(graph, directed=True, indices=batch, return_predecessors=True)
        row_of = {int(n): r for r, n in enumerate(batch)}
        for k in np.flatnonzero(np.isin(o, batch)):
            p = pred[row_of[int(o[k])]]
            nodes = [int(d[k])]
            while nodes[-1] != o[k]:
                prev = int(p[nodes[-1]])
                if prev < 0:
                    raise TrafficError(
                        f"no path from node {int(o[k])} to {int(d[k])}; the network is not connected"
                    )
                nodes.append(prev)
            nodes.reverse()
            out[k] = network.arcs_between(nodes[:-1], nodes[1:]).astype(np.int64)
    return out
