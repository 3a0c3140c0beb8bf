"""Online β learning (the paper's future work): update β per segment from what the fleet sees.

Each time a drone scans segment ``s`` in interval ``k₂`` after an earlier scan in interval
``k₁ < k₂``, the change of the observed value (by default the segment's flow, the VKT
quantity behind the traffic β, :mod:`fleetwatch.traffic.beta`) over the gap is one
sample of how fast the segment's state drifts. Per segment the learner keeps

    D̂_s = Σ (y₂ − y₁)² / Σ (t₂ − t₁)        (a random-walk diffusion rate, pooled)

over its ``n_s`` pairs. The observed β is ``β̂_s = c · sqrt(D̂_s)``, with ``c`` chosen so
that over the observed segments the length-weighted mean of ``β̂`` equals that of the
prior (learning reshapes β, it does not rescale the reward); it is then shrunk toward
the prior with ``κ`` pseudo-pairs:

    β_s = (n_s · β̂_s + κ · β⁰_s) / (n_s + κ).

Pairs within one interval are skipped (both scans see the same interval mean, so their
change says nothing about drift). :func:`information_with_beta` rebuilds the
simulator's :class:`~fleetwatch.information.InformationModel` with the learned β and
the same saturation time.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from fleetwatch.information import InformationModel
from fleetwatch.traffic._sumo import TrafficError
from fleetwatch.traffic.data import TrafficData

__all__ = ["DEFAULT_KAPPA", "OnlineBeta", "information_with_beta", "scan_value", "segment_values"]

FloatArray = npt.NDArray[np.float64]

DEFAULT_KAPPA = 3.0
"""Prior strength of the shrinkage, in pairs of scans."""

_VARIABLES = ("flow", "speed", "density")


def segment_values(truth: TrafficData, variable: str = "flow") -> FloatArray:
    """``(n_intervals, n_segments)`` value of ``variable`` per segment (both directions).

    Flow and density add the two directions; speed is their VKT-weighted mean (the
    plain mean where the segment is empty).
    """
    if variable == "flow":
        return np.asarray(truth.flow_veh_h[:, 0::2] + truth.flow_veh_h[:, 1::2], dtype=np.float64)
    if variable == "density":
        return np.asarray(truth.density_veh_km[:, 0::2] + truth.density_veh_km[:, 1::2], dtype=np.float64)
    if variable == "speed":
        w0, w1 = truth.vkt_km[:, 0::2], truth.vkt_km[:, 1::2]
        v0, v1 = truth.speed_mps[:, 0::2], truth.speed_mps[:, 1::2]
        tot = w0 + w1
        mean = np.divide(w0 * v0 + w1 * v1, tot, out=(v0 + v1) / 2.0, where=tot > 0)
        return np.asarray(mean, dtype=np.float64)
    raise TrafficError(f"unknown observed variable {variable!r}; use one of {', '.join(_VARIABLES)}")


def scan_value(truth: TrafficData, segment: int, t_s: float, variable: str = "flow") -> float:
    """What a drone scanning ``segment`` at time ``t_s`` observes of ``variable``.

    The value of the recording interval holding ``t_s`` (the last one after the
    horizon). A simulator feeds these to :meth:`OnlineBeta.observe` at every scan.
    """
    k = min(max(int(t_s // truth.interval_s), 0), truth.n_intervals - 1)
    return float(segment_values(truth, variable)[k, int(segment)])


class OnlineBeta:
    """Per-segment β learned from scans, shrunk toward a prior β.

    Parameters
    ----------
    prior_beta
        The β the run starts with (one per segment).
    length_m
        Segment lengths ω (weights of the scale match).
    interval_s
        Length of an observation interval (s): pairs closer than this are skipped.
    kappa
        Prior strength in pairs (non-negative).
    """

    def __init__(
        self,
        prior_beta: npt.ArrayLike,
        length_m: npt.ArrayLike,
        *,
        interval_s: float = 60.0,
        kappa: float = DEFAULT_KAPPA,
    ) -> None:
        self.prior = np.asarray(prior_beta, dtype=np.float64).copy()
        self.length_m = np.asarray(length_m, dtype=np.float64)
        if self.prior.shape != self.length_m.shape:
            raise TrafficError("give one prior β and one length per segment")
        if kappa < 0 or not interval_s > 0:
            raise TrafficError("kappa must be non-negative and interval_s positive")
        self.kappa = float(kappa)
        self.interval_s = float(interval_s)
        n = self.prior.shape[0]
        self.last_value = np.full(n, np.nan)
        self.last_time = np.full(n, -np.inf)
        self.sum_sq = np.zeros(n)
        self.sum_dt = np.zeros(n)
        self.pairs = np.zeros(n, dtype=np.int64)

    def observe(self, segment: int, t_s: float, value: float) -> None:
        """Take one scan: segment ``segment`` had ``value`` at time ``t_s``."""
        s = int(segment)
        dt = t_s - self.last_time[s]
        if dt < 0:
            raise TrafficError("observations must come in time order")
        if np.isfinite(self.last_time[s]) and dt < self.interval_s:
            return  # same interval: keep the first scan as the pair's start
        if np.isfinite(self.last_time[s]):
            self.sum_sq[s] += (value - self.last_value[s]) ** 2
            self.sum_dt[s] += dt
            self.pairs[s] += 1
        self.last_value[s] = value
        self.last_time[s] = t_s

    def observe_many(self, segments: npt.ArrayLike, t_s: npt.ArrayLike, values: npt.ArrayLike) -> None:
        """Take scans in time order (arrays of equal length)."""
        for s, t, v in zip(
            np.asarray(segments), np.asarray(t_s, dtype=float), np.asarray(values, dtype=float), strict=True
        ):
            self.observe(int(s), float(t), float(v))

    def beta(self) -> FloatArray:
        """The current β per segment (the prior where nothing was learned)."""
        seen = self.pairs > 0
        if not seen.any():
            return self.prior.copy()
        rate = np.sqrt(np.divide(self.sum_sq, self.sum_dt, out=np.zeros_like(self.sum_sq), where=seen))
        w = self.length_m[seen]
        scale_num = float(np.sum(w * self.prior[seen]))
        scale_den = float(np.sum(w * rate[seen]))
        if not scale_den > 0:
            return self.prior.copy()
        observed = rate * (scale_num / scale_den)
        n = self.pairs.astype(np.float64)
        out = np.where(seen, (n * observed + self.kappa * self.prior) / (n + self.kappa), self.prior)
        return np.asarray(out, dtype=np.float64)


def information_with_beta(info: InformationModel, beta: npt.ArrayLike) -> InformationModel:
    """``info`` with β replaced, keeping each segment's saturation time ``R^max / (β ω)``.

    This is how a simulator step applies learned β: the next rewards use the new rate
    and cap; past rewards are not changed.
    """
    b = np.asarray(beta, dtype=np.float64)
    if b.shape != info.beta.shape or not np.all(np.isfinite(b)) or np.any(b < 0):
        raise TrafficError("learned β must be finite, non-negative and one per segment")
    rate = info.beta * info.length_m
    tau = np.divide(info.r_max, rate, out=np.zeros_like(rate), where=rate > 0)
    tau_default = float(np.median(tau[rate > 0])) if np.any(rate > 0) else 0.0
    tau = np.where(rate > 0, tau, tau_default)
    return InformationModel(beta=b.copy(), length_m=info.length_m, r_max=b * info.length_m * tau)
