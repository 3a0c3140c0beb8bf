"""Table I of the paper (performance comparison of the strategies): text, Markdown, LaTeX.

``fleetwatch run`` renders one run's metrics (:func:`format_text`,
:func:`format_markdown`): Table I at the run's common horizon ``T*`` first
(:mod:`~fleetwatch.runfolder.horizon`), then the same figures at each strategy's own
horizon, then the run facts; ``fleetwatch report`` renders a sweep's means with intervals
through :func:`markdown_rows` and :func:`latex_rows`. Both put the rows in
:data:`~fleetwatch.runfolder.schema.STRATEGY_ORDER`, the paper's order.
"""

from __future__ import annotations

import textwrap
from collections.abc import Mapping, Sequence
from typing import Any

from fleetwatch.runfolder.horizon import common_horizon_metrics
from fleetwatch.runfolder.schema import (
    COMMON_METRIC_LABELS,
    METRIC_LABELS,
    TABLE1_KEYS,
    display_name,
    in_table_order,
)

__all__ = [
    "COMMON_TABLE_COLUMNS",
    "FACT_KEYS",
    "OWN_TABLE_COLUMNS",
    "TABLE_COLUMNS",
    "common_caption",
    "common_footnote",
    "format_markdown",
    "format_text",
    "latex_rows",
    "markdown_rows",
    "markdown_table",
    "table_rows",
    "tex_escape",
    "text_table",
]

TABLE_COLUMNS = ("Method", *(METRIC_LABELS[k] for k in TABLE1_KEYS))
"""Header of Table I at each strategy's own horizon (the paper's columns)."""

COMMON_TABLE_COLUMNS = tuple(
    COMMON_METRIC_LABELS["aoi_common_pct"] if c == METRIC_LABELS["aoi_pct"] else c for c in TABLE_COLUMNS
)
"""Header of Table I at the common horizon ``T*`` (the AoI normalised by ``T*``)."""

OWN_TABLE_COLUMNS = ("Method", METRIC_LABELS["horizon_s"], *TABLE_COLUMNS[1:])
"""Header of the own-horizon table: each strategy's horizon, then Table I's columns."""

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


def _with_common(metrics: Mapping[str, Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """``metrics`` with the common-horizon keys (computed when a strategy lacks them)."""
    if all("aoi_common_pct" in m and "horizon_common_s" in m for m in metrics.values()):
        return {s: dict(m) for s, m in metrics.items()}
    common = common_horizon_metrics(metrics)
    return {s: {**m, **common[s]} for s, m in metrics.items()}


def table_rows(metrics: Mapping[str, Mapping[str, Any]], *, horizon: str = "common") -> list[list[str]]:
    """Table I rows (strings) of one run, in the paper's strategy order.

    Parameters
    ----------
    metrics
        Strategy → its metrics (the timing keys included), all strategies of one run.
    horizon
        ``"common"``: the AoI at the run's common horizon ``T*`` (computed from the
        metrics when they lack it); ``"own"``: each strategy's horizon and the AoI at it.

    Returns
    -------
    list of list of str
        One row per strategy: display name (``own``: then the horizon) and the six
        Table I cells.
    """
    if horizon not in ("common", "own"):
        raise ValueError(f"horizon must be 'common' or 'own', got {horizon!r}")
    full = _with_common(metrics) if horizon == "common" else metrics
    rows = []
    for s in in_table_order(metrics):
        m = full[s]
        planned = int(m["planner_calls"]) > 0 or s != "shortest"
        aoi = m["aoi_common_pct"] if horizon == "common" else m["aoi_pct"]
        lead = [display_name(s)] if horizon == "common" else [display_name(s), f"{m['horizon_s']:,.1f}"]
        rows.append(
            [
                *lead,
                f"{m['total_info_gain']:,.0f}",
                _f(m["coverage_pct"], 2),
                _f(aoi, 2),
                _f(m["delivery_delay_pct"], 2),
                f"{int(m['planner_calls']):,}" if planned else "-",
                f"{m['cpu_s_per_call']:.4f}" if planned else "-",
            ]
        )
    return rows


def common_caption(metrics: Mapping[str, Mapping[str, Any]]) -> str:
    """Title of the main Table I of one run, naming its common horizon ``T*`` in seconds."""
    t_star = float(next(iter(_with_common(metrics).values()))["horizon_common_s"])
    return f"Table I — performance comparison of the strategies, common horizon T* = {t_star:,.1f} s"


def common_footnote(metrics: Mapping[str, Mapping[str, Any]]) -> str:
    """The note under the main Table I: how ``T*`` is chosen and the AoI normalised."""
    full = _with_common(metrics)
    t_star = float(next(iter(full.values()))["horizon_common_s"])
    slowest = [display_name(s) for s in in_table_order(full) if float(full[s]["horizon_s"]) == t_star]
    return (
        f"Every row over [0, T*], T* = {t_star:,.1f} s = the last delivery of the slowest strategy "
        f"({', '.join(slowest)}); a strategy's drones scan nothing after its own last delivery, so "
        "info gain and coverage are its own and AoI = mean over segments of (T* − last visit) / T* "
        "(never scanned: T*)."
    )


_OWN_TITLE = "At each strategy's own horizon (its last delivery; AoI normalised by it, as in the paper)"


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


def text_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Aligned plain text: the first column left-aligned, the others right, a rule under
    the header (every terminal table of fleetwatch)."""
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]

    def line(cells: Sequence[str]) -> str:
        return "  ".join(
            c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths, strict=True))
        )

    rule = "-" * len(line(header))
    return "\n".join([line(header), rule, *(line(r) for r in rows)])


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A Markdown table, numeric columns (all but the first) right-aligned."""
    out = ["| " + " | ".join(header) + " |", "|" + "|".join(["---"] + ["---:"] * (len(header) - 1)) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)


def format_text(metrics: Mapping[str, Mapping[str, Any]]) -> str:
    """Table I of one run as aligned plain text (for the terminal).

    Three tables: Table I at the common horizon ``T*`` with its footnote, the same at
    each strategy's own horizon, and the run facts.
    """
    if not metrics:
        return ""
    return (
        common_caption(metrics)
        + "\n"
        + text_table(COMMON_TABLE_COLUMNS, table_rows(metrics))
        + "\n"
        + textwrap.fill(common_footnote(metrics), width=100)
        + "\n\n"
        + _OWN_TITLE
        + "\n"
        + text_table(OWN_TABLE_COLUMNS, table_rows(metrics, horizon="own"))
        + "\n\n"
        + text_table(_FACT_COLUMNS, _fact_rows(metrics))
    )


def format_markdown(metrics: Mapping[str, Mapping[str, Any]]) -> str:
    """Table I of one run as Markdown: common horizon, own horizons, run facts."""
    if not metrics:
        return ""
    return (
        f"## {common_caption(metrics)}\n\n"
        + markdown_table(COMMON_TABLE_COLUMNS, table_rows(metrics))
        + f"\n\n{common_footnote(metrics)}\n\n## {_OWN_TITLE}\n\n"
        + markdown_table(OWN_TABLE_COLUMNS, table_rows(metrics, horizon="own"))
        + "\n\n## Run facts\n\n"
        + markdown_table(_FACT_COLUMNS, _fact_rows(metrics))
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
    return markdown_table(["Method", *header], body) + "\n"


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
