"""Statistics on known inputs: t intervals and paired tests computed by hand."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from fleetwatch.experiments.stats import mean_ci, paired_comparisons, paired_tests, point_columns, summarize

# Student-t quantiles t_{0.975, df} from printed tables (not from scipy).
T975 = {1: 12.7062, 4: 2.7764, 5: 2.5706, 9: 2.2622}


def test_mean_ci_of_one_to_five() -> None:
    """[1..5]: mean 3, s = √2.5, half-width = 2.7764·√2.5/√5 = 1.9632."""
    ci = mean_ci([1, 2, 3, 4, 5])
    assert ci.n == 5 and ci.mean == 3.0
    assert ci.std == pytest.approx(math.sqrt(2.5))
    assert ci.half_width == pytest.approx(1.9632, abs=1e-4)
    assert ci.low == pytest.approx(3 - 1.9632, abs=1e-4) and ci.high == pytest.approx(3 + 1.9632, abs=1e-4)


def test_mean_ci_two_values_and_edge_cases() -> None:
    """[0, 2]: half-width t_{0.975,1}·√2/√2 = 12.706; one value: no interval; NaNs dropped."""
    assert mean_ci([0.0, 2.0]).half_width == pytest.approx(T975[1], abs=1e-3)
    one = mean_ci([4.0, math.nan])
    assert one.n == 1 and one.mean == 4.0 and math.isnan(one.half_width)
    assert mean_ci([]).n == 0 and math.isnan(mean_ci([]).mean)
    same = mean_ci([7.0, 7.0, 7.0])
    assert same.half_width == 0.0 and same.low == same.high == 7.0


def test_mean_ci_other_level() -> None:
    """A 90 % interval of [1..5] uses t_{0.95,4} = 2.1318."""
    assert mean_ci([1, 2, 3, 4, 5], confidence=0.90).half_width == pytest.approx(
        2.1318 * math.sqrt(2.5) / math.sqrt(5), abs=1e-4
    )
    with pytest.raises(ValueError):
        mean_ci([1, 2], confidence=95)


def test_paired_tests_known_values() -> None:
    """d = [0.5, 1, …, 3]: t = 1.75/(0.93541/√6) = 4.5826 (df 5); Wilcoxon exact p = 2/2⁶."""
    b = np.array([10.0, 20.0, 30.0, 40.0, 50.0, 60.0])
    d = np.array([0.5, 1.0, 1.5, 2.0, 2.5, 3.0])
    t, w = paired_tests(b + d, b)
    assert t.test == "paired t-test" and t.statistic == pytest.approx(4.5826, abs=1e-4)
    # two-sided p of t = 4.5826 with 5 df lies between the tabled 0.01 (4.032) and 0.002 (5.893)
    assert 0.002 < t.p_value < 0.01
    assert w.test == "Wilcoxon signed-rank" and w.method == "exact"
    assert w.p_value == pytest.approx(2 / 64)
    assert w.statistic == 0.0  # the smaller rank sum: no negative differences


def test_paired_tests_degenerate() -> None:
    """Zero or constant differences and too few pairs give NaN p-values with the reason."""
    t, w = paired_tests([1.0, 2.0, 3.0], [1.0, 2.0, 3.0])
    assert math.isnan(t.p_value) and math.isnan(w.p_value) and "zero" in t.method
    t, w = paired_tests([2.0, 3.0, 4.0, 5.0, 6.0, 7.0], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    assert math.isnan(t.p_value) and "equal" in t.method
    assert w.p_value > 0  # ties in |d|: normal approximation, still defined
    assert w.method.startswith("normal approximation")
    t, _ = paired_tests([1.0], [0.0])
    assert "fewer than 2" in t.method


def _results() -> pd.DataFrame:
    """Hand-made results: two strategies, seeds 0–4, two fleet sizes; one failed run."""
    rows = []
    for n in (3, 5):
        for strategy, off in (("shortest", 0.0), ("decentralized", 100.0)):
            for seed in range(5):
                rows.append(
                    {
                        "strategy": strategy,
                        "seed": seed,
                        "fleet.n_drones": n,
                        "network": "eixample",
                        "simulation.strategies": f'["{strategy}"]',
                        "status": "ok",
                        "total_info_gain": 1000.0 + off + 10.0 * seed + n,
                        "coverage_pct": 40.0 + seed * seed + (off / 10 if seed else 0.0),
                    }
                )
    rows.append(
        {
            "strategy": "shortest",
            "seed": 9,
            "fleet.n_drones": 3,
            "network": "eixample",
            "simulation.strategies": '["shortest"]',
            "status": "failed",
            "total_info_gain": math.nan,
            "coverage_pct": math.nan,
        }
    )
    return pd.DataFrame(rows)


def test_point_columns_ignore_seed_and_strategy_list() -> None:
    """Only parameters that vary, other than the seed, define parameter points."""
    assert point_columns(_results()) == ["fleet.n_drones"]


def test_summarize_known_values() -> None:
    """Per point and strategy: seeds 0–4 → mean 1020 + off + n, half-width 2.7764·√250/√5."""
    s = summarize(_results(), metrics=["total_info_gain"])
    assert len(s) == 4  # 2 points × 2 strategies; the failed run is left out
    row = s[(s["strategy"] == "decentralized") & (s["fleet.n_drones"] == 5)].iloc[0]
    assert row["n"] == 5 and row["mean"] == pytest.approx(1125.0)
    assert row["ci_half_width"] == pytest.approx(T975[4] * math.sqrt(250) / math.sqrt(5), abs=1e-3)
    assert row["seeds"] == "0,1,2,3,4"
    assert list(s["strategy"][:2]) == ["shortest", "decentralized"]  # Table I order


def test_paired_comparisons_on_common_seeds() -> None:
    """Decentralized − shortest: a constant 100 on info gain; coverage differs by 10 except seed 0."""
    c = paired_comparisons(_results(), metrics=["total_info_gain", "coverage_pct"])
    assert set(c["a"]) == {"decentralized"} and set(c["b"]) == {"shortest"}
    assert len(c) == 2 * 2 * 2  # points × metrics × tests
    gain = c[(c["metric"] == "total_info_gain") & (c["fleet.n_drones"] == 3)]
    assert (gain["n_pairs"] == 5).all() and (gain["mean_diff"] == 100.0).all()
    cov = c[(c["metric"] == "coverage_pct") & (c["fleet.n_drones"] == 3)].set_index("test")
    assert cov.at["paired t-test", "mean_diff"] == pytest.approx(8.0)  # (0 + 4·10)/5
    # Wilcoxon: one zero dropped, four tied positive differences → normal approximation.
    assert "1 zero differences dropped" in cov.at["Wilcoxon signed-rank", "method"]
    # t on d = [0, 10, 10, 10, 10]: mean 8, s = √20, t = 8/(√20/√5) = 4.0
    assert cov.at["paired t-test", "statistic"] == pytest.approx(4.0)
