"""``fleetwatch animate RUN_DIR``: a video of one strategy of a run folder."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from fleetwatch._errors import ConfigError
from fleetwatch.commands._paths import check_out_file, staged_file

__all__ = ["register", "run"]


def register(subparsers: Any) -> None:
    """Add the ``animate`` sub-command to ``subparsers``."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "animate",
        help="write an MP4 or GIF of the drones of one strategy of a run folder",
        description=(
            "Animate one strategy of a run folder: drones moving along the streets with their "
            "communication disks, merging clusters highlighted, segments fading with age, a "
            "clock and the running information gain. MP4 needs the 'viz' extra "
            "(imageio-ffmpeg); GIF works without it."
        ),
    )
    p.add_argument("run_dir", metavar="RUN_DIR", help="run folder (the --out of fleetwatch run)")
    p.add_argument("--strategy", default=None, help="strategy (default: decentralized if present)")
    p.add_argument(
        "--out",
        metavar="FILE",
        default=None,
        help="FILE.mp4 or FILE.gif (default: RUN_DIR/<strategy>.mp4, .gif without ffmpeg)",
    )
    p.add_argument("--fps", type=int, default=10, help="frames per second (default 10)")
    p.add_argument(
        "--speed", type=float, default=30.0, help="simulated seconds per video second (default 30)"
    )
    p.add_argument(
        "--max-frames",
        type=int,
        default=600,
        help="at most this many frames; a longer run plays faster (default 600)",
    )
    p.add_argument("--dpi", type=int, default=100, help="resolution (default 100)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``fleetwatch animate``: write the video (whole, or not at all); print its path."""
    import importlib.util

    import matplotlib

    matplotlib.use("Agg")
    from fleetwatch.runfolder.read import load_run
    from fleetwatch.viz.animate import animate_run

    run_folder = load_run(args.run_dir)
    sr = run_folder.strategy(args.strategy)
    if args.out:
        out = Path(args.out)
    else:
        ext = ".mp4" if importlib.util.find_spec("imageio_ffmpeg") else ".gif"
        out = Path(args.run_dir) / f"{sr.name}{ext}"
    out = check_out_file(out)
    if out.suffix.lower() not in (".mp4", ".gif"):
        # Checked here: the writer sees only the temporary name.
        raise ConfigError(f"animation file {out.name!r} must end in .mp4 or .gif")
    with staged_file(out) as tmp:
        animate_run(
            run_folder,
            tmp,
            strategy=sr.name,
            fps=args.fps,
            speed=args.speed,
            max_frames=args.max_frames,
            dpi=args.dpi,
            progress=not args.no_progress,
        )
    print(out)
    return 0
