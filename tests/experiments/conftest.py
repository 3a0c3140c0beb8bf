"""Fixtures of the experiment tests: small sweep files."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

TINY_SWEEP = """\
[sweep]
name = "tiny"

[base.fleet]
n_drones = 3

[base.demand]
n_parcels = 5

[grid]
strategy = ["shortest", "decentralized"]
seeds = 4
fleet.n_drones = [3, 4]
"""
"""16 runs: 2 strategies × 4 seeds × 2 fleet sizes."""


@pytest.fixture
def write_sweep(tmp_path: Path) -> Callable[[str], Path]:
    """Write sweep-file text to ``tmp_path/sweep.toml`` and return the path."""

    def write(text: str = TINY_SWEEP, name: str = "sweep.toml") -> Path:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    return write
