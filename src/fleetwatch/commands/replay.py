"""``fleetwatch replay RUN_DIR``: one offline HTML page to replay a run in a browser."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from fleetwatch.commands._paths import check_out_file, staged_file

__all__ = ["register", "run"]


def register(subparsers: Any) -> None:
    """Add the ``replay`` sub-command to ``subparsers``."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "replay",
        help="write a self-contained HTML page that replays a run folder offline",
        description=(
            "Write one HTML file (no server, no internet) that replays a run folder: timeline "
            "slider, play/pause and speed, strategy switch, hover a drone for its state, "
            "battery and parcel, toggles for communication disks and segment ages."
        ),
    )
    p.add_argument("run_dir", metavar="RUN_DIR", help="run folder (the --out of fleetwatch run)")
    p.add_argument(
        "--out", metavar="FILE.html", default=None, help="output file (default: RUN_DIR/replay.html)"
    )
    p.add_argument(
        "--strategy",
        action="append",
        default=None,
        metavar="S",
        help="include only this strategy (repeatable; default: all)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``fleetwatch replay``: write the HTML page (whole, or not at all); print its path."""
    from fleetwatch.runfolder.read import load_run
    from fleetwatch.viz.replay import write_replay

    run_folder = load_run(args.run_dir)
    if args.strategy:
        for s in args.strategy:
            run_folder.strategy(s)  # a one-line error for an unknown name
    out = check_out_file(args.out if args.out else Path(args.run_dir) / "replay.html")
    with staged_file(out) as tmp:
        write_replay(run_folder, tmp, args.strategy)
    print(f"{out} ({out.stat().st_size / 1e6:.2f} MB)")
    return 0
