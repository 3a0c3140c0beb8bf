"""Exact cluster planner: depth-first branch-and-bound with time-exact completion bounds.

:func:`solve_exact` finds routes of maximal cluster reward under the earliest-scan
rule (each segment earns eq. 1 at the first time any drone of the cluster scans it)
and proves it: the returned ``best_bound`` is an upper bound on the optimum, and the
status is ``optimal`` only when ``(bound − objective) / objective ≤ rel_gap``.

Every drone of the instance is in the one search: a drone with no slack simply has
one feasible route (or a few of equal length); drones that cannot move (at their
destination, destination unreachable) or whose shortest path exceeds the budget fly
their shortest path, and their scans enter the cluster's objective as fixed scans
(a searched drone scanning such a segment earlier changes its reward exactly as the
evaluator counts it). The objective is therefore the whole cluster's.

Method (details and measurements: ``docs/planner.md``, *The exact planner*):

1. Per drone, ellipse pruning and the completion-bound table ``U[a, m]`` of
   :mod:`fleetwatch.planner._exact_tables`: the best value a walk can still collect
   after arc ``a`` with remaining budget in bucket ``m``, exact in time up to one
   bucket (remaining budget fixes the arrival time), relaxed in elementarity and by
   at most one bucket of budget per arc.
2. An incumbent from the fast planner (or the shortest paths), improved for K ≥ 2 by
   rounds of exact best responses (each drone's optimal route against the others'
   fixed routes, a one-drone search on marginal-value tables).
3. Depth-first search over the joint state of all drones, always extending the drone
   whose current time is earliest (so scans are met nearly in time order); the exact
   reward change of every scan is applied against the earliest-scan record. A
   child's bound is the exact value so far plus each drone's ``U``; children are
   explored best bound first and pruned when the bound cannot beat the incumbent by
   more than ``rel_gap``.
4. For K ≥ 2, if a first stage (1-s buckets, ``stage_nodes`` nodes) does not finish,
   a second stage restarts from its incumbent with finer buckets and a second bound,
   the minimum taken at every node: Lagrangian prices ``λ`` on segments several drones
   can scan (future reward ≤ ``Σ_{unscanned} λ + Σ_k U_k^λ`` with gains
   ``(value − λ)⁺``), from a projected subgradient method on coarse tables, refined by
   dropping the price of segments no unfinished drone can still reach.
5. At a time or node limit the search stops with its incumbent; the bound is then
   the largest bound of any unexplored or pruned subtree, so status and gap stay
   honest.

The returned routes are validated and re-scored by :mod:`fleetwatch.planner.validate`
(never the search's own sum). Deterministic: no random draw, ties by arc order, and
every inner work limit is a node count; only a binding wall-clock limit makes the
result depend on the machine's speed.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Any

import numpy as np
import numpy.typing as npt

from fleetwatch._errors import ConfigError
from fleetwatch.planner._exact_tables import (
    PRUNE_TOL_S,
    BandTable,
    DroneGraph,
    bound_table,
    drone_graph,
    root_walk,
    segment_value,
)
from fleetwatch.planner.instance import PlanningInstance
from fleetwatch.planner.options import PlannerOptions
from fleetwatch.planner.result import PlanResult, RouteStatus
from fleetwatch.planner.validate import evaluate_routes, scan_times, validate_routes

__all__ = ["solve_exact"]

IntArray = npt.NDArray[np.int64]
_INF = math.inf
_CHECK_EVERY = 2048
# Node budget of one best response in the ascent (a work limit, for determinism).
_ASCENT_NODES = 20_000


class _LimitReachedError(Exception):
    """Raised inside the search when a limit is reached."""


def _classify(inst: PlanningInstance) -> tuple[list[int], list[str], list[IntArray]]:
    """Searched drones, per-drone labels ('' = searched) and the shortest paths."""
    sp = inst.network.shortest_paths
    searched, labels, base = [], [], []
    for k, d in enumerate(inst.drones):
        dist = sp.dist_m(d.origin, d.destination)
        if d.origin == d.destination:
            labels.append(RouteStatus.TRIVIAL)
            base.append(np.array([d.origin], dtype=np.int64))
        elif not np.isfinite(dist):
            labels.append(RouteStatus.UNREACHABLE)
            base.append(np.array([d.origin], dtype=np.int64))
        else:
            base.append(sp.path(d.origin, d.destination))
            if dist / inst.speed_mps > d.budget_s + PRUNE_TOL_S:
                labels.append(RouteStatus.OVER_BUDGET)
            else:
                labels.append("")
                searched.append(k)
    return searched, labels, base


def _fast_routes(
    inst: PlanningInstance, searched: list[int], base: list[IntArray], options: PlannerOptions
) -> list[IntArray] | None:
    """The fast planner's routes for the searched drones (the other drones' shortest
    routes given to it as fixed, scanning under the earliest-scan rule), or ``None`` if
    it fails."""
    from fleetwatch.planner.fast import solve_fast

    fixed = {k: base[k] for k in range(len(inst.drones)) if k not in searched}
    try:
        res = solve_fast(inst, options, fixed=fixed)
    except Exception:  # a failing warm start must not stop the exact search
        return None
    routes = [np.asarray(r, dtype=np.int64) for r in res.routes]
    return routes if len(routes) == len(base) else None


class _Search:
    """The joint depth-first branch-and-bound (module docstring, step 3)."""

    def __init__(
        self,
        inst: PlanningInstance,
        graphs: list[DroneGraph],
        tables: list[BandTable],
        deltas: list[float],
        rec0: list[float],
        value0: float,
        rel_gap: float,
        deadline: float,
        node_limit: int | None,
        tables2: list[BandTable] | None = None,
        lam: npt.NDArray[np.float64] | None = None,
    ) -> None:
        info = inst.info
        self.rate = (info.beta * info.length_m).tolist()
        self.bv = inst.last_visit.tolist()
        self.rmax = info.r_max.tolist()
        self.graphs = graphs
        self.deltas = deltas
        self.U = [[t.band[b, : t.width[b]].tolist() for b in range(t.band.shape[0])] for t in tables]
        self.lo = [t.lo.tolist() for t in tables]
        # Optional second bound: Lagrangian prices λ on shared segments (module docstring).
        self.dual = tables2 is not None and lam is not None
        t2 = tables2 if tables2 is not None else tables
        self.U2 = [[t.band[b, : t.width[b]].tolist() for b in range(t.band.shape[0])] for t in t2]
        self.lo2 = [t.lo.tolist() for t in t2]
        self.lam = (lam if lam is not None else np.zeros(inst.network.n_segments)).tolist()
        self.lam0 = float(sum(v for v, r in zip(self.lam, rec0, strict=True) if r == _INF))
        self._reach_setup(inst, lam, rec0)
        self.adj: list[dict[int, list[tuple[int, int, float, int]]]] = []
        for g in graphs:
            adj: dict[int, list[tuple[int, int, float, int]]] = {}
            for b in range(g.arcs.shape[0]):
                adj.setdefault(int(g.tail[b]), []).append((b, int(g.head[b]), float(g.tau[b]), int(g.seg[b])))
            self.adj.append(adj)
        self.rev = [g.rev.tolist() for g in graphs]
        self.to_d = [g.to_d.tolist() for g in graphs]
        self.rec = rec0
        self.value0 = value0
        self.rel_gap = rel_gap
        self.deadline = deadline
        self.node_limit = node_limit
        self.nodes = 0
        self.incumbent = -_INF
        self.inc_paths: list[list[int]] | None = None
        self.pruned_max = -_INF
        self.open_max = -_INF
        self.complete = False

    def _f(self, s: int, t: float) -> float:
        r = self.rate[s] * (t - self.bv[s])
        if r <= 0.0:
            return 0.0
        m = float(self.rmax[s])
        return m if r > m else float(r)

    def _ub(self, j: int, b: int, r: float) -> float:
        row = self.U[j][b]
        m = int((r + PRUNE_TOL_S) / self.deltas[j]) - self.lo[j][b]
        if m >= len(row):
            m = len(row) - 1
        elif m < 0:
            m = 0
        return float(row[m])

    def _reach_setup(
        self, inst: PlanningInstance, lam: npt.NDArray[np.float64] | None, rec0: list[float]
    ) -> None:
        """Tables for the reachability refinement of the priced bound: a priced segment
        no unfinished drone can still reach earns nothing more, so its λ is dropped."""
        self.reach = False
        if not self.dual or lam is None:
            return
        lam_segs = np.flatnonzero((lam > 0.0) & ~np.isfinite(np.asarray(rec0)))
        if lam_segs.size == 0:
            return
        self.reach = True
        self.lam_vec = lam[lam_segs]
        pos = np.full(inst.network.n_segments, -1, dtype=np.int64)
        pos[lam_segs] = np.arange(lam_segs.shape[0])
        self.lam_pos = pos.tolist()
        self.lam_scanned = np.zeros(lam_segs.shape[0], dtype=bool)
        sp = inst.network.shortest_paths
        self.reach_tab: list[tuple[dict[int, int], npt.NDArray[np.float64], npt.NDArray[np.int64]]] = []
        for g in self.graphs:
            sel = np.flatnonzero(pos[g.seg] >= 0)
            nodes = np.union1d(g.tail, g.head)
            # d(node, tail(a)) + τ_a + d(head(a), D) for every kept node and priced arc.
            dist = sp.rows_m(nodes)[:, g.tail[sel]] / inst.speed_mps
            need = dist + (g.tau[sel] + g.to_d[g.head[sel]])[None, :]
            rows = {int(v): i for i, v in enumerate(nodes)}
            self.reach_tab.append((rows, need, pos[g.seg[sel]]))

    def _reach_mask(self, j: int, node: int, el: float) -> npt.NDArray[np.bool_]:
        """Priced segments drone ``j`` can still scan from ``node`` after ``el`` s."""
        covered = np.zeros(self.lam_vec.shape[0], dtype=bool)
        rows, need, idx = self.reach_tab[j]
        r = rows.get(node)
        if r is not None:
            covered[idx[need[r] <= self.graphs[j].budget - el + PRUNE_TOL_S]] = True
        return covered

    def _others_mask(
        self, j: int, node: list[int], el: list[float], done: list[bool]
    ) -> npt.NDArray[np.bool_]:
        """Unscanned priced segments some unfinished drone other than ``j`` can reach."""
        covered = np.zeros(self.lam_vec.shape[0], dtype=bool)
        for i in range(len(self.graphs)):
            if i != j and not done[i]:
                covered |= self._reach_mask(i, node[i], el[i])
        covered &= ~self.lam_scanned
        return covered

    def _ub2(self, j: int, b: int, r: float) -> float:
        row = self.U2[j][b]
        m = int((r + PRUNE_TOL_S) / self.deltas[j]) - self.lo2[j][b]
        if m >= len(row):
            m = len(row) - 1
        elif m < 0:
            m = 0
        return float(row[m])

    def _thr(self) -> float:
        inc = self.incumbent
        return inc + max(self.rel_gap * abs(inc), 1e-9)

    def root_bound(self) -> float:
        """Bound of the empty joint state (every drone at its origin)."""
        n = len(self.graphs)
        plain = self.value0 + sum(self._root_rest(j) for j in range(n))
        if not self.dual:
            return plain
        return min(plain, self.value0 + self.lam0 + sum(self._root_rest(j, True) for j in range(n)))

    def _root_rest(self, j: int, dual: bool = False) -> float:
        g = self.graphs[j]
        best = -_INF
        for b, h, tau, s in self.adj[j].get(g.origin, []):
            if tau + self.to_d[j][h] > g.budget + PRUNE_TOL_S:
                continue
            gain = self._f(s, g.t0 + tau)
            if dual:
                lam = self.lam[s]
                if lam > 0.0:
                    gain = max(gain - lam, 0.0)
                ub = 0.0 if h == g.destination else self._ub2(j, b, g.budget - tau)
            else:
                ub = 0.0 if h == g.destination else self._ub(j, b, g.budget - tau)
            best = max(best, gain + ub)
        return best

    def run(self, incumbent: float, inc_paths: list[list[int]]) -> None:
        """Search; sets ``incumbent``, ``inc_paths``, ``pruned_max``, ``open_max``."""
        self.incumbent, self.inc_paths = incumbent, inc_paths
        graphs = self.graphs
        nk = len(graphs)
        node = [g.origin for g in graphs]
        arc = [-1] * nk
        el = [0.0] * nk
        done = [False] * nk
        visited = [{g.origin} for g in graphs]
        paths = [[g.origin] for g in graphs]
        rest = [self._root_rest(j) for j in range(nk)]
        rest2 = [self._root_rest(j, True) for j in range(nk)] if self.dual else [0.0] * nk
        state = {"R": self.value0, "rest": sum(rest), "rest2": sum(rest2), "lam": self.lam0}
        dual = self.dual
        lamv = self.lam
        frames: list[list[Any]] = []

        rate, bv, rmax, rec = self.rate, self.bv, self.rmax, self.rec
        inv_d = [1.0 / d for d in self.deltas]

        def children(j: int) -> list[tuple[float, int, int, float, int, float, float, float, float, float]]:
            # The hot loop: values, completion bounds and scan gains inlined.
            g = graphs[j]
            out = []
            i, a, e = node[j], arc[j], el[j]
            rv = self.rev[j][a] if a >= 0 else -2
            R = state["R"]
            base = R + state["rest"] - rest[j]
            base2 = R + state["lam"] + state["rest2"] - rest2[j]
            others: npt.NDArray[np.bool_] | None = None
            thr = self._thr()
            vis = visited[j]
            to_d = self.to_d[j]
            lim = g.budget + PRUNE_TOL_S
            t0, budget, dest, idl = g.t0, g.budget, g.destination, inv_d[j]
            Uj, loj, U2j, lo2j = self.U[j], self.lo[j], self.U2[j], self.lo2[j]
            for b, h, tau, s in self.adj[j].get(i, ()):
                if b == rv or h in vis:
                    continue
                e2 = e + tau
                if e2 + to_d[h] > lim:
                    continue
                t = t0 + e2
                old = rec[s]
                delta = 0.0
                if t < old:
                    v = rate[s] * (t - bv[s])
                    delta = 0.0 if v <= 0.0 else (rmax[s] if v > rmax[s] else v)
                    if old < _INF:
                        v = rate[s] * (old - bv[s])
                        delta -= 0.0 if v <= 0.0 else (rmax[s] if v > rmax[s] else v)
                if h == dest:
                    ub = 0.0
                else:
                    row = Uj[b]
                    m = int((budget - e2 + PRUNE_TOL_S) * idl) - loj[b]
                    n = len(row)
                    ub = row[n - 1 if m >= n else (0 if m < 0 else m)]
                    if ub == -_INF:
                        continue
                bnd = base + delta + ub
                ub2, dlam = 0.0, 0.0
                if dual:
                    if old == _INF:
                        dlam = -lamv[s]
                    if h != dest:
                        row = U2j[b]
                        m = int((budget - e2 + PRUNE_TOL_S) * idl) - lo2j[b]
                        n = len(row)
                        ub2 = row[n - 1 if m >= n else (0 if m < 0 else m)]
                    bnd2 = base2 + delta + dlam + ub2
                    if bnd2 < bnd:
                        bnd = bnd2
                    if bnd > thr and self.reach and bnd2 - state["lam"] - dlam <= thr:
                        # Refine: only priced segments some unfinished drone can
                        # still reach (with this child applied) keep their λ. (Skipped
                        # where even dropping every price could not prune the child.)
                        if others is None:
                            others = self._others_mask(j, node, el, done)
                        msk = others.copy()
                        if h != dest:
                            msk |= self._reach_mask(j, h, e2) & ~self.lam_scanned
                        ps = self.lam_pos[s]
                        if ps >= 0:
                            msk[ps] = False
                        lam_r = float(self.lam_vec @ msk)
                        bnd3 = R + lam_r + state["rest2"] - rest2[j] + delta + ub2
                        if bnd3 < bnd:
                            bnd = bnd3
                if bnd <= thr:
                    if bnd > self.pruned_max:
                        self.pruned_max = bnd
                    continue
                out.append((bnd, b, h, e2, s, t, delta, ub, ub2, dlam))
            out.sort(key=lambda c: -c[0])
            return out

        def pick() -> int:
            best, bt = -1, _INF
            for j in range(nk):
                if not done[j]:
                    t = graphs[j].t0 + el[j]
                    if t < bt:
                        best, bt = j, t
            return best

        j0 = pick()
        if j0 < 0:
            return
        frames.append([j0, children(j0), 0, None])
        try:
            while frames:
                fr = frames[-1]
                undo = fr[3]
                if undo is not None:
                    # Undo the child applied last in this frame.
                    j, pn, pa, pe, pr, pr2, s, old, pR, prest, prest2, plam = undo
                    visited[j].discard(node[j])
                    paths[j].pop()
                    node[j], arc[j], el[j], rest[j], rest2[j] = pn, pa, pe, pr, pr2
                    done[j] = False
                    self.rec[s] = old
                    state["R"], state["rest"], state["rest2"], state["lam"] = pR, prest, prest2, plam
                    if self.reach and self.lam_pos[s] >= 0 and old == _INF:
                        self.lam_scanned[self.lam_pos[s]] = False
                    fr[3] = None
                j, kids, ptr = fr[0], fr[1], fr[2]
                if ptr >= len(kids):
                    frames.pop()
                    continue
                c = kids[ptr]
                fr[2] = ptr + 1
                if c[0] <= self._thr():
                    # Sorted: every remaining child is pruned too.
                    self.pruned_max = max(self.pruned_max, c[0])
                    fr[2] = len(kids)
                    continue
                if (self.node_limit is not None and self.nodes >= self.node_limit) or (
                    self.nodes % _CHECK_EVERY == 0 and time.perf_counter() > self.deadline
                ):
                    fr[2] = ptr  # this child stays unexplored
                    raise _LimitReachedError
                self.nodes += 1
                _bnd, b, h, e2, s, t, delta, ub, ub2, dlam = c
                fr[3] = (
                    j,
                    node[j],
                    arc[j],
                    el[j],
                    rest[j],
                    rest2[j],
                    s,
                    self.rec[s],
                    state["R"],
                    state["rest"],
                    state["rest2"],
                    state["lam"],
                )
                if t < self.rec[s]:
                    self.rec[s] = t
                state["R"] += delta
                state["rest"] += ub - rest[j]
                state["rest2"] += ub2 - rest2[j]
                state["lam"] += dlam
                if self.reach and self.lam_pos[s] >= 0:
                    self.lam_scanned[self.lam_pos[s]] = True
                node[j], arc[j], el[j], rest[j], rest2[j] = h, b, e2, ub, ub2
                visited[j].add(h)
                paths[j].append(h)
                if h == graphs[j].destination:
                    done[j] = True
                nxt = pick()
                if nxt < 0:
                    if state["R"] > self.incumbent:
                        self.incumbent = state["R"]
                        self.inc_paths = [list(p) for p in paths]
                    continue
                frames.append([nxt, children(nxt), 0, None])
            self.complete = True
        except _LimitReachedError:
            for fr in frames:
                if fr[2] < len(fr[1]):
                    self.open_max = max(self.open_max, fr[1][fr[2]][0])
            # Restore the record of segments (not needed further, kept consistent).
            for fr in reversed(frames):
                if fr[3] is not None:
                    self.rec[fr[3][6]] = fr[3][7]


def _make_search(
    inst: PlanningInstance,
    searched: list[int],
    fixed: list[int],
    routes: list[IntArray],
    graphs: dict[int, DroneGraph],
    dl: dict[int, float],
    tables: list[BandTable],
    rel_gap: float,
    deadline: float,
    node_limit: int | None,
    tables2: list[BandTable] | None = None,
    lam: npt.NDArray[np.float64] | None = None,
) -> _Search:
    """A search over the drones ``searched``; the drones ``fixed`` fly ``routes``."""
    rec = np.full(inst.network.n_segments, np.inf)
    value0 = 0.0
    if fixed:
        fx = replace(inst, drones=[inst.drones[k] for k in fixed])
        rec = scan_times(fx, [routes[k] for k in fixed])
        value0 = evaluate_routes(fx, [routes[k] for k in fixed])
    return _Search(
        inst,
        [graphs[k] for k in searched],
        tables,
        [dl[k] for k in searched],
        rec.tolist(),
        value0,
        rel_gap,
        deadline,
        node_limit,
        tables2,
        lam,
    )


def _fixed_scans(inst: PlanningInstance, fixed: list[int], routes: list[IntArray]) -> npt.NDArray[np.float64]:
    if not fixed:
        return np.full(inst.network.n_segments, np.inf)
    return scan_times(replace(inst, drones=[inst.drones[k] for k in fixed]), [routes[k] for k in fixed])


def _lagrangian_prices(
    inst: PlanningInstance,
    searched: list[int],
    graphs: dict[int, DroneGraph],
    delta_s: float,
    t_fixed: npt.NDArray[np.float64],
    iterations: int,
    step: float,
    deadline: float = _INF,
) -> tuple[npt.NDArray[np.float64], list[float]]:
    """Prices λ ≥ 0 on segments two or more searched drones can scan, by a projected
    subgradient method on the Lagrangian dual of "each segment is claimed at most once".

    For any λ ≥ 0 the cluster's future reward is at most Σ_{unscanned s} λ_s plus
    each drone's best walk with gains ``(value − λ)⁺`` (a segment's earliest-scan
    reward is at most that of any scanner, so at most ``λ + Σ_k (value_k − λ)⁺``); the
    method lowers this bound at the root on coarse tables. Returns the best λ and the
    root bound of every iteration. Stops early at ``deadline`` (then λ depends on
    the machine's speed; without a binding deadline it is deterministic).
    """
    n_seg = inst.network.n_segments
    count = np.zeros(n_seg)
    vmax = np.zeros(n_seg)
    for k in searched:
        g = graphs[k]
        count[np.unique(g.seg)] += 1
        late = segment_value(inst, g.seg, np.full(g.seg.shape, g.t0 + g.budget))
        np.maximum.at(vmax, g.seg, late)
    shared = (count >= 2) & ~np.isfinite(t_fixed)
    lam = np.zeros(n_seg)
    best, best_lam, trace = _INF, lam, []
    for it in range(iterations):
        if time.perf_counter() > deadline:
            break
        total = float(lam[shared].sum())
        hits = np.zeros(n_seg)
        for k in searched:
            g = graphs[k]
            dl = float(min(delta_s, g.tau.min()))
            table = bound_table(inst, g, dl, penalty=lam, t_other=t_fixed, clip=True)
            root, segs = root_walk(inst, g, table, lam)
            total += root
            np.add.at(hits, segs, 1.0)
        trace.append(total)
        if total < best:
            best, best_lam = total, lam.copy()
        # ∂/∂λ_s = 1 − (walks scanning s): raise prices of segments claimed twice.
        lam = np.where(shared, np.clip(lam + step / np.sqrt(it + 1.0) * (hits - 1.0) * vmax, 0.0, vmax), 0.0)
    return best_lam, trace


def _best_response_ascent(
    inst: PlanningInstance,
    searched: list[int],
    graphs: dict[int, DroneGraph],
    dl: dict[int, float],
    routes: list[IntArray],
    rel_gap: float,
    deadline: float,
    rounds: int,
) -> list[IntArray]:
    """Improve the incumbent: each drone in turn gets its exact best route against the
    others' (fixed) routes, until a round changes nothing or the deadline passes.

    The best response is the one-drone search with marginal-value tables (gains
    ``R(min(t, t_o)) − R(t_o)`` against the others' scans), which are tight, so it is
    fast; a change is kept only if the cluster's reward grows.
    """
    routes = list(routes)
    value = evaluate_routes(inst, routes)
    n = len(inst.drones)
    for _ in range(rounds):
        changed = False
        for k in searched:
            if time.perf_counter() > deadline:
                return routes
            others = [j for j in range(n) if j != k]
            t_o = scan_times(
                replace(inst, drones=[inst.drones[j] for j in others]), [routes[j] for j in others]
            )
            table = bound_table(inst, graphs[k], dl[k], t_other=t_o)
            search = _make_search(
                inst, [k], others, routes, graphs, dl, [table], rel_gap, deadline, _ASCENT_NODES
            )
            search.run(value, [list(routes[k])])
            if search.inc_paths is None:
                continue
            trial = list(routes)
            trial[k] = np.asarray(search.inc_paths[0], dtype=np.int64)
            v = evaluate_routes(inst, trial)
            if v > value + 1e-9 * max(1.0, abs(value)) and validate_routes(inst, trial)[k].ok:
                routes, value, changed = trial, v, True
        if not changed:
            break
    return routes


def solve_exact(
    instance: PlanningInstance,
    *,
    time_limit_s: float = 30.0,
    rel_gap: float = 1e-4,
    delta_s: float = 1.0,
    warm_start: bool = True,
    node_limit: int | None = None,
    ascent_rounds: int = 3,
    ascent_share: float = 0.3,
    lagrange_iterations: int = 30,
    lagrange_delta_s: float = 2.0,
    lagrange_step: float = 1.0,
    fine_delta_s: float = 0.25,
    stage_nodes: int = 50_000,
) -> PlanResult:
    """Plan one cluster exactly (maximal reward under the earliest-scan rule), with proof.

    Parameters
    ----------
    instance
        The whole cluster: every drone is in the one search (see the module
        docstring for drones without a choice).
    time_limit_s
        Wall-clock limit (s); at the limit the incumbent is returned with an honest
        bound and status ``feasible`` unless the gap is already proven.
    rel_gap
        Relative gap at which a subtree is pruned; the status is ``optimal`` only
        when the proven gap is at most this.
    delta_s
        Bucket width of the completion-bound tables (s); capped at the shortest
        kept arc time. Smaller is tighter and slower to tabulate.
    warm_start
        Start from the fast planner's routes (else from the shortest paths).
    node_limit
        Optional limit on search nodes (a deterministic work limit).
    ascent_rounds
        Rounds of exact best responses (each drone against the others' fixed
        routes) that improve the incumbent before the joint search (K ≥ 2).
    ascent_share
        Share of the time limit the best-response rounds may use at most.
    lagrange_iterations
        Subgradient iterations for the Lagrangian prices of the second bound
        (K ≥ 2; 0 = plain bound only).
    lagrange_delta_s
        Bucket width of the coarse tables the subgradient iterations use (s).
    lagrange_step
        Step of the subgradient iterations, as a share of each segment's value.
    fine_delta_s
        Bucket width of the second stage's tables (s).
    stage_nodes
        Search nodes of the first stage (plain bounds on ``delta_s`` buckets) before
        the second stage (K ≥ 2) takes over.

    Returns
    -------
    PlanResult
        Planner ``exact``; routes valid for every drone (in the instance's order);
        ``objective`` re-evaluated by the validator; ``best_bound`` an upper bound on
        the optimum; ``gap``; status ``optimal`` / ``feasible`` (or ``trivial`` etc.
        when no drone can choose); ``drone_status`` per drone; ``extra`` with the
        search statistics (``nodes``, ``root_bound``, ``table_s``, ``search_s``).
    """
    if not time_limit_s > 0:
        raise ConfigError(f"time limit must be positive, got {time_limit_s}")
    if not 0 <= rel_gap < 1:
        raise ConfigError(f"rel_gap must be in [0, 1), got {rel_gap}")
    if not min(delta_s, fine_delta_s, lagrange_delta_s) > 0:
        raise ConfigError("bucket widths (delta_s, fine_delta_s, lagrange_delta_s) must be positive")
    if node_limit is not None and node_limit < 1:
        raise ConfigError(f"node_limit must be ≥ 1, got {node_limit}")
    t_wall, t_cpu = time.perf_counter(), time.process_time()
    deadline = t_wall + time_limit_s
    inst = instance
    if not inst.drones:
        return PlanResult(routes=[], status=RouteStatus.EMPTY, planner="exact")
    searched, labels, base = _classify(inst)
    fixed = [k for k in range(len(inst.drones)) if k not in searched]
    extra: dict[str, Any] = {"searched_drones": len(searched), "fixed_drones": len(fixed)}

    def finish(routes: list[IntArray], status: str, bound: float | None) -> PlanResult:
        obj = evaluate_routes(inst, routes)
        gap = None if bound is None else max(0.0, bound - obj) / max(abs(obj), 1e-9)
        return PlanResult(
            routes=routes,
            status=status,
            planner="exact",
            objective=obj,
            objective_planned=extra.get("search_objective"),
            best_bound=bound,
            gap=gap,
            wall_s=time.perf_counter() - t_wall,
            cpu_s=time.process_time() - t_cpu,
            drone_status=[lab or status for lab in labels],
            extra=extra,
        )

    if not searched:
        obj = evaluate_routes(inst, base)
        st = RouteStatus.TRIVIAL
        for lab in (RouteStatus.UNREACHABLE, RouteStatus.OVER_BUDGET):
            if lab in labels:
                st = lab
        return finish(base, st, obj)

    graphs = {k: drone_graph(inst, k) for k in searched}
    dl = {k: float(min(delta_s, graphs[k].tau.min())) if graphs[k].tau.size else delta_s for k in searched}

    # Incumbent: the fast planner's routes or the shortest paths, whichever is better.
    cands = [base]
    if warm_start:
        fr = _fast_routes(inst, searched, base, PlannerOptions(planner="fast"))
        if fr is not None:
            loose = validate_routes(inst, fr, check_budget=False)
            strict = validate_routes(inst, fr)
            if all(c.ok for c in loose) and all(strict[k].ok for k in searched):
                cands.append(fr)
    routes = max(cands, key=lambda r: evaluate_routes(inst, r))
    extra["start_objective"] = evaluate_routes(inst, routes)

    ts = time.perf_counter()
    if len(searched) > 1 and ascent_rounds > 0:
        routes = _best_response_ascent(
            inst, searched, graphs, dl, routes, rel_gap, t_wall + ascent_share * time_limit_s, ascent_rounds
        )
    extra["ascent_s"] = time.perf_counter() - ts
    extra["ascent_objective"] = evaluate_routes(inst, routes)

    t_fixed = _fixed_scans(inst, fixed, base)
    # Stage 1: plain completion bounds on buckets of delta_s, with a node budget when
    # a second stage may follow.
    staged = len(searched) > 1 and lagrange_iterations > 0
    limit1 = node_limit
    if staged:
        limit1 = stage_nodes if node_limit is None else min(stage_nodes, node_limit)
    ts = time.perf_counter()
    tables = [bound_table(inst, graphs[k], dl[k], t_other=t_fixed, clip=True) for k in searched]
    extra["table_s"] = time.perf_counter() - ts
    search = _make_search(inst, searched, fixed, base, graphs, dl, tables, rel_gap, deadline, limit1)
    extra["root_bound"] = search.root_bound()
    ts = time.perf_counter()
    search.run(evaluate_routes(inst, routes), [list(routes[k]) for k in searched])
    extra["nodes"] = search.nodes
    extra["stages"] = 1
    if staged and not search.complete and time.perf_counter() < deadline:
        # Stage 2: Lagrangian prices on shared segments (a second bound, with the
        # reachability refinement) and finer buckets, from stage 1's incumbent.
        first = search
        tl = time.perf_counter()
        lam, trace = _lagrangian_prices(
            inst,
            searched,
            graphs,
            lagrange_delta_s,
            t_fixed,
            lagrange_iterations,
            lagrange_step,
            t_wall + 0.5 * time_limit_s,
        )
        extra["lagrange_s"] = time.perf_counter() - tl
        extra["lagrange_coarse_roots"] = [round(v, 3) for v in trace]
        dl2 = {k: float(min(fine_delta_s, graphs[k].tau.min())) for k in searched}
        tl = time.perf_counter()
        tables = [bound_table(inst, graphs[k], dl2[k], t_other=t_fixed, clip=True) for k in searched]
        tables2 = [
            bound_table(inst, graphs[k], dl2[k], penalty=lam, t_other=t_fixed, clip=True) for k in searched
        ]
        extra["table_s"] += time.perf_counter() - tl
        limit2 = None if node_limit is None else max(node_limit - first.nodes, 1)
        search = _make_search(
            inst, searched, fixed, base, graphs, dl2, tables, rel_gap, deadline, limit2, tables2, lam
        )
        extra["root_bound_stage2"] = search.root_bound()
        start = first.inc_paths if first.inc_paths is not None else [list(routes[k]) for k in searched]
        search.run(first.incumbent, [list(p) for p in start])
        if search.inc_paths is None:
            search.inc_paths = first.inc_paths
        extra["nodes"] += search.nodes
        extra["stages"] = 2
        # Stage 1's bound covers what it pruned or left open; stage 2's covers all.
        if not search.complete:
            bound1 = max(first.incumbent, first.pruned_max, first.open_max)
            if bound1 < max(search.incumbent, search.pruned_max, search.open_max):
                search.pruned_max, search.open_max = -_INF, bound1
    extra["search_s"] = time.perf_counter() - ts
    extra["search_objective"] = search.incumbent
    best_routes = routes
    routes = list(routes)
    if search.inc_paths is not None:
        for j, k in enumerate(searched):
            routes[k] = np.asarray(search.inc_paths[j], dtype=np.int64)
    checks = validate_routes(inst, routes)
    if not all(checks[k].ok for k in searched):
        # Never expected; the search's routes are simple and within budget by
        # construction. Fall back to the start routes with no claim of optimality.
        extra["invalid_search_route"] = next(checks[k].problem for k in searched if not checks[k].ok)
        return finish(best_routes, RouteStatus.FEASIBLE, None)
    obj = evaluate_routes(inst, routes)
    # The bound: the best the unexplored or pruned subtrees could hold, or the
    # incumbent itself. A search value above the re-evaluated one would be a bug in
    # the search's bookkeeping: then the bound is raised to cover it.
    bound = max(obj, search.incumbent, search.pruned_max, search.open_max)
    extra["complete"] = search.complete
    proven = bound - obj <= rel_gap * max(abs(obj), 1e-9) + 1e-9
    return finish(routes, RouteStatus.OPTIMAL if proven else RouteStatus.FEASIBLE, bound)
