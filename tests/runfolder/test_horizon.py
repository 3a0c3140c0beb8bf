"""Table I at the run's common horizon T*: the slowest strategy's last delivery."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from fleetwatch import Parameters
from fleetwatch.network import RoadNetwork
from fleetwatch.runfolder.horizon import aoi_at, common_horizon_metrics, mean_last_visit
from fleetwatch.runfolder.metrics import metrics_from_logs
from fleetwatch.runfolder.table import format_markdown, format_text, table_rows
from tests.conftest import grid_network


def _tables(scans: list[tuple[int, float]], delivered_s: float) -> dict[str, dict[str, list[Any]]]:
    """Logs of one drone that scans ``(segment, t)`` and delivers one parcel (0 → 3)."""
    return {
        "trajectory": {
            "segment": [s for s, _ in scans],
            "t_end_s": [t for _, t in scans],
            "info_gain": [1.0] * len(scans),
            "battery_pct": [50.0] * len(scans),
        },
        "planner_calls": {"cpu_s": [], "fallback_reason": []},
        "events": {"cluster": [], "kind": []},
        "parcels": {
            "origin": [0],
            "destination": [3],
            "pickup_s": [0.0],
            "delivered_s": [delivered_s],
            "delay_pct": [0.0],
            "refused": [0],
        },
        "drones": {"start_battery_pct": [60.0]},
    }


@pytest.fixture
def two_strategies() -> dict[str, dict[str, Any]]:
    """Hand-made logs on a 2 × 2 grid (4 segments): ``shortest`` ends at 100 s having
    scanned segments 0 (50 s) and 1 (100 s); ``decentralized`` ends at 200 s having
    scanned 0 (50 s), 2 (150 s) and 3 (200 s)."""
    net: RoadNetwork = grid_network(2, 2, 100.0)
    assert net.n_segments == 4
    params = Parameters()
    logs = {
        "shortest": _tables([(0, 50.0), (1, 100.0)], 100.0),
        "decentralized": _tables([(0, 50.0), (2, 150.0), (3, 200.0)], 200.0),
    }
    return {s: metrics_from_logs(t, network=net, params=params, wall_s=0.0) for s, t in logs.items()}


def test_hand_made_two_strategies_coverage_and_aoi(two_strategies: dict[str, dict[str, Any]]) -> None:
    """Known values: own AoI 62.5 % / 50 %; at T* = 200 s the faster strategy's AoI is
    100 (1 − 37.5/200) = 81.25 %, the slower one's unchanged; coverage is the own."""
    short, dec = two_strategies["shortest"], two_strategies["decentralized"]
    assert short["coverage_pct"] == 50.0 and dec["coverage_pct"] == 75.0
    assert short["mean_last_visit_s"] == 37.5 and dec["mean_last_visit_s"] == 100.0
    assert short["aoi_pct"] == pytest.approx(62.5) and dec["aoi_pct"] == pytest.approx(50.0)
    common = common_horizon_metrics(two_strategies)
    assert {c["horizon_common_s"] for c in common.values()} == {200.0}
    assert common["shortest"]["aoi_common_pct"] == pytest.approx(81.25)
    assert common["decentralized"]["aoi_common_pct"] == pytest.approx(50.0)
    assert "T* = 200.0 s" in common["shortest"]["aoi_normalisation"]
    assert "Decentralized (proposed)" in common["shortest"]["aoi_normalisation"]
    rows = {r[0]: r for r in table_rows(two_strategies)}
    assert rows["Shortest"][3] == "81.25" and rows["Shortest"][2] == "50.00"
    own = {r[0]: r for r in table_rows(two_strategies, horizon="own")}
    assert own["Shortest"][1] == "100.0" and own["Shortest"][4] == "62.50"


def test_aoi_at_any_later_horizon_and_the_fallback(two_strategies: dict[str, dict[str, Any]]) -> None:
    """AoI(T) = 100 (1 − mean last visit / T) for T ≥ own end; metrics without
    ``mean_last_visit_s`` (older stores) give it back from ``horizon_s`` and ``aoi_pct``;
    a horizon before the own end is refused."""
    m = two_strategies["shortest"]
    assert aoi_at(m, 100.0) == pytest.approx(m["aoi_pct"])
    assert aoi_at(m, 400.0) == pytest.approx(100.0 * (1 - 37.5 / 400.0))
    old = {k: v for k, v in m.items() if k != "mean_last_visit_s"}
    assert mean_last_visit(old) == pytest.approx(37.5)
    with pytest.raises(ValueError, match="before"):
        aoi_at(m, 50.0)


def test_tables_state_the_common_horizon(two_strategies: dict[str, dict[str, Any]]) -> None:
    """The text and Markdown tables name T* in seconds first, then the own horizons."""
    text = format_text(two_strategies)
    assert text.splitlines()[0].endswith("common horizon T* = 200.0 s")
    assert text.index("T* = 200.0 s") < text.index("own horizon")
    md = format_markdown(two_strategies)
    assert md.count("| Shortest |") == 3


def test_all_rows_of_one_run_share_the_horizon(real_run_dir: Path) -> None:
    """Every strategy folder of a real run states one T* = the latest own horizon, and
    the slowest strategy's common AoI equals its own."""
    ms = {
        s: json.loads((real_run_dir / s / "metrics.json").read_text())
        for s in ("shortest", "distributed", "decentralized", "centralized")
    }
    t_star = max(m["horizon_s"] for m in ms.values())
    for m in ms.values():
        assert m["horizon_common_s"] == t_star
        assert f"T* = {t_star:.1f} s" in m["aoi_normalisation"]
        assert m["aoi_common_pct"] >= m["aoi_pct"] - 1e-9
        assert m["aoi_common_pct"] == pytest.approx(aoi_at(m, t_star))
    slowest = next(m for m in ms.values() if m["horizon_s"] == t_star)
    assert slowest["aoi_common_pct"] == pytest.approx(slowest["aoi_pct"], abs=1e-9)
    summary = json.loads((real_run_dir / "summary.json").read_text())
    assert {m["horizon_common_s"] for m in summary["table"].values()} == {t_star}
    assert f"T* = {t_star:,.1f} s" in (real_run_dir / "table.md").read_text()
