"""Lanes and speed limits of a SUMO edge from the street class of its segment.

Barcelona's street graph names each segment's street type (``Carrer``, ``Avinguda``,
``Gran Via``, …) and OpenStreetMap gives a ``highway`` class; the same attributes that
the ``street_class`` β source reads (:func:`fleetwatch.information.beta_street_class`).
Every segment is two-way for the drones, so each direction gets the lanes below. The
table is documented in ``docs/traffic.md``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from fleetwatch.network import RoadNetwork

__all__ = ["DEFAULT_PROFILE", "STREET_PROFILES", "StreetProfile", "street_profiles"]


@dataclass(frozen=True)
class StreetProfile:
    """Lanes per direction and speed limit of a street class.

    Attributes
    ----------
    lanes
        Lanes in each direction (at least 1).
    speed_kmh
        Speed limit in km/h.
    """

    lanes: int
    speed_kmh: float

    @property
    def speed_mps(self) -> float:
        """Speed limit in metres per second."""
        return self.speed_kmh / 3.6


STREET_PROFILES: dict[str, StreetProfile] = {
    # Barcelona street types. The city limit is 50 km/h; the wide avenues have the most
    # lanes; passages and alleys are 30 km/h single-lane streets.
    "gran via": StreetProfile(3, 50.0),
    "avinguda": StreetProfile(3, 50.0),
    "ronda": StreetProfile(3, 50.0),
    "passeig": StreetProfile(3, 50.0),
    "rambla": StreetProfile(2, 50.0),
    "travessera": StreetProfile(2, 50.0),
    "via": StreetProfile(2, 50.0),
    "carrer": StreetProfile(2, 50.0),
    "plaça": StreetProfile(2, 50.0),
    "baixada": StreetProfile(1, 30.0),
    "carreró": StreetProfile(1, 30.0),
    "passatge": StreetProfile(1, 30.0),
    "moll": StreetProfile(1, 30.0),
    # OpenStreetMap highway classes (urban values).
    "motorway": StreetProfile(3, 80.0),
    "trunk": StreetProfile(3, 70.0),
    "primary": StreetProfile(2, 50.0),
    "secondary": StreetProfile(2, 50.0),
    "tertiary": StreetProfile(1, 50.0),
    "unclassified": StreetProfile(1, 50.0),
    "residential": StreetProfile(1, 30.0),
    "living_street": StreetProfile(1, 20.0),
    "service": StreetProfile(1, 20.0),
    "pedestrian": StreetProfile(1, 10.0),
}
"""Lanes per direction and speed limit by street class (lower case)."""

DEFAULT_PROFILE = StreetProfile(1, 50.0)
"""Profile of a segment without a class or with an unknown one (a one-lane 50 km/h street)."""


def _class_of(value: object) -> str:
    text = str(value).strip().lower()
    # osmnx keeps a list of classes for merged ways, e.g. "['primary', 'secondary']":
    # the first named class decides.
    return text.strip("[]").split(",")[0].strip().strip("'\"")


def street_profiles(
    network: RoadNetwork,
    *,
    attribute: str | None = None,
    table: Mapping[str, StreetProfile] | None = None,
    default: StreetProfile = DEFAULT_PROFILE,
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.float64]]:
    """Lanes per direction and speed limit (m/s) of every segment.

    Parameters
    ----------
    network
        The road network.
    attribute
        Segment attribute holding the class; by default ``street_type``, else ``highway``.
    table
        Class → profile (default :data:`STREET_PROFILES`).
    default
        Profile of unknown classes and of networks without a class attribute.

    Returns
    -------
    lanes, speed_mps
        One entry per segment.
    """
    profiles = table if table is not None else STREET_PROFILES
    attr = attribute or next((a for a in ("street_type", "highway") if a in network.seg_attrs), None)
    n = network.n_segments
    if attr is None or attr not in network.seg_attrs:
        return np.full(n, default.lanes, dtype=np.int64), np.full(n, default.speed_mps)
    chosen = [profiles.get(_class_of(c), default) for c in network.seg_attrs[attr]]
    lanes = np.array([p.lanes for p in chosen], dtype=np.int64)
    speed = np.array([p.speed_mps for p in chosen], dtype=np.float64)
    return lanes, speed
