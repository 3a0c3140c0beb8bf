"""The package version, read from the installed distribution's metadata."""

from __future__ import annotations

from importlib import metadata

__all__ = ["__version__"]

_SOURCE_TREE_VERSION = "0.1.0"
"""Used only when fleetwatch runs from a source tree that is not installed (PYTHONPATH)."""

try:
    __version__ = metadata.version("fleetwatch")
except metadata.PackageNotFoundError:
    __version__ = _SOURCE_TREE_VERSION
