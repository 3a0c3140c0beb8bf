"""Parameters of a traffic study: the SUMO demand, the simulation and the recording."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from fleetwatch.traffic._sumo import TrafficError

__all__ = ["TrafficParams"]


@dataclass(frozen=True)
class TrafficParams:
    """Everything that decides a SUMO traffic run (defaults in ``docs/traffic.md``).

    Times are on the drone run's clock: ``0`` is the start of the fleet run; SUMO
    starts ``warmup_s`` earlier so the streets are not empty at ``0``.

    Attributes
    ----------
    seed
        Seed of the demand draw and of SUMO (``--seed``).
    horizon_s
        Recorded span after the warm-up (s).
    warmup_s
        Simulated before the recording starts (s).
    interval_s
        Recording interval (s).
    trips_per_km_h
        Off-peak trips started per hour per km of road (both directions of a segment
        count once).
    peak_factor
        Demand at the top of the peak divided by the off-peak demand (≥ 1).
    peak_time_s, peak_width_s
        Centre and standard deviation of the Gaussian peak (default: the middle of the
        horizon, a sixth of it).
    activity_sigma, activity_correlation_m
        Log-normal activity fields of trip ends (σ and correlation length).
    min_trip_m
        Shortest straight-line trip.
    mesosim
        Mesoscopic simulation (``--mesosim``) instead of the microscopic model.
    junction_type
        Node type of the junctions (``priority``, ``traffic_light``, ``right_before_left``).
    time_to_teleport_s
        SUMO's ``--time-to-teleport``: a car stuck this long jumps ahead (gridlock relief).
    """

    seed: int = 0
    horizon_s: float = 3600.0
    warmup_s: float = 900.0
    interval_s: float = 60.0
    trips_per_km_h: float = 40.0
    peak_factor: float = 2.0
    peak_time_s: float | None = None
    peak_width_s: float | None = None
    activity_sigma: float = 0.8
    activity_correlation_m: float = 600.0
    min_trip_m: float = 500.0
    mesosim: bool = True
    junction_type: str = "priority"
    time_to_teleport_s: float = 300.0

    def __post_init__(self) -> None:
        checks = [
            (self.horizon_s > 0, "horizon_s must be positive"),
            (self.warmup_s >= 0, "warmup_s must be non-negative"),
            (self.interval_s > 0, "interval_s must be positive"),
            (self.horizon_s >= self.interval_s, "horizon_s must cover at least one interval"),
            (self.trips_per_km_h > 0, "trips_per_km_h must be positive"),
            (self.peak_factor >= 1, "peak_factor must be at least 1"),
            (self.peak_width_s is None or self.peak_width_s > 0, "peak_width_s must be positive"),
            (self.activity_sigma >= 0, "activity_sigma must be non-negative"),
            (self.activity_correlation_m > 0, "activity_correlation_m must be positive"),
            (self.min_trip_m >= 0, "min_trip_m must be non-negative"),
            (self.time_to_teleport_s > 0, "time_to_teleport_s must be positive"),
        ]
        for ok, msg in checks:
            if not ok:
                raise TrafficError(f"traffic parameters: {msg}")

    @property
    def peak_centre_s(self) -> float:
        """Centre of the peak on the drone clock (s)."""
        return self.horizon_s / 2.0 if self.peak_time_s is None else float(self.peak_time_s)

    @property
    def peak_sigma_s(self) -> float:
        """Standard deviation of the peak (s)."""
        return self.horizon_s / 6.0 if self.peak_width_s is None else float(self.peak_width_s)

    @property
    def n_intervals(self) -> int:
        """Number of recorded intervals."""
        return int(self.horizon_s // self.interval_s)

    def as_dict(self) -> dict[str, Any]:
        """The parameters as a JSON-serialisable dictionary."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrafficParams:
        """Parameters from :meth:`as_dict` output (unknown keys are an error)."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise TrafficError(
                f"unknown traffic parameter(s) {', '.join(unknown)}; use {', '.join(sorted(known))}"
            )
        return cls(**data)
