"""The figures of ``fleetwatch plot``, checked by structure (artists, labels, data)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from matplotlib.collections import LineCollection, PatchCollection, PathCollection
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from fleetwatch import ConfigError
from fleetwatch.runfolder import RunFolder, RunFolderError
from fleetwatch.viz.coverage import age_at_end, plot_aoi, plot_coverage
from fleetwatch.viz.figures import FIGURES, write_figures
from fleetwatch.viz.info_gain import plot_info_gain
from fleetwatch.viz.palette import LEG_COLORS, STRATEGY_COLORS
from fleetwatch.viz.snapshot import plot_snapshot
from fleetwatch.viz.spacetime import choose_call, plot_spacetime
from fleetwatch.viz.states import state_at
from fleetwatch.viz.summary import TABLE_METRICS, plot_summary


def _by_gid(ax: Any, gid: str) -> list[Any]:
    """Artists of ``ax`` with this gid (the figure modules tag what tests look for)."""
    return [a for a in ax.get_children() if a.get_gid() == gid]


def test_info_gain_one_curve_per_strategy(real_run: RunFolder) -> None:
    """One line per strategy, ending at its total gain, labelled axes, a legend entry each."""
    fig = plot_info_gain(real_run)
    (ax,) = fig.axes
    assert ax.get_xlabel() == "time (min)"
    assert "information gain" in ax.get_ylabel() and "units" in ax.get_ylabel()
    lines = ax.get_lines()
    assert len(lines) == len(real_run.strategies) == 4
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert len(labels) == 4
    for line, name in zip(lines, real_run.strategies, strict=True):
        assert line.get_gid() == f"info-gain-{name}"
        assert line.get_color() == STRATEGY_COLORS[name]
        y = np.asarray(line.get_ydata())
        assert y[0] == 0.0 and np.all(np.diff(y) >= -1e-9)
        assert y[-1] == pytest.approx(real_run.strategy(name).metrics["total_info_gain"], rel=1e-6)


def test_snapshot_shows_fleet_disks_parcels_and_legs(fake_run: RunFolder) -> None:
    """At t = 115 s: 4 drones where state_at puts them, 4 disks of 300 m, open parcels, legs by colour."""
    t = 115.0
    fig = plot_snapshot(fake_run, "decentralized", t)
    (ax,) = fig.axes
    sr = fake_run.strategy("decentralized")
    st = state_at(sr, t, fake_run.network.xy)
    o = fake_run.network.xy.min(axis=0)
    (drones,) = _by_gid(ax, "drones")
    assert isinstance(drones, PathCollection)
    np.testing.assert_allclose(drones.get_offsets(), st.xy - o)
    (disks,) = _by_gid(ax, "comm-disks")
    assert isinstance(disks, PatchCollection)
    assert len(disks.get_paths()) == 4
    # A disk's radius is the communication range: its path extent is 2 R wide.
    ext = disks.get_paths()[0].get_extents()  # paths are in data units (metres)
    assert ext.width == pytest.approx(600.0, rel=1e-6)
    pr = sr.parcels
    (dest,) = _by_gid(ax, "destinations")
    n_open = int(((pr["release_s"] <= t) & ~(pr["delivered_s"] <= t)).sum())
    assert len(dest.get_offsets()) == n_open > 0
    legs = {a.get_gid(): a for a in ax.get_children() if str(a.get_gid()).startswith("leg-")}
    assert set(legs) <= {"leg-deliver", "leg-pickup", "leg-charge"}
    assert "leg-deliver" in legs and "leg-charge" in legs  # drone 0 flies to the charger then
    assert tuple(legs["leg-charge"].get_colors()[0][:3]) == pytest.approx(
        tuple(int(LEG_COLORS["charge"][i : i + 2], 16) / 255 for i in (1, 3, 5))
    )
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"delivering", "to pickup", "to charger", "parcel origin", "parcel destination"} <= set(legend)
    assert "comm. range 300 m" in legend
    assert ax.get_xlabel().startswith("x (m") and ax.get_ylabel() == "y (m)"


def test_snapshot_highlights_merged_drones(fake_run: RunFolder) -> None:
    """Drones of a merge that happened within 30 s get a thicker, vermillion disk edge."""
    sr = fake_run.strategy("decentralized")
    ev = sr.events
    t = float(ev["time_s"][ev["kind"] == "merge"][0])
    members = {int(x) for x in str(ev["cluster"][ev["kind"] == "merge"][0]).split(";")}
    fig = plot_snapshot(fake_run, "decentralized", t + 1.0)
    (disks,) = _by_gid(fig.axes[0], "comm-disks")
    widths = disks.get_linewidths()
    thick = {int(d) for d, w in zip(sr.drone_ids, widths, strict=True) if w > 1.0}
    assert thick == members


def test_choose_call_prefers_large_merges(real_run: RunFolder, fake_run: RunFolder) -> None:
    """The chosen call has the largest k among calls with plans; a merge in the fake run."""
    for run in (real_run, fake_run):
        sr = run.strategy("decentralized")
        cid = choose_call(sr)
        pc = sr.planner_calls
        has_plans = np.isin(pc["call_id"], sr.plans["call_id"])
        assert pc["k"][pc["call_id"] == cid][0] == pc["k"][has_plans].max()
    assert (
        fake_run.strategy().planner_calls["trigger"][
            fake_run.strategy().planner_calls["call_id"] == choose_call(fake_run.strategy())
        ][0]
        == "merge"
    )


def test_spacetime_3d_with_plane_at_replan_time(real_run: RunFolder) -> None:
    """3D axes, planned (solid) and shortest (dashed) routes per drone, a plane at the call time."""
    sr = real_run.strategy("decentralized")
    cid = choose_call(sr)
    t_call = float(sr.planner_calls["time_s"][sr.planner_calls["call_id"] == cid][0])
    fig = plot_spacetime(real_run, "decentralized", cid)
    (ax,) = fig.axes
    assert ax.name == "3d"
    assert ax.get_zlabel() == "time (s)" and ax.get_xlabel() == "x (m)"
    plans = sr.plans.take(sr.plans["call_id"] == cid)
    drones = np.unique(plans["drone"])
    gids = {ln.get_gid(): ln for ln in ax.get_lines()}
    for d in drones:
        assert gids[f"planned-{d}"].get_linestyle() == "-"
        assert gids[f"shortest-{d}"].get_linestyle() == "--"
        z = np.asarray(gids[f"planned-{d}"].get_data_3d()[2])
        assert np.all(np.diff(z) >= 0) and z[0] >= t_call - 60.0
    (plane,) = _by_gid(ax, "replan-plane")
    assert isinstance(plane, Poly3DCollection)
    faces = np.asarray(plane._faces)  # (polygons, vertices, xyz); matplotlib ≥ 3.10 internals
    assert np.allclose(faces[..., 2], t_call)
    lo, hi = ax.get_zlim()
    assert lo < t_call < hi
    assert f"t = {t_call:.0f} s" in " ".join(t.get_text() for t in ax.get_legend().get_texts())


def test_spacetime_unknown_call_is_user_error(fake_run: RunFolder) -> None:
    """Asking for a call id that does not exist is a one-line RunFolderError."""
    with pytest.raises(RunFolderError, match="no planner call 999"):
        plot_spacetime(fake_run, "decentralized", 999)


def test_coverage_and_aoi_maps(real_run: RunFolder) -> None:
    """One panel per strategy; visited segments and ages agree with the trajectory."""
    net = real_run.network
    fig = plot_coverage(real_run)
    maps = [ax for ax in fig.axes if ax.get_visible() and _by_gid(ax, "visited")]
    assert len(maps) == 4
    for ax, name in zip(maps, real_run.strategies, strict=True):
        (vis,) = _by_gid(ax, "visited")
        sr = real_run.strategy(name)
        n_seen = int((sr.visit_counts(sr.horizon_s, net.n_segments) > 0).sum())
        assert len(vis.get_segments()) == n_seen
        assert ax.get_title().startswith(f"{name}: coverage")
    assert any("visits per segment" in a.get_ylabel() for a in fig.axes)
    fig = plot_aoi(real_run)
    maps = [ax for ax in fig.axes if _by_gid(ax, "age")]
    assert len(maps) == 4
    for ax, name in zip(maps, real_run.strategies, strict=True):
        (lc,) = _by_gid(ax, "age")
        assert isinstance(lc, LineCollection)
        np.testing.assert_allclose(lc.get_array(), age_at_end(real_run, name) / 60.0)
    age = age_at_end(real_run, "shortest")
    assert age.max() == pytest.approx(real_run.strategy("shortest").horizon_s)  # never-visited
    assert any("age of information" in a.get_ylabel() for a in fig.axes)


def test_summary_bars_match_metrics(real_run: RunFolder) -> None:
    """Six axes, one bar per strategy with the height of the metric in metrics.json."""
    fig = plot_summary(real_run)
    assert len(fig.axes) == len(TABLE_METRICS) == 6
    for ax, (key, label) in zip(fig.axes, TABLE_METRICS, strict=True):
        assert ax.get_ylabel() == label
        heights = [p.get_height() for p in ax.patches]
        want = [float(real_run.strategy(n).all_metrics.get(key) or 0.0) for n in real_run.strategies]
        np.testing.assert_allclose(np.nan_to_num(heights), np.nan_to_num(want), rtol=1e-9)
        assert [t.get_text() for t in ax.get_xticklabels()] == real_run.strategies


def test_write_figures_png(real_run: RunFolder, tmp_path: Path) -> None:
    """All six figures are written as real, non-blank PNGs; an unknown format is refused.

    (PDF output is checked in ``test_viz_commands.py``.)
    """
    from PIL import Image

    paths = write_figures(real_run, tmp_path / "png", fmt="png", dpi=60)
    assert [p.stem for p in paths] == list(FIGURES)
    for p in paths:
        with Image.open(p) as im:
            assert im.format == "PNG" and im.size[0] > 200
            assert np.asarray(im.convert("L")).std() > 5  # not blank
    with pytest.raises(ConfigError, match="unknown; use png or pdf"):
        write_figures(real_run, tmp_path, fmt="svg")


def test_no_plans_skips_3d_view_with_warning(fake_run_dir: Path, tmp_path: Path) -> None:
    """A strategy that logged no plans gets five figures and a FleetwatchWarning, not an error."""
    import shutil

    from fleetwatch import FleetwatchWarning
    from fleetwatch.runfolder import load_run

    copy = tmp_path / "run"
    shutil.copytree(fake_run_dir, copy)
    (copy / "shortest" / "plans.parquet").unlink()
    run = load_run(copy)
    with pytest.warns(FleetwatchWarning, match="no spatiotemporal figure"):
        paths = write_figures(run, tmp_path / "figs", strategy="shortest", dpi=40)
    assert [p.stem for p in paths] == [f for f in FIGURES if f != "spacetime"]
