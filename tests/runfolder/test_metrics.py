"""metrics_from_logs gives exactly the metrics the simulator reports."""

from __future__ import annotations

import pytest

from fleetwatch import Parameters
from fleetwatch.network import RoadNetwork
from fleetwatch.params import STRATEGIES
from fleetwatch.runfolder.metrics import metrics_from_logs
from fleetwatch.runfolder.schema import ALL_METRIC_KEYS
from fleetwatch.sim import simulate


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_metrics_from_logs_equal_the_simulators_bit_for_bit(
    grid6: RoadNetwork, small_params: Parameters, strategy: str
) -> None:
    """From the in-memory log tables of a real run, every metric equals the reported one
    with ``==`` (floats bit for bit); only the wall time is passed in."""
    result = simulate(small_params, strategy, network=grid6, strict=True)
    got = metrics_from_logs(
        result.tables,
        network=grid6,
        params=small_params,
        wall_s=result.metrics["wall_s"],
        violations=result.violations,
    )
    assert tuple(got) == ALL_METRIC_KEYS == tuple(result.metrics)
    for key in ALL_METRIC_KEYS:
        assert got[key] == result.metrics[key], key
        assert type(got[key]) is type(result.metrics[key]), key


def test_metrics_from_logs_at_the_horizon_cap(grid6: RoadNetwork, small_params: Parameters) -> None:
    """A run stopped by the horizon cap: the end time and the cap flag follow from the
    undelivered parcels and the metrics still equal the simulator's."""
    params = small_params.replace(**{"simulation.horizon_cap_s": 200.0})
    result = simulate(params, "decentralized", network=grid6)
    assert result.metrics["horizon_cap_hit"]
    got = metrics_from_logs(result.tables, network=grid6, params=params, wall_s=result.metrics["wall_s"])
    assert got == result.metrics
