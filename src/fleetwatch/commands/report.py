"""``fleetwatch report RESULTS``: statistics, Table I (Markdown, LaTeX) and plots of a sweep."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from fleetwatch.commands._paths import check_out_dir, staged_dir

__all__ = ["register", "run"]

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
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``fleetwatch report``: write the report folder's files (all or none); print Table I."""
    from fleetwatch._errors import ConfigError
    from fleetwatch.experiments.report import build_report
    from fleetwatch.experiments.store import load_results

    if not 0 < args.confidence < 1:
        raise ConfigError(f"--confidence {args.confidence} must be between 0 and 1, e.g. 0.95")
    results = load_results(args.results)
    out = check_out_dir(args.out if args.out else Path(args.results) / "report")
    with staged_dir(out) as tmp:
        files = build_report(results, tmp, confidence=args.confidence, plots=not args.no_plots)
        table = files.table_md.read_text(encoding="utf-8")
    print(table)
    print(f"report written to {out / files.report_md.name} ({len(files.plots)} plots)", file=sys.stderr)
    return 0
