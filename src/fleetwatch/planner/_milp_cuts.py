"""Connectivity cuts (generalised subtour elimination) for the MILP's root.

For one drone's simple path from ``O'`` and any node set ``S`` not containing
``O'``, every visited node ``m ∈ S`` must be entered from outside ``S``:

    Σ_{a: tail(a) ∉ S, head(a) ∈ S} x[a]  ≥  Σ_{a: head(a) = m} x[a].

The time constraints (2e) already forbid cycles in integer solutions, but their
big-M relaxation lets the LP fly fractional cycles anywhere in the ellipse, which is
why its bound is weak. :func:`separate` finds violated cuts of a fractional point by
a max-flow from ``O'`` to every node it visits; the caller adds them as rows and
re-solves the LP a few times before branch-and-bound starts.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy import sparse
from scipy.sparse import csgraph

from fleetwatch.planner._milp_model import MilpModel

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]

_SCALE = 1_000_000  # scipy's max-flow needs integer capacities
_EPS = 1e-6


def separate(
    model: MilpModel,
    arc_tail: IntArray,
    arc_head: IntArray,
    values: FloatArray,
    *,
    min_violation: float = 0.02,
    max_cuts_per_drone: int = 60,
) -> list[tuple[IntArray, FloatArray]]:
    """Violated connectivity cuts at ``values``.

    Returns
    -------
    list
        Each cut as ``(columns, coefficients)`` of a row ``≥ 0``.
    """
    cuts: list[tuple[IntArray, FloatArray]] = []
    for b in model.drones:
        na = b.arcs.shape[0]
        if na == 0:
            continue
        xv = values[b.x_col : b.x_col + na]
        tl = b.node_local[arc_tail[b.arcs]]
        hl = b.node_local[arc_head[b.arcs]]
        nn = b.nodes.shape[0]
        src = int(b.node_local[b.origin])
        in_x = np.bincount(hl, weights=xv, minlength=nn)
        sup = xv > _EPS
        cap = np.round(xv[sup] * _SCALE).astype(np.int32)
        graph = sparse.csr_matrix((cap, (tl[sup], hl[sup])), shape=(nn, nn), dtype=np.int32)
        graph.sum_duplicates()
        targets = np.flatnonzero(in_x > min_violation)
        targets = targets[np.argsort(-in_x[targets])]
        seen: set[bytes] = set()
        n_cuts = 0
        for m in targets:
            if m == src:
                continue
            res = csgraph.maximum_flow(graph, src, int(m))
            flow = res.flow_value / _SCALE
            if flow >= in_x[m] - min_violation:
                continue
            # Sink side of the min cut: nodes not reachable from O' in the residual graph.
            resid = graph - res.flow
            resid.data = np.where(resid.data > 0, 1, 0).astype(np.int32)
            resid.eliminate_zeros()
            reach = csgraph.breadth_first_order(resid, src, directed=True, return_predecessors=False)
            in_s = np.ones(nn, dtype=bool)
            in_s[reach] = False
            key = np.packbits(in_s).tobytes()
            if key in seen or in_s[src]:
                continue
            seen.add(key)
            entering = ~in_s[tl] & in_s[hl]
            into_m = hl == m
            cols = np.concatenate([b.x_col + np.flatnonzero(entering), b.x_col + np.flatnonzero(into_m)])
            coef = np.concatenate([np.ones(int(entering.sum())), -np.ones(int(into_m.sum()))])
            cols, inv = np.unique(cols, return_inverse=True)
            coef = np.bincount(inv, weights=coef)
            keep = coef != 0
            cuts.append((cols[keep].astype(np.int64), coef[keep]))
            n_cuts += 1
            if n_cuts >= max_cuts_per_drone:
                break
    return cuts
