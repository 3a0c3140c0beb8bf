"""Reports: Table I in Markdown and LaTeX, statistics files, plots; the CLI commands."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import pytest

from fleetwatch._errors import FleetwatchError
from fleetwatch.commands import report as report_cmd
from fleetwatch.commands import sweep as sweep_cmd
from fleetwatch.experiments.report import build_report
from fleetwatch.experiments.runner import run_sweep
from fleetwatch.experiments.store import load_results
from tests.experiments.conftest import TINY_SWEEP
from tests.experiments.doubles import failing_run, fake_run

T975_3 = 3.1824  # t_{0.975, 3} from a printed table


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished tiny sweep of the fake run function (16 runs, 4 of them failed), shared by the module."""
    root = tmp_path_factory.mktemp("report")
    (root / "sweep.toml").write_text(TINY_SWEEP, encoding="utf-8")
    run_sweep(root / "sweep.toml", root / "res", workers=2, run_fn=failing_run, progress=False)
    return root / "res"


def test_report_numbers_tables_and_plots(results: Path, tmp_path: Path) -> None:
    """Summary means/CIs match the hand values of the fake metrics; tables, plots, failures are written."""
    files = build_report(results, tmp_path / "rep")
    s = pd.read_csv(files.summary_csv)
    row = s[
        (s["strategy"] == "decentralized") & (s["fleet.n_drones"] == 4) & (s["metric"] == "total_info_gain")
    ]
    # seeds 0, 1, 3 finished (seed 2 failed): gains 1200, 1210, 1230 → mean 1213.33, s = 15.275
    (r,) = row.itertuples(index=False)
    assert r.n == 3 and r.mean == pytest.approx(3640 / 3)
    sd = math.sqrt(((1200 - 3640 / 3) ** 2 + (1210 - 3640 / 3) ** 2 + (1230 - 3640 / 3) ** 2) / 2)
    assert r.ci_half_width == pytest.approx(4.3027 * sd / math.sqrt(3), abs=1e-2)  # t_{0.975,2} = 4.3027
    md = files.table_md.read_text(encoding="utf-8")
    assert "### fleet.n_drones = 3" in md and "### fleet.n_drones = 4" in md
    assert "| Shortest | 3 |" in md and "**Decentralized (proposed)**" in md and "1,213 ± 38" in md
    tex = files.table_tex.read_text(encoding="utf-8")
    assert tex.count("\\begin{tabular}") == 4 and "\\toprule" in tex and "$\\pm$" in tex and "(\\%)" in tex
    comp = pd.read_csv(files.comparisons_csv)
    assert set(comp["test"]) == {"paired t-test", "Wilcoxon signed-rank"}
    assert (comp["n_pairs"] == 3).all()  # seed 2 failed for both strategies
    names = {p.name for p in files.plots}
    assert "coverage_pct_vs_fleet_n_drones.png" in names and len(names) == 6
    assert all(p.stat().st_size > 5000 for p in files.plots)
    assert files.failures_csv is not None and len(pd.read_csv(files.failures_csv)) == 4
    page = files.report_md.read_text(encoding="utf-8")
    assert "4 failed" in page and "planted failure" in page and "Wilcoxon" in page


def test_report_without_swept_parameter_draws_strategy_bars(
    tmp_path: Path, write_sweep: Callable[..., Path]
) -> None:
    """Only strategy and seed swept: one table, a bar chart per metric, and t-test p-values."""
    path = write_sweep('[grid]\nstrategy = ["shortest", "distributed", "decentralized"]\nseeds = 4\n')
    run_sweep(path, tmp_path / "r", workers=2, run_fn=fake_run, progress=False)
    files = build_report(tmp_path / "r", tmp_path / "rep")
    assert [p.name for p in files.plots] == ["strategies.png"]
    md = files.table_md.read_text(encoding="utf-8")
    assert "###" not in md and md.count("| Distributed |") == 2  # common and own horizon
    comp = pd.read_csv(files.comparisons_csv)
    assert set(comp["b"]) == {"shortest", "distributed"}
    cov = comp[
        (comp["metric"] == "coverage_pct") & (comp["b"] == "distributed") & (comp["test"] == "paired t-test")
    ]
    assert cov["mean_diff"].iloc[0] == pytest.approx(5.0)  # fake coverage: +5 per strategy index
    gain = comp[(comp["metric"] == "total_info_gain") & (comp["b"] == "shortest")]
    assert gain["mean_diff"].eq(200.0).all()


def test_report_errors(tmp_path: Path) -> None:
    """Missing or empty results are one-line FleetwatchErrors."""
    with pytest.raises(FleetwatchError, match="not found"):
        build_report(tmp_path / "nothing", tmp_path / "rep")
    (tmp_path / "empty" / "runs").mkdir(parents=True)
    with pytest.raises(FleetwatchError, match="no run results"):
        load_results(tmp_path / "empty")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="fleetwatch")
    sub = parser.add_subparsers(dest="command")
    sweep_cmd.register(sub)
    report_cmd.register(sub)
    return parser


def test_cli_sweep_dry_run_and_report(
    tmp_path: Path, results: Path, capsys: pytest.CaptureFixture[str], write_sweep: Callable[..., Path]
) -> None:
    """`sweep --dry-run` lists the runs; `report RESULTS --out` writes the report and prints Table I."""
    args = _parser().parse_args(["sweep", str(write_sweep()), "--dry-run"])
    assert args.func(args) == 0
    out = capsys.readouterr()
    assert len(out.out.strip().splitlines()) == 16 and "16 runs" in out.err
    args = _parser().parse_args(["sweep", "--example", "table1_10seeds", "--dry-run"])
    assert args.func(args) == 0
    assert len(capsys.readouterr().out.strip().splitlines()) == 40
    args = _parser().parse_args(["report", str(results), "--out", str(tmp_path / "rep"), "--no-plots"])
    assert args.func(args) == 0
    assert "Total info gain" in capsys.readouterr().out
    assert (tmp_path / "rep" / "table.tex").is_file() and not list((tmp_path / "rep" / "plots").glob("*.png"))


def test_cli_sweep_needs_exactly_one_source(tmp_path: Path) -> None:
    """Neither or both of SWEEP.toml and --example is an error; an unknown example names the choices."""
    for argv in (["sweep"], ["sweep", "x.toml", "--example", "table1_10seeds"]):
        args = _parser().parse_args(argv)
        with pytest.raises(FleetwatchError, match="one of them"):
            args.func(args)
    args = _parser().parse_args(["sweep", "--example", "nope"])
    with pytest.raises(FleetwatchError, match="table1_10seeds"):
        args.func(args)
