"""The independent validator rejects every kind of bad route, each with its reason."""

from __future__ import annotations

import numpy as np
import pytest

from fleetwatch.planner import DroneTask, PlanningInstance, validate_routes
from fleetwatch.planner.validate import evaluate_routes


@pytest.mark.parametrize(
    ("route", "reason"),
    [
        ([], "empty route"),
        ([5, 6, 7], "starts at 5, not at origin 4"),
        ([4, 5, 6], "ends at 6, not at destination 7"),
        ([4, 5, 6, 5, 6, 7], "visits a node twice"),
        ([4, 99, 7], "names a node outside the network"),
        ([4, 6, 7], "no arc 4->6"),
        ([4, 0, 1, 2, 3, 7], "flies 50.000 s > budget 30.000 s"),
    ],
    ids=["empty", "wrong-start", "wrong-end", "not-simple", "unknown-node", "disconnected", "over-budget"],
)
def test_each_bad_route_is_rejected_with_its_reason(
    tiny1: PlanningInstance, route: list[int], reason: str
) -> None:
    """Drone 4→7 (3 × 4 grid, 100 m blocks, 10 m/s, budget cut to 30 s): one hand-made
    bad route per rule, rejected with the matching reason."""
    inst = PlanningInstance(
        network=tiny1.network,
        drones=[DroneTask(0, 4, 7, 0.0, 30.0)],
        last_visit=tiny1.last_visit,
        t_now_s=tiny1.t_now_s,
        info=tiny1.info,
        speed_mps=tiny1.speed_mps,
    )
    (check,) = validate_routes(inst, [np.asarray(route, dtype=np.int64)])
    assert not check.ok
    assert reason in check.problem


def test_good_route_and_budget_switch(tiny1: PlanningInstance) -> None:
    """The straight route passes; a long one passes only without the budget check."""
    good, long = [4, 5, 6, 7], [4, 0, 1, 2, 3, 7]
    assert validate_routes(tiny1, [good])[0].ok
    (c,) = validate_routes(tiny1, [long])
    assert c.ok and c.flown_s == pytest.approx(50.0)
    short = PlanningInstance(
        tiny1.network, [DroneTask(0, 4, 7, 0.0, 30.0)], tiny1.last_visit, tiny1.t_now_s, tiny1.info, 10.0
    )
    assert not validate_routes(short, [long])[0].ok
    assert validate_routes(short, [long], check_budget=False)[0].ok


def test_wrong_number_of_routes_is_rejected(tiny2: PlanningInstance) -> None:
    """One route for two drones: every check fails and names the count."""
    checks = validate_routes(tiny2, [[4, 5, 6, 7]])
    assert len(checks) == 2 and not any(c.ok for c in checks)
    assert "1 routes for 2 drones" in checks[0].problem


def test_evaluator_counts_the_earliest_scan_only(tiny2: PlanningInstance) -> None:
    """Two drones on the same segment: only the earlier scan earns (eq. 1, min over visits)."""
    net = tiny2.network
    seg = net.segment_between(4, 5)
    lv = np.full(net.n_segments, tiny2.t_now_s)  # everything just seen: no reward ...
    lv[seg] = 0.0  # ... but the segment 4-5
    inst = PlanningInstance(
        net,
        [DroneTask(0, 4, 5, 0.0, 10.0), DroneTask(1, 4, 5, 7.0, 10.0)],
        lv,
        tiny2.t_now_s,
        tiny2.info,
        10.0,
    )
    rate = float(tiny2.info.rate[seg])
    assert evaluate_routes(inst, [[4, 5], [4, 5]]) == pytest.approx(rate * (tiny2.t_now_s + 10.0))
