"""Independent checker of a simulated run's logs, for the property tests.

Shares no code with the simulator or the planners: it recomputes every invariant from
the log tables, the network's raw arrays and the run's parameters with numpy and scipy
only (shortest paths by its own Dijkstra call), so a bug in fleetwatch cannot hide
itself by being checked with the same code.

:func:`check_run` returns the list of problems found (empty for a correct run);
:func:`check_routes` does the same for one planner call's routes.
"""

from __future__ import annotations

import itertools
from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import sparse
from scipy.sparse import csgraph

__all__ = ["Facts", "Graph", "check_routes", "check_run"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

TIME_TOL_S = 1e-6  # the documented detour-budget tolerance; also used for times
BATTERY_TOL_PCT = 1e-9  # float rounding of a battery that ends exactly at 0 %
REL_TOL = 1e-9
LEGS = ("pickup", "deliver", "charge")


@dataclass(frozen=True)
class Graph:
    """A road network as plain arrays: node coordinates and undirected segments."""

    xy: FloatArray
    seg_u: IntArray
    seg_v: IntArray
    seg_length_m: FloatArray

    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return int(self.xy.shape[0])

    @property
    def n_segments(self) -> int:
        """Number of segments."""
        return int(self.seg_u.shape[0])

    @cached_property
    def segment_of(self) -> dict[tuple[int, int], int]:
        """Segment index of every arc ``(from, to)``, both directions."""
        out: dict[tuple[int, int], int] = {}
        for s, (u, v) in enumerate(zip(self.seg_u.tolist(), self.seg_v.tolist(), strict=True)):
            out[(u, v)] = s
            out[(v, u)] = s
        return out

    @cached_property
    def dist_m(self) -> FloatArray:
        """All-pairs shortest distances (m), scipy's Dijkstra on the segment lengths."""
        n = self.n_nodes
        mat = sparse.coo_matrix((self.seg_length_m, (self.seg_u, self.seg_v)), shape=(n, n)).tocsr()
        return np.asarray(csgraph.dijkstra(mat, directed=False), dtype=np.float64)

    def length(self, u: int, v: int) -> float:
        """Length of the segment joining ``u`` and ``v`` (KeyError if there is none)."""
        return float(self.seg_length_m[self.segment_of[(u, v)]])


@dataclass(frozen=True)
class Facts:
    """What the checker needs to know about the run besides its logs."""

    graph: Graph
    strategy: str
    speed_mps: float
    alpha: float
    consumption_pct_per_min: float
    charging_pct_per_min: float
    chunk_size: int
    comm_range_m: float
    decentralized_chunk_size: int  # 0: one call per cluster, whatever its size
    cluster_members: str  # "delivering": only drones carrying a parcel link; "all"
    centralized_replan: str  # "paper": solo plan then chunks; "pickup-delivering": chunks only
    stations: frozenset[int]
    rate: FloatArray  # β ω per segment (units per second)
    r_max: FloatArray


def _close(a: float, b: float, tol: float = TIME_TOL_S) -> bool:
    return abs(a - b) <= tol + REL_TOL * max(abs(a), abs(b))


class _Report:
    def __init__(self) -> None:
        self.problems: list[str] = []

    def fail(self, what: str) -> None:
        # Enough to diagnose; a broken run can produce thousands of lines.
        if len(self.problems) < 50:
            self.problems.append(what)


def check_routes(
    graph: Graph,
    speed_mps: float,
    drones: Sequence[Mapping[str, Any]],
    routes: Sequence[npt.ArrayLike],
) -> list[str]:
    """Problems of one planner call's routes (empty when valid).

    Each route must start at its drone's ``origin``, end at its ``destination``, be a
    simple path over network segments, and fly within ``budget_s`` — or be exactly a
    shortest path when even that exceeds the budget (a delivery is never dropped).

    Parameters
    ----------
    graph
        The network.
    speed_mps
        Flight speed.
    drones
        ``{"origin", "destination", "budget_s"}`` per drone (as in the instance JSON).
    routes
        One node sequence per drone.
    """
    rep = _Report()
    if len(routes) != len(drones):
        return [f"{len(routes)} routes for {len(drones)} drones"]
    for k, (d, r) in enumerate(zip(drones, routes, strict=True)):
        route = [int(v) for v in np.asarray(r).ravel()]
        o, dest, budget = int(d["origin"]), int(d["destination"]), float(d["budget_s"])
        if not route or route[0] != o or route[-1] != dest:
            rep.fail(f"drone {k}: route {route[:3]}…{route[-3:]} is not {o} → {dest}")
            continue
        if len(set(route)) != len(route):
            rep.fail(f"drone {k}: route visits a node twice")
        try:
            metres = sum(graph.length(a, b) for a, b in itertools.pairwise(route))
        except KeyError as exc:
            rep.fail(f"drone {k}: route uses a missing arc {exc.args[0]}")
            continue
        shortest = float(graph.dist_m[o, dest])
        flown = metres / speed_mps
        if flown > budget + TIME_TOL_S and not _close(metres, shortest):
            rep.fail(f"drone {k}: flies {flown:.6f} s > budget {budget:.6f} s and is not a shortest path")
    return rep.problems


def check_run(
    tables: Mapping[str, Mapping[str, Sequence[Any]]],
    metrics: Mapping[str, Any],
    facts: Facts,
) -> list[str]:
    """Every invariant of one strategy's run, recomputed from its logs.

    Parameters
    ----------
    tables
        The run's logs as column dictionaries (``trajectory``, ``events``,
        ``planner_calls``, ``plans``, ``parcels``, ``drones``).
    metrics
        The run's metrics.
    facts
        The network and parameters.

    Returns
    -------
    list of str
        One line per problem found (at most 50); empty for a correct run.
    """
    rep = _Report()
    cols = {name: {c: list(v) for c, v in t.items()} for name, t in tables.items()}
    for name, t in cols.items():
        if len({len(v) for v in t.values()}) > 1:
            rep.fail(f"{name}: columns of different lengths")
            return rep.problems
    _check_trajectory(cols, facts, rep)
    _check_events(cols, facts, rep)
    _check_plans(cols, facts, rep)
    _check_merges(cols, facts, rep)
    _check_metrics(cols, metrics, facts, rep)
    return rep.problems


# ---------------------------------------------------------------------- trajectory
def _rows_by_drone(traj: Mapping[str, list[Any]]) -> dict[int, list[int]]:
    out: dict[int, list[int]] = defaultdict(list)
    for i, k in enumerate(traj["drone"]):
        out[int(k)].append(i)
    return out


def _check_trajectory(cols: dict[str, dict[str, list[Any]]], f: Facts, rep: _Report) -> None:
    tr = cols["trajectory"]
    g = f.graph
    t_end_prev = -np.inf
    for i in range(len(tr["drone"])):
        a, b = int(tr["from_node"][i]), int(tr["to_node"][i])
        t0, t1 = float(tr["t_start_s"][i]), float(tr["t_end_s"][i])
        if (a, b) not in g.segment_of:
            rep.fail(f"trajectory row {i}: {a}→{b} is not an arc of the network")
            continue
        if int(tr["segment"][i]) != g.segment_of[(a, b)]:
            rep.fail(f"trajectory row {i}: scans segment {tr['segment'][i]}, not the arc {a}→{b} flown")
        if not t0 <= t1:
            rep.fail(f"trajectory row {i}: t_start {t0} > t_end {t1}")
        if not _close(t1 - t0, g.length(a, b) / f.speed_mps):
            rep.fail(f"trajectory row {i}: {a}→{b} takes {t1 - t0} s, not length/speed")
        if t1 < t_end_prev - TIME_TOL_S:
            rep.fail(f"trajectory row {i}: rows not in time order")
        t_end_prev = max(t_end_prev, t1)
        if float(tr["battery_pct"][i]) < -BATTERY_TOL_PCT:
            rep.fail(f"trajectory row {i}: battery {tr['battery_pct'][i]} % below 0")
        leg, parcel = tr["leg"][i], int(tr["parcel"][i])
        if leg not in LEGS or (leg == "charge") != (parcel == -1):
            rep.fail(f"trajectory row {i}: leg {leg!r} with parcel {parcel}")
        if not float(tr["info_gain"][i]) >= 0.0:
            rep.fail(f"trajectory row {i}: negative info gain")

    drones = cols["drones"]
    start = {int(k): int(v) for k, v in zip(drones["drone"], drones["start_node"], strict=True)}
    battery0 = {int(k): float(v) for k, v in zip(drones["drone"], drones["start_battery_pct"], strict=True)}
    ev = cols["events"]
    charges: dict[int, list[tuple[float, str, int]]] = defaultdict(list)
    for t, k, kind, node in zip(ev["time_s"], ev["drone"], ev["kind"], ev["node"], strict=True):
        if kind in ("charge_start", "charge_end"):
            charges[int(k)].append((float(t), kind, int(node)))
    for k, rows in _rows_by_drone(tr).items():
        if k not in start:
            rep.fail(f"trajectory: drone {k} is not in the drones table")
            continue
        if int(tr["from_node"][rows[0]]) != start[k]:
            rep.fail(f"drone {k}: first arc leaves {tr['from_node'][rows[0]]}, not its start {start[k]}")
        for i, j in itertools.pairwise(rows):
            if int(tr["to_node"][i]) != int(tr["from_node"][j]):
                rep.fail(
                    f"drone {k}: rows {i} and {j} are not contiguous "
                    f"({tr['to_node'][i]} ≠ {tr['from_node'][j]})"
                )
            if float(tr["t_end_s"][i]) > float(tr["t_start_s"][j]) + TIME_TOL_S:
                rep.fail(f"drone {k}: rows {i} and {j} overlap in time")
        _check_battery(k, rows, tr, battery0[k], charges.get(k, []), f, rep)
        _check_legs(k, rows, tr, f, rep)
    for k in charges:
        if k not in start:
            rep.fail(f"events: charge of unknown drone {k}")


def _check_battery(
    k: int,
    rows: list[int],
    tr: Mapping[str, list[Any]],
    b0: float,
    charges: list[tuple[float, str, int]],
    f: Facts,
    rep: _Report,
) -> None:
    """Replay the drone's charge: flight uses c/60 % per s, a charge ends at 100 %."""
    per_s = f.consumption_pct_per_min / 60.0
    kinds = [kind for _, kind, _ in charges]
    if kinds[::2] != ["charge_start"] * len(kinds[::2]) or kinds[1::2] != ["charge_end"] * len(kinds[1::2]):
        rep.fail(f"drone {k}: charge events do not alternate start/end: {kinds}")
        return
    b, node, t_at = b0, int(tr["from_node"][rows[0]]) if rows else -1, 0.0
    c = 0
    for i in rows:
        t0 = float(tr["t_start_s"][i])
        while c < len(charges) and charges[c][0] <= t0 + TIME_TOL_S:
            t_c, kind, at = charges[c]
            if t_c < t_at - TIME_TOL_S:
                rep.fail(f"drone {k}: {kind} at {t_c} s while flying")
            if at != node:
                rep.fail(f"drone {k}: {kind} at node {at} but the drone is at {node}")
            if kind == "charge_start":
                if at not in f.stations:
                    rep.fail(f"drone {k}: charges at node {at}, not a station")
                if c + 1 < len(charges):
                    want = 60.0 * max(0.0, 100.0 - b) / f.charging_pct_per_min
                    if not _close(charges[c + 1][0] - t_c, want):
                        rep.fail(
                            f"drone {k}: charge from {b:.4f} % took {charges[c + 1][0] - t_c} s, not {want}"
                        )
            else:
                b = 100.0
            c += 1
        if c < len(charges) and charges[c][1] == "charge_end":
            rep.fail(f"drone {k}: flies at {t0} s while charging")
        b -= (float(tr["t_end_s"][i]) - t0) * per_s
        if not _close(b, float(tr["battery_pct"][i])):
            rep.fail(f"drone {k}: battery {tr['battery_pct'][i]} % at row {i}, replay gives {b}")
            b = float(tr["battery_pct"][i])
        node, t_at = int(tr["to_node"][i]), float(tr["t_end_s"][i])
    # Charges after the last flight (the run may end while a drone still charges).
    for t_c, kind, at in charges[c:]:
        if at != node or t_c < t_at - TIME_TOL_S:
            rep.fail(f"drone {k}: {kind} at {t_c} s, node {at}, but it is at {node} since {t_at} s")
        if kind == "charge_start" and at not in f.stations:
            rep.fail(f"drone {k}: charges at node {at}, not a station")


def _legs(rows: list[int], tr: Mapping[str, list[Any]]) -> list[list[int]]:
    """Runs of consecutive rows with the same leg and parcel."""
    out: list[list[int]] = []
    for i in rows:
        if out and (tr["leg"][out[-1][-1]], tr["parcel"][out[-1][-1]]) == (tr["leg"][i], tr["parcel"][i]):
            out[-1].append(i)
        else:
            out.append([i])
    return out


def _check_legs(k: int, rows: list[int], tr: Mapping[str, list[Any]], f: Facts, rep: _Report) -> None:
    """No hovering inside a leg; pickup and charger legs fly shortest paths to the right end."""
    g = f.graph
    legs = _legs(rows, tr)
    for n_leg, leg in enumerate(legs):
        for i, j in itertools.pairwise(leg):
            if not _close(float(tr["t_end_s"][i]), float(tr["t_start_s"][j])):
                rep.fail(f"drone {k}: hovers between rows {i} and {j} of one {tr['leg'][i]} leg")
        kind = tr["leg"][leg[0]]
        a, b = int(tr["from_node"][leg[0]]), int(tr["to_node"][leg[-1]])
        if any((int(tr["from_node"][i]), int(tr["to_node"][i])) not in g.segment_of for i in leg):
            continue  # reported with the row
        metres = sum(g.length(int(tr["from_node"][i]), int(tr["to_node"][i])) for i in leg)
        if kind in ("pickup", "charge") and not _close(metres, float(g.dist_m[a, b])):
            rep.fail(f"drone {k}: {kind} leg {a}→{b} flies {metres} m, shortest is {g.dist_m[a, b]} m")
        # The run ends at the last delivery: a drone's final charger leg may be cut short.
        if kind == "charge" and b not in f.stations and n_leg + 1 < len(legs):
            rep.fail(f"drone {k}: charger leg ends at {b}, not a station")


# ---------------------------------------------------------------------- events
def _node_at(k: int, t: float, rows: list[int], tr: Mapping[str, list[Any]], start: int) -> int | None:
    """Node of drone ``k`` at time ``t``; ``None`` if it is in the middle of an arc.

    Exact comparisons: a drone that left a node even one float step before ``t`` is
    flying (two events can be that close when their times are different float sums).
    """
    node = start
    for i in rows:
        t0, t1 = float(tr["t_start_s"][i]), float(tr["t_end_s"][i])
        if t1 <= t:
            node = int(tr["to_node"][i])
        elif t0 < t:
            return None
        else:
            break
    return node


def _check_events(cols: dict[str, dict[str, list[Any]]], f: Facts, rep: _Report) -> None:
    ev, pa, tr = cols["events"], cols["parcels"], cols["trajectory"]
    times = [float(t) for t in ev["time_s"]]
    if any(b < a - TIME_TOL_S for a, b in itertools.pairwise(times)):
        rep.fail("events: time runs backwards")
    by_parcel: dict[int, dict[str, list[tuple[float, int, int]]]] = defaultdict(lambda: defaultdict(list))
    for t, k, kind, p, node in zip(times, ev["drone"], ev["kind"], ev["parcel"], ev["node"], strict=True):
        if kind in ("order", "pickup", "delivery"):
            by_parcel[int(p)][kind].append((t, int(k), int(node)))
    rows = _rows_by_drone(tr)
    start = {
        int(k): int(v) for k, v in zip(cols["drones"]["drone"], cols["drones"]["start_node"], strict=True)
    }
    carrying: dict[int, list[tuple[float, float]]] = defaultdict(list)
    n_parcels = len(pa["parcel"])
    if set(by_parcel) - set(range(n_parcels)):
        rep.fail(f"events name unknown parcels {sorted(set(by_parcel) - set(range(n_parcels)))}")
    for p in range(n_parcels):
        e = by_parcel.get(p, {})
        if [len(e.get(x, [])) for x in ("order", "pickup", "delivery")] != [1, 1, 1]:
            rep.fail(
                f"parcel {p}: {len(e.get('order', []))} order, {len(e.get('pickup', []))} pickup and "
                f"{len(e.get('delivery', []))} delivery events (want one each)"
            )
            continue
        (t_o, _, n_o), (t_p, k_p, n_p), (t_d, k_d, n_d) = e["order"][0], e["pickup"][0], e["delivery"][0]
        origin, dest = int(pa["origin"][p]), int(pa["destination"][p])
        release = float(pa["release_s"][p])
        if not _close(t_o, release) or n_o != origin:
            rep.fail(f"parcel {p}: order event ({t_o} s, node {n_o}) ≠ release ({release} s, node {origin})")
        if not t_o <= t_p <= t_d:
            rep.fail(f"parcel {p}: release {t_o}, pickup {t_p}, delivery {t_d} out of order")
        if (n_p, n_d) != (origin, dest):
            rep.fail(f"parcel {p}: picked up at {n_p}, delivered at {n_d}, not {origin} → {dest}")
        if k_p != k_d or k_p != int(pa["drone"][p]):
            rep.fail(f"parcel {p}: picked up by {k_p}, delivered by {k_d}, assigned to {pa['drone'][p]}")
        for t, want, what in ((t_p, origin, "pickup"), (t_d, dest, "delivery")):
            at = _node_at(k_p, t, rows.get(k_p, []), tr, start.get(k_p, -1))
            if at != want:
                rep.fail(f"parcel {p}: drone {k_p} is at {at} at its {what} ({t} s), not at {want}")
        if not (_close(float(pa["pickup_s"][p]), t_p) and _close(float(pa["delivered_s"][p]), t_d)):
            rep.fail(f"parcel {p}: parcels table times differ from the events")
        short_s = float(f.graph.dist_m[origin, dest]) / f.speed_mps
        if not _close(float(pa["shortest_s"][p]), short_s):
            rep.fail(f"parcel {p}: shortest_s {pa['shortest_s'][p]} ≠ recomputed {short_s}")
        if t_d - t_p > (1.0 + f.alpha) * short_s + TIME_TOL_S:
            rep.fail(f"parcel {p}: delivery took {t_d - t_p} s > (1+α)·{short_s} s")
        if f.strategy == "shortest" and not _close(t_d - t_p, short_s):
            rep.fail(f"parcel {p}: shortest strategy flew {t_d - t_p} s, not {short_s} s")
        for i in rows.get(k_p, []):
            t0 = float(tr["t_start_s"][i])
            inside = t_p - TIME_TOL_S <= t0 < t_d - TIME_TOL_S
            if inside != (tr["leg"][i] == "deliver" and int(tr["parcel"][i]) == p):
                rep.fail(f"parcel {p}: trajectory row {i} ({tr['leg'][i]}, {tr['parcel'][i]}) at {t0} s")
            if tr["leg"][i] == "pickup" and int(tr["parcel"][i]) == p and not release <= t0 < t_p:
                rep.fail(f"parcel {p}: pickup row {i} at {t0} s outside release {release} – pickup {t_p}")
        carrying[k_p].append((t_p, t_d))
    for k, spans in carrying.items():
        spans.sort()
        for (_, d0), (p1, _) in itertools.pairwise(spans):
            if p1 < d0 - TIME_TOL_S:
                rep.fail(f"drone {k}: carries two parcels at once ({p1} s < {d0} s)")


# ---------------------------------------------------------------------- plans
_TRIGGERS = {
    "shortest": set(),
    "distributed": {"pickup"},
    "decentralized": {"pickup", "merge"},
    "centralized": {"pickup", "centralized"},
}


def _max_k(f: Facts, trigger: str) -> int:
    """The most drones one call of ``trigger`` may plan under the run's rules."""
    if trigger == "pickup":
        return 1
    if trigger == "merge":
        return f.decentralized_chunk_size or 10**9
    return f.chunk_size


def _check_plans(cols: dict[str, dict[str, list[Any]]], f: Facts, rep: _Report) -> None:
    calls, plans, tr, pa, ev = (
        cols["planner_calls"],
        cols["plans"],
        cols["trajectory"],
        cols["parcels"],
        cols["events"],
    )
    g = f.graph
    if set(calls["trigger"]) - _TRIGGERS[f.strategy]:
        rep.fail(f"{f.strategy}: planner calls triggered by {sorted(set(calls['trigger']))}")
    if list(calls["call_id"]) != list(range(len(calls["call_id"]))):
        rep.fail("planner_calls: call_id is not the row number")
    rows = _rows_by_drone(tr)
    start = {
        int(k): int(v) for k, v in zip(cols["drones"]["drone"], cols["drones"]["start_node"], strict=True)
    }
    routes: dict[tuple[int, int, str], list[tuple[int, int, float]]] = defaultdict(list)
    for c, k, kind, seq, node, t in zip(
        plans["call_id"],
        plans["drone"],
        plans["kind"],
        plans["seq"],
        plans["node"],
        plans["t_s"],
        strict=True,
    ):
        routes[(int(c), int(k), kind)].append((int(seq), int(node), float(t)))
    pickups = {
        (int(k), float(t))
        for k, kind, t in zip(ev["drone"], ev["kind"], ev["time_s"], strict=True)
        if kind == "pickup"
    }
    flown_plans: dict[int, list[tuple[int, list[int], list[float]]]] = defaultdict(list)
    for c, t_call, trigger, members, kk in zip(
        calls["call_id"], calls["time_s"], calls["trigger"], calls["members"], calls["k"], strict=True
    ):
        ids = [int(x) for x in str(members).split(";") if x != ""]
        if len(ids) != int(kk) or not 1 <= int(kk) <= _max_k(f, str(trigger)):
            rep.fail(f"call {c}: k = {kk} for members {members!r} (at most {_max_k(f, str(trigger))})")
        if f.strategy == "centralized" and trigger == "pickup" and f.centralized_replan != "paper":
            rep.fail(f"call {c}: a solo pickup plan under the {f.centralized_replan!r} rule")
        if trigger == "pickup" and (len(ids) != 1 or (ids[0], float(t_call)) not in pickups):
            rep.fail(f"call {c}: pickup trigger at {t_call} s without a pickup of {members!r}")
        planned = {k for (cc, k, _) in routes if cc == int(c)}
        if planned != set(ids):
            rep.fail(f"call {c}: plans for drones {sorted(planned)}, members {ids}")
        for k in ids:
            p = _parcel_at(k, float(t_call), pa)
            if p is None:
                rep.fail(f"call {c}: drone {k} is not delivering at {t_call} s")
                continue
            origin, t0 = _plan_origin(k, float(t_call), rows.get(k, []), tr, start.get(k, -1))
            dest = int(pa["destination"][p])
            for kind in ("planned", "shortest"):
                r = sorted(routes.get((int(c), k, kind), []))
                if [s for s, _, _ in r] != list(range(len(r))) or not r:
                    rep.fail(f"call {c}, drone {k}: {kind} route has seq {[s for s, _, _ in r]}")
                    continue
                nodes, ts = [v for _, v, _ in r], [t for _, _, t in r]
                if nodes[0] != origin or not _close(ts[0], t0):
                    rep.fail(
                        f"call {c}, drone {k}: {kind} route starts at {nodes[0]} at {ts[0]} s, "
                        f"the drone is at {origin} at {t0} s"
                    )
                if nodes[-1] != dest:
                    rep.fail(
                        f"call {c}, drone {k}: {kind} route ends at {nodes[-1]}, parcel {p} goes to {dest}"
                    )
                try:
                    legs = [g.length(a, b) / f.speed_mps for a, b in itertools.pairwise(nodes)]
                except KeyError as exc:
                    rep.fail(f"call {c}, drone {k}: {kind} route uses a missing arc {exc.args[0]}")
                    continue
                if not all(_close(b - a, dt) for a, b, dt in zip(ts[:-1], ts[1:], legs, strict=True)):
                    rep.fail(f"call {c}, drone {k}: {kind} route times are not length/speed")
                if kind == "shortest" and not _close(sum(legs), float(g.dist_m[origin, dest]) / f.speed_mps):
                    rep.fail(f"call {c}, drone {k}: 'shortest' route is not a shortest path")
                if kind == "planned":
                    flown_plans[k].append((int(c), nodes, ts))
    _check_flown_plans(flown_plans, rows, tr, pa, rep)


def _parcel_at(k: int, t: float, pa: Mapping[str, list[Any]]) -> int | None:
    """The parcel drone ``k`` carries at ``t`` (picked up at or before, delivered after)."""
    for p, (kd, tp, td) in enumerate(zip(pa["drone"], pa["pickup_s"], pa["delivered_s"], strict=True)):
        if int(kd) == k and float(tp) <= t + TIME_TOL_S and t < float(td) - TIME_TOL_S:
            return p
    return None


def _plan_origin(
    k: int, t: float, rows: list[int], tr: Mapping[str, list[Any]], start: int
) -> tuple[int, float]:
    """Where a plan made at ``t`` must start: the drone's node, or the end of the arc it
    flies (exact comparisons, as in :func:`_node_at`)."""
    node = start
    for i in rows:
        t0, t1 = float(tr["t_start_s"][i]), float(tr["t_end_s"][i])
        if t1 <= t:
            node = int(tr["to_node"][i])
        elif t0 < t:
            return int(tr["to_node"][i]), t1
        else:
            break
    return node, t


def _check_flown_plans(
    flown_plans: dict[int, list[tuple[int, list[int], list[float]]]],
    rows: dict[int, list[int]],
    tr: Mapping[str, list[Any]],
    pa: Mapping[str, list[Any]],
    rep: _Report,
) -> None:
    """The drone flies each plan from its start until the next plan starts (all of the last)."""
    for k, plans in flown_plans.items():
        plans.sort()
        for n, (c, nodes, ts) in enumerate(plans):
            p = _parcel_at(k, ts[0], pa)
            nxt = plans[n + 1][2][0] if n + 1 < len(plans) else np.inf
            last = n + 1 == len(plans) or _parcel_at(k, plans[n + 1][2][0], pa) != p
            if last:
                nxt = np.inf
            mine = [
                i
                for i in rows.get(k, [])
                if tr["leg"][i] == "deliver"
                and int(tr["parcel"][i]) == p
                and ts[0] - TIME_TOL_S <= float(tr["t_start_s"][i]) < nxt - TIME_TOL_S
            ]
            if last and len(mine) != len(nodes) - 1:
                rep.fail(f"call {c}, drone {k}: flew {len(mine)} arcs of its last plan's {len(nodes) - 1}")
            for m, i in enumerate(mine):
                if m + 1 >= len(nodes) or (int(tr["from_node"][i]), int(tr["to_node"][i])) != (
                    nodes[m],
                    nodes[m + 1],
                ):
                    rep.fail(f"call {c}, drone {k}: row {i} leaves the planned route")
                    break
                if not (
                    _close(float(tr["t_start_s"][i]), ts[m]) and _close(float(tr["t_end_s"][i]), ts[m + 1])
                ):
                    rep.fail(f"call {c}, drone {k}: row {i} is not flown at the planned times")
                    break


# ---------------------------------------------------------------------- merges
def _position(
    t: float, rows: list[int], tr: Mapping[str, list[Any]], xy: FloatArray, start: int
) -> FloatArray:
    """Drone position at ``t``: linear along the arc it flies, else its node."""
    node = start
    for i in rows:
        t0, t1 = float(tr["t_start_s"][i]), float(tr["t_end_s"][i])
        if t1 <= t:
            node = int(tr["to_node"][i])
        elif t0 < t:
            a, b = xy[int(tr["from_node"][i])], xy[int(tr["to_node"][i])]
            return np.asarray(a + (t - t0) / (t1 - t0) * (b - a), dtype=np.float64)
        else:
            break
    return np.asarray(xy[node], dtype=np.float64)


def _check_merges(cols: dict[str, dict[str, list[Any]]], f: Facts, rep: _Report) -> None:
    """Every merge is a whole connected component of the R_c graph at its time."""
    ev, tr = cols["events"], cols["trajectory"]
    merges = [
        (float(t), str(c))
        for t, kind, c in zip(ev["time_s"], ev["kind"], ev["cluster"], strict=True)
        if kind == "merge"
    ]
    if merges and f.strategy != "decentralized":
        rep.fail(f"{f.strategy}: {len(merges)} merge events")
    rows = _rows_by_drone(tr)
    drones = [int(k) for k in cols["drones"]["drone"]]
    start = {
        int(k): int(v) for k, v in zip(cols["drones"]["drone"], cols["drones"]["start_node"], strict=True)
    }
    all_drones = drones
    for t, cluster in merges:
        ids = sorted(int(x) for x in cluster.split(";") if x != "")
        if f.cluster_members == "delivering":
            # Only drones carrying a parcel at t link (the paper's cluster rule).
            drones = [k for k in all_drones if _parcel_at(k, t, cols["parcels"]) is not None]
            if not set(ids) <= set(drones):
                rep.fail(f"merge at {t} s of {ids}: a member carries no parcel")
                continue
        pos = np.vstack([_position(t, rows.get(k, []), tr, f.graph.xy, start[k]) for k in drones])
        d = np.hypot(*(pos[:, None, :] - pos[None, :, :]).transpose(2, 0, 1))
        off = ~np.eye(len(drones), dtype=bool)
        if np.any(np.abs(d[off] - f.comm_range_m) < 1e-6):
            continue  # a pair exactly at the range: either answer is right
        _, labels = csgraph.connected_components(sparse.csr_matrix(d <= f.comm_range_m), directed=False)
        idx = [drones.index(k) for k in ids]
        comp = {int(labels[i]) for i in idx}
        whole = sorted(drones[i] for i in range(len(drones)) if labels[i] in comp)
        if len(ids) < 2 or len(comp) != 1 or whole != ids:
            rep.fail(f"merge at {t} s of {ids}: the R_c component there is {whole}")


# ---------------------------------------------------------------------- metrics
def _check_metrics(
    cols: dict[str, dict[str, list[Any]]], m: Mapping[str, Any], f: Facts, rep: _Report
) -> None:
    tr, pa, calls, dr = cols["trajectory"], cols["parcels"], cols["planner_calls"], cols["drones"]
    n_seg = f.graph.n_segments
    gains = [float(x) for x in tr["info_gain"]]
    if not _close(float(m["total_info_gain"]), float(sum(gains)), 1e-9):
        rep.fail(f"total_info_gain {m['total_info_gain']} ≠ Σ info_gain {sum(gains)}")
    last = np.zeros(n_seg)
    for i, (s, t) in enumerate(zip(tr["segment"], tr["t_end_s"], strict=True)):
        s, t = int(s), float(t)
        want = min(float(f.rate[s]) * max(t - last[s], 0.0), float(f.r_max[s]))
        if not _close(gains[i], want, 1e-9):
            rep.fail(f"trajectory row {i}: info gain {gains[i]}, eq. 1 gives {want}")
        last[s] = max(last[s], t)
    scanned = len({int(s) for s in tr["segment"]})
    if not _close(float(m["coverage_pct"]), 100.0 * scanned / n_seg, 1e-9):
        rep.fail(f"coverage_pct {m['coverage_pct']} ≠ 100·{scanned}/{n_seg}")
    delivered = [float(t) for t in pa["delivered_s"] if np.isfinite(float(t))]
    if int(m["parcels_delivered"]) != len(delivered) or len(delivered) != len(pa["parcel"]):
        rep.fail(
            f"parcels_delivered {m['parcels_delivered']}: {len(delivered)} of {len(pa['parcel'])} delivered"
        )
    if m["horizon_cap_hit"]:
        rep.fail("the run hit the horizon cap")
    t_end = max(delivered, default=0.0)
    if not _close(float(m["horizon_s"]), t_end):
        rep.fail(f"horizon_s {m['horizon_s']} ≠ last delivery {t_end}")
    if t_end > 0 and not _close(float(m["aoi_pct"]), float(100.0 * np.mean((t_end - last) / t_end)), 1e-9):
        rep.fail(f"aoi_pct {m['aoi_pct']} ≠ recomputed {100.0 * np.mean((t_end - last) / t_end)}")
    delays = [
        100.0 * ((float(d) - float(p)) - float(s)) / float(s)
        for p, d, s in zip(pa["pickup_s"], pa["delivered_s"], pa["shortest_s"], strict=True)
        if np.isfinite(float(d))
    ]
    if delays and not _close(float(m["delivery_delay_pct"]), float(np.mean(delays)), 1e-6):
        rep.fail(f"delivery_delay_pct {m['delivery_delay_pct']} ≠ recomputed {np.mean(delays)}")
    if int(m["planner_calls"]) != len(calls["call_id"]):
        rep.fail(f"planner_calls {m['planner_calls']} ≠ {len(calls['call_id'])} logged calls")
    low = min([float(b) for b in dr["start_battery_pct"]] + [float(b) for b in tr["battery_pct"]])
    if not _close(float(m["min_battery_pct"]), low, 1e-9):
        rep.fail(f"min_battery_pct {m['min_battery_pct']} ≠ lowest logged {low}")
    reasons: dict[str, int] = defaultdict(int)
    for r in calls["fallback_reason"]:
        if r:
            reasons[str(r).split(":")[0].strip()] += 1
    if dict(m["fallbacks"]) != dict(reasons):
        rep.fail(f"fallbacks {m['fallbacks']} ≠ logged {dict(reasons)}")
    if int(m["largest_cluster"]) < max([int(k) for k in calls["k"]], default=1):
        rep.fail(f"largest_cluster {m['largest_cluster']} < a call's k")
    for key in ("budget_overruns", "invariant_violations"):
        if int(m[key]) != 0:
            rep.fail(f"{key} = {m[key]}")
