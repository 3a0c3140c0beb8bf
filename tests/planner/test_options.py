"""PlannerOptions: one class for the [planner] section, the CLI flags and plan()."""

from __future__ import annotations

import argparse
import importlib
from dataclasses import fields, replace
from pathlib import Path
from typing import Any

import pytest

from fleetwatch import ConfigError, Parameters
from fleetwatch.commands._options import add_planner_flags, planner_options_from_args
from fleetwatch.planner import FastSettings, MilpSettings, PlannerOptions, PlanningInstance, RouteStatus
from fleetwatch.planner.milp import solve_milp
from fleetwatch.planner.options import FAST_EFFORTS, PLANNERS


def test_the_config_section_is_the_planner_options() -> None:
    """Parameters.planner is a PlannerOptions with the library defaults."""
    assert isinstance(Parameters().planner, PlannerOptions)
    assert Parameters().planner == PlannerOptions()
    assert PlannerOptions().planner == "fast" and "fast" in PLANNERS


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        (
            {"planner": "magic"},
            "planner: planner = 'magic' is unknown; use one of fast, milp, exact, shortest",
        ),
        ({"time_limit_s": 0.0}, "time_limit_s = 0.0 is out of range; it must be > 0.0"),
        ({"mip_rel_gap": 1.0}, "mip_rel_gap = 1.0 is out of range"),
        ({"threads": 0}, "threads = 0 is out of range"),
        ({"node_limit": -1}, "node_limit = -1 is out of range"),
        ({"fallback": "never"}, "fallback = 'never' is unknown"),
        ({"fast_effort": "max"}, "fast_effort = 'max' is unknown"),
        ({"warm_start": 1}, "warm_start = 1 must be of type bool"),
        ({"milp": {"time_flow": True}}, "milp must be a MilpSettings"),
    ],
)
def test_bad_options_are_one_line_errors(changes: dict[str, Any], message: str) -> None:
    """Each check of a field runs on construction, with a one-line message naming it."""
    with pytest.raises(ConfigError) as err:
        PlannerOptions(**changes)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_highs_options_need_name_equals_value() -> None:
    """An extra HiGHS option is NAME=VALUE; its value is typed from the text."""
    with pytest.raises(ConfigError, match="NAME=VALUE"):
        MilpSettings(highs_options=("presolve",))
    s = MilpSettings(highs_options=["presolve=off", "mip_heuristic_effort=0.5", "mip_max_leaves=7", "x=true"])
    assert s.highs_options == ("presolve=off", "mip_heuristic_effort=0.5", "mip_max_leaves=7", "x=true")
    assert s.highs_items() == [
        ("presolve", "off"),
        ("mip_heuristic_effort", 0.5),
        ("mip_max_leaves", 7),
        ("x", True),
    ]


def test_toml_planner_section_and_milp_subtable(tmp_path: Path) -> None:
    """[planner] reads as before; [planner.milp] holds the MILP switches; to_toml round-trips."""
    path = tmp_path / "run.toml"
    path.write_text(
        '[planner]\nplanner = "milp"\nnode_limit = 50\nfast_effort = "thorough"\n\n'
        '[planner.milp]\ntime_flow = true\nhighs_options = ["presolve=off"]\n',
        encoding="utf-8",
    )
    p = Parameters.from_toml(path)
    assert p.planner.planner == "milp" and p.planner.node_limit == 50
    assert p.planner.milp == MilpSettings(time_flow=True, highs_options=("presolve=off",))
    again = tmp_path / "again.toml"
    again.write_text(p.to_toml(), encoding="utf-8")
    assert Parameters.from_toml(again) == p
    path.write_text("[planner.milp]\nno_such_switch = 1\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"unknown key 'planner\.milp\.no_such_switch'"):
        Parameters.from_toml(path)


def test_fast_effort_chooses_the_settings() -> None:
    """fast_effort names one of the FastSettings presets."""
    assert PlannerOptions().fast_settings == FastSettings()
    thorough = PlannerOptions(fast_effort="thorough").fast_settings
    assert thorough is FAST_EFFORTS["thorough"] and thorough.kicks == 1 and thorough.n_orders_k3 == 2


def test_the_warm_start_honours_fast_effort(tiny3: PlanningInstance, monkeypatch: pytest.MonkeyPatch) -> None:
    """The MILP's warm start runs the fast planner with the options' effort."""
    milp_mod = importlib.import_module("fleetwatch.planner.milp")
    seen: list[FastSettings] = []
    real = milp_mod.solve_fast

    def spy(instance: PlanningInstance, options: PlannerOptions, *args: Any, **kwargs: Any) -> Any:
        seen.append(options.fast_settings)
        return real(instance, options, *args, **kwargs)

    monkeypatch.setattr(milp_mod, "solve_fast", spy)
    opts = PlannerOptions(planner="milp", fast_effort="thorough", time_limit_s=20.0)
    res = solve_milp(tiny3, opts)
    assert seen == [FAST_EFFORTS["thorough"]]
    assert res.extra["warm_start"] == "fast" and res.status == RouteStatus.OPTIMAL


def _parse(argv: list[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser()
    add_planner_flags(ap)
    return ap.parse_args(argv)


def test_flags_are_built_from_the_fields() -> None:
    """Every option has a flag; unset flags keep the base, given ones replace it."""
    assert planner_options_from_args(_parse([])) == PlannerOptions()
    args = _parse(
        [
            "--planner", "milp", "--time-limit", "5", "--gap", "0.01", "--node-limit", "9",
            "--no-warm-start", "--fast-effort", "thorough", "--milp-time-flow",
            "--highs-option", "presolve=off", "--highs-option", "mip_heuristic_effort=0",
        ]
    )  # fmt: skip
    expected = PlannerOptions(
        planner="milp",
        time_limit_s=5.0,
        mip_rel_gap=0.01,
        node_limit=9,
        warm_start=False,
        fast_effort="thorough",
        milp=MilpSettings(time_flow=True, highs_options=("presolve=off", "mip_heuristic_effort=0")),
    )
    assert planner_options_from_args(args) == expected
    base = PlannerOptions(planner="milp", threads=2)
    assert planner_options_from_args(_parse(["--timing", "paper"]), base) == replace(base, timing="paper")
    n_leaves = len([f for f in fields(PlannerOptions) if f.name != "milp"]) + len(fields(MilpSettings))
    ap = argparse.ArgumentParser()
    add_planner_flags(ap)
    assert len([a for a in ap._actions if a.dest.startswith("planner_opt__")]) == n_leaves


def test_flag_values_are_checked_like_the_config() -> None:
    """A flag out of range is the same one-line ConfigError as in a config file."""
    with pytest.raises(ConfigError, match=r"time_limit_s = -1\.0 is out of range"):
        planner_options_from_args(_parse(["--time-limit", "-1"]))
