"""The common horizon of a sweep's runs: Table I over one span per seed.

A sweep stores one row per strategy run (:mod:`~fleetwatch.experiments.store`). The
runs of one seed at one parameter point are the strategies of one fleet (same drones,
same orders), so they form one run in the sense of ``fleetwatch run``: their common
horizon ``T*`` is the latest ``horizon_s`` among them and each strategy's AoI at ``T*``
follows from its ``mean_last_visit_s`` (:mod:`fleetwatch.runfolder.horizon`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

from fleetwatch.runfolder.horizon import aoi_at, common_horizon

__all__ = ["COMMON_COLUMNS", "add_common_horizon"]

COMMON_COLUMNS = ("horizon_common_s", "aoi_common_pct")
"""Columns :func:`add_common_horizon` adds (NaN on rows that did not finish)."""


def add_common_horizon(df: pd.DataFrame, keys: Sequence[str]) -> pd.DataFrame:
    """``df`` with the common-horizon columns, computed per seed and parameter point.

    Parameters
    ----------
    df
        A results store (:func:`~fleetwatch.experiments.store.load_results`).
    keys
        The parameter-point columns (:func:`~fleetwatch.experiments.stats.point_columns`);
        rows with equal keys and equal seed are the strategies of one fleet.

    Returns
    -------
    pandas.DataFrame
        A copy with ``horizon_common_s`` (``T*``, s) and ``aoi_common_pct`` (%). Only
        finished runs count: ``T*`` of a group is the latest horizon among those that
        finished. Stores written before ``mean_last_visit_s`` existed get it from
        ``horizon_s`` and ``aoi_pct``.
    """
    out = df.copy()
    for col in COMMON_COLUMNS:
        out[col] = np.nan
    ok = out["status"] == "ok" if "status" in out.columns else pd.Series(True, index=out.index)
    done = out[ok & out["horizon_s"].notna()]
    if done.empty:
        return out
    by = [*keys, "seed"] if "seed" in done.columns else list(keys)
    groups = done.groupby(by, sort=False, dropna=False) if by else [((), done)]
    for _, g in groups:
        rows = [(idx, _metrics(row)) for idx, row in g.iterrows()]
        t_star = common_horizon({str(n): m for n, (_, m) in enumerate(rows)})
        for idx, m in rows:
            out.at[idx, "horizon_common_s"] = t_star
            out.at[idx, "aoi_common_pct"] = aoi_at(m, t_star)
    return out


def _metrics(row: pd.Series) -> dict[str, float]:
    m = {"horizon_s": float(row["horizon_s"]), "aoi_pct": float(row.get("aoi_pct", math.nan))}
    v = row.get("mean_last_visit_s")
    if v is not None and not math.isnan(float(v)):
        m["mean_last_visit_s"] = float(v)
    return m
