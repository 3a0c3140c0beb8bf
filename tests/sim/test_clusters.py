"""The vectorised cluster search against a plain union–find reference."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from fleetwatch.sim.clusters import clusters_and_joins, components, groups, new_join_clusters


def _reference_labels(positions: np.ndarray, comm_range_m: float) -> np.ndarray:
    """Union–find over the k-d tree pairs, labels numbered by first member."""
    n = positions.shape[0]
    parent = list(range(n))

    def find(i: int) -> int:
        while parent[i] != i:
            i = parent[i]
        return i

    for a, b in cKDTree(positions).query_pairs(comm_range_m, output_type="ndarray").tolist():
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    seen: dict[int, int] = {}
    return np.array([seen.setdefault(find(i), len(seen)) for i in range(n)], dtype=np.int64)


def test_clusters_match_the_reference_on_random_fleets() -> None:
    """Labels, clusters (≥ 2 members, ascending) and join flags equal the plain versions."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        n = int(rng.integers(1, 40))
        pos = rng.uniform(0.0, 1000.0, (n, 2))
        labels = components(pos, 150.0)
        prev = components(pos + rng.normal(0.0, 80.0, (n, 2)), 150.0)
        np.testing.assert_array_equal(labels, _reference_labels(pos, 150.0))
        expected = [np.flatnonzero(labels == c) for c in range(int(labels.max()) + 1)]
        expected = [g for g in expected if g.shape[0] >= 2]
        got, joined = clusters_and_joins(labels, prev)
        assert (
            [g.tolist() for g in got]
            == [g.tolist() for g in expected]
            == [g.tolist() for g in groups(labels)]
        )
        assert joined == [bool(np.any(prev[g] != prev[g[0]])) for g in expected]
        assert [g.tolist() for g in new_join_clusters(labels, prev)] == [
            g.tolist() for g, j in zip(expected, joined, strict=True) if j
        ]


def test_empty_fleet_has_no_clusters() -> None:
    """No drones: no labels, no clusters."""
    labels = components(np.empty((0, 2)), 100.0)
    assert labels.shape == (0,)
    assert clusters_and_joins(labels, labels) == ([], [])
