"""Tests of the package version: read from the installed metadata, one source of truth."""

from __future__ import annotations

import tomllib
from importlib import metadata
from pathlib import Path

import fleetwatch
from fleetwatch import _version

REPO = Path(__file__).resolve().parents[1]


def test_version_comes_from_metadata_or_the_source_tree_constant() -> None:
    """__version__ is the installed distribution's version; uninstalled, the source-tree constant."""
    try:
        expected = metadata.version("fleetwatch")
    except metadata.PackageNotFoundError:
        expected = _version._SOURCE_TREE_VERSION
    assert fleetwatch.__version__ == expected


def test_source_tree_constant_matches_pyproject() -> None:
    """The fallback constant is pyproject's version (the one place to bump, with it)."""
    project = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert project["version"] == _version._SOURCE_TREE_VERSION
