"""Communication clusters: drones within ``R_c`` (straight line) are linked; a cluster
is a connected component of that graph (scipy)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy import sparse
from scipy.sparse import csgraph
from scipy.spatial import cKDTree

__all__ = ["components", "new_join_clusters"]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]


def components(positions: FloatArray, comm_range_m: float) -> IntArray:
    """Component label per drone of the range graph (labels ``0..c-1``, by first member)."""
    n = positions.shape[0]
    if n == 0:
        return np.empty(0, dtype=np.int64)
    pairs = np.asarray(sorted(cKDTree(positions).query_pairs(comm_range_m)), dtype=np.int64)
    if pairs.size == 0:
        return np.arange(n, dtype=np.int64)
    adj = sparse.coo_matrix((np.ones(pairs.shape[0]), (pairs[:, 0], pairs[:, 1])), shape=(n, n)).tocsr()
    _, labels = csgraph.connected_components(adj, directed=False)
    # Relabel by first member so labels do not depend on scipy's numbering.
    _, first, inv = np.unique(labels, return_index=True, return_inverse=True)
    rank = np.argsort(np.argsort(first))
    return np.asarray(rank[inv], dtype=np.int64)


def new_join_clusters(labels: IntArray, prev_labels: IntArray) -> list[IntArray]:
    """Clusters (≥ 2 drones) that gained a member since the previous tick.

    A cluster triggers when two of its members were in different clusters at the
    previous tick: a drone joined, or two clusters met. Clusters that only lost
    members, or stayed the same, do not trigger.
    """
    out = []
    for c in np.unique(labels):
        members = np.flatnonzero(labels == c)
        if members.size >= 2 and np.unique(prev_labels[members]).size > 1:
            out.append(members.astype(np.int64))
    return out
