"""Statistics over seeds: means with confidence intervals, paired strategy comparisons.

- :func:`mean_ci`: mean and two-sided Student-t confidence interval,
  ``mean ± t_{1-(1-c)/2, n-1} · s / √n`` with the sample standard deviation ``s``
  (``ddof = 1``). One value gives the mean and a NaN interval.
- :func:`summarize`: :func:`mean_ci` of every metric per strategy and parameter point
  (the groups are the parameters that vary across the results, seed excepted).
- :func:`paired_comparisons`: two strategies compared on the seeds both finished at
  the same parameter point: the mean difference with its t interval, the paired t-test
  (:func:`scipy.stats.ttest_rel`) and the Wilcoxon signed-rank test
  (:func:`scipy.stats.wilcoxon`, exact null distribution when there are no zero
  differences and no ties and n ≤ 50, else the normal approximation), both two-sided.
  Each row names the test and the method it used.
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats as sps

from fleetwatch.experiments.store import METRICS
from fleetwatch.experiments.sweepfile import param_keys
from fleetwatch.params import STRATEGIES

__all__ = [
    "MeanCI",
    "PairedTest",
    "default_pairs",
    "mean_ci",
    "paired_comparisons",
    "paired_tests",
    "point_columns",
    "summarize",
]

# Parameters that identify a run, not a parameter point.
_NOT_POINT = ("seed", "simulation.strategies")


@dataclass(frozen=True)
class MeanCI:
    """Mean and confidence interval of a sample.

    Attributes
    ----------
    n
        Sample size (NaNs dropped).
    mean, std
        Sample mean and standard deviation (``ddof=1``; NaN if ``n < 2``).
    low, high
        Interval bounds (NaN if ``n < 2``).
    half_width
        ``t · s / √n`` (NaN if ``n < 2``).
    confidence
        Confidence level, e.g. 0.95.
    """

    n: int
    mean: float
    std: float
    low: float
    high: float
    half_width: float
    confidence: float


def mean_ci(values: Iterable[float], confidence: float = 0.95) -> MeanCI:
    """Mean and Student-t confidence interval of ``values`` (NaNs ignored).

    Parameters
    ----------
    values
        The sample (e.g. one metric over seeds).
    confidence
        Two-sided confidence level in (0, 1).

    Returns
    -------
    MeanCI
        ``n = 0`` gives NaN everywhere; ``n = 1`` the value and a NaN interval.
    """
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    x = np.asarray([float(v) for v in values], dtype=float)
    x = x[~np.isnan(x)]
    n = int(x.size)
    if n == 0:
        return MeanCI(0, math.nan, math.nan, math.nan, math.nan, math.nan, confidence)
    mean = float(x.mean())
    if n == 1:
        return MeanCI(1, mean, math.nan, math.nan, math.nan, math.nan, confidence)
    std = float(x.std(ddof=1))
    half = float(sps.t.ppf(0.5 + confidence / 2, n - 1)) * std / math.sqrt(n)
    return MeanCI(n, mean, std, mean - half, mean + half, half, confidence)


@dataclass(frozen=True)
class PairedTest:
    """Result of one two-sided paired test.

    Attributes
    ----------
    test
        ``paired t-test`` or ``Wilcoxon signed-rank``.
    method
        How the p-value was computed (``t distribution``, ``exact``, ``normal
        approximation``) or why there is none.
    statistic, p_value
        NaN when the test is undefined (fewer than 2 pairs, no non-zero
        difference, or — for the t-test — all differences equal).
    """

    test: str
    method: str
    statistic: float
    p_value: float


def paired_tests(a: Sequence[float], b: Sequence[float]) -> tuple[PairedTest, PairedTest]:
    """Paired t-test and Wilcoxon signed-rank test of ``a`` against ``b``.

    Parameters
    ----------
    a, b
        Paired samples (same seeds, same order), without NaN.

    Returns
    -------
    tuple of PairedTest
        ``(t-test, Wilcoxon)``.
    """
    x = np.asarray(a, dtype=float)
    y = np.asarray(b, dtype=float)
    if x.shape != y.shape:
        raise ValueError("paired samples must have the same length")
    d = x - y
    n = int(d.size)
    nan = math.nan
    if n < 2:
        why = "fewer than 2 pairs"
        return PairedTest("paired t-test", why, nan, nan), PairedTest("Wilcoxon signed-rank", why, nan, nan)
    nonzero = d[d != 0]
    if nonzero.size == 0:
        why = "all differences are zero"
        return PairedTest("paired t-test", why, nan, nan), PairedTest("Wilcoxon signed-rank", why, nan, nan)

    if np.all(d == d[0]):
        ttest = PairedTest("paired t-test", "all differences are equal (zero variance)", nan, nan)
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            res = sps.ttest_rel(x, y)
        ttest = PairedTest("paired t-test", "t distribution", float(res.statistic), float(res.pvalue))

    # Exact when the signed-rank null distribution is exact: no zeros, no tied |d|.
    ties = np.unique(np.abs(nonzero)).size < nonzero.size
    exact = nonzero.size == n and not ties and n <= 50
    method = "exact" if exact else "asymptotic"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scipy warns about small n / ties for 'asymptotic'
        w = sps.wilcoxon(x, y, zero_method="wilcox", method=method)
    label = "exact" if exact else "normal approximation"
    if nonzero.size < n:
        label += f" ({n - int(nonzero.size)} zero differences dropped)"
    wtest = PairedTest("Wilcoxon signed-rank", label, float(w.statistic), float(w.pvalue))
    return ttest, wtest


def point_columns(df: pd.DataFrame) -> list[str]:
    """The parameter columns that vary across ``df`` (seed excepted), in parameter order.

    These define the parameter points: rows with equal values in them (and the same
    strategy) are repetitions over seeds.
    """
    cols = []
    for key in param_keys():
        if key in _NOT_POINT or key not in df.columns:
            continue
        if df[key].nunique(dropna=False) > 1:
            cols.append(key)
    return cols


def _ok(df: pd.DataFrame) -> pd.DataFrame:
    return df[df["status"] == "ok"] if "status" in df.columns else df


def _metric_columns(df: pd.DataFrame, metrics: Sequence[str] | None) -> list[str]:
    if metrics is not None:
        return [m for m in metrics if m in df.columns]
    return [m for m in METRICS if m in df.columns]


def _strategy_order(values: Iterable[str]) -> list[str]:
    present = list(dict.fromkeys(values))
    known = [s for s in STRATEGIES if s in present]
    return known + sorted(s for s in present if s not in STRATEGIES)


def summarize(
    df: pd.DataFrame,
    *,
    metrics: Sequence[str] | None = None,
    by: Sequence[str] | None = None,
    confidence: float = 0.95,
) -> pd.DataFrame:
    """Mean and confidence interval of each metric per strategy and parameter point.

    Parameters
    ----------
    df
        Results (:func:`~fleetwatch.experiments.store.load_results`); only runs with
        status ``ok`` count.
    metrics
        Metric columns; default every column of :data:`~fleetwatch.experiments.store.METRICS`.
    by
        Parameter columns defining a point; default :func:`point_columns`.
    confidence
        Confidence level.

    Returns
    -------
    pandas.DataFrame
        Long format: the ``by`` columns, ``strategy``, ``metric``, ``n``, ``mean``,
        ``std``, ``ci_low``, ``ci_high``, ``ci_half_width``, ``seeds`` (the seeds used,
        comma-separated).
    """
    keys = list(point_columns(df) if by is None else by)
    ok = _ok(df)
    rows: list[dict[str, Any]] = []
    mcols = _metric_columns(df, metrics)
    if ok.empty:
        return pd.DataFrame(
            columns=[
                *keys,
                "strategy",
                "metric",
                "n",
                "mean",
                "std",
                "ci_low",
                "ci_high",
                "ci_half_width",
                "seeds",
            ]
        )
    groups = (
        ok.groupby([*keys, "strategy"], sort=False, dropna=False)
        if keys
        else ok.groupby("strategy", sort=False)
    )
    order = {s: i for i, s in enumerate(_strategy_order(ok["strategy"]))}
    for gkey, g in groups:
        gvals = gkey if isinstance(gkey, tuple) else (gkey,)
        point = dict(zip([*keys, "strategy"], gvals, strict=True))
        seeds = ",".join(str(s) for s in sorted(g["seed"].tolist())) if "seed" in g else ""
        for m in mcols:
            ci = mean_ci(g[m].to_numpy(dtype=float), confidence)
            rows.append(
                {
                    **point,
                    "metric": m,
                    "n": ci.n,
                    "mean": ci.mean,
                    "std": ci.std,
                    "ci_low": ci.low,
                    "ci_high": ci.high,
                    "ci_half_width": ci.half_width,
                    "seeds": seeds,
                }
            )
    out = pd.DataFrame(rows)
    out["_s"] = out["strategy"].map(order)
    out["_m"] = out["metric"].map({m: i for i, m in enumerate(mcols)})
    out = out.sort_values([*keys, "_s", "_m"], kind="stable").drop(columns=["_s", "_m"])
    return out.reset_index(drop=True)


def default_pairs(strategies: Iterable[str]) -> list[tuple[str, str]]:
    """The comparisons made by default: the proposed method against each other strategy
    present, or every pair when ``decentralized`` is absent."""
    present = _strategy_order(strategies)
    if "decentralized" in present:
        return [("decentralized", s) for s in present if s != "decentralized"]
    return list(itertools.combinations(present, 2))


def paired_comparisons(
    df: pd.DataFrame,
    *,
    pairs: Sequence[tuple[str, str]] | None = None,
    metrics: Sequence[str] | None = None,
    by: Sequence[str] | None = None,
    confidence: float = 0.95,
) -> pd.DataFrame:
    """Compare strategies on common seeds at every parameter point.

    Parameters
    ----------
    df
        Results; only runs with status ``ok`` and a non-NaN metric count.
    pairs
        ``(a, b)`` strategy pairs; the difference is ``a − b``. Default
        :func:`default_pairs`.
    metrics, by, confidence
        As in :func:`summarize`.

    Returns
    -------
    pandas.DataFrame
        Two rows per point, pair and metric (one per test): the ``by`` columns, ``a``,
        ``b``, ``metric``, ``n_pairs``, ``seeds``, ``mean_a``, ``mean_b``,
        ``mean_diff``, ``diff_ci_low``, ``diff_ci_high``, ``test``, ``method``,
        ``statistic``, ``p_value``.
    """
    keys = list(point_columns(df) if by is None else by)
    ok = _ok(df)
    mcols = _metric_columns(df, metrics)
    pair_list = list(pairs) if pairs is not None else default_pairs(ok["strategy"]) if not ok.empty else []
    rows: list[dict[str, Any]] = []
    # Points in sorted order, so that reports list them the same way every time.
    groups = ok.groupby(keys, sort=True, dropna=False) if keys else [((), ok)]
    for gkey, g in groups:
        gvals = gkey if isinstance(gkey, tuple) else (gkey,)
        point = dict(zip(keys, gvals, strict=True))
        for a, b in pair_list:
            ga = g[g["strategy"] == a]
            gb = g[g["strategy"] == b]
            if ga.empty or gb.empty:
                continue
            for m in mcols:
                sa = _by_seed(ga, m)
                sb = _by_seed(gb, m)
                common = sorted(set(sa.index) & set(sb.index))
                xa = sa.loc[common].to_numpy(dtype=float)
                xb = sb.loc[common].to_numpy(dtype=float)
                diff = mean_ci(xa - xb, confidence)
                base = {
                    **point,
                    "a": a,
                    "b": b,
                    "metric": m,
                    "n_pairs": len(common),
                    "seeds": ",".join(str(s) for s in common),
                    "mean_a": float(np.mean(xa)) if len(common) else math.nan,
                    "mean_b": float(np.mean(xb)) if len(common) else math.nan,
                    "mean_diff": diff.mean,
                    "diff_ci_low": diff.low,
                    "diff_ci_high": diff.high,
                }
                for t in paired_tests(xa, xb):
                    rows.append(
                        {
                            **base,
                            "test": t.test,
                            "method": t.method,
                            "statistic": t.statistic,
                            "p_value": t.p_value,
                        }
                    )
    columns = [
        *keys,
        "a",
        "b",
        "metric",
        "n_pairs",
        "seeds",
        "mean_a",
        "mean_b",
        "mean_diff",
        "diff_ci_low",
        "diff_ci_high",
        "test",
        "method",
        "statistic",
        "p_value",
    ]
    return pd.DataFrame(rows, columns=columns)


def _by_seed(g: pd.DataFrame, metric: str) -> pd.Series:
    """Metric per seed (NaN dropped); a seed run twice at one point keeps its first run."""
    s = g[["seed", metric]].dropna().drop_duplicates(subset="seed", keep="first")
    return pd.Series(s[metric].to_numpy(dtype=float), index=s["seed"].to_numpy())
