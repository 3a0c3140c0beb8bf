"""The strategies of the paper (IV-B) as objects, and the registry that names them.

A strategy decides four things, and nothing else (the event loop in
:mod:`fleetwatch.sim.simulator` does the rest):

- **whether drones communicate** (:attr:`Strategy.communicates`): if so, every
  communication tick links the drones within ``R_c``, merges the beliefs of each
  cluster, and calls :meth:`Strategy.at_merge` for every cluster that gained a member;
- **what happens at a pickup** (:meth:`Strategy.at_pickup`): fly the shortest path
  (``None``) or replan groups of drones (a :class:`Replan`, or several applied in
  order);
- **whom to plan together** on a merge (:meth:`Strategy.at_merge`);
- **which belief the planner uses** (:attr:`Replan.belief`): the first member's own
  belief (``"own"``; after a merge all members of a cluster hold the same one) or the
  true global last-visit state (``"true"``).

The four strategies:

- ``shortest``: deliveries on shortest paths; no planner, no communication.
- ``distributed``: each drone plans alone at pickup with its own belief (its own scans
  only); no exchange.
- ``decentralized`` (the proposed method, Algorithm 1): plans alone at pickup; drones
  within ``R_c`` merge beliefs every communication tick; a cluster that gains a member
  replans its delivering members jointly in one planner call
  (``simulation.decentralized_chunk_size`` > 0 cuts it into chunks of that size).
- ``centralized``: infinite range; one belief equal to the true global last-visit
  state. At every pickup (``simulation.centralized_replan = "paper"``) the new drone
  first gets its solo plan, then every delivering drone (the new one included) is
  replanned jointly in chunks of at most ``simulation.chunk_size``, by drone id;
  ``"pickup-delivering"`` is the older rule: one chunked replan of the delivering
  fleet, the new drone first.

Strategies with options have a ``from_params(simulation)`` class method, which
:func:`make_strategy` uses; others are made with no arguments.

Adding a strategy (``docs/simulation.md``): write a class with the members of
:class:`Strategy` in a new module and add one line to :data:`STRATEGY_CLASSES`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import ClassVar, Literal, Protocol, TypeVar

from fleetwatch._errors import ConfigError
from fleetwatch.params import STRATEGIES, SimulationParams

__all__ = [
    "STRATEGIES",
    "STRATEGY_CLASSES",
    "Centralized",
    "Decentralized",
    "Distributed",
    "Replan",
    "Shortest",
    "Strategy",
    "check_strategy",
    "chunks",
    "make_strategy",
    "strategy_names",
]

T = TypeVar("T")

Belief = Literal["own", "true"]


@dataclass(frozen=True)
class Replan:
    """A request to plan some delivering drones jointly.

    Attributes
    ----------
    members
        The drones, in planning order (chunks of ``chunk_size`` are cut in this order).
        Drones with nothing left to plan (on the last arc of their delivery) are skipped.
    trigger
        The ``trigger`` of the planner calls in the logs (``pickup``, ``merge``,
        ``centralized``, …).
    belief
        ``"own"``: the belief of ``members[0]``; ``"true"``: the true global last-visit
        state.
    chunk_size
        Most drones per planner call; 0: all members in one call.
    """

    members: tuple[int, ...]
    trigger: str
    belief: Belief = "own"
    chunk_size: int = 0


class Strategy(Protocol):
    """What a strategy decides (see the module docstring)."""

    name: ClassVar[str]
    communicates: ClassVar[bool]

    def at_pickup(self, drone: int, delivering: Sequence[int]) -> Replan | Sequence[Replan] | None:
        """The replans when ``drone`` picks up, applied in order (``None``: fly the
        shortest path).

        ``delivering`` lists every drone on a delivery leg, ``drone`` included, by index.
        """
        ...

    def at_merge(self, cluster: Sequence[int], delivering: Sequence[int]) -> Replan | None:
        """The replan when ``cluster`` gained a member (called only if ``communicates``).

        ``delivering`` lists the cluster's members on a delivery leg, by index.
        """
        ...


class Shortest:
    """Deliveries on shortest paths; no planner, no communication."""

    name: ClassVar[str] = "shortest"
    communicates: ClassVar[bool] = False

    def at_pickup(self, drone: int, delivering: Sequence[int]) -> Replan | None:
        """Fly the shortest path."""
        return None

    def at_merge(self, cluster: Sequence[int], delivering: Sequence[int]) -> Replan | None:
        """Never called (no communication)."""
        return None


class Distributed:
    """Each drone plans alone at pickup with its own scans; no exchange."""

    name: ClassVar[str] = "distributed"
    communicates: ClassVar[bool] = False

    def at_pickup(self, drone: int, delivering: Sequence[int]) -> Replan | None:
        """Plan the drone alone with its own belief."""
        return Replan((drone,), "pickup")

    def at_merge(self, cluster: Sequence[int], delivering: Sequence[int]) -> Replan | None:
        """Never called (no communication)."""
        return None


@dataclass(frozen=True)
class Decentralized:
    """Algorithm 1: plan alone at pickup; clusters that gain a member replan jointly.

    Attributes
    ----------
    chunk_size
        Most drones per merge planner call (0: the whole cluster in one call, as in
        the paper).
    """

    name: ClassVar[str] = "decentralized"
    communicates: ClassVar[bool] = True
    chunk_size: int = 0

    @classmethod
    def from_params(cls, simulation: SimulationParams) -> Decentralized:
        """The strategy with ``simulation.decentralized_chunk_size``."""
        return cls(chunk_size=simulation.decentralized_chunk_size)

    def at_pickup(self, drone: int, delivering: Sequence[int]) -> Replan | None:
        """Plan the drone alone with its (cluster-merged) belief."""
        return Replan((drone,), "pickup")

    def at_merge(self, cluster: Sequence[int], delivering: Sequence[int]) -> Replan | None:
        """Replan the cluster's delivering members with the cluster's belief."""
        return Replan(tuple(delivering), "merge", chunk_size=self.chunk_size) if delivering else None


@dataclass(frozen=True)
class Centralized:
    """Infinite range and the true state: every pickup replans the delivering fleet.

    Attributes
    ----------
    chunk_size
        Most drones per joint planner call.
    rule
        ``"paper"``: the new drone's solo plan, then every delivering drone (the new
        one included) in chunks by drone id; ``"pickup-delivering"``: one chunked
        replan of the delivering drones, the new one first.
    """

    name: ClassVar[str] = "centralized"
    communicates: ClassVar[bool] = False
    chunk_size: int = 3
    rule: str = "paper"

    @classmethod
    def from_params(cls, simulation: SimulationParams) -> Centralized:
        """The strategy with ``simulation.chunk_size`` and ``simulation.centralized_replan``."""
        return cls(chunk_size=simulation.chunk_size, rule=simulation.centralized_replan)

    def at_pickup(self, drone: int, delivering: Sequence[int]) -> Replan | Sequence[Replan]:
        """The new drone's solo plan and the joint replan (or the older single replan)."""
        if self.rule == "pickup-delivering":
            others = tuple(k for k in delivering if k != drone)
            return Replan((drone, *others), "centralized", belief="true", chunk_size=self.chunk_size)
        joint = Replan(tuple(sorted(delivering)), "centralized", belief="true", chunk_size=self.chunk_size)
        return (Replan((drone,), "pickup", belief="true"), joint)

    def at_merge(self, cluster: Sequence[int], delivering: Sequence[int]) -> Replan | None:
        """Never called (the fleet is one cluster by construction)."""
        return None


STRATEGY_CLASSES: Mapping[str, type[Strategy]] = MappingProxyType(
    {
        "shortest": Shortest,
        "distributed": Distributed,
        "decentralized": Decentralized,
        "centralized": Centralized,
    }
)
"""Strategy name → class; what ``simulation.strategies`` and :func:`simulate` accept."""


def strategy_names() -> tuple[str, ...]:
    """The registered strategy names, in registry order."""
    return tuple(STRATEGY_CLASSES)


def check_strategy(strategy: str) -> str:
    """Return ``strategy`` or raise a one-line :class:`ConfigError` naming the choices."""
    if strategy not in STRATEGY_CLASSES:
        raise ConfigError(f"unknown strategy {strategy!r}; use one of {', '.join(strategy_names())}")
    return strategy


def make_strategy(strategy: str, simulation: SimulationParams | None = None) -> Strategy:
    """A new strategy object for a registered name (one-line error otherwise).

    A class with a ``from_params`` class method gets its options from ``simulation``
    (default: the defaults of :class:`~fleetwatch.params.SimulationParams`).
    """
    cls = STRATEGY_CLASSES[check_strategy(strategy)]
    from_params = getattr(cls, "from_params", None)
    if from_params is None:
        return cls()
    made: Strategy = from_params(simulation if simulation is not None else SimulationParams())
    return made


def chunks(items: Sequence[T], size: int) -> list[list[T]]:
    """Split ``items`` into consecutive chunks of at most ``size`` (order kept; 0: one chunk)."""
    if size <= 0:
        return [list(items)] if items else []
    return [list(items[i : i + size]) for i in range(0, len(items), size)]
