"""The ``fleetwatch`` command line.

Each sub-command lives in its own module under :mod:`fleetwatch.commands` and exposes
``register(subparsers)``, which adds its parser and sets ``run(args) -> int`` as the
function to call; :func:`main` wires them up. What the user sees when things go wrong:

- a user error (:class:`~fleetwatch.FleetwatchError`), a usage error (an unknown
  option, a bad option value) or an operating-system error on a file
  (:class:`OSError`): one line ``fleetwatch: error: …``, exit code 2;
- Ctrl-C (SIGINT) or SIGTERM: one line ``fleetwatch: interrupted``, exit code 130 or
  143 (128 + the signal number, as a shell reports a process ended by the signal);
  commands write their outputs under temporary names, so nothing half-written is left;
- any other exception is a bug: one line ``fleetwatch: internal error: …``, exit code
  1; set ``FLEETWATCH_TRACEBACK=1`` to see the traceback.

Fleetwatch warnings are printed as one line each.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import warnings
from collections.abc import Sequence
from typing import Any, NoReturn

from fleetwatch._errors import FleetwatchError, FleetwatchWarning
from fleetwatch._signals import Terminated, sigterm_raises
from fleetwatch.commands import animate, network, plan, plot, replay, report, run, sweep, traffic

__all__ = ["build_parser", "main"]

# Sub-command modules, in the order --help lists them.
_COMMANDS = (run, network, plan, plot, animate, replay, sweep, report, traffic)

EXIT_USER_ERROR = 2
EXIT_INTERNAL_ERROR = 1


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line, like every other error."""

    def error(self, message: str) -> NoReturn:
        """Print ``fleetwatch: error: <command>: <message>`` and exit with code 2."""
        where = self.prog.removeprefix("fleetwatch").strip()
        prefix = f"{where}: " if where else ""
        self.exit(EXIT_USER_ERROR, f"fleetwatch: error: {prefix}{message}; see {self.prog} --help\n")


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser with every sub-command."""
    from fleetwatch import __version__

    # Sub-parsers are made with the parent's class, so every level gets one-line errors.
    parser = _Parser(
        prog="fleetwatch",
        description=(
            "Delivery drones that monitor city traffic on the way: cooperative detour "
            "planning ('meet and merge') on a road network."
        ),
    )
    parser.add_argument("--version", action="version", version=f"fleetwatch {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in _COMMANDS:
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


def _os_error_text(exc: OSError) -> str:
    what = exc.strerror or str(exc) or type(exc).__name__
    return f"{what}: {exc.filename}" if exc.filename else what


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code.

    Parameters
    ----------
    argv
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        0 ok, 1 a run failed (sweep) or an internal error, 2 a user error, 130 / 143
        interrupted by SIGINT / SIGTERM.
    """
    try:
        with sigterm_raises():
            return _dispatch(argv)
    except Terminated:
        print("fleetwatch: interrupted", file=sys.stderr)
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        print("fleetwatch: interrupted", file=sys.stderr)
        return 128 + signal.SIGINT


def _dispatch(argv: Sequence[str] | None) -> int:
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
            return EXIT_USER_ERROR
        except OSError as exc:
            print(f"fleetwatch: error: {_os_error_text(exc)}", file=sys.stderr)
            return EXIT_USER_ERROR
        except Exception as exc:
            if os.environ.get("FLEETWATCH_TRACEBACK"):
                raise
            print(
                f"fleetwatch: internal error: {_first_line(exc)} (a bug: please report it; "
                "FLEETWATCH_TRACEBACK=1 shows the traceback)",
                file=sys.stderr,
            )
            return EXIT_INTERNAL_ERROR


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
