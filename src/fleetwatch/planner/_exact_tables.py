"""Per-drone pruned graphs and completion-bound tables for the exact planner.

Private helper of :mod:`fleetwatch.planner.exact` (method: ``docs/planner.md``,
*The exact planner*).

For drone ``k`` with budget ``B`` and remaining budget ``r`` at the head of an arc
``a`` just flown, the arrival time there is known exactly: ``T0 + B − r``. The
completion bound ``U[a, m]`` is the best value a *walk* (a path that may revisit
nodes, but never turns straight back along the arc it came by) can still collect
from ``head(a)`` to ``D`` when ``r`` lies in the bucket ``[mδ, (m+1)δ)``; every gain
is taken at the latest arrival the bucket allows (values only grow with time) and a
transition by arc ``b`` may land in either of the two buckets ``r − τ_b`` can fall
into. Every simple path within the budget is such a walk, so ``U`` never
underestimates what a real completion earns: it is an upper bound, exact in time up
to one bucket, relaxed in elementarity and by at most one bucket of budget per arc.
Only the band of real states is stored per arc (``d(head, D) ≤ r ≤ B − d(O', head)``;
a transition from a real state always lands in the band), which also keeps the
relaxed walks out of unreachable states.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from fleetwatch.planner._ellipse import ELLIPSE_TOL_S, ellipse
from fleetwatch.planner.instance import PlanningInstance

__all__ = [
    "PRUNE_TOL_S",
    "BandTable",
    "DroneGraph",
    "bound_table",
    "drone_graph",
    "root_walk",
    "segment_value",
]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

PRUNE_TOL_S = ELLIPSE_TOL_S  # the planners' one budget slack (planner/_ellipse.py)
"""Budget tolerance (s) of pruning and of the search (the validator allows 1e-6 s)."""


@dataclass
class DroneGraph:
    """Drone ``k``'s ellipse: its kept arcs (local index = position in ``arcs``)."""

    k: int
    arcs: IntArray  # global arc ids
    tail: IntArray  # global nodes
    head: IntArray
    tau: FloatArray  # s
    seg: IntArray  # global segment of each arc
    rev: IntArray  # local index of the reverse arc, -1 if not kept
    to_d: FloatArray  # per global node: shortest time to D (s)
    from_o: FloatArray  # per global node: shortest time from O' (s)
    origin: int
    destination: int
    t0: float  # absolute time at the origin
    budget: float  # s


def drone_graph(inst: PlanningInstance, k: int) -> DroneGraph:
    """Ellipse pruning of drone ``k`` (the MILP's rule: docs/planner.md).

    Arc ``i → j`` is kept iff ``d(O', i) + τ_ij + d(j, D) ≤ B``, ``j ≠ O'`` and
    ``i ≠ D``: no route within the budget uses any other arc.
    """
    net = inst.network
    d = inst.drones[k]
    arcs, d_o, d_d = ellipse(inst, k)
    tau_all = net.arc_length_m / inst.speed_mps
    tail, head = net.arc_tail, net.arc_head
    local = np.full(net.n_arcs, -1, dtype=np.int64)
    local[arcs] = np.arange(arcs.shape[0])
    return DroneGraph(
        k=k,
        arcs=arcs,
        tail=tail[arcs].astype(np.int64),
        head=head[arcs].astype(np.int64),
        tau=tau_all[arcs],
        seg=(arcs // 2).astype(np.int64),
        rev=local[arcs ^ 1],
        to_d=d_d,
        from_o=d_o,
        origin=d.origin,
        destination=d.destination,
        t0=float(inst.t_now_s + d.offset_s),
        budget=float(d.budget_s),
    )


def segment_value(inst: PlanningInstance, segs: IntArray, t_abs: FloatArray) -> FloatArray:
    """Reward of scanning ``segs`` at absolute times ``t_abs`` (eq. 1, clipped at 0)."""
    info = inst.info
    age = np.maximum(t_abs - inst.last_visit[segs], 0.0)
    return np.minimum(info.beta[segs] * info.length_m[segs] * age, info.r_max[segs])


@dataclass
class BandTable:
    """Completion bounds of one drone, stored per arc over its reachable band only.

    ``values[a][j]`` bounds the walk value after arc ``a`` for remaining budget in
    bucket ``lo[a] + j``; buckets outside ``[lo[a], lo[a] + len(values[a]))`` hold no
    real state (below: ``D`` out of reach; above: ``head(a)`` not reachable that early).
    """

    delta_s: float
    lo: IntArray
    band: FloatArray  # (n_arcs, W), -inf padded
    width: IntArray  # used band length per arc

    def at(self, arcs: IntArray, r: FloatArray) -> FloatArray:
        """Bounds for arcs ``arcs`` with exact remaining budgets ``r`` (vectorised)."""
        m = (np.maximum(r + PRUNE_TOL_S, 0.0) / self.delta_s).astype(np.int64)
        j = np.clip(m - self.lo[arcs], 0, None)
        j = np.minimum(j, np.maximum(self.width[arcs] - 1, 0))
        return np.asarray(self.band[arcs, j], dtype=np.float64)


def bound_table(
    inst: PlanningInstance,
    g: DroneGraph,
    delta_s: float,
    penalty: FloatArray | None = None,
    t_other: FloatArray | None = None,
    clip: bool = False,
) -> BandTable:
    """Completion bounds ``U[a, m]`` of drone ``g`` (module docstring).

    Parameters
    ----------
    inst
        The instance (belief, β, ω, R^max).
    g
        The drone's pruned graph.
    delta_s
        Bucket width (s); must not exceed the shortest kept arc time, so every
        transition lowers the bucket.
    penalty
        Optional ``λ ≥ 0`` per global segment: where ``λ > 0`` gains become
        ``(value − λ)⁺`` (a Lagrangian price on segments several drones may scan).
    t_other
        Optional earliest scan time per global segment by drones that are fixed
        (``inf`` where none): gains become the exact marginal change
        ``R(min(t, t_o)) − R(t_o)``, still non-decreasing in ``t``.
    clip
        Clip negative marginal gains at 0 (needed when several searched drones may
        scan a segment a fixed drone scans: their negative changes do not add up).

    Returns
    -------
    BandTable
        ``-inf`` where ``D`` cannot be reached.
    """
    n_a = g.arcs.shape[0]
    n_m = int(np.floor(g.budget / delta_s)) + 1
    # Band of real states after arc a: to_d(head) ≤ r ≤ B − d(O', head).
    lo = np.floor(np.maximum(g.to_d[g.head] - 1e-6, 0.0) / delta_s).astype(np.int64)
    hi = np.minimum(np.floor((g.budget - g.from_o[g.head] + 1e-6) / delta_s).astype(np.int64), n_m - 1)
    hi = np.maximum(hi, lo)
    U = np.full((n_a, n_m), -np.inf)
    if n_a == 0:
        return BandTable(delta_s, lo, np.full((0, 1), -np.inf), np.zeros(0, dtype=np.int64))
    U[g.head == g.destination, :] = 0.0
    seg_pen = None if penalty is None else penalty[g.seg]
    t_o = None if t_other is None else t_other[g.seg]
    base_o = None
    if t_o is not None:
        fin = np.isfinite(t_o)
        base_o = np.zeros(n_a)
        base_o[fin] = segment_value(inst, g.seg[fin], t_o[fin])
    # Transitions a → b: tail(b) = head(a), b is not a's reverse.
    order = np.argsort(g.tail, kind="stable")
    starts = np.searchsorted(g.tail[order], g.head)
    ends = np.searchsorted(g.tail[order], g.head, side="right")
    cnt = ends - starts
    pa = np.repeat(np.arange(n_a), cnt)
    within = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    pb = order[np.repeat(starts, cnt) + within]
    ok = pb != g.rev[pa]
    pa, pb = pa[ok], pb[ok]
    if pa.size:
        q = g.tau[pb] / delta_s
        fl = np.floor(q).astype(np.int64)
        ce = np.ceil(q).astype(np.int64)
        if fl.min() < 1:
            raise ValueError("bucket width exceeds an arc time")
        step = int(fl.min())
        # Left padding of -inf columns: a transition below bucket 0 reads -inf.
        pad = int(ce.max())
        width = pad + n_m
        Up = np.full((n_a, width), -np.inf)
        Up[:, pad:] = U
        flat = Up.reshape(-1)
        lo_a, hi_a = lo[pa], hi[pa]
        for m0 in range(0, n_m, step):
            m1 = min(m0 + step, n_m)
            act = np.flatnonzero((lo_a < m1) & (hi_a >= m0))  # transitions whose band meets the block
            if act.size == 0:
                continue
            a_, b_ = pa[act], pb[act]
            mm = np.arange(m0, m1)
            rowb = b_ * width + pad
            cand = np.maximum(flat[(rowb - ce[act])[:, None] + mm], flat[(rowb - fl[act])[:, None] + mm])
            # Latest arrival at head(b) when r before b is in bucket m: T0 + B − mδ + τ_b.
            t_head = g.t0 + g.budget - mm[None, :] * delta_s + g.tau[b_][:, None]
            sb = g.seg[b_][:, None]
            if t_o is None or base_o is None:
                gain = segment_value(inst, sb, t_head)
            else:
                gain = segment_value(inst, sb, np.minimum(t_head, t_o[b_][:, None])) - base_o[b_][:, None]
                if clip:
                    gain = np.maximum(gain, 0.0)
            if seg_pen is not None:
                pen = seg_pen[b_][:, None]
                gain = np.where(pen > 0.0, np.maximum(gain - pen, 0.0), gain)
            cand += gain
            first = np.concatenate([[0], np.flatnonzero(a_[1:] != a_[:-1]) + 1])
            Up[a_[first], pad + m0 : pad + m1] = np.maximum.reduceat(cand, first, axis=0)
        U = Up[:, pad:]
    w = hi - lo + 1
    wmax = int(w.max())
    idx = np.minimum(lo[:, None] + np.arange(wmax)[None, :], n_m - 1)
    band = np.take_along_axis(U, idx, axis=1)
    band[np.arange(wmax)[None, :] >= w[:, None]] = -np.inf
    return BandTable(delta_s, lo, band, w)


def root_walk(
    inst: PlanningInstance,
    g: DroneGraph,
    U: BandTable,
    penalty: FloatArray | None = None,
) -> tuple[float, IntArray]:
    """The root bound of drone ``g`` and the segments of a walk attaining it (greedy
    on ``U``, exact times), with repeats; for the Lagrangian subgradient."""
    lim = PRUNE_TOL_S
    order = np.argsort(g.tail, kind="stable")
    tails = g.tail[order]
    node, a, r = g.origin, -1, g.budget
    segs: list[int] = []
    best_root = -np.inf
    for step in range(g.arcs.shape[0] + 1):
        lo, hi = np.searchsorted(tails, node), np.searchsorted(tails, node, side="right")
        cand = order[lo:hi]
        if a >= 0:
            cand = cand[cand != g.rev[a]]
        r2 = r - g.tau[cand]
        cand, r2 = cand[r2 + lim >= g.to_d[g.head[cand]]], r2[r2 + lim >= g.to_d[g.head[cand]]]
        if cand.size == 0:
            break
        t = g.t0 + g.budget - r2
        gain = segment_value(inst, g.seg[cand], t)
        if penalty is not None:
            pen = penalty[g.seg[cand]]
            gain = np.where(pen > 0.0, np.maximum(gain - pen, 0.0), gain)
        cont = np.where(g.head[cand] == g.destination, 0.0, U.at(cand, r2))
        tot = gain + cont
        i = int(np.argmax(tot))
        if step == 0:
            best_root = float(tot[i])
        if not np.isfinite(tot[i]):
            break
        b = int(cand[i])
        if penalty is None or penalty[g.seg[b]] <= 0.0 or gain[i] > 0.0:
            segs.append(int(g.seg[b]))
        node, a, r = int(g.head[b]), b, float(r2[i])
        if node == g.destination:
            break
    return best_root, np.asarray(segs, dtype=np.int64)
