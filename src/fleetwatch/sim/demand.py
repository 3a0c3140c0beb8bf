"""Parcel orders: release times and origin/destination nodes.

Three sources:

- **Zones (default, ``demand.model = "zones"``).** Orders between zone centroids drawn
  by a gravity model: see :mod:`fleetwatch.sim.zones`.
- **Dispersed (``demand.model = "dispersed"``).** Releases follow a Poisson process of rate
  ``demand.order_rate_per_s`` (exponential gaps, first order after the first gap).
  Each node gets an *activity* weight ``w = exp(σ z)`` where ``z`` is a seeded,
  spatially smooth Gaussian field (random Fourier features, squared-exponential
  correlation of length ``demand.activity_correlation_m``); the paper's calibrated
  Aimsun mobility patterns are not public, and this gives busy and quiet districts.
  The origin is drawn with probability ∝ ``w``; the destination ∝ ``w`` among the nodes
  whose shortest distance from the origin lies in ``[min_trip_m, max_trip_m]``
  (1–3 km by default). When no node lies in that band (a small network) the
  destination is drawn among the nodes at least half as far as the farthest node.
- **CSV** (``demand.od_csv``): columns ``origin,destination,release_s`` with original
  node ids. Rows are sorted by release time (stable); the first ``n_parcels`` are used
  (all of them when the file has fewer).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from fleetwatch._errors import ConfigError
from fleetwatch.network import RoadNetwork
from fleetwatch.params import DemandParams

__all__ = ["Orders", "activity_field", "make_orders", "orders_from_csv", "synthetic_orders"]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]

_N_FEATURES = 256


@dataclass(frozen=True)
class Orders:
    """Parcels of a run, sorted by release time (parcel ``p`` is row ``p``).

    Attributes
    ----------
    release_s, origin, destination
        Release time (s), origin and destination node (internal indices).
    """

    release_s: FloatArray
    origin: IntArray
    destination: IntArray

    @property
    def n(self) -> int:
        """Number of parcels."""
        return int(self.release_s.shape[0])


def activity_field(
    network: RoadNetwork, rng: np.random.Generator, *, sigma: float, correlation_m: float
) -> FloatArray:
    """Positive activity weight per node (mean-one log-normal smooth field)."""
    xy = network.xy - network.xy.mean(axis=0)
    w = rng.normal(0.0, 1.0 / correlation_m, size=(_N_FEATURES, 2))
    phase = rng.uniform(0.0, 2.0 * np.pi, size=_N_FEATURES)
    amp = rng.normal(0.0, 1.0, size=_N_FEATURES)
    z = np.sqrt(2.0 / _N_FEATURES) * (np.cos(xy @ w.T + phase) @ amp)
    return np.asarray(np.exp(sigma * z - 0.5 * sigma**2), dtype=np.float64)


def synthetic_orders(network: RoadNetwork, demand: DemandParams, rng: np.random.Generator) -> Orders:
    """Draw ``n_parcels`` orders from the synthetic demand model (module docstring)."""
    n = demand.n_parcels
    release = np.cumsum(rng.exponential(1.0 / demand.order_rate_per_s, size=n))
    act = activity_field(
        network, rng, sigma=demand.activity_sigma, correlation_m=demand.activity_correlation_m
    )
    origin = rng.choice(network.n_nodes, size=n, p=act / act.sum()).astype(np.int64)
    sp = network.shortest_paths
    dest = np.empty(n, dtype=np.int64)
    for p in range(n):
        row = sp.row_m(int(origin[p]))
        ok = (row >= demand.min_trip_m) & (row <= demand.max_trip_m) & np.isfinite(row) & (row > 0)
        if not ok.any():
            far = np.max(row[np.isfinite(row)])
            ok = np.isfinite(row) & (row >= 0.5 * far) & (row > 0)
        cand = np.flatnonzero(ok)
        wc = act[cand]
        dest[p] = cand[rng.choice(cand.shape[0], p=wc / wc.sum())]
    return Orders(release_s=release.astype(np.float64), origin=origin, destination=dest)


def orders_from_csv(network: RoadNetwork, path: str | Path, n_parcels: int) -> Orders:
    """Read orders from a CSV of ``origin,destination,release_s`` (original node ids).

    Raises
    ------
    ConfigError
        Missing file or column, an unknown node id, a bad or negative time, or a parcel
        whose origin is its destination.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"demand.od_csv: file {p} not found; give a CSV of origin,destination,release_s")
    with p.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    if not rows or not {"origin", "destination", "release_s"} <= set(rows[0]):
        raise ConfigError(f"demand.od_csv: {p} needs a header origin,destination,release_s and rows")
    o, d, t = [], [], []
    for k, row in enumerate(rows, start=2):
        io, id_ = network.index_of(row["origin"]), network.index_of(row["destination"])
        if io is None or id_ is None:
            raise ConfigError(f"demand.od_csv: {p} line {k}: node id not in the network")
        if io == id_:
            raise ConfigError(f"demand.od_csv: {p} line {k}: origin equals destination")
        try:
            r = float(row["release_s"])
        except ValueError:
            raise ConfigError(f"demand.od_csv: {p} line {k}: release_s is not a number") from None
        if not (np.isfinite(r) and r >= 0):
            raise ConfigError(f"demand.od_csv: {p} line {k}: release_s must be finite and ≥ 0")
        o.append(io)
        d.append(id_)
        t.append(r)
    order = np.argsort(np.asarray(t), kind="stable")[:n_parcels]
    return Orders(
        release_s=np.asarray(t, dtype=np.float64)[order],
        origin=np.asarray(o, dtype=np.int64)[order],
        destination=np.asarray(d, dtype=np.int64)[order],
    )


def make_orders(network: RoadNetwork, demand: DemandParams, rng: np.random.Generator) -> Orders:
    """The run's orders: from ``demand.od_csv`` if set, else synthetic."""
    if demand.od_csv:
        return orders_from_csv(network, demand.od_csv, demand.n_parcels)
    if demand.model == "zones":
        from fleetwatch.sim.zones import zone_orders  # zones builds on this module's field

        release, origin, destination, _ = zone_orders(network, demand, rng)
        return Orders(release_s=release, origin=origin, destination=destination)
    return synthetic_orders(network, demand, rng)
