"""The same seed and parameters give byte-identical run folders (timing.json aside)."""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq

from fleetwatch import Parameters
from fleetwatch.network import RoadNetwork
from fleetwatch.runfolder.schema import TABLES
from fleetwatch.sim import run


def test_two_runs_with_one_seed_write_identical_bytes(
    tmp_path: Path, grid6: RoadNetwork, small_params: Parameters
) -> None:
    """Two runs in one process: metrics.json, metrics.csv, summary.json, table.md aside,
    and every Parquet file are byte-identical; timing.json holds the timings."""
    a = run(small_params, out_dir=tmp_path / "a", network=grid6).out_dir
    b = run(small_params, out_dir=tmp_path / "b", network=grid6).out_dir
    assert a is not None and b is not None
    for name in ("runfolder.json", "config.toml", "summary.json", "stations.json"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    for s in small_params.simulation.strategies:
        for name in ("metrics.json", "metrics.csv", *(f"{t}.parquet" for t in TABLES)):
            assert (a / s / name).read_bytes() == (b / s / name).read_bytes(), (s, name)
        metrics = json.loads((a / s / "metrics.json").read_text())
        assert "wall_s" not in metrics and "cpu_s_per_call" not in metrics
        timing = json.loads((a / s / "timing.json").read_text())
        assert timing["wall_s"] > 0 and len(timing["call_cpu_s"]) == metrics["planner_calls"]


def test_parquet_metadata_has_no_timestamps(
    tmp_path: Path, grid6: RoadNetwork, small_params: Parameters
) -> None:
    """The Parquet footers hold only the writer name and the Arrow schema: no time."""
    out = run(small_params, strategies=["decentralized"], out_dir=tmp_path, network=grid6).out_dir
    assert out is not None
    for t in TABLES:
        meta = pq.read_metadata(out / "decentralized" / f"{t}.parquet")
        assert set(meta.metadata or {}) <= {b"ARROW:schema"}, t
        assert meta.created_by.startswith("parquet-cpp-arrow"), t
        assert "cpu_s" not in meta.schema.names and "wall_s" not in meta.schema.names, t
