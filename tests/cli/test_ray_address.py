"""`fleetwatch sweep --ray ADDRESS` where no cluster answers: one line, exit 2, quickly."""

from __future__ import annotations

import importlib.util
import socket
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from .conftest import run_cli


def _closed_port() -> int:
    """A loopback port nothing listens on (bound, then released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_closed_port_fails_fast(tmp_path: Path, sweep_file: Path) -> None:
    """A closed loopback port: one line naming the address, exit 2, well within the timeout,
    and no results folder is created."""
    address = f"127.0.0.1:{_closed_port()}"
    out = tmp_path / "res"
    t0 = time.monotonic()
    done = run_cli(["sweep", str(sweep_file), "--ray", address, "--out", str(out), "--no-progress"], tmp_path)
    assert time.monotonic() - t0 < 30
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fleetwatch: error: no Ray cluster answers at"), lines
    assert address in lines[0]
    assert not out.exists()


@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="needs the ray extra")
def test_silent_listener_gives_up_after_ray_timeout(tmp_path: Path, sweep_file: Path) -> None:
    """A port that accepts connections but is no Ray cluster: a one-line error within
    --ray-timeout (plus start-up), exit 2, no traceback."""
    with socket.socket() as srv:
        srv.bind(("127.0.0.1", 0))
        srv.listen(8)
        address = f"127.0.0.1:{srv.getsockname()[1]}"
        t0 = time.monotonic()
        done = run_cli(
            ["sweep", str(sweep_file), "--ray", address, "--ray-timeout", "3", "--no-progress"],
            tmp_path,
            timeout=90,
        )
        elapsed = time.monotonic() - t0
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fleetwatch: error: "), done.stderr
    assert address in lines[0]
    assert elapsed < 30


def test_ray_timeout_must_be_positive(sweep_file: Path, one_line_error: Callable[[list[str]], str]) -> None:
    """--ray-timeout 0 is a one-line option error."""
    line = one_line_error(["sweep", str(sweep_file), "--ray", "127.0.0.1:1", "--ray-timeout", "0"])
    assert "--ray-timeout 0.0 must be positive" in line
