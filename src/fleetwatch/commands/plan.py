"""``fleetwatch plan``: solve one planning instance, or write an example instance."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from fleetwatch._errors import ConfigError
from fleetwatch.commands._options import add_network_option, add_planner_flags, planner_options_from_args

__all__ = ["register", "run"]

_EPILOG = """\
examples:
  fleetwatch plan --example cluster.json --drones 3 --seed 7
  fleetwatch plan cluster.json                      # the fast planner
  fleetwatch plan cluster.json --planner milp --timing exact --time-limit 30
  fleetwatch plan cluster.json --planner milp --fallback paper --json
  fleetwatch plan --example real.json \\
      --network data/eixample_edges.csv --drones 2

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
    add_network_option(p, note="; the network of --example")
    p.add_argument("--drones", type=int, default=2, metavar="K", help="drones of --example")
    p.add_argument("--seed", type=int, default=0, help="seed of --example (and of the planner)")
    add_planner_flags(p.add_argument_group("planner options (the [planner] section of a config)"))
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``fleetwatch plan``; return the exit code."""
    from fleetwatch.planner import PlanningInstance, plan

    if args.example:
        return _write_example(args)
    if not args.instance:
        raise ConfigError("give an INSTANCE.json to solve, or --example OUT.json to write one")
    inst = PlanningInstance.load(args.instance)
    opts = planner_options_from_args(args)
    res = plan(inst, opts, seed=args.seed)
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
    from fleetwatch.network import load_network

    out = Path(args.example)
    if not out.parent.is_dir():
        raise ConfigError(f"--example {out}: folder {out.parent} does not exist; create it first")
    net = load_network(args.network)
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
