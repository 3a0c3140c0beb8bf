"""The paper's cluster and baseline rules, refused orders, charging for a waiting order
and stalled runs, on scenarios small enough to check by hand."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fleetwatch import ConfigError, Parameters
from fleetwatch.network import RoadNetwork
from fleetwatch.sim import simulate
from fleetwatch.sim.clusters import clusters_and_joins, components, member_components
from fleetwatch.sim.dispatch import charge_for_waiting
from tests.sim.conftest import line_network, write_csv

# Three drones on a line: 0 and 2 are 500 m apart, 1 sits between them.
LINE3 = np.array([[0.0, 0.0], [250.0, 0.0], [500.0, 0.0]])


def test_a_drone_without_a_parcel_does_not_relay() -> None:
    """A charging (or idle) drone between two delivering drones out of range of each
    other does not link them; with ``cluster_members = "all"`` it does."""
    apart = member_components(LINE3, np.array([0, 2]), 300.0)
    assert len({int(v) for v in apart}) == 3
    clusters, _ = clusters_and_joins(apart, np.arange(3))
    assert clusters == []
    together = components(LINE3, 300.0)
    assert together.tolist() == [0, 0, 0]


def test_two_delivering_drones_in_range_form_a_cluster_of_two() -> None:
    """Two delivering drones within R_c form one cluster of two, which gained a member
    (so it triggers); the drone without a parcel next to them stays alone."""
    xy = np.array([[0.0, 0.0], [100.0, 0.0], [200.0, 0.0]])
    labels = member_components(xy, np.array([0, 2]), 300.0)
    clusters, joined = clusters_and_joins(labels, np.arange(3))
    assert [c.tolist() for c in clusters] == [[0, 2]] and joined == [True]


def _carrying(tables: dict[str, dict[str, list[object]]], drone: int, t: float) -> bool:
    """Whether ``drone`` carries a parcel at ``t`` (picked up at or before, not yet delivered)."""
    ev = tables["events"]
    picks = [
        float(s)  # type: ignore[arg-type]
        for s, k, d in zip(ev["time_s"], ev["kind"], ev["drone"], strict=True)
        if k == "pickup" and d == drone and float(s) <= t  # type: ignore[arg-type]
    ]
    if not picks:
        return False
    drops = [
        float(s)  # type: ignore[arg-type]
        for s, k, d in zip(ev["time_s"], ev["kind"], ev["drone"], strict=True)
        if k == "delivery" and d == drone and max(picks) <= float(s) <= t  # type: ignore[arg-type]
    ]
    return not drops


def test_only_drones_carrying_a_parcel_merge_and_trigger(
    grid6: RoadNetwork, small_params: Parameters
) -> None:
    """Decentralized by default: every merge lists only drones carrying a parcel (so a drone
    without one never triggers a replan), and every merge call plans one whole cluster."""
    p = small_params.replace(**{"fleet.n_drones": 6, "demand.n_parcels": 12})
    r = simulate(p, "decentralized", network=grid6, strict=True)
    ev = r.tables["events"]
    merges = [
        (float(t), [int(x) for x in str(c).split(";")])  # type: ignore[arg-type]
        for t, k, c in zip(ev["time_s"], ev["kind"], ev["cluster"], strict=True)
        if k == "merge"
    ]
    assert merges, "the scenario has merges"
    for t, members in merges:
        assert len(members) >= 2
        assert all(_carrying(r.tables, k, t) for k in members), (t, members)
    calls = r.tables["planner_calls"]
    merge_calls = [int(k) for k, tr in zip(calls["k"], calls["trigger"], strict=True) if tr == "merge"]
    # No chunking: at most one call per merge, of up to the whole cluster.
    assert len(merge_calls) <= len(merges)
    assert r.metrics["parcels_delivered"] == 12


def test_decentralized_chunking_is_an_option(grid6: RoadNetwork, small_params: Parameters) -> None:
    """``decentralized_chunk_size = 1`` plans every merged drone in its own call; the
    default (0) plans a cluster in one call, so a merge call of several drones occurs."""
    base = small_params.replace(
        **{"fleet.n_drones": 6, "demand.n_parcels": 12, "simulation.cluster_members": "all"}
    )
    whole = simulate(base, "decentralized", network=grid6, strict=True).tables["planner_calls"]
    one = simulate(
        base.replace(**{"simulation.decentralized_chunk_size": 1}),
        "decentralized",
        network=grid6,
        strict=True,
    ).tables["planner_calls"]
    whole_k = [int(k) for k, tr in zip(whole["k"], whole["trigger"], strict=True) if tr == "merge"]
    one_k = [int(k) for k, tr in zip(one["k"], one["trigger"], strict=True) if tr == "merge"]
    assert max(whole_k) > 3  # larger than the centralized chunk: not chunked
    assert set(one_k) == {1}


@pytest.mark.parametrize("chunk", [2, 3])
def test_centralized_calls_per_pickup(tmp_path: Path, chunk: int) -> None:
    """Paper rule: a pickup costs 1 + ceil(n_delivering / chunk_size) calls.

    Line of 12 nodes (100 m apart), three parcels 0 → 11 released at 0, seed 9: the
    drones start at nodes 4, 3, 1, so they pick up at 50, 37.5 and 12.5 s, one after
    the other, and nobody delivers (137.5 s after its pickup) before the last pickup.
    The pickups see 1, 2 and 3 delivering drones.
    """
    net = line_network(12)
    csv = write_csv(tmp_path / "od.csv", [(0, 11, 0.0)] * 3)
    p = Parameters().replace(
        **{
            "seed": 9,
            "fleet.n_drones": 3,
            "demand.od_csv": str(csv),
            "information.beta": "uniform",
            "simulation.chunk_size": chunk,
        }
    )
    r = simulate(p, "centralized", network=net, strict=True)
    assert r.tables["drones"]["start_node"] == [4, 3, 1]
    assert sorted(float(t) for t in r.tables["parcels"]["pickup_s"]) == [12.5, 37.5, 50.0]
    calls = r.tables["planner_calls"]
    per_pickup = [sum(1 for t in calls["time_s"] if t == tp) for tp in (12.5, 37.5, 50.0)]
    assert per_pickup == [1 + math.ceil(n / chunk) for n in (1, 2, 3)]
    # The solo plan first, then the joint replan of the delivering drones by id.
    assert calls["trigger"][:2] == ["pickup", "centralized"]
    last = [
        str(m)
        for t, m, tr in zip(calls["time_s"], calls["members"], calls["trigger"], strict=True)
        if t == 50.0
    ]
    assert last == (["0", "0;1", "2"] if chunk == 2 else ["0", "0;1;2"])
    old = simulate(
        p.replace(**{"simulation.centralized_replan": "pickup-delivering"}), "centralized", network=net
    )
    assert old.metrics["planner_calls"] == sum(math.ceil(n / chunk) for n in (1, 2, 3))


def test_scan_legs_delivery_scans_only_deliveries(grid6: RoadNetwork, small_params: Parameters) -> None:
    """With ``scan_legs = "delivery"`` the pickup and charging arcs gain nothing and count
    for no coverage; with the default they do gain."""
    r = simulate(small_params.replace(**{"simulation.scan_legs": "delivery"}), "shortest", network=grid6)
    traj = r.tables["trajectory"]
    legs = np.asarray(traj["leg"])
    gain = np.asarray(traj["info_gain"], dtype=float)
    assert np.all(gain[legs != "deliver"] == 0.0)
    seen = {int(s) for s, leg in zip(traj["segment"], traj["leg"], strict=True) if leg == "deliver"}
    assert r.metrics["coverage_pct"] == pytest.approx(100.0 * len(seen) / grid6.n_segments)
    default = simulate(small_params, "shortest", network=grid6).tables["trajectory"]
    assert any(g > 0 for g, leg in zip(default["info_gain"], default["leg"], strict=True) if leg == "pickup")


def _refusal_params(tmp_path: Path, rows: list[tuple[int, int, float]]) -> Parameters:
    """One full drone on the 4-node line using 100 %/min: 0 → 1 is flyable (49.9 % from
    the station at node 1), 0 → 3 is not (122.9 %)."""
    return Parameters().replace(
        **{
            "seed": 5,
            "fleet.n_drones": 1,
            "fleet.consumption_pct_per_min": 100.0,
            "fleet.battery_init_min_pct": 100.0,
            "fleet.battery_init_max_pct": 100.0,
            "demand.od_csv": str(write_csv(tmp_path / "od.csv", rows)),
            "information.beta": "uniform",
        }
    )


def test_an_unflyable_order_is_refused_at_release(tmp_path: Path, line4: RoadNetwork) -> None:
    """The unflyable order gets a ``refused`` event and row, is not waited for, and is
    counted; the run ends at the other order's delivery."""
    p = _refusal_params(tmp_path, [(0, 1, 0.0), (0, 3, 5.0)])
    r = simulate(p, "distributed", network=line4, strict=True)
    ev = r.tables["events"]
    assert [(k, q) for k, q in zip(ev["kind"], ev["parcel"], strict=True) if k == "refused"] == [
        ("refused", 1)
    ]
    assert r.tables["parcels"]["refused"] == [0, 1]
    m = r.metrics
    assert m["parcels_refused"] == 1 and m["parcels_delivered"] == 1
    assert not m["horizon_cap_hit"] and m["invariant_violations"] == 0
    assert m["horizon_s"] == pytest.approx(r.tables["parcels"]["delivered_s"][0])


def test_a_run_with_no_flyable_order_is_refused_before_it_starts(tmp_path: Path, line4: RoadNetwork) -> None:
    """No order flyable on a full battery: a one-line ConfigError naming the parameters."""
    p = _refusal_params(tmp_path, [(0, 3, 0.0)])
    with pytest.raises(ConfigError, match="consumption_pct_per_min") as info:
        simulate(p, "shortest", network=line4)
    assert "\n" not in str(info.value)


def _far_order_params(tmp_path: Path) -> Parameters:
    """One drone at 30 % on an 11-node line (stations at both ends), one order 8 → 10.

    At 45 %/min a full drone flies 1,045 m keeping the 2 % reserve: from the station at
    node 10 the order needs 200 + 260 m, from the station at node 0 it needs
    800 + 260 m, too much. Seed 2 starts the drone at node 2, nearest to station 0.
    """
    return Parameters().replace(
        **{
            "seed": 2,
            "fleet.n_drones": 1,
            "fleet.consumption_pct_per_min": 45.0,
            "fleet.charging_pct_per_min": 100.0,
            "fleet.battery_init_min_pct": 30.0,
            "fleet.battery_init_max_pct": 30.0,
            "fleet.charging_station_nodes": [0, 10],
            "demand.od_csv": str(write_csv(tmp_path / "od.csv", [(8, 10, 0.0)])),
            "information.beta": "uniform",
        }
    )


def test_a_drone_charges_where_the_waiting_order_becomes_feasible(tmp_path: Path) -> None:
    """Low drone, long order: it charges at the station nearest itself (still short of
    the order when full), then flies to the station next to the order, charges, delivers."""
    net = line_network(11)
    r = simulate(_far_order_params(tmp_path), "shortest", network=net, strict=True)
    assert r.tables["drones"]["start_node"] == [2]
    ev = r.tables["events"]
    steps = [(k, n) for k, n in zip(ev["kind"], ev["node"], strict=True) if k.startswith("charge")]
    assert steps == [("charge_start", 0), ("charge_end", 0), ("charge_start", 10), ("charge_end", 10)]
    assert [k for k in ev["kind"] if not k.startswith("charge")] == ["order", "pickup", "delivery"]
    assert r.metrics["parcels_delivered"] == 1 and r.metrics["invariant_violations"] == 0


def test_charge_for_waiting_serves_uncovered_orders_only() -> None:
    """An order a charging drone will take is covered; an uncovered one gets the free drone
    nearest its station, and that drone also covers what its station reaches."""
    out = charge_for_waiting(
        np.array([4, 7]),
        np.array([[900.0, 900.0, 50.0], [100.0, 100.0, 10.0]]),
        np.array([[10.0, 9000.0, 9000.0]]),
        np.array([[0.0, 0.0, 9000.0], [0.0, 0.0, 9000.0], [9000.0, 9000.0, 0.0]]),
        np.array([50.0, 50.0, 50.0]),
        np.array([1, 1, 2]),
        0.01,
    )
    # Order 0 is covered by the charging drone, order 1 gets drone 7 (nearest station 1),
    # order 2 the remaining drone 4.
    assert out == [(7, 1), (4, 2)]


def test_a_stalled_run_ends_at_once(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """Without charging for the waiting order the drone idles full: the run ends at once
    with a "stalled" violation instead of running to the horizon cap."""
    monkeypatch.setattr("fleetwatch.sim.simulator.charge_for_waiting", lambda *a: [])
    r = simulate(_far_order_params(tmp_path), "shortest", network=line_network(11))
    assert any("stalled" in v for v in r.violations)
    assert not r.metrics["horizon_cap_hit"] and r.metrics["horizon_s"] < 600.0
    assert r.metrics["parcels_delivered"] == 0
