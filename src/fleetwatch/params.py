"""Run parameters: frozen dataclasses with the paper's values as defaults.

Units are in the names (``speed_mps``, ``comm_range_m``, ``..._pct_per_min``). Load a
TOML file with :meth:`Parameters.from_toml`; sections and keys mirror the dataclasses::

    seed = 7
    network = "barcelona-eixample"

    [fleet]
    n_drones = 30
    speed_mps = 8.0

    [planning]
    detour_alpha = 0.3

    [simulation]
    strategies = ["shortest", "distributed", "decentralized", "centralized"]

    [planner]
    planner = "fast"

An empty file gives the defaults. An unknown key, a value of the wrong type or out of
range is a :class:`~fleetwatch.ConfigError` naming the key (``fleet.speed_mps``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, TypeVar, get_type_hints

from fleetwatch._errors import ConfigError
from fleetwatch._fields import check_value as _check_value
from fleetwatch._fields import read_toml
from fleetwatch._fields import spec as _spec
from fleetwatch.planner.options import PlannerOptions

__all__ = [
    "DemandParams",
    "FleetParams",
    "InformationParams",
    "Parameters",
    "PlannerParams",
    "PlanningParams",
    "SimulationParams",
]

STRATEGIES = ("shortest", "distributed", "decentralized", "centralized")
"""The four strategies of the paper (IV-B), in the order a run simulates them.

Table I lists them in :data:`fleetwatch.runfolder.schema.STRATEGY_ORDER`."""

T = TypeVar("T")


@dataclass(frozen=True)
class FleetParams:
    """The drone fleet (paper IV-A)."""

    n_drones: int = _spec(30, lo=1, doc="number of drones")
    speed_mps: float = _spec(8.0, lo=0.0, lo_open=True, doc="constant flight speed (m/s)")
    battery_init_min_pct: float = _spec(30.0, lo=0.0, hi=100.0, doc="initial charge, lower bound (%)")
    battery_init_max_pct: float = _spec(90.0, lo=0.0, hi=100.0, doc="initial charge, upper bound (%)")
    consumption_pct_per_min: float = _spec(1.68, lo=0.0, lo_open=True, doc="battery use while flying (%/min)")
    charging_pct_per_min: float = _spec(4.8, lo=0.0, lo_open=True, doc="charging rate at a station (%/min)")
    n_charging_stations: int = _spec(2, lo=1, doc="number of charging stations")
    charging_station_nodes: list[int] = _spec([], doc="station node ids (empty: chosen automatically)")

    def __post_init__(self) -> None:
        if self.battery_init_min_pct > self.battery_init_max_pct:
            raise ConfigError("fleet.battery_init_min_pct is above fleet.battery_init_max_pct; swap them")


@dataclass(frozen=True)
class DemandParams:
    """Parcel orders (paper IV-A)."""

    order_rate_per_s: float = _spec(0.8, lo=0.0, lo_open=True, doc="Poisson arrival rate (orders/s)")
    n_parcels: int = _spec(150, lo=1, doc="number of parcels in a run")
    od_csv: str = _spec("", doc="CSV of origin,destination,release_s (empty: synthetic demand)")
    model: str = _spec(
        "zones",
        choices=("zones", "dispersed"),
        doc="synthetic demand: zones (gravity model between zone centroids) or dispersed (any node)",
    )
    n_zones: int = _spec(30, lo=2, doc="zone demand: number of zones (k-means on node positions)")
    centre_decay_m: float = _spec(
        2000.0,
        lo=0.0,
        lo_open=True,
        doc="zone demand: exponential decay length of attraction from the centre (m)",
    )
    zone_deterrence_m: float = _spec(
        1500.0, lo=0.0, lo_open=True, doc="zone demand: gravity model's trip-length deterrence d0 (m)"
    )
    min_trip_m: float = _spec(1000.0, lo=0.0, doc="synthetic demand: shortest trip length (m)")
    max_trip_m: float = _spec(3000.0, lo=0.0, lo_open=True, doc="synthetic demand: longest trip (m)")
    activity_sigma: float = _spec(0.8, lo=0.0, doc="synthetic demand: spread of node activity (log)")
    activity_correlation_m: float = _spec(
        600.0, lo=0.0, lo_open=True, doc="synthetic demand: correlation length of activity (m)"
    )

    def __post_init__(self) -> None:
        if self.min_trip_m > self.max_trip_m:
            raise ConfigError("demand.min_trip_m is above demand.max_trip_m; swap them")


@dataclass(frozen=True)
class PlanningParams:
    """Detour planning (paper II-C, III)."""

    detour_alpha: float = _spec(0.3, lo=0.0, doc="allowed detour over the shortest trip (fraction)")
    comm_range_m: float = _spec(300.0, lo=0.0, doc="communication range R_c (m)")


@dataclass(frozen=True)
class SimulationParams:
    """The fleet simulation (paper III-C, IV; see docs/simulation.md)."""

    strategies: list[str] = _spec(list(STRATEGIES), doc="strategies to run, in order")
    horizon_cap_s: float = _spec(21600.0, lo=0.0, lo_open=True, doc="stop a run at this time (s)")
    chunk_size: int = _spec(3, lo=1, doc="most drones in one centralized planner call")
    planner_workers: int = _spec(
        1, lo=1, doc="processes for independent clusters' planner calls at one instant (1: serial)"
    )
    reserve_margin_pct: float = _spec(
        2.0, lo=0.0, hi=100.0, doc="battery kept on top of the reserve to reach a station (%)"
    )
    comm_tick_s: float = _spec(1.0, lo=0.0, lo_open=True, hi=1.0, doc="communication tick (s)")
    dispatch: str = _spec("closest", choices=("closest", "fifo"), doc="parcel choice of an available drone")
    cluster_members: str = _spec(
        "delivering",
        choices=("delivering", "all"),
        doc="drones that link, merge beliefs and trigger cluster replans (delivering: carrying a parcel)",
    )
    decentralized_chunk_size: int = _spec(
        0, lo=0, doc="most drones in one decentralized planner call (0: the whole cluster in one call)"
    )
    centralized_replan: str = _spec(
        "paper",
        choices=("paper", "pickup-delivering"),
        doc="centralized rule at a pickup (paper: solo plan, then all delivering drones in chunks)",
    )
    scan_legs: str = _spec(
        "all", choices=("all", "delivery"), doc="legs on which drones scan (all, or delivery legs only)"
    )

    def __post_init__(self) -> None:
        # The strategy registry imports this module, so it is looked up at check time.
        from fleetwatch.sim.strategies import strategy_names

        names = strategy_names()
        for s in self.strategies:
            if s not in names:
                raise ConfigError(f"simulation.strategies: unknown strategy {s!r}; use {', '.join(names)}")
        if not self.strategies:
            raise ConfigError("simulation.strategies is empty; name at least one strategy")
        if len(set(self.strategies)) != len(self.strategies):
            raise ConfigError("simulation.strategies names a strategy twice; list each once")


PlannerParams = PlannerOptions
"""The ``[planner]`` section: :class:`fleetwatch.planner.PlannerOptions` itself (one
class; its ``milp`` field is the ``[planner.milp]`` sub-table)."""


@dataclass(frozen=True)
class InformationParams:
    """Traffic-information model (paper II-B)."""

    beta: str = _spec(
        "street_class", doc="β source: uniform, street_class, random, csv:PATH or traffic:PATH (a SUMO study)"
    )
    beta_base: float = _spec(1.0e-3, lo=0.0, lo_open=True, doc="base β (units per metre per second)")
    saturation_s: float = _spec(1800.0, lo=0.0, lo_open=True, doc="saturation time τ_sat (s)")

    def __post_init__(self) -> None:
        if self.beta not in ("uniform", "street_class", "random") and not self.beta.startswith(
            ("csv:", "traffic:")
        ):
            raise ConfigError(
                f"information.beta = {self.beta!r} is unknown; "
                "use uniform, street_class, random, csv:PATH or traffic:PATH"
            )


@dataclass(frozen=True)
class Parameters:
    """All parameters of a run.

    Attributes
    ----------
    seed
        Seed of the run's ``numpy.random.Generator``.
    network
        Network spec (see :func:`fleetwatch.load_network`).
    fleet, demand, planning, information, simulation, planner
        The sections.
    """

    seed: int = _spec(0, lo=0, doc="seed of the run's random generator")
    network: str = _spec(
        "barcelona-eixample",
        doc="network spec: barcelona-eixample (real), barcelona-city (real), eixample (synthetic), "
        "a file, a folder or place:QUERY",
    )
    fleet: FleetParams = field(default_factory=FleetParams)
    demand: DemandParams = field(default_factory=DemandParams)
    planning: PlanningParams = field(default_factory=PlanningParams)
    information: InformationParams = field(default_factory=InformationParams)
    simulation: SimulationParams = field(default_factory=SimulationParams)
    planner: PlannerOptions = field(default_factory=PlannerOptions)

    @classmethod
    def from_toml(cls, path: str | Path) -> Parameters:
        """Load parameters from a TOML file (missing keys keep their defaults).

        Raises
        ------
        ConfigError
            The file is missing or not TOML, or has an unknown key or a bad value.
        """
        p, _, data = read_toml(path, "config file", "the path of a TOML file")
        return cls.from_dict(data, where=str(p))

    @classmethod
    def from_dict(cls, data: dict[str, Any], *, where: str = "config") -> Parameters:
        """Build parameters from nested dictionaries (as read from TOML)."""
        return _from_dict(cls, data, prefix="", where=where)

    def to_dict(self) -> dict[str, Any]:
        """Return the parameters as nested plain dictionaries (TOML/JSON-ready)."""
        return dataclasses.asdict(self)

    def replace(self, **changes: Any) -> Parameters:
        """Return a copy with dotted keys changed, e.g. ``replace(**{"fleet.n_drones": 3})``."""
        data = self.to_dict()
        for key, value in changes.items():
            node = data
            *head, last = key.split(".")
            for h in head:
                if h not in node or not isinstance(node[h], dict):
                    raise ConfigError(f"unknown parameter section {h!r} in {key!r}")
                node = node[h]
            if last not in node:
                raise ConfigError(f"unknown parameter {key!r}")
            node[last] = value
        return Parameters.from_dict(data)

    def to_toml(self) -> str:
        """Serialise to TOML text (loadable by :meth:`from_toml`)."""
        top = []
        sections: list[str] = []
        for f in fields(self):
            value = getattr(self, f.name)
            if dataclasses.is_dataclass(value):
                _toml_section(f.name, value, sections)
            else:
                top.append(f"{f.name} = {_toml_value(value)}")
        return "\n".join(top) + "\n\n" + "\n\n".join(sections) + "\n"


def _toml_section(name: str, value: Any, out: list[str]) -> None:
    """Append ``[name]`` and then its nested sub-tables (``[name.sub]``) to ``out``."""
    lines = [f"[{name}]"]
    nested = []
    for g in fields(value):
        v = getattr(value, g.name)
        if dataclasses.is_dataclass(v):
            nested.append((f"{name}.{g.name}", v))
        else:
            lines.append(f"{g.name} = {_toml_value(v)}")
    out.append("\n".join(lines))
    for sub, v in nested:
        _toml_section(sub, v, out)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} as TOML")


def _from_dict(cls: type[T], data: Any, *, prefix: str, where: str) -> T:
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: [{prefix.rstrip('.')}] must be a table")
    hints = get_type_hints(cls)
    known = {f.name: f for f in fields(cls)}  # type: ignore[arg-type]
    for key in data:
        if key not in known:
            valid = ", ".join(sorted(known))
            raise ConfigError(f"{where}: unknown key '{prefix}{key}'; valid keys here: {valid}")
    kwargs: dict[str, Any] = {}
    for name, f in known.items():
        if name not in data:
            continue
        full = f"{prefix}{name}"
        hint = hints[name]
        value = data[name]
        if dataclasses.is_dataclass(hint):
            kwargs[name] = _from_dict(hint, value, prefix=f"{full}.", where=where)  # type: ignore[arg-type]
            continue
        kwargs[name] = _check_value(full, hint, value, f.metadata, where)
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
