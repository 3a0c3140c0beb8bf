"""Zone-based demand: a gravity model between zone centroids.

Parcels in a city do not start and end anywhere: they leave from shops, depots and
offices and go to a limited set of busy places. The model below gives that structure
with few, documented assumptions (reasoning in ``docs/simulation.md``):

1. **Zones.** The network's nodes are grouped into ``demand.n_zones`` zones by k-means
   on their coordinates (seeded, k-means++ start); each zone is represented by its
   *centroid node*, the node closest to the zone's mean position. Orders start and end
   at centroid nodes.
2. **Attraction.** Zone ``z`` has weight ``A_z = a(c_z) · exp(-r_z / L)``: ``a`` is the
   seeded, spatially smooth log-normal activity field of the dispersed model (same
   ``activity_sigma`` and ``activity_correlation_m``) at the centroid, ``r_z`` the
   centroid's distance from the network's centre (mean node position) and ``L =
   demand.centre_decay_m`` the length of an exponential density decay (Clark's
   law of urban densities): a dense centre and quieter edges.
3. **Gravity with deterrence.** An order goes from zone ``i`` to zone ``j ≠ i`` with
   probability ``∝ A_i · A_j · exp(-d_ij / d0)``, ``d_ij`` the shortest road distance
   between the centroid nodes and ``d0 = demand.zone_deterrence_m``. Pairs outside the
   trip band ``[min_trip_m, max_trip_m]`` get no weight (a drone's delivery range);
   when no pair lies in the band (a tiny network) the band is ignored.
4. **Arrivals.** Release times follow the paper's Poisson process (rate
   ``demand.order_rate_per_s``), exactly as in the dispersed model.

:func:`zone_model` returns the zones and the OD probabilities so that the demand's
concentration can be measured (:func:`top_zone_share`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.cluster.vq import kmeans2

from fleetwatch._errors import ConfigError
from fleetwatch.network import RoadNetwork
from fleetwatch.params import DemandParams
from fleetwatch.sim.demand import activity_field

__all__ = ["ZoneModel", "top_zone_share", "zone_model", "zone_orders"]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class ZoneModel:
    """Zones of a network and the gravity model's origin–destination probabilities.

    Attributes
    ----------
    centroid
        Centroid node (internal index) of each zone, shape ``(Z,)``.
    attraction
        Attraction weight ``A_z`` of each zone (sums to 1).
    od_prob
        ``(Z, Z)`` probability that an order goes from zone ``i`` to zone ``j``
        (zero diagonal, sums to 1).
    """

    centroid: IntArray
    attraction: FloatArray
    od_prob: FloatArray

    @property
    def n_zones(self) -> int:
        """Number of zones."""
        return int(self.centroid.shape[0])


def _zone_centroids(network: RoadNetwork, n_zones: int, rng: np.random.Generator) -> IntArray:
    """Distinct centroid nodes of ``n_zones`` k-means zones (fewer if nodes coincide)."""
    xy = np.asarray(network.xy, dtype=np.float64)
    k = min(n_zones, network.n_nodes)
    centres, _ = kmeans2(xy, k, minit="++", seed=rng)
    # The node nearest each zone centre; two centres may share a node on a tiny network.
    d2 = ((xy[None, :, :] - centres[:, None, :]) ** 2).sum(axis=2)
    nodes = np.argmin(d2, axis=1)
    _, first = np.unique(nodes, return_index=True)
    return np.asarray(nodes[np.sort(first)], dtype=np.int64)


def zone_model(network: RoadNetwork, demand: DemandParams, rng: np.random.Generator) -> ZoneModel:
    """Build the zones, their attraction and the gravity OD probabilities (module docstring).

    Parameters
    ----------
    network
        The road network.
    demand
        Demand parameters (``n_zones``, ``centre_decay_m``, ``zone_deterrence_m``, the
        activity field's ``activity_sigma`` and ``activity_correlation_m``, the trip band).
    rng
        The demand's generator; the zones and the field are drawn from it.

    Returns
    -------
    ZoneModel
        Centroid nodes, attraction weights and OD probabilities.
    """
    centroid = _zone_centroids(network, demand.n_zones, rng)
    act = activity_field(
        network, rng, sigma=demand.activity_sigma, correlation_m=demand.activity_correlation_m
    )
    xy = np.asarray(network.xy, dtype=np.float64)
    r = np.hypot(*(xy[centroid] - xy.mean(axis=0)).T)
    attraction = act[centroid] * np.exp(-r / demand.centre_decay_m)
    attraction = attraction / attraction.sum()
    sp = network.shortest_paths
    dist = np.stack([sp.row_m(int(c))[centroid] for c in centroid])
    weight = np.outer(attraction, attraction) * np.exp(-dist / demand.zone_deterrence_m)
    np.fill_diagonal(weight, 0.0)
    weight[~np.isfinite(dist)] = 0.0
    band = (dist >= demand.min_trip_m) & (dist <= demand.max_trip_m)
    if (weight * band).sum() > 0.0:
        weight = weight * band
    total = weight.sum()
    if total <= 0.0:
        raise ConfigError(
            "demand.n_zones: fewer than two reachable zones on this network; "
            "raise demand.n_zones or use demand.model = 'dispersed'"
        )
    return ZoneModel(centroid=centroid, attraction=attraction, od_prob=weight / total)


def zone_orders(
    network: RoadNetwork, demand: DemandParams, rng: np.random.Generator
) -> tuple[FloatArray, IntArray, IntArray, ZoneModel]:
    """Draw ``n_parcels`` orders from the zone model.

    Returns
    -------
    release_s, origin, destination
        Release times (Poisson process) and origin/destination nodes (internal indices).
    model
        The zone model the trips were drawn from.
    """
    n = demand.n_parcels
    release = np.cumsum(rng.exponential(1.0 / demand.order_rate_per_s, size=n)).astype(np.float64)
    model = zone_model(network, demand, rng)
    z = model.n_zones
    pair = rng.choice(z * z, size=n, p=model.od_prob.ravel())
    origin = model.centroid[pair // z]
    destination = model.centroid[pair % z]
    return release, origin.astype(np.int64), destination.astype(np.int64), model


def top_zone_share(model: ZoneModel, origin: IntArray, destination: IntArray, top: float = 0.1) -> float:
    """Share of trips with an end in the ``top`` fraction of zones by attraction.

    Parameters
    ----------
    model
        The zone model the trips were drawn from.
    origin, destination
        Trip ends (internal node indices, centroid nodes of ``model``).
    top
        Fraction of zones counted as "top" (at least one zone).

    Returns
    -------
    float
        Fraction of trips whose origin or destination is a top zone's centroid.
    """
    k = max(1, round(top * model.n_zones))
    best = model.centroid[np.argsort(-model.attraction, kind="stable")[:k]]
    hit = np.isin(origin, best) | np.isin(destination, best)
    return float(hit.mean()) if hit.size else 0.0
