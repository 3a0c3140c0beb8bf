"""Which orders a fleet can ever fly, checked before a run starts.

An order is *flyable* when a drone that leaves the station nearest its origin on a full
battery can fly to the origin, deliver within the whole detour budget ``(1 + α)·τ`` and
reach the station nearest the destination, keeping the reserve margin — exactly the
energy the dispatcher asks of a drone before it assigns the order (see
``docs/simulation.md``). An order that fails this can never be delivered by any
strategy: it is *refused* when it is released (recorded in the ``parcels`` log and
counted in Table I) instead of waiting until the horizon cap.

A run in which no order at all is flyable is an impossible scenario and is refused
before it starts with a one-line :class:`~fleetwatch.ConfigError` naming the parameters
to change.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from fleetwatch._errors import ConfigError
from fleetwatch.network import RoadNetwork
from fleetwatch.params import Parameters
from fleetwatch.sim.demand import Orders
from fleetwatch.sim.fleet import flight_pct_per_m
from fleetwatch.sim.state import ParcelState, Stations

__all__ = ["OrderEnergy", "check_run_feasible", "order_energy", "parcel_energy"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

FULL_BATTERY_PCT = 100.0


@dataclass(frozen=True)
class OrderEnergy:
    """Battery an order needs from a full charge at the station nearest its origin.

    Attributes
    ----------
    need_pct
        Battery percent per order: station → origin, ``(1 + α)`` × the shortest trip,
        destination → nearest station, plus the reserve margin.
    flyable
        ``need_pct ≤ 100`` per order.
    """

    need_pct: FloatArray
    flyable: npt.NDArray[np.bool_]


def order_energy(network: RoadNetwork, params: Parameters, orders: Orders, stations: IntArray) -> OrderEnergy:
    """Battery each order needs on a full charge, and whether it can ever be flown.

    Parameters
    ----------
    network
        The road network.
    params
        Run parameters (speed, consumption, detour factor, reserve margin).
    orders
        The run's orders.
    stations
        Charging-station nodes (internal indices).

    Returns
    -------
    OrderEnergy
    """
    st = Stations(network, stations)
    return parcel_energy(ParcelState(network, orders, st, params), st, params)


def parcel_energy(parcels: ParcelState, stations: Stations, params: Parameters) -> OrderEnergy:
    """:func:`order_energy` from a run's parcel state: the dispatcher's own energy need
    after pickup (``ParcelState.need_after_pickup``) plus the leg from the station
    nearest the origin.

    Parameters
    ----------
    parcels
        The run's parcels (budgets and needs computed once).
    stations
        The run's charging stations.
    params
        Run parameters (the energy model).

    Returns
    -------
    OrderEnergy
    """
    to_origin = flight_pct_per_m(params.fleet) * stations.dist_m[parcels.orders.origin]
    need = np.asarray(parcels.need_after_pickup + to_origin, dtype=np.float64)
    return OrderEnergy(need_pct=need, flyable=need <= FULL_BATTERY_PCT)


def check_run_feasible(energy: OrderEnergy) -> None:
    """Refuse a run in which no order can ever be flown.

    Parameters
    ----------
    energy
        The orders' energy needs (:func:`order_energy`).

    Raises
    ------
    ConfigError
        No order is flyable on a full battery; the message gives the smallest need and
        the parameters that set it.
    """
    if energy.need_pct.size and not energy.flyable.any():
        raise ConfigError(
            f"no order can be flown on a full battery: the easiest needs {energy.need_pct.min():.0f} % "
            "(station → pickup → delivery within the detour budget → station, plus the reserve); "
            "lower fleet.consumption_pct_per_min, planning.detour_alpha or "
            "simulation.reserve_margin_pct, or shorten the trips (demand.max_trip_m)"
        )
