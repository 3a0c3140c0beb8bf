"""Wall time of MILP planner calls against their time limit.

Solves ``--n`` instances drawn like ``fleetwatch plan --example`` (the drone count
cycling through ``--k``) with ``planner = "milp"`` at each time limit, and prints,
per limit, the median / p99 / max wall time of the whole ``plan()`` call, the largest
overshoot over the limit, and how HiGHS ended (finished, stopped at its own limit,
abandoned, not started).

    python bench/limits.py --limits 0.05 0.2 1 --n 200 --k 1 2 3
"""

from __future__ import annotations

import argparse
import collections
import os
import platform
import time

import numpy as np

from fleetwatch.network import load_network
from fleetwatch.planner import PlannerOptions, plan
from fleetwatch.planner.examples import random_cluster_instance


def main() -> None:
    """Run the measurement and print a Markdown table."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--network", default="barcelona-eixample")
    ap.add_argument("--limits", type=float, nargs="+", default=[0.05, 0.2, 1.0])
    ap.add_argument("--n", type=int, default=200, help="calls per limit")
    ap.add_argument("--k", type=int, nargs="+", default=[1, 2, 3], help="drone counts, cycled")
    args = ap.parse_args()
    net = load_network(args.network)
    insts = [
        random_cluster_instance(net, np.random.default_rng(i), k=args.k[i % len(args.k)])
        for i in range(args.n)
    ]
    print(f"machine: {platform.node()} {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    print(f"start: {time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime())}, load {os.getloadavg()}")
    print()
    print("| limit (s) | calls | median wall (s) | p99 (s) | max (s) | max − limit (ms) | HiGHS ended |")
    print("|---:|---:|---:|---:|---:|---:|---|")
    for limit in args.limits:
        opts = PlannerOptions(planner="milp", time_limit_s=limit)
        walls = []
        ends: collections.Counter[str] = collections.Counter()
        for i, inst in enumerate(insts):
            t = time.perf_counter()
            res = plan(inst, opts, seed=i)
            walls.append(time.perf_counter() - t)
            ends[str(res.extra.get("highs_status", res.status))] += 1
        w = np.array(walls)
        ended = ", ".join(f"{name} {count}" for name, count in ends.most_common())
        print(
            f"| {limit:g} | {w.size} | {np.median(w):.3f} | {np.quantile(w, 0.99):.3f} | {w.max():.3f} "
            f"| {1000 * (w.max() - limit):.0f} | {ended} |"
        )
    print()
    print(f"end: {time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime())}, load {os.getloadavg()}")


if __name__ == "__main__":
    main()
