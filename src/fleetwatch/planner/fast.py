"""The fast cooperative detour planner: beam search, local search and coordinate ascent.

:func:`solve_fast` returns good routes for one cluster in milliseconds, where the exact
MILP (:mod:`fleetwatch.planner.milp`) takes seconds to minutes. It is a heuristic: no
optimality bound, but every route it returns is a valid simple path within its budget,
its reported objective is the independent evaluator's
(:func:`fleetwatch.planner.validate.evaluate_routes`), and it is never below the
shortest paths' reward (it compares and keeps the better).

Algorithm (details and measurements in ``docs/fast-planner.md``):

1. **Per-drone preparation.** Ellipse pruning: keep node ``v`` only if
   ``d(O', v) + d(v, D) ≤ B·speed``; keep arc ``i → j`` only if
   ``d(O', i) + ω_ij + d(j, D) ≤ B·speed``, it does not enter ``O'`` and does not leave
   ``D``. The kept arcs become a padded adjacency table (local node × out-arc).
2. **Single-drone subproblem** (time-dependent orienteering over simple paths). Every
   segment's value to drone ``k`` is its *marginal* value given the scans the other
   drones of the cluster plan (earliest scan counts): ``R(min(t, t_o)) − R(t_o)``
   (``t_o = ∞`` and ``R(∞) := 0`` where no other drone scans it) — exactly the change
   of the joint objective, so improving a drone's own value improves the cluster's.
   A beam search grows partial simple paths from ``O'`` one arc per layer, keeping
   only extensions that can still reach ``D`` in budget (``t + τ + d(j, D)/v ≤ B``),
   ranked by collected value minus an opportunity cost ``ρ · t`` of the time used,
   with at most ``cap`` partial paths per end node (diversity) and ``width`` in all.
   Paths reaching ``D`` are completions; the best are kept.
3. **Local search** on the best route: *segment re-routing* replaces every sub-path
   ``route[i] → … → route[j]`` (up to a few arcs) by the best alternative found by a
   small beam between the same two nodes that avoids the rest of the route and fits
   the time the route has left; the whole route is re-scored exactly after each move
   (later scans shift when a sub-path's duration changes).
4. **Coordinate ascent** over the drones: plan drones one by one, each against the
   scans the already planned ones make; then re-plan each drone against all others
   until a round gives no gain. A re-plan is accepted only if the cluster's
   evaluated reward strictly grows, so the loop terminates.
5. **Safety net.** The result is compared with the shortest paths (evaluated the
   same way) and the better is returned.

Deterministic: no random draw; ties are broken by stable sorts, so the same instance
gives the same routes (``opts.seed`` is accepted for interface symmetry and unused).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from fleetwatch.planner.instance import PlanningInstance
from fleetwatch.planner.result import PlannerOptions, PlanResult, RouteStatus
from fleetwatch.planner.validate import evaluate_routes, validate_routes

__all__ = ["FastSettings", "solve_fast"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]

# Feasibility slack on budgets (s): far below the validator's 1e-6 s tolerance, and
# needed because sums of arc times are computed in a different order here.
_EPS = 1e-9


@dataclass(frozen=True)
class FastSettings:
    """Tuning of the fast planner (the defaults are the benchmarked ones).

    Attributes
    ----------
    width
        Beam width: partial paths kept per layer.
    cap
        Partial paths kept per end node and layer.
    rho_factors
        One beam pass per factor; the opportunity cost of time is the factor times
        the value density (value per second) of the drone's best route so far.
    ls_max_arcs
        Longest sub-path (in arcs) the segment re-routing replaces.
    ls_width, ls_cap
        Beam width and per-node cap of the re-routing beam.
    max_rounds
        Coordinate-ascent rounds over the drones after the first sequential pass.
    """

    width: int = 64
    cap: int = 3
    rho_factors: tuple[float, ...] = (1.0,)
    ls_max_arcs: int = 4
    ls_width: int = 32
    ls_cap: int = 2
    max_rounds: int = 3


DEFAULT_SETTINGS = FastSettings()


@dataclass
class _Drone:
    """One drone's pruned graph (local node ids; sentinel node ``n_loc``)."""

    nodes: IntArray  # local -> global node
    o: int  # local origin
    d: int  # local destination
    budget: float  # s
    t0: float  # absolute time at the origin
    to_d: FloatArray  # (n_loc + 1,) time to D (inf at the sentinel)
    head: IntArray  # (n_loc + 1, deg) local head, sentinel where padded
    tau: FloatArray  # (n_loc + 1, deg) arc time
    seg: IntArray  # (n_loc + 1, deg) global segment (0 where padded, masked)
    g2l: IntArray  # (n_nodes,) global -> local (-1 if pruned)


@dataclass
class _Values:
    """Per-segment marginal value for one drone: ``min(r·(min(t, t_o) − b)⁺, R^max) − base``."""

    rate: FloatArray  # padded like _Drone.seg
    last: FloatArray
    rmax: FloatArray
    t_other: FloatArray
    base: FloatArray


def _prepare(inst: PlanningInstance, k: int) -> _Drone:
    net = inst.network
    dr = inst.drones[k]
    v = inst.speed_mps
    sp = net.shortest_paths
    from_o = sp.row_m(dr.origin) / v
    to_d_all = sp.row_m(dr.destination) / v
    B = float(dr.budget_s)
    keep = from_o + to_d_all <= B + _EPS
    tail, head = net.arc_tail, net.arc_head
    tau_all = net.arc_length_m / v
    ok = (
        keep[tail]
        & keep[head]
        & (from_o[tail] + tau_all + to_d_all[head] <= B + _EPS)
        & (head != dr.origin)
        & (tail != dr.destination)
    )
    nodes = np.flatnonzero(keep).astype(np.int64)
    n_loc = nodes.shape[0]
    g2l = np.full(net.n_nodes, -1, dtype=np.int64)
    g2l[nodes] = np.arange(n_loc)
    arcs = np.flatnonzero(ok)
    lt = g2l[tail[arcs]]
    order = np.argsort(lt, kind="stable")
    arcs, lt = arcs[order], lt[order]
    deg = np.bincount(lt, minlength=n_loc + 1)
    max_deg = max(1, int(deg.max()) if deg.size else 1)
    start = np.concatenate([[0], np.cumsum(deg)[:-1]])
    col = np.arange(arcs.shape[0]) - start[lt]
    head_tab = np.full((n_loc + 1, max_deg), n_loc, dtype=np.int64)
    tau_tab = np.zeros((n_loc + 1, max_deg))
    seg_tab = np.zeros((n_loc + 1, max_deg), dtype=np.int64)
    head_tab[lt, col] = g2l[head[arcs]]
    tau_tab[lt, col] = tau_all[arcs]
    seg_tab[lt, col] = arcs // 2
    to_d = np.append(to_d_all[nodes], np.inf)
    return _Drone(
        nodes=nodes,
        o=int(g2l[dr.origin]),
        d=int(g2l[dr.destination]),
        budget=B,
        t0=float(inst.t_now_s + dr.offset_s),
        to_d=to_d,
        head=head_tab,
        tau=tau_tab,
        seg=seg_tab,
        g2l=g2l,
    )


def _values(inst: PlanningInstance, dr: _Drone, t_other: FloatArray) -> _Values:
    """Marginal value tables of drone ``dr`` given the others' earliest scans."""
    info = inst.info
    rate_s = info.beta * info.length_m
    base_s = np.where(
        np.isfinite(t_other),
        np.minimum(rate_s * np.maximum(t_other - inst.last_visit, 0.0), info.r_max),
        0.0,
    )
    s = dr.seg
    return _Values(
        rate=rate_s[s],
        last=inst.last_visit[s],
        rmax=info.r_max[s],
        t_other=t_other[s],
        base=base_s[s],
    )


def _beam(
    dr: _Drone,
    val: _Values,
    *,
    start: int,
    target: int,
    t_start: float,
    budget: float,
    to_target: FloatArray,
    forbidden: BoolArray | None,
    rho: float,
    width: int,
    cap: int,
    n_best: int = 1,
) -> list[tuple[float, IntArray]]:
    """Beam search for simple paths ``start → target`` (local ids) within ``budget``.

    ``t_start`` is the flown time at ``start``; ``budget`` bounds the flown time at
    ``target``; ``to_target`` is a lower bound on the time from each local node to
    ``target`` (sentinel ``inf``). Returns up to ``n_best`` completions as
    ``(value collected after start, local node path)``, best first.
    """
    n1 = dr.head.shape[0]
    vis0 = np.zeros(n1, dtype=bool) if forbidden is None else forbidden.copy()
    vis0[n1 - 1] = True  # sentinel: padded arcs are never feasible
    vis0[start] = True
    vis0[target] = False
    node = np.array([start], dtype=np.int64)
    t = np.array([t_start])
    R = np.zeros(1)
    vis = vis0[None, :]
    layers: list[tuple[IntArray, IntArray]] = [(np.array([-1], dtype=np.int64), node)]
    done_R: list[FloatArray] = []
    done_layer: list[IntArray] = []
    done_parent: list[IntArray] = []
    lim = budget + _EPS
    t0 = dr.t0
    while node.shape[0]:
        H = dr.head[node]
        T = t[:, None] + dr.tau[node]
        rows = np.arange(node.shape[0])[:, None]
        ok = ~vis[rows, H]
        ok &= T + to_target[H] <= lim
        pi, ci = np.nonzero(ok)
        if pi.size == 0:
            break
        hn = H[pi, ci]
        tn = T[pi, ci]
        nd = node[pi]
        tt = np.minimum(t0 + tn, val.t_other[nd, ci])
        gain = (
            np.minimum(val.rate[nd, ci] * np.maximum(tt - val.last[nd, ci], 0.0), val.rmax[nd, ci])
            - val.base[nd, ci]
        )
        rn = R[pi] + gain
        fin = hn == target
        if fin.any():
            done_R.append(rn[fin])
            done_parent.append(pi[fin])
            done_layer.append(np.full(int(fin.sum()), len(layers) - 1, dtype=np.int64))
            keep = ~fin
            pi, hn, tn, rn = pi[keep], hn[keep], tn[keep], rn[keep]
            if pi.size == 0:
                break
        score = rn - rho * tn
        # At most `cap` partial paths per end node (best scores), then `width` overall.
        order = np.lexsort((-score, hn))
        hs = hn[order]
        first = np.ones(hs.shape[0], dtype=bool)
        first[1:] = hs[1:] != hs[:-1]
        grp_start = np.maximum.accumulate(np.where(first, np.arange(hs.shape[0]), 0))
        sel = order[np.arange(hs.shape[0]) - grp_start < cap]
        if sel.shape[0] > width:
            sel = sel[np.argsort(-score[sel], kind="stable")[:width]]
        pi, hn = pi[sel], hn[sel]
        vis = vis[pi]
        vis[np.arange(sel.shape[0]), hn] = True
        node, t, R = hn, tn[sel], rn[sel]
        layers.append((pi, hn))
    if not done_R:
        return []
    allR = np.concatenate(done_R)
    allL = np.concatenate(done_layer)
    allP = np.concatenate(done_parent)
    best = np.argsort(-allR, kind="stable")[:n_best]
    out = []
    for b in best:
        path = [target]
        idx = int(allP[b])
        for lay in range(int(allL[b]), -1, -1):
            par, nds = layers[lay]
            path.append(int(nds[idx]))
            idx = int(par[idx])
        out.append((float(allR[b]), np.array(path[::-1], dtype=np.int64)))
    return out


def _route_value(inst: PlanningInstance, dr: _Drone, val: _Values, loc: IntArray) -> float:
    """Marginal value of a local route (same formula as the beam)."""
    if loc.shape[0] < 2:
        return 0.0
    H = dr.head[loc[:-1]]
    ci = np.argmax(H == loc[1:, None], axis=1)
    nd = loc[:-1]
    tn = np.cumsum(dr.tau[nd, ci])
    tt = np.minimum(dr.t0 + tn, val.t_other[nd, ci])
    gain = np.minimum(val.rate[nd, ci] * np.maximum(tt - val.last[nd, ci], 0.0), val.rmax[nd, ci])
    return float((gain - val.base[nd, ci]).sum())


def _route_times(dr: _Drone, loc: IntArray) -> FloatArray:
    """Flown time at every node of a local route."""
    if loc.shape[0] < 2:
        return np.zeros(1)
    H = dr.head[loc[:-1]]
    ci = np.argmax(H == loc[1:, None], axis=1)
    return np.concatenate([[0.0], np.cumsum(dr.tau[loc[:-1], ci])])


def _local_search(
    inst: PlanningInstance,
    dr: _Drone,
    val: _Values,
    loc: IntArray,
    value: float,
    rho: float,
    cfg: FastSettings,
) -> tuple[IntArray, float]:
    """Segment re-routing until no improving move (first improvement, left to right)."""
    sp = inst.network.shortest_paths
    v = inst.speed_mps
    n1 = dr.head.shape[0]
    improved = True
    passes = 0
    while improved and passes < 4:
        improved = False
        passes += 1
        times = _route_times(dr, loc)
        i = 0
        while i < loc.shape[0] - 2:
            for span in range(2, cfg.ls_max_arcs + 1):
                j = i + span
                if j >= loc.shape[0]:
                    break
                slack = dr.budget - times[-1]
                forb = np.zeros(n1, dtype=bool)
                forb[loc[:i]] = True
                forb[loc[j + 1 :]] = True
                to_t = np.append(sp.row_m(int(dr.nodes[loc[j]]))[dr.nodes] / v, np.inf)
                cands = _beam(
                    dr,
                    val,
                    start=int(loc[i]),
                    target=int(loc[j]),
                    t_start=float(times[i]),
                    budget=float(times[j] + slack),
                    to_target=to_t,
                    forbidden=forb,
                    rho=rho,
                    width=cfg.ls_width,
                    cap=cfg.ls_cap,
                    n_best=3,
                )
                for _, sub in cands:
                    if sub.shape[0] == span + 1 and np.array_equal(sub, loc[i : j + 1]):
                        continue
                    new = np.concatenate([loc[:i], sub, loc[j + 1 :]])
                    nv = _route_value(inst, dr, val, new)
                    if nv > value + 1e-9:
                        loc, value, improved = new, nv, True
                        times = _route_times(dr, loc)
                        break
            i += 1
    return loc, value


def _plan_drone(
    inst: PlanningInstance,
    dr: _Drone,
    val: _Values,
    current: IntArray,
    cfg: FastSettings,
) -> tuple[IntArray, float]:
    """Best local route found for one drone given the others' scans (marginal value)."""
    best_loc = current
    best_v = _route_value(inst, dr, val, current)
    span = max(dr.budget, 1e-9)
    for f in cfg.rho_factors:
        rho = f * max(best_v, 0.0) / span
        res = _beam(
            dr,
            val,
            start=dr.o,
            target=dr.d,
            t_start=0.0,
            budget=dr.budget,
            to_target=dr.to_d,
            forbidden=None,
            rho=rho,
            width=cfg.width,
            cap=cfg.cap,
        )
        if res and res[0][0] > best_v + 1e-9:
            best_v, best_loc = _route_value(inst, dr, val, res[0][1]), res[0][1]
    rho = max(best_v, 0.0) / span
    if cfg.ls_max_arcs >= 2:
        best_loc, best_v = _local_search(inst, dr, val, best_loc, best_v, rho, cfg)
    return best_loc, best_v


def _scan_times(inst: PlanningInstance, routes: list[IntArray], skip: int) -> FloatArray:
    """Earliest scan per segment by every drone but ``skip`` (global node routes)."""
    net = inst.network
    first = np.full(net.n_segments, np.inf)
    for k, r in enumerate(routes):
        if k == skip or r.shape[0] < 2:
            continue
        arcs = net.arcs_between(r[:-1], r[1:])
        t = inst.t_now_s + inst.drones[k].offset_s + np.cumsum(net.arc_length_m[arcs]) / inst.speed_mps
        np.minimum.at(first, arcs // 2, t)
    return first


def solve_fast(
    sub: PlanningInstance, opts: PlannerOptions, settings: FastSettings | None = None
) -> PlanResult:
    """Plan a cluster with the fast heuristic.

    Parameters
    ----------
    sub
        The instance; every drone must need planning (origin ≠ destination, the
        destination reachable within the budget), as :func:`fleetwatch.planner.plan`
        guarantees.
    opts
        Planner options (the fast planner uses none of the MILP settings).
    settings
        Tuning; :data:`DEFAULT_SETTINGS` if ``None``.

    Returns
    -------
    PlanResult
        Status ``heuristic`` (or ``shortest`` when nothing beat the shortest paths),
        planner ``fast``, routes valid for every drone, ``objective`` =
        ``objective_planned`` = the evaluator's reward, and diagnostics in ``extra``.
    """
    cfg = settings or DEFAULT_SETTINGS
    t_wall, t_cpu = time.perf_counter(), time.process_time()
    sp = sub.network.shortest_paths
    K = len(sub.drones)
    shortest = [sp.path(d.origin, d.destination) for d in sub.drones]
    sp_value = evaluate_routes(sub, shortest) if K else 0.0
    preps = [_prepare(sub, k) for k in range(K)]
    routes = [r.copy() for r in shortest]
    planned = [False] * K
    n_replans = 0
    # Sequential pass: each drone against the scans of the drones planned before it.
    for k in range(K):
        others = [r if planned[j] else np.empty(0, dtype=np.int64) for j, r in enumerate(routes)]
        val = _values(sub, preps[k], _scan_times(sub, others, k))
        loc, _ = _plan_drone(sub, preps[k], val, preps[k].g2l[routes[k]], cfg)
        routes[k] = preps[k].nodes[loc]
        planned[k] = True
        n_replans += 1
    total = evaluate_routes(sub, routes) if K else 0.0
    rounds = 0
    if K > 1:
        for _ in range(cfg.max_rounds):
            rounds += 1
            gained = False
            for k in range(K):
                val = _values(sub, preps[k], _scan_times(sub, routes, k))
                loc, _ = _plan_drone(sub, preps[k], val, preps[k].g2l[routes[k]], cfg)
                cand = list(routes)
                cand[k] = preps[k].nodes[loc]
                n_replans += 1
                v = evaluate_routes(sub, cand)
                if v > total + 1e-9 * max(1.0, abs(total)):
                    routes, total, gained = cand, v, True
            if not gained:
                break
    status = RouteStatus.HEURISTIC
    checks = validate_routes(sub, routes)
    if not all(c.ok for c in checks) or total < sp_value:
        # Never worse than (and never less valid than) the shortest paths.
        routes, total = shortest, sp_value
    return PlanResult(
        routes=routes,
        status=status,
        planner="fast",
        objective=total,
        objective_planned=total,
        wall_s=time.perf_counter() - t_wall,
        cpu_s=time.process_time() - t_cpu,
        extra={
            "shortest_objective": sp_value,
            "replans": n_replans,
            "rounds": rounds,
            "kept_nodes": [int(p.nodes.shape[0]) for p in preps],
        },
    )
