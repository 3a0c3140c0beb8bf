"""Traffic-map estimators: what the fleet believes each arc's state is, from its scans.

Each estimator keeps one value per arc (a speed or a density) and takes the scans of a
recording interval at a time; ``docs/traffic.md`` gives the model and its defaults.

- :class:`RelaxationEstimator` — the last observation, relaxing exponentially toward
  the historical mean with age: ``x̂(t) = m + (y − m) · exp(−(t − t_obs) / τ)``; the
  historical mean where nothing was seen yet.
- :class:`KalmanEstimator` — per arc a slow AR(1) deviation from the historical mean
  plus a fast, interval-to-interval fluctuation: the true value of interval ``k`` is
  ``m + x_k + e_k`` with ``x_{k+1} = φ x_k + w``, ``φ = exp(−Δ/τ)``, stationary
  ``Var x = σ²`` (so ``Var w = σ² (1 − φ²)``) and white ``Var e = σ_e²`` (signal cycles,
  platoons: what a one-minute mean of a street does not carry to the next minute).
  A scan is ``y = m + x_k + e_k + v`` with noise ``Var v = r``. The map shows, for an
  arc scanned in the current interval, the posterior of ``x_k + e_k`` (the scan itself
  when ``r = 0``), else the filtered slow state ``x̂``. Spatial smoothing: a scan of
  arc ``a`` is also a pseudo-observation of the slow state of each neighbour ``n`` (arcs
  upstream and downstream) not scanned in the interval. For slow states correlated by
  ``ρ`` the regression ``y_a = (ρ σ_a / σ_n) x_n + ε`` gives the observation
  ``ỹ = y_a σ_n / (ρ σ_a)`` of ``x_n`` with variance ``(Var y_a − ρ² σ_a²) σ_n² / (ρ σ_a)²``,
  exact against ``n``'s prior. The scan's standardised innovation is clipped to ±4
  first, and the pseudo-observations of several scanned neighbours of one arc are
  averaged and counted once (they share much of what they say).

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
# Largest standardised innovation a scan passes on to its neighbours.
_Z_CLIP = 4.0
# Smallest slow variance of an arc, as a share of the mean over arcs: an arc that was
# constant in the history (never a car) is not thereby known exactly today.
_VAR_FLOOR_SHARE = 0.01


@dataclass(frozen=True)
class VariablePrior:
    """Historical statistics of one traffic variable per arc.

    Attributes
    ----------
    mean
        Historical mean per arc.
    var
        Variance of the slow deviation ``x`` per arc.
    fast_var
        Variance of the fast fluctuation ``e`` per arc.
    tau_s
        Decorrelation time of the slow deviation (s).
    rho
        Correlation of slow deviations between neighbouring arcs.
    """

    mean: FloatArray
    var: FloatArray
    fast_var: FloatArray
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
    for a in range(network.n_arcs):
        down = network.arcs_out_of(int(head[a]))
        up = network.arcs_out_of(int(tail[a])) ^ 1  # reverses of arcs leaving the tail enter it
        nb = np.concatenate([down, up])
        nb = nb[(nb // 2) != (a // 2)]
        src.append(np.full(nb.shape[0], a, dtype=np.int64))
        dst.append(nb.astype(np.int64))
    return np.concatenate(src), np.concatenate(dst)


def calibrate_prior(
    values: npt.ArrayLike,
    interval_s: float,
    neighbours: tuple[IntArray, IntArray],
    *,
    weight: npt.ArrayLike | None = None,
    max_lag: int = 10,
) -> VariablePrior:
    """Historical mean, slow and fast variances, decorrelation time, neighbour correlation.

    Parameters
    ----------
    values
        ``(n_intervals, n_arcs)`` history of the variable (at least three intervals).
    interval_s
        Interval length (s).
    neighbours
        Arc pairs from :func:`arc_neighbours`.
    weight
        Weight of each arc in the pooled statistics (e.g. its mean VKT); default equal.
    max_lag
        Longest lag (intervals) of the autocorrelation fit.

    Returns
    -------
    VariablePrior
        The deviations are standardised per arc and their autocorrelation ``c(ℓ)`` is
        pooled over arcs (weighted). ``c(ℓ) = f φ^ℓ`` for ``ℓ ≥ 1`` is fitted by least
        squares over ``ℓ = 1 … max_lag`` (``φ`` on a grid in [0.5, 0.999]): ``τ = −Δ/ln φ``,
        per arc ``σ² = f v_a`` and ``σ_e² = (1 − f) v_a`` with ``v_a`` its variance.
        ``ρ`` is the pooled lag-1 cross-correlation of neighbours over ``f φ`` (clipped
        to [0, 0.95]): the fast part does not cross intervals, so lag 1 sees only the
        slow states.
    """
    x = np.asarray(values, dtype=np.float64)
    if x.ndim != 2 or x.shape[0] < 3:
        raise TrafficError("calibrating a prior needs a history of at least three intervals")
    n_int = x.shape[0]
    mean = x.mean(axis=0)
    dev = x - mean
    var = dev.var(axis=0)
    sd = np.sqrt(var)
    z = np.divide(dev, sd, out=np.zeros_like(dev), where=sd > 0)
    w = np.ones(x.shape[1]) if weight is None else np.asarray(weight, dtype=np.float64)
    w = np.where(sd > 0, w, 0.0)
    if not w.sum() > 0:
        zeros = np.zeros_like(mean)
        return VariablePrior(mean=mean, var=zeros, fast_var=zeros, tau_s=interval_s, rho=0.0)
    w = w / w.sum()
    lags = np.arange(1, min(max_lag, n_int - 1) + 1)
    acf = np.array([float(np.sum(w * np.mean(z[:-lag] * z[lag:], axis=0))) for lag in lags])
    grid = np.linspace(0.5, 0.999, 500)
    powers = grid[:, None] ** lags[None, :]
    f_fit = np.clip((powers @ acf) / np.sum(powers**2, axis=1), 0.0, 1.0)
    sse = np.sum((acf[None, :] - f_fit[:, None] * powers) ** 2, axis=1)
    best = int(np.argmin(sse))
    phi, slow = float(grid[best]), float(f_fit[best])
    tau = -interval_s / np.log(phi)
    a, n = neighbours
    rho = 0.0
    pair_w = w[a] * w[n]
    if pair_w.sum() > 0 and slow > 0:
        cross = float(np.sum(pair_w * np.mean(z[:-1, a] * z[1:, n], axis=0)) / pair_w.sum())
        rho = min(max(cross / (phi * slow), 0.0), 0.95)
    return VariablePrior(mean=mean, var=slow * var, fast_var=(1.0 - slow) * var, tau_s=float(tau), rho=rho)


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
    """Per-arc Kalman filter of a slow AR(1) deviation plus fast fluctuation, with
    neighbour smoothing (module docstring).

    Parameters
    ----------
    prior
        Historical mean, slow and fast variances, τ and neighbour correlation ρ.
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
        total = prior.var + prior.fast_var
        floor = _R_FLOOR * np.maximum(total, 1e-12)
        live = total > 0
        typical = float(np.mean(prior.var[live])) if live.any() else 0.0
        self.var = np.maximum(prior.var, np.maximum(floor, _VAR_FLOOR_SHARE * typical))
        self.fast_var = np.asarray(prior.fast_var, dtype=np.float64)
        self.noise_var = float(noise_var)
        self.q = self.var * (1.0 - self.phi**2)
        # The slow state sees the fast part as noise; a floor keeps noise-free,
        # fast-free scans finite in the information form.
        self.r = np.maximum(self.fast_var + self.noise_var, floor)
        self.neighbours = neighbours
        n = prior.mean.shape[0]
        self.x = np.zeros(n)
        self.p = self.var.copy()
        self.now = np.full(n, np.nan)  # posterior of x + e for arcs scanned this interval

    def predict(self) -> None:
        """Advance the state by one interval."""
        self.x *= self.phi
        self.p = self.phi**2 * self.p + self.q
        self.now[:] = np.nan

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
        n = self.x.shape[0]
        y = np.asarray(values, dtype=np.float64) - self.prior.mean[a]
        cnt = np.bincount(a, minlength=n)
        obs = cnt > 0
        ybar = np.bincount(a, y, minlength=n) / np.maximum(cnt, 1)
        # Current value x + e of the scanned arcs: prior mean x̂⁻, variance P⁻ + σ_e²,
        # the mean of the scans has noise r / count.
        prior_var = self.p[obs] + self.fast_var[obs]
        noise = self.noise_var / cnt[obs]
        gain = np.divide(
            prior_var, prior_var + noise, out=np.ones_like(prior_var), where=prior_var + noise > 0
        )
        now = np.where(np.isnan(self.now[obs]), self.x[obs], self.now[obs])
        self.now[obs] = now + gain * (ybar[obs] - now)
        self._update(a, y, self.r[a])
        if self.neighbours is None or self.prior.rho <= 0:
            return
        src, dst = self.neighbours
        use = obs[src] & ~obs[dst]
        s, d = src[use], dst[use]
        if s.size == 0:
            return
        rho = self.prior.rho
        var_y = self.var[s] + self.r[s] / cnt[s]
        # The scan's standardised innovation, clipped: a value the history calls
        # impossible (an arc that was empty in the history) must not throw its
        # neighbours far off.
        z = np.clip(ybar[s] / np.sqrt(var_y), -_Z_CLIP, _Z_CLIP)
        sa, sn = np.sqrt(self.var[s]), np.sqrt(self.var[d])
        y_nb = z * np.sqrt(var_y) * sn / (rho * sa)
        r_nb = (var_y - rho**2 * self.var[s]) * self.var[d] / (rho * sa) ** 2
        # Several scanned neighbours of one arc share much of what they say (their
        # own correlation is not modelled): average them and count them as one.
        n = self.x.shape[0]
        k = np.bincount(d, minlength=n)
        many = k > 0
        y_mean = np.bincount(d, y_nb, minlength=n)[many] / k[many]
        r_mean = np.bincount(d, r_nb, minlength=n)[many] / k[many]
        arcs_nb = np.flatnonzero(many)
        self._update(arcs_nb, y_mean, np.maximum(r_mean, _R_FLOOR * self.var[arcs_nb]))

    def estimate(self) -> FloatArray:
        """The current map: the scanned value where scanned this interval, else mean + x̂."""
        cur = np.where(np.isnan(self.now), self.x, self.now)
        return np.asarray(self.prior.mean + cur, dtype=np.float64)
