"""Communication clusters: range graph components, groups of two or more, join triggers."""

from __future__ import annotations

import numpy as np
import pytest

from fleetwatch.sim.clusters import components, groups, new_join_clusters


def test_pair_within_range_forms_a_cluster_and_triggers() -> None:
    """Exactly two drones within range: one component, one group of two, and it triggers."""
    pos = np.array([[0.0, 0.0], [120.0, 0.0], [5000.0, 0.0]])
    lab = components(pos, 300.0)
    assert lab.tolist() == [0, 0, 1]
    assert [g.tolist() for g in groups(lab)] == [[0, 1]]
    prev = np.array([0, 1, 2])  # all apart at the previous tick
    joined = new_join_clusters(lab, prev)
    assert [g.tolist() for g in joined] == [[0, 1]]
    assert joined[0].dtype == np.int64


def test_range_is_inclusive_and_straight_line() -> None:
    """Drones exactly R_c apart (Euclidean, not Manhattan) are linked; a hair further are not."""
    pos = np.array([[0.0, 0.0], [180.0, 240.0]])  # 300 m apart, 420 m by Manhattan distance
    assert components(pos, 300.0).tolist() == [0, 0]
    assert components(pos, 299.999).tolist() == [0, 1]


def test_labels_follow_first_member_whatever_the_union_order() -> None:
    """Labels are 0..c-1 in order of each cluster's lowest drone, however the pairs chain."""
    # 3–1 and 1–4 link first to higher ids; 0 and 2 stay alone; 5–6 is a second pair.
    pos = np.array(
        [[0.0, 0.0], [1000.0, 0.0], [5000.0, 0.0], [1100.0, 0.0], [900.0, 0.0], [8000.0, 0.0], [8050.0, 0.0]]
    )
    lab = components(pos, 150.0)
    assert lab.tolist() == [0, 1, 2, 1, 1, 3, 3]
    assert [g.tolist() for g in groups(lab)] == [[1, 3, 4], [5, 6]]


def test_long_chain_is_one_component() -> None:
    """A chain where only neighbours are in range merges into one cluster (path compression)."""
    pos = np.column_stack([np.arange(40)[::-1] * 100.0, np.zeros(40)])
    lab = components(pos, 100.0)
    assert lab.tolist() == [0] * 40
    assert [g.tolist() for g in groups(lab)] == [list(range(40))]


def test_components_edge_cases() -> None:
    """No drones gives an empty int64 array; one drone is label 0; singletons form no group."""
    empty = components(np.empty((0, 2)), 300.0)
    assert empty.shape == (0,) and empty.dtype == np.int64
    assert components(np.array([[3.0, 4.0]]), 300.0).tolist() == [0]
    lab = components(np.array([[0.0, 0.0], [1000.0, 0.0]]), 300.0)
    assert lab.dtype == np.int64
    assert groups(lab) == []


def test_groups_split_by_label_in_stable_order() -> None:
    """Groups list members in increasing drone order, one group per label with ≥ 2 members."""
    lab = np.array([2, 0, 2, 1, 0, 2], dtype=np.int64)
    out = groups(lab)
    assert [g.tolist() for g in out] == [[1, 4], [0, 2, 5]]
    assert all(g.dtype == np.int64 for g in out)


@pytest.mark.parametrize(
    ("prev", "expected"),
    [
        ([0, 0, 0], []),  # unchanged
        ([0, 0, 1], [[0, 1, 2]]),  # drone 2 joined
        ([0, 1, 1], [[0, 1, 2]]),  # drone 0 joined (first member is the newcomer)
        ([4, 7, 4], [[0, 1, 2]]),  # a member in the middle joined
    ],
)
def test_trigger_when_any_member_came_from_elsewhere(prev: list[int], expected: list[list[int]]) -> None:
    """A cluster triggers iff some member had a different previous label than another."""
    lab = np.array([0, 0, 0], dtype=np.int64)
    assert [g.tolist() for g in new_join_clusters(lab, np.array(prev, dtype=np.int64))] == expected


def test_losing_members_does_not_trigger() -> None:
    """A cluster whose members were all together before (others having left) does not trigger."""
    prev = np.array([0, 0, 0, 1])
    lab = np.array([0, 0, 1, 2])  # drone 2 left the cluster of 0 and 1
    assert new_join_clusters(lab, prev) == []


def test_groups_of_a_large_fleet_list_members_in_drone_order() -> None:
    """With hundreds of drones (where an unstable sort would shuffle them) every group
    still lists its members in increasing drone index, and groups come by label."""
    labels = np.random.default_rng(0).integers(0, 5, 500).astype(np.int64)
    out = groups(labels)
    assert [int(labels[g[0]]) for g in out] == [0, 1, 2, 3, 4]
    for g in out:
        assert np.all(np.diff(g) > 0)
        assert g.tolist() == np.flatnonzero(labels == labels[g[0]]).tolist()
