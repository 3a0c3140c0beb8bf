"""The strategies of the paper (IV-B) as objects, and the registry that names them.

A strategy decides four things, and nothing else (the event loop in
:mod:`fleetwatch.sim.simulator` does the rest):

- **whether drones communicate** (:attr:`Strategy.communicates`): if so, every
  communication tick links the drones within ``R_c``, merges the beliefs of each
  cluster, and calls :meth:`Strategy.at_merge` for every cluster that gained a member;
- **what happens at a pickup** (:meth:`Strategy.at_pickup`): fly the shortest path
  (``None``) or replan a group of drones together (a :class:`Replan`);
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
  replans its delivering members jointly, in chunks of at most ``chunk_size``.
- ``centralized``: infinite range; one belief equal to the true global last-visit
  state; every pickup replans the whole delivering fleet in chunks of at most
  ``chunk_size``.

Adding a strategy (``docs/simulation.md``): write a class with the members of
:class:`Strategy` in a new module and add one line to :data:`STRATEGY_CLASSES`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import ClassVar, Literal, Protocol, TypeVar

from fleetwatch._errors import ConfigError
from fleetwatch.params import STRATEGIES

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
    """

    members: tuple[int, ...]
    trigger: str
    belief: Belief = "own"


class Strategy(Protocol):
    """What a strategy decides (see the module docstring)."""

    name: ClassVar[str]
    communicates: ClassVar[bool]

    def at_pickup(self, drone: int, delivering: Sequence[int]) -> Replan | None:
        """The replan when ``drone`` picks up (``None``: fly the shortest path).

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


class Decentralized:
    """Algorithm 1: plan alone at pickup; clusters that gain a member replan jointly."""

    name: ClassVar[str] = "decentralized"
    communicates: ClassVar[bool] = True

    def at_pickup(self, drone: int, delivering: Sequence[int]) -> Replan | None:
        """Plan the drone alone with its (cluster-merged) belief."""
        return Replan((drone,), "pickup")

    def at_merge(self, cluster: Sequence[int], delivering: Sequence[int]) -> Replan | None:
        """Replan the cluster's delivering members with the cluster's belief."""
        return Replan(tuple(delivering), "merge") if delivering else None


class Centralized:
    """Infinite range: every pickup replans the whole delivering fleet, true state."""

    name: ClassVar[str] = "centralized"
    communicates: ClassVar[bool] = False

    def at_pickup(self, drone: int, delivering: Sequence[int]) -> Replan | None:
        """Replan all delivering drones, the new pickup first, with the true state."""
        others = tuple(k for k in delivering if k != drone)
        return Replan((drone, *others), "centralized", belief="true")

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


def make_strategy(strategy: str) -> Strategy:
    """A new strategy object for a registered name (one-line error otherwise)."""
    return STRATEGY_CLASSES[check_strategy(strategy)]()


def chunks(items: Sequence[T], size: int) -> list[list[T]]:
    """Split ``items`` into consecutive chunks of at most ``size`` (order kept)."""
    return [list(items[i : i + size]) for i in range(0, len(items), size)]
