"""Seeded car demand: trips between nodes with a peak that moves traffic in time and space.

Off-peak, trips start at a constant rate ``trips_per_km_h × network km`` with both ends
drawn ∝ a smooth *activity* field ``a`` (as the parcel demand,
:func:`fleetwatch.sim.demand.activity_field`). On top comes a Gaussian peak: the rate is

    λ(t) = λ₀ · (1 + (F − 1) · exp(−½ ((t − t_p) / w)²)),

and the extra peak trips run from a *home* field ``h`` to a *work* field ``k`` (two more
independent fields): a trip at time ``t`` is a commute with probability
``(λ(t) − λ₀) / λ(t)``. So the peak loads other streets than the background, and the
traffic state changes in both time and space. Counts per second are Poisson, ends
at least ``min_trip_m`` apart (straight line), routed on the fastest path at the speed
limits (:mod:`fleetwatch.traffic.routes`). Every draw comes from one generator seeded
with the study seed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from fleetwatch.network import RoadNetwork
from fleetwatch.sim.demand import activity_field
from fleetwatch.traffic._sumo import TrafficError
from fleetwatch.traffic.bridge import arc_edge_id
from fleetwatch.traffic.settings import TrafficParams

__all__ = ["Trips", "demand_rate", "make_trips", "write_trips"]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Trips:
    """Car trips sorted by departure (drone clock; negative during the warm-up).

    Attributes
    ----------
    depart_s
        Departure time (s).
    origin, destination
        Trip end nodes (distinct).
    commute
        Whether the trip belongs to the peak (home → work).
    """

    depart_s: FloatArray
    origin: IntArray
    destination: IntArray
    commute: npt.NDArray[np.bool_]

    @property
    def n(self) -> int:
        """Number of trips."""
        return int(self.depart_s.shape[0])


def demand_rate(t_s: npt.ArrayLike, params: TrafficParams, network_km: float) -> FloatArray:
    """Trips started per second at drone time(s) ``t_s`` (the peak profile λ(t))."""
    t = np.asarray(t_s, dtype=np.float64)
    base = params.trips_per_km_h * network_km / 3600.0
    bump = np.exp(-0.5 * ((t - params.peak_centre_s) / params.peak_sigma_s) ** 2)
    return np.asarray(base * (1.0 + (params.peak_factor - 1.0) * bump), dtype=np.float64)


def _draw_ends(
    network: RoadNetwork, rng: np.random.Generator, p_from: FloatArray, p_to: FloatArray, n: int, min_m: float
) -> tuple[IntArray, IntArray]:
    o = rng.choice(network.n_nodes, size=n, p=p_from)
    d = rng.choice(network.n_nodes, size=n, p=p_to)
    # Redraw destinations too close to their origin; a bounded number of rounds keeps the
    # draw deterministic and finite, and the few left over (tiny networks) take the
    # farthest node instead.
    for _ in range(50):
        bad = np.flatnonzero(np.hypot(*(network.xy[o] - network.xy[d]).T) < max(min_m, 1e-9))
        if bad.size == 0:
            break
        d[bad] = rng.choice(network.n_nodes, size=bad.size, p=p_to)
    bad = np.flatnonzero(np.hypot(*(network.xy[o] - network.xy[d]).T) < max(min_m, 1e-9))
    for k in bad:
        d[k] = int(np.argmax(np.hypot(*(network.xy - network.xy[o[k]]).T)))
    return o.astype(np.int64), d.astype(np.int64)


def make_trips(network: RoadNetwork, params: TrafficParams) -> Trips:
    """Draw the car trips of a study (warm-up and horizon), seeded by ``params.seed``.

    Parameters
    ----------
    network
        The road network.
    params
        Demand parameters (rate, peak, activity fields, seed).

    Returns
    -------
    Trips
        Sorted by departure time.
    """
    rng = np.random.default_rng(params.seed)
    kw = {"sigma": params.activity_sigma, "correlation_m": params.activity_correlation_m}
    fields = [activity_field(network, rng, **kw) for _ in range(3)]
    activity, home, work = (f / f.sum() for f in fields)
    km = float(network.seg_length_m.sum()) / 1000.0
    t0 = np.arange(-params.warmup_s, params.horizon_s, 1.0)
    lam = demand_rate(t0 + 0.5, params, km)
    counts = rng.poisson(lam)
    depart = np.repeat(t0, counts) + rng.random(int(counts.sum()))
    base = params.trips_per_km_h * km / 3600.0
    p_commute = (demand_rate(depart, params, km) - base) / demand_rate(depart, params, km)
    commute = rng.random(depart.shape[0]) < p_commute
    o = np.empty(depart.shape[0], dtype=np.int64)
    d = np.empty(depart.shape[0], dtype=np.int64)
    for mask, pf, pt in ((~commute, activity, activity), (commute, home, work)):
        o[mask], d[mask] = _draw_ends(network, rng, pf, pt, int(mask.sum()), params.min_trip_m)
    order = np.argsort(depart, kind="stable")
    return Trips(depart_s=depart[order], origin=o[order], destination=d[order], commute=commute[order])


def write_trips(trips: Trips, routes: Sequence[IntArray], path: str | Path, *, offset_s: float) -> Path:
    """Write ``trips`` with their ``routes`` (arc sequences) as a SUMO route file.

    SUMO time = drone time + ``offset_s``. Each car is a ``vehicle`` with its route.
    """
    if len(routes) != trips.n:
        raise TrafficError(f"{trips.n} trips but {len(routes)} routes")
    p = Path(path)
    lines = ['<?xml version="1.0" encoding="UTF-8"?>', "<routes>"]
    # Drivers keep to 80–100 % of the limit: the recorded speeds never exceed the limit,
    # which the physical checks on the truth rely on.
    lines.append('    <vType id="car" vClass="passenger" speedFactor="normc(0.95,0.05,0.8,1.0)"/>')
    for k in range(trips.n):
        edges = " ".join(arc_edge_id(int(a)) for a in routes[k])
        lines.append(
            f'    <vehicle id="c{k}" type="car" depart="{trips.depart_s[k] + offset_s:.2f}" '
            f'departLane="best" departSpeed="max"><route edges="{edges}"/></vehicle>'
        )
    lines.append("</routes>")
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return p
