"""Sweep files: which runs an experiment is made of.

A sweep file is TOML with up to four parts::

    [sweep]
    name = "fleet-size"            # optional; default: the file name
    description = "..."            # optional
    base = "paper.toml"            # optional parameter file (relative to this file)

    [base]                         # optional overrides of the base parameters,
    network = "eixample"           # same layout as a ``fleetwatch run`` config
    [base.planner]
    planner = "fast"

    [grid]                         # cartesian product of the listed values
    strategy = ["decentralized", "centralized"]
    seeds = 10                     # seeds 0..9 (or a list: seeds = [0, 4, 7])
    fleet.n_drones = [10, 30, 100] # dotted parameter keys (quoted or not)

    [[points]]                     # optional explicit points, each crossed with [grid]
    planning.detour_alpha = 0.2
    [[points]]
    planning.detour_alpha = 0.3
    planning.comm_range_m = 500.0

Keys are the dotted names of :class:`~fleetwatch.params.Parameters` fields
(``fleet.n_drones``, ``planner.planner``, ``seed``, ``network``…) plus ``strategy``
and the ``seeds`` shorthand. Without a ``strategy`` key every strategy of the base
``simulation.strategies`` is run; without ``seed``/``seeds`` the base seed is used.

Every run is resolved to a full :class:`Parameters` (its ``simulation.strategies`` set to
the run's one strategy, so its config file reproduces exactly that run with
``fleetwatch run``) and identified by a stable hash of that config: the run id keys the
results store and makes a restarted sweep skip finished runs.
"""

from __future__ import annotations

import difflib
import hashlib
import itertools
import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fleetwatch._errors import ConfigError
from fleetwatch._fields import read_toml
from fleetwatch.params import STRATEGIES, Parameters

__all__ = [
    "RunSpec",
    "Sweep",
    "describe_point",
    "flatten",
    "load_sweep",
    "param_keys",
    "parse_sweep",
    "run_id",
]

_TOP_KEYS = ("sweep", "base", "grid", "points")
_SWEEP_KEYS = ("name", "description", "base")
# Keys that are not Parameters fields but are understood in [grid] and [[points]].
_EXTRA_KEYS = ("strategy", "seeds")


def flatten(data: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Flatten nested tables into dotted keys: ``{"fleet": {"n_drones": 3}}`` → ``{"fleet.n_drones": 3}``.

    Parameters
    ----------
    data
        Nested dictionaries (as read from TOML or :meth:`Parameters.to_dict`).
    prefix
        Prefix prepended to every key (used in recursion).

    Returns
    -------
    dict
        One entry per leaf value, in the order of ``data``.
    """
    out: dict[str, Any] = {}
    for key, value in data.items():
        full = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, prefix=f"{full}."))
        else:
            out[full] = value
    return out


def param_keys() -> tuple[str, ...]:
    """The dotted keys of every :class:`Parameters` field, in declaration order."""
    return tuple(flatten(Parameters().to_dict()))


def run_id(params: Parameters, strategy: str) -> str:
    """Stable identifier of a run: a hash of its resolved config and strategy.

    The hash is over canonical JSON (sorted keys), so it does not depend on how the
    sweep file spelled the point, on the order of its keys or on the machine.

    Parameters
    ----------
    params
        The run's resolved parameters.
    strategy
        The run's strategy.

    Returns
    -------
    str
        20 hexadecimal digits (80 bits of SHA-256).
    """
    blob = json.dumps(
        {"config": params.to_dict(), "strategy": strategy},
        sort_keys=True,
        separators=(",", ":"),
        ensure_ascii=True,
    )
    return hashlib.sha256(blob.encode("ascii")).hexdigest()[:20]


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep.

    Attributes
    ----------
    run_id
        Hash of the resolved config and strategy (see :func:`run_id`).
    strategy
        ``shortest``, ``distributed``, ``decentralized`` or ``centralized``.
    params
        The fully resolved parameters (seed included).
    point
        The swept values of this run (dotted key → value, with ``strategy`` and
        ``seed``), as given in the sweep file.
    sweep
        Name of the sweep the run belongs to.
    """

    run_id: str
    strategy: str
    params: Parameters
    point: dict[str, Any] = field(default_factory=dict)
    sweep: str = ""


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep file.

    Attributes
    ----------
    name, description
        From the ``[sweep]`` table.
    base
        The parameters every run starts from.
    runs
        Every run, in sweep order (points × grid, last grid key varying fastest),
        without duplicates.
    swept
        The keys that were given in ``[grid]`` or ``[[points]]`` (``seeds`` reported as
        ``seed``), in order of first appearance.
    source
        The sweep file's text (kept with the results for provenance).
    """

    name: str
    description: str
    base: Parameters
    runs: tuple[RunSpec, ...]
    swept: tuple[str, ...]
    source: str = ""


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file.

    Parameters
    ----------
    path
        The sweep TOML file.

    Returns
    -------
    Sweep
        The sweep with every run resolved.

    Raises
    ------
    ConfigError
        The file is missing or not TOML, or has an unknown key or a bad value.
    """
    p, text, data = read_toml(path, "sweep file", "the path of a SWEEP.toml file")
    return parse_sweep(data, where=str(p), root=p.parent, default_name=p.stem, source=text)


def parse_sweep(
    data: Mapping[str, Any],
    *,
    where: str = "sweep",
    root: str | Path = ".",
    default_name: str = "sweep",
    source: str = "",
) -> Sweep:
    """Build a :class:`Sweep` from the dictionaries of a sweep file.

    Parameters
    ----------
    data
        The parsed TOML.
    where
        Name used in error messages (the file path).
    root
        Folder that a relative ``[sweep] base`` path is relative to.
    default_name
        Sweep name when ``[sweep] name`` is absent.
    source
        Original text, stored with the results.

    Returns
    -------
    Sweep
        The validated sweep.
    """
    for key in data:
        if key not in _TOP_KEYS:
            raise ConfigError(
                f"{where}: unknown table or key {key!r}; a sweep file has {', '.join(_TOP_KEYS)}"
            )
    meta = _meta(data, where)
    name = meta.get("name", default_name)
    base = _base(data, meta, where, root)
    grid = data.get("grid", {})
    if not isinstance(grid, Mapping):
        raise ConfigError(f"{where}: [grid] must be a table of key = [values]")
    grid_flat = _normalise(flatten(grid), where, "[grid]", is_grid=True)
    points = _points(data, grid_flat, where)
    swept = dict.fromkeys(itertools.chain(*(p.keys() for p in points), grid_flat.keys()))
    return Sweep(
        name=name,
        description=meta.get("description", ""),
        base=base,
        runs=_runs(base, points, grid_flat, where, name, numbered=bool(data.get("points"))),
        swept=tuple(swept),
        source=source,
    )


def _meta(data: Mapping[str, Any], where: str) -> Mapping[str, str]:
    """The checked ``[sweep]`` table."""
    meta = data.get("sweep", {})
    if not isinstance(meta, Mapping):
        raise ConfigError(f"{where}: [sweep] must be a table")
    for key in meta:
        if key not in _SWEEP_KEYS:
            raise ConfigError(f"{where}: unknown key 'sweep.{key}'; valid keys: {', '.join(_SWEEP_KEYS)}")
        if not isinstance(meta[key], str):
            raise ConfigError(f"{where}: sweep.{key} must be a string")
    return meta


def _base(data: Mapping[str, Any], meta: Mapping[str, str], where: str, root: str | Path) -> Parameters:
    """The base parameters: ``[sweep] base`` file (or the defaults) with ``[base]`` applied."""
    base = Parameters.from_toml(Path(root) / meta["base"]) if "base" in meta else Parameters()
    base_table = data.get("base", {})
    if not isinstance(base_table, Mapping):
        raise ConfigError(f"{where}: [base] must be a table of parameters")
    if not base_table:
        return base
    overrides = flatten(base_table)
    for key in overrides:
        _check_key(key, where, "[base]", allow_extra=False)
    return _resolve(base, overrides, where, "[base]")


def _points(data: Mapping[str, Any], grid_flat: Mapping[str, list[Any]], where: str) -> list[dict[str, Any]]:
    """The ``[[points]]`` as single values (one empty point when there are none)."""
    raw_points = data.get("points", [])
    if not isinstance(raw_points, list) or not all(isinstance(x, Mapping) for x in raw_points):
        raise ConfigError(f"{where}: points must be an array of tables ([[points]])")
    points = []
    for i, raw in enumerate(raw_points):
        flat = _normalise(
            {k: [v] for k, v in flatten(raw).items()}, where, f"[[points]] #{i + 1}", is_grid=False
        )
        clash = sorted(set(flat) & set(grid_flat))
        if clash:
            raise ConfigError(
                f"{where}: {clash[0]!r} is in both [grid] and [[points]] #{i + 1}; keep it in one"
            )
        points.append({k: v[0] for k, v in flat.items()})
    return points or [{}]


def _runs(
    base: Parameters,
    points: Sequence[Mapping[str, Any]],
    grid_flat: Mapping[str, list[Any]],
    where: str,
    name: str,
    *,
    numbered: bool,
) -> tuple[RunSpec, ...]:
    """Points × grid (last grid key fastest), each configuration once."""
    grid_keys = list(grid_flat)
    runs: dict[str, RunSpec] = {}
    for i, point in enumerate(points):
        label = f"[[points]] #{i + 1}" if numbered else "[grid]"
        for combo in itertools.product(*(grid_flat[k] for k in grid_keys)):
            values = {**point, **dict(zip(grid_keys, combo, strict=True))}
            for spec in _expand(base, values, where, label, name):
                runs.setdefault(spec.run_id, spec)
    return tuple(runs.values())


def _expand(
    base: Parameters, values: Mapping[str, Any], where: str, label: str, name: str
) -> Iterable[RunSpec]:
    """Resolve one sweep point into one run per strategy."""
    values = dict(values)
    strategies = [values.pop("strategy")] if "strategy" in values else list(base.simulation.strategies)
    for strategy in strategies:
        changes = {**values, "simulation.strategies": [strategy]}
        params = _resolve(base, changes, where, label)
        point = {"strategy": strategy, **values}
        point.setdefault("seed", params.seed)
        yield RunSpec(
            run_id=run_id(params, strategy),
            strategy=strategy,
            params=params,
            point=point,
            sweep=name,
        )


def _resolve(base: Parameters, changes: Mapping[str, Any], where: str, label: str) -> Parameters:
    try:
        return base.replace(**changes)
    except ConfigError as exc:
        msg = str(exc)
        if msg.startswith("config: "):
            msg = msg[len("config: ") :]
        shown = ", ".join(f"{k}={v!r}" for k, v in changes.items() if k != "simulation.strategies")
        raise ConfigError(f"{where}: {label} ({shown}): {msg}") from None


def _check_key(key: str, where: str, label: str, *, allow_extra: bool) -> None:
    valid = param_keys()
    if key in valid or (allow_extra and key in _EXTRA_KEYS):
        return
    choices = list(valid) + (list(_EXTRA_KEYS) if allow_extra else [])
    close = difflib.get_close_matches(key, choices, n=1)
    hint = f"did you mean {close[0]!r}?" if close else "use dotted parameter keys like fleet.n_drones"
    raise ConfigError(f"{where}: unknown key {key!r} in {label}; {hint}")


def _normalise(flat: Mapping[str, Any], where: str, label: str, *, is_grid: bool) -> dict[str, list[Any]]:
    """Check keys and turn the ``seeds`` shorthand into ``seed`` values."""
    out: dict[str, list[Any]] = {}
    for key, values in flat.items():
        _check_key(key, where, label, allow_extra=True)
        if key == "simulation.strategies":
            raise ConfigError(
                f"{where}: sweep 'strategy' instead of simulation.strategies in {label}; "
                'e.g. strategy = ["decentralized", "centralized"]'
            )
        if key == "seeds":
            if "seed" in flat:
                raise ConfigError(f"{where}: {label} has both seed and seeds; keep one")
            raw = values[0] if not is_grid else values
            if isinstance(raw, int) and not isinstance(raw, bool):
                if raw < 1:
                    raise ConfigError(f"{where}: seeds = {raw} in {label} must be ≥ 1")
                seeds: list[Any] = list(range(raw))
            elif isinstance(raw, list):
                seeds = list(raw)
            else:
                raise ConfigError(
                    f"{where}: seeds in {label} must be a count (seeds = 10) or a list of seeds"
                )
            if not is_grid and len(seeds) != 1:
                raise ConfigError(
                    f"{where}: a point takes one seed; put several seeds in [grid] (seeds = ...)"
                )
            out["seed"] = seeds
            continue
        if not isinstance(values, list) or not values:
            raise ConfigError(
                f"{where}: {key} in {label} must be a non-empty list of values, e.g. {key} = [1, 2]"
            )
        if key == "strategy":
            for s in values:
                if s not in STRATEGIES:
                    raise ConfigError(
                        f"{where}: unknown strategy {s!r} in {label}; use {', '.join(STRATEGIES)}"
                    )
        out[key] = list(values)
    return out


def describe_point(point: Mapping[str, Any], keys: Sequence[str]) -> str:
    """``key=value`` text of the given keys of a point (for logs and labels)."""
    return ", ".join(f"{k}={point[k]}" for k in keys if k in point)
