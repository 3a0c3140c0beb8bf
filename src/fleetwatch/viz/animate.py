"""An animation of one strategy of a run (like the paper's demo video).

Drones move along the streets, coloured by leg, inside their communication disks;
drones that merge and replan are ringed in vermillion, members in range linked,
for :data:`HIGHLIGHT_S` seconds; flown segments light up in blue and fade back to grey
over the saturation time τ_sat; a clock and the running information gain are shown.
MP4 is written with the ffmpeg binary of the ``imageio-ffmpeg`` package (extra
``viz``), GIF with Pillow (always available with matplotlib).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypedDict, Unpack, cast

import numpy as np
import numpy.typing as npt
from matplotlib.collections import EllipseCollection, LineCollection
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure

from fleetwatch._errors import ConfigError, MissingExtraError
from fleetwatch.runfolder.read import RunFolder, StrategyRun
from fleetwatch.viz._draw import map_axes, network_collection, new_figure, origin, segment_lines
from fleetwatch.viz.palette import HIGHLIGHT, LEG_COLORS, NETWORK, OKABE_ITO, STATION
from fleetwatch.viz.states import DroneTracks

__all__ = ["HIGHLIGHT_S", "FleetAnimation", "VideoOptions", "animate_run", "frame_times"]

HIGHLIGHT_S = 20.0
"""How long (simulated seconds) a merge stays highlighted."""


def frame_times(horizon_s: float, *, fps: float, speed: float, max_frames: int) -> npt.NDArray[np.float64]:
    """Times of the frames: ``speed`` simulated seconds per real second at ``fps``.

    At most ``max_frames`` frames: if the run is longer, the step grows so that the
    whole run fits (the effective speed is then higher than asked).
    """
    if fps <= 0 or speed <= 0 or max_frames < 2:
        raise ConfigError("--fps and --speed must be positive and --max-frames at least 2")
    step = speed / fps
    n = int(np.floor(horizon_s / step)) + 1
    if n > max_frames:
        return np.linspace(0.0, horizon_s, max_frames)
    return np.arange(n, dtype=np.float64) * step


class FleetAnimation:
    """The artists of the animation and how to move them to a time ``t``.

    Parameters
    ----------
    run
        The run folder.
    strategy
        Strategy to animate (default: ``decentralized`` if present).
    width_in
        Figure width in inches (the height follows the network's aspect).
    """

    def __init__(self, run: RunFolder, strategy: str | None = None, *, width_in: float = 7.0) -> None:
        self.run = run
        self.sr: StrategyRun = run.strategy(strategy)
        self.tracks = DroneTracks(self.sr)
        net = run.network
        self.net = net
        self.o = origin(net)
        span = np.ptp(net.xy, axis=0)
        h = float(np.clip(width_in * span[1] / max(span[0], 1.0) + 0.9, 3.0, 12.0))
        self.fig: Figure = new_figure(width_in, h)
        ax = self.fig.add_subplot()
        self.ax = ax
        self.fade_s = float(run.params.information.saturation_s)
        self._grey = np.array(to_rgba(NETWORK))
        self._fresh = np.array(to_rgba(OKABE_ITO["blue"]))
        self.roads = network_collection(net, linewidths=0.6, gid="roads")
        ax.add_collection(self.roads)
        self._segs = segment_lines(net)
        if run.stations.size:
            st = net.xy[run.stations] - self.o
            ax.scatter(st[:, 0], st[:, 1], marker="P", s=60, c=STATION, zorder=4)
        n = self.sr.drone_ids.shape[0]
        R = 2.0 * run.comm_range_m
        self.disks = EllipseCollection(
            np.full(n, R),
            np.full(n, R),
            np.zeros(n),
            units="xy",
            offsets=np.zeros((n, 2)),
            offset_transform=ax.transData,
            facecolors=(0.0, 0.45, 0.7, 0.05),
            edgecolors="#777777",
            linewidths=0.6,
            zorder=2,
        )
        ax.add_collection(self.disks)
        self.links = LineCollection([], colors=HIGHLIGHT, linewidths=1.6, zorder=3)
        ax.add_collection(self.links)
        self.drones = ax.scatter(
            np.zeros(n),
            np.zeros(n),
            s=36,
            c=[LEG_COLORS["idle"]] * n,
            edgecolors="black",
            linewidths=0.7,
            zorder=5,
        )
        map_axes(ax, net)
        # No ticks (they cost more to draw than the fleet); a scale bar instead.
        ax.set_axis_off()
        bar_m = float(10 ** np.floor(np.log10(max(span.max(), 10.0) / 4)))
        from mpl_toolkits.axes_grid1.anchored_artists import (
            AnchoredSizeBar,
        )

        ax.add_artist(
            AnchoredSizeBar(
                ax.transData,
                bar_m,
                f"{bar_m:.0f} m",
                "lower right",
                pad=0.4,
                frameon=False,
                size_vertical=bar_m / 40,
            )
        )
        self.clock = ax.text(
            0.01,
            0.99,
            "",
            transform=ax.transAxes,
            va="top",
            ha="left",
            fontsize=9,
            family="monospace",
            bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none"},
        )
        ax.set_title(f"{self.sr.name} — {n} drones")
        self._t_gain, self._gain = self.sr.cumulative_info_gain()
        ev = self.sr.events
        m = self.sr.cluster_events()
        self._merge_t = ev["time_s"][m]
        self._merge_cluster = ev["cluster"][m]
        tr = self.sr.trajectory
        order = np.argsort(tr["t_end_s"], kind="stable")
        self._vis_t = tr["t_end_s"][order]
        self._vis_s = tr["segment"][order]

    def update(self, t: float) -> None:
        """Move every artist to time ``t`` (seconds)."""
        states = self.tracks.state_at(t, self.net.xy)
        pos = states.xy - self.o
        self.drones.set_offsets(pos)
        self.drones.set_facecolor([LEG_COLORS.get(str(s), LEG_COLORS["idle"]) for s in states.state])
        self.disks.set_offsets(pos)
        # Segment colours: fresh blue fading to grey over τ_sat since the last visit.
        k = int(np.searchsorted(self._vis_t, t, side="right"))
        last = np.full(self.net.n_segments, -np.inf)
        np.maximum.at(last, self._vis_s[:k], self._vis_t[:k])
        fresh = np.clip(1.0 - (t - last) / self.fade_s, 0.0, 1.0)
        colors = self._grey[None, :] * (1.0 - fresh[:, None]) + self._fresh[None, :] * fresh[:, None]
        self.roads.set_color(cast(Any, colors))
        self.roads.set_linewidth(cast(Any, 0.6 + 1.6 * fresh))
        # Clusters that merged within HIGHLIGHT_S.
        recent = (self._merge_t <= t) & (self._merge_t > t - HIGHLIGHT_S)
        index = {int(d): i for i, d in enumerate(states.drone)}
        ringed: set[int] = set()
        links = []
        for cl in set(self._merge_cluster[recent].tolist()):
            members = [
                index[int(m)] for m in cl.split(";") if m.strip().lstrip("-").isdigit() and int(m) in index
            ]
            ringed.update(members)
            # Link members in range of each other: the communication graph of the cluster
            # (all pairs would be a tangle for the large clusters of a 30-drone fleet).
            links += [
                [pos[a], pos[b]]
                for i, a in enumerate(members)
                for b in members[i + 1 :]
                if np.hypot(*(pos[a] - pos[b])) <= self.run.comm_range_m
            ]
        self.links.set_segments(links)
        self.disks.set_edgecolor([HIGHLIGHT if i in ringed else "#777777" for i in range(len(pos))])
        self.disks.set_linewidth([2.0 if i in ringed else 0.6 for i in range(len(pos))])
        j = int(np.searchsorted(self._t_gain, t, side="right")) - 1
        gain = float(self._gain[max(j, 0)])
        mm, ss = divmod(int(t), 60)
        self.clock.set_text(f"t = {mm:02d}:{ss:02d}   info gain {gain:,.0f}")


def _writer(out: Path, fps: int) -> tuple[Any, dict[str, Any]]:
    """The movie writer for ``out`` and the rc settings it needs."""
    from matplotlib import animation

    suffix = out.suffix.lower()
    if suffix == ".gif":
        return animation.PillowWriter(fps=fps), {}
    if suffix == ".mp4":
        try:
            import imageio_ffmpeg
        except ImportError:
            raise MissingExtraError("MP4 output", "viz") from None
        # yuv420p: the pixel format every player decodes.
        writer = animation.FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
        return writer, {"animation.ffmpeg_path": imageio_ffmpeg.get_ffmpeg_exe()}
    raise ConfigError(f"animation file {out.name!r} must end in .mp4 or .gif")


class VideoOptions(TypedDict, total=False):
    """Keyword options of :func:`animate_run` that shape the video (see there)."""

    fps: int
    speed: float
    max_frames: int
    dpi: int


@dataclass(frozen=True)
class _Video:
    fps: int = 10
    speed: float = 30.0
    max_frames: int = 600
    dpi: int = 100


def animate_run(
    run: RunFolder,
    out: str | Path,
    *,
    strategy: str | None = None,
    progress: bool = True,
    on_frame: Callable[[int, float], None] | None = None,
    **video: Unpack[VideoOptions],
) -> Path:
    """Write the animation of one strategy to ``out`` (``.mp4`` or ``.gif``).

    Parameters
    ----------
    run
        The run folder.
    out
        Output file; its suffix picks the format.
    strategy
        Strategy to animate (default: ``decentralized`` if present).
    progress
        Show a tqdm progress bar on stderr.
    on_frame
        Called with ``(frame index, t)`` after each frame is drawn (for tests).
    **video
        Keyword options (:class:`VideoOptions`):

        ``fps``
            Frames per second of the video (default 10).
        ``speed``
            Simulated seconds per real second (default 30).
        ``max_frames``
            Upper bound on the number of frames (default 600; see :func:`frame_times`).
        ``dpi``
            Resolution (default 100).

    Returns
    -------
    pathlib.Path
        The file written.
    """
    import matplotlib
    from tqdm import tqdm

    opts = _Video(**video)
    fps, speed, max_frames, dpi = opts.fps, opts.speed, opts.max_frames, opts.dpi
    path = Path(out)
    writer, rc = _writer(path, fps)
    anim = FleetAnimation(run, strategy)
    # H.264 needs even frame sizes in pixels.
    w, h = (2 * max(1, round(float(v) * dpi / 2)) / dpi for v in anim.fig.get_size_inches())
    anim.fig.set_size_inches(w, h)
    # Lay out once, then freeze: a constrained layout per frame costs more than the frame.
    anim.update(0.0)
    anim.fig.canvas.draw()
    anim.fig.set_layout_engine("none")
    times = frame_times(anim.sr.horizon_s, fps=fps, speed=speed, max_frames=max_frames)
    path.parent.mkdir(parents=True, exist_ok=True)
    with (
        matplotlib.rc_context(cast(Any, rc)),
        writer.saving(anim.fig, str(path), dpi),
        tqdm(total=times.size, unit="frame", desc=f"animate {anim.sr.name}", disable=not progress) as bar,
    ):
        for i, t in enumerate(times):
            anim.update(float(t))
            writer.grab_frame()
            if on_frame is not None:
                on_frame(i, float(t))
            bar.update(1)
    return path
