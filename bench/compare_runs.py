"""Compare two run folders exactly (a refactoring must not change a single float).

Usage::

    python bench/compare_runs.py RUN_A RUN_B

Compares, for every strategy folder present in either run:

- every ``metrics.json`` value with ``==`` (floats included), except the measured
  timings ``wall_s`` and ``cpu_s_per_call``;
- every Parquet log table column by column, exactly (NaN equal to NaN), except the
  measured timing columns ``cpu_s`` and ``wall_s`` of ``planner_calls``;
- ``stations.json``.

Prints one line per strategy and a summary; exits 1 on any difference, 0 otherwise.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

TIMING_METRICS = frozenset({"wall_s", "cpu_s_per_call"})
TIMING_COLUMNS = {"planner_calls": frozenset({"cpu_s", "wall_s"})}


def _strategies(run: Path) -> set[str]:
    return {p.parent.name for p in run.glob("*/metrics.json")}


def _same_column(a: Any, b: Any) -> bool:
    x, y = np.asarray(a), np.asarray(b)
    if x.shape != y.shape or x.dtype != y.dtype:
        return False
    if x.dtype.kind == "f":
        return bool(np.array_equal(x, y, equal_nan=True))
    return bool(np.array_equal(x, y))


def compare_metrics(a: Path, b: Path) -> list[str]:
    """Differences between two ``metrics.json`` files (timings skipped)."""
    ma = json.loads((a / "metrics.json").read_text(encoding="utf-8"))
    mb = json.loads((b / "metrics.json").read_text(encoding="utf-8"))
    out = []
    for key in sorted(set(ma) | set(mb)):
        if key in TIMING_METRICS:
            continue
        if key not in ma or key not in mb:
            out.append(f"metrics.json: {key} only in one run")
        elif ma[key] != mb[key]:
            out.append(f"metrics.json: {key}: {ma[key]!r} != {mb[key]!r}")
    return out


def compare_tables(a: Path, b: Path) -> tuple[list[str], int]:
    """Differences between the Parquet logs of two strategy folders, and the number
    of columns compared."""
    out: list[str] = []
    n_cols = 0
    names = sorted({p.stem for p in a.glob("*.parquet")} | {p.stem for p in b.glob("*.parquet")})
    for name in names:
        fa, fb = a / f"{name}.parquet", b / f"{name}.parquet"
        if not (fa.exists() and fb.exists()):
            out.append(f"{name}.parquet only in one run")
            continue
        skip = TIMING_COLUMNS.get(name, frozenset())
        # Folders of format 1 kept the timing columns in the Parquet file; later ones
        # keep them in timing.json: compare what both have besides them.
        ta, tb = (_drop(pq.read_table(f), skip) for f in (fa, fb))
        if ta.schema != tb.schema:
            out.append(f"{name}: schemas differ")
            continue
        if ta.num_rows != tb.num_rows:
            out.append(f"{name}: {ta.num_rows} rows != {tb.num_rows} rows")
            continue
        for col in ta.column_names:
            if col in skip:
                continue
            n_cols += 1
            ca = ta.column(col).to_numpy(zero_copy_only=False)
            cb = tb.column(col).to_numpy(zero_copy_only=False)
            if not _same_column(ca, cb):
                out.append(f"{name}.{col}: values differ")
    return out, n_cols


def _drop(table: pa.Table, columns: frozenset[str]) -> pa.Table:
    """``table`` without the named columns (those it has)."""
    return table.drop_columns([c for c in table.column_names if c in columns])


def compare_runs(run_a: Path, run_b: Path) -> list[str]:
    """All differences between two run folders, printing a line per strategy."""
    diffs: list[str] = []
    sa, sb = _strategies(run_a), _strategies(run_b)
    if sa != sb:
        diffs.append(f"strategies differ: {sorted(sa)} vs {sorted(sb)}")
    for f in ("stations.json",):
        if (run_a / f).read_text(encoding="utf-8") != (run_b / f).read_text(encoding="utf-8"):
            diffs.append(f"{f} differs")
    for s in sorted(sa & sb):
        d = compare_metrics(run_a / s, run_b / s)
        t, n_cols = compare_tables(run_a / s, run_b / s)
        status = "identical" if not (d or t) else f"{len(d) + len(t)} differences"
        print(f"{s:>14}: metrics and {n_cols} log columns {status}")
        diffs += [f"{s}: {x}" for x in d + t]
    return diffs


def main(argv: list[str] | None = None) -> int:
    """Compare two run folders; exit 1 on any difference."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_a", type=Path)
    ap.add_argument("run_b", type=Path)
    args = ap.parse_args(argv)
    diffs = compare_runs(args.run_a, args.run_b)
    for d in diffs:
        print("DIFF", d)
    print(f"{args.run_a} vs {args.run_b}: " + ("IDENTICAL" if not diffs else f"{len(diffs)} differences"))
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
