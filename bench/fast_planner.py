"""Benchmark of the fast planner against the exact MILP (speed and quality).

Run from the repository root::

    python bench/fast_planner.py --network grid real --k 1 2 3 --n 20 \\
        --milp-cache bench/results/fast-planner-milp-cache.json

Instances: :func:`fleetwatch.planner.examples.random_cluster_instance` (trips of
1–3 km, α = 0.3, origins within 300 m, realistic beliefs), drawn in sequence from
``numpy.random.default_rng(base + K)`` with ``base`` 1000 for the built-in 805-node
Eixample (``grid``) and 2000 for the real Eixample graph (``real``, read from
``--data-dir``). Every call goes through :func:`fleetwatch.planner.plan`, so the times
include the dispatcher's classification and re-validation; the first call on each
network (which builds the all-pairs shortest paths) is made before timing.

Quality: each instance is also solved by the MILP (exact timing, no warm start, so
the reference does not depend on the fast planner — or, for the K listed in
``--milp-warm-start``, warm-started with the fast planner's routes, so that the MILP
only has to improve on them) with ``--milp-time-limit``; its
objective, bound and status are cached in ``--milp-cache`` (a JSON file keyed by
network, K and instance index) so that re-runs only time the fast planner. Gaps are
``1 − fast / MILP`` (negative where the fast planner beat a MILP that hit its limit),
reported over all instances and over those the MILP proved optimal, and
``1 − fast / bound`` (an upper bound on the true gap).
"""

from __future__ import annotations

import argparse
import ast
import csv
import json
import os
import platform
import time
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from fleetwatch.network import RoadNetwork, eixample_network
from fleetwatch.planner import (
    FastSettings,
    PlannerOptions,
    PlanResult,
    evaluate_routes,
    plan,
    shortest_routes,
)
from fleetwatch.planner._ellipse import classify
from fleetwatch.planner.examples import random_cluster_instance
from fleetwatch.planner.fast import solve_fast
from fleetwatch.planner.instance import PlanningInstance

__all__ = ["main"]

_SEED_BASE = {"grid": 1000, "real": 2000}


def _real_network(data_dir: Path) -> RoadNetwork:
    """The real Eixample graph, geometry only (no street classes: uniform β)."""

    def rows(name: str) -> list[dict[str, str]]:
        with (data_dir / name).open(newline="", encoding="utf-8") as fh:
            return list(csv.DictReader(fh))

    nodes, edges = rows("eixample_nodes.csv"), rows("eixample_edges.csv")
    return RoadNetwork.from_edges(
        np.array([int(r["id"]) for r in nodes]),
        np.array([[float(r["x"]), float(r["y"])] for r in nodes]),
        np.array([int(r["u"]) for r in edges]),
        np.array([int(r["v"]) for r in edges]),
        np.array([float(r["length_m"]) for r in edges]),
        name="eixample (real)",
    )


def _instances(net: RoadNetwork, which: str, k: int, n: int) -> list[PlanningInstance]:
    rng = np.random.default_rng(_SEED_BASE[which] + k)
    return [random_cluster_instance(net, rng, k=k) for _ in range(n)]


def _q(a: np.ndarray[Any, Any], q: float) -> float:
    return float(np.quantile(a, q)) if a.size else float("nan")


def _plan_fast(inst: PlanningInstance, opts: PlannerOptions, settings: FastSettings | None) -> PlanResult:
    """``plan(inst, opts)``, or with ``--set`` overrides the same steps with the given
    tuning (plan() takes only the named efforts): classify, then the fast planner with
    the fixed drones' routes."""
    if settings is None:
        return plan(inst, opts)
    base = shortest_routes(inst)
    fixed = {k: base[k] for k, lab in enumerate(classify(inst, base)) if lab}
    if len(fixed) == len(base):
        return plan(inst, opts)
    return solve_fast(inst, opts, settings, fixed=fixed)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print a markdown table (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--network", nargs="+", default=["grid", "real"], choices=["grid", "real"])
    ap.add_argument("--k", nargs="+", type=int, default=[1, 2, 3])
    ap.add_argument("--n", type=int, default=20, help="instances per network and K")
    ap.add_argument("--data-dir", type=Path, default=Path("../shared/data/barcelona"))
    ap.add_argument("--milp-cache", type=Path, default=None, help="JSON cache of MILP references")
    ap.add_argument("--milp-time-limit", type=float, default=30.0)
    ap.add_argument(
        "--milp-warm-start",
        nargs="*",
        type=int,
        default=[],
        help="K values whose MILP reference is warm-started with the fast planner",
    )
    ap.add_argument("--milp-n", type=int, default=None, help="MILP references for the first N instances only")
    ap.add_argument("--no-milp", action="store_true", help="time the fast planner only")
    ap.add_argument("--repeat", type=int, default=3, help="timed calls per instance (min kept)")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override a FastSettings field for this run (e.g. kicks=1)",
    )
    args = ap.parse_args(argv)

    overrides = {}
    for item in args.set:
        name, _, value = item.partition("=")
        overrides[name] = ast.literal_eval(value)
    fast = PlannerOptions(planner="fast")
    settings = replace(fast.fast_settings, **overrides) if overrides else None
    cache: dict[str, Any] = {}
    if args.milp_cache is not None and args.milp_cache.is_file():
        cache = json.loads(args.milp_cache.read_text(encoding="utf-8"))
    print(f"# fast planner benchmark — {datetime.now(UTC):%Y-%m-%d %H:%M} UTC")
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, python {platform.python_version()}"
        f", load average at start {os.getloadavg()[0]:.2f}"
    )
    if overrides:
        print(f"settings: {settings}")
    print()
    print(
        "| network | K | n | wall median / p90 / max (ms) | CPU median (ms) | MILP proven "
        "| gap median / p90 / max (all) | gap median / p90 (proven) | gap to bound median / p90 "
        "| shortest / fast median |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for which in args.network:
        net = eixample_network() if which == "grid" else _real_network(args.data_dir)
        _ = net.shortest_paths.row_m(0)  # build the all-pairs table before timing
        for k in args.k:
            insts = _instances(net, which, k, args.n)
            walls, cpus, gaps, gaps_opt, gaps_bound, sp_ratio = [], [], [], [], [], []
            n_opt = 0
            for i, inst in enumerate(insts):
                best_wall, best_cpu, res = np.inf, np.inf, None
                for _ in range(max(1, args.repeat)):
                    w, c = time.perf_counter(), time.process_time()
                    res = _plan_fast(inst, fast, settings)
                    best_wall = min(best_wall, time.perf_counter() - w)
                    best_cpu = min(best_cpu, time.process_time() - c)
                assert res is not None
                walls.append(best_wall * 1e3)
                cpus.append(best_cpu * 1e3)
                sp_ratio.append(evaluate_routes(inst, shortest_routes(inst)) / res.objective)
                if args.no_milp or (args.milp_n is not None and i >= args.milp_n):
                    continue
                warm = k in args.milp_warm_start
                mode = "warm" if warm else "cold"
                key = f"{which}/{k}/{i}/{mode}/{args.milp_time_limit:g}"
                ref = cache.get(key)
                if ref is None:
                    m = plan(
                        inst,
                        PlannerOptions(
                            planner="milp",
                            timing="exact",
                            time_limit_s=args.milp_time_limit,
                            warm_start=warm,
                        ),
                    )
                    ref = {"obj": m.objective, "bound": m.best_bound, "status": m.status}
                    cache[key] = ref
                    if args.milp_cache is not None:
                        args.milp_cache.write_text(json.dumps(cache, indent=0), encoding="utf-8")
                gap = 1.0 - res.objective / ref["obj"]
                gaps.append(gap)
                if ref["status"] == "optimal":
                    n_opt += 1
                    gaps_opt.append(gap)
                if ref["bound"]:
                    gaps_bound.append(1.0 - res.objective / ref["bound"])
            w_a, g_a, go_a, gb_a = (np.array(x) for x in (walls, gaps, gaps_opt, gaps_bound))

            def pct(a: np.ndarray[Any, Any], q: float) -> str:
                return f"{100 * _q(a, q):.2f} %" if a.size else "–"

            print(
                f"| {which} | {k} | {len(insts)} | {np.median(w_a):.1f} / {_q(w_a, 0.9):.1f} / "
                f"{w_a.max():.1f} | {np.median(cpus):.1f} | {n_opt}/{len(gaps)} | "
                f"{pct(g_a, 0.5)} / {pct(g_a, 0.9)} / {pct(g_a, 1.0)} | "
                f"{pct(go_a, 0.5)} / {pct(go_a, 0.9)} | {pct(gb_a, 0.5)} / {pct(gb_a, 0.9)} | "
                f"{np.median(sp_ratio):.2f} |",
                flush=True,
            )
    print()
    print(f"load average at end {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
