"""Information gain over time, one curve per strategy (paper Fig. 3)."""

from __future__ import annotations

from collections.abc import Sequence

from matplotlib.figure import Figure

from fleetwatch.runfolder.read import RunFolder
from fleetwatch.viz._draw import new_figure
from fleetwatch.viz.palette import strategy_color

__all__ = ["plot_info_gain"]


def plot_info_gain(run: RunFolder, strategies: Sequence[str] | None = None) -> Figure:
    """Plot the cumulative information gain against time for each strategy.

    The curve of a strategy is the running sum of ``trajectory.info_gain`` at the arc
    end times ``t_end_s`` (a step function starting at 0); the legend gives the total.

    Parameters
    ----------
    run
        The run folder.
    strategies
        Strategies to draw (default: all in the run, Table I order).

    Returns
    -------
    matplotlib.figure.Figure
        One axes with one line per strategy.
    """
    fig = new_figure(6.4, 4.0)
    ax = fig.add_subplot()
    names = list(strategies) if strategies is not None else run.strategies
    for k, name in enumerate(names):
        sr = run.strategy(name)
        t, g = sr.cumulative_info_gain()
        ax.step(
            t / 60.0,
            g,
            where="post",
            color=strategy_color(name, k),
            lw=1.8,
            label=f"{name} (total {g[-1]:,.0f})",
            gid=f"info-gain-{name}",
        )
    ax.set_xlabel("time (min)")
    ax.set_ylabel("cumulative information gain (units)")
    ax.set_xlim(left=0.0)
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(title="strategy", loc="upper left")
    ax.set_title("Information gain over time")
    return fig
