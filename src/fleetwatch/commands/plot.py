"""``fleetwatch plot RUN_DIR``: the paper's figures from a run folder."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``plot`` sub-command to ``subparsers``."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "plot",
        help="draw the figures of a run folder (info gain, snapshot, 3D cluster view, maps, metrics)",
        description=(
            "Draw the figures of a run folder written by `fleetwatch run --out`: information "
            "gain over time, a snapshot of the fleet, the spatiotemporal view of one cluster, "
            "maps of coverage and age of information, and bar charts of the Table I metrics."
        ),
    )
    p.add_argument("run_dir", metavar="RUN_DIR", help="run folder (the --out of fleetwatch run)")
    p.add_argument(
        "--out", metavar="DIR", default=None, help="folder for the figures (default: RUN_DIR/figures)"
    )
    p.add_argument(
        "--format", choices=("png", "pdf"), default="png", help="png (raster) or pdf (vector); default png"
    )
    p.add_argument(
        "--strategy",
        default=None,
        help="strategy of the snapshot and 3D view (default: decentralized if present)",
    )
    p.add_argument(
        "--time",
        type=float,
        default=None,
        metavar="T",
        help="snapshot time in seconds (default: the 3D view's replanning instant)",
    )
    p.add_argument(
        "--cluster",
        type=int,
        default=None,
        metavar="ID",
        help="planner call id of the 3D view (default: chosen automatically)",
    )
    p.add_argument("--dpi", type=int, default=150, help="PNG resolution (default 150)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    from fleetwatch.runfolder.read import load_run
    from fleetwatch.viz.figures import write_figures

    run = load_run(args.run_dir)
    out = Path(args.out) if args.out else Path(args.run_dir) / "figures"
    for path in write_figures(
        run,
        out,
        fmt=args.format,
        strategy=args.strategy,
        time_s=args.time,
        call_id=args.cluster,
        dpi=args.dpi,
    ):
        print(path)
    return 0
