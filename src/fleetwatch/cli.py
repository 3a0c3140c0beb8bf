"""The ``fleetwatch`` command line.

Each sub-command lives in its own module under :mod:`fleetwatch.commands` and exposes
``register(subparsers)``; :func:`main` wires them up. Every user error
(:class:`~fleetwatch.FleetwatchError`) is printed as one line, ``fleetwatch: error: …``,
with exit code 2 and no traceback; fleetwatch warnings are printed as one line each.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from collections.abc import Sequence
from typing import Any

from fleetwatch._errors import FleetwatchError, FleetwatchWarning

__all__ = ["build_parser", "main"]

# Sub-command modules, in the order --help lists them.
_COMMANDS = ("run", "network", "plan", "plot", "animate", "replay", "sweep", "report", "traffic")


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser with every available sub-command."""
    from fleetwatch import __version__

    parser = argparse.ArgumentParser(
        prog="fleetwatch",
        description=(
            "Delivery drones that monitor city traffic on the way: cooperative detour "
            "planning ('meet and merge') on a road network."
        ),
    )
    parser.add_argument("--version", action="version", version=f"fleetwatch {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _COMMANDS:
        try:
            module = importlib.import_module(f"fleetwatch.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"fleetwatch.commands.{name}":
                continue  # command not built yet
            raise
        module.register(sub)
    return parser


def _show_warning(
    message: Any,
    category: Any,
    filename: str,
    lineno: int,
    file: Any = None,
    line: str | None = None,
) -> None:
    if issubclass(category, FleetwatchWarning):
        print(f"fleetwatch: warning: {message}", file=sys.stderr)
    else:
        print(
            warnings.formatwarning(message, category, filename, lineno, line),
            file=sys.stderr,
            end="",
        )


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (0 ok, 2 user error)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    with warnings.catch_warnings():
        warnings.simplefilter("always", FleetwatchWarning)
        warnings.showwarning = _show_warning
        try:
            return int(args.func(args) or 0)
        except FleetwatchError as exc:
            print(f"fleetwatch: error: {exc}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("fleetwatch: interrupted", file=sys.stderr)
            return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
