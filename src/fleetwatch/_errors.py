"""Named exceptions and warnings.

Every error a user can cause derives from :class:`FleetwatchError`; its message is one
line that names the problem and the way out. The command line prints it without a
traceback and exits with code 2.
"""

from __future__ import annotations

__all__ = [
    "ConfigError",
    "FleetwatchError",
    "FleetwatchWarning",
    "MissingExtraError",
    "NetworkError",
    "NetworkWarning",
    "PlanningError",
    "RunFolderError",
]


class FleetwatchError(Exception):
    """Base class of user-facing errors (bad input, bad options)."""


class NetworkError(FleetwatchError):
    """A road network cannot be read or is unusable."""


class ConfigError(FleetwatchError):
    """A parameter file or option has an unknown key or a bad value."""


class PlanningError(FleetwatchError):
    """A planning instance is malformed."""


class RunFolderError(FleetwatchError):
    """A run folder is missing, incomplete, inconsistent or of an unknown format version."""


class MissingExtraError(FleetwatchError):
    """An optional dependency (an extra) is needed but not installed."""

    def __init__(self, what: str, extra: str) -> None:
        super().__init__(
            f"{what} needs the optional '{extra}' dependencies; "
            f"install them with: pip install 'fleetwatch[{extra}]'"
        )


class FleetwatchWarning(UserWarning):
    """Base class of warnings fleetwatch emits (printed as one line by the CLI)."""


class NetworkWarning(FleetwatchWarning):
    """A road network was repaired on load (components dropped, duplicates collapsed)."""
