"""Options shared by several sub-commands (one wording for every command)."""

from __future__ import annotations

import argparse

__all__ = ["NETWORK_HELP", "add_network_option"]

NETWORK_HELP = (
    "road network: eixample (built-in, synthetic; default), a nodes/edges CSV pair "
    "(either file, or the folder holding it), a .graphml or .osm file, or place:QUERY "
    "(OpenStreetMap, needs fleetwatch[osm])"
)


def add_network_option(
    parser: argparse.ArgumentParser, *, default: str | None = "eixample", note: str = ""
) -> None:
    """Add the shared ``--network SPEC`` option to ``parser``.

    Parameters
    ----------
    parser
        The sub-command's parser.
    default
        Default spec; ``None`` when another source (a config file) decides.
    note
        Words appended to the shared help, e.g. ``"; overrides the config"``.
    """
    parser.add_argument("--network", metavar="SPEC", default=default, help=NETWORK_HELP + note)
