"""Drone positions, states and batteries interpolated from a run's trajectory."""

from __future__ import annotations

import numpy as np

from fleetwatch.runfolder import RunFolder
from fleetwatch.viz.states import DroneTracks, state_at


def test_state_at_follows_arcs(real_run: RunFolder) -> None:
    """Mid-arc a drone is on the straight line between the arc's nodes at the right fraction."""
    sr = real_run.strategy("decentralized")
    xy = real_run.network.xy
    tr = sr.trajectory
    tracks = DroneTracks(sr)
    for r in (0, 5, len(tr) // 2, len(tr) - 1):
        t0, t1 = tr["t_start_s"][r], tr["t_end_s"][r]
        t = t0 + 0.25 * (t1 - t0)
        st = tracks.state_at(t, xy)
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
    st = state_at(sr, 0.0, xy)
    starts = dict(zip(sr.drones["drone"], sr.drones["start_node"], strict=True))
    first = {int(d): int(np.flatnonzero(sr.trajectory["drone"] == d)[0]) for d in st.drone}
    for k, d in enumerate(st.drone):
        if sr.trajectory["t_start_s"][first[int(d)]] > 0:
            np.testing.assert_allclose(st.xy[k], xy[starts[d]])
            assert st.state[k] == "idle"
    ev = sr.events
    cs = float(ev["time_s"][(ev["kind"] == "charge_start") & (ev["drone"] == 0)][0])
    ce = float(ev["time_s"][(ev["kind"] == "charge_end") & (ev["drone"] == 0)][0])
    mid = state_at(sr, 0.5 * (cs + ce), xy)
    assert mid.state[0] == "charging"
    before = state_at(sr, cs, xy).battery_pct[0]
    assert before < mid.battery_pct[0] < 90.0 + 1e-9


def test_real_run_positions_stay_on_the_network(real_run: RunFolder) -> None:
    """At any time every drone lies on a segment of the network (within a millimetre)."""
    net = real_run.network
    a, b = net.xy[net.seg_u], net.xy[net.seg_v]
    sr = real_run.strategy()
    tracks = DroneTracks(sr)
    for t in np.linspace(0.0, sr.horizon_s, 23):
        st = tracks.state_at(float(t), net.xy)
        for p in st.xy:
            ab = b - a
            f = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
            dist = np.linalg.norm(a + f[:, None] * ab - p, axis=1).min()
            assert dist < 1e-3
        assert np.all((st.battery_pct >= 0.0) & (st.battery_pct <= 100.0))
