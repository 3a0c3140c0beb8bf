"""Ctrl-C and SIGTERM: one line, exit 130 / 143, no resource warnings, no half-written output."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from .conftest import cli_env

pytestmark = pytest.mark.skipif(os.name != "posix", reason="POSIX signals")

CODES = {signal.SIGINT: 130, signal.SIGTERM: 143}


def _default_sigint() -> None:
    # A child inherits an ignored SIGINT (e.g. from a background shell job), and Python
    # then leaves it ignored; a terminal's Ctrl-C reaches a process with the default.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(argv: list[str], cwd: Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "fleetwatch", *argv],
        cwd=cwd,
        env=cli_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_sigint,
        start_new_session=True,
    )


def _wait_for(path: Path, proc: subprocess.Popen[str], timeout_s: float = 90.0) -> None:
    """Wait until ``path`` exists (the command has started its work)."""
    deadline = time.monotonic() + timeout_s
    while not path.exists():
        if proc.poll() is not None:
            _, err = proc.communicate()
            pytest.fail(f"the command ended before it was interrupted: {proc.returncode}\n{err}")
        if time.monotonic() > deadline:
            proc.kill()
            proc.communicate()
            pytest.fail(f"{path} did not appear")
        time.sleep(0.05)


def _interrupt(proc: subprocess.Popen[str], sig: signal.Signals, group: bool = False) -> str:
    """Send ``sig`` (to the process, or to its whole group as a terminal does); return stderr."""
    time.sleep(0.5)
    if group:
        os.killpg(proc.pid, sig)
    else:
        proc.send_signal(sig)
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail("the command did not end within 60 s of the signal")
    return err


def _check_ended(proc: subprocess.Popen[str], err: str, sig: signal.Signals) -> None:
    assert proc.returncode == CODES[sig], err
    # fleetwatch's own one-line warnings (e.g. a figure that cannot be drawn) may come first.
    lines = [ln for ln in err.strip().splitlines() if not ln.startswith("fleetwatch: warning: ")]
    assert lines == ["fleetwatch: interrupted"], err
    assert "leaked" not in err and "Traceback" not in err


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_run_interrupted_leaves_no_folder(tmp_path: Path, sig: signal.Signals) -> None:
    """`fleetwatch run` stopped mid-simulation: one line, 130 / 143, no run folder at all."""
    out = tmp_path / "runs" / "r"
    proc = _start(["run", "--quiet", "--out", str(out)], tmp_path)
    _wait_for(out / f".partial-{proc.pid}", proc)
    err = _interrupt(proc, sig)
    _check_ended(proc, err, sig)
    assert list(tmp_path.iterdir()) == []


def _pool_workers(pid: int) -> int:
    """Number of multiprocessing spawn children of ``pid`` (the planner's process pool)."""
    n = 0
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            ppid = int((proc / "stat").read_text().rsplit(")", 1)[1].split()[1])
            cmd = (proc / "cmdline").read_bytes()
        except (OSError, IndexError, ValueError):
            continue
        n += ppid == pid and b"multiprocessing.spawn" in cmd
    return n


def _run_with_pool(tmp_path: Path) -> tuple[subprocess.Popen[str], Path]:
    """Start a run with a planner process pool (an old run folder in --out); return once the
    pool's workers have started and finished importing."""
    config = tmp_path / "two.toml"
    config.write_text("[simulation]\nplanner_workers = 2\n", encoding="utf-8")
    out = tmp_path / "r"
    out.mkdir()
    (out / "table.md").write_text("old run", encoding="utf-8")
    proc = _start(["run", "--config", str(config), "--quiet", "--out", str(out)], tmp_path)
    deadline = time.monotonic() + 90
    while _pool_workers(proc.pid) < 2:
        if proc.poll() is not None or time.monotonic() > deadline:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
            pytest.fail("the planner pool did not start")
        time.sleep(0.1)
    time.sleep(3.0)  # the workers import fleetwatch, then wait for work
    return proc, out


def _check_old_folder(out: Path) -> None:
    assert [p.name for p in out.iterdir()] == ["table.md"]
    assert (out / "table.md").read_text(encoding="utf-8") == "old run"


needs_proc = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")


@pytest.mark.slow
@needs_proc
@pytest.mark.parametrize(
    ("sig", "group"),
    [(signal.SIGINT, False), (signal.SIGTERM, False), (signal.SIGTERM, True)],
    ids=["SIGINT", "SIGTERM", "SIGTERM-group"],
)
def test_run_with_planner_pool_interrupted(tmp_path: Path, sig: signal.Signals, group: bool) -> None:
    """With the planner's process pool running: one line, no leaked-semaphore warning, the
    old run folder unchanged (signal to the main process, or SIGTERM to the whole group)."""
    proc, out = _run_with_pool(tmp_path)
    err = _interrupt(proc, sig, group=group)
    _check_ended(proc, err, sig)
    _check_old_folder(out)


@pytest.mark.slow
@needs_proc
def test_run_with_planner_pool_ctrl_c_from_terminal(tmp_path: Path) -> None:
    """SIGINT to the whole process group (a terminal's Ctrl-C) with the planner pool running:
    one line only, exit 130, the old run folder unchanged."""
    proc, out = _run_with_pool(tmp_path)
    err = _interrupt(proc, signal.SIGINT, group=True)
    _check_ended(proc, err, signal.SIGINT)
    _check_old_folder(out)


@pytest.mark.slow
def test_plot_interrupted_leaves_no_figure(tmp_path: Path, run_folder: Path) -> None:
    """`fleetwatch plot` stopped while drawing: exit 143 and no figures folder.

    The small run is drawn in about a second, so on a busy machine the command can
    finish between the moment its partial folder appears and the signal: such a try
    (exit 0, figures complete) is repeated, up to five times."""
    for attempt in range(5):
        out = tmp_path / f"figs{attempt}"
        proc = _start(["plot", str(run_folder), "--out", str(out)], tmp_path)
        _wait_for(out / f".partial-{proc.pid}", proc)
        err = _interrupt(proc, signal.SIGTERM)
        if proc.returncode == 0 and out.is_dir():
            continue  # finished before the signal arrived
        _check_ended(proc, err, signal.SIGTERM)
        assert not out.exists()
        return
    pytest.fail("the plot finished before the signal in five tries")
