"""Planning instances to test and benchmark planners with.

- :func:`random_cluster_instance`: one cluster of ``k`` drones drawn on a real-size
  network, as the simulator produces them: planning origins within
  ``cluster_radius_m`` of each other, trips of 1–3 km, budget ``(1+α)`` × the
  shortest time, and a belief with realistic ages (see below).
- :func:`tiny_grid_instance`: a hand-checkable instance on a grid of at most 12 nodes,
  small enough for :func:`fleetwatch.planner.bruteforce.enumerate_optimum`.

Every random draw comes from the :class:`numpy.random.Generator` passed in.

Realistic beliefs
-----------------
During a run, segments are seen along the paths drones fly, at the times they fly
them. ``belief="realistic"`` imitates that at a current time ``T_curr`` drawn from
``U(1200, 2400)`` s:

- about 30 % of the segments were never seen (last visit ``0``);
- the others were last seen at a time drawn uniformly in ``[0, T_curr]``;
- a few past trips (shortest paths of 1–3 km flown at ``speed_mps``, ending at a
  time drawn in ``[T_curr − 600, T_curr]``) overwrite their segments with recent
  visits, so some corridors near the cluster are freshly seen;
- two trips of other drones planned from ``T_curr`` on write visits *in the future*
  (what a merged belief holds for segments other drones intend to fly); they give no
  reward.

``belief="zeros"`` (everything never seen) and ``belief="uniform"`` (last visit
uniform in ``[0, T_curr]`` everywhere) are simpler alternatives.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TypedDict, Unpack

import numpy as np
import numpy.typing as npt

from fleetwatch._errors import ConfigError, PlanningError
from fleetwatch.information import InformationModel, beta_street_class
from fleetwatch.network import RoadNetwork
from fleetwatch.planner.instance import DroneTask, PlanningInstance

__all__ = [
    "BELIEFS",
    "ClusterOptions",
    "TinyGridOptions",
    "random_cluster_instance",
    "realistic_belief",
    "tiny_grid_instance",
]

BELIEFS = ("realistic", "uniform", "zeros")
FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

_T_CURR_RANGE_S = (1200.0, 2400.0)
_NEVER_SEEN_SHARE = 0.3
_N_PAST_TRIPS = 6
_N_FUTURE_TRIPS = 2
_RECENT_WINDOW_S = 600.0
_MAX_TRIES = 200


def _trip_visits(
    network: RoadNetwork, path: IntArray, t_start_s: float, speed_mps: float
) -> tuple[IntArray, FloatArray]:
    """Segments of a node path and the times they are scanned (end of each arc)."""
    arcs = network.arcs_between(path[:-1], path[1:])
    t = t_start_s + np.cumsum(network.arc_length_m[arcs]) / speed_mps
    return arcs // 2, t


def _random_trip(
    network: RoadNetwork, rng: np.random.Generator, start: int, trip_m: tuple[float, float]
) -> IntArray | None:
    """A shortest path from ``start`` to a node at network distance within ``trip_m``."""
    sp = network.shortest_paths
    row = sp.row_m(start)
    cand = np.flatnonzero((row >= trip_m[0]) & (row <= trip_m[1]))
    if cand.size == 0:
        return None
    return sp.path(start, int(rng.choice(cand)))


def realistic_belief(
    network: RoadNetwork,
    rng: np.random.Generator,
    t_now_s: float,
    *,
    near: int | None = None,
    speed_mps: float = 8.0,
    trip_m: tuple[float, float] = (1000.0, 3000.0),
) -> FloatArray:
    """A last-visit array with the age structure of a running simulation.

    Parameters
    ----------
    network
        The road network.
    rng
        Source of every random draw.
    t_now_s
        ``T_curr`` (s).
    near
        Node the recent and future trips start close to (within ~1 km); any node if
        ``None``.
    speed_mps
        Speed of the imitated trips.
    trip_m
        Length range of the imitated trips (m).

    Returns
    -------
    numpy.ndarray
        Last-visit time per segment (s, global clock); ``0`` = never seen, values
        above ``t_now_s`` are planned visits of other drones.
    """
    n_seg = network.n_segments
    belief = rng.uniform(0.0, t_now_s, size=n_seg)
    belief[rng.random(n_seg) < _NEVER_SEEN_SHARE] = 0.0
    if near is None:
        starts = np.arange(network.n_nodes)
    else:
        row = network.shortest_paths.row_m(near)
        starts = np.flatnonzero(row <= 1000.0)
    for j in range(_N_PAST_TRIPS + _N_FUTURE_TRIPS):
        path = _random_trip(network, rng, int(rng.choice(starts)), trip_m)
        if path is None or path.shape[0] < 2:
            continue
        duration = network.path_length_m(path) / speed_mps
        if j < _N_PAST_TRIPS:
            t_end = rng.uniform(t_now_s - _RECENT_WINDOW_S, t_now_s)
            t_start = max(0.0, t_end - duration)
        else:
            t_start = t_now_s + rng.uniform(0.0, 60.0)
        seg, t = _trip_visits(network, path, t_start, speed_mps)
        # A past trip that would end after T_curr is cut at T_curr (not yet flown).
        if j < _N_PAST_TRIPS:
            keep = t <= t_now_s
            seg, t = seg[keep], t[keep]
        np.maximum.at(belief, seg, t)
    return belief


def _belief(
    kind: str,
    network: RoadNetwork,
    rng: np.random.Generator,
    t_now_s: float,
    near: int,
    speed_mps: float,
    trip_m: tuple[float, float],
) -> FloatArray:
    if kind == "realistic":
        return realistic_belief(network, rng, t_now_s, near=near, speed_mps=speed_mps, trip_m=trip_m)
    if kind == "uniform":
        return rng.uniform(0.0, t_now_s, size=network.n_segments)
    if kind == "zeros":
        return np.zeros(network.n_segments)
    raise ConfigError(f"unknown belief kind {kind!r}; use one of {', '.join(BELIEFS)}")


class ClusterOptions(TypedDict, total=False):
    """Keyword options of :func:`random_cluster_instance` (see there for the defaults)."""

    trip_m: tuple[float, float]
    cluster_radius_m: float
    alpha: float
    speed_mps: float
    belief: str


@dataclass(frozen=True)
class _Cluster:
    trip_m: tuple[float, float] = (1000.0, 3000.0)
    cluster_radius_m: float = 300.0
    alpha: float = 0.3
    speed_mps: float = 8.0
    belief: str = "realistic"


def random_cluster_instance(
    network: RoadNetwork,
    rng: np.random.Generator,
    *,
    k: int,
    info: InformationModel | None = None,
    **options: Unpack[ClusterOptions],
) -> PlanningInstance:
    """Draw one cluster's planning instance.

    Parameters
    ----------
    network
        The road network.
    rng
        Source of every random draw.
    k
        Number of drones (≥ 1).
    info
        Information model; default β from the street class
        (:func:`fleetwatch.information.beta_street_class`) and the default saturation.
    **options
        Keyword options (:class:`ClusterOptions`):

        ``trip_m``
            Range of the network distance from each origin to its destination (m);
            default ``(1000.0, 3000.0)``.
        ``cluster_radius_m``
            Planning origins are pairwise within this straight-line distance (m),
            default 300. If the neighbourhood has fewer than ``k`` nodes, origins repeat.
        ``alpha``
            Detour factor, default 0.3: ``budget_s = (1 + α) ×`` the shortest flight time.
        ``speed_mps``
            Flight speed (m/s), default 8.
        ``belief``
            ``realistic`` (default), ``uniform`` or ``zeros`` (see the module docstring).

    Returns
    -------
    PlanningInstance
        With ``meta`` recording the generator's settings.
    """
    opts = _Cluster(**options)
    trip_m, cluster_radius_m, alpha = opts.trip_m, opts.cluster_radius_m, opts.alpha
    speed_mps, belief = opts.speed_mps, opts.belief
    if k < 1:
        raise ConfigError(f"a cluster needs at least one drone, got k={k}")
    if belief not in BELIEFS:
        raise ConfigError(f"unknown belief kind {belief!r}; use one of {', '.join(BELIEFS)}")
    if not alpha >= 0:
        raise ConfigError(f"alpha must be ≥ 0, got {alpha}")
    sp = network.shortest_paths
    xy = network.xy
    for _ in range(_MAX_TRIES):
        first = int(rng.integers(network.n_nodes))
        origins = [first]
        for _j in range(1, k):
            dist = np.linalg.norm(xy[:, None, :] - xy[origins][None, :, :], axis=2)
            ok = np.flatnonzero(np.all(dist <= cluster_radius_m, axis=1))
            fresh = np.setdiff1d(ok, origins)
            origins.append(int(rng.choice(fresh if fresh.size else ok)))
        dests = []
        for o in origins:
            row = sp.row_m(o)
            cand = np.flatnonzero((row >= trip_m[0]) & (row <= trip_m[1]))
            if cand.size == 0:
                break
            dests.append(int(rng.choice(cand)))
        if len(dests) == k:
            break
    else:
        raise PlanningError(
            f"no node of {network.name} has destinations {trip_m[0]:.0f}–{trip_m[1]:.0f} m away; "
            "use a larger network or shorter trips"
        )
    t_now = float(rng.uniform(*_T_CURR_RANGE_S))
    drones = []
    for j, (o, d) in enumerate(zip(origins, dests, strict=True)):
        # Δt: the drone is part-way along an arc into its planning origin.
        # (the reverse arcs of the arcs out of o: same lengths).
        arcs_in = network.arcs_out_of(o)
        tau = float(network.arc_length_m[int(rng.choice(arcs_in))]) / speed_mps
        offset = float(rng.uniform(0.0, tau))
        budget = (1.0 + alpha) * sp.dist_m(o, d) / speed_mps
        drones.append(DroneTask(drone_id=j, origin=o, destination=d, offset_s=offset, budget_s=budget))
    last = _belief(belief, network, rng, t_now, origins[0], speed_mps, trip_m)
    model = info or InformationModel.from_network(network, beta_street_class(network))
    return PlanningInstance(
        network=network,
        drones=drones,
        last_visit=last,
        t_now_s=t_now,
        info=model,
        speed_mps=speed_mps,
        meta={
            "generator": "random_cluster_instance",
            "k": k,
            "alpha": alpha,
            "trip_m": list(trip_m),
            "cluster_radius_m": cluster_radius_m,
            "belief": belief,
        },
    )


_TINY_TASKS = ((4, 7), (0, 3), (8, 11), (1, 10))


class TinyGridOptions(TypedDict, total=False):
    """Keyword options of :func:`tiny_grid_instance` (see there for the defaults)."""

    rows: int
    cols: int
    pitch_m: float
    t_now_s: float
    speed_mps: float
    offsets_s: tuple[float, ...]


@dataclass(frozen=True)
class _TinyGrid:
    rows: int = 3
    cols: int = 4
    pitch_m: float = 100.0
    t_now_s: float = 1000.0
    speed_mps: float = 10.0
    offsets_s: tuple[float, ...] = (0.0, 5.0, 12.0, 3.0)


def tiny_grid_instance(
    k: int = 1, *, alpha: float = 0.7, seed: int = 0, **options: Unpack[TinyGridOptions]
) -> PlanningInstance:
    """A hand-checkable instance on a ``rows × cols`` grid (at most 12 nodes).

    Nodes are numbered row by row (node ``r*cols + c`` at ``(c, r) × pitch_m``); every
    grid edge is a segment of ``pitch_m`` metres. Drone ``j`` flies the ``j``-th of the
    tasks ``4→7, 0→3, 8→11, 1→10`` (on the default 3 × 4 grid: along the middle,
    top and bottom rows, and diagonally across), with offset ``offsets_s[j]`` and
    budget ``(1+α)`` × its shortest time. The default ``α = 0.7`` lets a row trip
    (300 m, budget 510 m) take one 200 m detour into a neighbouring row, so the
    tasks are never trivial (on a grid every node inside the trip's bounding box lies
    on *some* shortest path). β is uniform ``1e-3``; the belief is drawn from
    ``seed``: last visits uniform in ``[0, t_now_s]``, three segments never seen and
    one planned in the future.

    Parameters
    ----------
    k
        Number of drones, 1–4.
    alpha
        Detour factor.
    seed
        Seed of the belief.
    **options
        Keyword options (:class:`TinyGridOptions`):

        ``rows``, ``cols``
            Grid size, default 3 × 4 (``rows * cols ≤ 12``; the default tasks need the
            3 × 4 grid).
        ``pitch_m``
            Edge length (m), default 100.
        ``t_now_s``
            ``T_curr`` (s), default 1000.
        ``speed_mps``
            Flight speed (m/s), default 10.
        ``offsets_s``
            ``Δt`` of each drone (s), default ``(0.0, 5.0, 12.0, 3.0)``.

    Returns
    -------
    PlanningInstance
    """
    opts = _TinyGrid(**options)
    rows, cols, pitch_m = opts.rows, opts.cols, opts.pitch_m
    t_now_s, speed_mps, offsets_s = opts.t_now_s, opts.speed_mps, opts.offsets_s
    if not 1 <= k <= len(_TINY_TASKS):
        raise ConfigError(f"tiny_grid_instance supports 1–{len(_TINY_TASKS)} drones, got {k}")
    n = rows * cols
    if n > 12 or rows < 2 or cols < 2:
        raise ConfigError("tiny grids have 2–12 nodes in at least 2 rows and 2 columns")
    net = RoadNetwork.grid(rows, cols, pitch_m, name="tiny grid")
    rng = np.random.default_rng(seed)
    belief = rng.uniform(0.0, t_now_s, size=net.n_segments)
    idx = rng.permutation(net.n_segments)
    belief[idx[:3]] = 0.0
    belief[idx[3]] = t_now_s + 30.0
    info = InformationModel.from_network(net, 1e-3)
    sp = net.shortest_paths
    drones = []
    for j in range(k):
        o, d = _TINY_TASKS[j]
        if max(o, d) >= n:
            raise ConfigError("the default tiny tasks need the 3 × 4 grid")
        budget = (1.0 + alpha) * sp.dist_m(o, d) / speed_mps
        off = offsets_s[j] if j < len(offsets_s) else 0.0
        drones.append(DroneTask(drone_id=j, origin=o, destination=d, offset_s=off, budget_s=budget))
    return PlanningInstance(
        network=net,
        drones=drones,
        last_visit=belief,
        t_now_s=t_now_s,
        info=info,
        speed_mps=speed_mps,
        meta={"generator": "tiny_grid_instance", "k": k, "seed": seed, "alpha": alpha},
    )
