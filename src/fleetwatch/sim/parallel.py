"""Planner calls of independent clusters in parallel processes.

Clusters that trigger at the same simulated instant are disjoint and plan with their
own beliefs, so their planner calls are independent. :class:`ClusterPlanner` plans
each cluster's chunks in sequence (later chunks see the earlier chunks' planned visits)
and, with ``workers > 1`` and at least two clusters to plan, maps the clusters over a
process pool. The simulator applies the results in the fixed cluster order, so routes,
logs and metrics are identical to a serial run (only the measured CPU and wall times
of the calls differ). The pool starts on first use (``spawn``), receives the network,
the information model, the planner options and the seed once, and is closed with
:meth:`ClusterPlanner.close`. Every planner setting travels in the options object,
so a worker plans exactly as the parent would.
"""

from __future__ import annotations

import multiprocessing
import signal
import warnings
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

import numpy as np
import numpy.typing as npt

from fleetwatch._errors import FleetwatchWarning
from fleetwatch.information import InformationModel
from fleetwatch.network import RoadNetwork
from fleetwatch.planner import PlannerOptions, PlanResult, plan
from fleetwatch.planner.instance import DroneTask, PlanningInstance
from fleetwatch.planner.validate import scan_times

__all__ = ["ClusterPlanner", "plan_chunked"]

FloatArray = npt.NDArray[np.float64]
Job = tuple[Sequence[Sequence[DroneTask]], FloatArray]
"""One cluster: its drones' tasks split into chunks, and the cluster's belief."""


def plan_chunked(
    network: RoadNetwork,
    info: InformationModel,
    opts: PlannerOptions,
    t_now_s: float,
    speed_mps: float,
    job: Job,
    results: Iterator[PlanResult] | None = None,
    *,
    seed: int = 0,
) -> list[tuple[PlanningInstance, PlanResult]]:
    """Plan one cluster's chunks in order; later chunks see earlier chunks' visits.

    Parameters
    ----------
    network, info, opts, t_now_s, speed_mps
        What every planning instance of the cluster shares.
    job
        The chunks of drone tasks and the cluster's belief.
    results
        Results computed elsewhere (a worker process) to replay instead of planning:
        the instances are rebuilt exactly as the planning run built them.
    seed
        The planner's seed (the run's).

    Returns
    -------
    list of (PlanningInstance, PlanResult)
        One per chunk.
    """
    chunks, belief = job
    seen = np.array(belief, dtype=np.float64, copy=True)
    out = []
    for tasks in chunks:
        inst = PlanningInstance(
            network=network,
            drones=list(tasks),
            last_visit=seen,
            t_now_s=t_now_s,
            info=info,
            speed_mps=speed_mps,
        )
        res = plan(inst, opts, seed=seed) if results is None else next(results)
        out.append((inst, res))
        st = scan_times(inst, res.routes)
        seen = np.where(np.isfinite(st), np.maximum(seen, st), seen)
    return out


# Per-worker-process context, set once by the pool initializer (worker processes only).
_WORKER: dict[str, Any] = {}


def _init_worker(
    network: RoadNetwork, info: InformationModel, opts: PlannerOptions, speed_mps: float, seed: int
) -> None:
    # A terminal's Ctrl-C reaches the whole process group: the parent handles it and
    # shuts the pool down; a worker would only print a KeyboardInterrupt traceback.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _WORKER.update(network=network, info=info, opts=opts, speed=speed_mps, seed=seed)


def _worker_plan(args: tuple[float, Job]) -> list[PlanResult]:
    t_now_s, job = args
    w = _WORKER
    out = plan_chunked(w["network"], w["info"], w["opts"], t_now_s, w["speed"], job, seed=w["seed"])
    return [res for _, res in out]


class ClusterPlanner:
    """Plans the clusters triggered at one instant, serially or on a process pool.

    Parameters
    ----------
    network, info, opts, speed_mps
        Shared by every call of the run.
    workers
        Processes for independent clusters (1: serial, no pool).
    seed
        The planner's seed (the run's).
    """

    def __init__(
        self,
        network: RoadNetwork,
        info: InformationModel,
        opts: PlannerOptions,
        speed_mps: float,
        workers: int = 1,
        *,
        seed: int = 0,
    ) -> None:
        self.network = network
        self.info = info
        self.opts = opts
        self.speed = speed_mps
        self.workers = workers
        self.seed = seed
        self._pool: ProcessPoolExecutor | None = None

    def plan_many(
        self, t_now_s: float, jobs: Sequence[Job]
    ) -> list[list[tuple[PlanningInstance, PlanResult]]]:
        """Plan every cluster of ``jobs``; results in the order of ``jobs``."""
        if self.workers <= 1 or len(jobs) < 2:
            return [self._plan(t_now_s, job) for job in jobs]
        if self._pool is None:
            self._pool = ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=multiprocessing.get_context("spawn"),
                initializer=_init_worker,
                initargs=(self.network, self.info, self.opts, self.speed, self.seed),
            )
        try:
            remote = list(self._pool.map(_worker_plan, [(t_now_s, job) for job in jobs]))
        except BrokenProcessPool:
            # A worker died (e.g. a script without an ``if __name__ == "__main__":``
            # guard). Planning serially gives the same results, so carry on that way.
            self.close()
            self.workers = 1
            warnings.warn(
                "planner worker processes failed to start; planning serially "
                "(guard the script's entry point with if __name__ == '__main__':)",
                FleetwatchWarning,
                stacklevel=2,
            )
            return [self._plan(t_now_s, job) for job in jobs]
        return [self._plan(t_now_s, job, iter(res)) for job, res in zip(jobs, remote, strict=True)]

    def _plan(
        self, t_now_s: float, job: Job, results: Iterator[PlanResult] | None = None
    ) -> list[tuple[PlanningInstance, PlanResult]]:
        return plan_chunked(
            self.network, self.info, self.opts, t_now_s, self.speed, job, results, seed=self.seed
        )

    def close(self) -> None:
        """Shut the worker pool down (if one was started)."""
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None
