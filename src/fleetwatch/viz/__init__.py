"""Figures, animation and offline browser replay of run folders (``docs/figures.md``).

Everything is drawn from a run folder written by ``fleetwatch run --out``; nothing is
simulated again::

    from fleetwatch.viz import load_run, write_figures, write_replay

    run = load_run("runs/demo")
    write_figures(run, "runs/demo/figures", fmt="pdf")
    write_replay(run, "runs/demo/replay.html")
"""

from __future__ import annotations

from fleetwatch._errors import RunFolderError as RunFolderError
from fleetwatch.runfolder.read import RunFolder as RunFolder
from fleetwatch.runfolder.read import StrategyRun as StrategyRun
from fleetwatch.runfolder.read import load_run as load_run
from fleetwatch.viz.animate import FleetAnimation as FleetAnimation
from fleetwatch.viz.animate import animate_run as animate_run
from fleetwatch.viz.coverage import plot_aoi as plot_aoi
from fleetwatch.viz.coverage import plot_coverage as plot_coverage
from fleetwatch.viz.figures import FIGURES as FIGURES
from fleetwatch.viz.figures import write_figures as write_figures
from fleetwatch.viz.info_gain import plot_info_gain as plot_info_gain
from fleetwatch.viz.replay import replay_html as replay_html
from fleetwatch.viz.replay import write_replay as write_replay
from fleetwatch.viz.snapshot import plot_snapshot as plot_snapshot
from fleetwatch.viz.spacetime import choose_call as choose_call
from fleetwatch.viz.spacetime import plot_spacetime as plot_spacetime
from fleetwatch.viz.states import DroneStates as DroneStates
from fleetwatch.viz.states import DroneTracks as DroneTracks
from fleetwatch.viz.states import state_at as state_at
from fleetwatch.viz.summary import plot_summary as plot_summary

__all__ = [
    "FIGURES",
    "DroneStates",
    "DroneTracks",
    "FleetAnimation",
    "RunFolder",
    "RunFolderError",
    "StrategyRun",
    "animate_run",
    "choose_call",
    "load_run",
    "plot_aoi",
    "plot_coverage",
    "plot_info_gain",
    "plot_snapshot",
    "plot_spacetime",
    "plot_summary",
    "replay_html",
    "state_at",
    "write_figures",
    "write_replay",
]
