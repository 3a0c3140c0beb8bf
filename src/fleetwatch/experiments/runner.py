"""Run a sweep: every run in parallel, each result stored the moment it finishes.

Two back ends:

- **local** (default): a pool of ``workers`` slots on this machine. Each run gets its
  own worker process (forked from a clean ``forkserver``), which writes the run's
  result file itself. A run that raises is recorded as ``failed`` with its error; a
  worker that dies (killed, out of memory) or exceeds ``timeout_s`` is recorded as
  ``crashed`` and the sweep goes on. One process per run costs a fork (milliseconds)
  and makes it certain which run a dead worker was doing, and it returns the memory of
  a big simulation to the system after every run.
- **Ray** (``ray_address`` given): ``"local"`` starts a Ray instance on this machine
  with ``workers`` CPUs; ``"auto"`` joins the running cluster (``ray start --head``);
  any other value is passed to ``ray.init(address=...)``. Runs are Ray tasks (one CPU
  each) that return their row; the driver writes it. Ray is an optional extra
  (``pip install 'fleetwatch[ray]'``); on a cluster every node needs fleetwatch
  installed.

Restarting the same sweep with the same output folder skips every run that has a
result file with status ``ok`` or ``failed`` and redoes ``crashed`` ones (and the
ones never started), so no run is lost or stored twice. Each run's seed is part of its
sweep point, so the same sweep gives the same results (up to the timing columns).

The function that performs one run is pluggable (``run_fn(params, strategy) ->
metrics``); the default, :func:`simulate_metrics`, runs the simulator. It must be
importable by name (a module-level function) for the worker processes. As with any
``multiprocessing`` program, a script that calls :func:`run_sweep` must do so under
``if __name__ == "__main__":`` (workers import the main module).
"""

from __future__ import annotations

import datetime as _dt
import json
import logging
import multiprocessing as mp
import multiprocessing.connection
import os
import signal
import socket
import sys
import threading
import time
import traceback as _tb
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fleetwatch._errors import ConfigError, FleetwatchError, MissingExtraError
from fleetwatch._signals import sigterm_raises
from fleetwatch.experiments import store
from fleetwatch.experiments.sweepfile import RunSpec, Sweep, load_sweep
from fleetwatch.params import Parameters

__all__ = [
    "RunFunction",
    "SweepOutcome",
    "execute_run",
    "run_sweep",
    "simulate_metrics",
]

RunFunction = Callable[[Parameters, str], Mapping[str, Any]]
"""Performs one run: ``(params, strategy) -> metrics dict``."""

_POLL_S = 0.5  # how often the local scheduler checks timeouts while waiting


def simulate_metrics(params: Parameters, strategy: str) -> dict[str, Any]:
    """Run one simulation and return its metrics (the default run function).

    Parameters
    ----------
    params
        Resolved parameters (network, seed, fleet…).
    strategy
        The strategy to simulate.

    Returns
    -------
    dict
        ``fleetwatch.sim.simulate(params, strategy).metrics``.
    """
    from fleetwatch.sim import simulate

    return dict(simulate(params, strategy).metrics)


@dataclass
class SweepOutcome:
    """What a call of :func:`run_sweep` did.

    Attributes
    ----------
    out_dir
        The output folder.
    planned
        Number of runs in the sweep.
    skipped
        Runs already finished before this call (not run again).
    ok, failed, crashed
        Runs of this call by outcome.
    run_ids
        Every planned run id, in sweep order.
    """

    out_dir: Path
    planned: int = 0
    skipped: int = 0
    ok: int = 0
    failed: int = 0
    crashed: int = 0
    run_ids: list[str] = field(default_factory=list)

    @property
    def done(self) -> int:
        """Runs that have a result now (skipped + this call's)."""
        return self.skipped + self.ok + self.failed + self.crashed

    def count(self, status: str) -> None:
        """Count one result of this call."""
        setattr(self, status, getattr(self, status) + 1)


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="milliseconds")


def execute_run(spec: RunSpec, run_fn: RunFunction | None = None) -> dict[str, Any]:
    """Perform one run and return its store row (never raises for a failing run).

    Parameters
    ----------
    spec
        The run.
    run_fn
        Run function; default :func:`simulate_metrics`.

    Returns
    -------
    dict
        The row (status ``ok``, or ``failed`` with the error and traceback).
    """
    fn = run_fn or simulate_metrics
    started = _now()
    t0 = time.perf_counter()
    try:
        metrics = fn(spec.params, spec.strategy)
    except Exception as exc:
        error = f"{type(exc).__name__}: {exc}".splitlines()[0] if str(exc) else type(exc).__name__
        return store.make_row(
            spec,
            status="failed",
            error=error,
            traceback=_tb.format_exc(),
            started_at=started,
            finished_at=_now(),
            run_wall_s=time.perf_counter() - t0,
        )
    return store.make_row(
        spec,
        status="ok",
        metrics=metrics,
        started_at=started,
        finished_at=_now(),
        run_wall_s=time.perf_counter() - t0,
    )


def run_sweep(
    sweep: Sweep | str | Path,
    out_dir: str | Path | None = None,
    *,
    workers: int | None = None,
    ray_address: str | None = None,
    ray_timeout_s: float = 30.0,
    run_fn: RunFunction | None = None,
    timeout_s: float | None = None,
    retry_failed: bool = False,
    progress: bool = True,
) -> SweepOutcome:
    """Run every unfinished run of a sweep and store each result as it finishes.

    Parameters
    ----------
    sweep
        A :class:`Sweep` or the path of a sweep file.
    out_dir
        Output folder; default ``<sweep name>.results`` in the working directory.
    workers
        Parallel runs (local pool, or CPUs of a ``ray_address="local"`` instance);
        default: the number of CPUs.
    ray_address
        ``None`` for the local pool; ``"local"``, ``"auto"`` or a cluster address for Ray.
    ray_timeout_s
        Give up joining a Ray cluster (``"auto"`` or an address) that does not answer
        within this many seconds.
    run_fn
        Function performing one run (module-level, importable); default
        :func:`simulate_metrics`.
    timeout_s
        Wall-time limit of one run; a run over it is stopped and recorded as crashed.
    retry_failed
        Also redo runs recorded as ``failed``.
    progress
        Show a progress bar with ETA on stderr.

    Returns
    -------
    SweepOutcome
        Counts of what happened.

    Raises
    ------
    ConfigError
        Bad ``workers``, ``timeout_s`` or ``ray_timeout_s``.
    FleetwatchError
        Another sweep holds the output folder, or Ray cannot start or does not answer.
    """
    sw = sweep if isinstance(sweep, Sweep) else load_sweep(sweep)
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers {workers} must be ≥ 1")
    if timeout_s is not None and not timeout_s > 0:
        raise ConfigError(f"--timeout {timeout_s} must be positive (seconds)")
    if not ray_timeout_s > 0:
        raise ConfigError(f"--ray-timeout {ray_timeout_s} must be positive (seconds)")
    n_workers = workers or os.cpu_count() or 1
    out = Path(out_dir) if out_dir is not None else Path(f"{sw.name}.results")
    if ray_address not in (None, "local", "auto"):
        # Before the output folder and the progress bar: a wrong address fails at once.
        _probe_address(ray_address, ray_timeout_s)
    outcome = SweepOutcome(out_dir=out, planned=len(sw.runs), run_ids=[r.run_id for r in sw.runs])
    with store.lock_store(out):
        store.remove_stale_tmp(out)
        _write_plan(out, sw)
        done = store.finished_runs(out)
        keep = {"ok", "failed"} - ({"failed"} if retry_failed else set())
        todo = [r for r in sw.runs if done.get(r.run_id) not in keep]
        outcome.skipped = len(sw.runs) - len(todo)
        bar = _progress_bar(len(sw.runs), outcome.skipped, enabled=progress)
        try:
            if ray_address is None:
                _run_local(todo, out, n_workers, run_fn, timeout_s, outcome, bar)
            else:
                _run_ray(todo, out, ray_address, ray_timeout_s, workers, run_fn, timeout_s, outcome, bar)
        finally:
            bar.close()
    return outcome


def _write_plan(out: Path, sw: Sweep) -> None:
    plan = {
        "sweep": sw.name,
        "description": sw.description,
        "swept": list(sw.swept),
        "runs": [{"run_id": r.run_id, **r.point} for r in sw.runs],
    }
    tmp = out / ".plan.json.tmp"
    tmp.write_text(json.dumps(plan, indent=1, default=str) + "\n", encoding="utf-8")
    tmp.replace(out / "plan.json")
    if sw.source:
        tmp = out / ".sweep.toml.tmp"
        tmp.write_text(sw.source, encoding="utf-8")
        tmp.replace(out / "sweep.toml")


class _Bar:
    """A tqdm bar (stderr) that also counts outcomes in its postfix."""

    def __init__(self, total: int, initial: int, enabled: bool) -> None:
        from tqdm import tqdm

        self._bar = tqdm(
            total=total,
            initial=initial,
            desc="sweep",
            unit="run",
            file=sys.stderr,
            disable=not enabled,
            dynamic_ncols=True,
            smoothing=0.1,
        )

    def update(self, outcome: SweepOutcome) -> None:
        self._bar.set_postfix(ok=outcome.ok, failed=outcome.failed, crashed=outcome.crashed, refresh=False)
        self._bar.update(1)

    def close(self) -> None:
        self._bar.close()


def _progress_bar(total: int, initial: int, *, enabled: bool) -> _Bar:
    return _Bar(total, initial, enabled)


def _child(spec: RunSpec, run_fn: RunFunction | None, out: str) -> None:
    """Body of a local worker process: one run, written by the worker itself."""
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
    ctx.set_forkserver_preload(["fleetwatch.experiments.runner", "fleetwatch.sim"])
    return ctx


def _crash_row(spec: RunSpec, error: str, started: str, wall: float) -> dict[str, Any]:
    return store.make_row(
        spec, status="crashed", error=error, started_at=started, finished_at=_now(), run_wall_s=wall
    )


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


def _run_local(
    todo: Sequence[RunSpec],
    out: Path,
    workers: int,
    run_fn: RunFunction | None,
    timeout_s: float | None,
    outcome: SweepOutcome,
    bar: _Bar,
) -> None:
    if not todo:
        return
    ctx = _mp_context()
    pending = deque(todo)
    # sentinel → (process, spec, monotonic start, ISO start)
    running: dict[int, tuple[Any, RunSpec, float, str]] = {}
    with sigterm_raises():
        try:
            while pending or running:
                while pending and len(running) < workers:
                    spec = pending.popleft()
                    proc = ctx.Process(
                        target=_child, args=(spec, run_fn, str(out)), name=f"fleetwatch-run-{spec.run_id}"
                    )
                    proc.start()
                    running[proc.sentinel] = (proc, spec, time.monotonic(), _now())
                ready = mp.connection.wait(list(running), timeout=_POLL_S)
                for sentinel in ready:
                    assert isinstance(sentinel, int)  # wait() returns the sentinels given
                    proc, spec, t0, started = running.pop(sentinel)
                    proc.join()
                    status = _status_of(out, spec.run_id)
                    if status is None:
                        status = "crashed"
                        store.write_row(
                            out,
                            _crash_row(spec, _exit_text(proc.exitcode), started, time.monotonic() - t0),
                        )
                    outcome.count(status)
                    bar.update(outcome)
                if timeout_s is not None:
                    now = time.monotonic()
                    for sentinel, (proc, spec, t0, started) in list(running.items()):
                        if now - t0 > timeout_s:
                            proc.kill()
                            proc.join()
                            del running[sentinel]
                            if _status_of(out, spec.run_id) is None:
                                store.write_row(
                                    out,
                                    _crash_row(
                                        spec, f"run timed out after {timeout_s:g} s", started, now - t0
                                    ),
                                )
                                outcome.count("crashed")
                            else:  # it finished just before the kill
                                outcome.count(str(_status_of(out, spec.run_id)))
                            bar.update(outcome)
        finally:
            # Interrupted (Ctrl-C, SIGTERM) or an error: stop the workers; their runs
            # have no file and are redone when the sweep is restarted.
            for proc, _spec, _t0, _started in running.values():
                proc.kill()
            for proc, _spec, _t0, _started in running.values():
                proc.join()


def _status_of(out: Path, rid: str) -> str | None:
    path = out / store.RUNS_DIR / f"{rid}.parquet"
    if not path.is_file():
        return None
    import pyarrow.parquet as pq

    return str(pq.read_table(path, columns=["status"]).column("status")[0].as_py())


def _ray_task(spec: RunSpec, run_fn: RunFunction | None) -> dict[str, Any]:
    """Body of a Ray task: one run, returned to the driver."""
    return execute_run(spec, run_fn)


def _probe_address(address: str, timeout_s: float) -> None:
    """Fail fast when nothing listens at a cluster address (``ray.init`` would wait long).

    One TCP connection to the address the user gave (``host:port`` or
    ``ray://host:port``; Ray's default ports when the port is left out), nothing else.
    """
    client = address.startswith("ray://")
    hostport = address.removeprefix("ray://")
    host, sep, port = hostport.rpartition(":")
    if not sep or hostport.endswith("]"):  # no port, or a bare [IPv6] literal
        host, port = hostport, "10001" if client else "6379"
    elif not port.isdigit():
        raise ConfigError(
            f"--ray {address}: the port {port!r} is not a number; give HOST:PORT, e.g. 10.0.0.5:6379"
        )
    host = host.strip("[]")  # an IPv6 literal
    try:
        with socket.create_connection((host, int(port)), timeout=timeout_s):
            pass
    except (OSError, ValueError) as exc:
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc) or type(exc).__name__
        raise FleetwatchError(
            f"no Ray cluster answers at {address!r} ({why}); start one with 'ray start --head', "
            "check the address, or use --ray local"
        ) from None


def _not_main_thread_note(record: logging.LogRecord) -> bool:
    # Ray notes that it sets no SIGTERM handler outside the main thread; the sweep sets
    # its own (sigterm_raises), so the note would only puzzle the user.
    return not record.getMessage().startswith("SIGTERM handler is not set")


def _init_within(ray: Any, address: str, timeout_s: float, kwargs: dict[str, Any]) -> None:
    """``ray.init(address=address)``, given up after ``timeout_s`` (a cluster that hangs)."""
    box: dict[str, BaseException] = {}

    def target() -> None:
        try:
            ray.init(address=address, **kwargs)
        except BaseException as exc:  # handed to the caller
            box["error"] = exc

    # A daemon thread: if Ray never answers, the process may still end.
    thread = threading.Thread(target=target, name="fleetwatch-ray-init", daemon=True)
    worker_log = logging.getLogger("ray._private.worker")
    worker_log.addFilter(_not_main_thread_note)
    try:
        thread.start()
        thread.join(timeout_s)
    finally:
        worker_log.removeFilter(_not_main_thread_note)
    if thread.is_alive():
        raise FleetwatchError(
            f"the Ray cluster at {address!r} did not answer within {timeout_s:g} s; check that it "
            "runs ('ray status'), raise --ray-timeout, or use --ray local"
        )
    if "error" in box:
        raise box["error"]


def _init_ray(ray: Any, address: str, workers: int | None, timeout_s: float = 30.0) -> bool:
    """Connect to / start Ray; return whether this call started it (and must stop it)."""
    if ray.is_initialized():
        return False
    kwargs: dict[str, Any] = {"include_dashboard": False, "logging_level": "warning"}
    try:
        if address == "local":
            ray.init(num_cpus=workers or os.cpu_count() or 1, **kwargs)
        else:
            if workers is not None:
                raise ConfigError("--workers applies to --ray local only; a cluster has its own CPUs")
            _init_within(ray, address, timeout_s, kwargs)
    except (ConnectionError, RuntimeError, ValueError) as exc:
        text = str(exc).splitlines()
        raise FleetwatchError(
            f"cannot connect to the Ray cluster at {address!r} ({text[0] if text else type(exc).__name__}); "
            "start one with 'ray start --head' or use --ray local"
        ) from None
    return True


def _run_ray(
    todo: Sequence[RunSpec],
    out: Path,
    address: str,
    ray_timeout_s: float,
    workers: int | None,
    run_fn: RunFunction | None,
    timeout_s: float | None,
    outcome: SweepOutcome,
    bar: _Bar,
) -> None:
    try:
        import ray
    except ImportError:
        raise MissingExtraError("Ray sweeps", "ray") from None
    if not todo:
        return
    started_here = _init_ray(ray, address, workers, ray_timeout_s)
    try:
        task = ray.remote(num_cpus=1, max_retries=1)(_ray_task)
        # At most one task per cluster CPU in flight: a sweep of thousands of runs does
        # not fill the object store, and a task starts when submitted, so the timeout
        # (counted from submission) measures the run.
        capacity = max(1, int(ray.cluster_resources().get("CPU", 1)))
        pending = deque(todo)
        flight: dict[Any, tuple[RunSpec, float, str]] = {}
        with sigterm_raises():
            try:
                while pending or flight:
                    while pending and len(flight) < capacity:
                        spec = pending.popleft()
                        flight[task.remote(spec, run_fn)] = (spec, time.monotonic(), _now())
                    ready, _ = ray.wait(list(flight), num_returns=1, timeout=_POLL_S)
                    for ref in ready:
                        spec, t0, started = flight.pop(ref)
                        try:
                            row = ray.get(ref)
                        except ray.exceptions.RayError as exc:
                            text = str(exc).strip().splitlines()
                            row = _crash_row(
                                spec,
                                f"Ray task died: {type(exc).__name__}: {text[0] if text else ''}",
                                started,
                                time.monotonic() - t0,
                            )
                        store.write_row(out, row)
                        outcome.count(str(row["status"]))
                        bar.update(outcome)
                    if timeout_s is not None:
                        now = time.monotonic()
                        for ref, (spec, t0, started) in list(flight.items()):
                            if now - t0 > timeout_s:
                                ray.cancel(ref, force=True)
                                del flight[ref]
                                why = f"run timed out after {timeout_s:g} s"
                                store.write_row(out, _crash_row(spec, why, started, now - t0))
                                outcome.count("crashed")
                                bar.update(outcome)
            finally:
                for ref in flight:
                    ray.cancel(ref, force=True)
    finally:
        if started_here:
            ray.shutdown()
