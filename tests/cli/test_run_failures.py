"""``fleetwatch run`` on failing runs: invariant violations exit 3 with the run folder
written and marked failed; an impossible scenario is a one-line user error (exit 2)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fleetwatch.cli import main
from fleetwatch.planner.result import PlanResult

TINY = ["--drones", "2", "--parcels", "2", "--strategy", "distributed"]


def _bad_plan(instance: object, options: object = None, *, seed: int = 0) -> PlanResult:
    """A planner whose routes start at the destination: every replan breaks an invariant."""
    drones = instance.drones  # type: ignore[attr-defined]
    return PlanResult(
        routes=[np.array([d.destination], dtype=np.int64) for d in drones], status="heuristic", planner="fake"
    )


@pytest.mark.parametrize("quiet", [True, False])
def test_invariant_violations_exit_3_and_mark_the_folder_failed(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, capsys: pytest.CaptureFixture[str], quiet: bool
) -> None:
    """A forced violation: exit code 3, quiet or not, one error line for the strategy, and
    the run folder is written with ``status: failed`` and the violations."""
    monkeypatch.setattr("fleetwatch.sim.parallel.plan", _bad_plan)
    out = tmp_path / "run"
    argv = ["run", *TINY, "--out", str(out), *(["--quiet"] if quiet else [])]
    assert main(argv) == 3
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("fleetwatch: error:")]
    assert len(lines) == 1 and "strategy distributed failed" in lines[0]
    marker = json.loads((out / "runfolder.json").read_text(encoding="utf-8"))
    assert marker["status"] == "failed"
    assert marker["violations"]["distributed"]
    assert (out / "distributed" / "violations.txt").exists()


def test_a_clean_run_is_marked_ok(run_folder: Path) -> None:
    """A run without violations has ``status: ok`` and no violation list."""
    marker = json.loads((run_folder / "runfolder.json").read_text(encoding="utf-8"))
    assert marker["status"] == "ok" and "violations" not in marker


def test_no_flyable_order_is_a_user_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Drones that cannot fly any order on a full battery: one line, exit 2, no folder."""
    cfg = tmp_path / "c.toml"
    cfg.write_text("[fleet]\nconsumption_pct_per_min = 500.0\n", encoding="utf-8")
    out = tmp_path / "run"
    assert main(["run", *TINY, "--config", str(cfg), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no order can be flown" in err[0] and "consumption_pct_per_min" in err[0]
    assert not out.exists()
