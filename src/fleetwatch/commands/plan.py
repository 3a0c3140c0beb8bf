"""``fleetwatch plan``: solve one planning instance, or write an example instance."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import numpy as np

from fleetwatch._errors import ConfigError

__all__ = ["register", "run_plan"]

_EPILOG = """\
examples:
  fleetwatch plan --example cluster.json --drones 3 --seed 7
  fleetwatch plan cluster.json --planner milp --timing exact --time-limit 30
  fleetwatch plan cluster.json --planner milp --fallback paper --json
  fleetwatch plan --example real.json \\
      --network ../shared/data/barcelona/eixample_edges.csv --drones 2

The instance format is documented in docs/planner.md. The objective is always
re-evaluated from the routes by the independent validator; 'planned' is what the
solver claimed.
"""


def register(subparsers: Any) -> None:
    """Add ``plan`` to the CLI."""
    p = subparsers.add_parser(
        "plan",
        help="solve one planning instance (or write an example one)",
        description=(
            "Plan the routes of one cluster of drones (the paper's MILP on HiGHS, the "
            "fast planner or shortest paths) and print routes, objective (planned and "
            "re-evaluated), status, gap and times."
        ),
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("instance", nargs="?", metavar="INSTANCE.json", help="instance to solve")
    p.add_argument(
        "--example",
        metavar="OUT.json",
        help="write a random example instance to OUT.json instead of solving",
    )
    p.add_argument(
        "--network",
        metavar="SPEC",
        default="eixample",
        help="network of --example (eixample, a nodes/edges CSV pair, .graphml, ...)",
    )
    p.add_argument("--drones", type=int, default=2, metavar="K", help="drones of --example")
    p.add_argument("--seed", type=int, default=0, help="seed of --example (and of the planner)")
    p.add_argument("--planner", choices=("milp", "fast", "shortest", "exact"), default="milp")
    p.add_argument("--timing", choices=("paper", "exact"), default=None, help="MILP timing mode")
    p.add_argument("--time-limit", type=float, default=30.0, metavar="S", help="MILP time limit")
    p.add_argument("--gap", type=float, default=1e-4, metavar="G", help="MILP relative gap")
    p.add_argument("--threads", type=int, default=1, metavar="N", help="HiGHS threads")
    p.add_argument("--node-limit", type=int, default=None, metavar="N", help="MILP node limit")
    p.add_argument("--fallback", choices=("paper", "incumbent"), default="incumbent")
    p.add_argument("--no-warm-start", action="store_true", help="do not warm-start the MILP")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run_plan)


def run_plan(args: argparse.Namespace) -> int:
    """Run ``fleetwatch plan``; return the exit code."""
    from fleetwatch.planner import PlannerOptions, plan
    from fleetwatch.planner.instance import PlanningInstance

    if args.example:
        return _write_example(args)
    if not args.instance:
        raise ConfigError("give an INSTANCE.json to solve, or --example OUT.json to write one")
    inst = PlanningInstance.load(args.instance)
    kw: dict[str, Any] = {}
    if args.timing is not None:
        kw["timing"] = args.timing
    opts = PlannerOptions(
        planner=args.planner,
        time_limit_s=args.time_limit,
        mip_rel_gap=args.gap,
        threads=args.threads,
        node_limit=args.node_limit,
        fallback=args.fallback,
        warm_start=not args.no_warm_start,
        seed=args.seed,
        **kw,
    )
    res = plan(inst, opts)
    if args.json:
        out = res.to_json_dict()
        out["timing"] = opts.timing
        json.dump(_plain(out), sys.stdout)
        sys.stdout.write("\n")
        return 0
    w = sys.stdout.write
    w(f"instance   {args.instance}: {len(inst.drones)} drone(s), {inst.network.n_nodes} nodes\n")
    w(f"planner    {res.planner} (timing {opts.timing}, fallback {opts.fallback})\n")
    w(f"status     {res.status}")
    w(f" — {res.fallback_reason}\n" if res.fallback_reason else "\n")
    w(f"objective  {res.objective:.3f} (re-evaluated)\n")
    if res.objective_planned is not None:
        w(f"planned    {res.objective_planned:.3f} (solver)\n")
    if res.best_bound is not None:
        gap = "" if res.gap is None else f", gap {100 * res.gap:.3f} %"
        w(f"bound      {res.best_bound:.3f}{gap}\n")
    w(f"time       {res.wall_s:.3f} s wall, {res.cpu_s:.3f} s CPU\n")
    if res.n_vars:
        w(f"model      {res.n_vars} variables, {res.n_cons} constraints\n")
    sp = inst.network
    for k, (d, r) in enumerate(zip(inst.drones, res.routes, strict=True)):
        flown = sp.path_length_m(r) / inst.speed_mps if len(r) > 1 else 0.0
        label = res.drone_status[k] if k < len(res.drone_status) else res.status
        w(
            f"drone {d.drone_id}: {label}, {len(r) - 1} arcs, {flown:.1f} s of "
            f"{d.budget_s:.1f} s budget: {' '.join(str(int(v)) for v in r)}\n"
        )
    return 0


def _write_example(args: argparse.Namespace) -> int:
    from fleetwatch.planner.examples import random_cluster_instance

    if args.drones < 1:
        raise ConfigError(f"--drones must be ≥ 1, got {args.drones}")
    try:
        from fleetwatch.io import load_network

        net = load_network(args.network)
    except ImportError:
        from fleetwatch.eixample import eixample_network

        if args.network != "eixample":
            raise ConfigError("this build can only use --network eixample") from None
        net = eixample_network()
    inst = random_cluster_instance(net, np.random.default_rng(args.seed), k=args.drones)
    inst.meta["seed"] = args.seed
    inst.meta["network_spec"] = args.network
    inst.save(args.example)
    print(f"wrote {args.example}: {args.drones} drone(s) on {net.name} ({net.n_nodes} nodes)")
    return 0


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value
