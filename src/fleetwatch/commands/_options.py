"""Options shared by several sub-commands, so that every command words them alike.

- ``--network SPEC``: :func:`add_network_option` (one help text, :data:`NETWORK_HELP`).
- The planner options: :func:`add_planner_flags` adds one flag per field of
  :class:`~fleetwatch.planner.PlannerOptions` (name, choices, type and help from the
  field's metadata; nested :class:`~fleetwatch.planner.MilpSettings` fields get a
  ``--milp-`` prefix), and :func:`planner_options_from_args` turns the parsed flags back
  into an options object on top of a base (the library defaults, or a run's
  ``[planner]`` section). Every command that plans uses the pair, so a new option
  appears on every command at once.
"""

from __future__ import annotations

import argparse
import dataclasses
from dataclasses import fields, replace
from typing import Any, get_type_hints

from fleetwatch.planner.options import PlannerOptions

__all__ = [
    "DEFAULT_NETWORK",
    "NETWORK_HELP",
    "add_network_option",
    "add_planner_flags",
    "planner_options_from_args",
]

_DEST = "planner_opt__"


def _flags(cls: type, prefix: str = "") -> list[tuple[str, str, Any, Any]]:
    """``(path, flag, type hint, field)`` for every leaf field of ``cls``."""
    out = []
    hints = get_type_hints(cls)
    for f in fields(cls):
        hint = hints[f.name]
        if dataclasses.is_dataclass(hint):
            out.extend(_flags(hint, f"{prefix}{f.name}."))  # type: ignore[arg-type]
            continue
        flag = f.metadata.get("flag") or "--" + (prefix.replace(".", "-") + f.name).replace("_", "-")
        out.append((prefix + f.name, flag, hint, f))
    return out


def add_planner_flags(parser: argparse.ArgumentParser | Any) -> None:
    """Add a flag for every planner option to ``parser`` (or an argument group).

    Unset flags stay ``None`` and keep the base's value in
    :func:`planner_options_from_args`; the help text shows the library default.
    """
    defaults = PlannerOptions()
    for path, flag, hint, f in _flags(PlannerOptions):
        default: Any = defaults
        for part in path.split("."):
            default = getattr(default, part)
        doc = f.metadata.get("doc", "")
        kw: dict[str, Any] = {"dest": _DEST + path.replace(".", "__"), "default": None}
        if hint is bool:
            kw["action"] = argparse.BooleanOptionalAction
            kw["help"] = f"{doc} (default: {'on' if default else 'off'})"
        elif getattr(hint, "__origin__", None) is tuple:
            kw["action"] = "append"
            kw["metavar"] = "NAME=VALUE"
            kw["help"] = doc
        else:
            kw["type"] = hint
            if f.metadata.get("choices"):
                kw["choices"] = f.metadata["choices"]
            else:
                kw["metavar"] = "S" if path.endswith("_s") else "N" if hint is int else "X"
            kw["help"] = f"{doc} (default: {default})"
        parser.add_argument(flag, **kw)


def planner_options_from_args(args: argparse.Namespace, base: PlannerOptions | None = None) -> PlannerOptions:
    """The options of ``base`` (default: the library's) with the flags given in ``args``.

    Raises
    ------
    ConfigError
        A flag's value is out of range (one line naming the option).
    """
    opts = base or PlannerOptions()
    top: dict[str, Any] = {}
    nested: dict[str, dict[str, Any]] = {}
    for path, _, _, _ in _flags(PlannerOptions):
        value = getattr(args, _DEST + path.replace(".", "__"), None)
        if value is None:
            continue
        if "." in path:
            head, name = path.split(".", 1)
            nested.setdefault(head, {})[name] = tuple(value) if isinstance(value, list) else value
        else:
            top[path] = value
    for head, changes in nested.items():
        top[head] = replace(getattr(opts, head), **changes)
    return replace(opts, **top)


DEFAULT_NETWORK = "barcelona-eixample"
"""= :data:`fleetwatch.network.DEFAULT_NETWORK`, written out so that building the parser
does not import numpy/scipy (a test checks the two agree)."""

NETWORK_HELP = (
    "road network: barcelona-eixample (built-in, real; default), barcelona-city (built-in, "
    "real), eixample or eixample-synthetic (built-in, synthetic grid), a nodes/edges CSV pair "
    "(either file, or the folder holding it), a .graphml or .osm file, or place:QUERY "
    "(OpenStreetMap, needs fleetwatch[osm])"
)


def add_network_option(
    parser: argparse.ArgumentParser, *, default: str | None = DEFAULT_NETWORK, note: str = ""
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
