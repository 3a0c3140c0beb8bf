"""Does more traffic *information* (the paper's proxy) mean better traffic *knowledge*?

For each seed: run the four strategies (``fleetwatch run`` defaults), build the SUMO
ground truth for that run and score every strategy's traffic map
(:func:`fleetwatch.traffic.study.run_traffic_study`). Then, over all runs:

- per strategy: mean and 95 % t-interval of the Kalman map's VKT-weighted speed and
  density RMSE, and of the *error reduction* (historical-mean map's RMSE minus the
  Kalman map's: what the drones' scans bought);
- per seed: whether ranking the strategies by info gain gives the same order as ranking
  them by error reduction (Kendall's τ per seed);
- across runs: Pearson and Spearman correlation between info gain and error reduction,
  raw and within seed (each seed's mean removed, so that seed-to-seed differences in
  traffic do not drive the correlation).

Usage::

    python bench/traffic_study.py --seeds 5 --out bench/results/traffic-study.md

Needs the ``traffic`` extra (``pip install "fleetwatch[traffic]"``).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from fleetwatch import Parameters
from fleetwatch.network import load_network
from fleetwatch.runfolder.schema import STRATEGY_ORDER, display_name
from fleetwatch.sim import run
from fleetwatch.traffic.study import run_traffic_study

ERRORS = ("speed_rmse_mps", "density_rmse_veh_km")


def _ci(values: list[float]) -> tuple[float, float]:
    """Mean and half-width of the 95 % t-interval."""
    a = np.asarray(values, dtype=np.float64)
    if a.size < 2:
        return float(a.mean()), float("nan")
    return float(a.mean()), float(stats.t.ppf(0.975, a.size - 1) * a.std(ddof=1) / np.sqrt(a.size))


def study(seeds: int, work: Path, params: Parameters) -> list[dict[str, Any]]:
    """Run the fleet and the traffic study per seed; one row per (seed, strategy)."""
    rows: list[dict[str, Any]] = []
    net = load_network(params.network)
    for seed in range(seeds):
        out = work / f"seed{seed}"
        t0 = time.perf_counter()
        res = run(params.replace(seed=seed), out_dir=out, network=net)
        t_fleet = time.perf_counter() - t0
        t0 = time.perf_counter()
        summary = run_traffic_study(out, net, network_spec=params.network)
        t_traffic = time.perf_counter() - t0
        for s, r in res.results.items():
            row: dict[str, Any] = {"seed": seed, "strategy": s, "info_gain": r.metrics["total_info_gain"]}
            row["coverage_pct"] = r.metrics["coverage_pct"]
            for e in ERRORS:
                row[f"kalman_{e}"] = summary[s][f"kalman_{e}"]
                row[f"prior_{e}"] = summary[s][f"prior_{e}"]
                row[f"reduction_{e}"] = summary[s][f"prior_{e}"] - summary[s][f"kalman_{e}"]
            row["fleet_s"], row["traffic_s"] = t_fleet, t_traffic
            rows.append(row)
        print(f"seed {seed}: fleet {t_fleet:.1f} s, traffic {t_traffic:.1f} s", flush=True)
    return rows


def report(rows: list[dict[str, Any]], params: Parameters) -> str:
    """The Markdown tables of the study."""
    strategies = [s for s in STRATEGY_ORDER if any(r["strategy"] == s for r in rows)]
    seeds = sorted({r["seed"] for r in rows})
    lines = [
        f"Network `{params.network}`, {len(seeds)} seeds, default fleet and traffic parameters.",
        "",
        "| strategy | info gain | speed RMSE (m/s) | density RMSE (veh/km) "
        "| speed error reduction | density error reduction |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for s in strategies:
        sel = [r for r in rows if r["strategy"] == s]
        cells = [_ci([r[k] for r in sel]) for k in ("info_gain", *(f"kalman_{e}" for e in ERRORS))]
        cells += [_ci([r[f"reduction_{e}"] for r in sel]) for e in ERRORS]
        fmt = ["{:,.0f} ± {:,.0f}"] + ["{:.3f} ± {:.3f}"] * 4
        lines.append(
            f"| {display_name(s)} | "
            + " | ".join(f.format(m, h) for f, (m, h) in zip(fmt, cells, strict=True))
            + " |"
        )
    lines += [
        "",
        "Means ± half-widths of 95 % t-intervals over seeds. Error reduction = the",
        "historical-mean map's RMSE minus the Kalman map's (what the scans bought).",
        "",
    ]
    lines += [
        "| error | seeds where the info-gain ranking = the error-reduction ranking | mean Kendall τ "
        "| Pearson r (raw / within seed) | Spearman ρ (raw / within seed) |",
        "|---|---:|---:|---:|---:|",
    ]
    for e in ERRORS:
        taus, same = [], 0
        for seed in seeds:
            sel = [r for r in rows if r["seed"] == seed]
            gain = [r["info_gain"] for r in sel]
            red = [r[f"reduction_{e}"] for r in sel]
            tau = stats.kendalltau(gain, red).statistic
            taus.append(float(tau))
            same += int(np.array_equal(np.argsort(gain), np.argsort(red)))
        g = np.array([r["info_gain"] for r in rows])
        d = np.array([r[f"reduction_{e}"] for r in rows])
        sid = np.array([r["seed"] for r in rows])
        gw = g - np.array([g[sid == s].mean() for s in sid])
        dw = d - np.array([d[sid == s].mean() for s in sid])
        lines.append(
            f"| {e} | {same} / {len(seeds)} | {np.mean(taus):.2f} "
            f"| {stats.pearsonr(g, d).statistic:.2f} / {stats.pearsonr(gw, dw).statistic:.2f} "
            f"| {stats.spearmanr(g, d).statistic:.2f} / {stats.spearmanr(gw, dw).statistic:.2f} |"
        )
    fleet = np.mean([r["fleet_s"] for r in rows])
    traffic = np.mean([r["traffic_s"] for r in rows])
    lines += [
        "",
        f"Wall time per seed: fleet run {fleet:.1f} s, traffic study {traffic:.1f} s "
        f"({(fleet + traffic) / fleet:.2f}× the run without traffic).",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    """Run the study and write its tables."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--network", default=None, help="network spec (default: the run default)")
    ap.add_argument("--work", type=Path, default=Path("runs/traffic-study"))
    ap.add_argument("--out", type=Path, default=Path("bench/results/traffic-study.md"))
    args = ap.parse_args()
    params = Parameters() if args.network is None else Parameters(network=args.network)
    rows = study(args.seeds, args.work, params)
    (args.work / "rows.json").write_text(json.dumps(rows, indent=1))
    text = report(rows, params)
    args.out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
