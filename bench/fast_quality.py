"""Quality and speed of the fast planner on benchmark suites with known optima.

Run from the repository root::

    python bench/fast_quality.py --instances bench/instances
    python bench/fast_quality.py --instances DIR --suite tiny medium --set width=512
    python bench/fast_quality.py --instances DIR --suite large --raw DIR/../results/planner-suites.json

``--instances`` is a folder with a ``manifest.json`` (format
``fleetwatch-planner-suites``) listing instance files with their ``suite``, ``k``,
``network`` and, where known, ``optimum`` (tiny: enumerated; medium: certified by an
exact solve). For instances without an optimum (large), ``--raw`` names a results file
of ``bench/planner_suites.py`` whose runs give the best bound and the best objective
any planner reached; the gap is then reported to both.

Every call is a whole :func:`fleetwatch.planner.plan` call (or, with ``--set``, the same
steps with the overridden :class:`~fleetwatch.planner.FastSettings`); its routes are
validated and re-scored independently, and a mismatch between the planner's objective
and the re-score is an error. Wall time (``time.perf_counter``) and CPU time
(``time.process_time``) are taken once around each call; ``--repeat`` calls per
instance, the smallest wall and the smallest CPU time kept (the machine is shared).
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import platform
import statistics
import time
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from fleetwatch.planner import FastSettings, PlannerOptions, PlanResult, plan, shortest_routes
from fleetwatch.planner._ellipse import classify
from fleetwatch.planner.fast import solve_fast
from fleetwatch.planner.instance import PlanningInstance
from fleetwatch.planner.validate import evaluate_routes, validate_routes

__all__ = ["main"]


def _plan_fast(inst: PlanningInstance, opts: PlannerOptions, settings: FastSettings | None) -> PlanResult:
    """``plan(inst, opts)``, or the same steps with the overridden tuning."""
    if settings is None:
        return plan(inst, opts)
    base = shortest_routes(inst)
    fixed = {k: base[k] for k, lab in enumerate(classify(inst, base)) if lab}
    if len(fixed) == len(base):
        return plan(inst, opts)
    return solve_fast(inst, opts, settings, fixed=fixed)


def _references(raw: Path | None) -> dict[str, tuple[float | None, float | None]]:
    """Per instance file: (best bound, best objective) over the runs of a raw file."""
    out: dict[str, tuple[float | None, float | None]] = {}
    if raw is None:
        return out
    runs = json.loads(raw.read_text(encoding="utf-8"))["runs"]
    for r in runs.values():
        if not r.get("valid", False):
            continue
        bound, obj = out.get(r["file"], (None, None))
        if r.get("bound") is not None:
            bound = r["bound"] if bound is None else min(bound, r["bound"])
        obj = r["objective"] if obj is None else max(obj, r["objective"])
        out[r["file"]] = (bound, obj)
    return out


def _q(a: list[float], q: float) -> float:
    return float(np.quantile(np.asarray(a), q)) if a else float("nan")


def main(argv: list[str] | None = None) -> int:
    """Run the suites and print a markdown table (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instances", type=Path, required=True, help="folder with manifest.json")
    ap.add_argument("--suite", nargs="+", default=["tiny", "medium", "large"])
    ap.add_argument("--raw", type=Path, default=None, help="planner_suites.py results (bounds)")
    ap.add_argument("--repeat", type=int, default=3, help="timed calls per instance (min kept)")
    ap.add_argument("--effort", default="default", help="PlannerOptions.fast_effort")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--detail", action="store_true", help="print one line per instance")
    args = ap.parse_args(argv)

    opts = PlannerOptions(planner="fast", fast_effort=args.effort)
    overrides = {}
    for item in args.set:
        name, _, value = item.partition("=")
        overrides[name] = ast.literal_eval(value)
    settings = replace(opts.fast_settings, **overrides) if overrides else None
    manifest = json.loads((args.instances / "manifest.json").read_text(encoding="utf-8"))
    refs = _references(args.raw)
    load0 = os.getloadavg()[0]
    print(f"# fast planner on the suites — {datetime.now(UTC):%Y-%m-%d %H:%M} UTC")
    print(f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, ")
    print(f"effort {args.effort}, overrides {overrides or 'none'}, repeat {args.repeat}, load {load0:.2f}\n")
    rows: dict[tuple[str, int], list[dict[str, Any]]] = {}
    for row in manifest["instances"]:
        if row["suite"] not in args.suite:
            continue
        inst = PlanningInstance.load(args.instances / row["file"])
        best: dict[str, Any] | None = None
        for _ in range(args.repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            res = _plan_fast(inst, opts, settings)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            if best is None:
                best = {"wall": wall, "cpu": cpu, "res": res}
            best["wall"], best["cpu"] = min(best["wall"], wall), min(best["cpu"], cpu)
        assert best is not None
        res = best["res"]
        routes = [np.asarray(r, dtype=np.int64) for r in res.routes]
        if not all(c.ok for c in validate_routes(inst, routes, check_budget=False)):
            raise SystemExit(f"{row['file']}: invalid routes")
        obj = evaluate_routes(inst, routes)
        if abs(obj - res.objective) > 1e-6 * max(1.0, abs(obj)):
            raise SystemExit(f"{row['file']}: objective {res.objective} != re-score {obj}")
        bound, best_obj = refs.get(row["file"], (None, None))
        opt = row.get("optimum")
        rec = {
            "file": row["file"],
            "wall": best["wall"],
            "cpu": best["cpu"],
            "obj": obj,
            "gap": None if opt is None else 1 - obj / opt,
            "gap_bound": None if bound is None else 1 - obj / bound,
            "gap_best": None if best_obj is None else 1 - obj / max(best_obj, obj),
        }
        if args.detail:
            g = "–" if rec["gap"] is None else f"{100 * rec['gap']:.2f} %"
            gb = "–" if rec["gap_bound"] is None else f"{100 * rec['gap_bound']:.2f} %"
            print(f"{row['file']}: {1000 * rec['wall']:.1f} ms, gap {g}, to bound {gb}")
        rows.setdefault((row["suite"], int(row["k"])), []).append(rec)
    print(
        "\n| suite | K | n | wall median / p90 (ms) | CPU median (ms) | at optimum "
        "| gap median / p90 / max | gap to best bound median / max | gap to best known median / max |"
    )
    print("|---|---|---|---|---|---|---|---|---|")

    def pct(v: float) -> str:
        return f"{100 * v:.2f} %"

    for (suite, k), rs in sorted(rows.items(), key=lambda x: (args.suite.index(x[0][0]), x[0][1])):
        walls = [1000 * r["wall"] for r in rs]
        cpus = [1000 * r["cpu"] for r in rs]
        gaps = [r["gap"] for r in rs if r["gap"] is not None]
        gbs = [r["gap_bound"] for r in rs if r["gap_bound"] is not None]
        gbest = [r["gap_best"] for r in rs if r["gap_best"] is not None]
        at = f"{sum(g <= 1e-6 for g in gaps)}/{len(gaps)}" if gaps else "–"
        gtxt = f"{pct(_q(gaps, 0.5))} / {pct(_q(gaps, 0.9))} / {pct(max(gaps))}" if gaps else "–"
        btxt = f"{pct(_q(gbs, 0.5))} / {pct(max(gbs))}" if gbs else "–"
        kbtxt = f"{pct(_q(gbest, 0.5))} / {pct(max(gbest))}" if gbest else "–"
        print(
            f"| {suite} | {k} | {len(rs)} | {statistics.median(walls):.1f} / {_q(walls, 0.9):.1f} "
            f"| {statistics.median(cpus):.1f} | {at} | {gtxt} | {btxt} | {kbtxt} |"
        )
    for suite in args.suite:
        gaps = [r["gap"] for (s, _), rs in rows.items() if s == suite for r in rs if r["gap"] is not None]
        if gaps:
            print(
                f"\n{suite}, all K: at optimum {sum(g <= 1e-6 for g in gaps)}/{len(gaps)}, gap median "
                f"{pct(_q(gaps, 0.5))}, p90 {pct(_q(gaps, 0.9))}, max {pct(max(gaps))}"
            )
    print(f"\nload average at end {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
