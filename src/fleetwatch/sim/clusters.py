"""Communication clusters: drones within ``R_c`` (straight line, distance ≤ R_c) are
linked; a cluster is a connected component of that graph.

Computed at every communication tick, so it is kept cheap: a k-d tree gives the linked
pairs and a union–find merges them (a sparse-graph component search costs more than
the whole tick for a few dozen drones).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy.spatial import cKDTree

__all__ = ["components", "groups", "new_join_clusters"]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]


def components(positions: FloatArray, comm_range_m: float) -> IntArray:
    """Component label per drone of the range graph (labels ``0..c-1`` by first member)."""
    n = positions.shape[0]
    if n == 0:
        return np.empty(0, dtype=np.int64)
    pairs = cKDTree(positions).query_pairs(comm_range_m, output_type="ndarray")
    parent = list(range(n))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b in pairs.tolist():
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    labels = np.empty(n, dtype=np.int64)
    seen: dict[int, int] = {}
    for i in range(n):
        labels[i] = seen.setdefault(find(i), len(seen))
    return labels


def groups(labels: IntArray) -> list[IntArray]:
    """Members of every cluster with at least two drones, by label."""
    order = np.argsort(labels, kind="stable")
    cuts = np.flatnonzero(np.diff(labels[order])) + 1
    return [g.astype(np.int64) for g in np.split(order, cuts) if g.shape[0] >= 2]


def new_join_clusters(labels: IntArray, prev_labels: IntArray) -> list[IntArray]:
    """Clusters (≥ 2 drones) that gained a member since the previous tick.

    A cluster triggers when two of its members were in different clusters at the
    previous tick: a drone joined, or two clusters met. Clusters that only lost
    members, or stayed the same, do not trigger.
    """
    return [g for g in groups(labels) if np.any(prev_labels[g] != prev_labels[g[0]])]
