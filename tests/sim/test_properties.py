"""Property tests: random small scenarios, every invariant checked by independent code.

Hypothesis draws a scenario (a grid with some segments removed and jittered lengths,
a fleet, orders, α, battery band, a consumption rate that keeps every order flyable,
comm range, seed, planner); the simulator runs it and :mod:`tests.sim.invariants`
recomputes every invariant from the logs alone. Profiles (``ci``, ``soak``) are in
``tests/conftest.py``; pick one with ``HYPOTHESIS_PROFILE``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from hypothesis import currently_in_test_context, event, example, given
from hypothesis import strategies as st
from scipy import sparse
from scipy.sparse import csgraph

from fleetwatch import Parameters
from fleetwatch.information import InformationModel, information_for
from fleetwatch.network import RoadNetwork
from fleetwatch.sim import simulate
from tests.sim.invariants import Facts, Graph, check_run


@dataclass(frozen=True)
class Case:
    """One random scenario, every choice explicit (so a failure is an ``@example``)."""

    rows: int
    cols: int
    pitch_m: float
    drop_frac: float  # share of the removable (non-tree) segments removed
    jitter: float  # segment lengths pitch × U(1, 1 + jitter)
    net_seed: int
    n_drones: int
    n_parcels: int
    alpha: float
    energy_frac: float  # consumption as a share of the most a worst-case order allows
    battery_lo_frac: float
    battery_hi_frac: float
    margin_pct: float
    comm_range_m: float
    seed: int
    planner: str
    order_rate: float
    demand_model: str
    min_trip_m: float
    max_trip_m: float
    beta: str
    saturation_s: float
    speed_mps: float
    charging_pct_per_min: float
    n_stations: int
    chunk_size: int
    dispatch: str
    cluster_members: str = "delivering"
    decentralized_chunk_size: int = 0
    centralized_replan: str = "paper"


def _grid_edges(rows: int, cols: int) -> tuple[np.ndarray, np.ndarray]:
    ids = np.arange(rows * cols)
    r, c = ids // cols, ids % cols
    right, up = ids[c + 1 < cols], ids[r + 1 < rows]
    return np.concatenate([right, up]), np.concatenate([right + 1, up + cols])


def _connected(n: int, u: np.ndarray, v: np.ndarray) -> bool:
    adj = sparse.coo_matrix((np.ones(u.shape[0]), (u, v)), shape=(n, n))
    return int(csgraph.connected_components(adj, directed=False)[0]) == 1


def build_network(case: Case) -> RoadNetwork:
    """The case's grid with some segments removed (staying connected), lengths jittered."""
    rng = np.random.default_rng(case.net_seed)
    n = case.rows * case.cols
    u, v = _grid_edges(case.rows, case.cols)
    keep = np.ones(u.shape[0], dtype=bool)
    n_drop = int(case.drop_frac * (u.shape[0] - (n - 1)))
    for e in rng.permutation(u.shape[0]):
        if n_drop == 0:
            break
        keep[e] = False
        if _connected(n, u[keep], v[keep]):
            n_drop -= 1
        else:
            keep[e] = True
    ids = np.arange(n)
    xy = np.stack([(ids % case.cols) * case.pitch_m, (ids // case.cols) * case.pitch_m], axis=1)
    length = case.pitch_m * rng.uniform(1.0, 1.0 + case.jitter, size=int(keep.sum()))
    return RoadNetwork.from_edges(ids, xy.astype(float), u[keep], v[keep], length, name="prop")


def build_params(case: Case, net: RoadNetwork) -> Parameters:
    """Parameters of the case; consumption and battery band keep every order flyable.

    With ``D`` the network's diameter, any order needs at most ``(3 + α) D`` metres from
    a full battery anywhere (to the origin, the detour budget, to a station), so a
    consumption of ``energy_frac · (100 − margin)`` % over that flight keeps it
    flyable; the lowest start charge still reaches a station (``≤ D`` away).
    """
    diam = float(np.max(net.shortest_paths.rows_m(np.arange(net.n_nodes))))
    worst_min = (3.0 + case.alpha) * diam / case.speed_mps / 60.0
    consumption = case.energy_frac * (100.0 - case.margin_pct) / worst_min
    reach = consumption / 60.0 * diam / case.speed_mps + 0.01
    lo = reach + case.battery_lo_frac * (100.0 - reach)
    hi = lo + case.battery_hi_frac * (100.0 - lo)
    return Parameters().replace(
        **{
            "seed": case.seed,
            "fleet.n_drones": case.n_drones,
            "fleet.speed_mps": case.speed_mps,
            "fleet.battery_init_min_pct": lo,
            "fleet.battery_init_max_pct": hi,
            "fleet.consumption_pct_per_min": consumption,
            "fleet.charging_pct_per_min": case.charging_pct_per_min,
            "fleet.n_charging_stations": case.n_stations,
            "demand.n_parcels": case.n_parcels,
            "demand.order_rate_per_s": case.order_rate,
            "demand.model": case.demand_model,
            "demand.n_zones": max(2, min(8, net.n_nodes // 2)),
            "demand.min_trip_m": case.min_trip_m,
            "demand.max_trip_m": case.max_trip_m,
            "planning.detour_alpha": case.alpha,
            "planning.comm_range_m": case.comm_range_m,
            "information.beta": case.beta,
            "information.saturation_s": case.saturation_s,
            "simulation.reserve_margin_pct": case.margin_pct,
            "simulation.chunk_size": case.chunk_size,
            "simulation.dispatch": case.dispatch,
            "simulation.cluster_members": case.cluster_members,
            "simulation.decentralized_chunk_size": case.decentralized_chunk_size,
            "simulation.centralized_replan": case.centralized_replan,
            "planner.planner": case.planner,
        }
    )


def _floats(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


@st.composite
def cases(draw: st.DrawFn) -> Case:
    """A random small scenario (3–7 × 3–7 grid, 1–6 drones, 1–12 parcels)."""
    min_trip = draw(_floats(1.0, 1200.0))
    return Case(
        rows=draw(st.integers(3, 7)),
        cols=draw(st.integers(3, 7)),
        pitch_m=draw(_floats(80.0, 200.0)),
        drop_frac=draw(st.sampled_from([0.0, 0.2, 0.5, 1.0])),
        jitter=draw(st.sampled_from([0.0, 0.1, 0.4])),
        net_seed=draw(st.integers(0, 2**16)),
        n_drones=draw(st.integers(1, 6)),
        n_parcels=draw(st.integers(1, 12)),
        alpha=draw(st.one_of(st.sampled_from([0.0, 1.0]), _floats(0.0, 1.0))),
        energy_frac=draw(_floats(0.05, 0.98)),
        battery_lo_frac=draw(_floats(0.0, 1.0)),
        battery_hi_frac=draw(_floats(0.0, 1.0)),
        margin_pct=draw(st.sampled_from([0.0, 2.0, 5.0])),
        comm_range_m=draw(st.sampled_from([0.0, 100.0, 300.0, 1000.0])),
        seed=draw(st.integers(0, 2**16)),
        planner=draw(st.sampled_from(["fast"] * 5 + ["shortest"])),
        # Slow orders and slow charging make long runs: a comm tick a second is the cost.
        order_rate=draw(st.sampled_from([0.03, 0.2, 0.8, 5.0])),
        demand_model=draw(st.sampled_from(["zones", "dispersed"])),
        min_trip_m=min_trip,
        max_trip_m=min_trip + draw(_floats(0.0, 1500.0)),
        beta=draw(st.sampled_from(["uniform", "random"])),
        saturation_s=draw(st.sampled_from([30.0, 300.0, 1800.0])),
        speed_mps=draw(_floats(4.0, 15.0)),
        charging_pct_per_min=draw(_floats(3.0, 10.0)),
        n_stations=draw(st.integers(1, 3)),
        chunk_size=draw(st.integers(1, 3)),
        dispatch=draw(st.sampled_from(["closest", "closest", "fifo"])),
        cluster_members=draw(st.sampled_from(["delivering", "delivering", "all"])),
        decentralized_chunk_size=draw(st.sampled_from([0, 0, 2])),
        centralized_replan=draw(st.sampled_from(["paper", "paper", "pickup-delivering"])),
    )


def facts_for(
    net: RoadNetwork, params: Parameters, info: InformationModel, strategy: str, stations: npt.ArrayLike
) -> Facts:
    """What the checker needs besides the logs: raw network arrays and parameters."""
    return Facts(
        graph=Graph(
            xy=np.asarray(net.xy, dtype=np.float64),
            seg_u=np.asarray(net.seg_u, dtype=np.int64),
            seg_v=np.asarray(net.seg_v, dtype=np.int64),
            seg_length_m=np.asarray(net.seg_length_m, dtype=np.float64),
        ),
        strategy=strategy,
        speed_mps=params.fleet.speed_mps,
        alpha=params.planning.detour_alpha,
        consumption_pct_per_min=params.fleet.consumption_pct_per_min,
        charging_pct_per_min=params.fleet.charging_pct_per_min,
        chunk_size=params.simulation.chunk_size,
        decentralized_chunk_size=params.simulation.decentralized_chunk_size,
        cluster_members=params.simulation.cluster_members,
        centralized_replan=params.simulation.centralized_replan,
        comm_range_m=params.planning.comm_range_m,
        stations=frozenset(int(v) for v in np.asarray(stations).ravel()),
        rate=np.asarray(info.beta * info.length_m, dtype=np.float64),
        r_max=np.asarray(info.r_max, dtype=np.float64),
    )


def run_and_check(case: Case, strategy: str) -> None:
    """Simulate ``case`` under ``strategy`` and assert the independent checker finds nothing."""
    net = build_network(case)
    params = build_params(case, net)
    info = information_for(net, params)
    res = simulate(params, strategy, network=net, info=info, strict=False)
    facts = facts_for(net, params, info, strategy, res.stations)
    kinds = set(res.tables["events"]["kind"])
    if currently_in_test_context():
        _note(res.metrics, kinds)
    problems = check_run(res.tables, res.metrics, facts)
    assert res.violations == [], res.violations
    assert problems == [], "\n".join(problems)


def _note(metrics: dict[str, Any], kinds: set[str]) -> None:
    """What the examples exercised (pytest --hypothesis-show-statistics)."""
    event("charges" if "charge_start" in kinds else "no charge")
    event("merges" if "merge" in kinds else "no merge")
    event(f"largest cluster {metrics['largest_cluster']}")
    event("detours" if metrics["delivery_delay_pct"] > 1e-9 else "no detour")


BASE = Case(
    rows=4,
    cols=5,
    pitch_m=120.0,
    drop_frac=0.2,
    jitter=0.1,
    net_seed=1,
    n_drones=4,
    n_parcels=8,
    alpha=0.5,
    energy_frac=0.6,
    battery_lo_frac=0.0,
    battery_hi_frac=0.5,
    margin_pct=2.0,
    comm_range_m=300.0,
    seed=7,
    planner="fast",
    order_rate=0.8,
    demand_model="zones",
    min_trip_m=100.0,
    max_trip_m=900.0,
    beta="random",
    saturation_s=300.0,
    speed_mps=8.0,
    charging_pct_per_min=4.8,
    n_stations=2,
    chunk_size=2,
    dispatch="closest",
)


# Found by the soak run: the run ends at the last delivery while a drone is still on
# its way to a charger (a checker mistake then, kept as a regression example).
CUT_CHARGER_LEG = Case(
    **{
        **BASE.__dict__,
        **dict(rows=3, cols=3, pitch_m=80.0, drop_frac=1.0, jitter=0.0, net_seed=3, n_drones=5),
        **dict(n_parcels=11, alpha=0.0, energy_frac=0.8125, battery_lo_frac=0.25, battery_hi_frac=0.0),
        **dict(margin_pct=0.0, comm_range_m=0.0, seed=0, order_rate=0.03, demand_model="dispersed"),
        **dict(min_trip_m=1.0, max_trip_m=80.0, beta="uniform", saturation_s=30.0, speed_mps=4.0),
        **dict(charging_pct_per_min=3.0, n_stations=1, chunk_size=1, dispatch="fifo"),
    }
)


@given(case=cases())
@example(case=BASE)
@example(case=CUT_CHARGER_LEG)
def test_shortest_strategy_invariants(case: Case) -> None:
    """shortest: every logged invariant holds and every delivery is a shortest path."""
    run_and_check(case, "shortest")


@given(case=cases())
@example(case=BASE)
def test_distributed_strategy_invariants(case: Case) -> None:
    """distributed: every logged invariant holds; one pickup-triggered plan per delivery."""
    run_and_check(case, "distributed")


@given(case=cases())
@example(case=BASE)
def test_decentralized_strategy_invariants(case: Case) -> None:
    """decentralized: every logged invariant holds, merges and replans included."""
    run_and_check(case, "decentralized")


@given(case=cases())
@example(case=BASE)
def test_centralized_strategy_invariants(case: Case) -> None:
    """centralized: every logged invariant holds with fleet-wide replans in chunks."""
    run_and_check(case, "centralized")


def test_checker_catches_a_tampered_log() -> None:
    """The checker is not vacuous: a moved trajectory row, a lost delivery, a negative
    battery, a changed metric and a merge missing a member are each reported."""
    net = build_network(BASE)
    params = build_params(BASE, net)
    info = information_for(net, params)
    res = simulate(params, "decentralized", network=net, info=info)
    facts = facts_for(net, params, info, "decentralized", res.stations)
    assert check_run(res.tables, res.metrics, facts) == []

    def tampered(table: str, column: str, row: int, value: object) -> list[str]:
        tables = {t: {c: list(v) for c, v in cols.items()} for t, cols in res.tables.items()}
        tables[table][column][row] = value
        return check_run(tables, res.metrics, facts)

    assert tampered("trajectory", "to_node", 0, (res.tables["trajectory"]["to_node"][0] + 2) % net.n_nodes)
    delivery = res.tables["events"]["kind"].index("delivery")
    assert tampered("events", "kind", delivery, "merge")
    assert tampered("trajectory", "battery_pct", 3, -0.5)
    assert check_run(res.tables, {**res.metrics, "coverage_pct": 1.0}, facts)
    merge = res.tables["events"]["kind"].index("merge")
    members = res.tables["events"]["cluster"][merge].split(";")
    assert tampered("events", "cluster", merge, ";".join(members[:-1]))


def test_dispersed_demand_with_zero_min_trip_has_no_empty_trip() -> None:
    """Dispersed demand with ``demand.min_trip_m = 0`` never draws a parcel whose origin is
    its destination (such a parcel was once picked up and never delivered), and the run
    delivers everything with every invariant intact."""
    case = Case(
        **{
            **BASE.__dict__,
            "rows": 3,
            "cols": 3,
            "drop_frac": 0.0,
            "jitter": 0.0,
            "n_drones": 2,
            "n_parcels": 12,
            "demand_model": "dispersed",
            "min_trip_m": 0.0,
            "max_trip_m": 100.0,
            "seed": 0,
        }
    )
    run_and_check(case, "distributed")
