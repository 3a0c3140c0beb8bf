"""Table I of the paper (performance comparison of the strategies), as text and Markdown."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["TABLE_COLUMNS", "format_markdown", "format_text", "table_rows"]

TABLE_COLUMNS = (
    "Method",
    "Total info gain",
    "Spatial coverage (%)",
    "Avg. AoI (%)",
    "Avg. delivery delay (%)",
    "Total planner calls",
    "Avg. CPU time (s)",
)
_FACT_COLUMNS = (
    "Method",
    "Parcels delivered",
    "Horizon (s)",
    "Largest cluster",
    "Lowest battery (%)",
    "Budget overruns",
    "Fallbacks",
    "Wall time (s)",
)


def _f(x: float, digits: int) -> str:
    # Round-off can give -0.00 (e.g. the shortest strategy's delay); print 0.00.
    v = float(x)
    return f"{0.0 if abs(v) < 0.5 * 10.0**-digits else v:.{digits}f}"


def _name(strategy: str) -> str:
    return "Decentralized (proposed)" if strategy == "decentralized" else strategy.capitalize()


def table_rows(metrics: Mapping[str, Mapping[str, Any]]) -> list[list[str]]:
    """Table I rows (strings), one per strategy in the mapping's order."""
    rows = []
    for s, m in metrics.items():
        planned = int(m["planner_calls"]) > 0 or s != "shortest"
        rows.append(
            [
                _name(s),
                f"{m['total_info_gain']:,.0f}",
                _f(m["coverage_pct"], 2),
                _f(m["aoi_pct"], 2),
                _f(m["delivery_delay_pct"], 2),
                f"{int(m['planner_calls']):,}" if planned else "-",
                f"{m['cpu_s_per_call']:.4f}" if planned else "-",
            ]
        )
    return rows


def _fact_rows(metrics: Mapping[str, Mapping[str, Any]]) -> list[list[str]]:
    rows = []
    for s, m in metrics.items():
        fb = m.get("fallbacks") or {}
        cap = " (cap hit)" if m.get("horizon_cap_hit") else ""
        rows.append(
            [
                _name(s),
                f"{int(m['parcels_delivered'])}",
                f"{m['horizon_s']:.1f}{cap}",
                f"{int(m['largest_cluster'])}",
                f"{m['min_battery_pct']:.2f}",
                f"{int(m['budget_overruns'])}",
                ", ".join(f"{k}: {v}" for k, v in fb.items()) or "0",
                f"{m['wall_s']:.1f}",
            ]
        )
    return rows


def _text(header: tuple[str, ...], rows: list[list[str]]) -> str:
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]

    def line(cells: list[str] | tuple[str, ...]) -> str:
        return "  ".join(
            c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths, strict=True))
        )

    rule = "-" * len(line(header))
    return "\n".join([line(header), rule, *(line(r) for r in rows)])


def _md(header: tuple[str, ...], rows: list[list[str]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join(["---"] + ["---:"] * (len(header) - 1)) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)


def format_text(metrics: Mapping[str, Mapping[str, Any]]) -> str:
    """Table I and the run facts as aligned plain text (for the terminal)."""
    if not metrics:
        return ""
    return (
        "Table I — performance comparison of the strategies\n"
        + _text(TABLE_COLUMNS, table_rows(metrics))
        + "\n\n"
        + _text(_FACT_COLUMNS, _fact_rows(metrics))
    )


def format_markdown(metrics: Mapping[str, Mapping[str, Any]]) -> str:
    """Table I and the run facts as Markdown tables."""
    if not metrics:
        return ""
    return (
        "## Table I — performance comparison of the strategies\n\n"
        + _md(TABLE_COLUMNS, table_rows(metrics))
        + "\n\n## Run facts\n\n"
        + _md(_FACT_COLUMNS, _fact_rows(metrics))
        + "\n"
    )
