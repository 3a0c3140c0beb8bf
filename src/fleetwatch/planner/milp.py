"""The paper's MILP (eq. 2a–2j, Algorithm 1) on HiGHS.

:func:`solve_milp` builds the model of :mod:`fleetwatch.planner._milp_model` from
arrays, passes it to HiGHS in one ``passModel`` call, optionally warm-starts it with
the fast planner's routes, and reads the routes back by following ``x`` from each
``O'_k`` to ``D_k``. HiGHS's objective is never trusted: the routes are re-evaluated
by the independent validator and the solver's value is reported separately as
``objective_planned``.

Statuses and fallbacks (``PlannerOptions.fallback``):

- ``paper`` (Algorithm 1): the MILP's routes only when HiGHS proves optimality (within
  ``mip_rel_gap``) and the routes are usable; otherwise every drone flies its
  shortest path (status ``fallback``, with ``fallback_reason``).
- ``incumbent``: the best usable solution found — the MILP's incumbent, or the warm
  start, or the shortest paths, whichever re-evaluates highest. Status ``optimal``
  when proven, ``feasible`` when not, ``fallback`` when the shortest paths won
  because nothing else was usable.

HiGHS errors, time-outs, infeasibility and broken solutions never raise.
See ``docs/planner.md`` for the model and every interpretation.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import highspy
import numpy as np
import numpy.typing as npt

from fleetwatch.planner._milp_model import MilpModel, build_model, warm_start_vector
from fleetwatch.planner.instance import PlanningInstance
from fleetwatch.planner.result import PlannerOptions, PlanResult, RouteStatus
from fleetwatch.planner.validate import evaluate_routes, validate_routes

__all__ = ["HIGHS_EXTRA_OPTIONS", "TIME_FLOW_DEFAULT", "build_model", "extract_routes", "solve_milp"]

IntArray = npt.NDArray[np.int64]

# HiGHS presolve rule that, with a MIP start, once made 1.16.0 report an objective its
# solution did not reach (docs/planner.md, "pitfalls").
_PRESOLVE_RULE_OFF_WITH_START = 32768
TIME_FLOW_DEFAULT = False
"""Whether :func:`solve_milp` adds the arc-time flow extension (docs/planner.md)."""
HIGHS_EXTRA_OPTIONS: dict[str, bool | int | float | str] = {}
"""Extra HiGHS options set on every solve (benchmark ablations, ``bench/planner.py
--highs-option``); empty by default: no option change measured faster
(``bench/results/planner.md``, run 4)."""
# Planned and re-evaluated rewards may differ by solver tolerances only.
_MISMATCH_REL = 1e-5


def _new_highs() -> Any:
    # The public wrapper prints a banner on construction; the core class does not.
    core = getattr(highspy, "_core", None)
    cls = getattr(core, "_Highs", None) or highspy.Highs
    h = cls()
    h.setOptionValue("output_flag", False)
    return h


def _shortest(inst: PlanningInstance) -> list[IntArray]:
    sp = inst.network.shortest_paths
    out = []
    for d in inst.drones:
        if d.origin == d.destination or not np.isfinite(sp.dist_m(d.origin, d.destination)):
            out.append(np.array([d.origin], dtype=np.int64))
        else:
            out.append(sp.path(d.origin, d.destination))
    return out


def extract_routes(
    inst: PlanningInstance, model: MilpModel, values: npt.NDArray[np.float64]
) -> tuple[list[IntArray] | None, str]:
    """Follow ``x`` from every ``O'_k`` to ``D_k``.

    Returns
    -------
    tuple
        ``(routes, "")`` or ``(None, why)`` when a drone's arcs do not form one simple
        path (broken path, a cycle, or arcs off the path).
    """
    net = inst.network
    routes = []
    for k, b in enumerate(model.drones):
        xv = values[b.x_col : b.x_col + b.arcs.shape[0]]
        chosen = b.arcs[xv > 0.5]
        nxt = np.full(net.n_nodes, -1, dtype=np.int64)
        tails = net.arc_tail[chosen]
        if np.unique(tails).shape[0] != tails.shape[0]:
            return None, f"drone {k}: two arcs leave one node"
        nxt[tails] = net.arc_head[chosen]
        path = [b.origin]
        seen = {b.origin}
        while path[-1] != b.destination:
            j = int(nxt[path[-1]])
            if j < 0:
                return None, f"drone {k}: path breaks off at node {path[-1]}"
            if j in seen:
                return None, f"drone {k}: the arcs form a cycle at node {j}"
            path.append(j)
            seen.add(j)
        if len(path) - 1 != chosen.shape[0]:
            return None, f"drone {k}: {chosen.shape[0] - len(path) + 1} arc(s) off the path (a cycle)"
        routes.append(np.array(path, dtype=np.int64))
    return routes, ""


def _usable(inst: PlanningInstance, routes: list[IntArray] | None) -> bool:
    if routes is None:
        return False
    return all(c.ok for c in validate_routes(inst, routes))


def _warm_routes(sub: PlanningInstance, opts: PlannerOptions) -> tuple[list[IntArray], str]:
    """The fast planner's routes if it exists and succeeds, else the shortest paths."""
    try:
        from fleetwatch.planner.fast import solve_fast
    except ImportError:
        return _shortest(sub), "shortest"
    try:
        res = solve_fast(sub, replace(opts, planner="fast"))
        routes = [np.asarray(r, dtype=np.int64) for r in res.routes]
        if len(routes) == len(sub.drones) and _usable(sub, routes):
            return routes, "fast"
    except Exception:  # a failing warm start must not stop the MILP
        pass
    return _shortest(sub), "shortest"


def solve_milp(sub: PlanningInstance, opts: PlannerOptions, *, time_flow: bool | None = None) -> PlanResult:
    """Solve the paper's MILP for one cluster on HiGHS.

    Parameters
    ----------
    sub
        The instance; normally the sub-instance :func:`fleetwatch.planner.plan`
        passes (drones that need a detour decision). Drones at their destination or
        whose shortest path exceeds the budget are routed on their shortest path and
        left out of the model.
    opts
        ``timing``, ``time_limit_s``, ``mip_rel_gap``, ``threads``, ``node_limit``,
        ``fallback``, ``warm_start``, ``seed``.
    time_flow
        Add the arc-time flow extension (:data:`TIME_FLOW_DEFAULT` if ``None``); a
        switch for the benchmark, the model's optimum is the same either way.

    Returns
    -------
    PlanResult
        Valid routes in ``sub``'s drone order; ``objective`` re-evaluated on ``sub``,
        ``objective_planned`` as HiGHS reported it, ``best_bound`` HiGHS's dual bound
        (an upper bound on the optimum of ``sub``), model size, and ``extra`` with
        ``mip_nodes``, ``highs_status``, ``timing``, ``build_s``, ``solve_s``,
        ``warm_start`` and more.
    """
    t0 = time.perf_counter()
    base = _shortest(sub)
    sp = sub.network.shortest_paths
    modelled = [
        k
        for k, d in enumerate(sub.drones)
        if d.origin != d.destination
        and np.isfinite(sp.dist_m(d.origin, d.destination))
        and sp.dist_m(d.origin, d.destination) / sub.speed_mps <= d.budget_s + 1e-6
    ]
    extra: dict[str, Any] = {"timing": opts.timing, "fallback_policy": opts.fallback}
    if not modelled:
        return PlanResult(routes=base, status=RouteStatus.TRIVIAL, planner="milp", extra=extra)
    inst = sub
    if len(modelled) < len(sub.drones):
        inst = _fold_fixed(sub, modelled, base)
        extra["fixed_drones"] = [k for k in range(len(sub.drones)) if k not in modelled]

    tf = TIME_FLOW_DEFAULT if time_flow is None else time_flow
    extra["time_flow"] = tf
    model = build_model(inst, opts.timing, time_flow=tf)
    extra["build_s"] = time.perf_counter() - t0
    extra["dropped_segments"] = model.dropped_segments
    extra["modelled_segments"] = int(model.segs.shape[0])
    extra["timed_segments"] = int(model.timed.sum())

    warm: list[IntArray] | None = None
    if opts.warm_start:
        warm, extra["warm_start"] = _warm_routes(inst, opts)
    else:
        extra["warm_start"] = "none"

    status_h, values, info = _run_highs(model, inst, opts, warm, extra)
    extra["solve_s"] = info.get("solve_s", 0.0)

    def finish(routes_m: list[IntArray], status: str, reason: str | None = None) -> PlanResult:
        routes = list(base)
        for j, k in enumerate(modelled):
            routes[k] = routes_m[j]
        return PlanResult(
            routes=routes,
            status=status,
            planner="milp",
            objective=evaluate_routes(sub, routes),
            objective_planned=info.get("objective"),
            best_bound=_bound(info, sub, routes, modelled),
            n_vars=model.n_cols,
            n_cons=model.n_rows,
            fallback_reason=reason,
            extra=extra,
        )

    base_m = [base[k] for k in modelled]
    routes_m: list[IntArray] | None = None
    why = ""
    if values is not None:
        routes_m, why = extract_routes(inst, model, values)
        if routes_m is not None and not _usable(inst, routes_m):
            routes_m, why = None, "the solution's routes fail validation"
    proven = status_h == "Optimal"
    if routes_m is not None:
        real = evaluate_routes(inst, routes_m)
        planned = info.get("objective")
        extra["objective_model_routes"] = real
        # Exact timing: planned must equal real. A proven optimum that its own routes
        # do not reach is a solver error (see the pitfalls): do not call it proven.
        if (
            opts.timing == "exact"
            and planned is not None
            and real < planned - _MISMATCH_REL * max(1.0, abs(planned))
        ):
            extra["objective_mismatch"] = planned - real
            proven = False
    elif values is not None:
        extra["unusable_solution"] = why

    if opts.fallback == "paper":
        if proven and routes_m is not None:
            return finish(routes_m, RouteStatus.OPTIMAL)
        reason = _reason(status_h, routes_m, why, info)
        return finish(base_m, RouteStatus.FALLBACK, reason)

    # incumbent: best of the MILP's routes, the warm start and the shortest paths.
    cands: list[tuple[float, int, list[IntArray], str]] = []
    if routes_m is not None:
        cands.append((evaluate_routes(inst, routes_m), 2, routes_m, "milp"))
    if warm is not None and _usable(inst, warm):
        cands.append((evaluate_routes(inst, warm), 1, warm, "warm_start"))
    cands.append((evaluate_routes(inst, base_m), 0, base_m, "shortest"))
    best = max(cands, key=lambda c: (c[0], c[1]))
    extra["chosen"] = best[3]
    if routes_m is None:
        extra["milp_problem"] = _reason(status_h, routes_m, why, info)
        if best[3] == "shortest":
            return finish(base_m, RouteStatus.FALLBACK, extra["milp_problem"])
    if proven and routes_m is not None:
        # Proven within the gap; a warm start can only beat the MILP's routes by less
        # than the gap (exact timing) or through the paper timing's overstatement.
        return finish(best[2], RouteStatus.OPTIMAL)
    return finish(best[2], RouteStatus.FEASIBLE)


def _reason(status_h: str, routes: list[IntArray] | None, why: str, info: dict[str, Any]) -> str:
    if status_h == "Optimal" and routes is not None:
        return "HiGHS reported optimal but its routes do not reach the reported objective"
    if routes is None and why:
        return f"HiGHS ({status_h}) returned an unusable solution: {why}"
    if status_h == "Optimal":
        return "HiGHS reported optimal without a usable solution"
    if info.get("error"):
        return f"HiGHS failed: {info['error']}"
    if status_h in ("Time limit reached", "Iteration limit reached", "Solution limit reached"):
        return f"not proven optimal ({status_h.lower()})"
    if status_h.startswith("Unknown") or "node" in status_h.lower():
        return f"not proven optimal (HiGHS: {status_h})"
    return f"HiGHS status: {status_h}"


def _bound(
    info: dict[str, Any], sub: PlanningInstance, routes: list[IntArray], modelled: list[int]
) -> float | None:
    b = info.get("bound")
    if b is None or not np.isfinite(b):
        return None
    if len(modelled) < len(sub.drones):
        # Fixed drones' own reward lies outside the model; add it so the bound covers sub.
        fixed = [k for k in range(len(sub.drones)) if k not in modelled]
        b += evaluate_routes(replace(sub, drones=[sub.drones[k] for k in fixed]), [routes[k] for k in fixed])
    return float(b)


def _fold_fixed(sub: PlanningInstance, modelled: list[int], base: list[IntArray]) -> PlanningInstance:
    """Sub-instance of the modelled drones; fixed drones' scans become future beliefs."""
    net = sub.network
    belief = sub.last_visit.copy()
    for k, d in enumerate(sub.drones):
        if k in modelled or base[k].shape[0] < 2:
            continue
        arcs = net.arcs_between(base[k][:-1], base[k][1:])
        t = sub.t_now_s + d.offset_s + np.cumsum(net.arc_length_m[arcs]) / sub.speed_mps
        np.maximum.at(belief, arcs // 2, t)
    return replace(sub, drones=[sub.drones[k] for k in modelled], last_visit=belief)


def _run_highs(
    model: MilpModel,
    inst: PlanningInstance,
    opts: PlannerOptions,
    warm: list[IntArray] | None,
    extra: dict[str, Any],
) -> tuple[str, npt.NDArray[np.float64] | None, dict[str, Any]]:
    """Pass the model to HiGHS and solve; never raises."""
    info: dict[str, Any] = {}
    try:
        h = _new_highs()
        lp = highspy.HighsLp()
        lp.num_col_ = model.n_cols
        lp.num_row_ = model.n_rows
        lp.sense_ = highspy.ObjSense.kMaximize
        lp.col_cost_ = model.cost
        lp.col_lower_ = model.col_lb
        lp.col_upper_ = model.col_ub
        lp.row_lower_ = model.row_lb
        lp.row_upper_ = model.row_ub
        m = model.matrix
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.num_col_ = model.n_cols
        lp.a_matrix_.num_row_ = model.n_rows
        lp.a_matrix_.start_ = m.indptr.astype(np.int32)
        lp.a_matrix_.index_ = m.indices.astype(np.int32)
        lp.a_matrix_.value_ = m.data.astype(np.float64)
        for name, value in (
            ("time_limit", float(opts.time_limit_s)),
            ("mip_rel_gap", float(opts.mip_rel_gap)),
            ("threads", int(opts.threads)),
            ("random_seed", int(opts.seed)),
        ):
            h.setOptionValue(name, value)
        if opts.node_limit is not None:
            h.setOptionValue("mip_max_nodes", int(opts.node_limit))
        for extra_name, extra_value in HIGHS_EXTRA_OPTIONS.items():
            if h.setOptionValue(extra_name, extra_value) == highspy.HighsStatus.kError:
                info["error"] = f"HiGHS rejected option {extra_name} = {extra_value!r}"
                return "Error", None, info
        st = h.passModel(lp)
        if st == highspy.HighsStatus.kError:
            info["error"] = "passModel rejected the model"
            return "Error", None, info
        int_cols = np.flatnonzero(model.integer).astype(np.int32)
        h.changeColsIntegrality(int_cols.shape[0], int_cols, np.ones(int_cols.shape[0], dtype=np.uint8))
        if warm is not None:
            vec = warm_start_vector(inst, model, warm)
            if vec is not None:
                h.setOptionValue("presolve_rule_off", _PRESOLVE_RULE_OFF_WITH_START)
                sol = highspy.HighsSolution()
                sol.col_value = vec.tolist()
                sol.value_valid = True
                ok = h.setSolution(sol)
                extra["warm_start_accepted"] = ok != highspy.HighsStatus.kError
                extra["warm_start_objective"] = float(model.cost @ vec)
            else:
                extra["warm_start_accepted"] = False
        ts = time.perf_counter()
        h.run()
        info["solve_s"] = time.perf_counter() - ts
        status = h.modelStatusToString(h.getModelStatus())
        hinfo = h.getInfo()
        extra["highs_status"] = status
        extra["mip_nodes"] = int(hinfo.mip_node_count)
        extra["mip_gap"] = float(hinfo.mip_gap)
        values = None
        if hinfo.primal_solution_status == highspy.SolutionStatus.kSolutionStatusFeasible:
            values = np.asarray(h.getSolution().col_value, dtype=np.float64)
            info["objective"] = float(hinfo.objective_function_value)
        bound = float(hinfo.mip_dual_bound)
        if np.isfinite(bound) and abs(bound) < 1e30:
            info["bound"] = bound
        return status, values, info
    except Exception as exc:  # HiGHS failures become a fallback
        info["error"] = f"{exc.__class__.__name__}: {exc}"
        extra["highs_status"] = "Error"
        return "Error", None, info
