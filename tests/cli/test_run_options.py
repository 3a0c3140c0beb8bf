"""`fleetwatch run` takes the planner flags of `fleetwatch plan` over the config's [planner]."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

import fleetwatch.sim
from fleetwatch import Parameters
from fleetwatch.cli import main

TINY = ["--strategy", "distributed", "--drones", "2", "--parcels", "2", "--quiet"]


def _capture(monkeypatch: pytest.MonkeyPatch) -> list[Parameters]:
    """Record the parameters `fleetwatch run` hands to the simulator (which still runs)."""
    seen: list[Parameters] = []
    real = fleetwatch.sim.run

    def spy(params: Parameters, **kw: Any) -> Any:
        seen.append(params)
        return real(params, **kw)

    monkeypatch.setattr(fleetwatch.sim, "run", spy)
    return seen


def test_time_limit_reaches_the_run_and_its_config(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """`--time-limit 5 --gap 0.01 --fast-effort thorough` is in the simulated parameters
    and in the saved config.toml, which reproduces the run's planner section."""
    seen = _capture(monkeypatch)
    out = tmp_path / "run"
    argv = [
        "run",
        *TINY,
        "--time-limit",
        "5",
        "--gap",
        "0.01",
        "--fast-effort",
        "thorough",
        "--out",
        str(out),
    ]
    assert main(argv) == 0
    assert len(seen) == 1
    assert seen[0].planner.time_limit_s == 5.0
    saved = Parameters.from_toml(out / "config.toml")
    assert saved.planner.time_limit_s == 5.0
    assert saved.planner.mip_rel_gap == 0.01 and saved.planner.fast_effort == "thorough"
    assert saved.planner == seen[0].planner


def test_flags_override_the_config_and_keep_the_rest(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A flag replaces the config's value; options the flags leave alone keep the config's;
    `--milp-time-flow` reaches the nested [planner.milp] table."""
    seen = _capture(monkeypatch)
    cfg = tmp_path / "my.toml"
    cfg.write_text(
        Parameters().replace(**{"planner.time_limit_s": 12.0, "planner.node_limit": 7}).to_toml(),
        encoding="utf-8",
    )
    out = tmp_path / "run"
    argv = ["run", "--config", str(cfg), *TINY, "--time-limit", "5", "--milp-time-flow", "--out", str(out)]
    assert main(argv) == 0
    planner = seen[0].planner
    assert planner.time_limit_s == 5.0 and planner.node_limit == 7 and planner.milp.time_flow
    assert Parameters.from_toml(out / "config.toml").planner == planner


def test_bad_planner_flag_is_a_one_line_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """An out-of-range time limit stops before simulating, with exit code 2 and one line."""
    code = main(["run", *TINY, "--time-limit", "-1", "--out", str(tmp_path / "bad")])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "time_limit" in err[0]
    assert not (tmp_path / "bad").exists()
