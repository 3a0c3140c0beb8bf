"""Simulator tests: hand-checked scenarios, strategy properties, determinism, invariants."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fleetwatch import Parameters
from fleetwatch.network import RoadNetwork
from fleetwatch.params import STRATEGIES
from fleetwatch.planner.result import PlanResult
from fleetwatch.sim import SimulationInvariantError, simulate
from fleetwatch.sim.fleet import charging_stations
from tests.sim.conftest import write_csv

VOLATILE = {"wall_s", "cpu_s_per_call"}  # timings: the only run-to-run differences


def _line_params(tmp_path: Path, **extra: object) -> Parameters:
    csv = write_csv(tmp_path / "od.csv", [(0, 3, 0.0)])
    changes: dict[str, object] = {
        "seed": 5,
        "fleet.n_drones": 1,
        "demand.od_csv": str(csv),
        "information.beta": "uniform",
        "information.beta_base": 1e-3,
    }
    changes.update(extra)
    return Parameters().replace(**changes)


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_one_parcel_on_a_line_is_hand_checked(tmp_path: Path, line4: RoadNetwork, strategy: str) -> None:
    """One drone, one parcel 0→3 on a 4-node line: times, gain, AoI, battery by hand.

    The line has a single path, so every strategy flies it: pickup after 12.5 s per
    100 m from the start node s, delivery 37.5 s later. Uncapped rewards telescope:
    a segment's total gain is β ω × its last scan time = 0.1 × last scan time.
    """
    p = _line_params(tmp_path)
    r = simulate(p, strategy, network=line4, strict=True)
    s = int(r.tables["drones"]["start_node"][0])
    b0 = float(r.tables["drones"]["start_battery_pct"][0])
    t_pick = 12.5 * s
    t_end = t_pick + 37.5
    m = r.metrics
    assert r.tables["parcels"]["pickup_s"][0] == pytest.approx(t_pick)
    assert m["horizon_s"] == pytest.approx(t_end)
    assert m["total_info_gain"] == pytest.approx(0.1 * (3 * t_pick + 75.0))
    assert m["coverage_pct"] == pytest.approx(100.0)
    assert m["aoi_pct"] == pytest.approx(100.0 * (25.0 + 12.5 + 0.0) / 3 / t_end)
    assert m["delivery_delay_pct"] == pytest.approx(0.0, abs=1e-9)
    assert m["min_battery_pct"] == pytest.approx(b0 - 1.68 / 60 * t_end)
    # Centralized: the solo plan, then the joint replan of the one delivering drone.
    assert m["planner_calls"] == {"shortest": 0, "centralized": 2}.get(strategy, 1)
    assert m["parcels_delivered"] == 1 and not m["horizon_cap_hit"]
    kinds = list(r.tables["events"]["kind"])
    assert kinds[0] == "order" and kinds[-1] == "delivery" and "pickup" in kinds
    # Default stations: nodes nearest to the 1/3 and 2/3 points of the bounding box.
    assert r.stations.tolist() == [1, 2]


def test_low_battery_drone_charges_first(tmp_path: Path, line4: RoadNetwork) -> None:
    """A drone without the reserve flies to the nearest station and charges to full.

    With a 60 % margin the 10 % drone cannot take the parcel; it charges
    (100 − b) / 4.8 min and then delivers.
    """
    p = _line_params(
        tmp_path,
        **{
            "fleet.battery_init_min_pct": 10.0,
            "fleet.battery_init_max_pct": 10.0,
            "simulation.reserve_margin_pct": 60.0,
        },
    )
    r = simulate(p, "distributed", network=line4, strict=True)
    ev = r.tables["events"]
    kinds = [k for k in ev["kind"] if k != "replan"]
    assert kinds == ["order", "charge_start", "charge_end", "pickup", "delivery"]
    t_start = ev["time_s"][ev["kind"].index("charge_start")]
    t_stop = ev["time_s"][ev["kind"].index("charge_end")]
    traj = r.tables["trajectory"]
    # Charge at the battery it arrives with (10 % if it starts on a station).
    on_way = [b for b, leg in zip(traj["battery_pct"], traj["leg"], strict=True) if leg == "charge"]
    b_arrive = on_way[-1] if on_way else 10.0
    assert t_stop - t_start == pytest.approx(60.0 * (100.0 - b_arrive) / 4.8)
    assert ev["node"][ev["kind"].index("charge_start")] in (1, 2)
    assert r.metrics["parcels_delivered"] == 1


def test_small_scenario_all_strategies(grid6: RoadNetwork, small_params: Parameters) -> None:
    """3 drones, 5 parcels on a 6×6 grid: all delivered within budget, calls as designed.

    shortest: no calls, zero delay; distributed: one call per pickup; decentralized:
    at least one per pickup; centralized: at least one per pickup, chunks ≤ 3.
    """
    res = {s: simulate(small_params, s, network=grid6, strict=True) for s in STRATEGIES}
    for s, r in res.items():
        m = r.metrics
        assert m["parcels_delivered"] == 5, s
        assert m["budget_overruns"] == 0 and m["invariant_violations"] == 0
        assert m["min_battery_pct"] >= 0
        delays = np.asarray(r.tables["parcels"]["delay_pct"])
        assert np.all(delays <= 30.0 + 1e-6) and np.all(delays >= -1e-9)
    assert res["shortest"].metrics["planner_calls"] == 0
    assert res["shortest"].metrics["delivery_delay_pct"] == pytest.approx(0.0, abs=1e-9)
    assert res["distributed"].metrics["planner_calls"] == 5
    assert res["decentralized"].metrics["planner_calls"] >= 5
    assert res["centralized"].metrics["planner_calls"] >= 5
    assert max(res["centralized"].tables["planner_calls"]["k"]) <= 3
    assert set(res["distributed"].tables["planner_calls"]["trigger"]) == {"pickup"}
    for s in ("distributed", "decentralized", "centralized"):
        calls = res[s].tables["planner_calls"]
        assert "heuristic" in calls["status"], s  # the fast planner really planned
        # On its own instance a plan is never worth less than the shortest paths.
        assert all(
            o >= b - 1e-9 for o, b in zip(calls["objective"], calls["objective_shortest"], strict=True)
        )
    assert res["distributed"].metrics["delivery_delay_pct"] > 0.0  # detours were flown
    # Centralized: one solo call per pickup, then the joint replans.
    central = list(res["centralized"].tables["planner_calls"]["trigger"])
    assert set(central) == {"pickup", "centralized"} and central.count("pickup") == 5
    # Paired runs: the same fleet and the same orders for every strategy.
    for name in ("drones",):
        first = res["shortest"].tables[name]
        assert all(r.tables[name] == first for r in res.values())
    for col in ("release_s", "origin", "destination"):
        assert all(r.tables["parcels"][col] == res["shortest"].tables["parcels"][col] for r in res.values())


def test_same_seed_same_run(grid6: RoadNetwork, small_params: Parameters) -> None:
    """Same seed ⇒ identical metrics and logs (timings aside); another seed differs."""
    a = simulate(small_params, "decentralized", network=grid6)
    b = simulate(small_params, "decentralized", network=grid6)
    assert {k: v for k, v in a.metrics.items() if k not in VOLATILE} == {
        k: v for k, v in b.metrics.items() if k not in VOLATILE
    }
    for name, table in a.tables.items():
        for col, values in table.items():
            if col in ("cpu_s", "wall_s"):
                continue
            assert (
                np.array_equal(np.asarray(values), np.asarray(b.tables[name][col]), equal_nan=True)
                if (np.asarray(values).dtype.kind == "f")
                else values == b.tables[name][col]
            ), (name, col)
    c = simulate(small_params.replace(seed=12), "decentralized", network=grid6)
    assert c.tables["parcels"]["origin"] != a.tables["parcels"]["origin"]


def test_decentralized_without_range_is_distributed(grid6: RoadNetwork, small_params: Parameters) -> None:
    """With R_c = 0 only drones at the same spot link; then decentralized is distributed.

    In this run two drones only share their start node at t = 0, when every belief is
    still empty: the merge changes nothing, no joint replan happens, and every other
    metric equals distributed's.
    """
    p = small_params.replace(**{"planning.comm_range_m": 0.0})
    d = simulate(p, "distributed", network=grid6, strict=True)
    c = simulate(p, "decentralized", network=grid6, strict=True)
    keys = set(d.metrics) - VOLATILE - {"largest_cluster"}
    assert set(c.tables["planner_calls"]["trigger"]) == {"pickup"}
    assert {k: d.metrics[k] for k in keys} == {k: c.metrics[k] for k in keys}


def test_merges_replan_jointly(grid6: RoadNetwork, small_params: Parameters) -> None:
    """With a range covering half the grid, joins trigger merge events and joint calls.

    Every merge-triggered call plans only drones that are delivering, at most
    ``chunk_size`` of them, and the event's cluster has ≥ 2 drones.
    """
    p = small_params.replace(**{"planning.comm_range_m": 500.0, "demand.n_parcels": 8})
    r = simulate(p, "decentralized", network=grid6, strict=True)
    ev, calls = r.tables["events"], r.tables["planner_calls"]
    merges = [c for c, k in zip(ev["cluster"], ev["kind"], strict=True) if k == "merge"]
    assert merges and all(len(c.split(";")) >= 2 for c in merges)
    assert "merge" in calls["trigger"]
    assert max(calls["k"]) <= 3
    assert r.metrics["largest_cluster"] >= 2


def test_chunk_size_one(grid6: RoadNetwork, small_params: Parameters) -> None:
    """Centralized with chunk size 1 plans every drone in its own call."""
    p = small_params.replace(**{"simulation.chunk_size": 1})
    r = simulate(p, "centralized", network=grid6, strict=True)
    assert set(r.tables["planner_calls"]["k"]) == {1}
    assert r.metrics["parcels_delivered"] == 5


def test_horizon_cap_is_reported(grid6: RoadNetwork, small_params: Parameters) -> None:
    """A cap below the run's length stops it and says so."""
    r = simulate(small_params.replace(**{"simulation.horizon_cap_s": 60.0}), "shortest", network=grid6)
    assert r.metrics["horizon_cap_hit"] and r.metrics["horizon_s"] == 60.0
    assert r.metrics["parcels_delivered"] < 5
    assert max(r.tables["trajectory"]["t_end_s"], default=0.0) <= 60.0


def test_invariant_violation_is_fatal_when_strict(
    monkeypatch: pytest.MonkeyPatch, grid6: RoadNetwork, small_params: Parameters
) -> None:
    """A planner route that does not start at the drone's node is an invariant error.

    Strict runs raise; non-strict runs count the violation.
    """

    def bad_plan(instance: object, options: object = None, *, seed: int = 0) -> PlanResult:
        drones = instance.drones  # type: ignore[attr-defined]
        return PlanResult(
            routes=[np.array([d.destination], dtype=np.int64) for d in drones],
            status="heuristic",
            planner="fake",
        )

    monkeypatch.setattr("fleetwatch.sim.parallel.plan", bad_plan)
    with pytest.raises(SimulationInvariantError, match="does not start"):
        simulate(small_params, "distributed", network=grid6, strict=True)


def test_fifo_dispatch_runs(grid6: RoadNetwork, small_params: Parameters) -> None:
    """The fifo dispatch rule also delivers every parcel."""
    r = simulate(
        small_params.replace(**{"simulation.dispatch": "fifo"}), "shortest", network=grid6, strict=True
    )
    assert r.metrics["parcels_delivered"] == 5


def test_station_ids_from_config(line4: RoadNetwork) -> None:
    """Configured station ids are original node ids; an unknown id is a one-line error."""
    from fleetwatch import ConfigError

    p = Parameters().replace(**{"fleet.charging_station_nodes": [3, 0]})
    assert charging_stations(line4, p.fleet).tolist() == [0, 3]
    bad = Parameters().replace(**{"fleet.charging_station_nodes": [42]})
    with pytest.raises(ConfigError, match="node id 42") as info:
        charging_stations(line4, bad.fleet)
    assert "\n" not in str(info.value)


def test_parallel_planner_calls_match_serial(grid6: RoadNetwork, small_params: Parameters) -> None:
    """With planner_workers = 2, clusters triggered at one instant are planned in worker
    processes and the run is identical to the serial one: same metrics (timings aside)
    and the same trajectory, event and planner-call logs."""
    from fleetwatch.sim.parallel import ClusterPlanner

    params = small_params.replace(
        **{"fleet.n_drones": 16, "demand.n_parcels": 32, "planning.comm_range_m": 150.0}
    )
    sizes: list[int] = []
    original = ClusterPlanner.plan_many

    def counting(self: ClusterPlanner, t: float, jobs: list) -> list:  # type: ignore[type-arg]
        sizes.append(len(jobs))
        return original(self, t, jobs)

    serial = simulate(params, "decentralized", network=grid6, strict=True)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(ClusterPlanner, "plan_many", counting)
        parallel = simulate(
            params.replace(**{"simulation.planner_workers": 2}), "decentralized", network=grid6, strict=True
        )
    assert max(sizes) >= 2, "the scenario must trigger two clusters at one instant"
    timing = {"cpu_s_per_call", "wall_s"}
    assert {k: v for k, v in serial.metrics.items() if k not in timing} == {
        k: v for k, v in parallel.metrics.items() if k not in timing
    }
    for log in ("trajectory", "events"):
        assert serial.tables[log] == parallel.tables[log]
    calls_s, calls_p = serial.tables["planner_calls"], parallel.tables["planner_calls"]
    for col in set(calls_s) - {"cpu_s", "wall_s"}:
        np.testing.assert_array_equal(np.asarray(calls_s[col]), np.asarray(calls_p[col]), err_msg=col)
