"""Field metadata of the parameter dataclasses: defaults, ranges, choices, help text.

One convention shared by :mod:`fleetwatch.params` and
:mod:`fleetwatch.planner.options`: :func:`spec` declares a field with its checks, and
:func:`check_value` applies them (type, range, choices) with a one-line
:class:`~fleetwatch.ConfigError` naming the key.
"""

from __future__ import annotations

import tomllib
from dataclasses import field
from pathlib import Path
from typing import Any

from fleetwatch._errors import ConfigError

__all__ = ["check_value", "read_toml", "spec"]


def spec(
    default: Any,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    choices: tuple[str, ...] | None = None,
    doc: str = "",
    flag: str | None = None,
) -> Any:
    """A dataclass field with its checks and help text in the metadata.

    Parameters
    ----------
    default
        Default value (lists, tuples and dicts are copied per instance).
    lo, hi, lo_open
        Numeric range; ``lo_open`` makes the lower bound strict.
    choices
        Allowed string values.
    doc
        One-line help text (used by the command-line flags).
    flag
        Command-line flag name, if not derived from the field name.

    Returns
    -------
    dataclasses.Field
    """
    meta = {"lo": lo, "hi": hi, "lo_open": lo_open, "choices": choices, "doc": doc, "flag": flag}
    if isinstance(default, list | tuple | dict):
        return field(default_factory=lambda: type(default)(default), metadata=meta)
    return field(default=default, metadata=meta)


def check_value(key: str, hint: Any, value: Any, meta: Any, where: str) -> Any:
    """Check ``value`` against the field's type hint and metadata; return it normalised.

    Raises
    ------
    ConfigError
        Wrong type, out of range or not one of the choices (one line naming ``key``).
    """
    origin = getattr(hint, "__origin__", None)
    if hint is bool:
        ok = isinstance(value, bool)
    elif hint is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif hint is float:
        ok = isinstance(value, int | float) and not isinstance(value, bool)
        if ok:
            value = float(value)
    elif hint is str:
        ok = isinstance(value, str)
    elif origin in (list, tuple):
        item = getattr(hint, "__args__", (int,))[0]
        if item is str:
            ok = isinstance(value, list | tuple) and all(isinstance(x, str) for x in value)
        else:
            ok = isinstance(value, list | tuple) and all(
                isinstance(x, int) and not isinstance(x, bool) for x in value
            )
        value = origin(value) if ok else value
    else:  # pragma: no cover - all fields use the types above
        ok = True
    if not ok:
        tname = getattr(hint, "__name__", str(hint))
        raise ConfigError(f"{where}: {key} = {value!r} must be of type {tname}")
    lo, hi = meta.get("lo"), meta.get("hi")
    if (
        lo is not None
        and isinstance(value, int | float)
        and ((meta.get("lo_open") and not value > lo) or value < lo)
    ):
        rel = ">" if meta.get("lo_open") else "≥"
        raise ConfigError(f"{where}: {key} = {value!r} is out of range; it must be {rel} {lo}")
    if hi is not None and isinstance(value, int | float) and value > hi:
        raise ConfigError(f"{where}: {key} = {value!r} is out of range; it must be ≤ {hi}")
    choices = meta.get("choices")
    if choices and value not in choices:
        raise ConfigError(f"{where}: {key} = {value!r} is unknown; use one of {', '.join(choices)}")
    return value


def read_toml(path: str | Path, what: str, hint: str) -> tuple[Path, str, dict[str, Any]]:
    """Read a TOML file for a user: its path, text and data, or a one-line ConfigError.

    Parameters
    ----------
    path
        The file.
    what
        What the file is, for the messages (``"config file"``, ``"sweep file"``).
    hint
        What to give instead when the file is missing (``"the path of a TOML file"``).

    Raises
    ------
    ConfigError
        The file is missing, not UTF-8 or not TOML.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{what} {p} not found; give {hint}")
    try:
        text = p.read_text(encoding="utf-8")
        return p, text, tomllib.loads(text)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{what} {p} is not valid TOML ({exc}); fix the syntax") from None
