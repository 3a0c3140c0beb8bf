"""Locate and run the Eclipse SUMO tools shipped in the ``eclipse-sumo`` wheel (internal).

Every SUMO binary is found through the ``sumo`` Python package (``sumo.SUMO_HOME``), so
nothing depends on a system-wide install or on ``$PATH``. A missing extra is a one-line
:class:`~fleetwatch._errors.MissingExtraError`; a tool that fails is a one-line
:class:`TrafficError` with the tail of its own message.
"""

from __future__ import annotations

import subprocess
from collections.abc import Sequence
from pathlib import Path

from fleetwatch._errors import FleetwatchError, MissingExtraError

__all__ = ["TrafficError", "run_tool", "sumo_home", "sumo_version", "tool_path"]


class TrafficError(FleetwatchError):
    """A traffic input is malformed, or a SUMO tool failed."""


def sumo_home() -> Path:
    """The ``SUMO_HOME`` of the installed ``eclipse-sumo`` wheel.

    Raises
    ------
    MissingExtraError
        The ``traffic`` extra is not installed.
    """
    try:
        import sumo
    except ImportError:
        raise MissingExtraError("traffic simulation with Eclipse SUMO", "traffic") from None
    return Path(sumo.SUMO_HOME)


def tool_path(name: str) -> Path:
    """Path of the SUMO binary ``name`` (``sumo``, ``netconvert``, ``duarouter``)."""
    path = sumo_home() / "bin" / name
    if not path.is_file():
        raise MissingExtraError(f"the SUMO tool {name!r} (not found in {path.parent})", "traffic")
    return path


def run_tool(name: str, args: Sequence[str], *, cwd: Path | None = None) -> str:
    """Run SUMO tool ``name`` with ``args``; return its standard output.

    Raises
    ------
    TrafficError
        The tool exits with a non-zero status (the message quotes its last error line).
    """
    cmd = [str(tool_path(name)), *args]
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        lines = [ln for ln in (proc.stderr + proc.stdout).splitlines() if ln.strip()]
        errors = [ln for ln in lines if "error" in ln.lower()] or lines or ["no output"]
        raise TrafficError(f"{name} failed (exit {proc.returncode}): {errors[-1].strip()}")
    return proc.stdout


def sumo_version() -> str:
    """Version line of the installed ``sumo`` binary (e.g. ``Eclipse SUMO sumo 1.28.0``)."""
    return run_tool("sumo", ["--version"]).splitlines()[0].strip()
