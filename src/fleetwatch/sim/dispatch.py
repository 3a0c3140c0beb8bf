"""Dispatch (paper IV-A): which waiting parcel an available drone takes.

Feasibility of parcel ``p`` for drone ``k`` (battery ``b_k`` %, at node ``n_k``)::

    E(d(n_k, O_p) + (1 + α) · d(O_p, D_p) + d(D_p, nearest station)) + margin ≤ b_k

with ``E(x)`` the battery percent used to fly ``x`` metres. The detour budget is
counted in full, so whatever detour the strategy plans, the drone still reaches a
charger afterwards; ``margin`` (``simulation.reserve_margin_pct``, 2 % ≈ 71 s of
flight by default) absorbs nothing in the model (it is exact) but keeps a visible
safety reserve.

Rules (``simulation.dispatch``):

- ``closest`` (default): among all (available drone, feasible waiting parcel) pairs,
  repeatedly take the pair with the shortest pickup distance ``d(n_k, O_p)`` (ties:
  lower parcel, then lower drone index). With one available drone this is exactly
  the paper's "closest parcel it can complete".
- ``fifo``: drones in index order each take the earliest-released feasible parcel.

An available drone left without a parcel while feasible-for-nobody parcels wait
flies to the nearest station and charges to full, unless it is already full. With no
parcel waiting at all it waits where it is.

A full drone may still be short of an order far from it, and a drone that charged at
the station nearest *itself* may be full and short as well: the order would wait for
ever. :func:`charge_for_waiting` covers that case: for every waiting order that no
drone charging (or flying to a station) will be able to take once full, the free
drone nearest the station next to the order's origin flies there and charges; from
there a full drone can fly every flyable order (``fleetwatch.sim.feasibility``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

__all__ = ["DispatchDecision", "assign", "charge_for_waiting"]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]

FULL_PCT = 100.0 - 1e-9


@dataclass(frozen=True)
class DispatchDecision:
    """Outcome of one dispatch round.

    Attributes
    ----------
    assignments
        ``(drone, parcel)`` pairs, in the order they were made.
    to_charge
        Drones to send to the nearest station.
    """

    assignments: list[tuple[int, int]]
    to_charge: list[int]


def assign(
    drones: IntArray,
    drone_node: IntArray,
    battery_pct: FloatArray,
    parcels: IntArray,
    parcel_origin: IntArray,
    need_pct_after_pickup: FloatArray,
    dist_m: FloatArray,
    pct_per_m: float,
    *,
    rule: str = "closest",
) -> DispatchDecision:
    """Assign waiting parcels to available drones.

    Parameters
    ----------
    drones
        Available drone indices.
    drone_node, battery_pct
        Their nodes and charges (aligned with ``drones``).
    parcels
        Waiting parcel ids, in release order.
    parcel_origin
        Their origin nodes (aligned with ``parcels``).
    need_pct_after_pickup
        Battery needed from the origin on: ``E((1+α) d(O,D) + d(D, station)) + margin``.
    dist_m
        ``(len(drones), len(parcels))`` pickup distances ``d(n_k, O_p)``.
    pct_per_m
        Battery percent per metre flown.
    rule
        ``closest`` or ``fifo``.

    Returns
    -------
    DispatchDecision
    """
    if drones.size == 0:
        return DispatchDecision([], [])
    if parcels.size == 0:
        return DispatchDecision([], [])
    need = dist_m * pct_per_m + need_pct_after_pickup[None, :]
    feasible = need <= battery_pct[:, None] + 1e-12
    pairs: list[tuple[int, int]] = []
    free_d = np.ones(drones.size, dtype=bool)
    free_p = np.ones(parcels.size, dtype=bool)
    if rule == "closest":
        cost = np.where(feasible, dist_m, np.inf)
        # Sorting all pairs once is exact for the greedy: a pair stays valid while both
        # ends are free. Order: distance, then parcel position, then drone position.
        ii, jj = np.nonzero(np.isfinite(cost))
        order = np.lexsort((ii, jj, cost[ii, jj]))
        for q in order:
            i, j = int(ii[q]), int(jj[q])
            if free_d[i] and free_p[j]:
                free_d[i] = free_p[j] = False
                pairs.append((int(drones[i]), int(parcels[j])))
    else:
        for ii_ in np.argsort(drones, kind="stable"):
            i = int(ii_)
            cand = np.flatnonzero(feasible[i] & free_p)
            if cand.size:
                j = int(cand[0])
                free_d[i] = free_p[j] = False
                pairs.append((int(drones[i]), int(parcels[j])))
    to_charge: list[int] = []
    if free_p.any():
        for i_free in np.flatnonzero(free_d):
            if battery_pct[i_free] < FULL_PCT:
                to_charge.append(int(drones[i_free]))
    return DispatchDecision(pairs, to_charge)


def charge_for_waiting(
    free: IntArray,
    free_to_target_m: FloatArray,
    bound_to_origin_m: FloatArray,
    target_to_origin_m: FloatArray,
    need_pct_after_pickup: FloatArray,
    targets: IntArray,
    pct_per_m: float,
) -> list[tuple[int, int]]:
    """Free drones to send to charge for waiting orders no charging drone covers.

    Parameters
    ----------
    free
        Free (idle, unassigned) drone indices.
    free_to_target_m
        ``(len(free), n_waiting)`` distances from each free drone to the station next
        to each waiting order's origin.
    bound_to_origin_m
        ``(n_charging, n_waiting)`` distances from the station of each drone charging or
        flying to charge to each waiting order's origin.
    target_to_origin_m
        ``(n_waiting, n_waiting)`` distances from each order's station to each origin.
    need_pct_after_pickup
        Battery each waiting order needs from its origin on (as in :func:`assign`).
    targets
        The station next to each waiting order's origin (node indices).
    pct_per_m
        Battery percent per metre flown.

    Returns
    -------
    list of tuple
        ``(drone, station)`` pairs; waiting orders are served in release order, each by
        the free drone nearest its station (ties: lower drone position).
    """
    need = need_pct_after_pickup[None, :]
    covered = np.any(bound_to_origin_m * pct_per_m + need <= 100.0 + 1e-12, axis=0)
    reach = target_to_origin_m * pct_per_m + need <= 100.0 + 1e-12
    left = np.ones(free.size, dtype=bool)
    out: list[tuple[int, int]] = []
    for j in range(targets.size):
        if covered[j] or not reach[j, j] or not left.any():
            continue
        i = int(np.argmin(np.where(left, free_to_target_m[:, j], np.inf)))
        left[i] = False
        out.append((int(free[i]), int(targets[j])))
        covered |= reach[j]
    return out
