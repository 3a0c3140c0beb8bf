"""Communication clusters: drones within ``R_c`` (straight line, distance ≤ R_c) are
linked; a cluster is a connected component of that graph.

Computed at every communication tick, so it is kept cheap: a k-d tree gives the linked
pairs and a vectorised union–find merges them (a sparse-graph component search costs
more than the whole tick for a few dozen drones).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy.spatial import cKDTree

__all__ = ["clusters_and_joins", "components", "groups", "joined", "member_components", "new_join_clusters"]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]


def components(positions: FloatArray, comm_range_m: float) -> IntArray:
    """Component label per drone of the range graph (labels ``0..c-1`` by first member)."""
    n = positions.shape[0]
    if n == 0:
        return np.empty(0, dtype=np.int64)
    pairs = cKDTree(positions).query_pairs(comm_range_m, output_type="ndarray")
    if pairs.shape[0] == 0:
        return np.arange(n, dtype=np.int64)
    parent = np.arange(n, dtype=np.int64)
    # Vectorised union–find: hook every pair's larger root under its smaller root and
    # compress, until no pair links two roots (a few rounds for drone clusters).
    a, b = pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64)
    while True:
        ra, rb = parent[a], parent[b]
        differ = ra != rb
        if not differ.any():
            break
        lo, hi = np.minimum(ra, rb)[differ], np.maximum(ra, rb)[differ]
        np.minimum.at(parent, hi, lo)
        while True:
            grand = parent[parent]
            if np.array_equal(grand, parent):
                break
            parent = grand
    # Every component's root is its smallest member; number them by first member.
    roots = np.flatnonzero(parent == np.arange(n))
    rank = np.empty(n, dtype=np.int64)
    rank[roots] = np.arange(roots.shape[0], dtype=np.int64)
    return rank[parent]


def member_components(positions: FloatArray, members: IntArray, comm_range_m: float) -> IntArray:
    """Component labels when only ``members`` link (paper III: drones carrying a parcel).

    The members get their :func:`components` labels among themselves; every other drone
    a label of its own (above the members'), so it neither relays nor joins a cluster.
    """
    n = positions.shape[0]
    labels = np.arange(n, 2 * n, dtype=np.int64)
    labels[members] = components(positions[members], comm_range_m)
    return labels


def groups(labels: IntArray) -> list[IntArray]:
    """Members of every cluster with at least two drones, by label (members ascending)."""
    return _split(labels)[0]


def _split(labels: IntArray) -> tuple[list[IntArray], IntArray, IntArray]:
    """The clusters of ≥ 2 drones, their members concatenated, and where each starts."""
    if labels.shape[0] == 0:
        return [], np.empty(0, dtype=np.int64), np.zeros(1, dtype=np.int64)
    counts = np.bincount(labels)
    order = np.argsort(labels, kind="stable").astype(np.int64)
    members = order[counts[labels[order]] >= 2]
    big = counts[counts >= 2]
    starts = np.concatenate([[0], np.cumsum(big)]).astype(np.int64)
    return [members[starts[i] : starts[i + 1]] for i in range(big.shape[0])], members, starts


def clusters_and_joins(labels: IntArray, prev_labels: IntArray) -> tuple[list[IntArray], list[bool]]:
    """:func:`groups` and, per cluster, whether it gained a member (:func:`joined`)."""
    out, members, starts = _split(labels)
    if not out:
        return [], []
    prev = prev_labels[members]
    cut = starts[:-1]
    changed = np.minimum.reduceat(prev, cut) != np.maximum.reduceat(prev, cut)
    return out, changed.tolist()


def new_join_clusters(labels: IntArray, prev_labels: IntArray) -> list[IntArray]:
    """Clusters (≥ 2 drones) that gained a member since the previous tick.

    A cluster triggers when two of its members were in different clusters at the
    previous tick: a drone joined, or two clusters met. Clusters that only lost
    members, or stayed the same, do not trigger.
    """
    return [g for g in groups(labels) if joined(g, prev_labels)]


def joined(members: IntArray, prev_labels: IntArray) -> bool:
    """Whether two of ``members`` were in different clusters at the previous tick."""
    prev = prev_labels[members]
    return bool(np.any(prev != prev[0]))
