"""Fixtures of the command-line tests: a tiny real run folder, a sweep's results, a CLI runner."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from fleetwatch.cli import main
from fleetwatch.experiments.runner import run_sweep
from tests.experiments.doubles import fake_run

SRC = Path(__file__).resolve().parents[2] / "src"

ONE_RUN_SWEEP = """\
[sweep]
name = "one"

[base.fleet]
n_drones = 2

[base.demand]
n_parcels = 2

[grid]
strategy = ["shortest"]
seeds = 1
"""
"""A sweep of one tiny run."""


@pytest.fixture(scope="session")
def run_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real run folder: 2 drones, 2 parcels, the shortest strategy (about a second)."""
    out = tmp_path_factory.mktemp("cli-run") / "run"
    argv = ["run", "--strategy", "shortest", "--drones", "2", "--parcels", "2", "--quiet", "--out", str(out)]
    assert main(argv) == 0
    return out


@pytest.fixture(scope="session")
def results(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished sweep results folder (fake run function, one run)."""
    root = tmp_path_factory.mktemp("cli-sweep")
    (root / "one.toml").write_text(ONE_RUN_SWEEP, encoding="utf-8")
    run_sweep(root / "one.toml", root / "res", workers=1, run_fn=fake_run, progress=False)
    return root / "res"


@pytest.fixture
def sweep_file(tmp_path: Path) -> Path:
    """The one-run sweep file in ``tmp_path``."""
    path = tmp_path / "one.toml"
    path.write_text(ONE_RUN_SWEEP, encoding="utf-8")
    return path


@pytest.fixture
def one_line_error(capsys: pytest.CaptureFixture[str]) -> Callable[[list[str]], str]:
    """Run the CLI in-process; assert exit 2 and exactly one stderr line; return that line."""

    def check(argv: list[str]) -> str:
        code = main(argv)
        captured = capsys.readouterr()
        lines = captured.err.strip().splitlines()
        assert code == 2, captured
        assert len(lines) == 1, captured.err
        assert lines[0].startswith("fleetwatch: error: "), lines[0]
        return lines[0]

    return check


def cli_env() -> dict[str, str]:
    """The environment of a ``python -m fleetwatch`` subprocess running this tree's sources."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(SRC) + os.pathsep + env.get("PYTHONPATH", "")
    env.pop("FLEETWATCH_TRACEBACK", None)
    return env


def run_cli(argv: list[str], cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    """Run ``python -m fleetwatch ARGV`` in a subprocess and return what it did."""
    return subprocess.run(
        [sys.executable, "-m", "fleetwatch", *argv],
        cwd=cwd,
        env=cli_env(),
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )
