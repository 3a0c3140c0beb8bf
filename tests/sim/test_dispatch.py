"""Dispatch: which waiting parcel an available drone takes (closest and fifo rules)."""

from __future__ import annotations

import numpy as np
import pytest

from fleetwatch.sim.dispatch import DispatchDecision, assign


def _assign(
    drones: list[int],
    battery: list[float],
    parcels: list[int],
    need_after: list[float],
    dist: list[list[float]],
    *,
    pct_per_m: float = 0.01,
    rule: str = "closest",
) -> DispatchDecision:
    return assign(
        np.array(drones, dtype=np.int64),
        np.zeros(len(drones), dtype=np.int64),
        np.array(battery, dtype=np.float64),
        np.array(parcels, dtype=np.int64),
        np.zeros(len(parcels), dtype=np.int64),
        np.array(need_after, dtype=np.float64),
        np.array(dist, dtype=np.float64).reshape(len(drones), len(parcels)),
        pct_per_m,
        rule=rule,
    )


def test_nothing_to_do_without_drones_or_parcels() -> None:
    """No available drone, or no waiting parcel: no assignment and nobody sent to charge."""
    assert _assign([], [], [4], [1.0], []) == DispatchDecision([], [])
    none_waiting = _assign([0, 1], [5.0, 50.0], [], [], [[], []])
    assert none_waiting.assignments == [] and none_waiting.to_charge == []


def test_feasibility_is_pickup_plus_rest_within_battery() -> None:
    """A parcel is feasible iff E(pickup) + need after pickup ≤ battery (equality counts)."""
    # need = 100 m × 0.01 %/m + 20 % = 21 %
    exact = _assign([3], [21.0], [9], [20.0], [[100.0]])
    assert exact.assignments == [(3, 9)] and exact.to_charge == []
    short = _assign([3], [20.99], [9], [20.0], [[100.0]])
    assert short.assignments == [] and short.to_charge == [3]


@pytest.mark.parametrize("rule", ["closest", "fifo"])
def test_assignments_name_drone_and_parcel_ids(rule: str) -> None:
    """Pairs carry the drones' and parcels' own ids, not their positions in the arrays."""
    dec = _assign([7], [90.0], [42], [1.0], [[10.0]], rule=rule)
    assert dec.assignments == [(7, 42)]
    assert all(isinstance(x, int) for pair in dec.assignments for x in pair)


def test_closest_ties_go_to_the_lower_parcel_then_the_lower_drone() -> None:
    """Equal pickup distances: the earlier parcel (position) first, then the earlier drone."""
    dec = _assign([5, 6], [90.0, 90.0], [20, 21], [1.0, 1.0], [[100.0, 100.0], [100.0, 100.0]])
    assert dec.assignments == [(5, 20), (6, 21)]
    flipped = _assign([6, 5], [90.0, 90.0], [21, 20], [1.0, 1.0], [[100.0, 100.0], [100.0, 100.0]])
    assert flipped.assignments == [(6, 21), (5, 20)]


def test_closest_skips_infeasible_pairs() -> None:
    """The nearest pair is skipped when infeasible; the drone then takes a farther feasible one."""
    # parcel 0 needs 80 % after pickup, parcel 1 needs 1 %: drone (30 %) takes parcel 1.
    dec = _assign([0], [30.0], [10, 11], [80.0, 1.0], [[10.0, 500.0]])
    assert dec.assignments == [(0, 11)] and dec.to_charge == []


def test_fifo_takes_drones_by_id_and_earliest_feasible_parcel() -> None:
    """fifo: drones in increasing id each take the earliest-released feasible free parcel."""
    dec = _assign(
        [9, 2],
        [90.0, 30.0],
        [100, 101, 102],
        [50.0, 1.0, 1.0],
        [[1.0, 1.0, 1.0], [500.0, 900.0, 1.0]],
        rule="fifo",
    )
    # drone 2 goes first: parcel 100 needs 55 % > 30 %, parcel 101 needs 10 % → 101;
    # then drone 9 takes the earliest free parcel, 100.
    assert dec.assignments == [(2, 101), (9, 100)]
    assert dec.to_charge == []


def test_fifo_drone_without_feasible_parcel_charges() -> None:
    """fifo: a drone for which no free parcel is feasible charges while parcels wait."""
    dec = _assign([0, 1], [90.0, 1.0], [100, 101], [1.0, 1.0], [[1.0, 1.0], [1.0, 1.0]], rule="fifo")
    assert dec.assignments == [(0, 100)]
    assert dec.to_charge == [1]


def test_idle_drones_charge_only_if_parcels_wait_and_not_full() -> None:
    """Idle drones go to charge only while a parcel waits, and never at full battery."""
    # one parcel, two feasible drones: the loser waits (no parcel left).
    dec = _assign([0, 1], [90.0, 10.0], [5], [1.0], [[10.0], [1.0]])
    assert dec.assignments == [(1, 5)] and dec.to_charge == []
    # infeasible for everyone: the non-full drones charge, the full one waits.
    stuck = _assign([0, 1, 2], [100.0, 99.5, 40.0], [5], [150.0], [[1.0], [1.0], [1.0]])
    assert stuck.assignments == [] and stuck.to_charge == [1, 2]


def test_default_rule_is_closest() -> None:
    """Without a rule, dispatch is the closest-pair greedy (fifo would pair differently)."""
    # Drone 0 is near parcel 8 (released later), drone 1 near parcel 7.
    dec = assign(
        np.array([0, 1]),
        np.zeros(2, dtype=np.int64),
        np.array([90.0, 90.0]),
        np.array([7, 8]),
        np.zeros(2, dtype=np.int64),
        np.array([1.0, 1.0]),
        np.array([[500.0, 10.0], [20.0, 600.0]]),
        0.01,
    )
    assert dec.assignments == [(0, 8), (1, 7)]


def test_feasibility_and_full_battery_tolerances() -> None:
    """A need within 1e-12 % above the charge is still feasible; a charge within 1e-9 % of
    100 counts as full (no pointless charge)."""
    need_after = 20.0 + 1e-12
    tight = _assign([0], [20.0], [5], [need_after], [[0.0]])
    assert tight.assignments == [(0, 5)]
    full = _assign([0], [100.0 - 1e-9], [5], [150.0], [[0.0]])
    assert full.assignments == [] and full.to_charge == []
