"""Metrics recomputed from a run folder's saved logs by independent code."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fleetwatch.information import information_for
from fleetwatch.network import RoadNetwork
from fleetwatch.params import STRATEGIES, Parameters
from fleetwatch.planner.validate import BUDGET_TOL_S
from fleetwatch.runfolder import RECOMPUTED_KEYS, recompute_metrics
from fleetwatch.runfolder.read import read_frame
from fleetwatch.runfolder.schema import SAVED_METRIC_KEYS
from fleetwatch.sim import run


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_metrics_recomputed_from_logs_equal_reported(
    real_run_dir: Path, grid6: RoadNetwork, strategy: str
) -> None:
    """Every metric recomputed from the saved logs and config equals the reported one."""
    out = real_run_dir
    reported = json.loads((out / strategy / "metrics.json").read_text())
    reported |= json.loads((out / strategy / "timing.json").read_text())
    again = recompute_metrics(out / strategy, network=grid6)
    assert set(again) == set(RECOMPUTED_KEYS)
    for key in RECOMPUTED_KEYS:
        if isinstance(reported[key], float):
            assert again[key] == pytest.approx(reported[key], rel=1e-9, abs=1e-9), key
        else:
            assert again[key] == reported[key], key
    assert set(json.loads((out / strategy / "metrics.json").read_text())) == set(SAVED_METRIC_KEYS)


def test_simulated_gain_is_capped_at_r_max(tmp_path: Path, grid6: RoadNetwork) -> None:
    """With a short saturation time the cap R^max binds, and the simulator's reported gain
    still equals eq. 1 replayed from the trajectory (capped), not the uncapped sum."""
    params = Parameters().replace(
        **{
            "seed": 5,
            "fleet.n_drones": 2,
            "demand.n_parcels": 3,
            "demand.min_trip_m": 1000.0,
            "demand.max_trip_m": 1500.0,
            "information.saturation_s": 20.0,
        }
    )
    out = tmp_path / "capped"
    run(params, out_dir=out, network=grid6, strategies=("shortest",), strict=True)
    reported = json.loads((out / "shortest" / "metrics.json").read_text())["total_info_gain"]
    again = recompute_metrics(out / "shortest", network=grid6)["total_info_gain"]
    assert reported == pytest.approx(again, rel=1e-9)
    traj = read_frame(out / "shortest" / "trajectory.parquet", "trajectory")
    info = information_for(grid6, params)
    rate = info.beta * info.length_m
    last = np.zeros(grid6.n_segments)
    uncapped = 0.0
    for seg, t in zip(traj["segment"], traj["t_end_s"], strict=True):
        uncapped += rate[seg] * max(t - last[seg], 0.0)
        last[seg] = t
    assert reported < 0.5 * uncapped  # the cap is what makes the difference


@pytest.mark.parametrize("cap_s", [200.0, 0.5])
def test_recomputed_metrics_of_a_run_stopped_by_the_horizon_cap(
    tmp_path: Path, grid6: RoadNetwork, cap_s: float
) -> None:
    """A run cut by the horizon cap: recomputed end time, cap flag, delays and age of
    information equal the reported ones (only delivered parcels count; none by 0.5 s)."""
    params = Parameters().replace(
        **{
            "seed": 3,
            "fleet.n_drones": 3,
            "demand.n_parcels": 6,
            "demand.min_trip_m": 1000.0,
            "demand.max_trip_m": 1500.0,
            "planning.comm_range_m": 500.0,
            "simulation.horizon_cap_s": cap_s,
        }
    )
    out = tmp_path / "cut"
    run(params, out_dir=out, network=grid6, strategies=("decentralized",), strict=True)
    reported = json.loads((out / "decentralized" / "metrics.json").read_text())
    reported |= json.loads((out / "decentralized" / "timing.json").read_text())
    assert reported["horizon_cap_hit"] is True and reported["parcels_delivered"] < 6
    assert (reported["parcels_delivered"] > 0) == (cap_s > 1.0)
    again = recompute_metrics(out / "decentralized", network=grid6)
    for key in RECOMPUTED_KEYS:
        assert again[key] == pytest.approx(reported[key], rel=1e-9, abs=1e-9), key


def test_recompute_reads_a_version_1_folder(real_run_dir: Path, grid6: RoadNetwork, tmp_path: Path) -> None:
    """A version-1 folder (no marker; per-call CPU times in the planner log, not in
    timing.json) recomputes the same metrics, CPU per call included."""
    import shutil

    import pyarrow as pa
    import pyarrow.parquet as pq

    copy = tmp_path / "v1"
    shutil.copytree(real_run_dir, copy)
    (copy / "runfolder.json").unlink()
    folder = copy / "decentralized"
    timing = json.loads((folder / "timing.json").read_text())
    (folder / "timing.json").unlink()
    calls = pq.read_table(folder / "planner_calls.parquet")
    calls = calls.append_column("cpu_s", pa.array(timing["call_cpu_s"], type=pa.float64()))
    pq.write_table(calls, folder / "planner_calls.parquet")
    assert len(timing["call_cpu_s"]) > 0
    old = recompute_metrics(folder, network=grid6)
    new = recompute_metrics(real_run_dir / "decentralized", network=grid6)
    assert old == new
    assert old["cpu_s_per_call"] == pytest.approx(float(np.mean(timing["call_cpu_s"])), rel=1e-12)


def _edit_table(path: Path, **columns: list) -> None:
    """Replace columns of a saved log table, keeping its schema."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    df = table.to_pandas()
    for name, values in columns.items():
        df[name] = values
    pq.write_table(pa.Table.from_pandas(df, schema=table.schema, preserve_index=False), path)


def test_recompute_counts_fallbacks_overruns_clusters_and_early_scans(
    real_run_dir: Path, grid6: RoadNetwork, tmp_path: Path
) -> None:
    """On doctored logs: fallback reasons are counted by their part before ':', deliveries
    more than 1 µs over (1+α) × shortest are overruns, only merge/replan events count as
    clusters, and a scan ending before 1 s still covers its segment."""
    import shutil

    import pyarrow.parquet as pq

    copy = tmp_path / "doctored"
    shutil.copytree(real_run_dir, copy)
    folder = copy / "decentralized"
    params = Parameters.from_toml(copy / "config.toml")

    calls = pq.read_table(folder / "planner_calls.parquet").to_pandas()
    assert len(calls) >= 2
    reasons = ["time_limit: drone 3", "infeasible"] + [""] * (len(calls) - 2)
    _edit_table(folder / "planner_calls.parquet", fallback_reason=reasons)

    parcels = pq.read_table(folder / "parcels.parquet").to_pandas()
    assert len(parcels) >= 3
    short = (
        np.array(
            [
                grid6.shortest_paths.dist_m(int(o), int(d))
                for o, d in zip(parcels.origin, parcels.destination, strict=True)
            ]
        )
        / params.fleet.speed_mps
    )
    limit = (1.0 + params.planning.detour_alpha) * short
    pickup = parcels.pickup_s.to_numpy().copy()
    delivered = parcels.delivered_s.to_numpy().copy()
    pickup[:3] = 0.0
    delivered[0] = limit[0] + 2 * BUDGET_TOL_S  # over: an overrun
    delivered[1] = limit[1] + 0.5 * BUDGET_TOL_S  # within the tolerance
    delivered[2] = limit[2] + BUDGET_TOL_S  # exactly at the tolerance
    _edit_table(folder / "parcels.parquet", pickup_s=pickup, delivered_s=delivered)

    events = pq.read_table(folder / "events.parquet").to_pandas()
    kinds = ["deliver"] * len(events)
    clusters = ["1;2;3;4;5"] + ["1;2"] + [""] * (len(events) - 2)
    kinds[1] = "replan"
    _edit_table(folder / "events.parquet", kind=kinds, cluster=clusters)

    traj = pq.read_table(folder / "trajectory.parquet").to_pandas()
    _edit_table(folder / "trajectory.parquet", t_end_s=traj.t_end_s.to_numpy() / 1e5)
    assert traj.t_end_s.max() / 1e5 < 1.0

    got = recompute_metrics(folder, network=grid6)
    assert got["fallbacks"] == {"infeasible": 1, "time_limit": 1}
    assert got["budget_overruns"] == 1
    assert got["largest_cluster"] == 2
    assert got["coverage_pct"] == pytest.approx(100.0 * traj.segment.nunique() / grid6.n_segments)
