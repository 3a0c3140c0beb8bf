"""``fleetwatch traffic``: build, evaluate and plot from the command line; the figure."""

from __future__ import annotations

from pathlib import Path

import pytest

from fleetwatch.cli import main


def test_traffic_build_command(tmp_path: Path, capsys: pytest.CaptureFixture[str], need_sumo: None) -> None:
    """``traffic build`` writes traffic.parquet for a CSV network and reports what it built."""
    from fleetwatch.network import RoadNetwork, save_network_csv

    nodes, _ = save_network_csv(RoadNetwork.grid(2, 3, 200.0), tmp_path / "net" / "g")
    out = tmp_path / "study"
    rc = main(
        [
            "traffic",
            "build",
            "--network",
            str(nodes),
            "--seed",
            "3",
            "--horizon-s",
            "180",
            "--warmup-s",
            "60",
            "--trips-per-km-h",
            "100",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    assert (out / "traffic.parquet").is_file() and (out / "traffic.json").is_file()
    assert "3 intervals of 60 s" in capsys.readouterr().err


def test_traffic_evaluate_and_plot(
    tiny_run: Path, tiny_study: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``traffic evaluate`` prints one row per strategy; ``traffic plot`` writes the figure."""
    assert main(["traffic", "evaluate", str(tiny_run), "--traffic", str(tiny_study)]) == 0
    text = capsys.readouterr().out
    for name in ("shortest", "distributed", "decentralized", "centralized"):
        assert name in text
    fig = tmp_path / "err.png"
    assert main(["traffic", "plot", str(tiny_run), "--out", str(fig), "--metric", "density_rmse_veh_km"]) == 0
    assert fig.stat().st_size > 1000


def test_figure_has_one_line_per_strategy(tiny_run: Path, tiny_study: Path) -> None:
    """The error figure draws every evaluated strategy (plus the historical-mean reference)."""
    from fleetwatch.traffic._scans import read_scans
    from fleetwatch.traffic.data import load_traffic
    from fleetwatch.traffic.evaluate import evaluate_run_scans
    from fleetwatch.viz.traffic_error import plot_traffic_error

    evaluate_run_scans(load_traffic(tiny_study), read_scans(tiny_run))
    fig = plot_traffic_error(tiny_run, estimator="relaxation")
    gids = {line.get_gid() for line in fig.axes[0].get_lines()}
    assert {f"traffic-error-{s}" for s in ("shortest", "distributed", "decentralized", "centralized")} <= gids
    assert len(fig.axes[0].get_lines()) == 5


def test_evaluate_without_a_study_is_a_one_line_error(
    tiny_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A missing traffic folder: exit code 2 and a message naming the build command."""
    assert main(["traffic", "evaluate", str(tiny_run), "--traffic", str(tmp_path / "none")]) == 2
    assert "fleetwatch traffic build" in capsys.readouterr().err


def test_missing_extra_names_the_install(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without the SUMO wheel, the error names pip install "fleetwatch[traffic]"."""
    import builtins

    from fleetwatch._errors import MissingExtraError
    from fleetwatch.traffic._sumo import sumo_home

    real_import = builtins.__import__

    def fake_import(name: str, *args: object, **kwargs: object) -> object:
        if name == "sumo":
            raise ImportError(name)
        return real_import(name, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(builtins, "__import__", fake_import)
    with pytest.raises(MissingExtraError, match=r"fleetwatch\[traffic\]"):
        sumo_home()
