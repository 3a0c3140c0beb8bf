"""``fleetwatch report RESULTS``: statistics, Table I (Markdown, LaTeX) and plots of a sweep."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

__all__ = ["register", "run_report_command"]

_EPILOG = """\
examples:
  fleetwatch report table1_10seeds.results
  fleetwatch report results/fleet-size --out docs/fleet-size-report

Writes summary.csv (mean, std, 95 % t CI of every metric per strategy and parameter
point), comparisons.csv (paired t-test and Wilcoxon signed-rank on common seeds),
table.md / table.tex (the paper's Table I), plots/*.png and report.md.
"""


def register(subparsers: Any) -> None:
    """Add the ``report`` sub-command to the CLI."""
    p = subparsers.add_parser(
        "report",
        help="statistics, tables and plots of a sweep's results",
        description=(
            "Mean and confidence interval of every metric per strategy and parameter point, "
            "paired comparisons on common seeds, Table I as Markdown and LaTeX, plots."
        ),
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("results", metavar="RESULTS", help="the --out folder of a fleetwatch sweep")
    p.add_argument("--out", metavar="DIR", help="report folder (default: RESULTS/report)")
    p.add_argument("--confidence", type=float, default=0.95, help="confidence level (default 0.95)")
    p.add_argument("--no-plots", action="store_true", help="tables only")
    p.set_defaults(func=run_report_command)


def run_report_command(args: argparse.Namespace) -> int:
    """Run ``fleetwatch report`` with parsed arguments; return the exit code."""
    from fleetwatch._errors import ConfigError
    from fleetwatch.experiments.report import build_report

    if not 0 < args.confidence < 1:
        raise ConfigError(f"--confidence {args.confidence} must be between 0 and 1, e.g. 0.95")
    out = Path(args.out) if args.out else Path(args.results) / "report"
    files = build_report(args.results, out, confidence=args.confidence, plots=not args.no_plots)
    print(files.table_md.read_text(encoding="utf-8"))
    print(f"report written to {files.report_md} ({len(files.plots)} plots)", file=sys.stderr)
    return 0
