"""Instance generators: the promised shape (cluster, trips, budgets, belief ages)."""

from __future__ import annotations

import numpy as np
import pytest

from fleetwatch._errors import ConfigError
from fleetwatch.network import eixample_network
from fleetwatch.planner.examples import random_cluster_instance, tiny_grid_instance
from fleetwatch.planner.instance import PlanningInstance


@pytest.mark.parametrize("k", [1, 3, 5])
def test_random_cluster_has_the_documented_shape(k: int) -> None:
    """Origins within 300 m, trips of 1–3 km, budget 1.3 × shortest, offsets < one arc."""
    net = eixample_network()
    for seed in range(4):
        inst = random_cluster_instance(net, np.random.default_rng(seed), k=k)
        assert len(inst.drones) == k
        origins = np.array([d.origin for d in inst.drones])
        xy = net.xy[origins]
        assert np.max(np.linalg.norm(xy[:, None] - xy[None], axis=2)) <= 300.0 + 1e-9
        for j, d in enumerate(inst.drones):
            dist = net.shortest_paths.dist_m(d.origin, d.destination)
            assert 1000.0 <= dist <= 3000.0
            assert d.budget_s == pytest.approx(1.3 * inst.shortest_time_s(j))
            longest = net.arc_length_m[net.arcs_out_of(d.origin)].max() / inst.speed_mps
            assert 0.0 <= d.offset_s <= longest
        assert 1200.0 <= inst.t_now_s <= 2400.0


def test_realistic_belief_has_a_spread_of_ages() -> None:
    """Never-seen, recently seen, old and future visits all occur."""
    net = eixample_network()
    inst = random_cluster_instance(net, np.random.default_rng(11), k=2)
    b, t = inst.last_visit, inst.t_now_s
    never = np.mean(b == 0.0)
    assert 0.15 < never < 0.45
    assert np.any(b > t)  # planned visits of other drones
    assert np.mean(b > t) < 0.1
    seen = (b > 0) & (b <= t)
    ages = t - b[seen]
    assert np.any(ages < 120.0) and np.any(ages > 0.7 * t)


def test_generator_is_deterministic_and_seeded() -> None:
    """Same seed, same instance; another seed, another instance."""
    net = eixample_network()
    a = random_cluster_instance(net, np.random.default_rng(5), k=3)
    b = random_cluster_instance(net, np.random.default_rng(5), k=3)
    c = random_cluster_instance(net, np.random.default_rng(6), k=3)
    assert a.drones == b.drones and np.array_equal(a.last_visit, b.last_visit)
    assert a.drones != c.drones


@pytest.mark.parametrize("belief", ["zeros", "uniform"])
def test_simple_beliefs(belief: str) -> None:
    """``zeros`` is all never-seen; ``uniform`` lies in [0, T_curr]."""
    inst = random_cluster_instance(eixample_network(), np.random.default_rng(1), k=1, belief=belief)
    if belief == "zeros":
        assert np.all(inst.last_visit == 0.0)
    else:
        assert np.all((inst.last_visit >= 0) & (inst.last_visit <= inst.t_now_s))


def test_bad_arguments_are_config_errors() -> None:
    """k < 1, unknown belief kinds and oversize tiny grids are one-line ConfigErrors."""
    net = eixample_network()
    with pytest.raises(ConfigError):
        random_cluster_instance(net, np.random.default_rng(0), k=0)
    with pytest.raises(ConfigError, match="belief"):
        random_cluster_instance(net, np.random.default_rng(0), k=1, belief="fresh")
    with pytest.raises(ConfigError):
        tiny_grid_instance(1, rows=4, cols=4)
    with pytest.raises(ConfigError):
        tiny_grid_instance(5)


def test_tiny_grid_is_small_and_round_trips(tmp_path: object) -> None:
    """≤ 12 nodes, every task has slack, and the JSON round trip is lossless."""
    from pathlib import Path

    inst = tiny_grid_instance(3, seed=2)
    assert inst.network.n_nodes <= 12
    assert np.sum(inst.last_visit == 0) == 3 and np.sum(inst.last_visit > inst.t_now_s) == 1
    path = Path(str(tmp_path)) / "tiny.json"
    inst.save(path)
    back = PlanningInstance.load(path)
    assert back.drones == inst.drones
    np.testing.assert_allclose(back.last_visit, inst.last_visit)
    np.testing.assert_allclose(back.info.beta, inst.info.beta)
    np.testing.assert_allclose(back.info.r_max, inst.info.r_max)
    np.testing.assert_allclose(back.network.seg_length_m, inst.network.seg_length_m)
    assert back.t_now_s == inst.t_now_s and back.speed_mps == inst.speed_mps
