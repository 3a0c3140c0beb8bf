"""Strategies as objects: the registry, the four paper strategies' decisions, and a
fifth strategy added by a test alone (no change to the loop, no global leakage)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from types import MappingProxyType
from typing import ClassVar

import numpy as np
import pytest

from fleetwatch import ConfigError, Parameters
from fleetwatch.network import RoadNetwork
from fleetwatch.params import STRATEGIES
from fleetwatch.sim import run, simulate
from fleetwatch.sim import strategies as registry
from fleetwatch.sim.strategies import (
    Centralized,
    Decentralized,
    Distributed,
    Replan,
    Shortest,
    make_strategy,
    strategy_names,
)


class TrueSolo:
    """A toy strategy: each drone plans alone at pickup, with the true global state."""

    name: ClassVar[str] = "true-solo"
    communicates: ClassVar[bool] = False

    def at_pickup(self, drone: int, delivering: Sequence[int]) -> Replan | None:
        """Plan alone with the true state."""
        return Replan((drone,), "solo", belief="true")

    def at_merge(self, cluster: Sequence[int], delivering: Sequence[int]) -> Replan | None:
        """Never called."""
        return None


def test_registry_holds_the_paper_strategies_in_table_order() -> None:
    """The registry names the four strategies in Table I order, and makes each one."""
    assert strategy_names() == STRATEGIES
    for name in STRATEGIES:
        assert make_strategy(name).name == name
    with pytest.raises(ConfigError, match="unknown strategy 'best'; use one of shortest"):
        make_strategy("best")


def test_paper_strategies_decide_as_documented() -> None:
    """Who replans, with which belief, and who communicates, per strategy."""
    assert Shortest().at_pickup(2, [0, 2]) is None
    assert Distributed().at_pickup(2, [0, 2]) == Replan((2,), "pickup", "own")
    assert Decentralized().at_pickup(2, [0, 2]) == Replan((2,), "pickup", "own")
    assert Decentralized().at_merge([0, 1, 2], [0, 2]) == Replan((0, 2), "merge", "own")
    assert Decentralized().at_merge([0, 1], []) is None
    assert Decentralized(chunk_size=2).at_merge([0, 1, 2], [0, 2]) == Replan((0, 2), "merge", "own", 2)
    assert Centralized().at_pickup(5, [2, 0, 5]) == (
        Replan((5,), "pickup", "true"),
        Replan((0, 2, 5), "centralized", "true", 3),
    )
    old = Centralized(chunk_size=3, rule="pickup-delivering")
    assert old.at_pickup(2, [0, 2, 5]) == Replan((2, 0, 5), "centralized", "true", 3)
    assert [make_strategy(s).communicates for s in STRATEGIES] == [False, False, True, False]


def test_a_fifth_strategy_runs_end_to_end(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, grid6: RoadNetwork, small_params: Parameters
) -> None:
    """A strategy registered for this test only runs through params validation, the
    loop and the run folder; the registry is unchanged afterwards."""
    with monkeypatch.context() as mp:
        mp.setattr(
            registry,
            "STRATEGY_CLASSES",
            MappingProxyType({**registry.STRATEGY_CLASSES, "true-solo": TrueSolo}),
        )
        res = run(
            small_params,
            strategies=["true-solo", "centralized"],
            network=grid6,
            out_dir=tmp_path,
            strict=True,
        )
    solo = res.results["true-solo"]
    n = small_params.demand.n_parcels
    assert solo.metrics["parcels_delivered"] == n
    assert solo.metrics["planner_calls"] == n  # one call per pickup, alone
    assert set(solo.tables["planner_calls"]["trigger"]) == {"solo"}
    assert set(solo.tables["planner_calls"]["k"]) == {1}
    assert (tmp_path / "true-solo" / "metrics.json").exists()
    # Same fleet and orders as the paper strategies.
    assert solo.tables["parcels"]["origin"] == res.results["centralized"].tables["parcels"]["origin"]
    assert "true-solo" not in strategy_names()
    with pytest.raises(ConfigError, match="unknown strategy 'true-solo'"):
        simulate(small_params, "true-solo", network=grid6)
    with pytest.raises(ConfigError, match="unknown strategy 'true-solo'"):
        small_params.replace(**{"simulation.strategies": ["true-solo"]})


def test_belief_choice_reaches_the_planner(
    monkeypatch: pytest.MonkeyPatch, grid6: RoadNetwork, small_params: Parameters
) -> None:
    """The belief a strategy names is the one the planner gets: the true state (every
    drone's scans) knows more scanned segments than the drones' own beliefs."""
    seen: dict[str, list[np.ndarray]] = {"true-solo": [], "distributed": []}
    from fleetwatch.sim import parallel

    original = parallel.plan_chunked

    def spy(*args: object, **kwargs: object) -> object:
        job = args[5]
        seen[current].append(np.array(job[1]))  # type: ignore[index]
        return original(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(parallel, "plan_chunked", spy)
    monkeypatch.setattr(
        registry, "STRATEGY_CLASSES", MappingProxyType({**registry.STRATEGY_CLASSES, "true-solo": TrueSolo})
    )
    for current in ("true-solo", "distributed"):
        simulate(small_params, current, network=grid6, strict=True)
    toy, dist = seen["true-solo"], seen["distributed"]
    assert len(toy) == len(dist) == small_params.demand.n_parcels
    # The true state counts every drone's scans: never behind a drone's own belief.
    assert sum(int(np.count_nonzero(b)) for b in toy) > sum(int(np.count_nonzero(b)) for b in dist)
