"""The sweep runner with the real simulator on a tiny scenario (default run function)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pandas as pd

from fleetwatch.experiments.report import build_report
from fleetwatch.experiments.runner import run_sweep
from fleetwatch.experiments.store import TIMING_METRICS, load_results
from fleetwatch.sim import simulate

TINY_REAL = """\
[sweep]
name = "tiny-real"

[base.fleet]
n_drones = 3

[base.demand]
n_parcels = 5

[base.planner]
planner = "fast"

[grid]
strategy = ["shortest", "decentralized"]
seeds = [0, 1]
"""


def test_real_sweep_twice_is_identical_and_matches_simulate(
    tmp_path: Path, write_sweep: Callable[..., Path]
) -> None:
    """3 drones, 5 parcels, fast planner: 4 runs on 2 workers, twice.

    Both sweeps store the same metrics, and they equal those of a direct simulate() call.
    """
    path = write_sweep(TINY_REAL)
    a = run_sweep(path, tmp_path / "a", workers=2, progress=False)
    b = run_sweep(path, tmp_path / "b", workers=2, progress=False)
    assert a.ok == b.ok == 4
    volatile = [*TIMING_METRICS, "metrics_json", "started_at", "finished_at", "host"]
    da = load_results(tmp_path / "a").drop(columns=volatile)
    db = load_results(tmp_path / "b").drop(columns=volatile)
    pd.testing.assert_frame_equal(da, db)
    assert (da["parcels_delivered"] == 5).all()
    row = da[(da["strategy"] == "decentralized") & (da["seed"] == 1)].iloc[0]
    from fleetwatch.experiments.sweepfile import load_sweep

    spec = next(r for r in load_sweep(path).runs if r.run_id == row["run_id"])
    direct = simulate(spec.params, "decentralized").metrics
    for m in ("total_info_gain", "coverage_pct", "aoi_pct", "delivery_delay_pct", "planner_calls"):
        assert row[m] == float(direct[m])
    files = build_report(tmp_path / "a", tmp_path / "rep", plots=False)
    assert "Decentralized" in files.table_md.read_text(encoding="utf-8")
