"""Reading run folders and interpolating drone states."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from fleetwatch import FleetwatchError
from fleetwatch.viz.runfolder import SCHEMAS, RunFolder, RunFolderError, load_run


def test_load_fake_run_tables(fake_run: RunFolder) -> None:
    """The hand-made run loads with its strategies in Table I order and typed columns."""
    assert fake_run.strategies == ["shortest", "distributed", "decentralized"]
    sr = fake_run.strategy()
    assert sr.name == "decentralized"
    for table, schema in SCHEMAS.items():
        frame = getattr(sr, table)
        assert list(frame) == list(schema)
        for col, kind in schema.items():
            assert frame[col].dtype.kind == {"i": "i", "f": "f", "s": "U"}[kind], (table, col)
    tr = sr.trajectory
    # Sorted by drone, then start time.
    key = tr["drone"] * 1e7 + tr["t_start_s"]
    assert np.all(np.diff(key) >= 0)
    assert fake_run.network.n_nodes == 42
    assert fake_run.comm_range_m == 300.0


def test_unknown_strategy_is_one_line_error(fake_run: RunFolder) -> None:
    """Asking for a strategy the run lacks names the ones it has."""
    with pytest.raises(RunFolderError, match="choose one of shortest, distributed, decentralized"):
        fake_run.strategy("centralized")


def test_missing_folder_and_config(tmp_path: Path) -> None:
    """A missing folder or one without config.toml is a FleetwatchError, not a traceback."""
    with pytest.raises(FleetwatchError, match="not found"):
        load_run(tmp_path / "nope")
    with pytest.raises(FleetwatchError, match=r"no config\.toml"):
        load_run(tmp_path)


def test_missing_column_is_named(fake_run_dir: Path, tmp_path: Path) -> None:
    """A trajectory without the ``leg`` column is rejected with the column's name."""
    copy = tmp_path / "run"
    shutil.copytree(fake_run_dir, copy)
    f = copy / "shortest" / "trajectory.parquet"
    pq.write_table(pq.read_table(f).drop(["leg"]), f)
    with pytest.raises(RunFolderError, match=r"lacks column\(s\) leg"):
        load_run(copy)


def test_state_at_follows_arcs(fake_run: RunFolder) -> None:
    """Mid-arc a drone is on the straight line between the arc's nodes at the right fraction."""
    sr = fake_run.strategy("decentralized")
    xy = fake_run.network.xy
    tr = sr.trajectory
    for r in (0, 5, len(tr) // 2, len(tr) - 1):
        t0, t1 = tr["t_start_s"][r], tr["t_end_s"][r]
        t = t0 + 0.25 * (t1 - t0)
        st = sr.state_at(t, xy)
        k = int(np.flatnonzero(st.drone == tr["drone"][r])[0])
        want = xy[tr["from_node"][r]] + 0.25 * (xy[tr["to_node"][r]] - xy[tr["from_node"][r]])
        np.testing.assert_allclose(st.xy[k], want, atol=1e-6)
        assert st.state[k] == tr["leg"][r]
        assert st.node[k] == tr["to_node"][r]
        # Battery between the logged charge at the arc end and the estimate at its start.
        assert tr["battery_pct"][r] <= st.battery_pct[k] <= tr["battery_pct"][r] + 1.0


def test_state_before_first_arc_and_charging(fake_run: RunFolder) -> None:
    """Before its first arc a drone sits at its start node; drone 0 charges after its first trip."""
    sr = fake_run.strategy("decentralized")
    xy = fake_run.network.xy
    st = sr.state_at(0.0, xy)
    starts = dict(zip(sr.drones["drone"], sr.drones["start_node"], strict=True))
    first = {int(d): int(np.flatnonzero(sr.trajectory["drone"] == d)[0]) for d in st.drone}
    for k, d in enumerate(st.drone):
        if sr.trajectory["t_start_s"][first[int(d)]] > 0:
            np.testing.assert_allclose(st.xy[k], xy[starts[d]])
            assert st.state[k] == "idle"
    ev = sr.events
    cs = float(ev["time_s"][(ev["kind"] == "charge_start") & (ev["drone"] == 0)][0])
    ce = float(ev["time_s"][(ev["kind"] == "charge_end") & (ev["drone"] == 0)][0])
    mid = sr.state_at(0.5 * (cs + ce), xy)
    assert mid.state[0] == "charging"
    before = sr.state_at(cs, xy).battery_pct[0]
    assert before < mid.battery_pct[0] < 90.0 + 1e-9


def test_cumulative_gain_and_coverage_match_metrics(real_run: RunFolder) -> None:
    """On a real simulator run, the curve ends at total_info_gain and visits give coverage_pct."""
    n_seg = real_run.network.n_segments
    for name in real_run.strategies:
        sr = real_run.strategy(name)
        t, g = sr.cumulative_info_gain()
        assert np.all(np.diff(t) >= 0) and np.all(np.diff(g) >= -1e-9)
        assert g[-1] == pytest.approx(sr.metrics["total_info_gain"], rel=1e-6)
        counts = sr.visit_counts(sr.horizon_s, n_seg)
        assert 100.0 * np.mean(counts > 0) == pytest.approx(sr.metrics["coverage_pct"], abs=0.01)
        last = sr.last_visit(sr.horizon_s, n_seg)
        assert np.array_equal(np.isfinite(last), counts > 0)


def test_real_run_positions_stay_on_the_network(real_run: RunFolder) -> None:
    """At any time every drone lies on a segment of the network (within a millimetre)."""
    net = real_run.network
    a, b = net.xy[net.seg_u], net.xy[net.seg_v]
    sr = real_run.strategy()
    for t in np.linspace(0.0, sr.horizon_s, 23):
        st = sr.state_at(float(t), net.xy)
        for p in st.xy:
            ab = b - a
            f = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
            dist = np.linalg.norm(a + f[:, None] * ab - p, axis=1).min()
            assert dist < 1e-3
        assert np.all((st.battery_pct >= 0.0) & (st.battery_pct <= 100.0))
