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


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_run_with_planner_workers_interrupted_from_terminal(tmp_path: Path, sig: signal.Signals) -> None:
    """With a planner process pool and the signal sent to the whole process group (a
    terminal's Ctrl-C): one line, no leaked-semaphore warning, an old run folder unchanged."""
    config = tmp_path / "two.toml"
    config.write_text("[simulation]\nplanner_workers = 2\n", encoding="utf-8")
    out = tmp_path / "r"
    out.mkdir()
    (out / "table.md").write_text("old run", encoding="utf-8")
    proc = _start(["run", "--config", str(config), "--quiet", "--out", str(out)], tmp_path)
    _wait_for(out / f".partial-{proc.pid}", proc)
    time.sleep(2.0)  # into the simulation, with the pool started
    err = _interrupt(proc, sig, group=True)
    _check_ended(proc, err, sig)
    assert [p.name for p in out.iterdir()] == ["table.md"]
    assert (out / "table.md").read_text(encoding="utf-8") == "old run"


@pytest.mark.slow
def test_plot_interrupted_leaves_no_figure(tmp_path: Path, run_folder: Path) -> None:
    """`fleetwatch plot` stopped while drawing: exit 143 and no figures folder."""
    out = tmp_path / "figs"
    proc = _start(["plot", str(run_folder), "--out", str(out)], tmp_path)
    _wait_for(out / f".partial-{proc.pid}", proc)
    err = _interrupt(proc, signal.SIGTERM)
    _check_ended(proc, err, signal.SIGTERM)
    assert not out.exists()
