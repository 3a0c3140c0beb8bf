"""``fleetwatch run``: simulate the strategies and print Table I (the main job)."""

from __future__ import annotations

import argparse
import dataclasses
import sys
import textwrap
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from fleetwatch.commands._options import add_network_option, add_planner_flags, planner_options_from_args
from fleetwatch.commands._paths import check_out_dir, staged_dir
from fleetwatch.params import STRATEGIES

__all__ = ["default_out_dir", "register", "run"]

_EPILOG = """\
examples:
  fleetwatch run                                  # the paper's set-up, all four strategies
  fleetwatch run --strategy decentralized --seed 3 --out runs/dec3
  fleetwatch run --config my.toml --planner milp --time-limit 5 --gap 1e-3
  fleetwatch run --network data/eixample_edges.csv --drones 50
  fleetwatch run --traffic sumo --out runs/demo      # + SUMO traffic truth, needs fleetwatch[traffic]

Without --out the run folder is runs/seed<SEED>-<UTC date-time>, e.g.
runs/seed0-20260101-120000. Command-line options override the config file.
See docs/simulation.md for the model, the metrics and the run-folder layout.

Exit codes: 0 success; 3 a strategy's run broke an invariant of the simulation (one
line per failed strategy; the run folder is still written, marked "status": "failed");
2 a user error; 1 an internal error; 130 / 143 interrupted.
"""

EXIT_INVARIANT_VIOLATION = 3
"""Exit code of a run in which a strategy broke an invariant of the simulation."""


def register(subparsers: Any) -> None:
    """Add the ``run`` sub-command."""
    p = subparsers.add_parser(
        "run",
        help="simulate the fleet with each strategy and print Table I",
        description=textwrap.fill(
            "Simulate a delivery fleet that collects traffic information on detours, with "
            "the strategies shortest, distributed, decentralized (the paper's method) and "
            "centralized on the same drones and orders; print the paper's Table I and write "
            "a run folder (config, metrics, Parquet logs).",
            width=88,
        ),
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--config", metavar="FILE.toml", help="parameter file (default: the paper's values)")
    add_network_option(p, default=None, note="; overrides the config")
    p.add_argument(
        "--strategy",
        choices=(*STRATEGIES, "all"),
        default=None,
        help="one strategy, or all (default: the config's list, i.e. all four)",
    )
    p.add_argument("--seed", type=int, help="seed of the run (fleet, orders)")
    p.add_argument("--drones", type=int, metavar="N", help="number of drones")
    p.add_argument("--parcels", type=int, metavar="N", help="number of parcels")
    p.add_argument("--out", metavar="DIR", help="run folder (default runs/seed<SEED>-<time>)")
    p.add_argument(
        "--traffic",
        choices=("none", "sumo"),
        default="none",
        help="sumo: after the fleet, simulate the car traffic with Eclipse SUMO and score every "
        'strategy\'s traffic map against it (a "Traffic knowledge" table; needs pip install '
        '"fleetwatch[traffic]"; docs/traffic.md). Default none',
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar or status lines")
    add_planner_flags(
        p.add_argument_group(
            "planner options (override the config's [planner] section; saved in config.toml)"
        )
    )
    p.set_defaults(func=run)


def default_out_dir(seed: int, now: datetime | None = None) -> Path:
    """``runs/seed<seed>-<UTC YYYYmmdd-HHMMSS>``."""
    stamp = (now or datetime.now(UTC)).strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"seed{seed}-{stamp}"


def run(args: argparse.Namespace) -> int:
    """Run ``fleetwatch run``: simulate as the options say, write the run folder, print Table I.

    The run folder appears only when the run has finished: an interrupted or failed run
    leaves no partial folder.
    """
    from fleetwatch.params import Parameters
    from fleetwatch.sim import run as run_strategies

    params = Parameters.from_toml(args.config) if args.config else Parameters()
    changes: dict[str, Any] = {}
    if args.network is not None:
        changes["network"] = args.network
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.drones is not None:
        changes["fleet.n_drones"] = args.drones
    if args.parcels is not None:
        changes["demand.n_parcels"] = args.parcels
    if args.strategy is not None:
        changes["simulation.strategies"] = list(STRATEGIES) if args.strategy == "all" else [args.strategy]
    if changes:
        params = params.replace(**changes)
    planner = planner_options_from_args(args, params.planner)
    if planner != params.planner:
        params = dataclasses.replace(params, planner=planner)
    out = check_out_dir(args.out if args.out else default_out_dir(params.seed))
    traffic = args.traffic == "sumo"
    if traffic:
        from fleetwatch.traffic._sumo import sumo_home

        sumo_home()  # a missing extra stops here, before the fleet is simulated
    from fleetwatch.network import load_network

    network = load_network(params.network)
    progress = not args.quiet and sys.stderr.isatty()
    t0 = time.perf_counter()
    knowledge: dict[str, dict[str, float]] = {}
    with staged_dir(out) as tmp:
        result = run_strategies(params, out_dir=tmp, progress=progress, network=network)
        t_fleet = time.perf_counter() - t0
        if traffic:
            knowledge = _traffic_study(tmp, network, params.network, progress=progress)
    print(result.table)
    if knowledge:
        from fleetwatch.traffic.knowledge import knowledge_text

        print("\n" + knowledge_text(knowledge))
    failed = [s for s, m in result.metrics.items() if m["invariant_violations"]]
    for s in failed:
        n = result.metrics[s]["invariant_violations"]
        print(
            f"fleetwatch: error: strategy {s} failed: {n} invariant violation(s); "
            f"see {out / s / 'violations.txt'}",
            file=sys.stderr,
        )
    if not args.quiet:
        total = time.perf_counter() - t0
        extra = f"; fleet {t_fleet:.1f} s, traffic {total - t_fleet:.1f} s" if traffic else ""
        print(f"\nrun folder: {out}  ({total:.1f} s{extra})", file=sys.stderr)
    return EXIT_INVARIANT_VIOLATION if failed else 0


def _traffic_study(folder: Path, network: Any, spec: str, *, progress: bool) -> dict[str, dict[str, float]]:
    """SUMO truth and estimation errors of a run folder; the table is appended to table.md."""
    from fleetwatch.traffic.knowledge import knowledge_markdown
    from fleetwatch.traffic.study import run_traffic_study

    summary = run_traffic_study(folder, network, network_spec=spec, progress=progress)
    with (folder / "table.md").open("a", encoding="utf-8") as fh:
        fh.write("\n" + knowledge_markdown(summary))
    return summary
