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

import json
import os
import sys
import time
import traceback as _tb
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypedDict, Unpack

from fleetwatch._errors import ConfigError
from fleetwatch.experiments import store
from fleetwatch.experiments._inflight import InFlight
from fleetwatch.experiments._inflight import now_iso as _now
from fleetwatch.experiments.sweepfile import RunSpec, Sweep, load_sweep
from fleetwatch.params import Parameters

__all__ = [
    "RunFunction",
    "SweepOptions",
    "SweepOutcome",
    "execute_run",
    "run_sweep",
    "simulate_metrics",
]

RunFunction = Callable[[Parameters, str], Mapping[str, Any]]
"""Performs one run: ``(params, strategy) -> metrics dict``."""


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


class SweepOptions(TypedDict, total=False):
    """The keyword options of :func:`run_sweep` (see there)."""

    workers: int | None
    ray_address: str | None
    ray_timeout_s: float
    run_fn: RunFunction | None
    timeout_s: float | None
    retry_failed: bool
    progress: bool


@dataclass(frozen=True)
class _Options:
    """:class:`SweepOptions` with their defaults, checked."""

    workers: int | None = None
    ray_address: str | None = None
    ray_timeout_s: float = 30.0
    run_fn: RunFunction | None = None
    timeout_s: float | None = None
    retry_failed: bool = False
    progress: bool = True

    def __post_init__(self) -> None:
        if self.workers is not None and self.workers < 1:
            raise ConfigError(f"--workers {self.workers} must be ≥ 1")
        if self.timeout_s is not None and not self.timeout_s > 0:
            raise ConfigError(f"--timeout {self.timeout_s} must be positive (seconds)")
        if not self.ray_timeout_s > 0:
            raise ConfigError(f"--ray-timeout {self.ray_timeout_s} must be positive (seconds)")


def run_sweep(
    sweep: Sweep | str | Path, out_dir: str | Path | None = None, **options: Unpack[SweepOptions]
) -> SweepOutcome:
    """Run every unfinished run of a sweep and store each result as it finishes.

    Parameters
    ----------
    sweep
        A :class:`Sweep` or the path of a sweep file.
    out_dir
        Output folder; default ``<sweep name>.results`` in the working directory.
    **options
        Keyword-only options (:class:`SweepOptions`):

        ``workers``
            Parallel runs (local pool, or CPUs of a ``ray_address="local"`` instance);
            default: the number of CPUs.
        ``ray_address``
            ``None`` for the local pool; ``"local"``, ``"auto"`` or a cluster address for Ray.
        ``ray_timeout_s``
            Give up joining a Ray cluster (``"auto"`` or an address) that does not answer
            within this many seconds (default 30).
        ``run_fn``
            Function performing one run (module-level, importable); default
            :func:`simulate_metrics`.
        ``timeout_s``
            Wall-time limit of one run; a run over it is stopped and recorded as crashed.
        ``retry_failed``
            Also redo runs recorded as ``failed`` (default ``False``).
        ``progress``
            Show a progress bar with ETA on stderr (default ``True``).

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
    # The back ends import this module's public names: import them here, not above.
    from fleetwatch.experiments import _local, _ray

    sw = sweep if isinstance(sweep, Sweep) else load_sweep(sweep)
    opts = _Options(**options)
    out = Path(out_dir) if out_dir is not None else Path(f"{sw.name}.results")
    if opts.ray_address not in (None, "local", "auto"):
        # Before the output folder and the progress bar: a wrong address fails at once.
        _ray.probe_address(opts.ray_address, opts.ray_timeout_s)
    outcome = SweepOutcome(out_dir=out, planned=len(sw.runs), run_ids=[r.run_id for r in sw.runs])
    with store.lock_store(out):
        store.remove_stale_tmp(out)
        _write_plan(out, sw)
        done = store.finished_runs(out)
        keep = {"ok", "failed"} - ({"failed"} if opts.retry_failed else set())
        todo = [r for r in sw.runs if done.get(r.run_id) not in keep]
        outcome.skipped = len(sw.runs) - len(todo)
        bar = _Bar(len(sw.runs), outcome.skipped, enabled=opts.progress)
        try:
            if opts.ray_address is None:
                n_workers = opts.workers or os.cpu_count() or 1
                _local.run_local(todo, n_workers, opts.run_fn, InFlight(out, outcome, bar, opts.timeout_s))
            else:
                _ray.run_ray(
                    todo,
                    opts.ray_address,
                    ray_timeout_s=opts.ray_timeout_s,
                    workers=opts.workers,
                    run_fn=opts.run_fn,
                    flight=InFlight(out, outcome, bar, opts.timeout_s),
                )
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
