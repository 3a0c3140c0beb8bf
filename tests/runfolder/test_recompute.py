"""Metrics recomputed from a run folder's saved logs by independent code."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fleetwatch.network import RoadNetwork
from fleetwatch.params import STRATEGIES
from fleetwatch.runfolder import RECOMPUTED_KEYS, recompute_metrics
from fleetwatch.runfolder.schema import SAVED_METRIC_KEYS


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_metrics_recomputed_from_logs_equal_reported(
    real_run_dir: Path, grid6: RoadNetwork, strategy: str
) -> None:
    """Every metric recomputed from the saved logs and config equals the reported one."""
    out = real_run_dir
    reported = json.loads((out / strategy / "metrics.json").read_text())
    reported |= json.loads((out / strategy / "timing.json").read_text())
    again = recompute_metrics(out / strategy, network=grid6)
    assert set(again) == set(RECOMPUTED_KEYS)
    for key in RECOMPUTED_KEYS:
        if isinstance(reported[key], float):
            assert again[key] == pytest.approx(reported[key], rel=1e-9, abs=1e-9), key
        else:
            assert again[key] == reported[key], key
    assert set(json.loads((out / strategy / "metrics.json").read_text())) == set(SAVED_METRIC_KEYS)
