"""The fleet at the start of a run: start nodes, batteries, charging stations, energy.

Energy is in battery percent. A drone flying at constant speed uses
``consumption_pct_per_min / 60`` percent per second; a landed drone (idle or waiting at
a node) uses nothing; a drone at a station charges at ``charging_pct_per_min`` until
full.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from fleetwatch._errors import ConfigError
from fleetwatch.network import RoadNetwork
from fleetwatch.params import FleetParams

__all__ = ["FleetStart", "charging_stations", "flight_pct", "flight_pct_per_m", "flight_s", "initial_fleet"]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class FleetStart:
    """Static facts of a fleet: where each drone starts and with how much charge.

    Attributes
    ----------
    start_node
        Start node (internal index) per drone.
    start_battery_pct
        Initial charge per drone (%).
    """

    start_node: IntArray
    start_battery_pct: FloatArray


def initial_fleet(network: RoadNetwork, fleet: FleetParams, rng: np.random.Generator) -> FleetStart:
    """Draw start nodes (uniform over nodes) and charges (uniform in the configured band).

    Parameters
    ----------
    network
        The road network.
    fleet
        Fleet parameters (``n_drones``, battery band).
    rng
        The fleet's generator (a child of the run's seed).

    Returns
    -------
    FleetStart
    """
    nodes = rng.integers(0, network.n_nodes, size=fleet.n_drones).astype(np.int64)
    battery = rng.uniform(fleet.battery_init_min_pct, fleet.battery_init_max_pct, size=fleet.n_drones)
    return FleetStart(start_node=nodes, start_battery_pct=battery.astype(np.float64))


def charging_stations(network: RoadNetwork, fleet: FleetParams) -> IntArray:
    """Charging-station nodes (internal indices).

    ``fleet.charging_station_nodes`` (original node ids) when given; otherwise the
    ``n_charging_stations`` nodes nearest to the points ``i/(n+1)`` (``i = 1..n``) of the
    diagonal of the network's bounding box — for the default two stations, the 1/3 and
    2/3 points, which splits the city into a near and a far half for each station.

    Raises
    ------
    ConfigError
        A given node id is not in the network.
    """
    if fleet.charging_station_nodes:
        out = []
        for nid in fleet.charging_station_nodes:
            i = network.index_of(nid)
            if i is None:
                raise ConfigError(
                    f"fleet.charging_station_nodes: node id {nid} is not in the network; "
                    "give original node ids of the loaded network"
                )
            out.append(i)
        return np.unique(np.asarray(out, dtype=np.int64))
    lo = network.xy.min(axis=0)
    hi = network.xy.max(axis=0)
    n = fleet.n_charging_stations
    frac = np.arange(1, n + 1, dtype=np.float64) / (n + 1)
    points = lo[None, :] + frac[:, None] * (hi - lo)[None, :]
    nodes = network.nearest_nodes(points)
    # Keep the documented order but drop duplicates (possible on a tiny network).
    _, first = np.unique(nodes, return_index=True)
    return nodes[np.sort(first)].astype(np.int64)


def _pct_per_s(fleet: FleetParams) -> float:
    return fleet.consumption_pct_per_min / 60.0


def flight_pct(seconds: float | FloatArray, fleet: FleetParams) -> float | FloatArray:
    """Battery percent used by ``seconds`` of flight."""
    return seconds * _pct_per_s(fleet)


def flight_s(pct: float | FloatArray, fleet: FleetParams) -> float | FloatArray:
    """Seconds of flight that ``pct`` battery percent buys (the inverse of :func:`flight_pct`)."""
    return pct / _pct_per_s(fleet)


def flight_pct_per_m(fleet: FleetParams) -> float:
    """Battery percent used per metre flown at ``fleet.speed_mps``."""
    return _pct_per_s(fleet) / fleet.speed_mps
