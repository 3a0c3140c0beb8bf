"""The ``plot``, ``animate`` and ``replay`` sub-commands."""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import pytest

from fleetwatch.cli import main
from fleetwatch.commands import animate as animate_cmd
from fleetwatch.commands import plot as plot_cmd
from fleetwatch.commands import replay as replay_cmd
from fleetwatch.viz.figures import FIGURES


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="fleetwatch")
    sub = parser.add_subparsers(dest="command")
    for mod in (plot_cmd, animate_cmd, replay_cmd):
        mod.register(sub)
    return parser


def test_plot_command_writes_every_figure(
    fake_run_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``plot RUN --out DIR --format pdf --time T`` writes six vector PDFs and prints their paths."""
    args = _parser().parse_args(
        ["plot", str(fake_run_dir), "--out", str(tmp_path), "--format", "pdf", "--time", "60"]
    )
    assert args.func(args) == 0
    printed = capsys.readouterr().out.split()
    assert [Path(p).name for p in printed] == [f"{f}.pdf" for f in FIGURES]
    for f in FIGURES:
        data = (tmp_path / f"{f}.pdf").read_bytes()
        assert data.startswith(b"%PDF")
        # Maps and lines stay vector; only a continuous colour bar may be a raster strip.
        assert data.count(b"/Subtype /Image") <= (1 if f == "aoi" else 0), f


def test_animate_and_replay_commands(
    fake_run_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``animate --out x.gif`` writes a GIF; ``replay --strategy`` keeps only that strategy."""
    p = _parser()
    args = p.parse_args(
        [
            "animate",
            str(fake_run_dir),
            "--strategy",
            "shortest",
            "--out",
            str(tmp_path / "x.gif"),
            "--max-frames",
            "3",
            "--dpi",
            "30",
            "--no-progress",
        ]
    )
    assert args.func(args) == 0
    assert (tmp_path / "x.gif").read_bytes()[:6] in (b"GIF87a", b"GIF89a")
    args = p.parse_args(
        [
            "replay",
            str(fake_run_dir),
            "--out",
            str(tmp_path / "r.html"),
            "--strategy",
            "shortest",
            "--strategy",
            "decentralized",
        ]
    )
    assert args.func(args) == 0
    assert "r.html" in capsys.readouterr().out
    page = (tmp_path / "r.html").read_text(encoding="utf-8")
    m = re.search(r'type="application/json">(.*?)</script>', page, re.S)
    assert m is not None
    assert [s["name"] for s in json.loads(m.group(1))["strategies"]] == ["shortest", "decentralized"]


def test_through_cli_main(fake_run_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``fleetwatch plot/replay`` run through cli.main; user mistakes exit 2 with one line."""
    assert main(["replay", str(fake_run_dir), "--out", str(tmp_path / "a.html")]) == 0
    assert (tmp_path / "a.html").stat().st_size > 1000
    capsys.readouterr()
    assert main(["plot", str(fake_run_dir), "--out", str(tmp_path), "--cluster", "999"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("fleetwatch: error:") and "no planner call 999" in err and "\n" not in err
    assert main(["replay", str(tmp_path / "missing")]) == 2
    assert "not found" in capsys.readouterr().err
    assert main(["animate", str(fake_run_dir), "--strategy", "centralized"]) == 2
    assert "choose one of" in capsys.readouterr().err
