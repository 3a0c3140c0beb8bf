"""Checks of output paths before the work starts, and outputs that appear whole or not at all.

A command checks its ``--out`` before a slow simulation, so a bad name fails at once
with one line. Outputs are written under a temporary name and moved into place on
success: an interrupted or failed command leaves no half-written file behind.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from fleetwatch._errors import ConfigError

__all__ = ["check_out_dir", "check_out_file", "staged_dir", "staged_file"]


def _writable_ancestor(path: Path, flag: str) -> None:
    """The nearest existing ancestor of ``path`` must be a folder we may write in."""
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise ConfigError(f"{flag} {path}: {parent} is a file, not a folder; choose another location")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(
            f"{flag} {path}: cannot write in {parent} (permission denied); choose another location"
        )


def check_out_dir(path: str | Path, flag: str = "--out") -> Path:
    """Return ``path`` as a :class:`~pathlib.Path` if a folder can be written there.

    Parameters
    ----------
    path
        The output folder (new or existing).
    flag
        The option that named it, for the message.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ConfigError
        ``path`` is a file, lies below a file, or cannot be written.
    """
    p = Path(path)
    if p.exists():
        if not p.is_dir():
            raise ConfigError(f"{flag} {p} is a file; give a folder name (a new or an existing folder)")
        if not os.access(p, os.W_OK | os.X_OK):
            raise ConfigError(f"{flag} {p}: cannot write in this folder (permission denied); choose another")
        return p
    _writable_ancestor(p, flag)
    return p


def check_out_file(path: str | Path, flag: str = "--out") -> Path:
    """Return ``path`` as a :class:`~pathlib.Path` if a file can be written there.

    Parameters
    ----------
    path
        The output file (new, or an existing file that is replaced).
    flag
        The option that named it, for the message.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ConfigError
        ``path`` is a folder, lies below a file, or cannot be written.
    """
    p = Path(path)
    if p.is_dir():
        raise ConfigError(f"{flag} {p} is a folder; give a file name, e.g. {p / 'out'}")
    if p.parent.exists():
        if not p.parent.is_dir():
            raise ConfigError(f"{flag} {p}: {p.parent} is a file, not a folder; choose another location")
        if not os.access(p.parent, os.W_OK | os.X_OK):
            raise ConfigError(
                f"{flag} {p}: cannot write in {p.parent} (permission denied); choose another location"
            )
        return p
    _writable_ancestor(p, flag)
    return p


def _made_parents(path: Path) -> list[Path]:
    """Create the missing parents of ``path``; return them, deepest first."""
    made: list[Path] = []
    parent = path.parent
    while not parent.exists():
        made.append(parent)
        parent = parent.parent
    path.parent.mkdir(parents=True, exist_ok=True)
    return made


def _remove_empty(folders: list[Path]) -> None:
    for d in folders:
        try:
            d.rmdir()
        except OSError:  # not empty (someone else wrote there) or already gone
            return


@contextmanager
def staged_file(path: Path) -> Iterator[Path]:
    """Yield a temporary file name beside ``path``; rename it to ``path`` on success.

    The temporary name keeps the suffix (writers choose the format by it). On an error
    or an interrupt the temporary file, and any folder made for it, are removed.
    """
    made = _made_parents(path)
    tmp = path.with_name(f".{path.stem}.partial-{os.getpid()}{path.suffix}")
    ok = False
    try:
        yield tmp
        tmp.replace(path)
        ok = True
    finally:
        tmp.unlink(missing_ok=True)
        if not ok:
            _remove_empty(made)


@contextmanager
def staged_dir(path: Path) -> Iterator[Path]:
    """Yield an empty temporary folder; on success move its entries into ``path``.

    The temporary folder lies inside ``path`` (so every move is a rename on one file
    system); an entry of ``path`` with the name of a new one is replaced, other entries
    are kept. On an error or an interrupt nothing of ``path`` changes, and a ``path``
    (or parent) created for the output is removed again.
    """
    made = [path, *_made_parents(path)] if not path.exists() else []
    path.mkdir(exist_ok=True)
    tmp = path / f".partial-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    ok = False
    try:
        yield tmp
        for entry in sorted(tmp.iterdir()):
            dest = path / entry.name
            if dest.is_dir() and not dest.is_symlink():
                shutil.rmtree(dest)
            entry.replace(dest)
        ok = True
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        if not ok:
            _remove_empty(made)
