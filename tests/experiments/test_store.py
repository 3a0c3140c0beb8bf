"""The results store of a sweep, in process: rows, atomic files, resume status, locking."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from fleetwatch import __version__
from fleetwatch._errors import FleetwatchError
from fleetwatch.experiments.store import (
    METRICS,
    RUNS_DIR,
    STATUSES,
    TABLE1_METRICS,
    TIMING_METRICS,
    finished_runs,
    load_results,
    lock_store,
    make_row,
    remove_stale_tmp,
    write_row,
)
from fleetwatch.experiments.sweepfile import RunSpec, run_id
from fleetwatch.params import Parameters
from fleetwatch.runfolder.schema import TABLE1_KEYS
from tests.experiments.doubles import fake_run


def _spec(seed: int = 1, strategy: str = "shortest", n_drones: int = 3) -> RunSpec:
    params = Parameters(seed=seed).replace(**{"fleet.n_drones": n_drones})
    return RunSpec(
        run_id=run_id(params, strategy),
        strategy=strategy,
        params=params,
        point={"strategy": strategy, "seed": seed, "fleet.n_drones": n_drones},
        sweep="tiny",
    )


def _ok_row(seed: int = 1, strategy: str = "shortest") -> dict:
    spec = _spec(seed, strategy)
    return make_row(
        spec,
        status="ok",
        metrics=fake_run(spec.params, strategy),
        started_at="2026-01-01T00:00:00Z",
        finished_at="2026-01-01T00:00:01Z",
        run_wall_s=1.5,
    )


def test_metric_column_lists() -> None:
    """Table I metrics come first and in order; timing columns include the run wall time."""
    assert TABLE1_METRICS == TABLE1_KEYS
    assert METRICS[: len(TABLE1_KEYS)] == TABLE1_KEYS
    assert "fallbacks" not in METRICS and len(set(METRICS)) == len(METRICS)
    assert TIMING_METRICS[-1] == "run_wall_s"
    assert STATUSES == ("ok", "failed", "crashed")


def test_ok_row_holds_ids_params_point_and_metrics() -> None:
    """An ok row carries the run's ids, flattened parameters, swept point and float metrics."""
    spec = _spec(seed=4, strategy="decentralized")
    metrics = fake_run(spec.params, "decentralized")
    row = make_row(spec, status="ok", metrics=metrics, started_at="a", finished_at="b", run_wall_s=2)
    assert row["run_id"] == spec.run_id and row["sweep"] == "tiny"
    assert row["strategy"] == "decentralized" and row["status"] == "ok"
    assert row["error"] == "" and row["traceback"] == ""
    assert row["seed"] == 4 and row["fleet.n_drones"] == 3
    assert row["config_toml"] == spec.params.to_toml()
    assert json.loads(row["point"]) == spec.point
    # Keys sorted: the stored text does not depend on the order a dict was built in.
    assert row["point"] == '{"fleet.n_drones": 3, "seed": 4, "strategy": "decentralized"}'
    assert json.loads(row["swept"]) == ["strategy", "seed", "fleet.n_drones"]
    for name in METRICS:
        assert isinstance(row[name], float), name
    assert row["planner_calls"] == float(metrics["planner_calls"])
    assert json.loads(row["fallbacks"]) == metrics["fallbacks"]
    assert json.loads(row["metrics_json"]) == metrics
    assert row["fleetwatch_version"] == __version__
    assert row["host"] == os.uname().nodename
    assert (row["started_at"], row["finished_at"]) == ("a", "b")
    assert row["run_wall_s"] == 2.0 and isinstance(row["run_wall_s"], float)


def test_failed_row_has_nan_metrics_and_the_error() -> None:
    """A failed row keeps its error and traceback; every metric is NaN, fallbacks empty."""
    row = make_row(_spec(), status="failed", error="ValueError: bad", traceback="Traceback...")
    assert (row["status"], row["error"], row["traceback"]) == ("failed", "ValueError: bad", "Traceback...")
    assert all(math.isnan(row[name]) for name in METRICS)
    assert row["fallbacks"] == "{}" and row["metrics_json"] == "{}"
    assert math.isnan(row["run_wall_s"])
    assert row["started_at"] == "" and row["finished_at"] == ""


def test_list_parameters_are_stored_as_json_text() -> None:
    """List-valued parameters become JSON text columns (one scalar per cell)."""
    spec = _spec()
    row = make_row(spec, status="crashed")
    assert json.loads(row["simulation.strategies"]) == list(spec.params.simulation.strategies)
    assert json.loads(row["fleet.charging_station_nodes"]) == list(spec.params.fleet.charging_station_nodes)


def test_bad_status_is_refused() -> None:
    """A status outside STATUSES raises, naming the allowed ones."""
    with pytest.raises(ValueError, match="status must be one of"):
        make_row(_spec(), status="done")


def test_unconvertible_metrics_become_nan_and_numpy_values_json() -> None:
    """Non-numeric metric values become NaN; numpy values in metrics are stored as JSON lists."""
    metrics = {"total_info_gain": "lots", "coverage_pct": None, "aoi_pct": [1, 2], "extra": np.arange(3)}
    metrics["planner_calls"] = np.int64(7)
    row = make_row(_spec(), status="ok", metrics=metrics)
    assert math.isnan(row["total_info_gain"]) and math.isnan(row["coverage_pct"])
    assert math.isnan(row["aoi_pct"])
    assert row["planner_calls"] == 7.0
    stored = json.loads(row["metrics_json"])
    assert stored["extra"] == [0, 1, 2] and stored["planner_calls"] == 7
    assert json.loads(make_row(_spec(), status="ok", metrics={"when": Path("x")})["metrics_json"]) == {
        "when": "x"
    }


def test_write_row_is_atomic_and_readable(tmp_path: Path) -> None:
    """write_row leaves exactly OUT/runs/<id>.parquet (no temporary), with typed columns."""
    row = _ok_row()
    path = write_row(tmp_path, row)
    assert path == tmp_path / RUNS_DIR / f"{row['run_id']}.parquet"
    assert sorted(p.name for p in (tmp_path / RUNS_DIR).iterdir()) == [path.name]
    table = pq.read_table(path)
    assert table.num_rows == 1
    types = {f.name: str(f.type) for f in table.schema}
    assert types["seed"] == "int64" and types["total_info_gain"] == "double"
    assert types["status"] == "string" and types["run_wall_s"] == "double"
    assert table.column("run_id")[0].as_py() == row["run_id"]


def test_schema_types_bools_as_bools(tmp_path: Path) -> None:
    """Booleans are stored as bool columns, not integers; empty values as strings."""
    row = dict(_ok_row())
    row["flag"] = True
    row["count"] = 3
    row["nothing"] = None
    path = write_row(tmp_path / "new" / "out", row)  # creates the missing folders
    types = {f.name: str(f.type) for f in pq.read_table(path).schema}
    assert types["flag"] == "bool" and types["count"] == "int64"
    assert types["nothing"] == "string"  # typed, so every run file has one schema


def test_writing_a_run_again_replaces_its_file(tmp_path: Path) -> None:
    """A run id has at most one file: a second write of the same run replaces the first."""
    spec = _spec()
    write_row(tmp_path, make_row(spec, status="crashed", error="killed"))
    write_row(tmp_path, make_row(spec, status="ok", metrics=fake_run(spec.params, "shortest")))
    assert finished_runs(tmp_path) == {spec.run_id: "ok"}
    assert len(list((tmp_path / RUNS_DIR).iterdir())) == 1


def test_finished_runs_reports_each_status(tmp_path: Path) -> None:
    """finished_runs maps every complete run file to its status; a missing store is empty."""
    assert finished_runs(tmp_path) == {}
    a, b = _spec(1), _spec(2)
    write_row(tmp_path, make_row(a, status="ok", metrics=fake_run(a.params, "shortest")))
    write_row(tmp_path, make_row(b, status="failed", error="ValueError: x"))
    assert finished_runs(tmp_path) == {a.run_id: "ok", b.run_id: "failed"}


@pytest.mark.parametrize("keep_bytes", [0, 4, 100, -8])
def test_damaged_run_file_is_not_finished(tmp_path: Path, keep_bytes: int) -> None:
    """A truncated or corrupted run file does not count as finished (the run is done again)."""
    good = write_row(tmp_path, _ok_row(1))
    bad = write_row(tmp_path, _ok_row(2))
    data = bad.read_bytes()
    bad.write_bytes(data[:keep_bytes] if keep_bytes >= 0 else data[:keep_bytes] + b"XXXXXXXX")
    assert finished_runs(tmp_path) == {good.stem: "ok"}


def test_foreign_files_are_not_finished(tmp_path: Path) -> None:
    """Parquet files without a status column and hidden temporaries are not finished runs."""
    good = write_row(tmp_path, _ok_row(1))
    runs = tmp_path / RUNS_DIR
    pd.DataFrame({"x": [1]}).to_parquet(runs / "notours.parquet")
    pq.write_table(pq.read_table(good), runs / ".hidden.parquet")
    assert finished_runs(tmp_path) == {good.stem: "ok"}


def test_remove_stale_tmp_deletes_only_temporaries(tmp_path: Path) -> None:
    """Only hidden .tmp files of killed writers are deleted, and counted; no store is 0."""
    assert remove_stale_tmp(tmp_path) == 0
    good = write_row(tmp_path, _ok_row(1))
    runs = tmp_path / RUNS_DIR
    (runs / ".abc.123.deadbeef.tmp").write_bytes(b"partial")
    (runs / ".def.456.cafef00d.tmp").write_bytes(b"partial")
    (runs / "visible.tmp").write_bytes(b"keep")
    assert remove_stale_tmp(tmp_path) == 2
    assert sorted(p.name for p in runs.iterdir()) == sorted([good.name, "visible.tmp"])


def test_lock_store_is_exclusive_and_released(tmp_path: Path) -> None:
    """A second lock on the same folder is refused with the fix; after release it is granted."""
    out = tmp_path / "new" / "out"
    with lock_store(out):
        assert (out / ".lock").exists()
        with (
            pytest.raises(FleetwatchError, match=r"another sweep is writing to .*--out folder"),
            lock_store(out),
        ):
            pass
    with lock_store(out):
        pass


def test_load_results_from_folder_runs_dir_or_file(tmp_path: Path) -> None:
    """load_results reads the output folder, its runs/ folder or one file, sorted by run id."""
    rows = [_ok_row(s) for s in (1, 2, 3)]
    paths = [write_row(tmp_path, r) for r in rows]
    ids = sorted(r["run_id"] for r in rows)
    (tmp_path / RUNS_DIR / ".x.tmp.parquet").write_bytes(b"junk")  # hidden: ignored
    for where in (tmp_path, tmp_path / RUNS_DIR):
        df = load_results(where)
        assert df["run_id"].tolist() == ids
        assert df.index.tolist() == [0, 1, 2]
    assert list(df.columns) == list(rows[0])  # no index column added
    paths[2].unlink()
    pair = load_results(tmp_path)
    assert sorted(pair["run_id"]) == sorted([rows[0]["run_id"], rows[1]["run_id"]])
    one = load_results(paths[1])
    assert one["run_id"].tolist() == [rows[1]["run_id"]]
    assert one["total_info_gain"].iloc[0] == rows[1]["total_info_gain"]


def test_load_results_errors_name_the_fix(tmp_path: Path) -> None:
    """Missing path, empty store and damaged files are FleetwatchErrors saying what to do."""
    with pytest.raises(FleetwatchError, match="not found; give the --out folder"):
        load_results(tmp_path / "nope")
    (tmp_path / RUNS_DIR).mkdir()
    with pytest.raises(FleetwatchError, match=r"no run results in .*run fleetwatch sweep first"):
        load_results(tmp_path)
    bad = tmp_path / RUNS_DIR / "bad.parquet"
    bad.write_bytes(b"not parquet")
    with pytest.raises(
        FleetwatchError, match=r"cannot read results file .*bad\.parquet.*delete it and rerun"
    ):
        load_results(tmp_path)
