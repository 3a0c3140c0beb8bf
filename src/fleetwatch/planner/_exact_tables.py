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
to one bucket and relaxed only in elementarity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from fleetwatch.planner.instance import PlanningInstance

__all__ = ["PRUNE_TOL_S", "DroneGraph", "bound_table", "drone_graph", "segment_value"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

PRUNE_TOL_S = 1e-7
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
    v = inst.speed_mps
    sp = net.shortest_paths
    d_o = sp.row_m(d.origin) / v
    d_d = sp.row_m(d.destination) / v
    tau_all = net.arc_length_m / v
    tail, head = net.arc_tail, net.arc_head
    keep = (d_o[tail] + tau_all + d_d[head] <= d.budget_s + PRUNE_TOL_S) & (head != d.origin)
    keep &= tail != d.destination
    arcs = np.flatnonzero(keep).astype(np.int64)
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


def bound_table(
    inst: PlanningInstance,
    g: DroneGraph,
    delta_s: float,
    penalty: FloatArray | None = None,
    t_other: FloatArray | None = None,
) -> FloatArray:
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
        Optional ``λ ≥ 0`` per global segment: gains become ``(value − λ)⁺``
        (a Lagrangian price on segments several drones may scan).
    t_other
        Optional earliest scan time per global segment by drones that are fixed
        (``inf`` where none): gains become the exact marginal change
        ``R(min(t, t_o)) − R(t_o)``, still non-decreasing in ``t``.

    Returns
    -------
    numpy.ndarray
        ``(n_arcs, M)`` with ``M = ⌊B/δ⌋ + 1``; ``-inf`` where ``D`` cannot be reached.
    """
    n_a = g.arcs.shape[0]
    n_m = int(np.floor(g.budget / delta_s)) + 1
    U = np.full((n_a, n_m), -np.inf)
    if n_a == 0:
        return U
    U[g.head == g.destination, :] = 0.0
    ms = np.arange(n_m, dtype=np.float64)
    # Latest arrival at head(b) when r before b is in bucket m: T0 + B − mδ + τ_b.
    t_head = g.t0 + g.budget - ms[None, :] * delta_s + g.tau[:, None]
    segs2 = np.broadcast_to(g.seg[:, None], t_head.shape)
    if t_other is None:
        G = segment_value(inst, segs2, t_head)
    else:
        t_o = t_other[g.seg][:, None]
        base = np.where(np.isfinite(t_o), segment_value(inst, g.seg[:, None], np.minimum(t_o, 1e300)), 0.0)
        G = segment_value(inst, segs2, np.minimum(t_head, t_o)) - base
    if penalty is not None:
        G = np.maximum(G - penalty[g.seg][:, None], 0.0)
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
    if pa.size == 0:
        return U
    q = g.tau[pb] / delta_s
    fl = np.floor(q).astype(np.int64)
    ce = np.ceil(q).astype(np.int64)
    if fl.min() < 1:
        raise ValueError("bucket width exceeds an arc time")
    step = int(fl.min())
    src, first = np.unique(pa, return_index=True)
    # Left padding of -inf columns: a transition below bucket 0 reads -inf without a test.
    pad = int(ce.max())
    width = pad + n_m
    Up = np.full((n_a, width), -np.inf)
    Up[:, pad:] = U
    flat = Up.reshape(-1)
    base_lo = pb * width + pad - ce
    base_hi = pb * width + pad - fl
    Gp = G[pb]
    for m0 in range(0, n_m, step):
        m1 = min(m0 + step, n_m)
        mm = np.arange(m0, m1)
        cand = np.maximum(flat[base_lo[:, None] + mm], flat[base_hi[:, None] + mm])
        cand += Gp[:, m0:m1]
        Up[src, pad + m0 : pad + m1] = np.maximum.reduceat(cand, first, axis=0)
    return Up[:, pad:]
    return U


def root_walk(
    inst: PlanningInstance,
    g: DroneGraph,
    U: FloatArray,
    delta_s: float,
    penalty: FloatArray | None = None,
) -> tuple[float, IntArray]:
    """The root bound of drone ``g`` and the segments of a walk attaining it (greedy
    on ``U``, exact times), with repeats; for the Lagrangian subgradient."""
    n_m = U.shape[1]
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
            gain = np.maximum(gain - penalty[g.seg[cand]], 0.0)
        m = np.clip((np.maximum(r2, 0.0) / delta_s).astype(np.int64), 0, n_m - 1)
        cont = np.where(g.head[cand] == g.destination, 0.0, U[cand, m])
        tot = gain + cont
        i = int(np.argmax(tot))
        if step == 0:
            best_root = float(tot[i])
        if not np.isfinite(tot[i]):
            break
        b = int(cand[i])
        if penalty is None or gain[i] > 0.0:
            segs.append(int(g.seg[b]))
        node, a, r = int(g.head[b]), b, float(r2[i])
        if node == g.destination:
            break
    return best_root, np.asarray(segs, dtype=np.int64)
