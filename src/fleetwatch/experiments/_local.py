"""The local back end: one worker process per run, at most ``workers`` at a time.

Each worker writes its run's result file itself, so a worker that dies leaves no file
and is recorded as ``crashed``; the scheduler never guesses which run a dead worker did.
"""

from __future__ import annotations

import multiprocessing as mp
import multiprocessing.connection
import signal
from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from fleetwatch._signals import sigterm_raises
from fleetwatch.experiments import store
from fleetwatch.experiments._inflight import InFlight, Started
from fleetwatch.experiments.runner import RunFunction, execute_run
from fleetwatch.experiments.sweepfile import RunSpec

__all__ = ["run_local"]

_POLL_S = 0.5  # how often the scheduler checks timeouts while waiting


def _child(spec: RunSpec, run_fn: RunFunction | None, out: str) -> None:
    """Body of a worker process: one run, written by the worker itself."""
    store.write_row(out, execute_run(spec, run_fn))


def _mp_context() -> Any:
    # forkserver: workers fork from a small clean server process, not from the sweep
    # process (which has a tqdm thread); fall back to spawn where it does not exist.
    try:
        ctx = mp.get_context("forkserver")
    except ValueError:  # pragma: no cover - Windows
        return mp.get_context("spawn")
    # Preloaded once in the server, so a run does not pay for importing them; a module
    # that fails to import is skipped by multiprocessing (the run then imports it).
    ctx.set_forkserver_preload(["fleetwatch.experiments._local", "fleetwatch.sim"])
    return ctx


def _exit_text(code: int | None) -> str:
    if code is not None and code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"worker process was killed by {name} before writing a result"
    # A script that starts a sweep without a main guard is re-run by every worker
    # (multiprocessing imports the main module) and exits there: say so.
    return (
        f"worker process ended with exit code {code} before writing a result (a script that "
        "starts a sweep must guard it with: if __name__ == '__main__')"
    )


def status_of(out: Path, rid: str) -> str | None:
    """The status stored for run ``rid``, or ``None`` when it has no result file."""
    path = out / store.RUNS_DIR / f"{rid}.parquet"
    if not path.is_file():
        return None
    import pyarrow.parquet as pq

    return str(pq.read_table(path, columns=["status"]).column("status")[0].as_py())


def _finish(flight: InFlight[int], sentinel: int) -> None:
    run = flight.pop(sentinel)
    run.handle.join()
    status = status_of(flight.out, run.spec.run_id)
    if status is None:
        flight.crash(run, _exit_text(run.handle.exitcode))
    else:
        flight.record(status)


def _kill(flight: InFlight[int], _sentinel: int, run: Started) -> str | None:
    run.handle.kill()
    run.handle.join()
    return status_of(flight.out, run.spec.run_id)  # it may have finished just before the kill


def run_local(
    todo: Sequence[RunSpec], workers: int, run_fn: RunFunction | None, flight: InFlight[int]
) -> None:
    """Run ``todo`` on ``workers`` local processes, recording each outcome in ``flight``."""
    if not todo:
        return
    ctx = _mp_context()
    pending = deque(todo)
    with sigterm_raises():
        try:
            while pending or len(flight):
                while pending and len(flight) < workers:
                    spec = pending.popleft()
                    proc = ctx.Process(
                        target=_child,
                        args=(spec, run_fn, str(flight.out)),
                        name=f"fleetwatch-run-{spec.run_id}",
                    )
                    proc.start()
                    flight.start(proc.sentinel, spec, proc)
                for sentinel in mp.connection.wait(list(flight), timeout=_POLL_S):
                    assert isinstance(sentinel, int)  # wait() returns the sentinels given
                    _finish(flight, sentinel)
                flight.expire(lambda key, run: _kill(flight, key, run))
        finally:
            # Interrupted (Ctrl-C, SIGTERM) or an error: stop the workers; their runs
            # have no file and are redone when the sweep is restarted.
            for proc in flight.handles():
                proc.kill()
            for proc in flight.handles():
                proc.join()
