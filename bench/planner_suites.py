"""Run the planners on the benchmark suites of ``bench/instances`` (known optima).

One command runs every suite and planner::

    python bench/planner_suites.py                       # all suites, all planners
    python bench/planner_suites.py --suite tiny --planner exact fast
    python bench/planner_suites.py --suite medium --planner milp --time-limit 20

Each (planner, instance) result is kept in a raw JSON file (``--raw``, default
``bench/results/planner-suites.json``), so re-running one planner or suite updates its
rows and keeps the others; the Markdown table (``--out``, default
``bench/results/planner-suites.md``) is written from all results in the raw file.

Rows: planner, suite, K, network, n, median and p90 wall time of one call, the share
proven optimal (status ``optimal``), and the gap to the optimum — tiny: the
enumerated optimum in the manifest; medium: the certified optimum in the manifest
(``--certify`` stores the exact planner's proven optima there); large: the best
(smallest) bound any run proved. Objectives are always the independent evaluator's on
the full instance (every drone of the cluster, with or without slack).

Planners: ``fast`` and ``milp`` run through :func:`fleetwatch.planner.plan` (threads =
1); ``exact`` is :func:`fleetwatch.planner.exact.solve_exact` on the full instance;
``shortest`` every drone on its shortest path.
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
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from fleetwatch.planner import PlannerOptions, plan
from fleetwatch.planner.instance import PlanningInstance
from fleetwatch.planner.validate import evaluate_routes, validate_routes

HERE = Path(__file__).resolve().parent
INSTANCES = HERE / "instances"
SUITES = ("tiny", "medium", "large")
PLANNERS = ("exact", "fast", "milp", "shortest")
CERTIFY_GAP = 1e-4


def _run(inst: PlanningInstance, planner: str, time_limit: float) -> dict[str, Any]:
    t0 = time.perf_counter()
    if planner == "exact":
        from fleetwatch.planner.exact import solve_exact

        res = solve_exact(inst, time_limit_s=time_limit)
    elif planner == "milp":
        res = plan(inst, PlannerOptions(planner="milp", time_limit_s=time_limit, threads=1))
    else:
        res = plan(inst, PlannerOptions(planner=planner))
    wall = time.perf_counter() - t0
    routes = [np.asarray(r, dtype=np.int64) for r in res.routes]
    ok = all(c.ok for c in validate_routes(inst, routes, check_budget=False))
    return {
        "wall_s": wall,
        "objective": evaluate_routes(inst, routes),
        "status": res.status,
        "bound": res.best_bound,
        "valid": ok,
        "extra": {k: v for k, v in res.extra.items() if isinstance(v, int | float | str | bool)},
    }


def _q(values: list[float], q: float) -> float:
    return float(np.quantile(np.asarray(values), q)) if values else float("nan")


def _pct(v: float) -> str:
    return "–" if not np.isfinite(v) else f"{100 * v:.2f} %"


def _reference(
    rows: list[dict[str, Any]], manifest: dict[str, dict[str, Any]]
) -> dict[str, tuple[float, str]]:
    """Per instance file: (reference value, kind) for the gap column."""
    ref: dict[str, tuple[float, str]] = {}
    by_file: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        by_file.setdefault(r["file"], []).append(r)
    for f, rs in by_file.items():
        m = manifest.get(f, {})
        if "optimum" in m:
            ref[f] = (float(m["optimum"]), "optimum")
            continue
        bounds = [r["bound"] for r in rs if r.get("bound") is not None]
        if bounds:
            ref[f] = (min(bounds), "bound")
    return ref


def _table(rows: list[dict[str, Any]], manifest: dict[str, dict[str, Any]]) -> list[str]:
    ref = _reference(rows, manifest)
    groups: dict[tuple[str, str, int, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["planner"], r["suite"], r["k"], r["network"]), []).append(r)
    out = [
        "| planner | suite | K | network | n | wall median / p90 (s) | proven optimal | "
        "gap to optimum median / p90 / max | reference |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    order = {s: i for i, s in enumerate(SUITES)}
    for key in sorted(groups, key=lambda g: (order[g[1]], g[3], g[2], g[0])):
        rs = groups[key]
        walls = [r["wall_s"] for r in rs]
        proven = sum(r["status"] == "optimal" for r in rs)
        gaps, kinds = [], set()
        for r in rs:
            if r["file"] in ref:
                v, kind = ref[r["file"]]
                kinds.add(kind)
                gaps.append(max(0.0, v - r["objective"]) / max(abs(v), 1e-9))
        invalid = sum(not r["valid"] for r in rs)
        note = ("; " + f"{invalid} invalid") if invalid else ""
        out.append(
            f"| {key[0]} | {key[1]} | {key[2]} | {key[3]} | {len(rs)} | "
            f"{statistics.median(walls):.3f} / {_q(walls, 0.9):.3f} | {proven} / {len(rs)} | "
            f"{_pct(statistics.median(gaps) if gaps else float('nan'))} / {_pct(_q(gaps, 0.9))} / "
            f"{_pct(max(gaps) if gaps else float('nan'))} | "
            f"{' + '.join(sorted(kinds)) or '–'} ({len(gaps)}){note} |"
        )
    return out


def _git() -> str:
    try:
        return subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=HERE, check=False
        ).stdout.strip()
    except OSError:
        return "?"


def main(argv: list[str] | None = None) -> None:
    """Run the chosen suites and planners; write the raw results and the table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--suite", nargs="+", choices=SUITES, default=list(SUITES))
    ap.add_argument("--planner", nargs="+", choices=PLANNERS, default=list(PLANNERS))
    ap.add_argument("--time-limit", type=float, default=30.0, help="per exact / MILP call (s)")
    ap.add_argument("--k", type=int, nargs="*", help="only these cluster sizes")
    ap.add_argument("--raw", default=str(HERE / "results" / "planner-suites.json"))
    ap.add_argument("--out", default=str(HERE / "results" / "planner-suites.md"))
    ap.add_argument("--certify", action="store_true", help="store proven exact optima in the manifest")
    args = ap.parse_args(argv)

    man_path = INSTANCES / "manifest.json"
    man_doc = json.loads(man_path.read_text(encoding="utf-8"))
    manifest = {r["file"]: r for r in man_doc["instances"]}
    raw_path = Path(args.raw)
    raw: dict[str, Any] = {"runs": {}}
    if raw_path.is_file():
        raw = json.loads(raw_path.read_text(encoding="utf-8"))
    load0 = os.getloadavg()
    started = datetime.now(UTC)
    for row in man_doc["instances"]:
        if row["suite"] not in args.suite or (args.k and row["k"] not in args.k):
            continue
        inst = PlanningInstance.load(INSTANCES / row["file"])
        for planner in args.planner:
            r = _run(inst, planner, args.time_limit)
            r.update(
                planner=planner,
                file=row["file"],
                suite=row["suite"],
                k=row["k"],
                network=row["network"],
                time_limit_s=args.time_limit,
                date=datetime.now(UTC).isoformat(timespec="seconds"),
                load=os.getloadavg()[0],
            )
            raw["runs"][f"{planner}:{row['file']}"] = r
            print(
                f"{planner:8s} {row['file']:40s} {r['wall_s']:8.3f} s  obj {r['objective']:11.3f}  "
                f"bound {r['bound'] if r['bound'] is None else round(r['bound'], 3)}  {r['status']}",
                flush=True,
            )
            if (
                args.certify
                and planner == "exact"
                and r["status"] == "optimal"
                and row["suite"] == "medium"
                and r["bound"] is not None
                and r["bound"] - r["objective"] <= CERTIFY_GAP * max(abs(r["objective"]), 1e-9)
            ):
                row["optimum"] = r["objective"]
                row["optimum_bound"] = r["bound"]
                row["optimum_by"] = "exact (proven, gap <= 1e-4)"
        raw_path.parent.mkdir(parents=True, exist_ok=True)
        raw_path.write_text(json.dumps(raw, indent=0) + "\n", encoding="utf-8")
    if args.certify:
        man_path.write_text(json.dumps(man_doc, indent=1) + "\n", encoding="utf-8")
        manifest = {r["file"]: r for r in man_doc["instances"]}
    rows = list(raw["runs"].values())
    lines = [
        "# Planner suites (bench/instances): speed and gap to known optima",
        "",
        f"- last run: {started:%Y-%m-%d %H:%M} UTC; git {_git()} (+ working tree); "
        f"load average at start {load0[0]:.2f}, at end {os.getloadavg()[0]:.2f}",
        f"- machine: {os.cpu_count()} cores ({platform.processor() or platform.machine()}), "
        f"Python {sys.version.split()[0]}",
        f"- last command: `python bench/planner_suites.py {' '.join(argv or sys.argv[1:])}`",
        "- every row's raw results (date, load, time limit per run): "
        f"`{raw_path.relative_to(HERE.parent) if raw_path.is_relative_to(HERE.parent) else raw_path}`",
        "",
        *_table(rows, manifest),
        "",
    ]
    Path(args.out).write_text("\n".join(lines), encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
