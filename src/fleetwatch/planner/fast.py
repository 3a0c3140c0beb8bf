"""The fast cooperative detour planner: beam search, coordinate ascent, group moves.

:func:`solve_fast` returns good routes for one cluster in milliseconds, where the exact
MILP (:mod:`fleetwatch.planner.milp`) takes seconds to minutes. It is a heuristic: no
optimality bound, but every route it returns is a valid simple path within its budget,
its reported objective is the independent evaluator's
(:func:`fleetwatch.planner.validate.evaluate_routes`), and it is never below the
shortest paths' reward (it compares and keeps the better).

Algorithm (details and measurements in ``docs/fast-planner.md``):

1. **Per-drone preparation.** The ellipse of
   :func:`fleetwatch.planner._ellipse.ellipse` (arc ``i → j`` kept only if
   ``d(O', i) + τ_ij + d(j, D) ≤ B``, not entering ``O'``, not leaving ``D``), plus
   the shortest path. The kept arcs become padded tables (local node × out-arc).
   Drones with a given route (``fixed``) are not searched; their scans count as other
   drones' scans (earliest scan) in every step below.
2. **Single-drone subproblem** (time-dependent orienteering over simple paths). Every
   segment's value to drone ``k`` is its *marginal* value given the scans the other
   drones plan (earliest scan counts): ``R(min(t, t_o)) − R(t_o)`` (``R(t_o) := 0``
   where no other drone scans it) — exactly the change of the cluster's objective.
   A beam search grows partial simple paths from ``O'`` one arc per layer, keeping
   only extensions that can still reach ``D`` in budget (``t + τ + d(j, D)/v ≤ B``),
   ranked by collected value minus an opportunity cost ``ρ · t`` of the time used,
   with at most ``cap`` partial paths per end node and ``width`` in all. Several
   values of ``ρ`` run as one batched beam. Paths reaching ``D`` are completions: the
   best becomes the drone's route, the runners-up go to its candidate pool.
3. **Coordinate ascent** over the drones: plan them one by one, each against the
   scans of those planned before it; then re-plan each against all others until a
   round gives no gain (a change is kept only if the cluster's reward strictly grows).
4. **Group moves.** Where two (or, for K = 3, three) drones must trade regions at
   once, one-at-a-time ascent stalls; every combination of the pooled candidates of
   each pair (triple) is scored in one vectorised pass and the best kept if it
   improves; then the ascent resumes. Two-drone clusters run steps 3–4 from both
   drone orders and keep the better.
5. **Optional polish** (``polish_width``): one more best response per drone with a
   wide beam, kept where the cluster gains.
6. **Safety net.** The result is re-evaluated and validated, compared with the
   shortest paths, and the better is returned.

Deterministic: no random draw, so the same instance gives the same routes
(the ``seed`` argument changes nothing).
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from fleetwatch.planner._ellipse import ELLIPSE_TOL_S, ellipse, shortest_routes
from fleetwatch.planner.instance import PlanningInstance
from fleetwatch.planner.options import FastSettings, PlannerOptions
from fleetwatch.planner.result import PlanResult, RouteStatus
from fleetwatch.planner.validate import evaluate_routes, validate_routes

__all__ = ["FastSettings", "solve_fast"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

_DEFAULT_OPTIONS = PlannerOptions()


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
    """Per-arc table of one drone for one re-plan, stacked for a single gather.

    ``tab[i, c]`` holds, for the ``c``-th kept arc out of local node ``i``:
    ``(τ, r, b, R^max, t_o, base)`` — arc time, reward rate ``βω``, last visit,
    saturation, the other drones' earliest scan and its reward; the arc's marginal
    value at absolute scan time ``t`` is ``min(r·(min(t, t_o) − b)⁺, R^max) − base``.
    """

    tab: FloatArray  # (n_loc + 1, deg, 6)


def _prepare(inst: PlanningInstance, k: int) -> _Drone:
    """Ellipse-pruned graph of drone ``k`` as padded local tables."""
    net = inst.network
    dr = inst.drones[k]
    v = inst.speed_mps
    arcs_in, _, to_d_all = ellipse(inst, k)
    B = float(dr.budget_s)
    tail, head = net.arc_tail, net.arc_head
    tau_all = net.arc_length_m / v
    ok = np.zeros(net.n_arcs, dtype=bool)
    ok[arcs_in] = True
    # The shortest path is always representable (the starting point of every search),
    # even where rounding puts it a hair outside a budget equal to its length.
    sp_path = net.shortest_paths.path(dr.origin, dr.destination)
    ok[net.arcs_between(sp_path[:-1], sp_path[1:])] = True
    keep = np.zeros(net.n_nodes, dtype=bool)
    keep[tail[ok]] = True
    keep[head[ok]] = True
    keep[sp_path] = True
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
    """Marginal value table of drone ``dr`` given the others' earliest scans."""
    info = inst.info
    rate_s = info.rate
    seen = np.flatnonzero(np.isfinite(t_other))
    base_s = np.zeros(info.n_segments)
    base_s[seen] = info.reward_at(seen, t_other[seen], inst.last_visit)
    s = dr.seg
    tab = np.stack([dr.tau, rate_s[s], inst.last_visit[s], info.r_max[s], t_other[s], base_s[s]], axis=-1)
    return _Values(tab=tab)


def _gain(F: FloatArray, t_abs: FloatArray) -> FloatArray:
    """Marginal value of arcs (rows of a ``_Values.tab`` gather) scanned at ``t_abs``."""
    # Eq. 1 inlined on purpose: the beam's hot loop works on pre-gathered tables.
    tt = np.minimum(t_abs, F[..., 4])
    return np.minimum(F[..., 1] * np.maximum(tt - F[..., 2], 0.0), F[..., 3]) - F[..., 5]


def _top_per_group(group: IntArray, score: FloatArray, k: int, ar: IntArray) -> IntArray:
    """Indices of the ``k`` best scores of every group (one float sort: the integer
    part orders by group, the fraction by score, best first)."""
    lo, hi = float(score.min()), float(score.max())
    order = (group + (hi - score) * (0.5 / (hi - lo + 1e-300))).argsort()
    gs = group.take(order)
    # Rank within the group: position minus the group's first position.
    return order[ar[: gs.shape[0]] - gs.searchsorted(gs) < k]


def _beam(
    dr: _Drone, val: _Values, rhos: FloatArray, width: int, cap: int, n_best: int
) -> list[tuple[float, IntArray]]:
    """Beam search for simple paths ``O' → D`` (local ids) within the budget.

    One beam per opportunity cost in ``rhos``, run together: states carry their
    beam's index, and the per-node ``cap`` and the ``width`` apply per beam (so the
    per-layer numpy overhead is paid once). Returns up to ``n_best`` distinct
    completions as ``(marginal value, local node path)``, best first.
    """
    n1 = dr.head.shape[0]
    V = rhos.shape[0]
    target = dr.d
    # free[state, word]: bit set where the node is not on the state's path yet, packed
    # 64 nodes a word (copying the rows every layer is the beam's largest memory
    # traffic; "free" rather than "visited" saves a negation per layer).
    n_words = (n1 + 63) // 64
    word = np.arange(n1, dtype=np.int64) >> 6
    bit = np.left_shift(np.uint64(1), (np.arange(n1) & 63).astype(np.uint64))
    free0 = np.full(n_words, np.iinfo(np.uint64).max, dtype=np.uint64)
    for x in (n1 - 1, dr.o):  # sentinel (padded arcs are never feasible), origin
        free0[word[x]] &= ~bit[x]
    node = np.full(V, dr.o, dtype=np.int64)
    var = np.arange(V, dtype=np.int64)
    t = np.zeros(V)
    R = np.zeros(V)
    free = np.repeat(free0[None, :], V, axis=0)
    layers: list[tuple[IntArray, IntArray]] = [(np.full(V, -1, dtype=np.int64), node)]
    done_R: list[FloatArray] = []
    done_layer: list[IntArray] = []
    done_parent: list[IntArray] = []
    lim = dr.budget + ELLIPSE_TOL_S
    t0 = dr.t0
    head, tab, to_d = dr.head, val.tab, dr.to_d
    deg = head.shape[1]
    ar = np.arange(max(width, 1) * deg * V + V + 1)
    rowoff = ar * n_words  # flat offset of each state's row of `free`
    # arc time + time to D from its head (inf if padded)
    reach = dr.tau + to_d[head]
    tabflat = tab.reshape(-1, 6)
    # Word and bit of every arc's head, gathered by rows like `head` (much faster than
    # element gathers).
    word_h, bit_h = word[head], bit[head]
    arc_id = np.arange(n1 * deg, dtype=np.int64).reshape(n1, deg)
    while node.shape[0]:
        # np.take is markedly faster than fancy indexing on these small arrays; the
        # value columns are gathered only for the feasible extensions.
        A = arc_id.take(node, axis=0)  # (state, out-arc) -> flat arc id
        H = head.take(node, axis=0)
        # Extensions that keep D reachable within the budget and the path simple.
        ok = reach.take(node, axis=0) <= (lim - t)[:, None]
        w = rowoff[: node.shape[0], None] + word_h.take(node, axis=0)
        ok &= (free.reshape(-1).take(w) & bit_h.take(node, axis=0)) != 0
        idx = np.flatnonzero(ok)
        if idx.size == 0:
            break
        pi = idx // deg
        a = A.take(idx)
        Fs = tabflat.take(a, axis=0)
        hn = H.take(idx)
        tn = t.take(pi) + Fs[:, 0]
        rn = R.take(pi) + _gain(Fs, tn + t0)
        fin = hn == target
        if fin.any():
            done_R.append(rn[fin])
            done_parent.append(pi[fin])
            done_layer.append(np.full(int(fin.sum()), len(layers) - 1, dtype=np.int64))
            keep = ~fin
            pi, hn, tn, rn = pi[keep], hn[keep], tn[keep], rn[keep]
            if pi.size == 0:
                break
        vn = var.take(pi)
        if pi.shape[0] > width and (V == 1 or np.bincount(vn, minlength=V).max() > width):
            score = rn - rhos.take(vn) * tn
            # At most `cap` partial paths per (beam, end node), then `width` per beam.
            if V == 1:
                sel = _top_per_group(hn, score, cap, ar)
                if sel.shape[0] > width:
                    sel = sel[np.argpartition(-score.take(sel), width - 1)[:width]]
            else:
                sel = _top_per_group(vn * n1 + hn, score, cap, ar)
                vs = vn.take(sel)
                if np.bincount(vs, minlength=V).max() > width:
                    parts = []
                    for v in range(V):  # a handful of beams: a loop beats a second sort
                        sv = sel[vs == v]
                        if sv.shape[0] > width:
                            sv = sv[np.argpartition(-score.take(sv), width - 1)[:width]]
                        parts.append(sv)
                    sel = np.concatenate(parts)
            pi, hn, vn = pi.take(sel), hn.take(sel), vn.take(sel)
            tn, rn = tn.take(sel), rn.take(sel)
        free = free.take(pi, axis=0)
        free.reshape(-1)[rowoff[: pi.shape[0]] + word.take(hn)] &= ~bit.take(hn)
        node, t, R, var = hn, tn, rn, vn
        layers.append((pi, hn))
    if not done_R:
        return []
    allR = np.concatenate(done_R)
    allL = np.concatenate(done_layer)
    allP = np.concatenate(done_parent)
    out: list[tuple[float, IntArray]] = []
    seen: set[bytes] = set()
    for b in np.argsort(-allR, kind="stable")[: n_best * V]:
        path = [target]
        j = int(allP[b])
        for lay in range(int(allL[b]), -1, -1):
            par, nds = layers[lay]
            path.append(int(nds[j]))
            j = int(par[j])
        p = np.array(path[::-1], dtype=np.int64)
        key = p.tobytes()
        if key not in seen:
            seen.add(key)
            out.append((float(allR[b]), p))
            if len(out) >= n_best:
                break
    return out


def _route_value(dr: _Drone, val: _Values, loc: IntArray) -> float:
    """Marginal value of a local route (same formula as the beam)."""
    if loc.shape[0] < 2:
        return 0.0
    nd = loc[:-1]
    ci = np.argmax(loc[1:, None] == dr.head[nd], axis=1)
    F = val.tab[nd, ci]
    return float(_gain(F, dr.t0 + np.cumsum(F[:, 0])).sum())


@dataclass
class _Cand:
    """A candidate route of one drone: global nodes, segments and their scan times."""

    route: IntArray
    segs: IntArray
    t_abs: FloatArray


def _cand(dr: _Drone, loc: IntArray) -> _Cand:
    """Candidate record of a local route (segments in flight order, absolute times)."""
    if loc.shape[0] < 2:
        return _Cand(dr.nodes[loc], np.empty(0, dtype=np.int64), np.empty(0))
    nd = loc[:-1]
    ci = np.argmax(loc[1:, None] == dr.head[nd], axis=1)
    return _Cand(dr.nodes[loc], dr.seg[nd, ci], dr.t0 + np.cumsum(dr.tau[nd, ci]))


def _plan_drone(
    dr: _Drone, val: _Values, current: IntArray, cfg: FastSettings, factors: tuple[float, ...], n_best: int
) -> tuple[IntArray, list[IntArray]]:
    """Best local route found for one drone given the others' scans (marginal value).

    Returns the best route (never worse than ``current``) and the runners-up of the
    beam passes (local routes, for the candidate pools).
    """
    best_loc = current
    best_v = _route_value(dr, val, current)
    # Opportunity cost of flight time: factors × the value density of the best
    # route so far (the current one: a re-plan starts from a good estimate).
    rhos = np.asarray(factors) * (max(best_v, 0.0) / max(dr.budget, 1e-9))
    res = _beam(dr, val, rhos, cfg.width, cfg.cap, n_best)
    extras = [r for _, r in res]
    if res and res[0][0] > best_v + 1e-9:
        best_loc = res[0][1]
    return best_loc, extras


def _scan_times(t_fixed: FloatArray, cands: list[_Cand | None], skip: int = -1) -> FloatArray:
    """Earliest scan per segment by the fixed drones (``t_fixed``) and every planned
    drone but ``skip`` (``None`` = no route)."""
    first = t_fixed.copy()
    for k, c in enumerate(cands):
        if k != skip and c is not None and c.segs.size:
            np.minimum.at(first, c.segs, c.t_abs)
    return first


def _joint_value(inst: PlanningInstance, t_fixed: FloatArray, cands: list[_Cand]) -> float:
    """Cluster reward (fixed drones included) of candidate routes, on cached times."""
    t = _scan_times(t_fixed, list(cands))
    seen = np.flatnonzero(np.isfinite(t))
    return float(inst.info.reward_at(seen, t[seen], inst.last_visit).sum())


class _Search:
    """State of one fast solve: pruned graphs, memo of re-plans, candidate pools."""

    def __init__(
        self, inst: PlanningInstance, cfg: FastSettings, t_fixed: FloatArray, deadline: float | None = None
    ) -> None:
        self.inst = inst
        self.deadline = deadline  # see _past_deadline
        self.longest_pass = 0.0
        self.cfg = cfg
        self.t_fixed = t_fixed
        self.K = len(inst.drones)
        self.preps = [_prepare(inst, k) for k in range(self.K)]
        self.shortest = [_cand(p, p.g2l[r]) for p, r in zip(self.preps, shortest_routes(inst), strict=True)]
        # memo: (drone, the others' scans it can see) -> route planned against them.
        self.memo: dict[tuple[int, bytes], _Cand] = {}
        self.kseg = [np.unique(p.seg) for p in self.preps]
        # pools: every distinct route the beams produced per drone (for pair moves).
        self.pools: list[dict[bytes, _Cand]] = [{} for _ in range(self.K)]
        self.rate = inst.info.rate
        self.beams = 0

    def _add(self, k: int, c: _Cand) -> None:
        self.pools[k].setdefault(c.route.tobytes(), c)

    def replan(self, k: int, cands: list[_Cand | None]) -> _Cand:
        """Drone ``k``'s best route against the others' routes in ``cands``."""
        t_other = _scan_times(self.t_fixed, cands, k)
        # The search sees the others only through their scan times on this drone's
        # kept segments: equal there, equal result (it is deterministic).
        key = (k, t_other[self.kseg[k]].tobytes())
        hit = self.memo.get(key)
        if hit is not None:
            return hit
        if self._past_deadline():
            return cands[k] or self.shortest[k]
        dr = self.preps[k]
        val = _values(self.inst, dr, t_other)
        cur = cands[k]
        # A first plan starts from the shortest path, whose value density is a poor
        # guess of the opportunity cost: it gets all factors; a re-plan starts from a
        # planned route and gets `replan_rho_factors`.
        factors = self.cfg.rho_factors
        if cur is None:
            cur = self.shortest[k]
        elif self.cfg.replan_rho_factors:
            factors = self.cfg.replan_rho_factors
        # The pools only feed moves of several drones: a lone drone needs the best only.
        n_best = self.cfg.pool if self.K > 1 else 1
        tp = time.perf_counter()
        loc, extras = _plan_drone(dr, val, dr.g2l[cur.route], self.cfg, factors, n_best)
        self.longest_pass = max(self.longest_pass, time.perf_counter() - tp)
        self.beams += 1
        best = _cand(dr, loc)
        self.memo[key] = best
        self._add(k, best)
        pool = self.pools[k]
        for e in extras:
            # Most runners-up are in the pool already: look them up before building.
            if dr.nodes[e].tobytes() not in pool:
                self._add(k, _cand(dr, e))
        return best

    def _past_deadline(self) -> bool:
        # Stop-at-deadline hook for the MILP's warm start only (plan() never passes a
        # deadline, so the fast planner itself never depends on wall time): past it,
        # every re-plan keeps the drone's current route and the search winds down. A
        # pass is not started if the longest one so far would not end before it.
        return self.deadline is not None and time.perf_counter() + self.longest_pass >= self.deadline

    def sequential(self, order: list[int]) -> list[_Cand]:
        """Plan drones in ``order``, each against those planned before it."""
        cands: list[_Cand | None] = [None] * self.K
        for k in order:
            cands[k] = self.replan(k, cands)
        return [c or self.shortest[k] for k, c in enumerate(cands)]

    def ascent(self, cands: list[_Cand], order: list[int]) -> tuple[list[_Cand], float]:
        """Re-plan each drone against all others until a round gives no gain."""
        total = _joint_value(self.inst, self.t_fixed, cands)
        for _ in range(self.cfg.max_rounds if self.K > 1 else 0):
            gained = False
            for k in order:
                new = self.replan(k, list(cands))
                if np.array_equal(new.route, cands[k].route):
                    continue
                trial = list(cands)
                trial[k] = new
                v = _joint_value(self.inst, self.t_fixed, trial)
                # Strict gain only, so the ascent terminates.
                if v > total + 1e-9 * max(1.0, abs(total)):
                    cands, total, gained = trial, v, True
            if not gained:
                break
        return cands, total

    def polish(self, cands: list[_Cand], total: float, order: list[int]) -> tuple[list[_Cand], float]:
        """One more best response per drone with the wide ``polish_width`` beam.

        Kept where the cluster gains; the ascent then re-fits the others.
        """
        wide = replace(self.cfg, width=self.cfg.polish_width, cap=self.cfg.polish_cap)
        gained = False
        for k in order:
            dr = self.preps[k]
            val = _values(self.inst, dr, _scan_times(self.t_fixed, list(cands), k))
            n_best = wide.pool if self.K > 1 else 1
            loc, extras = _plan_drone(dr, val, dr.g2l[cands[k].route], wide, wide.rho_factors, n_best)
            self.beams += 1
            for e in extras:
                if dr.nodes[e].tobytes() not in self.pools[k]:
                    self._add(k, _cand(dr, e))
            trial = list(cands)
            trial[k] = _cand(dr, loc)
            v = _joint_value(self.inst, self.t_fixed, trial)
            if v > total + 1e-9 * max(1.0, abs(total)):
                cands, total, gained = trial, v, True
        if gained:
            cands, total = self.ascent(cands, order)
        return cands, total

    def kick(self, cands: list[_Cand], cfg: FastSettings) -> tuple[list[_Cand], float]:
        """Give the most constrained drone its favourite route, re-fit the others.

        The drone with the largest regret (value of its best route as if alone minus
        its marginal value now) gets its alone-optimal route; the others are then
        re-planned around it (coordinate ascent, then group moves).
        """
        regret = []
        for k in range(self.K):
            alone = float(self._marginals(list(self.pools[k].values()), self.t_fixed).max())
            t_o = _scan_times(self.t_fixed, list(cands), k)
            regret.append(alone - float(self._marginals([cands[k]], t_o)[0]))
        k = int(np.argmax(regret))
        trial = list(cands)
        trial[k] = self.replan(k, [None] * self.K)
        order = [j for j in range(self.K) if j != k] + [k]
        trial, total = self.ascent(trial, order)
        for _ in range(cfg.max_pair_rounds):
            trial, total, improved = self.group_move(trial, total, 2, cfg.pair_pool)
            if not improved:
                break
            trial, total = self.ascent(trial, order)
        return trial, total

    def _marginals(self, cs: list[_Cand], t_other: FloatArray) -> FloatArray:
        """Reward change of adding each candidate's scans to others at ``t_other``."""
        if not cs:
            return np.zeros(0)
        s = np.concatenate([c.segs for c in cs])
        t = np.concatenate([c.t_abs for c in cs])
        owner = np.repeat(np.arange(len(cs)), [c.segs.shape[0] for c in cs])
        info, lv = self.inst.info, self.inst.last_visit
        to = t_other[s]
        seen = np.isfinite(to)
        base = np.zeros(s.shape[0])
        base[seen] = info.reward_at(s[seen], to[seen], lv)
        gain = info.reward_at(s, np.minimum(t, to), lv) - base
        return np.bincount(owner, weights=gain, minlength=len(cs)).astype(np.float64)

    def _ranked(self, k: int, t_other: FloatArray, current: _Cand, n: int) -> list[_Cand]:
        """Drone ``k``'s pool, best first by marginal value against ``t_other``."""
        pool = list(self.pools[k].values())
        vals = self._marginals(pool, t_other)
        out = [pool[i] for i in np.argsort(-vals, kind="stable")[:n]]
        if not any(np.array_equal(c.route, current.route) for c in out):
            out.append(current)
        return out

    def group_move(
        self, cands: list[_Cand], total: float, size: int, n_pool: int
    ) -> tuple[list[_Cand], float, bool]:
        """Best joint change of ``size`` drones' routes among their pools (others fixed).

        Coordinate ascent changes one drone at a time and stalls where two (or three)
        drones must trade regions together; this tries every combination of pooled
        candidates of every group of ``size`` drones, each pool ranked by its value
        against the drones outside the group.
        """
        improved = False
        tol = 1e-9 * max(1.0, abs(total))
        for group in itertools.combinations(range(self.K), size):
            rest: list[_Cand | None] = [None if i in group else c for i, c in enumerate(cands)]
            t_o = _scan_times(self.t_fixed, rest)
            lists = [self._ranked(k, t_o, cands[k], n_pool) for k in group]
            v, pick = self._best_combo(lists, t_o)
            if v > self._best_combo([[cands[k]] for k in group], t_o)[0] + tol:
                trial = list(cands)
                for k, lst, i in zip(group, lists, pick, strict=True):
                    trial[k] = lst[i]
                tv = _joint_value(self.inst, self.t_fixed, trial)
                if tv > total + tol:
                    cands, total, improved = trial, tv, True
                    tol = 1e-9 * max(1.0, abs(total))
        return cands, total, improved

    def _best_combo(self, lists: list[list[_Cand]], t_o: FloatArray) -> tuple[float, tuple[int, ...]]:
        """Vectorised: reward of every combination (one candidate per list) on the
        segments they touch, with the others scanning at ``t_o``; the best."""
        segs = np.unique(np.concatenate([c.segs for lst in lists for c in lst]))
        if segs.size == 0:
            return 0.0, (0,) * len(lists)
        n = len(lists)
        tmin = np.broadcast_to(t_o[segs], (1,) * n + (segs.shape[0],))
        for d, lst in enumerate(lists):
            m = np.full((len(lst), segs.shape[0]), np.inf)
            for i, c in enumerate(lst):
                if c.segs.size:
                    m[i, np.searchsorted(segs, c.segs)] = c.t_abs
            shape = [1] * n + [segs.shape[0]]
            shape[d] = len(lst)
            tmin = np.minimum(tmin, m.reshape(shape))
        b = self.inst.last_visit[segs]
        # Eq. 1 inlined on purpose: broadcast over every combination of candidates at once.
        with np.errstate(invalid="ignore"):
            r = np.minimum(self.rate[segs] * np.maximum(tmin - b, 0.0), self.inst.info.r_max[segs])
        val = np.where(np.isfinite(tmin), r, 0.0).sum(axis=-1)
        pick = np.unravel_index(int(np.argmax(val)), val.shape)
        return float(val[pick]), tuple(int(i) for i in pick)


def _orders(K: int, n: int) -> list[list[int]]:
    """Drone orders of the sequential pass: as given, reversed, then rotations."""
    base = list(range(K))
    out = [base]
    for cand in [base[::-1]] + [base[r:] + base[:r] for r in range(1, K)]:
        if len(out) >= n:
            break
        if cand not in out:
            out.append(cand)
    return out


def fixed_scan_times(instance: PlanningInstance, fixed: Mapping[int, IntArray]) -> FloatArray:
    """Earliest scan per segment (global clock) of the fixed drones' routes."""
    net = instance.network
    first = np.full(net.n_segments, np.inf)
    for k, route in fixed.items():
        r = np.asarray(route, dtype=np.int64)
        if r.shape[0] < 2:
            continue
        arcs = net.arcs_between(r[:-1], r[1:])
        t0 = instance.t_now_s + instance.drones[k].offset_s
        np.minimum.at(first, arcs // 2, t0 + np.cumsum(net.arc_length_m[arcs]) / instance.speed_mps)
    return first


def solve_fast(
    instance: PlanningInstance,
    options: PlannerOptions = _DEFAULT_OPTIONS,
    settings: FastSettings | None = None,
    *,
    seed: int = 0,
    fixed: Mapping[int, IntArray] | None = None,
    deadline: float | None = None,
) -> PlanResult:
    """Plan a cluster with the fast heuristic.

    Parameters
    ----------
    instance
        The cluster. Every drone not in ``fixed`` must need planning (origin ≠
        destination, the destination reachable within the budget), as
        :func:`fleetwatch.planner.plan` guarantees.
    options
        Planner options: ``fast_effort`` chooses the tuning (the MILP settings are
        not used).
    settings
        Tuning that overrides ``options.fast_settings`` (benchmarks, tests).
    seed
        Unused: the fast planner is deterministic (kept for a uniform signature).
    fixed
        Drones (by index) whose route is given; their scans count like the others'
        (earliest scan), so the planned drones neither rescan what they will see
        first nor lose what they would see earlier.
    deadline
        ``time.perf_counter()`` value after which no new beam search starts (the
        routes found so far are returned). Only the MILP's warm start passes one, to
        stay within its time limit; without it the result does not depend on time.

    Returns
    -------
    PlanResult
        Status ``heuristic``, planner ``fast``, valid routes for every drone (fixed
        ones as given), ``objective`` = ``objective_planned`` = the evaluator's reward
        of the whole cluster (never below the shortest paths'), and diagnostics in
        ``extra``.
    """
    del seed
    cfg = settings or options.fast_settings
    t_wall, t_cpu = time.perf_counter(), time.process_time()
    fixed = dict(fixed or {})
    planned = [k for k in range(len(instance.drones)) if k not in fixed]
    sub = replace(instance, drones=[instance.drones[k] for k in planned])
    t_fixed = fixed_scan_times(instance, fixed)
    K = len(planned)
    search = _Search(sub, cfg, t_fixed, deadline)
    best = list(search.shortest)
    best_total = _joint_value(sub, t_fixed, best) if K else 0.0
    pair_moves = 0
    n_orders = {2: cfg.n_orders_k2, 3: cfg.n_orders_k3}.get(K, cfg.n_orders)
    for order in _orders(K, n_orders) if K else []:
        cands, total = search.ascent(search.sequential(order), order)
        for _ in range(cfg.max_pair_rounds if K > 1 else 0):
            cands, total, improved = search.group_move(cands, total, 2, cfg.pair_pool)
            if K == 3 and cfg.triple_pool > 0:
                # Three drones trading regions at once (K = 3 only: C(K, 3) groups of
                # triple_pool³ combinations get expensive beyond).
                cands, total, imp3 = search.group_move(cands, total, 3, cfg.triple_pool)
                improved |= imp3
            if not improved:
                break
            pair_moves += 1
            cands, total = search.ascent(cands, order)
        if total > best_total + 1e-9 * max(1.0, abs(best_total)):
            best, best_total = cands, total
    for _ in range(cfg.kicks if K > 1 else 0):
        cands, total = search.kick(best, cfg)
        if total > best_total + 1e-9 * max(1.0, abs(best_total)):
            best, best_total = cands, total
        else:
            break

    if K and cfg.polish_width > 0:
        cands, total = search.polish(best, best_total, list(range(K)))
        if total > best_total + 1e-9 * max(1.0, abs(best_total)):
            best, best_total = cands, total

    def full(planned_routes: list[IntArray]) -> list[IntArray]:
        out = [
            np.asarray(fixed[k], dtype=np.int64) if k in fixed else None for k in range(len(instance.drones))
        ]
        for j, k in enumerate(planned):
            out[k] = planned_routes[j]
        return [r for r in out if r is not None]

    mine = [c.route for c in best]
    shortest = [c.route for c in search.shortest]
    routes = full(mine)
    objective = evaluate_routes(instance, routes)
    sp_routes = full(shortest)
    sp_value = evaluate_routes(instance, sp_routes)
    if not all(c.ok for c in validate_routes(sub, mine)) or objective < sp_value:
        # Never worse than (and never less valid than) the shortest paths.
        routes, objective = sp_routes, sp_value
    return PlanResult(
        routes=routes,
        status=RouteStatus.HEURISTIC,
        planner="fast",
        objective=objective,
        objective_planned=objective,
        wall_s=time.perf_counter() - t_wall,
        cpu_s=time.process_time() - t_cpu,
        extra={
            "shortest_objective": sp_value,
            "internal_objective": best_total,
            "replans": len(search.memo),
            "beam_passes": search.beams,
            "pair_moves": pair_moves,
            "kept_nodes": [int(p.nodes.shape[0]) for p in search.preps],
            "fixed_drones": sorted(fixed),
            "stopped_at_deadline": search._past_deadline(),
        },
    )
