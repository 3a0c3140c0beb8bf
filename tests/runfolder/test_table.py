"""Table I as text, Markdown and LaTeX: one row order for `fleetwatch run` and `report`."""

from __future__ import annotations

from typing import Any

from fleetwatch.runfolder.schema import ALL_METRIC_KEYS, STRATEGY_ORDER
from fleetwatch.runfolder.table import format_markdown, format_text, latex_rows, markdown_rows


def _metrics(gain: float) -> dict[str, Any]:
    m: dict[str, Any] = {k: 0 for k in ALL_METRIC_KEYS}
    return m | {
        "total_info_gain": gain,
        "planner_calls": 3,
        "fallbacks": {"timeout": 1},
        "horizon_cap_hit": False,
    }


def test_rows_follow_the_papers_order_whatever_the_input_order() -> None:
    """Text and Markdown put the rows in Table I order, both tables; -0.00 prints as 0.00."""
    metrics = {s: _metrics(1000.0 * k) for k, s in enumerate(reversed(STRATEGY_ORDER))}
    metrics["shortest"]["delivery_delay_pct"] = -1e-12
    text = format_text(metrics)
    lines = text.splitlines()
    assert [line.split()[0] for line in lines[3:7]] == [
        "Shortest",
        "Distributed",
        "Centralized",
        "Decentralized",
    ]
    assert "-0.00" not in text and "timeout: 1" in text
    md = format_markdown(metrics)
    assert md.index("| Shortest |") < md.index("| Centralized |") < md.index("| Decentralized (proposed) |")


def test_markdown_and_latex_rows_order_and_emphasis() -> None:
    """Report tables: rows in Table I order, the proposed method in bold, LaTeX escaped."""
    rows = {"decentralized": ["1"], "centralized": ["2"], "shortest": ["3"]}
    md = markdown_rows(["n"], rows)
    assert md.splitlines()[2:] == [
        "| Shortest | 3 |",
        "| Centralized | 2 |",
        "| **Decentralized (proposed)** | 1 |",
    ]
    tex = latex_rows(["$n$"], rows, caption="c", label="tab:x")
    body = [line.strip() for line in tex.splitlines() if line.strip().endswith("\\\\")][1:]
    assert body == [
        "Shortest & 3 \\\\",
        "Centralized & 2 \\\\",
        "\\textbf{Decentralized (proposed)} & 1 \\\\",
    ]
