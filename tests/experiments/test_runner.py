"""The sweep runner: local pool, Ray local mode, failures, crashes, resume, determinism."""

from __future__ import annotations

import importlib.util
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import pytest

from fleetwatch._errors import ConfigError, FleetwatchError, MissingExtraError
from fleetwatch.experiments.runner import run_sweep
from fleetwatch.experiments.store import RUNS_DIR, TIMING_METRICS, load_results, lock_store
from fleetwatch.experiments.sweepfile import load_sweep
from fleetwatch.params import Parameters
from tests.experiments.doubles import CRASH_MARKER_ENV, crash_once_run, failing_run, fake_run

REPO = Path(__file__).resolve().parents[2]
# Columns that legitimately differ between two executions of the same run.
VOLATILE = {*TIMING_METRICS, "metrics_json", "started_at", "finished_at", "host", "traceback"}


def _stable(df: pd.DataFrame) -> pd.DataFrame:
    return (
        df.drop(columns=[c for c in df.columns if c in VOLATILE]).sort_values("run_id").reset_index(drop=True)
    )


def _run_files(out: Path) -> list[Path]:
    return sorted((out / RUNS_DIR).glob("*.parquet"))


def test_local_pool_runs_everything_and_stores_full_configs(
    tmp_path: Path, write_sweep: Callable[..., Path]
) -> None:
    """16 runs on 2 workers: one file per run, readable by pandas, with the resolved config."""
    sweep = load_sweep(write_sweep())
    out = tmp_path / "out"
    res = run_sweep(sweep, out, workers=2, run_fn=fake_run, progress=False)
    assert (res.planned, res.ok, res.failed, res.crashed, res.skipped) == (16, 16, 0, 0, 0)
    assert len(_run_files(out)) == 16
    df = pd.read_parquet(out / RUNS_DIR)  # the store is a plain Parquet dataset
    assert len(df) == 16 and set(df["run_id"]) == {r.run_id for r in sweep.runs}
    by_id = {r.run_id: r for r in sweep.runs}
    for row in df.itertuples(index=False):
        spec = by_id[row.run_id]
        cfg = tmp_path / "cfg.toml"
        cfg.write_text(row.config_toml, encoding="utf-8")
        assert Parameters.from_toml(cfg) == spec.params
        assert row.total_info_gain == fake_run(spec.params, spec.strategy)["total_info_gain"]
    assert (out / "plan.json").is_file() and (out / "sweep.toml").is_file()


def test_failed_run_is_recorded_and_sweep_goes_on(tmp_path: Path, write_sweep: Callable[..., Path]) -> None:
    """Runs raising for seed 2 are stored as failed with their error; the rest finish; resume skips them."""
    out = tmp_path / "out"
    res = run_sweep(write_sweep(), out, workers=2, run_fn=failing_run, progress=False)
    assert (res.ok, res.failed) == (12, 4)
    df = load_results(out)
    bad = df[df["status"] == "failed"]
    assert set(bad["seed"]) == {2}
    assert bad["error"].str.startswith("ValueError: planted failure for seed 2").all()
    assert bad["traceback"].str.contains("Traceback").all() and bad["total_info_gain"].isna().all()
    again = run_sweep(write_sweep(), out, workers=2, run_fn=failing_run, progress=False)
    assert (again.skipped, again.ok, again.failed) == (16, 0, 0)
    retried = run_sweep(write_sweep(), out, workers=2, run_fn=fake_run, retry_failed=True, progress=False)
    assert (retried.skipped, retried.ok) == (12, 4)
    assert (load_results(out)["status"] == "ok").all() and len(_run_files(out)) == 16


def test_resume_redoes_a_run_whose_file_is_damaged(tmp_path: Path, write_sweep: Callable[..., Path]) -> None:
    """A run file truncated after the fact is not a finished run: the resume redoes that run only."""
    out = tmp_path / "out"
    run_sweep(write_sweep(), out, workers=2, run_fn=fake_run, progress=False)
    victim = _run_files(out)[3]
    victim.write_bytes(victim.read_bytes()[:50])
    again = run_sweep(write_sweep(), out, workers=2, run_fn=fake_run, progress=False)
    assert (again.skipped, again.ok) == (15, 1)
    assert len(load_results(out)) == 16


def test_same_sweep_twice_gives_identical_results(tmp_path: Path, write_sweep: Callable[..., Path]) -> None:
    """Two fresh executions of one sweep store the same rows (timing columns aside)."""
    path = write_sweep()
    run_sweep(path, tmp_path / "a", workers=2, run_fn=fake_run, progress=False)
    run_sweep(path, tmp_path / "b", workers=1, run_fn=fake_run, progress=False)
    pd.testing.assert_frame_equal(
        _stable(load_results(tmp_path / "a")), _stable(load_results(tmp_path / "b"))
    )


def test_killed_worker_is_recorded_then_redone_on_resume(
    tmp_path: Path, write_sweep: Callable[..., Path]
) -> None:
    """A worker SIGKILLed mid-run is stored as crashed, the sweep finishes, and a resume redoes only it."""
    path = write_sweep()
    out = tmp_path / "out"
    marker = tmp_path / "crashed"
    code = (
        "from fleetwatch.experiments.runner import run_sweep\n"
        "from tests.experiments.doubles import crash_once_run\n"
        f"r = run_sweep({str(path)!r}, {str(out)!r}, workers=2, run_fn=crash_once_run, progress=False)\n"
        "print(r.ok, r.failed, r.crashed)\n"
    )
    env = {**os.environ, CRASH_MARKER_ENV: str(marker), "PYTHONPATH": str(REPO)}
    proc = subprocess.run(
        [sys.executable, "-c", code],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["15", "0", "1"]
    assert marker.is_file()
    df = load_results(out)
    (crashed,) = df[df["status"] == "crashed"].itertuples(index=False)
    assert crashed.seed == 3 and "SIGKILL" in crashed.error
    res = run_sweep(path, out, workers=2, run_fn=crash_once_run, progress=False)
    assert (res.skipped, res.ok, res.crashed) == (15, 1, 0)
    df = load_results(out)
    assert len(df) == 16 and df["run_id"].is_unique and (df["status"] == "ok").all()


def test_sweep_killed_mid_run_resumes_without_loss_or_duplicates(
    tmp_path: Path, write_sweep: Callable[..., Path]
) -> None:
    """SIGKILL the whole sweep (driver and workers) after its first result; the rerun completes it.

    No run is lost, none is stored twice, finished runs are not redone, and the results
    equal those of an uninterrupted sweep.
    """
    path = write_sweep()
    out = tmp_path / "out"
    code = (
        "from fleetwatch.experiments.runner import run_sweep\n"
        "from tests.experiments.doubles import slow_run\n"
        f"run_sweep({str(path)!r}, {str(out)!r}, workers=2, run_fn=slow_run, progress=False)\n"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(
        [sys.executable, "-c", code],
        cwd=REPO,
        env=env,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 60
        while not _run_files(out):
            assert proc.poll() is None, proc.stderr.read().decode() if proc.stderr else ""
            assert time.monotonic() < deadline, "no result file within 60 s"
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and every worker of its session
        proc.wait(timeout=30)
        if proc.stderr:
            proc.stderr.close()
    before = {p.stem for p in _run_files(out)}
    assert 1 <= len(before) < 16
    res = run_sweep(path, out, workers=2, run_fn=fake_run, progress=False)
    assert res.skipped == len(before) and res.ok == 16 - len(before)
    files = _run_files(out)
    assert len(files) == 16 and not list((out / RUNS_DIR).glob(".*"))  # no leftover temporaries
    df = load_results(out)
    assert df["run_id"].is_unique and (df["status"] == "ok").all()
    run_sweep(path, tmp_path / "ref", workers=2, run_fn=fake_run, progress=False)
    pd.testing.assert_frame_equal(_stable(df), _stable(load_results(tmp_path / "ref")))


def test_timeout_records_a_crash(tmp_path: Path, write_sweep: Callable[..., Path]) -> None:
    """A run over --timeout is stopped and stored as crashed with the reason."""
    path = write_sweep('[grid]\nstrategy = ["shortest"]\nseeds = 1\n')
    res = run_sweep(path, tmp_path / "o", workers=1, run_fn=_sleepy, timeout_s=0.5, progress=False)
    assert res.crashed == 1
    assert "timed out after 0.5 s" in load_results(tmp_path / "o")["error"].iloc[0]


def _sleepy(params: Parameters, strategy: str) -> dict[str, float]:
    """Test double: sleeps far beyond any timeout the tests set."""
    time.sleep(30)
    return {}


def test_bad_options_and_concurrent_sweeps(tmp_path: Path, write_sweep: Callable[..., Path]) -> None:
    """Bad --workers/--timeout are ConfigErrors; a second sweep on a locked folder is refused."""
    path = write_sweep()
    with pytest.raises(ConfigError, match="--workers"):
        run_sweep(path, tmp_path / "o", workers=0, run_fn=fake_run, progress=False)
    with pytest.raises(ConfigError, match="--timeout"):
        run_sweep(path, tmp_path / "o", timeout_s=0, run_fn=fake_run, progress=False)
    with lock_store(tmp_path / "o"), pytest.raises(FleetwatchError, match="another sweep"):
        run_sweep(path, tmp_path / "o", workers=1, run_fn=fake_run, progress=False)


def _ray_or_skip() -> None:
    if importlib.util.find_spec("ray") is None:
        if os.environ.get("CI") == "true":
            pytest.fail("Ray is not installed but CI=true: CI must install fleetwatch[ray]")
        pytest.skip("Ray is not installed (pip install 'fleetwatch[ray]'); Ray sweeps not tested")


def test_ray_local_mode_matches_local_pool(tmp_path: Path, write_sweep: Callable[..., Path]) -> None:
    """--ray local with 2 CPUs: every run stored once, failures recorded, same rows as the local pool."""
    _ray_or_skip()
    path = write_sweep()
    res = run_sweep(
        path, tmp_path / "ray", ray_address="local", workers=2, run_fn=failing_run, progress=False
    )
    assert (res.ok, res.failed, res.crashed) == (12, 4, 0)
    run_sweep(path, tmp_path / "pool", workers=2, run_fn=failing_run, progress=False)
    pd.testing.assert_frame_equal(
        _stable(load_results(tmp_path / "ray")), _stable(load_results(tmp_path / "pool"))
    )
    again = run_sweep(
        path, tmp_path / "ray", ray_address="local", workers=2, run_fn=failing_run, progress=False
    )
    assert again.skipped == 16 and again.ok == 0


def test_ray_missing_extra_message(
    tmp_path: Path, write_sweep: Callable[..., Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Without Ray installed, --ray raises MissingExtraError naming the 'ray' extra."""
    monkeypatch.setitem(sys.modules, "ray", None)  # makes 'import ray' fail
    with pytest.raises(MissingExtraError, match=r"fleetwatch\[ray\]"):
        run_sweep(write_sweep(), tmp_path / "o", ray_address="local", run_fn=fake_run, progress=False)


def test_crash_once_double_is_harmless_without_marker() -> None:
    """The crash double behaves like fake_run when its environment variable is unset."""
    assert os.environ.get(CRASH_MARKER_ENV) is None
    p = Parameters(seed=3)
    assert crash_once_run(p, "shortest") == fake_run(p, "shortest")
