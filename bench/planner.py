"""Benchmark of the cluster planners: the paper's MILP (both timing modes), fast, shortest.

Instances come from :func:`fleetwatch.planner.examples.random_cluster_instance` on the
built-in synthetic Eixample and on the real Eixample graph
(``../shared/data/barcelona/eixample_*``, skipped when absent): K drones whose origins
lie within 300 m of each other, trips of 1–3 km, α = 0.3, realistic belief ages,
fixed seeds (instance ``i`` of size ``K`` uses seed ``base + 1000 K + i``).

Per network, K and planner the report gives the median / p90 / max wall time, the
share proven optimal, the median gap to the best bound any exact-timing MILP run
proved, the median objective relative to the best re-evaluated objective of any MILP
run, and the model size; and for the timing modes, planned vs re-evaluated reward.

Usage::

    python bench/planner.py --k 1 2 3 5 --count 20 --time-limit 30 \\
        --out bench/results/planner.md
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from fleetwatch import ConfigError
from fleetwatch.planner import MilpSettings, PlannerOptions, plan
from fleetwatch.planner.examples import random_cluster_instance
from fleetwatch.planner.instance import PlanningInstance

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / ".." / "shared" / "data" / "barcelona"
PLANNERS = ("milp-exact", "milp-paper", "milp-exact-tf", "fast", "shortest")


def _networks(names: list[str]) -> list[tuple[str, Any]]:
    from fleetwatch.network import eixample_network

    out: list[tuple[str, Any]] = []
    for name in names:
        if name == "synthetic":
            out.append(("synthetic Eixample (805 nodes)", eixample_network()))
        elif name == "real":
            edges = DATA / "eixample_edges.csv"
            if not edges.is_file():
                print(f"skipping the real Eixample: {edges} not found", file=sys.stderr)
                continue
            from fleetwatch.network import load_network

            net = load_network(str(edges))
            out.append((f"real Eixample ({net.n_nodes} nodes)", net))
        else:
            raise SystemExit(f"unknown network {name!r}; use synthetic or real")
    return out


def _options(name: str, args: argparse.Namespace) -> PlannerOptions:
    base = PlannerOptions(
        planner="milp",
        time_limit_s=args.time_limit,
        mip_rel_gap=args.gap,
        threads=args.threads,
        fallback="incumbent",
        warm_start=not args.no_warm_start,
        milp=MilpSettings(highs_options=tuple(args.highs_option)),
    )
    if name == "milp-exact":
        return replace(base, timing="exact")
    if name == "milp-paper":
        return replace(base, timing="paper")
    if name == "milp-exact-tf":
        return replace(base, timing="exact", milp=replace(base.milp, time_flow=True))
    if name == "fast":
        return replace(base, planner="fast")
    if name == "shortest":
        return replace(base, planner="shortest")
    raise SystemExit(f"unknown planner {name!r}; use {', '.join(PLANNERS)}")


def _run(inst: PlanningInstance, name: str, args: argparse.Namespace) -> dict[str, Any]:
    res = plan(inst, _options(name, args))
    return {
        "planner": name,
        "status": res.status,
        "wall_s": res.wall_s,
        "cpu_s": res.cpu_s,
        "objective": res.objective,
        "planned": res.objective_planned,
        "bound": res.best_bound,
        "n_vars": res.n_vars,
        "n_cons": res.n_cons,
        "nodes": res.extra.get("mip_nodes"),
        "highs": res.extra.get("highs_status"),
        "model_routes": res.extra.get("objective_model_routes"),
    }


def _q(values: list[float], q: float) -> float:
    return float(np.quantile(np.asarray(values), q)) if values else float("nan")


def _fmt(v: float, digits: int = 2) -> str:
    return "–" if not np.isfinite(v) else f"{v:.{digits}f}"


def _summarise(rows: list[dict[str, Any]], planners: list[str]) -> list[str]:
    lines = [
        "| network | K | planner | n | time median / p90 / max (s) | proven optimal | "
        "median gap to best bound | median obj / best MILP | vars / cons (median) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    keys = sorted({(r["network"], r["k"]) for r in rows}, key=lambda t: (t[0], t[1]))
    for net, k in keys:
        group = [r for r in rows if r["network"] == net and r["k"] == k]
        by_inst: dict[int, list[dict[str, Any]]] = {}
        for r in group:
            by_inst.setdefault(r["instance"], []).append(r)
        best_obj: dict[int, float] = {}
        best_bound: dict[int, float] = {}
        for i, rs in by_inst.items():
            milp = [r for r in rs if r["planner"].startswith("milp")]
            best_obj[i] = max((r["objective"] for r in milp), default=float("nan"))
            # Every MILP bound is an upper bound on the true optimum (the paper timing
            # relaxes the exact model, and the time-flow rows are valid for both).
            bounds = [r["bound"] for r in milp if r["bound"] is not None]
            best_bound[i] = min(bounds) if bounds else float("nan")
        for p in planners:
            rs = [r for r in group if r["planner"] == p]
            if not rs:
                continue
            t = [r["wall_s"] for r in rs]
            proven = np.mean([r["status"] == "optimal" for r in rs]) if p.startswith("milp") else float("nan")
            gaps = [
                max(0.0, best_bound[r["instance"]] - r["objective"]) / max(r["objective"], 1e-9)
                for r in rs
                if np.isfinite(best_bound[r["instance"]])
            ]
            rel = [
                r["objective"] / best_obj[r["instance"]]
                for r in rs
                if np.isfinite(best_obj[r["instance"]]) and best_obj[r["instance"]] > 0
            ]
            nv = statistics.median([r["n_vars"] for r in rs])
            nc = statistics.median([r["n_cons"] for r in rs])
            size = f"{nv:.0f} / {nc:.0f}" if nv else "–"
            lines.append(
                f"| {net} | {k} | {p} | {len(rs)} | {_fmt(_q(t, 0.5))} / {_fmt(_q(t, 0.9))} / "
                f"{_fmt(max(t))} | {_fmt(100 * proven, 0)} % | {_fmt(100 * _q(gaps, 0.5))} % | "
                f"{_fmt(_q(rel, 0.5), 4)} | {size} |"
            )
    return lines


def _timing_table(rows: list[dict[str, Any]]) -> list[str]:
    lines = [
        "| network | K | n | paper: planned / re-evaluated (median, max) | "
        "paper re-evaluated / exact re-evaluated (median, min) | time paper / exact (median s) |",
        "|---|---|---|---|---|---|",
    ]
    keys = sorted({(r["network"], r["k"]) for r in rows}, key=lambda t: (t[0], t[1]))
    for net, k in keys:
        pap = {
            r["instance"]: r
            for r in rows
            if r["network"] == net and r["k"] == k and r["planner"] == "milp-paper"
        }
        exa = {
            r["instance"]: r
            for r in rows
            if r["network"] == net and r["k"] == k and r["planner"] == "milp-exact"
        }
        common = sorted(set(pap) & set(exa))
        if not common:
            continue
        over = [
            pap[i]["planned"] / pap[i]["model_routes"]
            for i in common
            if pap[i]["planned"] and pap[i]["model_routes"]
        ]
        ratio = [pap[i]["objective"] / exa[i]["objective"] for i in common if exa[i]["objective"] > 0]
        tp = [pap[i]["wall_s"] for i in common]
        te = [exa[i]["wall_s"] for i in common]
        worst = max(over, default=float("nan"))
        lines.append(
            f"| {net} | {k} | {len(common)} | {_fmt(_q(over, 0.5), 4)}, {_fmt(worst, 4)} | "
            f"{_fmt(_q(ratio, 0.5), 4)}, {_fmt(min(ratio, default=float('nan')), 4)} | "
            f"{_fmt(_q(tp, 0.5))} / {_fmt(_q(te, 0.5))} |"
        )
    return lines


def _machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        import highspy

        hv = f"HiGHS {highspy._core._Highs().version()}"
    except Exception:  # the version string is informative only
        hv = "HiGHS"
    load = os.getloadavg()
    return (
        f"{os.cpu_count()} cores ({cpu}), Python {platform.python_version()}, {hv}; "
        f"load average at the end {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f}"
    )


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and write the Markdown report."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--k", type=int, nargs="+", default=[1, 2, 3, 5], help="cluster sizes")
    ap.add_argument("--count", type=int, default=20, help="instances per K and network")
    ap.add_argument("--time-limit", type=float, default=30.0, help="MILP time limit (s)")
    ap.add_argument("--gap", type=float, default=1e-4, help="MILP relative gap")
    ap.add_argument("--threads", type=int, default=1, help="HiGHS threads")
    ap.add_argument("--networks", nargs="+", default=["synthetic", "real"])
    ap.add_argument("--planners", nargs="+", default=list(PLANNERS), choices=PLANNERS)
    ap.add_argument("--seed", type=int, default=0, help="base seed")
    ap.add_argument("--no-warm-start", action="store_true")
    ap.add_argument(
        "--highs-option",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="extra HiGHS option for every MILP solve (repeatable), e.g. mip_heuristic_effort=0",
    )
    ap.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "planner.md")
    ap.add_argument("--raw", type=Path, default=None, help="also write the raw rows as JSON")
    args = ap.parse_args(argv)
    try:
        MilpSettings(highs_options=tuple(args.highs_option))
    except ConfigError as exc:
        raise SystemExit(str(exc)) from None

    started = datetime.now(UTC)
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    for net_name, net in _networks(args.networks):
        for k in args.k:
            for i in range(args.count):
                rng = np.random.default_rng(args.seed + 1000 * k + i)
                inst = random_cluster_instance(net, rng, k=k)
                for p in args.planners:
                    r = _run(inst, p, args)
                    r.update(network=net_name, k=k, instance=i)
                    rows.append(r)
                    print(
                        f"{net_name[:9]} K={k} #{i} {p:16s} {r['status']:9s} "
                        f"{r['wall_s']:7.2f}s obj {r['objective']:10.1f}",
                        flush=True,
                    )
    total = time.perf_counter() - t0
    cmd = "python bench/planner.py " + " ".join(argv if argv is not None else sys.argv[1:])
    try:
        rev = subprocess.run(
            ["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=False,
        ).stdout.strip()
    except OSError:
        rev = "?"
    md = [
        "# Planner benchmark",
        "",
        f"- date: {started:%Y-%m-%d %H:%M} UTC; total {total / 60:.1f} min; git {rev} (+ working tree)",
        f"- machine: {_machine()}",
        f"- command: `{cmd}`",
        f"- settings: time limit {args.time_limit:g} s, mip_rel_gap {args.gap:g}, threads {args.threads}, "
        f"warm start {'off' if args.no_warm_start else 'on (fast planner)'}, fallback incumbent"
        + (f", HiGHS options {' '.join(args.highs_option)}" if args.highs_option else ""),
        "- instances: random_cluster_instance (origins within 300 m, trips 1–3 km, α = 0.3, "
        "realistic beliefs), seed = base + 1000 K + i",
        "- times are wall-clock of one `plan()` call (MILP: includes the warm start and the model build)",
        "",
        "## Planners",
        "",
        *_summarise(rows, args.planners),
        "",
        "`milp-exact-tf` is the exact MILP with the arc-time flow extension (ablation; off by default).",
        "Gap: to the smallest bound any MILP run proved for the instance. "
        "Objective: re-evaluated by the validator, relative to the best MILP run.",
        "",
        "## Timing modes (paper vs exact)",
        "",
        *_timing_table(rows),
        "",
    ]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(md), encoding="utf-8")
    if args.raw:
        args.raw.write_text(json.dumps(rows), encoding="utf-8")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
