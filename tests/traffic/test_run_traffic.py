"""`fleetwatch run --traffic sumo`: the fleet, then the SUMO study, Table I's traffic columns."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fleetwatch._errors import MissingExtraError
from fleetwatch.cli import main
from fleetwatch.traffic.knowledge import better_estimator, knowledge_rows
from tests.traffic.conftest import tiny_grid


@pytest.fixture(scope="module")
def traffic_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """`fleetwatch run --traffic sumo` on the tiny grid (3 drones, 4 parcels, all four
    strategies), run from the folder with a relative --out (SUMO runs in the study folder)."""
    pytest.importorskip("sumo")
    from fleetwatch.network import save_network_csv

    root = tmp_path_factory.mktemp("run-traffic")
    nodes, _ = save_network_csv(tiny_grid(), root / "net" / "grid")
    out = root / "run"
    argv = [
        "run",
        "--network",
        str(nodes),
        "--seed",
        "1",
        "--drones",
        "3",
        "--parcels",
        "4",
        "--quiet",
        "--traffic",
        "sumo",
        "--out",
        "run",
    ]
    import contextlib
    import io
    import os

    buf = io.StringIO()
    here = Path.cwd()
    os.chdir(root)
    try:
        with contextlib.redirect_stdout(buf):
            assert main(argv) == 0
    finally:
        os.chdir(here)
    return out, buf.getvalue()


def test_run_with_traffic_writes_the_study_and_the_table(traffic_run: tuple[Path, str]) -> None:
    """The run folder holds the SUMO study, every strategy's error table and the summary;
    the printed and saved Table I end with the traffic-knowledge columns of every strategy."""
    out, printed = traffic_run
    assert (out / "traffic" / "traffic.parquet").is_file()
    summary = json.loads((out / "traffic_summary.json").read_text())["strategies"]
    assert set(summary) == {"shortest", "distributed", "decentralized", "centralized"}
    for s in summary:
        assert (out / s / "traffic_error.parquet").is_file()
    assert printed.index("common horizon T*") < printed.index("Traffic knowledge")
    head, rows = knowledge_rows(summary)
    assert [r[0] for r in rows] == ["Shortest", "Distributed", "Centralized", "Decentralized (proposed)"]
    est = better_estimator(summary, "speed_rmse_mps")
    assert f"Speed RMSE {est} (m/s)" in head
    dec = next(r for r in rows if r[0].startswith("Decentralized"))
    assert dec[2] == f"{summary['decentralized'][f'{est}_speed_rmse_mps']:.3f}"
    assert dec[2] in printed
    assert "## Traffic knowledge" in (out / "table.md").read_text()


def test_plot_draws_the_traffic_error(traffic_run: tuple[Path, str], tmp_path: Path) -> None:
    """`fleetwatch plot RUN` adds the speed and density error-over-time figures."""
    out, _ = traffic_run
    figs = tmp_path / "figs"
    assert main(["plot", str(out), "--out", str(figs)]) == 0
    for name in ("traffic_error_speed.png", "traffic_error_density.png"):
        assert (figs / name).stat().st_size > 5000


def test_missing_extra_stops_before_the_fleet(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Without the traffic extra, `run --traffic sumo` is one line naming the install and
    writes nothing."""
    import fleetwatch.traffic._sumo as sumo_mod

    def missing() -> Path:
        raise MissingExtraError("traffic simulation with Eclipse SUMO", "traffic")

    monkeypatch.setattr(sumo_mod, "sumo_home", missing)
    code = main(["run", "--traffic", "sumo", "--quiet", "--out", str(tmp_path / "r")])
    assert code != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "fleetwatch[traffic]" in err[0]
    assert not (tmp_path / "r").exists()
