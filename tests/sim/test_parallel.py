"""The planner pool: options and seed travel to the worker processes."""

from __future__ import annotations

from fleetwatch.planner import MilpSettings, PlannerOptions, RouteStatus
from fleetwatch.planner.examples import tiny_grid_instance
from fleetwatch.sim.parallel import ClusterPlanner


def test_milp_settings_reach_the_worker_processes() -> None:
    """Non-default MILP settings, set only in the options object, are what a spawned
    worker plans with: every result echoes the time-flow switch and the extra HiGHS
    option, and equals the serial result."""
    inst = tiny_grid_instance(2)
    settings = MilpSettings(time_flow=True, highs_options=("mip_heuristic_effort=0.0",))
    opts = PlannerOptions(planner="milp", time_limit_s=20.0, milp=settings)
    jobs = [([[d]], inst.last_visit) for d in inst.drones]
    pool = ClusterPlanner(inst.network, inst.info, opts, inst.speed_mps, workers=2, seed=3)
    try:
        remote = pool.plan_many(inst.t_now_s, jobs)
    finally:
        pool.close()
    assert pool.workers == 2  # the pool really ran (no serial fallback)
    serial = ClusterPlanner(inst.network, inst.info, opts, inst.speed_mps, seed=3).plan_many(
        inst.t_now_s, jobs
    )
    for (_, res), (_, ref) in zip([r[0] for r in remote], [r[0] for r in serial], strict=True):
        assert res.extra["time_flow"] is True
        assert res.extra["highs_options"] == ["mip_heuristic_effort=0.0"]
        assert res.status == RouteStatus.OPTIMAL
        assert [list(r) for r in res.routes] == [list(r) for r in ref.routes]
