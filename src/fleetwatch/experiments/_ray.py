"""The Ray back end: runs are Ray tasks (one CPU each) that return their row to the driver.

``"local"`` starts a Ray instance on this machine; ``"auto"`` joins the running cluster
(``ray start --head``); any other address is passed to ``ray.init(address=...)``. Ray is
an optional extra (``pip install 'fleetwatch[ray]'``).
"""

from __future__ import annotations

import logging
import os
import socket
import threading
from collections import deque
from collections.abc import Sequence
from typing import Any

from fleetwatch._errors import ConfigError, FleetwatchError, MissingExtraError
from fleetwatch._signals import sigterm_raises
from fleetwatch.experiments import store
from fleetwatch.experiments._inflight import InFlight, Started, crash_row
from fleetwatch.experiments.runner import RunFunction, execute_run
from fleetwatch.experiments.sweepfile import RunSpec

__all__ = ["probe_address", "run_ray"]

_POLL_S = 0.5  # how often the driver checks timeouts while waiting


def _ray_task(spec: RunSpec, run_fn: RunFunction | None) -> dict[str, Any]:
    """Body of a Ray task: one run, returned to the driver."""
    return execute_run(spec, run_fn)


def probe_address(address: str, timeout_s: float) -> None:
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


def _collect(ray: Any, flight: InFlight[Any], ref: Any) -> None:
    run = flight.pop(ref)
    try:
        row = ray.get(ref)
    except ray.exceptions.RayError as exc:
        text = str(exc).strip().splitlines()
        row = crash_row(run, f"Ray task died: {type(exc).__name__}: {text[0] if text else ''}", run.wall_s())
    store.write_row(flight.out, row)
    flight.record(str(row["status"]))


def _cancel(ray: Any, ref: Any, _run: Started) -> None:
    ray.cancel(ref, force=True)  # the driver writes the rows, so a cancelled run has none


def run_ray(
    todo: Sequence[RunSpec],
    address: str,
    *,
    ray_timeout_s: float,
    workers: int | None,
    run_fn: RunFunction | None,
    flight: InFlight[Any],
) -> None:
    """Run ``todo`` as Ray tasks at ``address``, recording each outcome in ``flight``."""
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
        with sigterm_raises():
            try:
                while pending or len(flight):
                    while pending and len(flight) < capacity:
                        spec = pending.popleft()
                        flight.start(task.remote(spec, run_fn), spec)
                    ready, _ = ray.wait(list(flight), num_returns=1, timeout=_POLL_S)
                    for ref in ready:
                        _collect(ray, flight, ref)
                    flight.expire(lambda ref, run: _cancel(ray, ref, run))
            finally:
                for ref in flight:
                    ray.cancel(ref, force=True)
    finally:
        if started_here:
            ray.shutdown()
