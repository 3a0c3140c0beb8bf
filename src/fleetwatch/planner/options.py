"""How to plan: the one options object of the planner (the ``[planner]`` TOML section).

:class:`PlannerOptions` is read from a run's ``[planner]`` section
(:attr:`fleetwatch.Parameters.planner`), built from the ``fleetwatch plan`` flags
(:mod:`fleetwatch.commands._options`) or made in Python, and passed explicitly:
parameters → :func:`fleetwatch.planner.plan` → the planner pool's worker processes →
the MILP builder. Nothing a planner does depends on module state.

- :class:`MilpSettings` (``[planner.milp]``): switches of the MILP's formulation and
  extra HiGHS options, for the benchmark's ablations; the defaults are the benchmarked
  ones.
- :class:`FastSettings`: the fast planner's tuning, chosen by
  :attr:`PlannerOptions.fast_effort` (:attr:`PlannerOptions.fast_settings`), for the
  fast planner and for the MILP's warm start alike.

:data:`PLANNERS` is the one list of planner names.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, fields
from types import MappingProxyType
from typing import Any, get_type_hints

from fleetwatch._errors import ConfigError
from fleetwatch._fields import check_value, spec

__all__ = [
    "FAST_EFFORTS",
    "PLANNERS",
    "FastSettings",
    "MilpSettings",
    "PlannerOptions",
    "highs_option_value",
]

PLANNERS = ("fast", "milp", "exact", "shortest")
"""Planner names (:attr:`PlannerOptions.planner`); :func:`fleetwatch.planner.plan`
dispatches on them."""
TIMINGS = ("exact", "paper")
FALLBACKS = ("incumbent", "paper")


@dataclass(frozen=True)
class FastSettings:
    """Tuning of the fast planner (the defaults are the benchmarked ones).

    Attributes
    ----------
    width
        Beam width: partial paths kept per layer and beam.
    cap
        Partial paths kept per end node, layer and beam (when ``width`` binds).
    rho_factors
        One beam per factor (run batched) for a drone's first plan; the opportunity
        cost of flight time is the factor times the value density (value per second
        of budget) of the drone's current route.
    replan_rho_factors
        The factors for re-plans of a drone that already has a planned route
        (empty: ``rho_factors``).
    max_rounds
        Coordinate-ascent rounds over the drones after the first sequential pass.
    n_orders
        Sequential passes with different drone orders (given, reversed, rotations);
        the best result is kept.
    n_orders_k2
        The same for clusters of exactly two planned drones: planning them in both
        orders is cheap and closes most of the gaps one order leaves
        (``docs/fast-planner.md``).
    n_orders_k3
        The same for clusters of exactly three planned drones, where a second
        (reversed) order closes most of the gaps coordination leaves (measurements in
        ``docs/fast-planner.md``; off by default: it doubles a three-drone call's time).
    pool
        Routes each beam pass adds to its drone's candidate pool (best first).
    pair_pool
        Candidates per drone tried in a pair move (best by marginal value).
    triple_pool
        Candidates per drone tried in a three-drone move (K = 3 only; 0 = none).
    max_pair_rounds
        Group-move rounds (each followed by coordinate ascent) per order.
    polish_width
        Width of one last best response per drone, after everything else, with a wide
        beam (0: none); kept where the cluster gains (``docs/fast-planner.md``).
    polish_cap
        Partial paths kept per end node in that wide beam.
    kicks
        Kicks after the orders: the drone with the largest regret gets its favourite
        route as if alone and the others are re-fitted around it; repeated while it
        gains (off by default; ``docs/fast-planner.md``).
    """

    width: int = 256
    cap: int = 6
    rho_factors: tuple[float, ...] = (1.0, 3.0)
    replan_rho_factors: tuple[float, ...] = (1.0,)
    max_rounds: int = 3
    n_orders: int = 1
    n_orders_k2: int = 2
    n_orders_k3: int = 1
    pool: int = 8
    pair_pool: int = 12
    triple_pool: int = 6
    max_pair_rounds: int = 2
    kicks: int = 0
    polish_width: int = 0
    polish_cap: int = 16


FAST_EFFORTS = MappingProxyType(
    {
        "default": FastSettings(),
        "thorough": FastSettings(kicks=1, n_orders_k3=2, polish_width=1024),
    }
)
"""The settings behind each :attr:`PlannerOptions.fast_effort` choice."""


def highs_option_value(raw: str) -> bool | int | float | str:
    """A HiGHS option value from text: ``true``/``false``, an int, a float, else the text."""
    if raw.lower() in ("true", "false"):
        return raw.lower() == "true"
    for conv in (int, float):
        try:
            return conv(raw)
        except ValueError:
            pass
    return raw


def _check_fields(obj: Any, where: str) -> None:
    """Apply every field's metadata checks (type, range, choices) to ``obj``."""
    hints = get_type_hints(type(obj))
    for f in fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(hints[f.name]):
            if not isinstance(value, hints[f.name]):
                raise ConfigError(f"{where}: {f.name} must be a {hints[f.name].__name__}")
            continue
        normal = check_value(f.name, hints[f.name], value, f.metadata, where)
        if normal is not value:
            object.__setattr__(obj, f.name, normal)


@dataclass(frozen=True)
class MilpSettings:
    """Formulation switches and extra HiGHS options of the MILP (``[planner.milp]``).

    None changes the model's optimum; they change its size and its LP bound, hence
    the solve time (``bench/results/planner.md``).
    """

    time_flow: bool = spec(False, doc="add the arc-time flow extension (docs/planner.md)")
    tf_arc_lower: bool = spec(True, doc="with the arc-time flow, also the per-arc rows z' ≥ w x")
    scan_pair_rows: bool = spec(
        False, doc="exact timing: one earliest-scan row per segment and drone instead of per arc"
    )
    highs_options: tuple[str, ...] = spec(
        (), doc="extra HiGHS option NAME=VALUE on every solve (repeatable)", flag="--highs-option"
    )

    def __post_init__(self) -> None:
        _check_fields(self, "planner.milp")
        for item in self.highs_options:
            name, sep, _ = item.partition("=")
            if not sep or not name.strip():
                raise ConfigError(
                    f"planner.milp.highs_options: {item!r} is not NAME=VALUE; write e.g. presolve=off"
                )

    def highs_items(self) -> list[tuple[str, bool | int | float | str]]:
        """The extra HiGHS options as ``(name, typed value)`` pairs, in order."""
        out = []
        for item in self.highs_options:
            name, _, raw = item.partition("=")
            out.append((name.strip(), highs_option_value(raw.strip())))
        return out


@dataclass(frozen=True)
class PlannerOptions:
    """How to plan one cluster (see ``docs/planner.md`` and ``docs/fast-planner.md``).

    Every field is checked on construction (one-line :class:`~fleetwatch.ConfigError`).
    The seed is not an option: it is an argument of :func:`fleetwatch.planner.plan`.

    Attributes
    ----------
    planner
        ``fast`` (heuristic), ``milp`` (the paper's MILP on HiGHS) or ``shortest``.
    timing
        MILP arrival-time model: ``exact`` (arrival = flown time) or ``paper``
        (only bounded below, as written in the paper).
    time_limit_s
        Wall-clock limit of one MILP planner call, counted from the start of
        :func:`fleetwatch.planner.plan`: the model build and the warm start are
        charged to it and HiGHS gets the rest (``docs/planner.md``, "Time and work
        limits"). A binding time limit makes the MILP's result depend on the
        machine's load.
    mip_rel_gap
        Relative gap at which HiGHS stops and reports optimal.
    threads
        HiGHS threads.
    node_limit
        Branch-and-bound node limit (HiGHS ``mip_max_nodes``), the deterministic
        work limit: with one thread, the same instance, options and seed give the
        same result under any load as long as the time limit does not bind. HiGHS
        1.16 cannot bound the root node's work (presolve, cut rounds, heuristics)
        by it; the time limit does. 0 for none.
    fallback
        ``incumbent``: best feasible solution found, else shortest paths;
        ``paper``: shortest paths unless proven optimal (Algorithm 1).
    warm_start
        Give the MILP a starting solution (the fast planner's).
    fast_effort
        Fast planner effort (also for the MILP's warm start): ``default`` (the
        benchmarked fast setting) or ``thorough`` (slower, better; :data:`FAST_EFFORTS`).
    milp
        :class:`MilpSettings`.
    """

    planner: str = spec("fast", choices=PLANNERS, doc="detour planner")
    timing: str = spec("exact", choices=TIMINGS, doc="MILP arrival-time model")
    time_limit_s: float = spec(
        30.0,
        lo=0.0,
        lo_open=True,
        doc="wall-clock limit of one MILP planner call, build and warm start included (s)",
        flag="--time-limit",
    )
    mip_rel_gap: float = spec(1e-4, lo=0.0, hi=0.999, doc="relative MILP gap to stop at", flag="--gap")
    threads: int = spec(1, lo=1, doc="HiGHS threads")
    node_limit: int = spec(
        0, lo=0, doc="branch-and-bound node limit, deterministic; does not bound the root (0: none)"
    )
    fallback: str = spec(
        "incumbent", choices=FALLBACKS, doc="what to fly when the MILP is not proven optimal"
    )
    warm_start: bool = spec(True, doc="start the MILP from the fast planner's routes")
    fast_effort: str = spec("default", choices=tuple(FAST_EFFORTS), doc="fast planner's search effort")
    milp: MilpSettings = field(default_factory=MilpSettings)

    def __post_init__(self) -> None:
        _check_fields(self, "planner")

    @property
    def fast_settings(self) -> FastSettings:
        """The fast planner's tuning for :attr:`fast_effort`."""
        return FAST_EFFORTS[self.fast_effort]
