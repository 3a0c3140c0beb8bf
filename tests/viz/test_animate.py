"""The animation: frame times, artists at a time, GIF and MP4 files."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from fleetwatch import ConfigError
from fleetwatch.runfolder import RunFolder
from fleetwatch.viz.animate import FleetAnimation, animate_run, frame_times
from fleetwatch.viz.states import state_at

from .conftest import require


def test_frame_times_speed_and_cap() -> None:
    """speed/fps simulated seconds per frame; a long run is squeezed into max_frames."""
    t = frame_times(100.0, fps=10, speed=30, max_frames=600)
    assert t[0] == 0.0 and t[1] == pytest.approx(3.0) and t[-1] <= 100.0 and t.size == 34
    t = frame_times(10_000.0, fps=10, speed=30, max_frames=50)
    assert t.size == 50 and t[-1] == pytest.approx(10_000.0)
    with pytest.raises(ConfigError):
        frame_times(10.0, fps=0, speed=1, max_frames=10)


def test_update_moves_drones_disks_and_fades_segments(fake_run: RunFolder) -> None:
    """After update(t): drones and disks at state_at(t), flown segments blue, clock and gain set."""
    anim = FleetAnimation(fake_run, "decentralized")
    sr = anim.sr
    o = fake_run.network.xy.min(axis=0)
    anim.update(0.0)
    grey = anim.roads.get_colors().copy()
    t = 120.0
    anim.update(t)
    st = state_at(sr, t, fake_run.network.xy)
    np.testing.assert_allclose(anim.drones.get_offsets(), st.xy - o)
    np.testing.assert_allclose(anim.disks.get_offsets(), st.xy - o)
    visited = sr.visit_counts(t, fake_run.network.n_segments) > 0
    colors = anim.roads.get_colors()
    changed = np.any(np.abs(colors - grey) > 1e-6, axis=1)
    assert np.array_equal(changed, visited) and visited.any()
    assert anim.clock.get_text().startswith("t = 02:00")
    done = sr.trajectory["info_gain"][sr.trajectory["t_end_s"] <= t].sum()
    assert f"{done:,.0f}" in anim.clock.get_text()
    # During a merge the members' disks are ringed and linked.
    ev = sr.events
    tm = float(ev["time_s"][ev["kind"] == "merge"][0])
    anim.update(tm + 1.0)
    assert len(anim.links.get_segments()) >= 1
    assert sum(w > 1.0 for w in anim.disks.get_linewidths()) >= 2


def test_gif_has_the_frames(real_run: RunFolder, tmp_path: Path) -> None:
    """A GIF with max_frames frames of the figure's size, and frames that differ."""
    from PIL import Image

    seen: list[float] = []
    out = animate_run(
        real_run,
        tmp_path / "a.gif",
        fps=5,
        speed=60,
        max_frames=8,
        dpi=40,
        progress=False,
        on_frame=lambda i, t: seen.append(t),
    )
    assert len(seen) == 8 and seen[-1] == pytest.approx(real_run.strategy().horizon_s)
    with Image.open(out) as im:
        assert im.n_frames == 8
        im.seek(0)
        first = np.asarray(im.convert("RGB"), dtype=float)
        im.seek(7)
        last = np.asarray(im.convert("RGB"), dtype=float)
    assert first.std() > 5 and np.abs(first - last).mean() > 0.1


def test_mp4_through_imageio_ffmpeg(fake_run: RunFolder, tmp_path: Path) -> None:
    """MP4 via the ffmpeg of imageio-ffmpeg: decodes back to the number of frames written."""
    imageio_ffmpeg = require("imageio_ffmpeg", "MP4 needs the 'viz' extra")
    out = animate_run(fake_run, tmp_path / "a.mp4", fps=5, speed=60, max_frames=6, dpi=40, progress=False)
    # Decode the whole file with the same ffmpeg; it reports the frames it read.
    res = subprocess.run(
        [imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i", str(out), "-f", "null", "-"],
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    )
    frames = re.findall(r"frame=\s*(\d+)", res.stderr)
    assert frames and int(frames[-1]) == 6
    size = re.search(r"Video: h264.*?, (\d+)x(\d+)", res.stderr)
    assert size is not None
    w, h = int(size.group(1)), int(size.group(2))
    assert w % 2 == 0 and h % 2 == 0 and w > 100


def test_bad_suffix(fake_run: RunFolder, tmp_path: Path) -> None:
    """An output that is neither .mp4 nor .gif is a ConfigError naming both."""
    with pytest.raises(ConfigError, match=r"\.mp4 or \.gif"):
        animate_run(fake_run, tmp_path / "a.avi", progress=False)


def test_mp4_without_ffmpeg_names_the_extra(
    fake_run: RunFolder, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Without imageio-ffmpeg, asking for MP4 says to install the 'viz' extra."""
    import sys

    from fleetwatch import MissingExtraError

    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # makes the import fail
    with pytest.raises(MissingExtraError, match=r"fleetwatch\[viz\]"):
        animate_run(fake_run, tmp_path / "a.mp4", progress=False)
