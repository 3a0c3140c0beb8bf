"""Report of a sweep: statistics tables (CSV, Markdown, LaTeX) and plots.

:func:`build_report` reads a results store and writes into ``OUT``:

- ``summary.csv`` — mean, standard deviation and 95 % t interval of every metric per
  strategy and parameter point (:func:`~fleetwatch.experiments.stats.summarize`);
- ``comparisons.csv`` — paired comparisons on common seeds, paired t-test and Wilcoxon
  signed-rank with their p-values (:func:`~fleetwatch.experiments.stats.paired_comparisons`);
- ``table.md`` and ``table.tex`` — the paper's Table I per parameter point, cells
  ``mean ± CI half-width``: first at the common horizon ``T*`` of each seed (the last
  delivery of the seed's slowest strategy, :mod:`~fleetwatch.experiments.horizon`;
  the AoI normalised by it), then at each strategy's own horizon;
- ``plots/<metric>_vs_<parameter>.png`` — every Table I metric against every swept
  parameter with CI error bars, one line per strategy; without a swept parameter,
  ``plots/strategies.png`` (one bar chart per metric);
- ``failures.csv`` — runs that failed or crashed, with their error (only if any);
- ``report.md`` — all of the above in one page.

Plots use matplotlib's Agg canvas directly (no pyplot, no global backend change).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fleetwatch.experiments.horizon import COMMON_COLUMNS, add_common_horizon
from fleetwatch.experiments.stats import paired_comparisons, point_columns, summarize
from fleetwatch.experiments.store import METRICS, TABLE1_METRICS, load_results
from fleetwatch.runfolder.schema import COMMON_METRIC_LABELS, display_name, in_table_order
from fleetwatch.runfolder.schema import METRIC_LABELS as _OWN_LABELS
from fleetwatch.runfolder.table import latex_rows, markdown_rows, tex_escape

__all__ = ["MAIN_METRICS", "OWN_METRICS", "ReportFiles", "build_report", "latex_table", "markdown_table"]

METRIC_LABELS = {**_OWN_LABELS, **COMMON_METRIC_LABELS}

MAIN_METRICS = tuple("aoi_common_pct" if m == "aoi_pct" else m for m in TABLE1_METRICS)
"""Columns of the main Table I: the AoI at each seed's common horizon ``T*``."""

OWN_METRICS = ("horizon_s", *TABLE1_METRICS)
"""Columns of the second table: each strategy's own horizon and the AoI at it."""

# Decimals per metric in the tables.
_DECIMALS = {
    "total_info_gain": 0,
    "planner_calls": 1,
    "cpu_s_per_call": 3,
    "parcels_delivered": 1,
    "horizon_s": 1,
    "horizon_common_s": 1,
}


@dataclass
class ReportFiles:
    """Paths written by :func:`build_report`."""

    out_dir: Path
    summary_csv: Path
    comparisons_csv: Path
    table_md: Path
    table_tex: Path
    report_md: Path
    plots: list[Path] = field(default_factory=list)
    failures_csv: Path | None = None


def _fmt(metric: str, value: float) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    return f"{value:,.{_DECIMALS.get(metric, 2)}f}"


def _cell(metric: str, mean: float, half: float) -> tuple[str, str]:
    """``(mean, ±half)`` texts; the interval is empty when it is undefined."""
    m = _fmt(metric, mean)
    if m == "–" or half is None or math.isnan(half):
        return m, ""
    return m, _fmt(metric, half)


def _rows_of_point(summary: pd.DataFrame, point: Mapping[str, Any]) -> pd.DataFrame:
    sel = summary
    for k, v in point.items():
        sel = sel[sel[k].isna()] if _isnan(v) else sel[sel[k] == v]
    return sel


def _isnan(v: Any) -> bool:
    return isinstance(v, float) and math.isnan(v)


def _points(summary: pd.DataFrame, keys: Sequence[str]) -> list[dict[str, Any]]:
    if not keys:
        return [{}]
    uniq = summary[list(keys)].drop_duplicates()
    return [dict(zip(keys, row, strict=True)) for row in uniq.itertuples(index=False, name=None)]


def _strategies(summary: pd.DataFrame) -> list[str]:
    return in_table_order(summary["strategy"])


def _point_title(point: Mapping[str, Any]) -> str:
    return ", ".join(f"{k} = {v}" for k, v in point.items()) if point else "all runs"


def markdown_table(
    summary: pd.DataFrame, point: Mapping[str, Any], metrics: Sequence[str] = TABLE1_METRICS
) -> str:
    """The paper-style table of one parameter point as Markdown.

    Parameters
    ----------
    summary
        From :func:`~fleetwatch.experiments.stats.summarize`.
    point
        Values of the point columns selecting the point (``{}`` if none).
    metrics
        Columns of the table.

    Returns
    -------
    str
        A Markdown table, one row per strategy, cells ``mean ± half-width``.
    """
    sel = _rows_of_point(summary, point)
    head = ["n", *(METRIC_LABELS.get(m, m) for m in metrics)]
    rows = {s: [str(n), *cells] for s, n, cells in _table_rows(sel, metrics, missing="–", pm=" ± ")}
    return markdown_rows(head, rows)


def _table_rows(
    sel: pd.DataFrame, metrics: Sequence[str], *, missing: str, pm: str
) -> list[tuple[str, int, list[str]]]:
    """``(strategy, n, cells)`` per strategy: ``mean{pm}half-width``, ``missing`` where absent."""
    rows = []
    for s in _strategies(sel):
        rs = sel[sel["strategy"] == s].set_index("metric")
        n = int(rs["n"].max()) if not rs.empty else 0
        cells = []
        for m in metrics:
            if m not in rs.index:
                cells.append(missing)
                continue
            mean, half = _cell(m, rs.at[m, "mean"], rs.at[m, "ci_half_width"])
            mean = missing if mean == "–" else mean
            cells.append(f"{mean}{pm}{half}" if half else mean)
        rows.append((s, n, cells))
    return rows


def latex_table(
    summary: pd.DataFrame,
    point: Mapping[str, Any],
    *,
    label: str = "tab:sweep",
    confidence: float = 0.95,
    metrics: Sequence[str] = TABLE1_METRICS,
    note: str = "",
) -> str:
    """The paper-style table of one parameter point as a LaTeX ``table*`` (booktabs).

    Parameters
    ----------
    summary, point, metrics
        As in :func:`markdown_table`.
    label
        The ``\\label`` of the table.
    confidence
        Printed in the caption.
    note
        Appended to the caption (plain text, escaped), e.g. the horizon.

    Returns
    -------
    str
        LaTeX source (needs ``\\usepackage{booktabs}``).
    """
    sel = _rows_of_point(summary, point)
    pct = f"{100 * confidence:g}"
    caption = (
        f"Performance comparison of path planning strategies: mean $\\pm$ {pct}\\,\\% confidence "
        "interval half-width over $n$ seeds"
    )
    if point:
        caption += " (" + tex_escape(_point_title(point)) + ")"
    if note:
        caption += ". " + tex_escape(note)
    head = ["$n$", *(tex_escape(METRIC_LABELS.get(m, m)) for m in metrics)]
    rows = {s: [str(n), *cells] for s, n, cells in _table_rows(sel, metrics, missing="-", pm=" $\\pm$ ")}
    return latex_rows(head, rows, caption=caption, label=label)


_OWN_NOTE = (
    "At each strategy's own horizon: every run measured until its own last delivery, "
    "AoI normalised by it (as in the paper)"
)


def _horizon_note(df: pd.DataFrame, point: Mapping[str, Any]) -> str:
    """How the point's AoI is normalised: T* per seed, with its mean and range in seconds."""
    t = _rows_of_point(df, point)["horizon_common_s"].dropna()
    rule = (
        "AoI normalised by T*, the last delivery of the slowest strategy of each seed "
        "(no scans after a strategy's own end)"
    )
    if t.empty:
        return rule
    per_seed = t.groupby(_rows_of_point(df, point).loc[t.index, "seed"]).first() if "seed" in df else t
    return (
        f"{rule}; T* = {per_seed.mean():,.1f} s on average over {len(per_seed)} seed(s) "
        f"({per_seed.min():,.1f}–{per_seed.max():,.1f} s)"
    )


def _p(v: float) -> str:
    if v is None or math.isnan(v):
        return "–"
    return f"{v:.2g}" if v >= 1e-3 else f"{v:.1e}"


def _comparisons_md(comp: pd.DataFrame, keys: Sequence[str], confidence: float) -> str:
    if comp.empty:
        return "No paired comparison: no parameter point has two strategies on common seeds.\n"
    pct = f"{100 * confidence:g}"
    out = []
    group_keys = [*keys, "a", "b"]
    for gkey, g in comp.groupby(group_keys, sort=False, dropna=False):
        gvals = gkey if isinstance(gkey, tuple) else (gkey,)
        point = dict(zip(keys, gvals[: len(keys)], strict=True))
        a, b = gvals[len(keys)], gvals[len(keys) + 1]
        title = f"{display_name(a)} − {display_name(b)}"
        if point:
            title += f" ({_point_title(point)})"
        out.append(f"#### {title}\n")
        out.append(
            f"| Metric | pairs | mean {a} | mean {b} | mean difference [{pct} % CI] "
            "| paired t-test p | Wilcoxon signed-rank p |"
        )
        out.append("|---|--:|--:|--:|--:|--:|--:|")
        for m, gm in g.groupby("metric", sort=False):
            t = gm[gm["test"] == "paired t-test"].iloc[0]
            w = gm[gm["test"] == "Wilcoxon signed-rank"].iloc[0]
            metric = str(m)
            lo, hi = t["diff_ci_low"], t["diff_ci_high"]
            ci = f" [{_fmt(metric, lo)}, {_fmt(metric, hi)}]" if not math.isnan(lo) else ""
            tp = _p(t["p_value"]) if not math.isnan(t["p_value"]) else f"– ({t['method']})"
            wp = (_p(w["p_value"]) if not math.isnan(w["p_value"]) else "–") + f" ({w['method']})"
            out.append(
                f"| {METRIC_LABELS.get(metric, metric)} | {int(t['n_pairs'])} | {_fmt(metric, t['mean_a'])} "
                f"| {_fmt(metric, t['mean_b'])} | {_fmt(metric, t['mean_diff'])}{ci} | {tp} | {wp} |"
            )
        out.append("")
    return "\n".join(out) + "\n"


def _figure(width: float, height: float) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _color(strategy: str) -> str | None:
    try:
        from fleetwatch.viz.palette import STRATEGY_COLORS
    except ImportError:  # pragma: no cover - palette is part of the package
        return None
    return STRATEGY_COLORS.get(strategy)


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name)


def _plot_vs_param(
    summary: pd.DataFrame, keys: Sequence[str], param: str, metric: str, path: Path, confidence: float
) -> None:
    sel = summary[summary["metric"] == metric]
    others = [k for k in keys if k != param]
    xs_all = list(dict.fromkeys(sel[param]))
    numeric = all(
        isinstance(x, int | float | np.integer | np.floating) and not isinstance(x, bool) for x in xs_all
    )
    if numeric:
        xs_all = sorted(xs_all)
    pos = {x: (float(x) if numeric else float(i)) for i, x in enumerate(xs_all)}
    fig = _figure(5.5, 3.6)
    ax = fig.subplots()
    groups = (
        sel.groupby([*others, "strategy"], sort=False, dropna=False)
        if others
        else sel.groupby("strategy", sort=False)
    )
    # Colour by strategy (the project palette); line style and marker by the values of
    # the other swept parameters.
    styles = [("-", "o"), ("--", "s"), (":", "^"), ("-.", "D")]
    combos: dict[tuple[Any, ...], int] = {}
    for gkey, g in groups:
        gvals = gkey if isinstance(gkey, tuple) else (gkey,)
        strategy = str(gvals[-1])
        ls, mk = styles[combos.setdefault(tuple(gvals[:-1]), len(combos)) % len(styles)]
        label = display_name(strategy)
        if others:
            label += " (" + ", ".join(f"{k}={v}" for k, v in zip(others, gvals[:-1], strict=True)) + ")"
        g = g.assign(_x=g[param].map(pos)).sort_values("_x")
        yerr = g["ci_half_width"].to_numpy(dtype=float)
        ax.errorbar(
            g["_x"].to_numpy(dtype=float),
            g["mean"].to_numpy(dtype=float),
            yerr=np.where(np.isnan(yerr), 0.0, yerr),
            marker=mk,
            linestyle=ls,
            capsize=3,
            label=label,
            color=_color(strategy),
        )
    if not numeric or len(xs_all) <= 12:  # tick exactly the swept values
        ax.set_xticks([pos[x] for x in xs_all], [str(x) for x in xs_all])
    ax.set_xlabel(param)
    ax.set_ylabel(METRIC_LABELS.get(metric, metric))
    ax.set_title(f"{METRIC_LABELS.get(metric, metric)} (mean ± {100 * confidence:g} % CI)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.savefig(path, dpi=120)


def _plot_strategies(summary: pd.DataFrame, metrics: Sequence[str], path: Path, confidence: float) -> None:
    strategies = _strategies(summary)
    cols = 3
    rows = math.ceil(len(metrics) / cols)
    fig = _figure(4.0 * cols, 3.0 * rows)
    axes = np.atleast_1d(fig.subplots(rows, cols)).ravel()
    for ax, m in zip(axes, metrics, strict=False):
        sel = summary[summary["metric"] == m].set_index("strategy")
        means = [float(sel.at[s, "mean"]) if s in sel.index else math.nan for s in strategies]
        halves = [float(sel.at[s, "ci_half_width"]) if s in sel.index else math.nan for s in strategies]
        ax.bar(
            range(len(strategies)),
            np.nan_to_num(means),
            yerr=np.nan_to_num(halves),
            capsize=4,
            color=[_color(s) or "grey" for s in strategies],
        )
        ax.set_xticks(range(len(strategies)), [display_name(s).split(" ")[0] for s in strategies], fontsize=8)
        ax.set_title(METRIC_LABELS.get(m, m), fontsize=9)
        ax.grid(axis="y", alpha=0.3)
    for ax in axes[len(metrics) :]:
        ax.set_visible(False)
    fig.suptitle(f"Mean ± {100 * confidence:g} % CI over seeds", fontsize=10)
    fig.savefig(path, dpi=120)


def build_report(
    results: str | Path | pd.DataFrame,
    out_dir: str | Path,
    *,
    confidence: float = 0.95,
    plots: bool = True,
) -> ReportFiles:
    """Write the statistics, tables and plots of a sweep's results.

    Parameters
    ----------
    results
        A results store (the sweep's ``--out`` folder, its ``runs/`` folder) or the
        DataFrame of :func:`~fleetwatch.experiments.store.load_results`.
    out_dir
        Folder to write into (created).
    confidence
        Confidence level of the intervals.
    plots
        Also draw the plots.

    Returns
    -------
    ReportFiles
        The paths written.
    """
    df = results if isinstance(results, pd.DataFrame) else load_results(results)
    out = Path(out_dir)
    (out / "plots").mkdir(parents=True, exist_ok=True)
    ok = df[df["status"] == "ok"]
    keys = point_columns(ok if not ok.empty else df)
    df = add_common_horizon(df, keys)
    metrics = [m for m in (*METRICS, *COMMON_COLUMNS) if m in df.columns]
    summary = summarize(df, metrics=metrics, by=keys, confidence=confidence)
    comp = paired_comparisons(df, metrics=[*MAIN_METRICS, "aoi_pct"], by=keys, confidence=confidence)
    files = ReportFiles(
        out_dir=out,
        summary_csv=out / "summary.csv",
        comparisons_csv=out / "comparisons.csv",
        table_md=out / "table.md",
        table_tex=out / "table.tex",
        report_md=out / "report.md",
    )
    summary.to_csv(files.summary_csv, index=False)
    comp.to_csv(files.comparisons_csv, index=False)

    pct = f"{100 * confidence:g}"
    md_tables, tex_tables = [], []
    for i, point in enumerate(_points(summary, keys) if not summary.empty else []):
        heading = f"### {_point_title(point)}\n\n" if point else ""
        t_note = _horizon_note(df, point)
        md_tables.append(
            heading
            + f"At the common horizon: {t_note}\n\n"
            + markdown_table(summary, point, MAIN_METRICS)
            + f"\n{_OWN_NOTE}\n\n"
            + markdown_table(summary, point, OWN_METRICS)
        )
        tex_tables.append(
            latex_table(
                summary,
                point,
                label=f"tab:sweep-{i + 1}",
                confidence=confidence,
                metrics=MAIN_METRICS,
                note=t_note,
            )
            + latex_table(
                summary,
                point,
                label=f"tab:sweep-{i + 1}-own",
                confidence=confidence,
                metrics=OWN_METRICS,
                note=_OWN_NOTE,
            )
        )
    note = (
        f"Cells: mean ± {pct} % Student-t confidence interval half-width over the n seeds "
        "that finished; – where undefined. The first table of each point measures every "
        "strategy of a seed over one span, the seed's common horizon T*; the second, "
        "each over its own.\n\n"
    )
    files.table_md.write_text(note + "\n".join(md_tables), encoding="utf-8")
    tex = "% requires \\usepackage{booktabs}\n" + "\n".join(tex_tables)
    files.table_tex.write_text(tex, encoding="utf-8")

    if plots and not summary.empty:
        if keys:
            for param in keys:
                for m in MAIN_METRICS:
                    if m not in metrics:
                        continue
                    path = out / "plots" / f"{_safe(m)}_vs_{_safe(param)}.png"
                    _plot_vs_param(summary, keys, param, m, path, confidence)
                    files.plots.append(path)
        else:
            path = out / "plots" / "strategies.png"
            _plot_strategies(summary, [m for m in MAIN_METRICS if m in metrics], path, confidence)
            files.plots.append(path)

    bad = df[df["status"] != "ok"]
    if not bad.empty:
        files.failures_csv = out / "failures.csv"
        cols = [c for c in ("run_id", "strategy", "status", "point", "error") if c in bad.columns]
        bad[cols].to_csv(files.failures_csv, index=False)

    files.report_md.write_text(
        _report_md(df, keys, note, md_tables, comp, bad, files, confidence), encoding="utf-8"
    )
    return files


def _report_md(
    df: pd.DataFrame,
    keys: Sequence[str],
    note: str,
    md_tables: Sequence[str],
    comp: pd.DataFrame,
    bad: pd.DataFrame,
    files: ReportFiles,
    confidence: float,
) -> str:
    counts = df["status"].value_counts()
    sweeps = ", ".join(sorted(str(s) for s in df["sweep"].dropna().unique())) if "sweep" in df else ""
    seeds = sorted(df["seed"].unique().tolist()) if "seed" in df else []
    lines = [
        f"# Sweep report{': ' + sweeps if sweeps else ''}",
        "",
        f"- runs: {len(df)} ({', '.join(f'{counts.get(s, 0)} {s}' for s in ('ok', 'failed', 'crashed'))})",
        f"- strategies: {', '.join(_strategies(df))}",
        f"- seeds: {len(seeds)} ({', '.join(str(s) for s in seeds[:20])}{' …' if len(seeds) > 20 else ''})",
        f"- parameter points vary in: {', '.join(keys) if keys else 'nothing (one point)'}",
    ]
    versions = (
        sorted(str(v) for v in df["fleetwatch_version"].dropna().unique())
        if "fleetwatch_version" in df
        else []
    )
    if versions:
        lines.append(f"- fleetwatch version: {', '.join(versions)}")
    lines += [
        "",
        "## Table I",
        "",
        note + "\n".join(md_tables),
        "## Paired comparisons on common seeds",
        "",
        "Differences are first − second strategy, over the seeds both finished at the point. "
        "Both tests are two-sided; the Wilcoxon column names how its p-value was computed.",
        "",
        _comparisons_md(comp, keys, confidence),
    ]
    if files.plots:
        lines += ["## Plots", ""]
        lines += [f"![{p.stem}](plots/{p.name})" for p in files.plots]
        lines.append("")
    if not bad.empty:
        lines += [
            "## Runs without a result",
            "",
            "| run | strategy | status | point | error |",
            "|---|---|---|---|---|",
        ]
        for r in bad.itertuples(index=False):
            err = str(getattr(r, "error", "")).replace("|", "\\|")
            lines.append(f"| {r.run_id} | {r.strategy} | {r.status} | {getattr(r, 'point', '')} | {err} |")
        lines.append("")
    return "\n".join(lines) + "\n"
