"""metrics_from_logs gives exactly the metrics the simulator reports."""

from __future__ import annotations

import numpy as np
import pytest

from fleetwatch import Parameters
from fleetwatch.network import RoadNetwork
from fleetwatch.params import STRATEGIES
from fleetwatch.planner.validate import BUDGET_TOL_S
from fleetwatch.runfolder.metrics import metrics_from_logs
from fleetwatch.runfolder.schema import ALL_METRIC_KEYS
from fleetwatch.sim import simulate


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_metrics_from_logs_equal_the_simulators_bit_for_bit(
    grid6: RoadNetwork, small_params: Parameters, strategy: str
) -> None:
    """From the in-memory log tables of a real run, every metric equals the reported one
    with ``==`` (floats bit for bit); only the wall time is passed in."""
    result = simulate(small_params, strategy, network=grid6, strict=True)
    got = metrics_from_logs(
        result.tables,
        network=grid6,
        params=small_params,
        wall_s=result.metrics["wall_s"],
        violations=result.violations,
    )
    assert tuple(got) == ALL_METRIC_KEYS == tuple(result.metrics)
    for key in ALL_METRIC_KEYS:
        assert got[key] == result.metrics[key], key
        assert type(got[key]) is type(result.metrics[key]), key


def test_metrics_from_logs_at_the_horizon_cap(grid6: RoadNetwork, small_params: Parameters) -> None:
    """A run stopped by the horizon cap: the end time and the cap flag follow from the
    undelivered parcels and the metrics still equal the simulator's."""
    params = small_params.replace(**{"simulation.horizon_cap_s": 200.0})
    result = simulate(params, "decentralized", network=grid6)
    assert result.metrics["horizon_cap_hit"]
    got = metrics_from_logs(result.tables, network=grid6, params=params, wall_s=result.metrics["wall_s"])
    assert got == result.metrics


def _hand_tables(delivered_s: list[float]) -> dict[str, dict[str, list]]:
    """Log tables of a made-up run on the 2 × 2 grid (nodes 0 (0,0), 1 (100,0), 2 (0,100), 3 (100,100))."""
    return {
        "trajectory": {
            "segment": [0, 1, 0],
            "t_end_s": [10.0, 20.0, 30.0],
            "info_gain": [1.5, 2.0, 0.25],
            "battery_pct": [90.0, 80.0, 70.0],
        },
        "parcels": {
            "origin": [0, 0, 1],
            "destination": [3, 1, 3],
            "pickup_s": [0.0, 5.0, 0.0],
            "delivered_s": delivered_s,
            "delay_pct": [75.0, 0.0, 50.0],
            "refused": [0, 0, 0],
        },
        "planner_calls": {
            "cpu_s": [0.1, 0.2, 0.6],
            "fallback_reason": ["", "time_limit: drone 3", "infeasible : drone 4"],
        },
        "events": {
            "cluster": ["1;2", "1;2;3", "4;5;6;7", ""],
            "kind": ["merge", "replan", "deliver", "merge"],
        },
        "drones": {"start_battery_pct": [100.0, 95.0]},
    }


HAND_PARAMS = Parameters().replace(**{"fleet.speed_mps": 10.0, "planning.detour_alpha": 0.5})


def test_metrics_of_hand_made_logs() -> None:
    """Every metric of a small hand-made log, computed by hand.

    Gain 1.5 + 2 + 0.25; segments 0 and 1 of 4 scanned (last at 30 s and 20 s); all
    parcels delivered, the last at 35 s; parcel 0 flies 35 s > 1.5 × 20 s (an overrun),
    parcel 2 flies exactly 1.5 × 10 s (not one); only merge and replan events count
    as clusters."""
    net = RoadNetwork.grid(2, 2, 100.0)
    got = metrics_from_logs(
        _hand_tables([35.0, 15.0, 15.0]), network=net, params=HAND_PARAMS, wall_s=1.25, violations=["x"]
    )
    assert tuple(got) == ALL_METRIC_KEYS
    assert got == {
        "total_info_gain": 3.75,
        "coverage_pct": 50.0,
        "aoi_pct": pytest.approx(100.0 * (5.0 + 15.0 + 35.0 + 35.0) / 4 / 35.0, rel=1e-12),
        "delivery_delay_pct": pytest.approx(125.0 / 3, rel=1e-12),
        "planner_calls": 3,
        "cpu_s_per_call": pytest.approx(0.3, rel=1e-12),
        "parcels_delivered": 3,
        "parcels_refused": 0,
        "horizon_s": 35.0,
        "horizon_cap_hit": False,
        "fallbacks": {"infeasible": 1, "time_limit": 1},
        "largest_cluster": 3,
        "min_battery_pct": 70.0,
        "mean_last_visit_s": 12.5,  # segments 0 and 1 last seen at 30 and 20 s, 2 and 3 never
        "wall_s": 1.25,
        "budget_overruns": 1,
        "invariant_violations": 1,
    }
    assert list(got["fallbacks"]) == ["infeasible", "time_limit"]
    assert isinstance(got["horizon_cap_hit"], bool) and isinstance(got["largest_cluster"], int)


def test_metrics_when_a_parcel_is_undelivered() -> None:
    """An undelivered parcel means the horizon cap stopped the run: the end time is the cap
    and only delivered parcels count for delay and overruns."""
    net = RoadNetwork.grid(2, 2, 100.0)
    params = HAND_PARAMS.replace(**{"simulation.horizon_cap_s": 100.0})
    got = metrics_from_logs(_hand_tables([np.nan, 15.0, 15.0]), network=net, params=params, wall_s=0.0)
    assert got["horizon_cap_hit"] is True and got["horizon_s"] == 100.0
    assert got["parcels_delivered"] == 2
    assert got["delivery_delay_pct"] == pytest.approx(25.0)
    assert got["budget_overruns"] == 0
    assert got["aoi_pct"] == pytest.approx(100.0 * (70.0 + 80.0 + 100.0 + 100.0) / 4 / 100.0)
    assert got["invariant_violations"] == 0


def test_metrics_with_explicit_end_of_a_stalled_run() -> None:
    """A stalled run passes its own end time and cap flag, which override the parcels'."""
    net = RoadNetwork.grid(2, 2, 100.0)
    got = metrics_from_logs(
        _hand_tables([np.nan, 15.0, 15.0]),
        network=net,
        params=HAND_PARAMS,
        wall_s=0.0,
        end_s=40.0,
        capped=False,
    )
    assert got["horizon_cap_hit"] is False and got["horizon_s"] == 40.0
    assert got["aoi_pct"] == pytest.approx(100.0 * (10.0 + 20.0 + 40.0 + 40.0) / 4 / 40.0)


def test_metrics_of_a_run_with_nothing_logged() -> None:
    """No scans, calls, events or deliveries: zeros, cluster 1, battery from the start charges."""
    net = RoadNetwork.grid(2, 2, 100.0)
    empty = {
        "trajectory": {"segment": [], "t_end_s": [], "info_gain": [], "battery_pct": []},
        "parcels": {
            "origin": [],
            "destination": [],
            "pickup_s": [],
            "delivered_s": [],
            "delay_pct": [],
            "refused": [],
        },
        "planner_calls": {"cpu_s": [], "fallback_reason": []},
        "events": {"cluster": [], "kind": []},
        "drones": {"start_battery_pct": [88.0]},
    }
    got = metrics_from_logs(empty, network=net, params=HAND_PARAMS, wall_s=0.5)
    assert got["total_info_gain"] == 0.0 and got["coverage_pct"] == 0.0
    assert got["horizon_s"] == 0.0 and got["horizon_cap_hit"] is False
    assert got["delivery_delay_pct"] == 0.0 and got["cpu_s_per_call"] == 0.0
    assert got["planner_calls"] == 0 and got["fallbacks"] == {}
    assert got["largest_cluster"] == 1 and got["min_battery_pct"] == 88.0
    assert got["aoi_pct"] == 0.0
    empty["drones"] = {"start_battery_pct": []}
    assert metrics_from_logs(empty, network=net, params=HAND_PARAMS, wall_s=0.5)["min_battery_pct"] == 100.0


def test_merge_and_replan_events_both_count_as_clusters() -> None:
    """The largest cluster is the most members of any merge or replan event; others are ignored."""
    net = RoadNetwork.grid(2, 2, 100.0)
    tables = _hand_tables([35.0, 15.0, 15.0])
    tables["events"] = {"cluster": ["1;2;3;4", "1;2", "1;2;3;4;5"], "kind": ["merge", "replan", "deliver"]}
    assert metrics_from_logs(tables, network=net, params=HAND_PARAMS, wall_s=0.0)["largest_cluster"] == 4
    tables["events"] = {"cluster": ["1;2", "1;2;3;4"], "kind": ["merge", "replan"]}
    assert metrics_from_logs(tables, network=net, params=HAND_PARAMS, wall_s=0.0)["largest_cluster"] == 4


def test_overrun_tolerance_and_early_scans() -> None:
    """A delivery within the 1 µs tolerance of its budget is no overrun; a scan ending
    before 1 s still covers its segment; an end time below 1 s is not rounded up."""
    net = RoadNetwork.grid(2, 2, 100.0)
    tables = _hand_tables([35.0, 15.0, 15.0])
    tables["parcels"]["delivered_s"] = [20.0 * 1.5 + BUDGET_TOL_S, 15.0, 15.0]
    tables["trajectory"]["t_end_s"] = [0.5, 20.0, 30.0]
    tables["trajectory"]["segment"] = [2, 1, 0]
    got = metrics_from_logs(tables, network=net, params=HAND_PARAMS, wall_s=0.0)
    assert got["budget_overruns"] == 0
    assert got["coverage_pct"] == 75.0
    short = metrics_from_logs(
        _hand_tables([35.0, 15.0, 15.0]) | {"trajectory": {k: [] for k in tables["trajectory"]}},
        network=net,
        params=HAND_PARAMS,
        wall_s=0.0,
        end_s=0.5,
        capped=False,
    )
    assert short["aoi_pct"] == 100.0


def test_log_columns_of_unequal_length_are_refused() -> None:
    """A table whose columns differ in length (a damaged log) raises instead of truncating."""
    net = RoadNetwork.grid(2, 2, 100.0)
    tables = _hand_tables([35.0, 15.0, 15.0])
    tables["events"] = {"cluster": ["1;2", "1;2;3"], "kind": ["merge"]}
    with pytest.raises(ValueError):
        metrics_from_logs(tables, network=net, params=HAND_PARAMS, wall_s=0.0)
    tables = _hand_tables([35.0, 15.0, 15.0])
    tables["parcels"]["destination"] = [3, 1]
    with pytest.raises(ValueError):
        metrics_from_logs(tables, network=net, params=HAND_PARAMS, wall_s=0.0)
