"""Run folders written by the simulator: layout, schemas, Table I, the `fleetwatch run` command."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from fleetwatch import Parameters
from fleetwatch.cli import main
from fleetwatch.network import RoadNetwork
from fleetwatch.params import STRATEGIES
from fleetwatch.runfolder import recompute_metrics
from fleetwatch.runfolder.read import read_frame
from fleetwatch.runfolder.schema import (
    FORMAT_VERSION,
    SAVED_METRIC_KEYS,
    TABLES,
    TIMING_FIELDS,
    pyarrow_schema,
)
from fleetwatch.sim import run

FILES = (
    "metrics.json",
    "metrics.csv",
    "timing.json",
    "trajectory.parquet",
    "events.parquet",
    "planner_calls.parquet",
    "plans.parquet",
    "parcels.parquet",
    "drones.parquet",
)


@pytest.fixture(scope="module")
def small_run(tmp_path_factory: pytest.TempPathFactory, grid6: RoadNetwork) -> tuple[Path, object]:
    """All four strategies on the 6×6 grid, 3 drones and 6 parcels, written to a folder."""
    out = tmp_path_factory.mktemp("run")
    p = Parameters().replace(
        **{
            "seed": 3,
            "fleet.n_drones": 3,
            "demand.n_parcels": 6,
            "demand.min_trip_m": 1000.0,
            "demand.max_trip_m": 1500.0,
            "planning.comm_range_m": 500.0,
            "information.beta": "random",
        }
    )
    return out, run(p, out_dir=out, network=grid6, strict=True)


def test_run_folder_layout(small_run: tuple[Path, object]) -> None:
    """The folder holds config, summary, table, stations and every per-strategy file."""
    out, _ = small_run
    for name in ("runfolder.json", "config.toml", "summary.json", "table.md", "stations.json"):
        assert (out / name).is_file(), name
    summary = json.loads((out / "summary.json").read_text())
    assert summary["strategies"] == list(STRATEGIES)
    assert set(summary["table"]["shortest"]) == set(SAVED_METRIC_KEYS)
    assert json.loads((out / "stations.json").read_text())["nodes"]
    assert json.loads((out / "runfolder.json").read_text()) == {
        "format_version": FORMAT_VERSION,
        "status": "ok",
    }
    assert Parameters.from_toml(out / "config.toml").simulation.strategies == list(STRATEGIES)
    for s in STRATEGIES:
        for name in FILES:
            assert (out / s / name).is_file(), (s, name)
        for name in TABLES:
            schema = pyarrow_schema(name)
            assert pq.read_schema(out / s / f"{name}.parquet").equals(schema, check_metadata=False)
        assert tuple(json.loads((out / s / "timing.json").read_text())) == TIMING_FIELDS
    traj = pq.read_table(out / "decentralized" / "trajectory.parquet").to_pydict()
    assert traj["t_end_s"] == sorted(traj["t_end_s"])  # time order
    assert set(traj["leg"]) <= {"pickup", "deliver", "charge"}


def test_table_text_and_markdown(small_run: tuple[Path, object]) -> None:
    """Table I has one row per strategy; shortest shows '-' for planner calls."""
    out, result = small_run
    text = result.table  # type: ignore[attr-defined]
    assert "Table I" in text and "Decentralized (proposed)" in text
    row = next(line for line in text.splitlines() if line.startswith("Shortest"))
    assert row.split()[-2:] == ["-", "-"]
    md = (out / "table.md").read_text()
    assert md.count("| Centralized |") == 3  # common horizon, own horizons, run facts
    methods = [line.split()[0] for line in text.splitlines()[3:7]]
    assert methods == ["Shortest", "Distributed", "Centralized", "Decentralized"]  # the paper's order


def test_cli_run_writes_folder_and_prints_table(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`fleetwatch run` on the built-in network with a tiny fleet prints Table I and saves."""
    out = tmp_path / "cli"
    code = main(
        [
            "run",
            "--drones",
            "3",
            "--parcels",
            "3",
            "--strategy",
            "all",
            "--seed",
            "2",
            "--out",
            str(out),
            "--quiet",
        ]
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert "Table I" in printed and "Centralized" in printed
    params = Parameters.from_toml(out / "config.toml")
    assert params.fleet.n_drones == 3 and params.seed == 2 and params.network == "barcelona-eixample"
    again = recompute_metrics(out / "decentralized")  # network rebuilt from the config
    reported = json.loads((out / "decentralized" / "metrics.json").read_text())
    assert again["total_info_gain"] == pytest.approx(reported["total_info_gain"], rel=1e-9)


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["run", "--drones", "0"], "fleet.n_drones = 0 is out of range"),
        (["run", "--parcels", "-1"], "demand.n_parcels = -1 is out of range"),
    ],
)
def test_cli_bad_values_are_one_line_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], match: str
) -> None:
    """Bad option values exit with code 2 and one error line naming the key."""
    code = main([*argv, "--out", str(tmp_path / "x"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and match in err and "\n" not in err


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_logs_satisfy_the_invariants(
    small_run: tuple[Path, object], grid6: RoadNetwork, strategy: str
) -> None:
    """From the saved logs alone: flown paths are continuous over existing arcs, time
    never runs backwards, batteries stay ≥ 0, each parcel is picked up and delivered
    exactly once, within (1+α) × its shortest time."""
    out, _ = small_run
    traj = read_frame(out / strategy / "trajectory.parquet", "trajectory")
    for k in np.unique(traj["drone"]):
        mine = traj["drone"] == k
        frm, to = traj["from_node"][mine], traj["to_node"][mine]
        assert (frm[1:] == to[:-1]).all()
        assert (traj["t_start_s"][mine][1:] >= traj["t_end_s"][mine][:-1] - 1e-9).all()
    arcs = grid6.arcs_between(traj["from_node"], traj["to_node"])
    assert (arcs >= 0).all() and (arcs // 2 == traj["segment"]).all()
    assert (traj["t_end_s"] > traj["t_start_s"]).all() and (traj["battery_pct"] >= 0).all()
    ev = read_frame(out / strategy / "events.parquet", "events")
    assert (np.diff(ev["time_s"]) >= 0).all()
    parcels = read_frame(out / strategy / "parcels.parquet", "parcels")
    for kind in ("order", "pickup", "delivery"):
        assert sorted(ev["parcel"][ev["kind"] == kind].tolist()) == parcels["parcel"].tolist(), kind
    assert (parcels["flown_s"] <= 1.3 * parcels["shortest_s"] + 1e-6).all()
