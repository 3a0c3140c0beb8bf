"""Helpers shared by the network readers: identifiers, attribute columns, projection (internal)."""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from fleetwatch._errors import MissingExtraError, NetworkError

__all__ = [
    "FILE_HINT",
    "crs_text",
    "first_line",
    "infer_column",
    "is_geographic",
    "parse_ids",
    "project_lonlat",
    "require_file",
]

FILE_HINT = (
    "use --network path/to/edges.csv (a nodes/edges CSV pair), a .graphml file, a .osm file "
    "or a built-in network (barcelona-eixample, barcelona-city, eixample)"
)


def first_line(exc: BaseException) -> str:
    """The first line of an exception's message (its type name when it has none)."""
    text = str(exc)
    return text.splitlines()[0] if text.strip() else type(exc).__name__


def require_file(path: Path) -> None:
    """Raise a one-line :class:`NetworkError` unless ``path`` is a non-empty file."""
    if not path.exists():
        raise NetworkError(f"network file {path} not found; check the path, or {FILE_HINT}")
    if not path.is_file():
        raise NetworkError(f"{path} is not a file; give a network file or a folder with a CSV pair")
    if path.stat().st_size == 0:
        raise NetworkError(f"network file {path} is empty; give a file with nodes and edges")


def parse_ids(values: Sequence[str]) -> npt.NDArray[Any]:
    """Identifiers: integers when every one is an integer, else strings."""
    try:
        return np.array([int(v) for v in values], dtype=np.int64)
    except (ValueError, OverflowError):
        return np.array(list(values), dtype=str)


def infer_column(values: Sequence[Any]) -> npt.NDArray[Any]:
    """Attribute column: int64 if all integers, float64 if all numbers, else strings."""
    texts = ["" if v is None else str(v) for v in values]
    for kind in (int, float):
        try:
            # int64 overflow (a 20-digit id) surfaces in np.array, not in int().
            return np.array([kind(t) for t in texts], dtype=np.int64 if kind is int else np.float64)
        except (ValueError, OverflowError):
            continue
    return np.array(texts, dtype=object)


def _utm_epsg(lon: npt.NDArray[np.float64], lat: npt.NDArray[np.float64]) -> int:
    """EPSG code of the WGS84 UTM zone holding the points' mean position."""
    lon0, lat0 = float(np.mean(lon)), float(np.mean(lat))
    zone = min(60, max(1, math.floor((lon0 + 180.0) / 6.0) + 1))
    return (32600 if lat0 >= 0 else 32700) + zone


def project_lonlat(
    lon: npt.NDArray[np.float64], lat: npt.NDArray[np.float64], what: str
) -> tuple[npt.NDArray[np.float64], str]:
    """Project WGS84 lon/lat to the local UTM zone; return ``(xy, crs)``."""
    if np.any(np.abs(lat) > 90) or np.any(np.abs(lon) > 180):
        raise NetworkError(f"{what}: latitudes/longitudes out of range; give WGS84 degrees")
    try:
        from pyproj import Transformer
    except ImportError:
        raise MissingExtraError(f"projecting {what} to metres", "osm") from None
    epsg = _utm_epsg(lon, lat)
    tr = Transformer.from_crs("EPSG:4326", f"EPSG:{epsg}", always_xy=True)
    x, y = tr.transform(np.asarray(lon, dtype=np.float64), np.asarray(lat, dtype=np.float64))
    return np.column_stack([np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)]), f"EPSG:{epsg}"


def crs_text(crs: Any) -> str | None:
    if crs is None or crs == "":
        return None
    to_epsg = getattr(crs, "to_epsg", None)
    if callable(to_epsg):
        code = to_epsg()
        return f"EPSG:{code}" if code else str(crs.to_string())
    text = str(crs).strip()
    m = re.fullmatch(r"(?i)epsg:(\d+)", text)
    return f"EPSG:{m.group(1)}" if m else text


def is_geographic(crs: str, where: str) -> bool:
    try:
        from pyproj import CRS
    except ImportError:
        # Without pyproj recognise the usual lat/lon spellings; treat anything else as
        # projected metres (projecting needs pyproj anyway).
        low = crs.lower().replace(" ", "")
        return low in ("epsg:4326", "wgs84", "ogc:crs84") or "longlat" in low or "latlong" in low
    try:
        return bool(CRS.from_user_input(crs).is_geographic)
    except Exception:  # pyproj raises CRSError (and others for odd input)
        raise NetworkError(f"{where}: unknown crs {crs!r}; give an EPSG code such as EPSG:4326") from None
