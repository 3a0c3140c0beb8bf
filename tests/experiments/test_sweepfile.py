"""Sweep files: grid × points, seeds, strategies, validation, stable run ids."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from fleetwatch._errors import ConfigError
from fleetwatch.experiments.sweepfile import load_sweep, parse_sweep, run_id
from fleetwatch.params import STRATEGIES, Parameters


def test_grid_is_cartesian_product(write_sweep: Callable[..., Path]) -> None:
    """2 strategies × 4 seeds × 2 fleet sizes give 16 distinct, fully resolved runs."""
    sw = load_sweep(write_sweep())
    assert sw.name == "tiny"
    assert len(sw.runs) == 16
    assert len({r.run_id for r in sw.runs}) == 16
    combos = {(r.strategy, r.params.seed, r.params.fleet.n_drones) for r in sw.runs}
    assert combos == {(s, k, n) for s in ("shortest", "decentralized") for k in range(4) for n in (3, 4)}
    for r in sw.runs:
        assert r.params.demand.n_parcels == 5  # from [base]
        assert r.params.simulation.strategies == [r.strategy]
        assert r.point["strategy"] == r.strategy and r.point["seed"] == r.params.seed
    assert sw.swept == ("strategy", "seed", "fleet.n_drones")


def test_points_are_crossed_with_grid_and_quoted_keys_work() -> None:
    """Explicit points (quoted dotted keys) combine with the grid; default strategies are all four."""
    data = {
        "grid": {"seed": [0, 1]},
        "points": [
            {"planning.detour_alpha": 0.2},
            {"planning": {"detour_alpha": 0.3}, "strategy": "centralized"},
        ],
    }
    sw = parse_sweep(data)
    first = [r for r in sw.runs if r.params.planning.detour_alpha == 0.2]
    second = [r for r in sw.runs if r.params.planning.detour_alpha == 0.3]
    assert sorted({r.strategy for r in first}, key=STRATEGIES.index) == list(STRATEGIES)
    assert len(first) == 8 and {r.strategy for r in second} == {"centralized"} and len(second) == 2


def test_duplicate_points_are_run_once() -> None:
    """Two points that resolve to the same config (default value spelled out) are one run."""
    data = {"grid": {"strategy": ["shortest"]}, "points": [{"fleet.n_drones": 30}, {}]}
    assert len(parse_sweep(data).runs) == 1


def test_run_id_is_stable_and_config_dependent() -> None:
    """The id depends on the resolved config and strategy only (not key order or spelling)."""
    a = parse_sweep({"grid": {"strategy": ["shortest"], "fleet.n_drones": [5], "seed": [1]}}).runs[0]
    b = parse_sweep({"grid": {"seed": [1], "fleet": {"n_drones": [5]}, "strategy": ["shortest"]}}).runs[0]
    assert a.run_id == b.run_id == run_id(a.params, "shortest")
    assert len(a.run_id) == 20
    changed = a.params.replace(**{"planning.comm_range_m": 301.0})
    assert run_id(changed, "shortest") != a.run_id
    assert run_id(Parameters(), "decentralized") == run_id(Parameters.from_dict({}), "decentralized")
    assert run_id(Parameters(), "decentralized") != run_id(Parameters(), "centralized")


@pytest.mark.parametrize(
    ("data", "needle"),
    [
        ({"grid": {"fleet.n_drone": [3]}}, "'fleet.n_drone'"),
        ({"grid": {"flet": {"n_drones": [3]}}}, "'flet.n_drones'"),
        ({"points": [{"planning.alpha": 0.1}]}, "'planning.alpha'"),
        ({"base": {"fleet": {"speed": 3.0}}}, "'fleet.speed'"),
        ({"grid": {"strategy": ["greedy"]}}, "'greedy'"),
        ({"grid": {"fleet.n_drones": 3}}, "non-empty list"),
        ({"grid": {"fleet.n_drones": [0]}}, "fleet.n_drones"),
        ({"grid": {"seed": [1], "seeds": 3}}, "both seed and seeds"),
        ({"grid": {"simulation.strategies": [["shortest"]]}}, "strategy"),
        ({"gird": {}}, "'gird'"),
        ({"sweep": {"nmae": "x"}}, "sweep.nmae"),
        ({"grid": {"fleet.n_drones": [3]}, "points": [{"fleet.n_drones": 4}]}, "both [grid] and [[points]]"),
    ],
)
def test_bad_sweeps_are_one_line_config_errors(data: dict, needle: str) -> None:
    """Unknown keys, bad values and clashes raise a one-line ConfigError naming the key."""
    with pytest.raises(ConfigError) as info:
        parse_sweep(data, where="S.toml")
    msg = str(info.value)
    assert needle in msg and "\n" not in msg and msg.startswith("S.toml")


def test_unknown_key_suggests_the_close_one() -> None:
    """A misspelt key gets a 'did you mean' hint."""
    with pytest.raises(ConfigError, match=r"did you mean 'fleet\.n_drones'"):
        parse_sweep({"grid": {"fleet.n_drone": [3]}})


def test_base_file_is_relative_to_the_sweep(tmp_path: Path, write_sweep: Callable[..., Path]) -> None:
    """[sweep] base = FILE loads a config file next to the sweep; [base] overrides it."""
    (tmp_path / "paper.toml").write_text("[fleet]\nn_drones = 7\nspeed_mps = 9.0\n", encoding="utf-8")
    path = write_sweep(
        '[sweep]\nbase = "paper.toml"\n[base.fleet]\nspeed_mps = 5.0\n[grid]\nstrategy = ["shortest"]\n'
    )
    (r,) = load_sweep(path).runs
    assert r.params.fleet.n_drones == 7 and r.params.fleet.speed_mps == 5.0


def test_missing_or_broken_file(tmp_path: Path) -> None:
    """A missing file and invalid TOML are ConfigErrors naming the file."""
    with pytest.raises(ConfigError, match="not found"):
        load_sweep(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[grid\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_sweep(bad)


def test_shipped_table1_sweep() -> None:
    """The packaged Table I sweep: 4 strategies × seeds 0–9 on the paper's parameters, fast planner."""
    from importlib.resources import files

    sw = load_sweep(str(files("fleetwatch") / "data" / "table1_10seeds.toml"))
    assert len(sw.runs) == 40
    assert {r.strategy for r in sw.runs} == set(STRATEGIES)
    assert {r.params.seed for r in sw.runs} == set(range(10))
    paper = Parameters()
    for r in sw.runs:
        assert r.params.planner.planner == "fast"
        assert r.params.fleet == paper.fleet and r.params.demand == paper.demand
        assert r.params.planning == paper.planning
