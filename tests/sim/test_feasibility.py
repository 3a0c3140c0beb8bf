"""Orders that can never be flown, and runs in which none can."""

from __future__ import annotations

import numpy as np
import pytest

from fleetwatch import ConfigError, Parameters
from fleetwatch.sim.demand import Orders
from fleetwatch.sim.feasibility import check_run_feasible, order_energy
from tests.sim.conftest import line_network


def _orders(pairs: list[tuple[int, int]]) -> Orders:
    return Orders(
        release_s=np.arange(len(pairs), dtype=np.float64),
        origin=np.array([p[0] for p in pairs], dtype=np.int64),
        destination=np.array([p[1] for p in pairs], dtype=np.int64),
    )


def test_energy_counts_station_legs_budget_and_reserve() -> None:
    """Need = consumption × (station→origin + (1+α)·trip + destination→station) / speed + margin."""
    net = line_network(11, 100.0)  # nodes 0..10, 1 km long
    p = Parameters().replace(
        **{
            "fleet.speed_mps": 10.0,
            "fleet.consumption_pct_per_min": 6.0,  # 0.1 %/s = 0.01 %/m
            "planning.detour_alpha": 0.5,
            "simulation.reserve_margin_pct": 2.0,
        }
    )
    stations = np.array([0], dtype=np.int64)
    e = order_energy(net, p, _orders([(2, 6), (10, 0)]), stations)
    # (200 + 1.5 × 400 + 600) m × 0.01 %/m + 2 = 16; (1000 + 1500 + 0) × 0.01 + 2 = 27.
    assert e.need_pct == pytest.approx([16.0, 27.0])
    assert e.flyable.all()


def test_an_order_beyond_a_full_battery_is_not_flyable() -> None:
    """With a steep consumption the long order is unflyable, the short one still flyable."""
    net = line_network(11, 100.0)
    p = Parameters().replace(**{"fleet.speed_mps": 10.0, "fleet.consumption_pct_per_min": 180.0})
    e = order_energy(net, p, _orders([(0, 1), (0, 10)]), np.array([0], dtype=np.int64))
    assert e.flyable.tolist() == [True, False]
    check_run_feasible(e)  # one flyable order: the run may start


def test_a_run_with_no_flyable_order_is_refused() -> None:
    """A consumption of 60 %/min on kilometre trips leaves nothing flyable: one-line ConfigError."""
    net = line_network(21, 100.0)
    p = Parameters().replace(**{"fleet.consumption_pct_per_min": 60.0})
    e = order_energy(net, p, _orders([(0, 15), (20, 5)]), np.array([10], dtype=np.int64))
    with pytest.raises(ConfigError, match="no order can be flown") as err:
        check_run_feasible(e)
    assert "\n" not in str(err.value)
    assert "fleet.consumption_pct_per_min" in str(err.value)
