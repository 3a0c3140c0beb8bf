"""Traffic-map estimators: what the fleet believes each arc's state is, from its scans.

Each estimator keeps one value per arc (a speed or a density) and takes the scans of a
recording interval at a time; ``docs/traffic.md`` gives the model and its defaults.

- :class:`RelaxationEstimator` — the last observation, relaxing exponentially toward
  the historical mean with age: ``x̂(t) = m + (y − m) · exp(−(t − t_obs) / τ)``; the
  historical mean where nothing was seen yet.
- :class:`KalmanEstimator` — per arc an AR(1) deviation from the historical mean,
  ``x_{k+1} = φ x_k + w`` with ``φ = exp(−Δ/τ)`` and stationary variance ``σ²``, so
  ``Var w = σ² (1 − φ²)``; a scan is ``y = x + v``, ``Var v = r``. Spatial smoothing: an
  observed arc ``a`` also gives each unobserved neighbour ``n`` (arcs upstream and
  downstream of it) the pseudo-observation ``ρ (σ_n / σ_a) y_a`` with variance
  ``σ_n² (1 − ρ²) + ρ² (σ_n / σ_a)² r`` — the Gaussian conditional of ``n`` given ``a``
  for a correlation ``ρ`` between neighbours (treated as independent of ``n``'s own
  information: an approximation that slightly overweights repeated neighbours).

:func:`calibrate_prior` estimates ``m``, ``σ²``, ``τ`` and ``ρ`` from a recorded history.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from fleetwatch.network import RoadNetwork
from fleetwatch.traffic._sumo import TrafficError

__all__ = [
    "KalmanEstimator",
    "RelaxationEstimator",
    "VariablePrior",
    "arc_neighbours",
    "calibrate_prior",
]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

# Relative floor of the observation variance: a noise-free scan still leaves a sliver
# of uncertainty, which keeps the information-form update finite.
_R_FLOOR = 1e-6


@dataclass(frozen=True)
class VariablePrior:
    """Historical statistics of one traffic variable per arc.

    Attributes
    ----------
    mean, var
        Historical mean and variance per arc.
    tau_s
        Decorrelation time of deviations from the mean (s).
    rho
        Correlation of deviations between neighbouring arcs.
    """

    mean: FloatArray
    var: FloatArray
    tau_s: float
    rho: float


def arc_neighbours(network: RoadNetwork) -> tuple[IntArray, IntArray]:
    """Pairs ``(a, n)`` of neighbouring arcs: ``n`` enters ``a``'s tail or leaves its head.

    An arc's own reverse is not its neighbour (it is the other direction of the same
    street, which a scan observes directly).
    """
    tail, head = network.arc_tail, network.arc_head
    src: list[IntArray] = []
    dst: list[IntArray] = []
    ptr, out = network.out_indptr, network.out_arcs
    for a in range(network.n_arcs):
        down = out[ptr[head[a]] : ptr[head[a] + 1]]
        up = out[ptr[tail[a]] : ptr[tail[a] + 1]] ^ 1  # reverses of arcs leaving the tail enter it
        nb = np.concatenate([down, up])
        nb = nb[(nb // 2) != (a // 2)]
        src.append(np.full(nb.shape[0], a, dtype=np.int64))
        dst.append(nb.astype(np.int64))
    return np.concatenate(src), np.concatenate(dst)


def calibrate_prior(
    values: npt.ArrayLike, interval_s: float, neighbours: tuple[IntArray, IntArray]
) -> VariablePrior:
    """Historical mean, variance, decorrelation time and neighbour correlation.

    Parameters
    ----------
    values
        ``(n_intervals, n_arcs)`` history of the variable.
    interval_s
        Interval length (s).
    neighbours
        Arc pairs from :func:`arc_neighbours`.

    Returns
    -------
    VariablePrior
        ``τ = −Δ / ln φ`` from the pooled lag-1 autocorrelation ``φ`` of the deviations
        (clipped to [0.01, 0.999]); ``ρ`` the pooled correlation of standardised
        deviations over neighbour pairs (clipped to [0, 0.95]).
    """
    x = np.asarray(values, dtype=np.float64)
    if x.ndim != 2 or x.shape[0] < 2:
        raise TrafficError("calibrating a prior needs a history of at least two intervals")
    mean = x.mean(axis=0)
    dev = x - mean
    var = dev.var(axis=0)
    den = float(np.sum(dev[:-1] ** 2))
    phi = float(np.sum(dev[:-1] * dev[1:]) / den) if den > 0 else 0.01
    phi = min(max(phi, 0.01), 0.999)
    tau = -interval_s / np.log(phi)
    sd = np.sqrt(var)
    z = np.divide(dev, sd, out=np.zeros_like(dev), where=sd > 0)
    a, n = neighbours
    ok = (sd[a] > 0) & (sd[n] > 0)
    rho = float(np.mean(z[:, a[ok]] * z[:, n[ok]])) if ok.any() else 0.0
    return VariablePrior(mean=mean, var=var, tau_s=float(tau), rho=min(max(rho, 0.0), 0.95))


class RelaxationEstimator:
    """Last observation relaxing toward the historical mean with time constant ``tau_s``.

    Parameters
    ----------
    mean
        Historical mean per arc.
    tau_s
        Relaxation time constant (s, positive).
    """

    def __init__(self, mean: npt.ArrayLike, tau_s: float) -> None:
        if not tau_s > 0:
            raise TrafficError(f"relaxation time constant must be positive, got {tau_s}")
        self.mean = np.asarray(mean, dtype=np.float64).copy()
        self.tau_s = float(tau_s)
        self.last_value = self.mean.copy()
        self.last_time = np.full(self.mean.shape[0], -np.inf)

    def observe(self, arcs: npt.ArrayLike, values: npt.ArrayLike, t_s: npt.ArrayLike) -> None:
        """Record observations (the latest per arc wins)."""
        a = np.asarray(arcs, dtype=np.int64)
        t = np.broadcast_to(np.asarray(t_s, dtype=np.float64), a.shape)
        order = np.argsort(t, kind="stable")
        a, v, t = a[order], np.asarray(values, dtype=np.float64)[order], t[order]
        newer = t >= self.last_time[a]
        # Fancy assignment keeps the last of repeated indices: the latest scan.
        self.last_value[a[newer]] = v[newer]
        self.last_time[a[newer]] = t[newer]

    def estimate(self, t_s: float) -> FloatArray:
        """The map at time ``t_s``."""
        age = np.maximum(t_s - self.last_time, 0.0)
        w = np.exp(-age / self.tau_s)
        return np.asarray(self.mean + (self.last_value - self.mean) * w, dtype=np.float64)


class KalmanEstimator:
    """Per-arc AR(1) Kalman filter around the historical mean, with neighbour smoothing.

    Parameters
    ----------
    prior
        Historical mean, variance, τ and neighbour correlation ρ.
    interval_s
        Time step Δ (s).
    neighbours
        Arc pairs ``(a, n)`` for the spatial smoothing, or ``None`` for none.
    noise_var
        Observation noise variance ``r`` (0: exact scans).
    """

    def __init__(
        self,
        prior: VariablePrior,
        interval_s: float,
        *,
        neighbours: tuple[IntArray, IntArray] | None = None,
        noise_var: float = 0.0,
    ) -> None:
        self.prior = prior
        self.phi = float(np.exp(-interval_s / prior.tau_s))
        self.var = np.maximum(prior.var, 1e-12)
        self.q = self.var * (1.0 - self.phi**2)
        self.r = np.maximum(float(noise_var), _R_FLOOR * self.var)
        self.neighbours = neighbours
        self.x = np.zeros(prior.mean.shape[0])
        self.p = self.var.copy()

    def predict(self) -> None:
        """Advance the state by one interval."""
        self.x *= self.phi
        self.p = self.phi**2 * self.p + self.q

    def _update(self, arcs: IntArray, y: FloatArray, r: FloatArray) -> None:
        n = self.x.shape[0]
        info = np.bincount(arcs, 1.0 / r, minlength=n)
        info_y = np.bincount(arcs, y / r, minlength=n)
        seen = info > 0
        prec = 1.0 / self.p[seen] + info[seen]
        self.x[seen] = (self.x[seen] / self.p[seen] + info_y[seen]) / prec
        self.p[seen] = 1.0 / prec

    def observe(self, arcs: npt.ArrayLike, values: npt.ArrayLike) -> None:
        """Update with the observations of the current interval."""
        a = np.asarray(arcs, dtype=np.int64)
        if a.size == 0:
            return
        y = np.asarray(values, dtype=np.float64) - self.prior.mean[a]
        self._update(a, y, self.r[a])
        if self.neighbours is None or self.prior.rho <= 0:
            return
        src, dst = self.neighbours
        observed = np.zeros(self.x.shape[0], dtype=bool)
        observed[a] = True
        # One deviation per observed arc (the mean of its scans this interval).
        cnt = np.bincount(a, minlength=self.x.shape[0])
        ybar = np.bincount(a, y, minlength=self.x.shape[0]) / np.maximum(cnt, 1)
        use = observed[src] & ~observed[dst]
        s, d = src[use], dst[use]
        rho = self.prior.rho
        ratio = np.sqrt(self.var[d] / self.var[s])
        y_nb = rho * ratio * ybar[s]
        r_nb = self.var[d] * (1.0 - rho**2) + rho**2 * ratio**2 * self.r[s]
        self._update(d, y_nb, np.maximum(r_nb, _R_FLOOR * self.var[d]))

    def estimate(self) -> FloatArray:
        """The current map (historical mean plus the filtered deviation)."""
        return np.asarray(self.prior.mean + self.x, dtype=np.float64)
