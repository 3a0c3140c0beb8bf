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
from fleetwatch.shortest_paths import ShortestPaths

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
    n_orders
        Sequential passes with different drone orders (given, reversed, rotations);
        the best result is kept.
    """

    width: int = 256
    cap: int = 6
    rho_factors: tuple[float, ...] = (0.8, 1.2)
    ls_max_arcs: int = 0
    ls_width: int = 32
    ls_cap: int = 2
    max_rounds: int = 3
    n_orders: int = 1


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
    sp: ShortestPaths  # of the whole network (for re-routing targets)
    speed: float


@dataclass
class _Values:
    """Per-arc table of one drone for one re-plan, stacked for a single gather.

    ``tab[i, c]`` holds, for the ``c``-th kept arc out of local node ``i``:
    ``(τ, r, b, R^max, t_o, base)`` — arc time, reward rate ``βω``, last visit,
    saturation, the other drones' earliest scan and its reward; the arc's marginal
    value at absolute scan time ``t`` is ``min(r·(min(t, t_o) − b)⁺, R^max) − base``.
    """

    tab: FloatArray  # (n_loc + 1, deg, 6)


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
        sp=sp,
        speed=v,
    )


def _values(inst: PlanningInstance, dr: _Drone, t_other: FloatArray) -> _Values:
    """Marginal value table of drone ``dr`` given the others' earliest scans."""
    info = inst.info
    rate_s = info.beta * info.length_m
    base_s = np.where(
        np.isfinite(t_other),
        np.minimum(rate_s * np.maximum(t_other - inst.last_visit, 0.0), info.r_max),
        0.0,
    )
    s = dr.seg
    tab = np.stack(
        [dr.tau, rate_s[s], inst.last_visit[s], info.r_max[s], t_other[s], base_s[s]], axis=-1
    )
    return _Values(tab=tab)


def _gain(F: FloatArray, t_abs: FloatArray) -> FloatArray:
    """Marginal value of arcs (rows of a ``_Values.tab`` gather) scanned at ``t_abs``."""
    tt = np.minimum(t_abs, F[..., 4])
    return np.minimum(F[..., 1] * np.maximum(tt - F[..., 2], 0.0), F[..., 3]) - F[..., 5]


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
    head, tab = dr.head, val.tab
    deg = head.shape[1]
    rows_all = np.arange(max(width, 1) * deg + 1)
    while node.shape[0]:
        # np.take is markedly faster than fancy indexing on these small arrays.
        H = np.take(head, node, axis=0)
        F = np.take(tab, node, axis=0)
        T = F[..., 0] + t[:, None]
        ok = T + np.take(to_target, H) <= lim
        ok &= ~vis[rows_all[: node.shape[0], None], H]
        idx = np.flatnonzero(ok)
        if idx.size == 0:
            break
        pi = idx // deg
        hn = np.take(H, idx)
        tn = np.take(T, idx)
        rn = np.take(R, pi) + _gain(np.take(F.reshape(-1, 6), idx, axis=0), tn + t0)
        fin = hn == target
        if fin.any():
            done_R.append(rn[fin])
            done_parent.append(pi[fin])
            done_layer.append(np.full(int(fin.sum()), len(layers) - 1, dtype=np.int64))
            keep = ~fin
            pi, hn, tn, rn = pi[keep], hn[keep], tn[keep], rn[keep]
            if pi.size == 0:
                break
        if pi.shape[0] > width:
            score = rn - rho * tn
            # At most `cap` partial paths per end node (best scores), then `width`.
            # One float sort does both: integer part = node, fraction = 1 − score rank.
            lo, hi = float(score.min()), float(score.max())
            frac = (hi - score) / (hi - lo + 1e-300) * 0.5
            order = np.argsort(hn + frac)
            hs = np.take(hn, order)
            first = np.empty(hs.shape[0], dtype=bool)
            first[0] = True
            np.not_equal(hs[1:], hs[:-1], out=first[1:])
            m = rows_all[: hs.shape[0]]
            sel = order[m - np.maximum.accumulate(np.where(first, m, 0)) < cap]
            if sel.shape[0] > width:
                sel = sel[np.argpartition(-np.take(score, sel), width - 1)[:width]]
            pi, hn, tn, rn = (np.take(a, sel) for a in (pi, hn, tn, rn))
        vis = np.take(vis, pi, axis=0)
        vis[rows_all[: pi.shape[0]], hn] = True
        node, t, R = hn, tn, rn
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
        j = int(allP[b])
        for lay in range(int(allL[b]), -1, -1):
            par, nds = layers[lay]
            path.append(int(nds[j]))
            j = int(par[j])
        out.append((float(allR[b]), np.array(path[::-1], dtype=np.int64)))
    return out


def _route_value(dr: _Drone, val: _Values, loc: IntArray) -> float:
    """Marginal value of a local route (same formula as the beam)."""
    if loc.shape[0] < 2:
        return 0.0
    nd = loc[:-1]
    ci = np.argmax(loc[1:, None] == dr.head[nd], axis=1)
    F = val.tab[nd, ci]
    return float(_gain(F, dr.t0 + np.cumsum(F[:, 0])).sum())


def _route_times(dr: _Drone, loc: IntArray) -> FloatArray:
    """Flown time at every node of a local route."""
    if loc.shape[0] < 2:
        return np.zeros(1)
    H = dr.head[loc[:-1]]
    ci = np.argmax(loc[1:, None] == H, axis=1)
    return np.concatenate([[0.0], np.cumsum(dr.tau[loc[:-1], ci])])


def _local_search(
    dr: _Drone,
    val: _Values,
    loc: IntArray,
    value: float,
    rho: float,
    cfg: FastSettings,
) -> tuple[IntArray, float]:
    """Segment re-routing until no improving move (first improvement, left to right)."""
    sp, v = dr.sp, dr.speed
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
                    nv = _route_value(dr, val, new)
                    if nv > value + 1e-9:
                        loc, value, improved = new, nv, True
                        times = _route_times(dr, loc)
                        break
            i += 1
    return loc, value


def _plan_drone(
    dr: _Drone,
    val: _Values,
    current: IntArray,
    cfg: FastSettings,
) -> tuple[IntArray, float]:
    """Best local route found for one drone given the others' scans (marginal value)."""
    best_loc = current
    best_v = _route_value(dr, val, current)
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
            best_v, best_loc = _route_value(dr, val, res[0][1]), res[0][1]
    rho = max(best_v, 0.0) / span
    if cfg.ls_max_arcs >= 2:
        best_loc, best_v = _local_search(dr, val, best_loc, best_v, rho, cfg)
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


def _context(routes: list[IntArray], k: int) -> bytes:
    """Key of the other drones' routes (what drone ``k``'s re-plan depends on)."""
    return b"|".join(r.tobytes() for j, r in enumerate(routes) if j != k)


ORDER_KEY = "given"


def _orders(K: int, n: int, preps: list[_Drone] | None = None) -> list[list[int]]:
    """Drone orders of the sequential pass: as given, reversed, then rotations."""
    base = list(range(K))
    if preps is not None and ORDER_KEY != "given":
        key = {
            "small_first": [p.nodes.shape[0] for p in preps],
            "big_first": [-p.nodes.shape[0] for p in preps],
            "late_first": [-p.t0 for p in preps],
            "early_first": [p.t0 for p in preps],
        }[ORDER_KEY]
        base = sorted(base, key=lambda k: (key[k], k))
    out = [base]
    for cand in [base[::-1]] + [base[r:] + base[:r] for r in range(1, K)]:
        if len(out) >= n:
            break
        if cand not in out:
            out.append(cand)
    return out


def _ascent(
    sub: PlanningInstance,
    preps: list[_Drone],
    order: list[int],
    start: list[IntArray],
    cfg: FastSettings,
    memo: dict[tuple[int, bytes], IntArray],
) -> tuple[list[IntArray], float, int]:
    """Sequential pass in ``order``, then coordinate ascent until no gain.

    ``memo`` maps (drone, the others' routes) to the route planned then: a re-plan
    against the same context would give the same route (the search is
    deterministic), so it is looked up instead — across orders too.
    Returns the routes, their evaluated reward and the number of rounds.
    """
    K = len(preps)
    empty = np.empty(0, dtype=np.int64)

    def replan(k: int, others: list[IntArray]) -> IntArray:
        key = (k, _context(others, k))
        hit = memo.get(key)
        if hit is None:
            val = _values(sub, preps[k], _scan_times(sub, others, k))
            loc, _ = _plan_drone(preps[k], val, preps[k].g2l[start[k]], cfg)
            hit = memo[key] = preps[k].nodes[loc]
        return hit

    routes = [r.copy() for r in start]
    planned = [False] * K
    # Sequential pass: each drone against the scans of the drones planned before it.
    for k in order:
        routes[k] = replan(k, [r if planned[j] else empty for j, r in enumerate(routes)])
        planned[k] = True
    total = evaluate_routes(sub, routes)
    rounds = 0
    for _ in range(cfg.max_rounds if K > 1 else 0):
        rounds += 1
        gained = False
        for k in order:
            new = replan(k, routes)
            if np.array_equal(new, routes[k]):
                continue
            cand = list(routes)
            cand[k] = new
            v = evaluate_routes(sub, cand)
            # Strict gain only, so the ascent terminates.
            if v > total + 1e-9 * max(1.0, abs(total)):
                routes, total, gained = cand, v, True
        if not gained:
            break
    return routes, total, rounds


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
    best_routes, best_total = [r.copy() for r in shortest], sp_value
    rounds = 0
    memo: dict[tuple[int, bytes], IntArray] = {}
    for order in _orders(K, cfg.n_orders, preps) if K else []:
        routes, total, nd = _ascent(sub, preps, order, shortest, cfg, memo)
        rounds += nd
        if total > best_total + 1e-9 * max(1.0, abs(best_total)):
            best_routes, best_total = routes, total
    routes, total = best_routes, best_total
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
            "replans": len(memo),
            "rounds": rounds,
            "kept_nodes": [int(p.nodes.shape[0]) for p in preps],
        },
    )
