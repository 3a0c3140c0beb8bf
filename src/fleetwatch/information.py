"""The traffic-information model of the paper (Section II-B, eq. 1).

Each road segment ``s`` accumulates traffic-state uncertainty at the rate
``β_s · ω_s`` (uncertainty growth density × length) since it was last seen, up to a
saturation ``R^max_s``. A drone that scans it at time ``t`` collects

    R_s(t) = min(β_s · ω_s · (t − T^last_s), R^max_s),

and ``T^last_s`` becomes ``t``. Units: β is information units per metre per second, so
``R`` is in information units (the paper reports totals of ~10⁵–10⁶).

Interpretations (the paper is silent on them):

- **Saturation.** ``R^max_s = β_s · ω_s · τ_sat`` with ``τ_sat = 1,800 s`` by default:
  after half an hour unseen, a segment's traffic state is taken as fully uncertain.
  Half an hour is the time scale on which urban traffic states decorrelate (a peak
  builds up or clears) and is about the length of the paper's 150-parcel run, so the
  cap binds only on segments left unseen for most of a run.
- **Never seen.** Last-visit times start at ``0`` (the start of the run), so a never
  visited segment is worth ``min(β ω t, R^max)``.
- **Future beliefs.** A belief may lie in the future (a visit another drone plans);
  the reward is then ``0``, never negative.

Last-visit times are numpy arrays over segments; a drone's belief is the same kind of
array. All operations are vectorised.

β sources (:func:`beta_from_spec`): ``uniform``, ``street_class`` (table
:data:`STREET_CLASS_FACTOR`), ``csv:PATH`` (``segment,beta`` or ``u,v,beta`` rows) and
``random`` (a seeded, spatially smooth log-normal field); ``traffic:PATH`` (from a SUMO
study, :mod:`fleetwatch.traffic.beta`).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from fleetwatch._errors import ConfigError
from fleetwatch.network import RoadNetwork

if TYPE_CHECKING:
    from fleetwatch.params import Parameters

__all__ = [
    "DEFAULT_BETA",
    "DEFAULT_SATURATION_S",
    "STREET_CLASS_FACTOR",
    "InformationModel",
    "beta_from_csv",
    "beta_from_spec",
    "beta_random_field",
    "beta_street_class",
    "beta_uniform",
    "information_for",
]

FloatArray = npt.NDArray[np.float64]

DEFAULT_BETA = 1.0e-3
"""Default uncertainty growth density β (information units per metre per second)."""
DEFAULT_SATURATION_S = 1800.0
"""Default saturation time τ_sat in seconds (R^max = β ω τ_sat)."""

STREET_CLASS_FACTOR: dict[str, float] = {
    # Barcelona street types (Graf viari) — avenues and boulevards carry the most
    # traffic and change fastest.
    "gran via": 2.0,
    "avinguda": 2.0,
    "ronda": 2.0,
    "passeig": 1.8,
    "rambla": 1.5,
    "via": 1.5,
    "carrer": 1.0,
    "plaça": 1.0,
    "travessera": 1.5,
    "carreró": 0.6,
    "passatge": 0.5,
    "baixada": 0.8,
    "moll": 0.5,
    # OpenStreetMap highway classes.
    "motorway": 2.5,
    "trunk": 2.2,
    "primary": 2.0,
    "secondary": 1.6,
    "tertiary": 1.3,
    "unclassified": 1.0,
    "residential": 1.0,
    "living_street": 0.6,
    "service": 0.5,
    "pedestrian": 0.4,
}
"""β multiplier by street class (lower-case); unknown classes get 1.0."""


@dataclass(frozen=True, eq=False)
class InformationModel:
    """Per-segment reward parameters: β, ω and R^max.

    Parameters
    ----------
    beta
        Uncertainty growth density per segment (units per metre per second).
    length_m
        Segment length ω in metres.
    r_max
        Saturation per segment (information units).
    """

    beta: FloatArray
    length_m: FloatArray
    r_max: FloatArray

    @classmethod
    def from_network(
        cls,
        network: RoadNetwork,
        beta: FloatArray | float = DEFAULT_BETA,
        *,
        saturation_s: float = DEFAULT_SATURATION_S,
    ) -> InformationModel:
        """Build the model for ``network`` with ``R^max = β ω τ_sat``.

        Parameters
        ----------
        network
            The road network (gives ω).
        beta
            A β per segment, or one value for all.
        saturation_s
            Saturation time τ_sat in seconds (positive).

        Returns
        -------
        InformationModel
        """
        if not saturation_s > 0:
            raise ConfigError(f"saturation time must be positive, got {saturation_s}")
        b = np.broadcast_to(np.asarray(beta, dtype=np.float64), (network.n_segments,)).copy()
        if not np.all(np.isfinite(b)) or np.any(b < 0):
            raise ConfigError("β must be finite and non-negative on every segment")
        omega = network.seg_length_m.astype(np.float64)
        return cls(beta=b, length_m=omega, r_max=b * omega * saturation_s)

    @property
    def n_segments(self) -> int:
        """Number of segments."""
        return int(self.beta.shape[0])

    @property
    def rate(self) -> FloatArray:
        """Reward growth rate ``β ω`` per segment (units per second)."""
        return self.beta * self.length_m

    def reward(self, t: npt.ArrayLike, last_visit: npt.ArrayLike) -> FloatArray:
        """Reward ``min(β ω (t − T^last), R^max)``, clipped at 0 (eq. 1).

        Parameters
        ----------
        t
            Scan time(s), broadcast against ``last_visit``.
        last_visit
            Last-visit time(s) of the segment(s); either one per segment or indexed
            consistently with ``t`` via :meth:`reward_at`.

        Returns
        -------
        numpy.ndarray
            Reward per segment.
        """
        age = np.asarray(t, dtype=np.float64) - np.asarray(last_visit, dtype=np.float64)
        return np.minimum(self.rate * np.maximum(age, 0.0), self.r_max)

    def reward_at(self, segments: npt.ArrayLike, t: npt.ArrayLike, last_visit: FloatArray) -> FloatArray:
        """Reward of scanning ``segments`` at times ``t`` given full last-visit array."""
        seg = np.asarray(segments, dtype=np.int64)
        age = np.asarray(t, dtype=np.float64) - last_visit[seg]
        return np.minimum(self.rate[seg] * np.maximum(age, 0.0), self.r_max[seg])

    def initial_last_visit(self) -> FloatArray:
        """Last-visit times at the start of a run: all zero."""
        return np.zeros(self.n_segments, dtype=np.float64)


# ---------------------------------------------------------------------- β sources
def beta_uniform(network: RoadNetwork, value: float = DEFAULT_BETA) -> FloatArray:
    """The same β on every segment."""
    return np.full(network.n_segments, float(value))


def beta_street_class(
    network: RoadNetwork,
    base: float = DEFAULT_BETA,
    *,
    attribute: str | None = None,
    table: dict[str, float] | None = None,
) -> FloatArray:
    """β = ``base`` × the street-class factor of :data:`STREET_CLASS_FACTOR`.

    The class is read from the segment attribute ``street_type`` (Barcelona files,
    built-in network) or ``highway`` (OpenStreetMap), or ``attribute`` if given.
    Segments without a class, or with an unknown one, get factor 1.
    """
    factors = table or STREET_CLASS_FACTOR
    attr = attribute or next((a for a in ("street_type", "highway") if a in network.seg_attrs), None)
    if attr is None:
        return beta_uniform(network, base)
    if attr not in network.seg_attrs:
        raise ConfigError(f"the network has no segment attribute {attr!r}")
    raw = network.seg_attrs[attr]
    classes, inverse = np.unique(np.asarray([str(c).strip().lower() for c in raw]), return_inverse=True)
    f = np.array([factors.get(str(c), 1.0) for c in classes])
    return base * f[inverse]


def beta_from_csv(network: RoadNetwork, path: str | Path) -> FloatArray:
    """Read β from a CSV with columns ``segment,beta`` or ``u,v,beta``.

    ``segment`` is the internal segment index; ``u,v`` are original node ids (either
    order). Every segment must be given exactly once.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"β file {p} not found; give an existing CSV with segment,beta columns")
    with p.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise ConfigError(f"β file {p} is empty; it needs a header and one row per segment")
    cols = set(rows[0])
    if "beta" not in cols or not ({"segment"} <= cols or {"u", "v"} <= cols):
        raise ConfigError(f"β file {p} needs columns 'segment,beta' or 'u,v,beta'")
    out = np.full(network.n_segments, np.nan)
    for k, row in enumerate(rows, start=2):
        try:
            b = float(row["beta"])
        except ValueError:
            raise ConfigError(f"β file {p} line {k}: beta {row['beta']!r} is not a number") from None
        if "segment" in cols:
            s = int(row["segment"])
        else:
            iu, iv = network.index_of(row["u"]), network.index_of(row["v"])
            s = -1 if iu is None or iv is None else network.segment_between(iu, iv)
        if not 0 <= s < network.n_segments:
            raise ConfigError(f"β file {p} line {k}: no such segment in the network")
        out[s] = b
    if np.isnan(out).any():
        raise ConfigError(
            f"β file {p} gives no β for {int(np.isnan(out).sum())} segment(s); give one per segment"
        )
    if np.any(out < 0):
        raise ConfigError(f"β file {p}: β must be non-negative")
    return out


def beta_random_field(
    network: RoadNetwork,
    rng: np.random.Generator,
    base: float = DEFAULT_BETA,
    *,
    correlation_m: float = 500.0,
    sigma: float = 0.5,
    n_features: int = 256,
) -> FloatArray:
    """A seeded, spatially smooth log-normal β field.

    A Gaussian random field with squared-exponential correlation of length
    ``correlation_m`` is drawn at segment midpoints by random Fourier features;
    ``β = base · exp(σ z − σ²/2)`` so that the mean of β is ``base``.
    """
    mid = network.segment_midpoints - network.segment_midpoints.mean(axis=0)
    w = rng.normal(0.0, 1.0 / correlation_m, size=(n_features, 2))
    phase = rng.uniform(0.0, 2.0 * np.pi, size=n_features)
    amp = rng.normal(0.0, 1.0, size=n_features)
    z = np.sqrt(2.0 / n_features) * (np.cos(mid @ w.T + phase) @ amp)
    beta: FloatArray = base * np.exp(sigma * z - 0.5 * sigma**2)
    return beta


def beta_from_spec(
    network: RoadNetwork, spec: str, *, base: float = DEFAULT_BETA, seed: int = 0
) -> FloatArray:
    """β per segment from a source spec.

    Parameters
    ----------
    network
        The road network.
    spec
        ``uniform``, ``street_class``, ``random``, ``csv:PATH`` or ``traffic:PATH``
        (a SUMO study built by ``fleetwatch traffic build``, see ``docs/traffic.md``).
    base
        Base β (units per metre per second).
    seed
        Seed of the random field (``random`` only).

    Returns
    -------
    numpy.ndarray
        β per segment.
    """
    if spec == "uniform":
        return beta_uniform(network, base)
    if spec == "street_class":
        return beta_street_class(network, base)
    if spec == "random":
        return beta_random_field(network, np.random.default_rng(seed), base)
    if spec.startswith("csv:"):
        return beta_from_csv(network, spec[4:])
    if spec.startswith("traffic:"):
        from fleetwatch.traffic.beta import beta_from_traffic

        return beta_from_traffic(network, spec[8:], base)
    raise ConfigError(
        f"unknown β source {spec!r}; use uniform, street_class, random or csv:PATH "
        "(or traffic:PATH, a SUMO study)"
    )


def information_for(network: RoadNetwork, params: Parameters) -> InformationModel:
    """The information model of a run: β, ω and R^max from ``params.information``.

    The simulator and the run-folder reader both call this, so a run folder rebuilds
    exactly the model its run used.

    Parameters
    ----------
    network
        The run's road network.
    params
        The run's parameters (``information`` section and ``seed``).

    Returns
    -------
    InformationModel
    """
    ip = params.information
    beta = beta_from_spec(network, ip.beta, base=ip.beta_base, seed=params.seed)
    return InformationModel.from_network(network, beta, saturation_s=ip.saturation_s)
