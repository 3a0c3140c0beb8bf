"""``fleetwatch plot RUN_DIR``: the paper's figures from a run folder."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from fleetwatch.commands._paths import check_out_dir, staged_dir

__all__ = ["register", "run"]


def register(subparsers: Any) -> None:
    """Add the ``plot`` sub-command to ``subparsers``."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "plot",
        help="draw the figures of a run folder (info gain, snapshot, 3D view, maps, metrics, traffic error)",
        description=(
            "Draw the figures of a run folder written by `fleetwatch run --out`: information "
            "gain over time, a snapshot of the fleet, the spatiotemporal view of one cluster, "
            "maps of coverage and age of information, bar charts of the Table I metrics and, when "
            "the run has traffic results (run --traffic sumo), the traffic estimation error over time."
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
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``fleetwatch plot``: write the figures of a run folder; print their paths.

    The figures are drawn into a temporary folder and moved into place together, so an
    interrupted command leaves no half-written figure.
    """
    import matplotlib

    matplotlib.use("Agg")
    from fleetwatch.runfolder.read import load_run
    from fleetwatch.viz.figures import write_figures

    run_folder = load_run(args.run_dir)
    out = check_out_dir(args.out if args.out else Path(args.run_dir) / "figures")
    with staged_dir(out) as tmp:
        written = write_figures(
            run_folder,
            tmp,
            fmt=args.format,
            strategy=args.strategy,
            time_s=args.time,
            call_id=args.cluster,
            dpi=args.dpi,
        )
        written += _traffic_figures(Path(args.run_dir), tmp, args.format, args.dpi)
    for path in written:
        print(out / path.relative_to(tmp))
    return 0


def _traffic_figures(run_dir: Path, out: Path, fmt: str, dpi: int) -> list[Path]:
    """The estimation error over time (speed and density, Kalman map), when the run
    folder holds traffic results (``fleetwatch run --traffic sumo`` or ``traffic evaluate``)."""
    from fleetwatch.traffic.evaluate import SUMMARY_FILE
    from fleetwatch.viz.traffic_error import plot_traffic_error

    if not (run_dir / SUMMARY_FILE).is_file():
        return []
    written = []
    for name, metric in (("speed", "speed_rmse_mps"), ("density", "density_rmse_veh_km")):
        fig = plot_traffic_error(run_dir, metric=metric, estimator="kalman")
        path = out / f"traffic_error_{name}.{fmt}"
        fig.savefig(path, dpi=dpi)
        written.append(path)
    return written
