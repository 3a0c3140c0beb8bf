"""Write the planner benchmark suites (``bench/instances/``) with their known optima.

Three suites of :class:`~fleetwatch.planner.instance.PlanningInstance` JSON files and
one ``manifest.json``:

- **tiny** (30 instances, K = 1–3): small grids and pieces of the real Eixample graph
  (every node within ~200 m of a centre node), small enough for
  :func:`fleetwatch.planner.bruteforce.enumerate_optimum`; the manifest stores the
  enumerated optimum. Some instances hold a drone with zero slack (budget = its
  shortest time) and one a drone already at its destination.
- **medium** (24 instances): ``random_cluster_instance`` as ``fleetwatch plan --example``
  draws them (origins within 300 m, trips of 1–3 km, α = 0.3, realistic beliefs),
  K = 1, 2, 3; 6 per K on the real Eixample, 2 per K on the built-in synthetic one.
- **large** (9 instances): K = 5, 10, 20, three each on the real Eixample, origins
  within 400 m (a decentralized run without chunking).

Medium and large instances are *cropped* to the union of their drones' ellipses
(nodes ``v`` with ``d(O', v) + d(v, D) ≤ B``) plus the shortest paths joining the
origins: no budget-feasible route leaves an ellipse, and shortest-path distances
from ``O'`` and to ``D`` inside an ellipse are those of the full graph (every node
of a shortest path to an ellipse node is in the ellipse), so every planner sees the
same problem in a file a fraction of the size. Numbers are rounded before the file
is written; the file is the instance.

Usage::

    python bench/make_planner_suites.py --eixample DIR_WITH_eixample_edges.csv

(optima of the tiny suite are enumerated here; the medium suite's certified optima
are added by ``bench/planner_suites.py --certify``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from fleetwatch.information import InformationModel
from fleetwatch.network import RoadNetwork
from fleetwatch.planner.bruteforce import enumerate_optimum, simple_paths_within_budget
from fleetwatch.planner.examples import random_cluster_instance, tiny_grid_instance
from fleetwatch.planner.instance import DroneTask, PlanningInstance

OUT = Path(__file__).resolve().parent / "instances"
MAX_COMBOS = 400_000


def _rounded(inst: PlanningInstance) -> PlanningInstance:
    """The instance as its rounded JSON file will read back."""
    d = inst.to_json_dict()
    d["t_now_s"] = round(d["t_now_s"], 2)
    d["network"]["xy"] = [[round(x, 2), round(y, 2)] for x, y in d["network"]["xy"]]
    d["network"]["segments"] = [[u, v, round(w, 3)] for u, v, w in d["network"]["segments"]]
    s = d["segments"]
    s["beta"] = [float(f"{b:.5g}") for b in s["beta"]]
    s["r_max"] = [round(r, 4) for r in s["r_max"]]
    s["last_visit"] = [round(t, 2) for t in s["last_visit"]]
    for dr in d["drones"]:
        dr["offset_s"] = round(dr["offset_s"], 3)
        dr["budget_s"] = round(dr["budget_s"], 4)
    d["network"].pop("node_ids", None)
    out = PlanningInstance.from_json_dict(json.loads(json.dumps(d)))
    # A zero-slack budget must stay exactly the (rounded network's) shortest time.
    for j, dr in enumerate(d["drones"]):
        if dr["origin"] != dr["destination"] and abs(dr["budget_s"] - out.shortest_time_s(j)) < 1e-3:
            dr["budget_s"] = out.shortest_time_s(j)
    return PlanningInstance.from_json_dict(json.loads(json.dumps(d)))


def _crop(inst: PlanningInstance) -> PlanningInstance:
    """Restrict the network to the union of the drones' ellipses (see module docstring)."""
    net = inst.network
    sp = net.shortest_paths
    v = inst.speed_mps
    keep = np.zeros(net.n_nodes, dtype=bool)
    for d in inst.drones:
        through = (sp.row_m(d.origin) + sp.row_m(d.destination)) / v
        keep |= through <= d.budget_s + 1e-6
        keep[sp.path(d.origin, d.destination)] = True
    o0 = inst.drones[0].origin
    for d in inst.drones[1:]:
        keep[sp.path(o0, d.origin)] = True
    nodes = np.flatnonzero(keep)
    new = np.full(net.n_nodes, -1, dtype=np.int64)
    new[nodes] = np.arange(nodes.shape[0])
    seg = np.flatnonzero(keep[net.seg_u] & keep[net.seg_v])
    sub = RoadNetwork(
        xy=net.xy[nodes].copy(),
        seg_u=new[net.seg_u[seg]],
        seg_v=new[net.seg_v[seg]],
        seg_length_m=net.seg_length_m[seg].copy(),
        node_ids=np.arange(nodes.shape[0]),
        name=f"{net.name} (cropped to the drones' ellipses)",
        crs=net.crs,
    )
    info = InformationModel(
        beta=inst.info.beta[seg].copy(), length_m=sub.seg_length_m.copy(), r_max=inst.info.r_max[seg].copy()
    )
    drones = [
        DroneTask(d.drone_id, int(new[d.origin]), int(new[d.destination]), d.offset_s, d.budget_s)
        for d in inst.drones
    ]
    out = PlanningInstance(
        network=sub,
        drones=drones,
        last_visit=inst.last_visit[seg].copy(),
        t_now_s=inst.t_now_s,
        info=info,
        speed_mps=inst.speed_mps,
        meta=dict(inst.meta, cropped_from=net.name, full_nodes=net.n_nodes),
    )
    # The crop must not change any drone's shortest time (module docstring).
    for k in range(len(drones)):
        assert abs(out.shortest_time_s(k) - inst.shortest_time_s(k)) < 1e-6
    return out


def _piece(net: RoadNetwork, centre: int, radius_m: float) -> RoadNetwork:
    """Induced subgraph of the nodes within ``radius_m`` (straight line) of ``centre``."""
    d = np.linalg.norm(net.xy - net.xy[centre], axis=1)
    keep = d <= radius_m
    seg = np.flatnonzero(keep[net.seg_u] & keep[net.seg_v])
    ids = np.flatnonzero(keep)
    return RoadNetwork.from_edges(
        ids,
        net.xy[ids],
        net.seg_u[seg],
        net.seg_v[seg],
        net.seg_length_m[seg],
        name="real Eixample piece",
        crs=net.crs,
    )


def _tiny_belief(net: RoadNetwork, rng: np.random.Generator, t_now: float) -> np.ndarray:
    belief = rng.uniform(0.0, t_now, size=net.n_segments)
    idx = rng.permutation(net.n_segments)
    belief[idx[:3]] = 0.0
    belief[idx[3]] = t_now + 20.0  # a visit another drone plans: no reward
    return belief


def _combos(inst: PlanningInstance) -> int:
    n = 1
    for k in range(len(inst.drones)):
        n *= max(1, len(simple_paths_within_budget(inst, k)))
    return n


def _tiny_real(
    net: RoadNetwork, rng: np.random.Generator, k: int, *, zero_slack: bool
) -> PlanningInstance | None:
    centre = int(rng.integers(net.n_nodes))
    piece = _piece(net, centre, float(rng.uniform(170.0, 230.0)))
    if not 8 <= piece.n_nodes <= 16:
        return None
    sp = piece.shortest_paths
    t_now = float(rng.uniform(900.0, 1800.0))
    speed = 8.0
    drones = []
    for j in range(k):
        o = int(rng.integers(piece.n_nodes))
        row = sp.row_m(o)
        cand = np.flatnonzero(row >= 120.0)
        if cand.size == 0:
            return None
        dest = int(rng.choice(cand))
        alpha = 0.0 if (zero_slack and j == k - 1) else float(rng.uniform(0.4, 0.9))
        budget = (1.0 + alpha) * row[dest] / speed
        drones.append(DroneTask(j, o, dest, float(rng.uniform(0.0, 10.0)), float(budget)))
    beta = rng.uniform(0.5e-3, 2.0e-3, size=piece.n_segments)
    info = InformationModel.from_network(piece, beta)
    return PlanningInstance(
        network=piece,
        drones=drones,
        last_visit=_tiny_belief(piece, rng, t_now),
        t_now_s=t_now,
        info=info,
        speed_mps=speed,
        meta={"generator": "make_planner_suites tiny real", "k": k, "zero_slack": zero_slack},
    )


def _zero_slack(inst: PlanningInstance, k: int) -> PlanningInstance:
    """Drone ``k`` gets budget = its shortest time (one feasible route on a grid row)."""
    drones = list(inst.drones)
    d = drones[k]
    drones[k] = DroneTask(d.drone_id, d.origin, d.destination, d.offset_s, inst.shortest_time_s(k))
    return PlanningInstance(
        network=inst.network,
        drones=drones,
        last_visit=inst.last_visit,
        t_now_s=inst.t_now_s,
        info=inst.info,
        speed_mps=inst.speed_mps,
        meta=dict(inst.meta, zero_slack=True),
    )


def _at_destination(inst: PlanningInstance, k: int) -> PlanningInstance:
    drones = list(inst.drones)
    d = drones[k]
    drones[k] = DroneTask(d.drone_id, d.destination, d.destination, d.offset_s, 30.0)
    return PlanningInstance(
        network=inst.network,
        drones=drones,
        last_visit=inst.last_visit,
        t_now_s=inst.t_now_s,
        info=inst.info,
        speed_mps=inst.speed_mps,
        meta=dict(inst.meta, at_destination=True),
    )


def tiny_suite(real: RoadNetwork) -> list[tuple[str, PlanningInstance, str]]:
    """30 tiny instances: (name, instance, network label)."""
    out: list[tuple[str, PlanningInstance, str]] = []
    # Grids: 3 × 4 (the default tasks) with different beliefs, detours and sizes.
    specs = [
        (1, 0, 0.7),
        (1, 1, 0.9),
        (1, 2, 1.0),
        (2, 0, 0.7),
        (2, 1, 0.7),
        (2, 2, 0.5),
        (2, 3, 0.7),
        (3, 0, 0.7),
        (3, 1, 0.5),
        (3, 2, 0.6),
        (3, 3, 0.7),
        (2, 4, 0.7),
        (3, 4, 0.5),
    ]
    for i, (k, seed, alpha) in enumerate(specs):
        inst = tiny_grid_instance(k, seed=seed, alpha=alpha)
        if i in (5, 9):
            inst = _zero_slack(inst, k - 1)
        if i == 12:
            inst = _at_destination(inst, 0)
        out.append((f"tiny-grid-{i:02d}-k{k}", inst, "grid 3x4"))
    # Pieces of the real Eixample graph.
    rng = np.random.default_rng(20261216)
    ks = [1] * 5 + [2] * 6 + [3] * 6
    i = 0
    while i < len(ks):
        k = ks[i]
        inst = _tiny_real(real, rng, k, zero_slack=(i % 4 == 3 and k > 1))
        if inst is None or _combos(_rounded(inst)) > MAX_COMBOS:
            continue
        if any(len(simple_paths_within_budget(inst, j)) == 0 for j in range(k)):
            continue
        if enumerate_optimum(_rounded(inst))[0] < 1.0:  # nothing to gain: uninformative
            continue
        out.append((f"tiny-real-{i:02d}-k{k}", inst, "real Eixample piece"))
        i += 1
    return out


def medium_suite(real: RoadNetwork, synthetic: RoadNetwork) -> list[tuple[str, PlanningInstance, str]]:
    """24 cluster instances like ``fleetwatch plan --example``."""
    out: list[tuple[str, PlanningInstance, str]] = []
    for label, net, n in (("real Eixample", real, 6), ("synthetic Eixample", synthetic, 2)):
        tag = "real" if net is real else "synth"
        for k in (1, 2, 3):
            for i in range(n):
                rng = np.random.default_rng(5000 + 100 * k + i + (0 if net is real else 50))
                inst = random_cluster_instance(net, rng, k=k)
                out.append((f"medium-{tag}-k{k}-{i}", _crop(inst), label))
    return out


def large_suite(real: RoadNetwork) -> list[tuple[str, PlanningInstance, str]]:
    """K = 5, 10, 20 on the real Eixample, origins within 400 m."""
    out: list[tuple[str, PlanningInstance, str]] = []
    for k in (5, 10, 20):
        for i in range(3):
            rng = np.random.default_rng(7000 + 100 * k + i)
            inst = random_cluster_instance(real, rng, k=k, cluster_radius_m=400.0)
            out.append((f"large-real-k{k}-{i}", _crop(inst), "real Eixample"))
    return out


def main(argv: list[str] | None = None) -> None:
    """Write every suite and the manifest."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--eixample", required=True, help="folder with eixample_edges.csv / eixample_nodes.csv")
    ap.add_argument("--out", default=str(OUT))
    args = ap.parse_args(argv)
    from fleetwatch.eixample import eixample_network
    from fleetwatch.io import load_network

    real = load_network(str(Path(args.eixample) / "eixample_edges.csv"))
    synthetic = eixample_network()
    out = Path(args.out)
    manifest: dict[str, Any] = {"format": "fleetwatch-planner-suites", "version": 1, "instances": []}
    old = out / "manifest.json"
    certified: dict[str, Any] = {}
    if old.is_file():
        for row in json.loads(old.read_text(encoding="utf-8"))["instances"]:
            if "optimum" in row and row["suite"] != "tiny":
                certified[row["file"]] = row
    for suite, items in (
        ("tiny", tiny_suite(real)),
        ("medium", medium_suite(real, synthetic)),
        ("large", large_suite(real)),
    ):
        (out / suite).mkdir(parents=True, exist_ok=True)
        for name, inst0, label in items:
            inst = _rounded(inst0)
            rel = f"{suite}/{name}.json"
            inst.save(out / rel)
            row: dict[str, Any] = {
                "suite": suite,
                "file": rel,
                "k": len(inst.drones),
                "network": label,
                "n_nodes": inst.network.n_nodes,
                "n_segments": inst.network.n_segments,
            }
            if suite == "tiny":
                value, _ = enumerate_optimum(inst)
                row["optimum"] = value
                row["optimum_by"] = "bruteforce.enumerate_optimum"
            elif rel in certified:
                row.update({k: v for k, v in certified[rel].items() if k not in row})
            manifest["instances"].append(row)
            print(rel, row.get("optimum", ""))
    old.write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
