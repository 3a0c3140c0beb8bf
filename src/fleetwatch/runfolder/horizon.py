"""Metrics at the common horizon of a run: every strategy measured over ``[0, T*]``.

Each strategy's own metrics run to its own last delivery ``T_end``; detours make that
later for some strategies than for others, so the own-horizon AoI of two rows is
normalised by different spans. The common horizon ``T*`` of a run is the latest own
horizon over its strategies (the slowest strategy's last delivery). After its own end a
strategy's drones scan nothing, so over ``[0, T*]`` its info gain and coverage are its
own, and its AoI is ``100 × mean over segments of (T* − T^last) / T*`` with
``T^last = 0`` for a segment never scanned, i.e. ``100 × (1 − mean_last_visit_s / T*)``
(``docs/simulation.md``, *Common horizon*).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from fleetwatch.runfolder.schema import AOI_NORMALISATION_KEY, display_name, in_table_order

__all__ = ["aoi_at", "common_horizon", "common_horizon_metrics", "mean_last_visit"]

_TINY_S = 1e-9  # a zero horizon (no parcel) gives AoI 0, as metrics_from_logs does


def mean_last_visit(metrics: Mapping[str, Any]) -> float:
    """Mean last-visit time (s) over segments of one strategy's run.

    ``metrics["mean_last_visit_s"]``; metrics written before that key existed give it
    back from their own AoI: ``horizon_s × (1 − aoi_pct / 100)`` (exact up to
    round-off).
    """
    v = metrics.get("mean_last_visit_s")
    if v is not None and not (isinstance(v, float) and math.isnan(v)):
        return float(v)
    return float(metrics["horizon_s"]) * (1.0 - float(metrics["aoi_pct"]) / 100.0)


def aoi_at(metrics: Mapping[str, Any], horizon_s: float) -> float:
    """The AoI (%) of one strategy's run normalised by ``horizon_s`` (≥ its own end).

    Parameters
    ----------
    metrics
        The strategy's metrics (``mean_last_visit_s``, or ``horizon_s`` and ``aoi_pct``).
    horizon_s
        The evaluation horizon ``T`` (s); no scan happens between the own end and ``T``.

    Returns
    -------
    float
        ``100 × (1 − mean_last_visit_s / T)``.
    """
    t = float(horizon_s)
    if t < float(metrics["horizon_s"]):
        raise ValueError(f"horizon {t} s is before the strategy's own end {metrics['horizon_s']} s")
    if t <= _TINY_S:
        return 0.0
    return float(100.0 * (1.0 - mean_last_visit(metrics) / t))


def common_horizon(metrics: Mapping[str, Mapping[str, Any]]) -> float:
    """``T*`` (s): the latest own horizon ``horizon_s`` over the strategies of one run."""
    if not metrics:
        raise ValueError("a common horizon needs at least one strategy")
    return max(float(m["horizon_s"]) for m in metrics.values())


def _normalisation(t_star: float, own_s: float, slowest: list[str]) -> str:
    names = ", ".join(display_name(s) for s in slowest)
    return (
        f"aoi_common_pct: common horizon T* = {t_star:.1f} s, the last delivery of the slowest "
        f"strategy of the run ({names}), no scan after a strategy's own end; "
        f"aoi_pct: own horizon horizon_s = {own_s:.1f} s"
    )


def common_horizon_metrics(metrics: Mapping[str, Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """The common-horizon metrics of every strategy of one run.

    Parameters
    ----------
    metrics
        Strategy → its metrics (at least ``horizon_s`` and ``mean_last_visit_s``, or
        ``horizon_s`` and ``aoi_pct``), all strategies of one run (one seed, one
        parameter point).

    Returns
    -------
    dict
        Strategy → ``{"horizon_common_s": T*, "aoi_common_pct": AoI at T*,
        "aoi_normalisation": text}`` (keys of
        :data:`~fleetwatch.runfolder.schema.COMMON_METRIC_KEYS` and
        :data:`~fleetwatch.runfolder.schema.AOI_NORMALISATION_KEY`).
    """
    if not metrics:
        return {}
    t_star = common_horizon(metrics)
    slowest = [s for s in in_table_order(metrics) if float(metrics[s]["horizon_s"]) == t_star]
    return {
        s: {
            "horizon_common_s": t_star,
            "aoi_common_pct": aoi_at(m, t_star),
            AOI_NORMALISATION_KEY: _normalisation(t_star, float(m["horizon_s"]), slowest),
        }
        for s, m in metrics.items()
    }
