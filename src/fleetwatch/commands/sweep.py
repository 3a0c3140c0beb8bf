"""``fleetwatch sweep SWEEP.toml``: run a parameter sweep in parallel, resumably."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from fleetwatch.commands._paths import check_out_dir

__all__ = ["register", "run"]

_EPILOG = """\
examples:
  fleetwatch sweep table1.toml --workers 2 --out results/table1
  fleetwatch sweep big.toml --ray auto --out /data/results/big     # running Ray cluster
  fleetwatch sweep big.toml --ray local --workers 8                  # Ray on this machine

A sweep file lists a [grid] of values (cartesian product) and/or [[points]] of dotted
parameter keys, plus strategy and seeds, e.g.

  [base.planner]
  planner = "fast"
  [grid]
  strategy = ["decentralized", "centralized"]
  seeds = 10
  fleet.n_drones = [10, 30]

Each finished run is written at once to OUT/runs/<run id>.parquet with its full
config; run the same command again to resume: finished runs are skipped, runs of a
killed worker are redone. The example sweep of the paper's Table I over 10 seeds ships
with the package: fleetwatch sweep --example table1_10seeds. See docs/experiments.md.
"""


def register(subparsers: Any) -> None:
    """Add the ``sweep`` sub-command to the CLI."""
    p = subparsers.add_parser(
        "sweep",
        help="run a parameter sweep (local processes or Ray), resumable",
        description=(
            "Run every point of a sweep file in parallel and store each result as it "
            "finishes; a restarted sweep skips finished runs."
        ),
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("sweep_file", metavar="SWEEP.toml", nargs="?", help="the sweep file")
    p.add_argument(
        "--example",
        metavar="NAME",
        help="run a sweep file shipped with fleetwatch instead (e.g. table1_10seeds)",
    )
    p.add_argument("--out", metavar="DIR", help="results folder (default: <sweep name>.results)")
    p.add_argument("--workers", type=int, metavar="N", help="parallel runs (default: number of CPUs)")
    p.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="run on Ray: 'local' starts Ray here, 'auto' joins the running cluster, or an address "
        "(needs fleetwatch[ray])",
    )
    p.add_argument(
        "--ray-timeout",
        type=float,
        default=30.0,
        metavar="SECONDS",
        help="give up when the Ray cluster does not answer within this time (default 30)",
    )
    p.add_argument("--timeout", type=float, metavar="SECONDS", help="wall-time limit of one run")
    p.add_argument("--retry-failed", action="store_true", help="also redo runs recorded as failed")
    p.add_argument("--dry-run", action="store_true", help="list the runs and exit")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _example_path(name: str) -> Any:
    from importlib.resources import files

    from fleetwatch._errors import ConfigError

    data = files("fleetwatch") / "data"
    path = data / f"{name.removesuffix('.toml')}.toml"
    if not path.is_file():
        names = sorted(p.name.removesuffix(".toml") for p in data.iterdir() if p.name.endswith(".toml"))
        raise ConfigError(f"no example sweep {name!r}; choose one of {', '.join(names)}")
    return path


def run(args: argparse.Namespace) -> int:
    """Run ``fleetwatch sweep``; return the exit code (1 if a run failed or crashed)."""
    from fleetwatch._errors import ConfigError
    from fleetwatch.experiments.runner import run_sweep
    from fleetwatch.experiments.sweepfile import describe_point, load_sweep

    if (args.sweep_file is None) == (args.example is None):
        raise ConfigError("give a SWEEP.toml file or --example NAME (one of them)")
    path = args.sweep_file if args.sweep_file is not None else _example_path(args.example)
    sweep = load_sweep(str(path))
    if args.dry_run:
        for r in sweep.runs:
            print(f"{r.run_id}  {describe_point(r.point, list(r.point))}")
        print(f"{len(sweep.runs)} runs", file=sys.stderr)
        return 0
    out = check_out_dir(args.out if args.out is not None else f"{sweep.name}.results")
    outcome = run_sweep(
        sweep,
        out,
        workers=args.workers,
        ray_address=args.ray,
        ray_timeout_s=args.ray_timeout,
        timeout_s=args.timeout,
        retry_failed=args.retry_failed,
        progress=not args.no_progress,
    )
    print(
        f"sweep {sweep.name}: {outcome.planned} runs, {outcome.skipped} already done, "
        f"{outcome.ok} ok, {outcome.failed} failed, {outcome.crashed} crashed → {outcome.out_dir}",
        file=sys.stderr,
    )
    if outcome.failed or outcome.crashed:
        print(
            f"see the errors with: fleetwatch report {outcome.out_dir} (runs without a result)",
            file=sys.stderr,
        )
        return 1
    return 0
