"""Which of the paper's Table I orderings hold, seed by seed, in a sweep's results store.

Reads the store of ``fleetwatch sweep --example table1_10seeds`` (or ``..._synthetic``)
and prints, as Markdown: per ordering, on how many seeds it holds; the ratios the paper
reports (info gain Distributed/Shortest 2.03, Decentralized/Shortest 2.25; planner
calls Decentralized/Centralized 0.37) with 95 % t-intervals over seeds; and the largest
cluster per strategy. AoI is compared at the common horizon T* of each seed.

Usage::

    python bench/table1_orderings.py SWEEP_DIR [SWEEP_DIR ...]
"""

from __future__ import annotations

import itertools
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from fleetwatch.experiments.horizon import add_common_horizon
from fleetwatch.experiments.store import load_results

ORDERINGS = (
    ("info gain: Shortest < Distributed", "total_info_gain", ("shortest", "distributed"), "<"),
    ("info gain: Distributed < Decentralized", "total_info_gain", ("distributed", "decentralized"), "<"),
    ("info gain: Decentralized ≤ Centralized", "total_info_gain", ("decentralized", "centralized"), "<="),
    (
        "coverage: Shortest < Distributed < Decentralized",
        "coverage_pct",
        ("shortest", "distributed", "decentralized"),
        "<",
    ),
    ("coverage: Decentralized ≤ Centralized", "coverage_pct", ("decentralized", "centralized"), "<="),
    (
        "AoI at T*: Decentralized < Distributed < Shortest",
        "aoi_common_pct",
        ("decentralized", "distributed", "shortest"),
        "<",
    ),
    ("AoI at T*: Centralized ≤ Decentralized", "aoi_common_pct", ("centralized", "decentralized"), "<="),
    ("calls: Decentralized < Centralized", "planner_calls", ("decentralized", "centralized"), "<"),
)
RATIOS = (
    ("info gain Distributed / Shortest", "total_info_gain", "distributed", "shortest", 2.03),
    ("info gain Decentralized / Shortest", "total_info_gain", "decentralized", "shortest", 2.25),
    ("planner calls Decentralized / Centralized", "planner_calls", "decentralized", "centralized", 0.37),
)


def load(sweep: Path) -> pd.DataFrame:
    """One row per finished run, with the AoI at its seed's common horizon T*."""
    df = load_results(sweep)
    df = df[df["status"] == "ok"]
    return add_common_horizon(df, keys=[])


def _ci(x: np.ndarray) -> str:
    h = stats.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size)
    return f"{x.mean():.2f} ± {h:.2f}"


def report(sweep: Path) -> str:
    """The Markdown tables for one sweep."""
    df = load(sweep)
    wide = {
        m: df.pivot(index="seed", columns="strategy", values=m)
        for m in df.columns
        if m not in ("seed", "strategy")
    }
    n = len(wide["total_info_gain"])
    lines = [
        f"### `{df['network'].iloc[0]}` ({n} seeds)",
        "",
        "| ordering | seeds where it holds |",
        "|---|---:|",
    ]
    for label, metric, chain, op in ORDERINGS:
        w = wide[metric].astype(float)
        ok = np.ones(n, dtype=bool)
        for a, b in itertools.pairwise(chain):
            ok &= (w[a] < w[b]).to_numpy() if op == "<" else (w[a] <= w[b]).to_numpy()
        lines.append(f"| {label} | {int(ok.sum())} / {n} |")
    lines += ["", "| ratio | this sweep (mean ± 95 % CI over seeds) | paper |", "|---|---:|---:|"]
    for label, metric, a, b, paper in RATIOS:
        w = wide[metric].astype(float)
        lines.append(f"| {label} | {_ci((w[a] / w[b]).to_numpy())} | {paper} |")
    lc = wide["largest_cluster"].astype(float)
    lines += [
        "",
        "Largest cluster (drones, mean over seeds): "
        + ", ".join(f"{s} {lc[s].mean():.1f}" for s in ("decentralized", "centralized")),
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    """Print the tables of every sweep folder given."""
    for arg in sys.argv[1:]:
        print(report(Path(arg)))


if __name__ == "__main__":
    main()
