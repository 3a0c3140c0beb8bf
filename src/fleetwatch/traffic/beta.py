"""β from simulated traffic: uncertainty growth from traffic volume and VKT variability.

The paper estimates β "from real traffic data related to the average traffic volume and
the temporal variability of vehicle kilometers traveled". It names the two ingredients,
not the formula; fleetwatch takes, per segment ``s`` (both directions pooled):

- the flow ``q_{s,k} = VKT_{s,k} / (ω_s · Δ)`` (cars per hour) of interval ``k``;
- the volume ``m_s = mean_k q_{s,k}``;
- the variability ``σ_s = sqrt(mean_k (q_{s,k+1} − q_{s,k})²)``, the typical change of the
  flow from one interval to the next (VKT change per km of road per interval);
- ``g_s = sqrt(m_s · σ_s)``, their geometric mean (cars per hour): both a busy street
  and a changing one accumulate uncertainty faster, and neither alone decides;
- ``β_s = base · max(g_s / ḡ, f_min)``, with ``ḡ`` the length-weighted mean of ``g``, so
  the length-weighted mean of β is about ``base`` (the other β sources' scale) and a
  street without cars keeps a small ``f_min`` share (its state can still change).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt

from fleetwatch.information import DEFAULT_BETA
from fleetwatch.network import RoadNetwork
from fleetwatch.traffic._sumo import TrafficError
from fleetwatch.traffic.data import TrafficData, load_traffic

__all__ = ["DEFAULT_MIN_FACTOR", "beta_from_traffic", "beta_from_traffic_data", "traffic_variability"]

FloatArray = npt.NDArray[np.float64]

DEFAULT_MIN_FACTOR = 0.05
"""Smallest β of a segment, as a share of the base β (a street without cars)."""


def traffic_variability(truth: TrafficData) -> tuple[FloatArray, FloatArray]:
    """Volume ``m_s`` and variability ``σ_s`` of every segment's flow (cars per hour).

    Returns
    -------
    volume, variability
        One value per segment: mean flow and RMS change of the flow between consecutive
        intervals.
    """
    seg_len_km = (truth.length_m[0::2] + truth.length_m[1::2]) / 2000.0
    hours = truth.interval_s / 3600.0
    with np.errstate(invalid="ignore", divide="ignore"):
        q = np.where(
            seg_len_km > 0, truth.segment_vkt_km() / (np.where(seg_len_km > 0, seg_len_km, 1.0) * hours), 0.0
        )
    volume = q.mean(axis=0)
    variability = (
        np.sqrt(np.mean(np.diff(q, axis=0) ** 2, axis=0)) if truth.n_intervals > 1 else np.zeros_like(volume)
    )
    return np.asarray(volume, dtype=np.float64), np.asarray(variability, dtype=np.float64)


def beta_from_traffic_data(
    truth: TrafficData,
    length_m: npt.ArrayLike,
    *,
    base: float = DEFAULT_BETA,
    min_factor: float = DEFAULT_MIN_FACTOR,
) -> FloatArray:
    """β per segment from a recorded truth (module docstring).

    Parameters
    ----------
    truth
        The recorded traffic.
    length_m
        Segment lengths ω (the length weights of the normalisation).
    base
        Base β: the length-weighted mean before the floor.
    min_factor
        Floor of β as a share of ``base``.

    Returns
    -------
    numpy.ndarray
        β per segment.
    """
    omega = np.asarray(length_m, dtype=np.float64)
    if omega.shape != (truth.n_segments,):
        raise TrafficError(
            f"the traffic has {truth.n_segments} segments but the network {omega.shape[0]}; "
            "build the traffic on the run's network"
        )
    volume, variability = traffic_variability(truth)
    g = np.sqrt(volume * variability)
    g_bar = float(np.sum(omega * g) / np.sum(omega))
    if not g_bar > 0:
        raise TrafficError("the traffic has no cars on any segment; build it with a positive demand")
    return np.asarray(base * np.maximum(g / g_bar, min_factor), dtype=np.float64)


def beta_from_traffic(network: RoadNetwork, path: str | Path, base: float = DEFAULT_BETA) -> FloatArray:
    """β source ``traffic:PATH``: β from the ``traffic.parquet`` of a built study.

    Parameters
    ----------
    network
        The run's network (the study must have been built on it).
    path
        The study folder or its ``traffic.parquet``.
    base
        Base β.
    """
    return beta_from_traffic_data(load_traffic(path), network.seg_length_m, base=base)
