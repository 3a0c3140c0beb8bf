"""Scaling of one simulation with fleet size and network size.

For each network and fleet size, one run of a strategy (default: decentralized, the
proposed method) with ``parcels = 5 × drones`` (the paper's 30 / 150 ratio) and the fast
planner, each in its own subprocess so that peak memory is that run's alone. Measured:

- ``load_s``: reading the network (and, for files, validating it);
- ``sim_s``: wall time of :func:`fleetwatch.sim.simulate` (shortest-path preparation
  included, since it happens lazily on first use); ``sim_cpu_s``: its process CPU
  time (the fairer figure on a shared machine);
- ``planner_share``: the planner calls' summed wall time over ``sim_s``;
- ``calls``, ``cpu_s_per_call``: planner calls and their mean CPU time;
- ``rss_base_mb``: peak RSS after imports and network load; ``rss_peak_mb``: peak RSS
  at the end (``resource.getrusage``, Linux kB).

Usage::

    python bench/scale.py                                  # 30/100/300 drones, eixample + city
    python bench/scale.py --drones 30 100 --networks eixample --timeout 900
    python bench/scale.py --strategy centralized --json results.jsonl

Prints one Markdown table row per configuration as it finishes. A configuration over
``--timeout`` seconds is killed and reported as such.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
BARCELONA = REPO.parent / "shared" / "data" / "barcelona"

NETWORKS = {
    "eixample": "eixample",  # built-in synthetic Eixample (805 nodes)
    "city": str(BARCELONA / "city_edges.csv"),  # all of Barcelona (9,030 nodes)
    "real-eixample": str(BARCELONA / "eixample_edges.csv"),  # 641 nodes
}

_CHILD = r"""
import json, resource, sys, time
from fleetwatch.network import load_network
from fleetwatch.params import Parameters
from fleetwatch.sim import simulate

spec, drones, parcels, strategy, seed, planner = sys.argv[1:7]
t0 = time.perf_counter()
net = load_network(spec)
load_s = time.perf_counter() - t0
params = Parameters(seed=int(seed), network=spec).replace(**{
    "fleet.n_drones": int(drones), "demand.n_parcels": int(parcels),
    "planner.planner": planner, "simulation.strategies": [strategy],
})
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t1, c1 = time.perf_counter(), time.process_time()
res = simulate(params, strategy, network=net)
sim_s, sim_cpu_s = time.perf_counter() - t1, time.process_time() - c1
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
m = res.metrics
planner_wall = float(sum(res.tables["planner_calls"].get("wall_s", [])))
print(json.dumps({
    "nodes": int(net.n_nodes), "segments": int(net.n_segments),
    "load_s": load_s, "sim_s": sim_s, "sim_cpu_s": sim_cpu_s, "planner_wall_s": planner_wall,
    "planner_share": planner_wall / sim_s if sim_s > 0 else float("nan"),
    "calls": int(m["planner_calls"]), "cpu_s_per_call": float(m["cpu_s_per_call"]),
    "delivered": int(m["parcels_delivered"]), "horizon_s": float(m["horizon_s"]),
    "coverage_pct": float(m["coverage_pct"]), "largest_cluster": int(m["largest_cluster"]),
    "rss_base_mb": base / 1024, "rss_peak_mb": peak / 1024,
}))
"""


def measure(
    network: str, drones: int, strategy: str, seed: int, planner: str, timeout: float
) -> dict[str, Any]:
    """Run one configuration in a subprocess and return its measurements."""
    spec = NETWORKS.get(network, network)
    row: dict[str, Any] = {"network": network, "drones": drones, "parcels": 5 * drones, "strategy": strategy}
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(
            [sys.executable, "-c", _CHILD, spec, str(drones), str(5 * drones), strategy, str(seed), planner],
            capture_output=True,
            text=True,
            timeout=timeout,
            check=False,
        )
    except subprocess.TimeoutExpired:
        row["status"] = f"timeout > {timeout:g} s"
        return row
    row["total_s"] = time.perf_counter() - t0
    if proc.returncode != 0:
        row["status"] = "error: " + (proc.stderr.strip().splitlines() or ["?"])[-1]
        return row
    row.update(json.loads(proc.stdout.strip().splitlines()[-1]))
    row["status"] = "ok"
    return row


_HEAD = (
    "| network | nodes | drones | parcels | strategy | sim (s) | sim CPU (s) | planner share | calls "
    "| CPU/call (s) | largest cluster | delivered | peak RSS (MB) | RSS after load (MB) | status |\n"
    "|---|--:|--:|--:|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|---|"
)


def _row(r: dict[str, Any]) -> str:
    def g(key: str, fmt: str) -> str:
        return format(r[key], fmt) if key in r else "–"

    return (
        f"| {r['network']} | {g('nodes', ',')} | {r['drones']} | {r['parcels']} | {r['strategy']} "
        f"| {g('sim_s', '.1f')} | {g('sim_cpu_s', '.1f')} | {g('planner_share', '.0%')} | {g('calls', ',')} "
        f"| {g('cpu_s_per_call', '.4f')} "
        f"| {g('largest_cluster', 'd')} | {g('delivered', 'd')} | {g('rss_peak_mb', '.0f')} "
        f"| {g('rss_base_mb', '.0f')} | {r['status']} |"
    )


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; print the Markdown table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--drones", type=int, nargs="+", default=[30, 100, 300])
    ap.add_argument(
        "--networks", nargs="+", default=["eixample", "city"], help="eixample, city, real-eixample or a spec"
    )
    ap.add_argument("--strategy", default="decentralized")
    ap.add_argument("--planner", default="fast")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=1800.0, help="seconds per configuration")
    ap.add_argument("--json", metavar="FILE", help="also append one JSON line per configuration")
    args = ap.parse_args(argv)
    for name in args.networks:
        spec = NETWORKS.get(name, name)
        if spec != "eixample" and not Path(spec).exists():
            print(f"skipping {name}: {spec} not found", file=sys.stderr)
    print(
        f"# {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {platform.node()}, "
        f"{os.cpu_count()} CPUs, python {platform.python_version()}, planner {args.planner}, seed {args.seed}"
    )
    print(_HEAD, flush=True)
    for name in args.networks:
        spec = NETWORKS.get(name, name)
        if spec != "eixample" and not Path(spec).exists():
            continue
        for n in args.drones:
            r = measure(name, n, args.strategy, args.seed, args.planner, args.timeout)
            print(_row(r), flush=True)
            if args.json:
                with Path(args.json).open("a", encoding="utf-8") as fh:
                    fh.write(json.dumps(r) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
