"""`fleetwatch sweep --ray ADDRESS` where no cluster answers: one line, exit 2, quickly."""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from fleetwatch._errors import FleetwatchError
from fleetwatch.experiments._ray import _init_within, probe_address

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


class _HangingRay:
    """Stands in for the ray module: ``init`` never answers (no traffic at all)."""

    def __init__(self) -> None:
        self.release = threading.Event()

    def init(self, **kwargs: object) -> None:
        self.release.wait(10)


def test_cluster_that_never_answers_gives_up_after_the_timeout() -> None:
    """ray.init that hangs (a port that accepts but is no Ray cluster) is given up after
    --ray-timeout with a one-line error naming the address and the option."""
    fake = _HangingRay()
    t0 = time.monotonic()
    with pytest.raises(FleetwatchError, match=r"did not answer within 0.3 s.*--ray-timeout") as info:
        _init_within(fake, "127.0.0.1:6379", 0.3, {})
    fake.release.set()
    assert time.monotonic() - t0 < 5
    assert "127.0.0.1:6379" in str(info.value) and "\n" not in str(info.value)


def test_probe_reads_ray_client_addresses() -> None:
    """The probe connects to host:port of 'ray://host:port' and of 'host:port'; a closed port fails."""
    with socket.socket() as srv:
        srv.bind(("127.0.0.1", 0))
        srv.listen(2)
        port = srv.getsockname()[1]
        probe_address(f"ray://127.0.0.1:{port}", 2.0)
        probe_address(f"127.0.0.1:{port}", 2.0)
    with pytest.raises(FleetwatchError, match=r"no Ray cluster answers at 'ray://127\.0\.0\.1:"):
        probe_address(f"ray://127.0.0.1:{_closed_port()}", 2.0)


def test_ray_timeout_must_be_positive(sweep_file: Path, one_line_error: Callable[[list[str]], str]) -> None:
    """--ray-timeout 0 is a one-line option error."""
    line = one_line_error(["sweep", str(sweep_file), "--ray", "127.0.0.1:1", "--ray-timeout", "0"])
    assert "--ray-timeout 0.0 must be positive" in line
