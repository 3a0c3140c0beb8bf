"""The paper's MILP (eq. 2a–2j, Algorithm 1) on HiGHS.

:func:`solve_milp` builds the model of :mod:`fleetwatch.planner._milp_model` from
arrays, passes it to HiGHS in one ``passModel`` call, optionally warm-starts it with
the fast planner's routes, and reads the routes back by following ``x`` from each
``O'_k`` to ``D_k``. HiGHS's objective is never trusted: the routes are re-evaluated
by the independent validator and the solver's value is reported separately as
``objective_planned``.

Drones whose route is given (``fixed``: no slack, over budget, at the destination)
stay in the model with their arcs fixed, so the objective, the bound and the gap are
always the whole cluster's, and the planned drones see the fixed drones' scans under
the earliest-scan rule like any other drone's.

Statuses and fallbacks (``PlannerOptions.fallback``):

- ``paper`` (Algorithm 1): the MILP's routes only when HiGHS proves optimality (within
  ``mip_rel_gap``) and the routes are usable; otherwise every drone flies its
  shortest path (status ``fallback``, with ``fallback_reason``).
- ``incumbent``: the best usable solution found — the MILP's incumbent, or the warm
  start, or the shortest paths, whichever re-evaluates highest. Status ``optimal``
  when proven (and the re-evaluated objective lies within ``mip_rel_gap`` of the
  bound), ``feasible`` when not, ``fallback`` when the shortest paths won because
  nothing else was usable.

HiGHS errors, time-outs, infeasibility and broken solutions never raise.
See ``docs/planner.md`` for the model and every interpretation.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Mapping
from typing import Any

import highspy
import numpy as np
import numpy.typing as npt

from fleetwatch.planner._ellipse import classify, shortest_routes
from fleetwatch.planner._milp_model import MilpModel, build_model, warm_start_vector
from fleetwatch.planner.fast import solve_fast
from fleetwatch.planner.instance import PlanningInstance
from fleetwatch.planner.options import PlannerOptions
from fleetwatch.planner.result import PlanResult, RouteStatus
from fleetwatch.planner.validate import evaluate_routes, validate_routes

__all__ = ["build_model", "extract_routes", "solve_milp"]

IntArray = npt.NDArray[np.int64]

_DEFAULT_OPTIONS = PlannerOptions()

# HiGHS presolve rule that, with a MIP start, once made 1.16.0 report an objective its
# solution did not reach (docs/planner.md, "pitfalls").
_PRESOLVE_RULE_OFF_WITH_START = 32768
# Planned and re-evaluated rewards may differ by solver tolerances only.
_MISMATCH_REL = 1e-5
# Wall time kept back from HiGHS for reading its solution, re-validating the
# candidates and plan()'s own checks (docs/planner.md, "Time and work limits").
POST_RESERVE_S = 0.005
# How long past its own time limit the solve may run before it is abandoned (the
# larger of the two): HiGHS checks its limit only between steps (presolve, MIP setup,
# LP solves), some of which take longer than a tight limit. The relative part keeps
# the bound of a long solve that returns slightly late.
JOIN_GRACE_S = 0.01
JOIN_GRACE_REL = 0.02
# Below this remaining time HiGHS is not started at all.
MIN_HIGHS_S = 0.001
# Name of the worker threads running HiGHS (found again by name: no module state).
_THREAD_NAME = "fleetwatch-highs"


def _new_highs() -> Any:
    # The public wrapper prints a banner on construction; the core class does not.
    core = getattr(highspy, "_core", None)
    cls = getattr(core, "_Highs", None) or highspy.Highs
    h = cls()
    h.setOptionValue("output_flag", False)
    return h


def extract_routes(
    inst: PlanningInstance, model: MilpModel, values: npt.NDArray[np.float64]
) -> tuple[list[IntArray] | None, str]:
    """Follow ``x`` from every modelled drone's ``O'_k`` to ``D_k``.

    Returns
    -------
    tuple
        ``(routes, "")`` with one route per block of ``model.drones`` (in that order),
        or ``(None, why)`` when a drone's arcs do not form one simple path (broken
        path, a cycle, or arcs off the path).
    """
    net = inst.network
    routes = []
    for b in model.drones:
        k = b.drone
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


def _usable(inst: PlanningInstance, routes: list[IntArray] | None, planned: list[int]) -> bool:
    """Routes for every drone, valid (within budget) for every planned one."""
    if routes is None or len(routes) != len(inst.drones):
        return False
    checks = validate_routes(inst, routes)
    return all(checks[k].ok for k in planned)


def _warm_routes(
    inst: PlanningInstance,
    opts: PlannerOptions,
    fixed: Mapping[int, IntArray],
    planned: list[int],
    deadline: float,
) -> tuple[list[IntArray] | None, str]:
    """The fast planner's routes (with ``opts.fast_effort``) if it succeeds, else none."""
    try:
        res = solve_fast(inst, opts, fixed=fixed, deadline=deadline)
        routes = [np.asarray(r, dtype=np.int64) for r in res.routes]
        if _usable(inst, routes, planned):
            return routes, "fast"
    except Exception:  # a failing warm start must not stop the MILP
        pass
    return None, "failed"


def solve_milp(
    instance: PlanningInstance,
    options: PlannerOptions = _DEFAULT_OPTIONS,
    *,
    seed: int = 0,
    fixed: Mapping[int, IntArray] | None = None,
    started: float | None = None,
) -> PlanResult:
    """Solve the paper's MILP for one cluster on HiGHS.

    Parameters
    ----------
    instance
        The cluster.
    options
        ``timing``, ``time_limit_s``, ``mip_rel_gap``, ``threads``, ``node_limit``,
        ``fallback``, ``warm_start``, ``fast_effort`` (of the warm start) and the
        :class:`~fleetwatch.planner.options.MilpSettings` in ``options.milp``.
    seed
        HiGHS's ``random_seed``.
    fixed
        Drones (by index) whose route is given, as :func:`fleetwatch.planner.plan`
        passes them. ``None``: classify here (drones at their destination, with no
        slack, over budget or unreachable fly their shortest path).
    started
        ``time.perf_counter()`` value the time limit counts from (``plan()`` passes
        its own start, so the limit covers the whole call); default: now. The model
        build and the warm start are charged to the limit and HiGHS gets the rest.

    Returns
    -------
    PlanResult
        Valid routes for every drone; ``objective`` re-evaluated on the whole
        cluster, ``objective_planned`` as HiGHS reported it, ``best_bound`` HiGHS's
        dual bound (an upper bound on the cluster's optimum), ``gap``, model size,
        and ``extra`` with ``mip_nodes``, ``highs_status``, ``timing``, ``build_s``,
        ``solve_s``, ``warm_start`` and more.
    """
    t0 = time.perf_counter()
    opts = options
    deadline = (t0 if started is None else started) + opts.time_limit_s
    base = shortest_routes(instance)
    if fixed is None:
        labels = classify(instance, base)
        fixed = {k: base[k] for k, lab in enumerate(labels) if lab}
    fixed = {k: np.asarray(r, dtype=np.int64) for k, r in fixed.items()}
    base = [fixed.get(k, r) for k, r in enumerate(base)]
    planned = [k for k in range(len(instance.drones)) if k not in fixed]
    extra: dict[str, Any] = {"timing": opts.timing, "fallback_policy": opts.fallback}
    if not planned:
        return PlanResult(routes=base, status=RouteStatus.TRIVIAL, planner="milp", extra=extra)
    if fixed:
        extra["fixed_drones"] = sorted(fixed)

    extra["time_flow"] = opts.milp.time_flow
    extra["highs_options"] = list(opts.milp.highs_options)
    model = build_model(instance, opts.timing, opts.milp, fixed=fixed)
    extra["build_s"] = time.perf_counter() - t0
    extra["dropped_segments"] = model.dropped_segments
    extra["modelled_segments"] = int(model.segs.shape[0])
    extra["timed_segments"] = int(model.timed.sum())

    warm: list[IntArray] | None = None
    if opts.warm_start:
        tw = time.perf_counter()
        warm, extra["warm_start"] = _warm_routes(instance, opts, fixed, planned, deadline - POST_RESERVE_S)
        extra["warm_start_s"] = time.perf_counter() - tw
        if warm is None:
            warm, extra["warm_start"] = base, "shortest"
    else:
        extra["warm_start"] = "none"

    # HiGHS gets what the build, the warm start and passing the model left of the limit.
    status_h, values, info = _run_highs(model, instance, opts, seed, warm, extra, deadline - POST_RESERVE_S)
    extra["solve_s"] = info.get("solve_s", 0.0)
    bound = info.get("bound")

    def finish(routes: list[IntArray], status: str, reason: str | None = None) -> PlanResult:
        res = PlanResult(
            routes=routes,
            status=status,
            planner="milp",
            objective=evaluate_routes(instance, routes),
            objective_planned=info.get("objective"),
            best_bound=None if bound is None else float(bound),
            n_vars=model.n_cols,
            n_cons=model.n_rows,
            fallback_reason=reason,
            extra=extra,
        )
        res.settle_gap(opts.mip_rel_gap, relaxed_model=opts.timing == "paper")
        return res

    routes_m: list[IntArray] | None = None
    why = ""
    if values is not None:
        read, why = extract_routes(instance, model, values)
        if read is not None:
            routes_m = list(base)
            for b, r in zip(model.drones, read, strict=True):
                if not b.fixed:
                    routes_m[b.drone] = r
            if not _usable(instance, routes_m, planned):
                routes_m, why = None, "the solution's routes fail validation"
    proven = status_h == "Optimal"
    if routes_m is not None:
        real = evaluate_routes(instance, routes_m)
        planned_obj = info.get("objective")
        extra["objective_model_routes"] = real
        # Exact timing: planned must equal real. A proven optimum that its own routes
        # do not reach is a solver error (see the pitfalls): do not call it proven.
        if (
            opts.timing == "exact"
            and planned_obj is not None
            and real < planned_obj - _MISMATCH_REL * max(1.0, abs(planned_obj))
        ):
            extra["objective_mismatch"] = planned_obj - real
            proven = False
    elif values is not None:
        extra["unusable_solution"] = why

    if opts.fallback == "paper":
        if proven and routes_m is not None:
            return finish(routes_m, RouteStatus.OPTIMAL)
        return finish(base, RouteStatus.FALLBACK, _reason(status_h, routes_m, why, info))

    # incumbent: best of the MILP's routes, the warm start and the shortest paths.
    cands: list[tuple[float, int, list[IntArray], str]] = []
    if routes_m is not None:
        cands.append((evaluate_routes(instance, routes_m), 2, routes_m, "milp"))
    if warm is not None and warm is not base and _usable(instance, warm, planned):
        cands.append((evaluate_routes(instance, warm), 1, warm, "warm_start"))
    cands.append((evaluate_routes(instance, base), 0, base, "shortest"))
    best = max(cands, key=lambda c: (c[0], c[1]))
    extra["chosen"] = best[3]
    if routes_m is None:
        extra["milp_problem"] = _reason(status_h, routes_m, why, info)
        if best[3] == "shortest":
            return finish(base, RouteStatus.FALLBACK, extra["milp_problem"])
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
    if status_h.startswith(("Not run", "Abandoned")):
        return f"not proven optimal (HiGHS {status_h[0].lower()}{status_h[1:]})"
    if status_h in ("Time limit reached", "Iteration limit reached", "Solution limit reached"):
        return f"not proven optimal ({status_h.lower()})"
    if status_h.startswith("Unknown") or "node" in status_h.lower():
        return f"not proven optimal (HiGHS: {status_h})"
    return f"HiGHS status: {status_h}"


def _run_highs(
    model: MilpModel,
    inst: PlanningInstance,
    opts: PlannerOptions,
    seed: int,
    warm: list[IntArray] | None,
    extra: dict[str, Any],
    deadline: float,
) -> tuple[str, npt.NDArray[np.float64] | None, dict[str, Any]]:
    """Pass the model to HiGHS and solve it by ``deadline`` (``perf_counter``); never raises.

    HiGHS gets the time left after passing the model as its ``time_limit``. ``run``
    executes in a worker thread (it releases the GIL). If it has not returned
    :data:`JOIN_GRACE_S` (or :data:`JOIN_GRACE_REL` of the limit, the larger) after
    the deadline — HiGHS checks its limit only between steps (presolve, MIP setup,
    LP solves), and some take longer than a tight limit — it is told to stop at its
    next check and abandoned: its result is discarded and the status is
    ``Abandoned at the time limit``.
    """
    info: dict[str, Any] = {}
    try:
        h = _new_highs()
        for name, value in (
            ("mip_rel_gap", float(opts.mip_rel_gap)),
            ("threads", int(opts.threads)),
            ("random_seed", int(seed)),
        ):
            h.setOptionValue(name, value)
        if opts.node_limit:
            h.setOptionValue("mip_max_nodes", int(opts.node_limit))
        for extra_name, extra_value in opts.milp.highs_items():
            if h.setOptionValue(extra_name, extra_value) == highspy.HighsStatus.kError:
                info["error"] = f"HiGHS rejected option {extra_name} = {extra_value!r}"
                return "Error", None, info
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
        # An earlier call's abandoned solve would compete for the CPU until its next
        # check: wait for it within this call's budget, and start none beside it.
        for old in threading.enumerate():
            if old.name == _THREAD_NAME and old.is_alive():
                old.join(timeout=max(0.0, deadline - time.perf_counter()))
        limit = deadline - time.perf_counter()
        extra["highs_time_limit_s"] = max(limit, 0.0)
        if any(t.name == _THREAD_NAME and t.is_alive() for t in threading.enumerate()):
            extra["highs_time_limit_s"] = 0.0
            extra["highs_status"] = "Not run: an abandoned solve is still running"
            extra["mip_nodes"], extra["mip_gap"] = 0, None
            return extra["highs_status"], None, info
        if limit < MIN_HIGHS_S:
            extra["highs_status"] = "Not run: no time left"
            extra["mip_nodes"], extra["mip_gap"] = 0, None
            return extra["highs_status"], None, info
        h.setOptionValue("time_limit", float(limit))
        done = _run_in_thread(h, limit + max(JOIN_GRACE_S, JOIN_GRACE_REL * limit), info)
        if not done:
            extra["highs_status"] = "Abandoned at the time limit"
            extra["mip_nodes"] = extra["mip_gap"] = None  # unknown: HiGHS is still running
            return extra["highs_status"], None, info
        if "error" in info:
            extra["highs_status"] = "Error"
            return "Error", None, info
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


def _run_in_thread(h: Any, wait_s: float, info: dict[str, Any]) -> bool:
    """Run ``h`` in a worker thread for at most ``wait_s``; ``False`` if abandoned.

    An abandoned solve is interrupted at HiGHS's next check (the MIP interrupt
    callback) and otherwise left to end by itself; nothing reads its result.
    """
    stop = threading.Event()

    def interrupt(_type: Any, _msg: str, _out: Any, data_in: Any, _user: Any) -> None:
        if stop.is_set() and data_in is not None:
            data_in.user_interrupt = True

    def work() -> None:
        try:
            h.run()
        except Exception as exc:  # reported by the caller
            info["error"] = f"{exc.__class__.__name__}: {exc}"
        finally:
            # HiGHS keeps a task scheduler per thread; free this thread's.
            reset = getattr(type(h), "resetThreadScheduler", None)
            if reset is not None:
                reset(False)

    h.setCallback(interrupt, None)
    h.startCallback(highspy.cb.HighsCallbackType.kCallbackMipInterrupt)
    ts = time.perf_counter()
    worker = threading.Thread(target=work, name=_THREAD_NAME, daemon=False)
    worker.start()
    worker.join(timeout=wait_s)
    info["solve_s"] = time.perf_counter() - ts
    if worker.is_alive():
        stop.set()
        return False
    return True
