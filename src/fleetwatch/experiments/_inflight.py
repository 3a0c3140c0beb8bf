"""The runs a back end has in flight: start, finish, crash and time-out bookkeeping.

Both back ends (:mod:`._local`, :mod:`._ray`) keep their running runs here, so that a
run's wall time, its crash row and the time limit are counted one way.
"""

from __future__ import annotations

import datetime as _dt
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Generic, Protocol, TypeVar

from fleetwatch.experiments import store
from fleetwatch.experiments.sweepfile import RunSpec

if TYPE_CHECKING:
    from fleetwatch.experiments.runner import SweepOutcome

__all__ = ["InFlight", "Progress", "Started", "now_iso"]

K = TypeVar("K")


def now_iso() -> str:
    """The current UTC time as an ISO 8601 string (milliseconds)."""
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="milliseconds")


class Progress(Protocol):
    """What the bookkeeping tells after each finished run (the progress bar)."""

    def update(self, outcome: SweepOutcome) -> None: ...


@dataclass(frozen=True)
class Started:
    """One run in flight: its spec, the back end's handle, its start (monotonic and ISO)."""

    spec: RunSpec
    handle: Any
    t0: float = field(default_factory=time.monotonic)
    at: str = field(default_factory=now_iso)

    def wall_s(self) -> float:
        """Seconds since the run started."""
        return time.monotonic() - self.t0


class InFlight(Generic[K]):
    """Runs in flight keyed by ``K`` (a process sentinel, a Ray object reference).

    Parameters
    ----------
    out
        The results store.
    outcome
        Counts of this sweep call, updated as runs finish.
    progress
        Told after every finished run.
    timeout_s
        Wall-time limit of one run (``None``: none).
    """

    def __init__(self, out: Path, outcome: SweepOutcome, progress: Progress, timeout_s: float | None) -> None:
        self.out = out
        self.outcome = outcome
        self.progress = progress
        self.timeout_s = timeout_s
        self._runs: dict[K, Started] = {}

    def __len__(self) -> int:
        return len(self._runs)

    def __iter__(self) -> Iterator[K]:
        return iter(list(self._runs))

    def handles(self) -> list[Any]:
        """The back-end handles of the runs in flight."""
        return [run.handle for run in self._runs.values()]

    def start(self, key: K, spec: RunSpec, handle: Any = None) -> None:
        """Register a run that has just been started."""
        self._runs[key] = Started(spec, handle)

    def pop(self, key: K) -> Started:
        """Remove and return a run that has ended."""
        return self._runs.pop(key)

    def record(self, status: str) -> None:
        """Count one finished run (``ok``, ``failed`` or ``crashed``)."""
        self.outcome.count(status)
        self.progress.update(self.outcome)

    def crash(self, run: Started, error: str, wall_s: float | None = None) -> None:
        """Store a ``crashed`` row for ``run`` and count it."""
        store.write_row(self.out, crash_row(run, error, run.wall_s() if wall_s is None else wall_s))
        self.record("crashed")

    def expire(self, stop: Callable[[K, Started], str | None]) -> None:
        """Stop every run over the time limit and record it as crashed.

        ``stop(key, run)`` ends the run and returns its status when it had finished
        after all (its result is then counted instead).
        """
        if self.timeout_s is None:
            return
        now = time.monotonic()
        for key, run in list(self._runs.items()):
            if now - run.t0 > self.timeout_s:
                del self._runs[key]
                status = stop(key, run)
                if status is None:
                    self.crash(run, f"run timed out after {self.timeout_s:g} s", now - run.t0)
                else:
                    self.record(status)


def crash_row(run: Started, error: str, wall_s: float) -> dict[str, Any]:
    """The store row of a run that ended without a result."""
    return store.make_row(
        run.spec, status="crashed", error=error, started_at=run.at, finished_at=now_iso(), run_wall_s=wall_s
    )
