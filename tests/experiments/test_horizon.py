"""Sweeps: the common horizon T* per seed and parameter point, from the results store."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd
import pytest

from fleetwatch import Parameters
from fleetwatch.experiments.horizon import add_common_horizon
from fleetwatch.experiments.report import build_report
from fleetwatch.experiments.runner import run_sweep
from fleetwatch.experiments.stats import point_columns
from fleetwatch.experiments.store import load_results
from fleetwatch.params import STRATEGIES
from tests.experiments.doubles import fake_run


def horizon_run(params: Parameters, strategy: str) -> dict[str, Any]:
    """:func:`fake_run` with a horizon that depends on strategy, seed and fleet size:
    ``1000 + 100·index + 50·seed + 10·n_drones`` s, and a mean last visit of
    ``300 + seed`` s (decentralized, index 2, is the slowest of shortest/decentralized)."""
    m = fake_run(params, strategy)
    i, s, n = STRATEGIES.index(strategy), params.seed, params.fleet.n_drones
    m["horizon_s"] = 1000.0 + 100.0 * i + 50.0 * s + 10.0 * n
    m["mean_last_visit_s"] = 300.0 + s
    m["aoi_pct"] = 100.0 * (1.0 - m["mean_last_visit_s"] / m["horizon_s"])
    return m


def _t_star(seed: int, n: int) -> float:
    return 1000.0 + 100.0 * STRATEGIES.index("decentralized") + 50.0 * seed + 10.0 * n


def test_store_groups_by_seed_and_point(tmp_path: Path, write_sweep: Callable[..., Path]) -> None:
    """Each (seed, fleet size) group gets its own T* = the slowest strategy's horizon,
    never another seed's or point's; the AoI at T* is 100 (1 − mean last visit / T*);
    the report's main table shows its mean, the own-horizon table the own AoI."""
    run_sweep(write_sweep(), tmp_path / "r", workers=1, run_fn=horizon_run, progress=False)
    df = load_results(tmp_path / "r")
    keys = point_columns(df)
    assert keys == ["fleet.n_drones"]
    out = add_common_horizon(df, keys)
    for _, row in out.iterrows():
        seed, n = int(row["seed"]), int(row["fleet.n_drones"])
        t = _t_star(seed, n)
        assert row["horizon_common_s"] == t
        assert row["aoi_common_pct"] == pytest.approx(100.0 * (1.0 - (300.0 + seed) / t))
    files = build_report(tmp_path / "r", tmp_path / "rep", plots=False)
    s = pd.read_csv(files.summary_csv)
    sel = s[(s["strategy"] == "shortest") & (s["fleet.n_drones"] == 3)].set_index("metric")
    expect = [100.0 * (1.0 - (300.0 + k) / _t_star(k, 3)) for k in range(4)]
    assert sel.at["aoi_common_pct", "mean"] == pytest.approx(sum(expect) / 4)
    assert sel.at["horizon_common_s", "mean"] == pytest.approx(sum(_t_star(k, 3) for k in range(4)) / 4)
    md = files.table_md.read_text(encoding="utf-8")
    assert md.index("Avg. AoI at T* (%)") < md.index("own horizon") < md.rindex("Avg. AoI (%)")
    assert f"T* = {sum(_t_star(k, 3) for k in range(4)) / 4:,.1f} s on average over 4 seed(s)" in md


def test_failed_runs_and_old_stores() -> None:
    """Rows that did not finish get NaN and do not set T*; a store without
    ``mean_last_visit_s`` gets it back from ``horizon_s`` and ``aoi_pct``."""
    df = pd.DataFrame(
        {
            "seed": [0, 0, 0],
            "strategy": ["shortest", "distributed", "centralized"],
            "status": ["ok", "ok", "failed"],
            "horizon_s": [100.0, 200.0, float("nan")],
            "aoi_pct": [62.5, 50.0, float("nan")],
        }
    )
    out = add_common_horizon(df, [])
    assert list(out["horizon_common_s"][:2]) == [200.0, 200.0] and pd.isna(out["horizon_common_s"][2])
    assert out["aoi_common_pct"][0] == pytest.approx(81.25)
    assert out["aoi_common_pct"][1] == pytest.approx(50.0)
