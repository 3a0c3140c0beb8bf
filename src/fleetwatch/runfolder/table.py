"""Table I of the paper (performance comparison of the strategies): text, Markdown, LaTeX.

``fleetwatch run`` renders one run's metrics (:func:`format_text`,
:func:`format_markdown`); ``fleetwatch report`` renders a sweep's means with intervals
through :func:`markdown_rows` and :func:`latex_rows`. Both put the rows in
:data:`~fleetwatch.runfolder.schema.STRATEGY_ORDER`, the paper's order.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from fleetwatch.runfolder.schema import METRIC_LABELS, TABLE1_KEYS, display_name, in_table_order

__all__ = [
    "FACT_KEYS",
    "TABLE_COLUMNS",
    "format_markdown",
    "format_text",
    "latex_rows",
    "markdown_rows",
    "table_rows",
    "tex_escape",
]

TABLE_COLUMNS = ("Method", *(METRIC_LABELS[k] for k in TABLE1_KEYS))
"""Header of Table I."""

FACT_KEYS = (
    "parcels_delivered",
    "parcels_refused",
    "horizon_s",
    "largest_cluster",
    "min_battery_pct",
    "budget_overruns",
    "fallbacks",
    "wall_s",
)
"""Metrics of the run-facts table printed under Table I."""

_FACT_COLUMNS = ("Method", *(METRIC_LABELS[k] for k in FACT_KEYS))
PROPOSED = "decentralized"


def _f(x: float, digits: int) -> str:
    # Round-off can give -0.00 (e.g. the shortest strategy's delay); print 0.00.
    v = float(x)
    return f"{0.0 if abs(v) < 0.5 * 10.0**-digits else v:.{digits}f}"


def table_rows(metrics: Mapping[str, Mapping[str, Any]]) -> list[list[str]]:
    """Table I rows (strings) of one run, in the paper's strategy order.

    Parameters
    ----------
    metrics
        Strategy → its metrics (the timing keys included).

    Returns
    -------
    list of list of str
        One row per strategy: display name and the six Table I cells.
    """
    rows = []
    for s in in_table_order(metrics):
        m = metrics[s]
        planned = int(m["planner_calls"]) > 0 or s != "shortest"
        rows.append(
            [
                display_name(s),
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
    for s in in_table_order(metrics):
        m = metrics[s]
        fb = m.get("fallbacks") or {}
        cap = " (cap hit)" if m.get("horizon_cap_hit") else ""
        rows.append(
            [
                display_name(s),
                f"{int(m['parcels_delivered'])}",
                f"{int(m.get('parcels_refused', 0))}",
                f"{m['horizon_s']:.1f}{cap}",
                f"{int(m['largest_cluster'])}",
                f"{m['min_battery_pct']:.2f}",
                f"{int(m['budget_overruns'])}",
                ", ".join(f"{k}: {v}" for k, v in fb.items()) or "0",
                f"{m['wall_s']:.1f}",
            ]
        )
    return rows


def _text(header: Sequence[str], rows: list[list[str]]) -> str:
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]

    def line(cells: Sequence[str]) -> str:
        return "  ".join(
            c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths, strict=True))
        )

    rule = "-" * len(line(header))
    return "\n".join([line(header), rule, *(line(r) for r in rows)])


def _md(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join(["---"] + ["---:"] * (len(header) - 1)) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)


def format_text(metrics: Mapping[str, Mapping[str, Any]]) -> str:
    """Table I and the run facts of one run as aligned plain text (for the terminal)."""
    if not metrics:
        return ""
    return (
        "Table I — performance comparison of the strategies\n"
        + _text(TABLE_COLUMNS, table_rows(metrics))
        + "\n\n"
        + _text(_FACT_COLUMNS, _fact_rows(metrics))
    )


def format_markdown(metrics: Mapping[str, Mapping[str, Any]]) -> str:
    """Table I and the run facts of one run as Markdown tables."""
    if not metrics:
        return ""
    return (
        "## Table I — performance comparison of the strategies\n\n"
        + _md(TABLE_COLUMNS, table_rows(metrics))
        + "\n\n## Run facts\n\n"
        + _md(_FACT_COLUMNS, _fact_rows(metrics))
        + "\n"
    )


def markdown_rows(header: Sequence[str], rows: Mapping[str, Sequence[str]]) -> str:
    """A Markdown table with one row per strategy, in the paper's order.

    Parameters
    ----------
    header
        Headings of the cells after ``Method``.
    rows
        Strategy → its cells (already formatted).

    Returns
    -------
    str
        The table; the proposed strategy's name in bold.
    """
    body = []
    for s in in_table_order(rows):
        name = display_name(s)
        body.append([f"**{name}**" if s == PROPOSED else name, *rows[s]])
    return _md(["Method", *header], body) + "\n"


def tex_escape(text: str) -> str:
    """``text`` with LaTeX's special characters escaped."""
    # Backslashes first, through a placeholder, so their braces are not escaped again.
    text = text.replace("\\", "\0")
    for a, b in (
        ("&", r"\&"),
        ("%", r"\%"),
        ("_", r"\_"),
        ("#", r"\#"),
        ("$", r"\$"),
        ("{", r"\{"),
        ("}", r"\}"),
    ):
        text = text.replace(a, b)
    return text.replace("\0", r"\textbackslash{}")


def latex_rows(header: Sequence[str], rows: Mapping[str, Sequence[str]], *, caption: str, label: str) -> str:
    """A LaTeX ``table*`` (booktabs) with one row per strategy, in the paper's order.

    Parameters
    ----------
    header
        Headings of the cells after ``Method``, as LaTeX source (math allowed).
    rows
        Strategy → its cells, as LaTeX source.
    caption, label
        The ``\\caption`` (LaTeX source) and ``\\label``.

    Returns
    -------
    str
        LaTeX source (needs ``\\usepackage{booktabs}``); the proposed strategy in bold.
    """
    heads = " & ".join(f"\\textbf{{{h}}}" if not h.startswith("$") else h for h in header)
    out = [
        "\\begin{table*}[!htbp]",
        "    \\centering",
        f"    \\caption{{{caption}}}",
        f"    \\label{{{label}}}",
        "    \\setlength{\\tabcolsep}{3pt}",
        "    \\begin{tabular}{l" + "c" * len(header) + "}",
        "        \\toprule",
        f"        \\textbf{{Method}} & {heads} \\\\",
        "        \\midrule",
    ]
    for s in in_table_order(rows):
        name = tex_escape(display_name(s))
        if s == PROPOSED:
            name = f"\\textbf{{{name}}}"
        out.append("        " + " & ".join([name, *rows[s]]) + " \\\\")
    out += ["        \\bottomrule", "    \\end{tabular}", "\\end{table*}"]
    return "\n".join(out) + "\n"
