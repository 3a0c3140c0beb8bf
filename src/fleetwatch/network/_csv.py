"""Nodes/edges CSV pairs (internal; the format is in ``docs/networks.md``).

A pair is ``nodes.csv`` + ``edges.csv`` or ``X_nodes.csv`` + ``X_edges.csv``, given as
either file or as the folder holding exactly one pair. Either file may be gzip
compressed (``.csv.gz``); the built-in whole-city graph ships that way.
"""

from __future__ import annotations

import csv
import gzip
import math
import zlib
from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np
import numpy.typing as npt

from fleetwatch._errors import NetworkError
from fleetwatch.network._common import FILE_HINT, infer_column, parse_ids, project_lonlat
from fleetwatch.network.graph import RoadNetwork

__all__ = ["is_csv", "load_csv_pair", "pair_in_folder", "pair_of_file"]

_SUFFIXES = (".csv.gz", ".csv")


def is_csv(path: Path) -> bool:
    """True for a ``.csv`` or ``.csv.gz`` file name."""
    return path.name.lower().endswith(_SUFFIXES)


def _split_suffix(name: str) -> tuple[str, str]:
    """``"x_nodes.csv.gz"`` → ``("x_nodes", ".csv.gz")``."""
    low = name.lower()
    for suffix in _SUFFIXES:
        if low.endswith(suffix):
            return name[: -len(suffix)], name[-len(suffix) :]
    return name, ""


def pair_in_folder(folder: Path) -> tuple[Path, Path]:
    """The one CSV pair in ``folder`` (``nodes.csv``/``edges.csv`` or ``X_nodes.csv``/``X_edges.csv``)."""
    for suffix in _SUFFIXES:
        plain_nodes, plain_edges = folder / f"nodes{suffix}", folder / f"edges{suffix}"
        if plain_nodes.is_file() or plain_edges.is_file():
            return pair_of_file(plain_nodes if plain_nodes.is_file() else plain_edges)
    pairs: list[tuple[str, str]] = []
    for suffix in _SUFFIXES:
        for p in sorted(folder.glob(f"*_nodes{suffix}")):
            prefix = p.name[: -len(f"_nodes{suffix}")]
            if p.is_file() and (folder / f"{prefix}_edges{suffix}").is_file():
                pairs.append((prefix, suffix))
    if len(pairs) == 1:
        prefix, suffix = pairs[0]
        return folder / f"{prefix}_nodes{suffix}", folder / f"{prefix}_edges{suffix}"
    if not pairs:
        raise NetworkError(
            f"folder {folder} holds no nodes.csv/edges.csv or X_nodes.csv/X_edges.csv pair; {FILE_HINT}"
        )
    prefix, suffix = pairs[0]
    raise NetworkError(
        f"folder {folder} holds {len(pairs)} CSV pairs ({', '.join(p for p, _ in pairs)}); name one file, "
        f"e.g. --network {folder / (prefix + '_edges' + suffix)}"
    )


def pair_of_file(path: Path) -> tuple[Path, Path]:
    """The nodes and edges files of the pair ``path`` belongs to (both must exist)."""
    stem, suffix = _split_suffix(path.name)
    low = stem.lower()
    for mine, other in (("nodes", "edges"), ("edges", "nodes")):
        if low == mine or low.endswith("_" + mine):
            partner = path.with_name(stem[: len(stem) - len(mine)] + other + suffix)
            break
    else:
        raise NetworkError(
            f"cannot tell which file pairs with {path}; name the files nodes.csv/edges.csv "
            "or X_nodes.csv/X_edges.csv"
        )
    nodes, edges = (path, partner) if low.endswith("nodes") else (partner, path)
    for p in (path, partner):
        if not p.exists():
            which = "nodes" if p is nodes else "edges"
            raise NetworkError(
                f"{which} file {p} not found (a CSV network needs {nodes.name} and "
                f"{edges.name} side by side); check the path, or {FILE_HINT}"
            )
    return nodes, edges


def _open_text(path: Path) -> IO[str]:
    if path.name.lower().endswith(".gz"):
        return gzip.open(path, "rt", newline="", encoding="utf-8-sig")
    return path.open(newline="", encoding="utf-8-sig")


def _read_rows(path: Path, what: str) -> list[list[str]]:
    try:
        with _open_text(path) as fh:
            return list(csv.reader(fh))
    except UnicodeDecodeError:
        raise NetworkError(f"{what} file {path} is not UTF-8 text; save it as UTF-8 CSV") from None
    except csv.Error as exc:
        raise NetworkError(f"{what} file {path} is not valid CSV ({exc}); fix the file") from None
    except (OSError, EOFError, zlib.error) as exc:  # a damaged .gz (BadGzipFile is an OSError)
        raise NetworkError(f"{what} file {path} cannot be read ({exc}); fix or re-compress it") from None


Row = tuple[int, list[str]]
"""A CSV data row: its line number (for messages) and its stripped fields."""


def _read_table(path: Path, required: Sequence[Sequence[str]], what: str) -> tuple[list[str], list[Row]]:
    """Read a CSV file; return its lower-cased header and its numbered rows.

    ``required`` lists column groups; each group is a column and its accepted aliases.
    ``what`` is ``"nodes"`` or ``"edges"`` (for messages).
    """
    if not path.is_file():
        raise NetworkError(f"{what} file {path} not found; check the path, or {FILE_HINT}")
    rows = _read_rows(path, what)
    # Blank lines carry no data; keep the others' line numbers for messages.
    numbered = [(k, row) for k, row in enumerate(rows, start=1) if any(c.strip() for c in row)]
    columns = ",".join(g[0] for g in required)
    if not numbered:
        raise NetworkError(
            f"{what} file {path} is empty; it needs a header line ({columns}) and one row per {what[:-1]}"
        )
    # Header names go into messages: keep them on one line (a quoted name may hold a newline).
    header = [" ".join(c.split()).lower() for c in numbered[0][1]]
    for group in required:
        if not any(alias in header for alias in group):
            raise NetworkError(
                f"{what} file {path} has no column '{group[0]}' (columns: {', '.join(header)}); "
                f"the header must include {columns}"
            )
    if len(numbered) == 1:
        raise NetworkError(f"{what} file {path} has a header but no rows; add one row per {what[:-1]}")
    out: list[Row] = []
    width = len(header)
    for lineno, row in numbered[1:]:
        if len(row) != width:
            raise NetworkError(
                f"{what} file {path} line {lineno}: {len(row)} fields but the header has {width}; fix the row"
            )
        out.append((lineno, [c.strip() for c in row]))
    return header, out


def _col(header: list[str], *names: str) -> int:
    for n in names:
        if n in header:
            return header.index(n)
    return -1


def _floats(path: Path, rows: list[Row], col: int, name: str, *, positive: bool) -> npt.NDArray[np.float64]:
    out = np.empty(len(rows), dtype=np.float64)
    for k, (lineno, fields) in enumerate(rows):
        raw = fields[col]
        if not raw:
            raise NetworkError(f"{path} line {lineno}: column {name} is empty; give a number")
        try:
            val = float(raw)
        except ValueError:
            unit = " in metres" if positive else ""
            raise NetworkError(
                f"{path} line {lineno}: {name} {raw!r} is not a number; give {name}{unit}"
            ) from None
        if not math.isfinite(val) or (positive and val <= 0):
            need = "finite and positive (metres); fix or remove the edge" if positive else "finite"
            raise NetworkError(f"{path} line {lineno}: {name} {raw} must be {need}")
        out[k] = val
    return out


def load_csv_pair(
    nodes_path: Path, edges_path: Path, *, name: str | None = None, crs: str | None = None
) -> RoadNetwork:
    """Read a nodes/edges CSV pair and validate it (:meth:`RoadNetwork.from_edges`).

    Parameters
    ----------
    nodes_path, edges_path
        The two files (``.csv`` or ``.csv.gz``).
    name
        Name of the network; default: the pair's prefix (``X`` of ``X_nodes.csv``) or
        its folder's name.
    crs
        CRS of the ``x``/``y`` columns when known (the files do not say); ignored when
        the nodes give only ``lat``/``lon`` (they are projected to UTM).

    Returns
    -------
    RoadNetwork
    """
    nh, nrows = _read_table(nodes_path, [["id"]], "nodes")
    xy, projected_crs, node_attrs, used = _node_coordinates(nodes_path, nh, nrows)
    id_col = _col(nh, "id")
    node_ids = parse_ids([f[id_col] for _, f in nrows])
    node_attrs.update(
        {col: infer_column([f[c] for _, f in nrows]) for c, col in enumerate(nh) if c not in {id_col, *used}}
    )

    eh, erows = _read_table(edges_path, [["u"], ["v"], ["length_m", "length"]], "edges")
    iu, iv, il = _col(eh, "u"), _col(eh, "v"), _col(eh, "length_m", "length")
    length = _floats(edges_path, erows, il, eh[il], positive=True)
    eu, ev = _edge_ends(edges_path, erows, (iu, iv), node_ids, nodes_path.name)
    seg_attrs = {
        col: infer_column([f[c] for _, f in erows]) for c, col in enumerate(eh) if c not in (iu, iv, il)
    }
    return RoadNetwork.from_edges(
        node_ids,
        xy,
        eu,
        ev,
        length,
        seg_attrs=seg_attrs,
        node_attrs=node_attrs,
        name=name or _pair_name(nodes_path),
        crs=projected_crs or crs,
        source=str(edges_path),
    )


def _node_coordinates(
    path: Path, header: list[str], rows: list[Row]
) -> tuple[npt.NDArray[np.float64], str | None, dict[str, npt.NDArray[Any]], set[int]]:
    """Node coordinates in metres, their CRS, the lat/lon attributes and the columns used."""
    ix, iy = _col(header, "x"), _col(header, "y")
    ilat, ilon = _col(header, "lat", "latitude"), _col(header, "lon", "lng", "longitude")
    used = {c for c in (ix, iy, ilat, ilon) if c >= 0}
    attrs: dict[str, npt.NDArray[Any]] = {}
    if ix >= 0 and iy >= 0:
        xy = np.column_stack(
            [_floats(path, rows, ix, "x", positive=False), _floats(path, rows, iy, "y", positive=False)]
        )
        # With x/y given, lat/lon are mere attributes: no need to be complete.
        for attr, col in (("lat", ilat), ("lon", ilon)):
            if col >= 0:
                attrs[attr] = infer_column([f[col] for _, f in rows])
        return xy, None, attrs, used
    if ilat >= 0 and ilon >= 0:
        lat = _floats(path, rows, ilat, "lat", positive=False)
        lon = _floats(path, rows, ilon, "lon", positive=False)
        xy, crs = project_lonlat(lon, lat, f"{path} (lat/lon coordinates)")
        return xy, crs, {"lat": lat, "lon": lon}, used
    missing = "x" if ix < 0 else "y"
    raise NetworkError(
        f"nodes file {path} has no column '{missing}' (columns: {', '.join(header)}); "
        "the header must include id,x,y (metres) or id,lat,lon (degrees)"
    )


def _edge_ends(
    path: Path, rows: list[Row], cols: tuple[int, int], node_ids: npt.NDArray[Any], nodes_name: str
) -> tuple[npt.NDArray[Any], npt.NDArray[Any]]:
    """Edge end identifiers in the node ids' type; an unknown end names its line.

    :meth:`RoadNetwork.from_edges` checks the ends too, but it sees arrays and could
    not name the line.
    """
    known = set(node_ids.tolist())
    as_int = node_ids.dtype.kind == "i"
    ends: list[list[Any]] = [[], []]
    for lineno, fields in rows:
        for side, col in enumerate(cols):
            raw = fields[col]
            key: Any = _int_or_none(raw) if as_int else raw
            if key not in known:
                raise NetworkError(
                    f"{path} line {lineno}: edge names unknown node {raw!r}; add it to "
                    f"{nodes_name} or remove the edge"
                )
            ends[side].append(key)
    return np.asarray(ends[0], dtype=node_ids.dtype), np.asarray(ends[1], dtype=node_ids.dtype)


def _int_or_none(text: str) -> int | None:
    try:
        return int(text)
    except ValueError:
        return None


def _pair_name(nodes_path: Path) -> str:
    stem = _split_suffix(nodes_path.name)[0]
    stem = stem[: -len("nodes")].rstrip("_")
    return stem or nodes_path.resolve().parent.name or "network"
