"""The run-folder schema: one definition of columns, metric keys, strategy order and names."""

from __future__ import annotations

import pytest

from fleetwatch import Parameters
from fleetwatch.network import RoadNetwork
from fleetwatch.params import STRATEGIES
from fleetwatch.runfolder import schema
from fleetwatch.sim import simulate


def test_every_column_has_a_kind_and_a_meaning() -> None:
    """Columns are unique per table, of kind i/f/s, each with one line of meaning."""
    for table, columns in schema.TABLES.items():
        names = [c.name for c in columns]
        assert len(set(names)) == len(names), table
        for c in columns:
            assert c.kind in ("i", "f", "s"), (table, c.name)
            assert c.meaning and "\n" not in c.meaning, (table, c.name)
            assert c.unit in ("", "s", "%", "units"), (table, c.name)
        assert schema.pyarrow_schema(table).names == names


def test_metric_keys_split_into_deterministic_and_timing() -> None:
    """metrics.json keys and timing keys are disjoint and together every metric, labelled."""
    assert not set(schema.METRIC_KEYS) & set(schema.TIMING_KEYS)
    assert set(schema.METRIC_KEYS) | set(schema.TIMING_KEYS) == set(schema.ALL_METRIC_KEYS)
    assert tuple(schema.METRIC_LABELS) == schema.ALL_METRIC_KEYS
    assert schema.TABLE1_KEYS == (
        "total_info_gain",
        "coverage_pct",
        "aoi_pct",
        "delivery_delay_pct",
        "planner_calls",
        "cpu_s_per_call",
    )


def test_strategy_order_is_the_papers_table_i() -> None:
    """Rows in the paper's order (Centralized before the proposed Decentralized), all named."""
    assert schema.STRATEGY_ORDER == ("shortest", "distributed", "centralized", "decentralized")
    assert set(schema.STRATEGY_ORDER) == set(STRATEGIES) == set(schema.STRATEGY_NAMES)
    assert schema.display_name("decentralized") == "Decentralized (proposed)"
    assert schema.in_table_order(["decentralized", "mine", "shortest", "centralized"]) == [
        "shortest",
        "centralized",
        "decentralized",
        "mine",
    ]


@pytest.mark.parametrize("strategy", ["centralized", "decentralized"])
def test_simulator_logs_have_the_schema_columns(
    grid6: RoadNetwork, small_params: Parameters, strategy: str
) -> None:
    """The simulator's in-memory tables have exactly the schema's columns (the planner log
    also the per-call timings) and metrics exactly the schema's keys."""
    result = simulate(small_params, strategy, network=grid6)
    assert set(result.tables) == set(schema.TABLES)
    for table, columns in schema.TABLES.items():
        extra = schema.CALL_TIMING_COLUMNS if table == "planner_calls" else ()
        assert set(result.tables[table]) == {c.name for c in columns} | set(extra), table
    assert tuple(result.metrics) == schema.ALL_METRIC_KEYS
