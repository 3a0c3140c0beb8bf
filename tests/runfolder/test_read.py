"""Reading run folders: typed tables, strategy order, timing, versions, one-line errors."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from fleetwatch import FleetwatchError
from fleetwatch.runfolder import FORMAT_VERSION, TABLES, RunFolder, RunFolderError, load_run
from fleetwatch.runfolder.read import folder_version


def test_load_fake_run_tables(fake_run: RunFolder) -> None:
    """The hand-made run loads with its strategies in Table I order and typed columns."""
    assert fake_run.strategies == ["shortest", "distributed", "decentralized"]
    sr = fake_run.strategy()
    assert sr.name == "decentralized"
    for table, columns in TABLES.items():
        frame = getattr(sr, table)
        assert list(frame) == [c.name for c in columns]
        for c in columns:
            assert frame[c.name].dtype.kind == {"i": "i", "f": "f", "s": "U"}[c.kind], (table, c.name)
    tr = sr.trajectory
    # Sorted by drone, then start time.
    key = tr["drone"] * 1e7 + tr["t_start_s"]
    assert np.all(np.diff(key) >= 0)
    assert fake_run.network.n_nodes == 42
    assert fake_run.comm_range_m == 300.0


def test_unknown_strategy_is_one_line_error(fake_run: RunFolder) -> None:
    """Asking for a strategy the run lacks names the ones it has."""
    with pytest.raises(RunFolderError, match="choose one of shortest, distributed, decentralized"):
        fake_run.strategy("centralized")


def test_missing_folder_and_config(tmp_path: Path) -> None:
    """A missing folder or one without config.toml is a FleetwatchError, not a traceback."""
    with pytest.raises(FleetwatchError, match="not found"):
        load_run(tmp_path / "nope")
    with pytest.raises(FleetwatchError, match=r"no config\.toml"):
        load_run(tmp_path)


def test_missing_column_is_named(fake_run_dir: Path, tmp_path: Path) -> None:
    """A trajectory without the ``leg`` column is rejected with the column's name."""
    copy = tmp_path / "run"
    shutil.copytree(fake_run_dir, copy)
    f = copy / "shortest" / "trajectory.parquet"
    pq.write_table(pq.read_table(f).drop(["leg"]), f)
    with pytest.raises(RunFolderError, match=r"lacks column\(s\) leg"):
        load_run(copy)


def test_cumulative_gain_and_coverage_match_metrics(real_run: RunFolder) -> None:
    """On a real simulator run, the curve ends at total_info_gain and visits give coverage_pct."""
    n_seg = real_run.network.n_segments
    for name in real_run.strategies:
        sr = real_run.strategy(name)
        t, g = sr.cumulative_info_gain()
        assert np.all(np.diff(t) >= 0) and np.all(np.diff(g) >= -1e-9)
        assert g[-1] == pytest.approx(sr.metrics["total_info_gain"], rel=1e-6)
        counts = sr.visit_counts(sr.horizon_s, n_seg)
        assert 100.0 * np.mean(counts > 0) == pytest.approx(sr.metrics["coverage_pct"], abs=0.01)
        last = sr.last_visit(sr.horizon_s, n_seg)
        assert np.array_equal(np.isfinite(last), counts > 0)


def test_write_read_round_trip(real_run_dir: Path, real_run: RunFolder) -> None:
    """What the simulator wrote reads back unchanged: metrics, timing, every column."""
    assert real_run.strategies == ["shortest", "distributed", "centralized", "decentralized"]
    for name in real_run.strategies:
        sr = real_run.strategy(name)
        folder = real_run_dir / name
        assert sr.metrics == json.loads((folder / "metrics.json").read_text())
        assert sr.timing == json.loads((folder / "timing.json").read_text())
        assert sr.all_metrics["cpu_s_per_call"] == sr.timing["cpu_s_per_call"]
        for table, columns in TABLES.items():
            raw = pq.read_table(folder / f"{table}.parquet").to_pydict()
            frame = getattr(sr, table)
            if table == "trajectory":  # the reader sorts it by drone, then start time
                order = np.lexsort((raw["t_start_s"], raw["drone"]))
                raw = {k: [v[i] for i in order] for k, v in raw.items()}
            for c in columns:
                np.testing.assert_array_equal(
                    frame[c.name], np.asarray(raw[c.name]), err_msg=f"{table}.{c.name}"
                )


def test_newer_format_version_is_one_line_error(real_run_dir: Path, tmp_path: Path) -> None:
    """A folder of a newer format version is refused with the version and the fix."""
    copy = tmp_path / "run"
    shutil.copytree(real_run_dir, copy)
    (copy / "runfolder.json").write_text(json.dumps({"format_version": FORMAT_VERSION + 1}))
    with pytest.raises(
        RunFolderError, match=f"format version {FORMAT_VERSION + 1}.*upgrade fleetwatch"
    ) as exc:
        load_run(copy)
    assert "\n" not in str(exc.value)
    (copy / "runfolder.json").write_text(json.dumps({"format_version": "two"}))
    with pytest.raises(RunFolderError, match="format version 'two'"):
        load_run(copy)


def test_unmarked_folder_reads_as_version_1(real_run_dir: Path, tmp_path: Path) -> None:
    """A folder written before the marker (timings in metrics.json and the planner log)
    reads as version 1: the timings are found where that version kept them."""
    copy = tmp_path / "old"
    shutil.copytree(real_run_dir, copy)
    (copy / "runfolder.json").unlink()
    for s in ("shortest", "decentralized"):
        folder = copy / s
        timing = json.loads((folder / "timing.json").read_text())
        (folder / "timing.json").unlink()
        metrics = json.loads((folder / "metrics.json").read_text())
        metrics |= {"cpu_s_per_call": timing["cpu_s_per_call"], "wall_s": timing["wall_s"]}
        (folder / "metrics.json").write_text(json.dumps(metrics))
        calls = pq.read_table(folder / "planner_calls.parquet")
        calls = calls.append_column("cpu_s", pa.array(timing["call_cpu_s"], type=pa.float64()))
        calls = calls.append_column("wall_s", pa.array(timing["call_wall_s"], type=pa.float64()))
        pq.write_table(calls, folder / "planner_calls.parquet")
    old = load_run(copy)
    new = load_run(real_run_dir)
    for s in ("shortest", "decentralized"):
        assert old.strategy(s).metrics == new.strategy(s).metrics
        assert old.strategy(s).timing == new.strategy(s).timing
        assert old.strategy(s).all_metrics == new.strategy(s).all_metrics


@pytest.mark.parametrize("version", sorted({1, FORMAT_VERSION}))
def test_folder_version_reads_every_known_version(tmp_path: Path, version: int) -> None:
    """A marker naming version 1 up to the current FORMAT_VERSION gives that version."""
    (tmp_path / "runfolder.json").write_text(json.dumps({"format_version": version}))
    assert folder_version(tmp_path) == version


def test_folder_version_without_marker_is_1(tmp_path: Path) -> None:
    """A folder without runfolder.json (written before the marker existed) is version 1."""
    assert folder_version(tmp_path) == 1


@pytest.mark.parametrize(
    "marker",
    [
        {"format_version": 0},
        {"format_version": -1},
        {"format_version": FORMAT_VERSION + 1},
        {"format_version": True},
        {"format_version": 1.0},
        {"format_version": "1"},
        {"format_version": None},
        {"version": 1},
        [1],
    ],
)
def test_folder_version_refuses_unknown_markers(tmp_path: Path, marker: object) -> None:
    """Versions outside 1..FORMAT_VERSION, non-integers (bools too) and malformed markers
    are one-line errors naming the readable range and the fix."""
    (tmp_path / "runfolder.json").write_text(json.dumps(marker))
    with pytest.raises(
        RunFolderError, match=rf"format version .*reads 1 to {FORMAT_VERSION}\); upgrade"
    ) as exc:
        folder_version(tmp_path)
    assert "\n" not in str(exc.value)


def test_folder_version_refuses_invalid_json(tmp_path: Path) -> None:
    """A marker that is not JSON is a RunFolderError saying so."""
    (tmp_path / "runfolder.json").write_text("{format_version: 2")
    with pytest.raises(RunFolderError, match="is not valid JSON"):
        folder_version(tmp_path)
