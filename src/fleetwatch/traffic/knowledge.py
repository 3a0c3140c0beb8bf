"""The "Traffic knowledge" table of ``fleetwatch run --traffic sumo``: Table I's
traffic columns, per strategy, from the summary of :func:`~fleetwatch.traffic.study.run_traffic_study`.

For speed and for density the table shows the time-mean VKT-weighted RMSE of the
*better* estimator of the run: of ``relaxation`` and ``kalman``, the one with the lower
error averaged over the strategies, the same for every row (so rows compare one map),
next to the historical-mean reference (``prior``, no scans) and the VKT share seen.
"""

from __future__ import annotations

from collections.abc import Mapping

from fleetwatch.runfolder.schema import display_name, in_table_order
from fleetwatch.runfolder.table import markdown_table, text_table

__all__ = ["ESTIMATORS", "better_estimator", "knowledge_markdown", "knowledge_rows", "knowledge_text"]

ESTIMATORS = ("relaxation", "kalman")
"""Estimators that use the scans, the candidates for the "better" one."""

_VARIABLES = (("speed", "speed_rmse_mps", "m/s", 3), ("density", "density_rmse_veh_km", "veh/km", 2))

TITLE = "Traffic knowledge — VKT-weighted RMSE of the fleet's traffic map against SUMO, time mean"


def better_estimator(summary: Mapping[str, Mapping[str, float]], column: str) -> str:
    """Of :data:`ESTIMATORS`, the one whose ``column`` error is lowest on average over the strategies."""
    if not summary:
        raise ValueError("no strategy in the traffic summary")

    def mean(e: str) -> float:
        return sum(float(v[f"{e}_{column}"]) for v in summary.values()) / len(summary)

    return min(ESTIMATORS, key=mean)


def _header(summary: Mapping[str, Mapping[str, float]]) -> list[str]:
    head = ["Method", "Seen VKT (%)"]
    for var, col, unit, _ in _VARIABLES:
        head += [f"{var.capitalize()} RMSE {better_estimator(summary, col)} ({unit})", f"prior ({unit})"]
    return head


def knowledge_rows(summary: Mapping[str, Mapping[str, float]]) -> tuple[list[str], list[list[str]]]:
    """Header and rows (strings) of the traffic-knowledge table, in Table I's strategy order.

    Parameters
    ----------
    summary
        Strategy → its summary numbers (``traffic_summary.json``'s ``strategies``).

    Returns
    -------
    tuple
        The header, then one row per strategy: name, seen VKT %, and per variable the
        better estimator's RMSE and the prior's.
    """
    rows = []
    best = {col: better_estimator(summary, col) for _, col, _, _ in _VARIABLES}
    for s in in_table_order(summary):
        v = summary[s]
        row = [display_name(s), f"{float(v['seen_vkt_pct']):.1f}"]
        for _, col, _, digits in _VARIABLES:
            row += [f"{float(v[f'{best[col]}_{col}']):.{digits}f}", f"{float(v[f'prior_{col}']):.{digits}f}"]
        rows.append(row)
    return _header(summary), rows


def knowledge_text(summary: Mapping[str, Mapping[str, float]]) -> str:
    """The traffic-knowledge table as aligned plain text, with its title."""
    head, rows = knowledge_rows(summary)
    return TITLE + "\n" + text_table(head, rows)


def knowledge_markdown(summary: Mapping[str, Mapping[str, float]]) -> str:
    """The traffic-knowledge table as a Markdown section (``## Traffic knowledge …``)."""
    head, rows = knowledge_rows(summary)
    return f"## {TITLE}\n\n" + markdown_table(head, rows) + "\n"
