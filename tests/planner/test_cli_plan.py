"""``fleetwatch plan``: example instances, solving, JSON output and one-line errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fleetwatch import PlanningError
from fleetwatch.cli import main
from fleetwatch.planner.examples import tiny_grid_instance
from fleetwatch.planner.instance import PlanningInstance

DATA_DIR = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "barcelona"


def test_example_then_solve_as_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--example writes a loadable instance; solving it with --json gives valid routes."""
    out = tmp_path / "ex.json"
    assert main(["plan", "--example", str(out), "--drones", "2", "--seed", "4"]) == 0
    inst = PlanningInstance.load(out)
    assert len(inst.drones) == 2
    capsys.readouterr()
    assert main(["plan", str(out), "--planner", "shortest", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["status"] == "shortest"
    assert [r[0] for r in res["routes"]] == [d.origin for d in inst.drones]
    assert [r[-1] for r in res["routes"]] == [d.destination for d in inst.drones]


def test_milp_text_output_on_a_tiny_instance(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The text report names status, both objectives, bound, gap, times and routes."""
    path = tmp_path / "tiny.json"
    tiny_grid_instance(2).save(path)
    code = main(["plan", str(path), "--planner", "milp", "--timing", "paper", "--time-limit", "5"])
    assert code == 0
    text = capsys.readouterr().out
    for word in ("status     optimal", "re-evaluated", "planned", "bound", "gap", "drone 0", "drone 1"):
        assert word in text
    assert (
        main(["plan", str(path), "--planner", "milp", "--json", "--gap", "0.01", "--node-limit", "100"]) == 0
    )
    res = json.loads(capsys.readouterr().out)
    assert res["planner"] == "milp" and res["timing"] == "exact"
    assert res["objective"] == pytest.approx(res["objective_planned"], rel=1e-6)
    assert res["extra"]["highs_status"] == "Optimal"


@pytest.mark.parametrize(
    "content",
    ["{not json", '{"format": "something else"}', '{"format": "fleetwatch-planning-instance"}'],
)
def test_malformed_instance_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str
) -> None:
    """Broken JSON, a foreign file and a missing field: one line on stderr, exit code 2."""
    path = tmp_path / "bad.json"
    path.write_text(content, encoding="utf-8")
    assert main(["plan", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("fleetwatch: error:") and "\n" not in err


def test_missing_file_and_missing_argument(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """No file, or neither INSTANCE nor --example: a one-line error with exit 2."""
    assert main(["plan", str(tmp_path / "absent.json")]) == 2
    assert "not found" in capsys.readouterr().err
    assert main(["plan"]) == 2
    assert "--example" in capsys.readouterr().err


@pytest.mark.skipif(not (DATA_DIR / "eixample_edges.csv").is_file(), reason="no Barcelona data")
def test_example_on_the_real_eixample(tmp_path: Path) -> None:
    """--network reads the real Eixample files (641 nodes)."""
    out = tmp_path / "real.json"
    spec = str(DATA_DIR / "eixample_edges.csv")
    assert main(["plan", "--example", str(out), "--network", spec, "--drones", "1"]) == 0
    inst = PlanningInstance.load(out)
    assert inst.network.n_nodes == 641
    assert np.all(np.isfinite(inst.last_visit))


def test_planner_flags_reach_the_planner(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--fast-effort, --milp-time-flow and --highs-option are flags of the command, and
    the default planner is the library's (fast)."""
    path = tmp_path / "tiny.json"
    tiny_grid_instance(2).save(path)
    assert main(["plan", str(path), "--json", "--fast-effort", "thorough"]) == 0
    assert json.loads(capsys.readouterr().out)["planner"] == "fast"
    argv = [
        "plan",
        str(path),
        "--json",
        "--planner",
        "milp",
        "--milp-time-flow",
        "--highs-option",
        "presolve=off",
    ]
    assert main(argv) == 0
    extra = json.loads(capsys.readouterr().out)["extra"]
    assert extra["time_flow"] is True and extra["highs_options"] == ["presolve=off"]


def test_example_into_a_missing_folder_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """--example OUT where OUT's folder does not exist: one line on stderr, exit 2."""
    assert main(["plan", "--example", str(tmp_path / "absent" / "ex.json")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("fleetwatch: error:") and "\n" not in err and "does not exist" in err


def test_unknown_instance_version_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """An instance of format version 99 is refused, not solved as version 1."""
    data = tiny_grid_instance(1).to_json_dict()
    data["version"] = 99
    path = tmp_path / "v99.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    assert main(["plan", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "version 99 is not supported" in err and "\n" not in err
    with pytest.raises(PlanningError, match="version 99"):
        PlanningInstance.from_json_dict(data)


def test_save_into_a_missing_folder_is_a_planning_error(tmp_path: Path) -> None:
    """PlanningInstance.save names the missing folder instead of a traceback."""
    with pytest.raises(PlanningError, match="does not exist"):
        tiny_grid_instance(1).save(tmp_path / "absent" / "x.json")
