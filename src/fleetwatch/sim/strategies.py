"""The four strategies of the paper (IV-B) and what each one switches on.

- ``shortest``: deliveries on shortest paths; no planner, no communication.
- ``distributed``: each drone plans alone at pickup with its own belief (its own scans
  only); no exchange.
- ``decentralized`` (the proposed method, Algorithm 1): plans alone at pickup; drones
  within ``R_c`` merge beliefs every communication tick; a cluster that gains a member
  replans its delivering members jointly, in chunks of at most ``chunk_size``.
- ``centralized``: infinite range; one belief equal to the true global last-visit
  state; every pickup replans the whole delivering fleet in chunks of at most
  ``chunk_size``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypeVar

from fleetwatch._errors import ConfigError
from fleetwatch.params import STRATEGIES

__all__ = ["STRATEGIES", "check_strategy", "chunks", "uses_comm", "uses_planner"]

T = TypeVar("T")


def check_strategy(strategy: str) -> str:
    """Return ``strategy`` or raise a one-line :class:`ConfigError` naming the choices."""
    if strategy not in STRATEGIES:
        raise ConfigError(f"unknown strategy {strategy!r}; use one of {', '.join(STRATEGIES)}")
    return strategy


def uses_planner(strategy: str) -> bool:
    """Whether the strategy calls the detour planner."""
    return strategy != "shortest"


def uses_comm(strategy: str) -> bool:
    """Whether the strategy uses range-limited communication (cluster detection)."""
    return strategy == "decentralized"


def chunks(items: Sequence[T], size: int) -> list[list[T]]:
    """Split ``items`` into consecutive chunks of at most ``size`` (order kept)."""
    return [list(items[i : i + size]) for i in range(0, len(items), size)]
