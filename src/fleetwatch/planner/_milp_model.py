"""Array construction of the paper's MILP (eq. 2a–2j) for HiGHS.

Private helper of :mod:`fleetwatch.planner.milp`; the model is documented in
``docs/planner.md``. Everything is built from numpy arrays into one sparse matrix
(COO triplets → CSC); there is no loop over variables, only over the drones of the
cluster (a handful).

Variables (columns), per drone ``k`` on its own pruned arcs and nodes, then per
modelled segment ``s``:

- ``x[a,k]`` binary, arc ``a`` flown by drone ``k`` (only arcs inside ``k``'s ellipse);
- ``t[i,k]`` continuous arrival time at node ``i`` relative to ``T_curr``, bounded by
  ``[Δt + d(O',i)/v, Δt + B − d(i,D)/v]``; ``t[O',k] = Δt`` (2d) and the upper bound
  at ``D`` is the budget constraint (2f);
- ``y[s]`` binary coverage; ``R[s]`` reward in ``[0, R^best_s]``; ``t_scan[s]`` for the
  segments whose reward depends on the scan time. On a segment whose every possible
  scan is saturated, ``R[s] = R^max_s · y[s]`` exactly, so ``R`` and ``t_scan`` are
  substituted out (the objective weighs ``y[s]`` by ``R^max_s``).

A drone whose route is given (``fixed``: no slack, over budget) keeps its columns on
its route's arcs only, with ``x = 1`` and fixed arrival times, so the objective and the
bound are always the whole cluster's.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from scipy import sparse

from fleetwatch.planner._ellipse import ELLIPSE_TOL_S, ellipse
from fleetwatch.planner.instance import PlanningInstance
from fleetwatch.planner.options import MilpSettings

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]

_DEFAULT_SETTINGS = MilpSettings()


@dataclass
class DroneBlock:
    """Columns of one drone: its kept arcs and nodes (a fixed drone: its route's)."""

    drone: int  # index of the drone in the instance
    fixed: bool  # route given: x = 1 on its arcs, arrival times fixed
    arcs: IntArray  # global arc indices kept for this drone
    x_col: int  # first x column
    nodes: IntArray  # global node indices kept
    t_col: int  # first t column
    z_col: int  # first z column (arc-time flow; -1 without it)
    node_local: IntArray  # global node -> local index (-1 if pruned)
    t_lb: FloatArray  # per kept node
    t_ub: FloatArray
    offset_s: float
    budget_s: float
    origin: int
    destination: int


@dataclass
class MilpModel:
    """The assembled model and the maps needed to read a solution back."""

    n_cols: int
    n_rows: int
    cost: FloatArray
    col_lb: FloatArray
    col_ub: FloatArray
    integer: BoolArray
    matrix: sparse.csc_matrix
    row_lb: FloatArray
    row_ub: FloatArray
    drones: list[DroneBlock]
    segs: IntArray  # modelled segments
    y_col: int
    timed: BoolArray  # per modelled segment: has R and t_scan columns
    r_col: IntArray  # per modelled segment: R column (-1 if substituted)
    ts_col: IntArray  # per modelled segment: t_scan column (-1 if substituted)
    ts_lb: FloatArray
    ts_ub: FloatArray
    r_best: FloatArray
    dropped_segments: int = 0
    info: dict[str, float] = field(default_factory=dict)


class _Rows:
    """Accumulates constraint rows as COO triplets."""

    def __init__(self) -> None:
        self.n = 0
        self.r: list[IntArray] = []
        self.c: list[IntArray] = []
        self.v: list[FloatArray] = []
        self.lb: list[FloatArray] = []
        self.ub: list[FloatArray] = []

    def add(
        self,
        n_new: int,
        rows: IntArray,
        cols: IntArray,
        vals: FloatArray,
        lb: FloatArray | float,
        ub: FloatArray | float,
    ) -> None:
        """Add ``n_new`` rows; ``rows`` are local (0..n_new-1)."""
        if n_new == 0:
            return
        self.r.append(np.asarray(rows, dtype=np.int64) + self.n)
        self.c.append(np.asarray(cols, dtype=np.int64))
        self.v.append(np.asarray(vals, dtype=np.float64))
        self.lb.append(np.broadcast_to(np.asarray(lb, dtype=np.float64), (n_new,)).copy())
        self.ub.append(np.broadcast_to(np.asarray(ub, dtype=np.float64), (n_new,)).copy())
        self.n += n_new


def prune(inst: PlanningInstance, k: int) -> tuple[IntArray, IntArray, FloatArray, FloatArray]:
    """Ellipse of drone ``k`` (:func:`fleetwatch.planner._ellipse.ellipse`): kept arcs,
    the nodes they touch, and the node distances from ``O'`` and to ``D`` in seconds."""
    arcs, d_o, d_d = ellipse(inst, k)
    net = inst.network
    nodes = np.union1d(net.arc_tail[arcs], net.arc_head[arcs]).astype(np.int64)
    return arcs, nodes, d_o, d_d


def _fixed_block(
    inst: PlanningInstance, k: int, route: IntArray
) -> tuple[IntArray, IntArray, FloatArray, float]:
    """Arcs (sorted), nodes (sorted), arrival times per node and flown time of a fixed route."""
    net = inst.network
    d = inst.drones[k]
    r = np.asarray(route, dtype=np.int64)
    arcs = net.arcs_between(r[:-1], r[1:])
    arrive = d.offset_s + np.concatenate([[0.0], np.cumsum(net.arc_length_m[arcs]) / inst.speed_mps])
    order = np.argsort(r)
    return np.sort(arcs), r[order], arrive[order], float(arrive[-1] - d.offset_s)


def build_model(
    inst: PlanningInstance,
    timing: str,
    settings: MilpSettings = _DEFAULT_SETTINGS,
    *,
    fixed: Mapping[int, IntArray] | None = None,
) -> MilpModel:
    """Assemble the MILP of ``inst``.

    Parameters
    ----------
    inst
        The cluster. Every drone not in ``fixed`` must have ``origin != destination``
        and a shortest path within its budget (a non-empty ellipse).
    timing
        ``paper`` (one-sided time propagation, 2e) or ``exact`` (also
        ``t_j ≤ t_i + τ + M(1 − x)``).
    settings
        Formulation switches: ``time_flow`` adds the arc-time flow extension
        (``z[a,k]`` = arrival time at ``a``'s head if ``a`` is flown, else 0) and the
        reward rows written with it, ``tf_arc_lower`` its per-arc lower rows,
        ``scan_pair_rows`` one earliest-scan row per segment and drone (exact
        timing); see ``docs/planner.md``.
    fixed
        Drones (by index) whose route is given: they stay in the model with ``x = 1``
        on their route's arcs and fixed arrival times (no other arc), so their scans
        enter the earliest-scan rows and the objective like everyone's. A fixed route
        without arcs (at the destination, unreachable) has no columns.

    Returns
    -------
    MilpModel
    """
    fixed = dict(fixed or {})
    time_flow = settings.time_flow
    net = inst.network
    speed = inst.speed_mps
    tau_all = net.arc_length_m / speed
    n_arcs = net.n_arcs

    blocks: list[DroneBlock] = []
    col = 0
    for k, d in enumerate(inst.drones):
        budget = d.budget_s
        if k in fixed:
            if np.asarray(fixed[k]).shape[0] < 2:
                continue
            arcs, nodes, t_lb, budget = _fixed_block(inst, k, fixed[k])
            t_ub = t_lb.copy()
        else:
            arcs, nodes, d_o, d_d = prune(inst, k)
            t_lb = d.offset_s + d_o[nodes]
            t_ub = d.offset_s + d.budget_s - d_d[nodes]
            t_ub = np.maximum(t_ub, t_lb)  # guards rounding at tight nodes
            t_lb[nodes == d.origin] = d.offset_s
            t_ub[nodes == d.origin] = d.offset_s
        local = np.full(net.n_nodes, -1, dtype=np.int64)
        local[nodes] = np.arange(nodes.shape[0])
        blocks.append(
            DroneBlock(
                drone=k,
                fixed=k in fixed,
                arcs=arcs,
                x_col=col,
                nodes=nodes,
                t_col=col + arcs.shape[0],
                z_col=col + arcs.shape[0] + nodes.shape[0] if time_flow else -1,
                node_local=local,
                t_lb=t_lb,
                t_ub=t_ub,
                offset_s=d.offset_s,
                budget_s=budget,
                origin=d.origin,
                destination=d.destination,
            )
        )
        col += arcs.shape[0] + nodes.shape[0] + (arcs.shape[0] if time_flow else 0)

    # ---------------------------------------------------------------- segments
    # Per (drone, kept arc): the earliest and latest possible scan time of its segment.
    all_arc = np.concatenate([b.arcs for b in blocks])
    all_k = np.concatenate([np.full(b.arcs.shape[0], k) for k, b in enumerate(blocks)])
    head_lb = np.concatenate([b.t_lb[b.node_local[net.arc_head[b.arcs]]] for b in blocks])
    head_ub = np.concatenate([b.t_ub[b.node_local[net.arc_head[b.arcs]]] for b in blocks])
    all_seg = all_arc // 2
    n_seg = net.n_segments
    seg_lo = np.full(n_seg, np.inf)
    seg_hi = np.full(n_seg, -np.inf)
    np.minimum.at(seg_lo, all_seg, head_lb)
    np.maximum.at(seg_hi, all_seg, head_ub)
    rate = inst.info.rate
    r_max = inst.info.r_max
    age_off = inst.t_now_s - inst.last_visit  # reward = rate · (age_off + t_scan)
    best = np.zeros(n_seg)
    reach = np.flatnonzero(np.isfinite(seg_hi))
    best[reach] = inst.info.reward_at(reach, inst.t_now_s + seg_hi[reach], inst.last_visit)
    candidate = np.isfinite(seg_hi) & (best > 1e-9)
    segs = np.flatnonzero(candidate).astype(np.int64)
    dropped = int(np.isfinite(seg_hi).sum() - segs.shape[0])
    n_s = segs.shape[0]
    s_local = np.full(n_seg, -1, dtype=np.int64)
    s_local[segs] = np.arange(n_s)
    r_best = best[segs]
    rate_s = rate[segs]
    # Saturated for sure: even the earliest possible scan earns R^max.
    saturated = rate_s * (age_off[segs] + seg_lo[segs]) >= r_max[segs] - 1e-9
    timed = ~saturated
    y_col = col
    col += n_s
    n_timed = int(timed.sum())
    r_col = np.full(n_s, -1, dtype=np.int64)
    ts_col = np.full(n_s, -1, dtype=np.int64)
    r_col[timed] = col + np.arange(n_timed)
    col += n_timed
    ts_col[timed] = col + np.arange(n_timed)
    col += n_timed
    n_cols = col

    # Latest useful scan time: beyond saturation a later scan earns nothing more.
    with np.errstate(divide="ignore", invalid="ignore"):
        t_sat = np.where(rate_s > 0, r_max[segs] / np.where(rate_s > 0, rate_s, 1.0), np.inf) - age_off[segs]
    ts_lb = seg_lo[segs]
    ts_ub = np.maximum(np.minimum(seg_hi[segs], t_sat), ts_lb)

    # ---------------------------------------------------------------- columns
    cost = np.zeros(n_cols)
    col_lb = np.zeros(n_cols)
    col_ub = np.ones(n_cols)
    integer = np.zeros(n_cols, dtype=bool)
    for b in blocks:
        xs = slice(b.x_col, b.x_col + b.arcs.shape[0])
        integer[xs] = True
        if b.fixed:
            col_lb[xs] = 1.0
        ts = slice(b.t_col, b.t_col + b.nodes.shape[0])
        col_lb[ts] = b.t_lb
        col_ub[ts] = b.t_ub
        if b.z_col >= 0:
            zs = slice(b.z_col, b.z_col + b.arcs.shape[0])
            hz = b.node_local[net.arc_head[b.arcs]]
            col_ub[zs] = b.t_ub[hz] - b.t_lb[hz]
    integer[y_col : y_col + n_s] = True
    cost[y_col : y_col + n_s] = np.where(saturated, r_max[segs], 0.0)
    cost[r_col[timed]] = 1.0
    col_lb[r_col[timed]] = 0.0
    col_ub[r_col[timed]] = r_best[timed]
    col_lb[ts_col[timed]] = ts_lb[timed]
    col_ub[ts_col[timed]] = ts_ub[timed]

    rows = _Rows()
    for b in blocks:
        na, nn = b.arcs.shape[0], b.nodes.shape[0]
        xc = b.x_col + np.arange(na)
        tl = b.node_local[net.arc_tail[b.arcs]]
        hl = b.node_local[net.arc_head[b.arcs]]
        tau = tau_all[b.arcs]
        # (2a–2c) flow conservation: out − in = +1 at O', −1 at D, 0 elsewhere.
        rhs = np.zeros(nn)
        rhs[b.node_local[b.origin]] = 1.0
        rhs[b.node_local[b.destination]] = -1.0
        rows.add(
            nn,
            np.concatenate([tl, hl]),
            np.concatenate([xc, xc]),
            np.concatenate([np.ones(na), -np.ones(na)]),
            rhs,
            rhs,
        )
        # Valid inequality: in-degree ≤ 1 (a simple path enters a node at most once).
        rows.add(nn, hl, xc, np.ones(na), -np.inf, 1.0)
        # Valid inequality: no immediate U-turn, x(i→j) + x(j→i) ≤ 1.
        seg_of = b.arcs // 2
        uniq, cnt = np.unique(seg_of, return_counts=True)
        both = uniq[cnt == 2]
        if both.size:
            pos = np.searchsorted(seg_of, both)  # arcs are sorted: 2s then 2s+1
            n_b = both.shape[0]
            rows.add(
                n_b,
                np.concatenate([np.arange(n_b), np.arange(n_b)]),
                np.concatenate([xc[pos], xc[pos + 1]]),
                np.ones(2 * n_b),
                -np.inf,
                1.0,
            )
            # Valid inequality (subtour elimination on the two ends S = {u, v}):
            # x(u→v) + x(v→u) ≤ in(v) and ≤ in(u) — a path that flies the segment both
            # ways must have entered it from elsewhere. It removes the LP's favourite
            # fractional structure, half a unit of flow circling on one segment.
            for end in (net.seg_u[both], net.seg_v[both]):
                ok = end != b.origin  # no arc enters O'; the U-turn row covers it
                e_loc = b.node_local[end[ok]]
                p_ok = pos[ok]
                n_e = int(ok.sum())
                # in(v): all kept arcs into v, gathered through a CSR over heads.
                order = np.argsort(hl, kind="stable")
                starts = np.searchsorted(hl[order], np.arange(nn + 1))
                cnt_in = starts[e_loc + 1] - starts[e_loc]
                rep = np.repeat(np.arange(n_e), cnt_in)
                within = np.arange(int(cnt_in.sum())) - np.repeat(np.cumsum(cnt_in) - cnt_in, cnt_in)
                in_cols = xc[order[starts[e_loc][rep] + within]]
                rows.add(
                    n_e,
                    np.concatenate([np.arange(n_e), np.arange(n_e), rep]),
                    np.concatenate([xc[p_ok], xc[p_ok + 1], in_cols]),
                    np.concatenate([np.ones(2 * n_e), -np.ones(rep.shape[0])]),
                    -np.inf,
                    0.0,
                )
        # Valid inequality: path-length knapsack Σ τ x ≤ B.
        rows.add(1, np.zeros(na, dtype=np.int64), xc, tau, -np.inf, b.budget_s + ELLIPSE_TOL_S)
        # (2e) time propagation with a per-arc big-M from the node time bounds:
        # t_j − t_i − M x ≥ τ − M,  M = ub_i + τ − lb_j.
        tcol_i = b.t_col + tl
        tcol_j = b.t_col + hl
        m_lo = np.maximum(b.t_ub[tl] + tau - b.t_lb[hl], 0.0)
        ar = np.arange(na)
        rows.add(
            na,
            np.concatenate([ar, ar, ar]),
            np.concatenate([tcol_j, tcol_i, xc]),
            np.concatenate([np.ones(na), -np.ones(na), -m_lo]),
            tau - m_lo,
            np.inf,
        )
        if timing == "exact":
            # t_j − t_i + M' x ≤ τ + M',  M' = ub_j − lb_i − τ.
            m_hi = np.maximum(b.t_ub[hl] - b.t_lb[tl] - tau, 0.0)
            rows.add(
                na,
                np.concatenate([ar, ar, ar]),
                np.concatenate([tcol_j, tcol_i, xc]),
                np.concatenate([np.ones(na), -np.ones(na), m_hi]),
                -np.inf,
                tau + m_hi,
            )
        if b.z_col >= 0:
            # Arc-time flow (extended formulation, valid for every feasible route):
            # z[a] = t_head(a) when a is flown, else 0, so lb_j x ≤ z ≤ ub_j x, and at
            # every node but D the time flowing out exceeds the time flowing in by the
            # flown arc time (equal under exact timing, ≥ under the paper's one-sided
            # timing, which allows waiting). Summed over any cycle this is
            # contradictory, so the LP cannot fly fractional cycles — unlike the big-M
            # rows (2e), whose relaxation barely restricts them.
            zc = b.z_col + np.arange(na)
            # Written in the lateness z' = z − lb_j x ∈ [0, (ub_j − lb_j) x] (small,
            # well-scaled numbers): Σ_out z' − Σ_in z' − Σ_out w x (=, ≥) 0 with the
            # arc's waste w = lb_i + τ − lb_j ≥ 0 (0 on shortest-path-tree arcs).
            slack = b.t_ub[hl] - b.t_lb[hl]
            rows.add(
                na,
                np.concatenate([ar, ar]),
                np.concatenate([zc, xc]),
                np.concatenate([np.ones(na), -slack]),
                -np.inf,
                0.0,
            )
            waste = np.maximum(b.t_lb[tl] + tau - b.t_lb[hl], 0.0)
            if settings.tf_arc_lower:
                # Per arc, z' ≥ w x: arriving at j via i cannot beat lb_i + τ.
                pos_w = np.flatnonzero(waste > 1e-9)
                n_w = pos_w.shape[0]
                rows.add(
                    n_w,
                    np.concatenate([np.arange(n_w), np.arange(n_w)]),
                    np.concatenate([zc[pos_w], xc[pos_w]]),
                    np.concatenate([np.ones(n_w), -waste[pos_w]]),
                    0.0,
                    np.inf,
                )
            d_loc = b.node_local[b.destination]
            row_of = np.arange(nn) - (np.arange(nn) > d_loc)  # skip D's row
            keep_t = tl != d_loc  # (no arc leaves D anyway)
            keep_h = hl != d_loc
            rows.add(
                nn - 1,
                np.concatenate([row_of[tl[keep_t]], row_of[hl[keep_h]], row_of[tl[keep_t]]]),
                np.concatenate([zc[keep_t], zc[keep_h], xc[keep_t]]),
                np.concatenate([np.ones(int(keep_t.sum())), -np.ones(int(keep_h.sum())), -waste[keep_t]]),
                0.0,
                0.0 if timing == "exact" else np.inf,
            )

    # (2g) coverage per undirected segment: Σ_k Σ_{a ∈ s} x[a,k] − y[s] ≥ 0.
    sl = s_local[all_seg]
    in_model = sl >= 0
    x_cols_all = np.concatenate([b.x_col + np.arange(b.arcs.shape[0]) for b in blocks])
    rows.add(
        n_s,
        np.concatenate([sl[in_model], np.arange(n_s)]),
        np.concatenate([x_cols_all[in_model], y_col + np.arange(n_s)]),
        np.concatenate([np.ones(int(in_model.sum())), -np.ones(n_s)]),
        0.0,
        np.inf,
    )
    # (2h) earliest scan: t_scan[s] − t[j,k] + M x[a,k] ≤ M,  M = ub(t_scan) − lb(t_j).
    tm = in_model.copy()
    tm[in_model] = timed[sl[in_model]]
    paired = np.zeros(tm.shape[0], dtype=bool)
    if timing == "exact" and settings.scan_pair_rows and tm.shape[0] > 1:
        # Exact timing, both directions of a segment kept for the same drone: one row
        #   t_scan ≤ t_u + τ x[u→v] + M (1 − x[u→v] − x[v→u]),  M = ub(t_scan) − lb(t_u),
        # i.e. t_scan ≤ t_v (= t_u + τ) if u→v is flown, ≤ t_u if v→u is flown (no
        # U-turn: at most one), ≤ ub(t_scan) otherwise. The M term vanishes as soon as
        # the LP flies the segment in either direction, which the two per-arc rows do not.
        p0 = np.flatnonzero(
            tm[:-1]
            & tm[1:]
            & (all_arc[:-1] % 2 == 0)
            & (all_arc[1:] == all_arc[:-1] + 1)
            & (all_k[:-1] == all_k[1:])
        )
        tail_col = np.concatenate([b.t_col + b.node_local[net.arc_tail[b.arcs]] for b in blocks])
        tail_lb = np.concatenate([b.t_lb[b.node_local[net.arc_tail[b.arcs]]] for b in blocks])
        m_pair = ts_ub[sl[p0]] - tail_lb[p0]
        paired[p0] = True
        paired[p0 + 1] = True
        p0 = p0[m_pair > 1e-9]  # else ub(t_scan) ≤ lb(t_u) and the row is redundant
        m_pair = m_pair[m_pair > 1e-9]
        n_p = p0.shape[0]
        ar = np.arange(n_p)
        tau_p = tau_all[all_arc[p0]]
        rows.add(
            n_p,
            np.concatenate([ar, ar, ar, ar]),
            np.concatenate([ts_col[sl[p0]], tail_col[p0], x_cols_all[p0], x_cols_all[p0 + 1]]),
            np.concatenate([np.ones(n_p), -np.ones(n_p), m_pair - tau_p, m_pair]),
            -np.inf,
            m_pair,
        )
    m_scan = ts_ub[sl[tm]] - head_lb[tm]
    need = (m_scan > 1e-9) & ~paired[tm]  # otherwise t_scan ≤ t_j holds for any t_j
    idx = np.flatnonzero(tm)[need]
    m_scan = m_scan[need]
    tj_col = np.concatenate([b.t_col + b.node_local[net.arc_head[b.arcs]] for b in blocks])[idx]
    n_h = idx.shape[0]
    ar = np.arange(n_h)
    rows.add(
        n_h,
        np.concatenate([ar, ar, ar]),
        np.concatenate([ts_col[sl[idx]], tj_col, x_cols_all[idx]]),
        np.concatenate([np.ones(n_h), -np.ones(n_h), m_scan]),
        -np.inf,
        m_scan,
    )
    # (2i) reward: R ≤ βω (T_curr + t_scan − B) + c (1 − y), with c ≥ 0 just large
    # enough that R = 0 stays feasible when y = 0 even if the belief lies in the future.
    ti = np.flatnonzero(timed)
    rs = rate_s[ti]
    ao = age_off[segs[ti]]
    c = np.maximum(0.0, -rs * (ao + ts_lb[ti]))
    n_t = ti.shape[0]
    ar = np.arange(n_t)
    rows.add(
        n_t,
        np.concatenate([ar, ar, ar]),
        np.concatenate([r_col[ti], ts_col[ti], y_col + ti]),
        np.concatenate([np.ones(n_t), -rs, c]),
        -np.inf,
        rs * ao + c,
    )
    # (2j) saturation, tightened: R ≤ R^best y with R^best = the best reachable reward.
    rows.add(
        n_t,
        np.concatenate([ar, ar]),
        np.concatenate([r_col[ti], y_col + ti]),
        np.concatenate([np.ones(n_t), -r_best[ti]]),
        -np.inf,
        0.0,
    )
    # Valid inequality: R[s] ≤ Σ_{k,a∈s} r[a,k] x[a,k], r[a,k] = the best reward drone
    # k can earn on s via a (latest arrival at a's head); stronger than R ≤ R^best y
    # where some arcs can only be flown early.
    r_arc = inst.info.reward_at(all_seg, inst.t_now_s + head_ub, inst.last_visit)
    weak = np.zeros(n_s, dtype=bool)
    np.logical_or.at(weak, sl[tm], r_arc[tm] < r_best[sl[tm]] - 1e-9)
    wt = weak & timed
    sel = tm.copy()
    sel[tm] = wt[sl[tm]]
    wl = np.full(n_s, -1, dtype=np.int64)
    n_w = int(wt.sum())
    wl[wt] = np.arange(n_w)
    rows.add(
        n_w,
        np.concatenate([wl[sl[sel]], np.arange(n_w)]),
        np.concatenate([x_cols_all[sel], r_col[wt]]),
        np.concatenate([-r_arc[sel], np.ones(n_w)]),
        -np.inf,
        0.0,
    )

    if blocks[0].z_col >= 0:
        # Reward through the arc-time flow: R[s] ≤ Σ_{k,a∈s} (βω (T_curr − B + z[a,k]) +
        # c[a,k] x[a,k]) with z = z' + lb_j x — exact for one visitor;
        # c = max(0, −βω(T_curr − B + lb_j)) keeps each flown arc's term ≥ 0 where the
        # belief lies in the future.
        z_cols_all = np.concatenate([b.z_col + np.arange(b.arcs.shape[0]) for b in blocks])
        seg_t = tm  # arcs of timed, modelled segments
        tl_rows = np.full(n_s, -1, dtype=np.int64)
        n_tt = int(timed.sum())
        tl_rows[timed] = np.arange(n_tt)
        rr = tl_rows[sl[seg_t]]
        rate_a = rate[all_seg[seg_t]]
        base_a = rate_a * age_off[all_seg[seg_t]]
        c_a = np.maximum(0.0, -(base_a + rate_a * head_lb[seg_t]))
        rows.add(
            n_tt,
            np.concatenate([np.arange(n_tt), rr, rr]),
            np.concatenate([r_col[timed], x_cols_all[seg_t], z_cols_all[seg_t]]),
            np.concatenate([np.ones(n_tt), -(base_a + rate_a * head_lb[seg_t] + c_a), -rate_a]),
            -np.inf,
            0.0,
        )

    r_all = np.concatenate(rows.r) if rows.r else np.empty(0, dtype=np.int64)
    c_all = np.concatenate(rows.c) if rows.c else np.empty(0, dtype=np.int64)
    v_all = np.concatenate(rows.v) if rows.v else np.empty(0)
    matrix = sparse.csc_matrix((v_all, (r_all, c_all)), shape=(rows.n, n_cols))
    matrix.sum_duplicates()
    matrix.eliminate_zeros()
    matrix.sort_indices()
    del n_arcs, all_k
    return MilpModel(
        n_cols=n_cols,
        n_rows=rows.n,
        cost=cost,
        col_lb=col_lb,
        col_ub=col_ub,
        integer=integer,
        matrix=matrix,
        row_lb=np.concatenate(rows.lb) if rows.lb else np.empty(0),
        row_ub=np.concatenate(rows.ub) if rows.ub else np.empty(0),
        drones=blocks,
        segs=segs,
        y_col=y_col,
        timed=timed,
        r_col=r_col,
        ts_col=ts_col,
        ts_lb=ts_lb,
        ts_ub=ts_ub,
        r_best=r_best,
        dropped_segments=dropped,
    )


def warm_start_vector(inst: PlanningInstance, model: MilpModel, routes: list[IntArray]) -> FloatArray | None:
    """Full column vector of ``routes`` (one per drone of ``inst``), or ``None`` if a
    route leaves its drone's ellipse (it cannot be expressed in the model)."""
    net = inst.network
    speed = inst.speed_mps
    x = np.zeros(model.n_cols)
    n_seg = net.n_segments
    first = np.full(n_seg, np.inf)
    for b in model.drones:
        route = np.asarray(routes[b.drone], dtype=np.int64)
        if route.shape[0] < 2 or route[0] != b.origin or route[-1] != b.destination:
            return None
        arcs = net.arcs_between(route[:-1], route[1:])
        if np.any(arcs < 0):
            return None
        pos = np.searchsorted(b.arcs, arcs)
        pos = np.minimum(pos, b.arcs.shape[0] - 1)
        if b.arcs.shape[0] == 0 or np.any(b.arcs[pos] != arcs):
            return None
        x[b.x_col + pos] = 1.0
        t_nodes = b.t_lb.copy()  # unvisited nodes: any time in bounds is feasible
        arrive = b.offset_s + np.concatenate([[0.0], np.cumsum(net.arc_length_m[arcs]) / speed])
        loc = b.node_local[route]
        if np.any(loc < 0):
            return None
        t_nodes[loc] = np.clip(arrive, b.t_lb[loc], b.t_ub[loc])
        x[b.t_col : b.t_col + b.nodes.shape[0]] = t_nodes
        np.minimum.at(first, arcs // 2, arrive[1:])
    segs = model.segs
    t_first = first[segs]
    seen = np.isfinite(t_first)
    reward = np.zeros(segs.shape[0])
    at = inst.info.reward_at(segs[seen], inst.t_now_s + t_first[seen], inst.last_visit)
    reward[seen] = np.minimum(model.r_best[seen], at)
    y = reward > 1e-9
    x[model.y_col : model.y_col + segs.shape[0]] = y
    ti = np.flatnonzero(model.timed)
    ts = np.where(np.isfinite(t_first[ti]), t_first[ti], model.ts_lb[ti])
    x[model.ts_col[ti]] = np.clip(ts, model.ts_lb[ti], model.ts_ub[ti])
    x[model.r_col[ti]] = np.where(y[ti], reward[ti], 0.0)
    return x
