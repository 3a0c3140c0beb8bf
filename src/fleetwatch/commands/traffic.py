"""``fleetwatch traffic build|evaluate|plot``: SUMO traffic as ground truth for a fleet run."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

__all__ = ["format_traffic_table", "register"]

_BUILD_EPILOG = """\
examples:
  fleetwatch traffic build --out traffic/eixample
  fleetwatch traffic build --network data/eixample_edges.csv --seed 3 --horizon-s 3600 --out traffic/bcn
  fleetwatch traffic build --network city.osm --osm --out traffic/osm

Writes the SUMO network, the car routes, SUMO's recording and traffic.parquet (true
speed, density and flow per segment direction and minute) into --out. Needs the
traffic extra: pip install "fleetwatch[traffic]". See docs/traffic.md.
"""

_EVAL_EPILOG = """\
examples:
  fleetwatch traffic evaluate runs/demo --traffic traffic/eixample
  fleetwatch traffic evaluate runs/demo --traffic traffic/eixample --noise-speed 1.0 --json

Replays every strategy's scans against the SUMO truth, writes
RUN_FOLDER/STRATEGY/traffic_error.parquet and RUN_FOLDER/traffic_summary.json, and
prints the time-mean errors per strategy. SUMO is not needed.
"""


def register(subparsers: Any) -> None:
    """Add ``traffic`` with its ``build``, ``evaluate`` and ``plot`` actions to the CLI."""
    from fleetwatch.commands._options import add_network_option
    from fleetwatch.traffic.settings import TrafficParams

    dflt = TrafficParams()

    tr = subparsers.add_parser(
        "traffic",
        help="SUMO car traffic as ground truth for the fleet's traffic information",
        description=(
            "Simulate car traffic with Eclipse SUMO (build) and measure how well each "
            "strategy's scans know it (evaluate, plot)."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    tr.set_defaults(func=lambda args: tr.print_help() or 0)
    actions = tr.add_subparsers(dest="traffic_command", metavar="ACTION")

    b = actions.add_parser(
        "build",
        help="SUMO network + demand + simulation → traffic.parquet",
        description="Build a SUMO traffic study of a network and record its true state.",
        epilog=_BUILD_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_network_option(b)
    b.add_argument("--out", metavar="DIR", required=True, help="study folder")
    b.add_argument("--seed", type=int, default=0, help="seed of the demand and of SUMO (default 0)")
    b.add_argument("--horizon-s", type=float, default=3600.0, help="recorded span in s (default 3600)")
    b.add_argument("--warmup-s", type=float, default=900.0, help="simulated before recording (default 900)")
    b.add_argument("--interval-s", type=float, default=60.0, help="recording interval in s (default 60)")
    b.add_argument(
        "--trips-per-km-h",
        type=float,
        default=dflt.trips_per_km_h,
        help=f"off-peak trips per hour per km of road (default {dflt.trips_per_km_h:g})",
    )
    b.add_argument(
        "--peak-factor",
        type=float,
        default=dflt.peak_factor,
        help=f"peak demand / off-peak demand (default {dflt.peak_factor:g})",
    )
    b.add_argument("--micro", action="store_true", help="microscopic SUMO instead of mesoscopic (slower)")
    b.add_argument(
        "--junction-type",
        default="priority",
        choices=("priority", "traffic_light", "right_before_left"),
        help="junction control (default priority)",
    )
    b.add_argument("--osm", action="store_true", help="build the SUMO network from the .osm --network file")
    b.add_argument("--quiet", action="store_true", help="no progress bar and no status lines")
    b.set_defaults(func=_build)

    e = actions.add_parser(
        "evaluate",
        help="score every strategy's traffic map against the SUMO truth",
        description="Estimate the traffic from a run's scans and measure the error against SUMO.",
        epilog=_EVAL_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    e.add_argument("run_folder", metavar="RUN_FOLDER", help="the --out folder of fleetwatch run")
    e.add_argument(
        "--traffic", metavar="DIR", required=True, help="a study folder from `fleetwatch traffic build`"
    )
    e.add_argument(
        "--history", metavar="DIR", help="a study whose statistics are the prior (default: the truth's own)"
    )
    e.add_argument(
        "--noise-speed", type=float, default=0.0, help="speed noise std of a scan, m/s (default 0)"
    )
    e.add_argument(
        "--noise-density", type=float, default=0.0, help="density noise std of a scan, veh/km (default 0)"
    )
    e.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")
    e.add_argument("--relax-tau-s", type=float, help="relaxation time constant (default: calibrated)")
    e.add_argument("--no-smoothing", action="store_true", help="Kalman filter without neighbour smoothing")
    e.add_argument(
        "--smoothing-rho", type=float, help="neighbour correlation of the smoothing (default: calibrated)"
    )
    e.add_argument("--json", action="store_true", help="print the summary as JSON")
    e.set_defaults(func=_evaluate)

    p = actions.add_parser(
        "plot",
        help="estimation error over time, one line per strategy",
        description="Plot the traffic estimation error of an evaluated run.",
    )
    p.add_argument(
        "run_folder", metavar="RUN_FOLDER", help="a run folder after `fleetwatch traffic evaluate`"
    )
    p.add_argument("--out", metavar="FILE", required=True, help="figure file (.png, .pdf, .svg)")
    p.add_argument(
        "--metric",
        default="speed_rmse_mps",
        choices=("speed_rmse_mps", "speed_mae_mps", "density_rmse_veh_km", "density_mae_veh_km"),
        help="error column (default speed_rmse_mps)",
    )
    p.add_argument(
        "--estimator",
        default="kalman",
        choices=("prior", "relaxation", "kalman"),
        help="map (default kalman)",
    )
    p.set_defaults(func=_plot)


def _build(args: argparse.Namespace) -> int:
    from fleetwatch.network import load_network
    from fleetwatch.traffic.build import build_traffic
    from fleetwatch.traffic.settings import TrafficParams

    params = TrafficParams(
        seed=args.seed,
        horizon_s=args.horizon_s,
        warmup_s=args.warmup_s,
        interval_s=args.interval_s,
        trips_per_km_h=args.trips_per_km_h,
        peak_factor=args.peak_factor,
        mesosim=not args.micro,
        junction_type=args.junction_type,
    )
    network = load_network(args.network)
    truth = build_traffic(
        network,
        args.out,
        params,
        network_spec=args.network,
        osm_file=args.network if args.osm else None,
        progress=not args.quiet and sys.stderr.isatty(),
    )
    if not args.quiet:
        wall = truth.meta.get("wall_s", {})
        print(
            f"traffic of {network.n_segments} segments, {truth.meta.get('trips', 0)} cars, "
            f"{truth.n_intervals} intervals of {truth.interval_s:g} s; SUMO {wall.get('sumo_s', 0.0):.1f} s; "
            f"written to {Path(args.out) / 'traffic.parquet'}",
            file=sys.stderr,
        )
    return 0


_COLUMNS = (
    ("scans", "scans", "{:,.0f}"),
    ("seen VKT %", "seen_vkt_pct", "{:.1f}"),
    ("speed RMSE prior", "prior_speed_rmse_mps", "{:.3f}"),
    ("relax", "relaxation_speed_rmse_mps", "{:.3f}"),
    ("kalman", "kalman_speed_rmse_mps", "{:.3f}"),
    ("density RMSE prior", "prior_density_rmse_veh_km", "{:.2f}"),
    ("relax", "relaxation_density_rmse_veh_km", "{:.2f}"),
    ("kalman", "kalman_density_rmse_veh_km", "{:.2f}"),
    ("β corr prior", "beta_prior_corr", "{:.3f}"),
    ("online", "beta_online_corr", "{:.3f}"),
)


def format_traffic_table(summary: dict[str, dict[str, float]]) -> str:
    """Plain-text table of the per-strategy summary (speed in m/s, density in veh/km)."""
    head = ["strategy", *(c[0] for c in _COLUMNS)]
    rows = [[name, *(fmt.format(vals[key]) for _, key, fmt in _COLUMNS)] for name, vals in summary.items()]
    from fleetwatch.runfolder.table import text_table

    return text_table(head, rows)


def _evaluate(args: argparse.Namespace) -> int:
    from fleetwatch.traffic._scans import read_scans
    from fleetwatch.traffic.data import load_traffic
    from fleetwatch.traffic.evaluate import EvaluationOptions, evaluate_run_scans
    from fleetwatch.traffic.study import summary_columns

    options = EvaluationOptions(
        noise_speed_mps=args.noise_speed,
        noise_density_veh_km=args.noise_density,
        seed=args.seed,
        relax_tau_s=args.relax_tau_s,
        smoothing=not args.no_smoothing,
        smoothing_rho=args.smoothing_rho,
    )
    truth = load_traffic(args.traffic)
    history = load_traffic(args.history) if args.history else None
    scans = read_scans(args.run_folder)
    summary = summary_columns(evaluate_run_scans(truth, scans, options=options, history=history))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(format_traffic_table(summary))
        print(
            f"errors per interval in {Path(args.run_folder)}/STRATEGY/traffic_error.parquet; "
            f"time means in {Path(args.run_folder) / 'traffic_summary.json'}",
            file=sys.stderr,
        )
    return 0


def _plot(args: argparse.Namespace) -> int:
    from fleetwatch.viz.traffic_error import plot_traffic_error

    fig = plot_traffic_error(args.run_folder, metric=args.metric, estimator=args.estimator)
    fig.savefig(args.out)
    print(f"figure written to {args.out}", file=sys.stderr)
    return 0
