"""Write small but realistic run folders for the figure and replay tests.

The drones here fly real arcs of a real network at the paper's speed: each takes the
parcel released earliest, flies its shortest path to the origin (``pickup`` leg), then
to the destination along the shortest path (strategy ``shortest``) or a detour through
a waypoint within the 30 % budget (other strategies), and recharges at the nearest
station when its battery runs low (``charge`` leg). Information gain is eq. 1 with the
true global last-visit times. In the cooperative strategy, drones that come within the
communication range log a ``merge`` and ``replan`` and a ``merge`` planner call whose
plans are the routes they then fly, beside their shortest paths. This is the contract
of ``docs/simulation.md`` (the simulator writes the same tables), not a simulation of the
planner: the tests only need trajectories that are consistent with the network. The
speed, consumption and charging rate are the parameters'; the metrics come from
:func:`fleetwatch.runfolder.metrics_from_logs` and the folder is written by
:func:`fleetwatch.runfolder.write_run`, so its files follow the one schema.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from fleetwatch.information import InformationModel, information_for
from fleetwatch.network import RoadNetwork, save_network_csv
from fleetwatch.params import FleetParams, Parameters
from fleetwatch.runfolder import TABLES, metrics_from_logs, write_run

__all__ = ["grid_network", "write_fake_run"]


def grid_network(nx: int = 7, ny: int = 6, pitch: float = 120.0) -> RoadNetwork:
    """A ``nx × ny`` grid with ``pitch`` metres between crossings (node id = index)."""
    return RoadNetwork.grid(ny, nx, pitch, origin_xy=(1000.0, 2000.0), name="grid")


@dataclass(frozen=True)
class _Output:
    """One strategy's metrics and logs, as the run-folder writer takes them."""

    metrics: dict[str, Any]
    tables: dict[str, dict[str, list[Any]]]
    stations: npt.NDArray[np.int64]
    violations: Sequence[str] = field(default_factory=tuple)


def _columns(table: str, rows: list[dict[str, Any]], extra: tuple[str, ...] = ()) -> dict[str, list[Any]]:
    """Row dicts → the column lists of log ``table`` (plus ``extra`` columns)."""
    names = [c.name for c in TABLES[table]] + list(extra)
    return {n: [r[n] for r in rows] for n in names}


def _simulate(
    net: RoadNetwork,
    info: InformationModel,
    strategy: str,
    n_drones: int,
    parcels: list[tuple[float, int, int]],
    starts: list[int],
    batteries: list[float],
    stations: list[int],
    rng: np.random.Generator,
    comm_range: float,
    fleet: FleetParams,
) -> dict[str, Any]:
    sp = net.shortest_paths
    speed, cons, charge = fleet.speed_mps, fleet.consumption_pct_per_min, fleet.charging_pct_per_min
    rows: list[dict[str, Any]] = []
    events: list[dict[str, Any]] = []
    legs_meta: list[dict[str, Any]] = []  # (drone, leg rows) for planner calls
    free_t = [0.0] * n_drones
    node = list(starts)
    bat = list(batteries)
    parcel_rows = []

    def fly(d: int, path: np.ndarray, leg: str, p: int, t0: float) -> float:
        t = t0
        first = len(rows)
        for a, b in itertools.pairwise(path):
            s = net.segment_between(int(a), int(b))
            dt = float(net.seg_length_m[s]) / speed
            bat[d] -= cons * dt / 60.0
            rows.append(
                {
                    "drone": d,
                    "t_start_s": t,
                    "t_end_s": t + dt,
                    "from_node": int(a),
                    "to_node": int(b),
                    "segment": s,
                    "leg": leg,
                    "battery_pct": bat[d],
                    "parcel": p,
                }
            )
            t += dt
        legs_meta.append(
            {"drone": d, "leg": leg, "rows": list(range(first, len(rows))), "t0": t0, "parcel": p}
        )
        node[d] = int(path[-1])
        return t

    for pid, (release, o, dst) in enumerate(parcels):
        events.append(
            {"time_s": release, "drone": -1, "kind": "order", "parcel": pid, "node": o, "cluster": ""}
        )
        d = int(np.argmin(free_t))
        t = max(free_t[d], release)
        t = fly(d, sp.path(node[d], o), "pickup", pid, t)
        pick = t
        events.append(
            {"time_s": t, "drone": d, "kind": "pickup", "parcel": pid, "node": o, "cluster": str(d)}
        )
        short = sp.path(o, dst)
        route = short
        if strategy != "shortest":
            budget = 1.3 * sp.dist_m(o, dst)
            via_ok = [
                w
                for w in range(net.n_nodes)
                if sp.dist_m(o, w) + sp.dist_m(w, dst) <= budget and w not in (o, dst)
            ]
            if via_ok:
                w = int(rng.choice(via_ok))
                route = np.concatenate([sp.path(o, w)[:-1], sp.path(w, dst)])
        t = fly(d, route, "deliver", pid, t)
        events.append(
            {"time_s": t, "drone": d, "kind": "delivery", "parcel": pid, "node": dst, "cluster": str(d)}
        )
        shortest_s = sp.dist_m(o, dst) / speed
        parcel_rows.append(
            {
                "parcel": pid,
                "release_s": release,
                "origin": o,
                "destination": dst,
                "drone": d,
                "pickup_s": pick,
                "delivered_s": t,
                "shortest_s": shortest_s,
                "flown_s": t - pick,
                "delay_pct": 100.0 * ((t - pick) / shortest_s - 1.0),
                "refused": 0,
            }
        )
        if bat[d] < 45.0:
            st = min(stations, key=lambda s: sp.dist_m(node[d], s))
            if st != node[d]:
                t = fly(d, sp.path(node[d], st), "charge", -1, t)
            events.append(
                {"time_s": t, "drone": d, "kind": "charge_start", "parcel": -1, "node": st, "cluster": str(d)}
            )
            t_end = t + (90.0 - bat[d]) / charge * 60.0
            bat[d] = 90.0
            events.append(
                {
                    "time_s": t_end,
                    "drone": d,
                    "kind": "charge_end",
                    "parcel": -1,
                    "node": st,
                    "cluster": str(d),
                }
            )
            t = t_end
        free_t[d] = t

    # Information gain with the true global last-visit times, in time order.
    order = sorted(range(len(rows)), key=lambda i: rows[i]["t_end_s"])
    last = info.initial_last_visit()
    for i in order:
        s, t = rows[i]["segment"], rows[i]["t_end_s"]
        rows[i]["info_gain"] = float(info.reward_at([s], [t], last)[0])
        last[s] = t

    def last_visit_before(t: float) -> np.ndarray:
        lv = info.initial_last_visit()
        for r in rows:
            if r["t_end_s"] <= t:
                lv[r["segment"]] = max(lv[r["segment"]], r["t_end_s"])
        return lv

    calls: list[dict[str, Any]] = []
    plans: list[dict[str, Any]] = []

    def add_call(t: float, trigger: str, members: list[int], routes: dict[int, list[int]]) -> None:
        cid = len(calls)
        lv = last_visit_before(t)
        obj = obj_s = 0.0
        for d, rws in routes.items():
            if not rws:
                continue
            start, end = rows[rws[0]]["from_node"], rows[rws[-1]]["to_node"]
            t_start = rows[rws[0]]["t_start_s"]
            plans.append(
                {"call_id": cid, "drone": d, "kind": "planned", "seq": 0, "node": start, "t_s": t_start}
            )
            for k, r in enumerate(rws, start=1):
                plans.append(
                    {
                        "call_id": cid,
                        "drone": d,
                        "kind": "planned",
                        "seq": k,
                        "node": rows[r]["to_node"],
                        "t_s": rows[r]["t_end_s"],
                    }
                )
                obj += float(info.reward_at([rows[r]["segment"]], [rows[r]["t_end_s"]], lv)[0])
            ts = t_start
            path = sp.path(start, end)
            for k, n in enumerate(path):
                if k:
                    ts += sp.dist_m(int(path[k - 1]), int(n)) / speed
                    s = net.segment_between(int(path[k - 1]), int(n))
                    obj_s += float(info.reward_at([s], [ts], lv)[0])
                plans.append(
                    {"call_id": cid, "drone": d, "kind": "shortest", "seq": k, "node": int(n), "t_s": ts}
                )
        planner = "shortest" if strategy == "shortest" else "milp"
        calls.append(
            {
                "call_id": cid,
                "time_s": t,
                "trigger": trigger,
                "members": ";".join(map(str, members)),
                "k": len(members),
                "planner": planner,
                "status": "optimal",
                "objective": obj,
                "objective_shortest": obj_s,
                "gap": 0.0 if planner == "milp" else np.nan,
                "cpu_s": 0.01 * len(members) ** 2,
                "wall_s": 0.012 * len(members) ** 2,
                "fallback_reason": "",
            }
        )

    deliver_legs = [m for m in legs_meta if m["leg"] == "deliver" and m["rows"]]
    for m in deliver_legs:
        add_call(m["t0"], "pickup", [m["drone"]], {m["drone"]: m["rows"]})
    if strategy == "decentralized":
        # Merges: drones on deliver legs within range of each other, sampled every 5 s.
        last_merge: dict[frozenset[int], float] = {}
        t_max = max(r["t_end_s"] for r in rows)
        for t in np.arange(5.0, t_max, 5.0):
            active = []
            for m in deliver_legs:
                r0, r1 = rows[m["rows"][0]], rows[m["rows"][-1]]
                if r0["t_start_s"] <= t < r1["t_end_s"]:
                    active.append(m)
            if len(active) < 2:
                continue
            pos = {}
            for m in active:
                for r in m["rows"]:
                    rr = rows[r]
                    if rr["t_start_s"] <= t < rr["t_end_s"]:
                        f = (t - rr["t_start_s"]) / (rr["t_end_s"] - rr["t_start_s"])
                        pos[m["drone"]] = (
                            net.xy[rr["from_node"]] * (1 - f) + net.xy[rr["to_node"]] * f,
                            m,
                            r,
                        )
            # Only drones with arcs left to replan take part.
            ids = sorted(d for d, (_, m, r) in pos.items() if r < m["rows"][-1])
            cluster = {
                a for a in ids for b in ids if a != b and np.linalg.norm(pos[a][0] - pos[b][0]) <= comm_range
            }
            key = frozenset(cluster)
            if len(cluster) < 2 or t - last_merge.get(key, -1e9) < 120.0:
                continue
            last_merge[key] = float(t)
            members = sorted(cluster)
            tag = ";".join(map(str, members))
            routes = {}
            for d in members:
                _, m, r = pos[d]
                rest = [x for x in m["rows"] if x > r]
                routes[d] = rest
                events.append(
                    {
                        "time_s": float(t),
                        "drone": d,
                        "kind": "merge",
                        "parcel": m["parcel"],
                        "node": rows[r]["to_node"],
                        "cluster": tag,
                    }
                )
                events.append(
                    {
                        "time_s": float(t),
                        "drone": d,
                        "kind": "replan",
                        "parcel": m["parcel"],
                        "node": rows[r]["to_node"],
                        "cluster": tag,
                    }
                )
            add_call(float(t), "merge", members, routes)
    events.sort(key=lambda e: e["time_s"])
    calls.sort(key=lambda c: c["time_s"])
    by_start = sorted(range(len(rows)), key=lambda i: rows[i]["t_start_s"])
    return {
        "rows": [rows[i] for i in by_start],
        "events": events,
        "calls": calls,
        "plans": plans,
        "parcels": parcel_rows,
    }


def write_fake_run(
    root: Path,
    *,
    network: str = "grid",
    n_drones: int = 4,
    n_parcels: int = 6,
    strategies: tuple[str, ...] = ("shortest", "distributed", "decentralized"),
    seed: int = 3,
) -> Path:
    """Write a run folder at ``root`` and return it.

    Parameters
    ----------
    root
        Folder to create.
    network
        ``grid`` (a 7 × 6 grid written as a CSV pair into the folder) or ``eixample``.
    n_drones, n_parcels, strategies, seed
        Size of the run, strategies written, seed of the draws.
    """
    root.mkdir(parents=True, exist_ok=True)
    if network == "grid":
        net = grid_network()
        nodes_csv, _ = save_network_csv(net, root / "network")
        spec = str(nodes_csv)
    else:
        from fleetwatch.network import eixample_network

        net, spec = eixample_network(), "eixample"
    params = Parameters().replace(
        **{
            "seed": seed,
            "network": spec,
            "fleet.n_drones": n_drones,
            "demand.n_parcels": n_parcels,
            "information.beta": "uniform",
        }
    )
    info = information_for(net, params)
    rng = np.random.default_rng(seed)
    # Start all drones near the middle so that they meet; parcels across the network.
    centre = net.nearest_node(*net.xy.mean(axis=0))
    near = np.argsort(np.linalg.norm(net.xy - net.xy[centre], axis=1))[: max(3 * n_drones, 6)]
    starts = [int(x) for x in rng.choice(near, size=n_drones, replace=False)]
    batteries = [float(x) for x in rng.uniform(50.0, 90.0, size=n_drones)]
    batteries[0] = 46.0  # low enough that drone 0 recharges after its first delivery
    stations = [int(net.nearest_node(*net.xy.min(axis=0))), int(net.nearest_node(*net.xy.max(axis=0)))]
    sp = net.shortest_paths
    parcels: list[tuple[float, int, int]] = []
    t = 0.0
    while len(parcels) < n_parcels:
        o, d = (int(x) for x in rng.choice(net.n_nodes, size=2, replace=False))
        if sp.dist_m(o, d) < 300.0:
            continue
        parcels.append((t, o, d))
        t += float(rng.exponential(1.0 / 0.8))
    results: dict[str, _Output] = {}
    for k, strat in enumerate(strategies):
        out = _simulate(
            net,
            info,
            strat,
            n_drones,
            parcels,
            starts,
            batteries,
            stations,
            np.random.default_rng(seed + 100 + k),
            params.planning.comm_range_m,
            params.fleet,
        )
        drones = [
            {"drone": d, "start_node": starts[d], "start_battery_pct": batteries[d]} for d in range(n_drones)
        ]
        tables = {
            "trajectory": _columns("trajectory", out["rows"]),
            "events": _columns("events", out["events"]),
            "planner_calls": _columns("planner_calls", out["calls"], extra=("cpu_s", "wall_s")),
            "plans": _columns("plans", out["plans"]),
            "parcels": _columns("parcels", out["parcels"]),
            "drones": _columns("drones", drones),
        }
        metrics = metrics_from_logs(tables, network=net, params=params, wall_s=0.5)
        results[strat] = _Output(metrics, tables, np.asarray(stations, dtype=np.int64))
    write_run(root, params, results)
    return root
