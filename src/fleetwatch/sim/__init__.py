"""The fleet simulator: four strategies, Table I, run folders (``docs/simulation.md``).

Python API::

    from fleetwatch import Parameters
    from fleetwatch.sim import run, simulate

    result = run(Parameters(), out_dir="runs/demo", progress=True)
    print(result.table)                      # Table I as text
    result.metrics["decentralized"]["coverage_pct"]

    one = simulate(Parameters(seed=3), "decentralized")   # one strategy, no files
    one.metrics, one.tables["trajectory"]
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fleetwatch.information import InformationModel, information_for
from fleetwatch.network import RoadNetwork, load_network
from fleetwatch.params import STRATEGIES, Parameters
from fleetwatch.planner import PlannerOptions
from fleetwatch.runfolder.horizon import common_horizon_metrics
from fleetwatch.runfolder.recompute import RECOMPUTED_KEYS, recompute_metrics
from fleetwatch.runfolder.table import format_text
from fleetwatch.runfolder.write import write_run, write_strategy
from fleetwatch.sim.simulator import SimulationInvariantError, StrategyResult, simulate
from fleetwatch.sim.strategies import check_strategy

__all__ = [
    "RECOMPUTED_KEYS",
    "STRATEGIES",
    "RunResult",
    "SimulationInvariantError",
    "StrategyResult",
    "recompute_metrics",
    "run",
    "simulate",
    "write_run",
    "write_strategy",
]


@dataclass
class RunResult:
    """The outcome of :func:`run`.

    Attributes
    ----------
    params
        The resolved parameters.
    results
        One :class:`StrategyResult` per strategy, in run order; their metrics hold the
        common-horizon keys of the run (``horizon_common_s``, ``aoi_common_pct``,
        ``aoi_normalisation``).
    out_dir
        The run folder, if one was written.
    """

    params: Parameters
    results: dict[str, StrategyResult] = field(default_factory=dict)
    out_dir: Path | None = None

    @property
    def metrics(self) -> dict[str, dict[str, Any]]:
        """Metrics per strategy."""
        return {s: r.metrics for s, r in self.results.items()}

    @property
    def table(self) -> str:
        """Table I (and the run facts) as plain text."""
        return format_text(self.metrics)


def run(
    params: Parameters,
    *,
    strategies: Sequence[str] | None = None,
    out_dir: str | Path | None = None,
    progress: bool = False,
    network: RoadNetwork | None = None,
    info: InformationModel | None = None,
    planner: PlannerOptions | None = None,
    strict: bool = False,
) -> RunResult:
    """Simulate several strategies on the same fleet and orders and build Table I.

    Parameters
    ----------
    params
        Run parameters.
    strategies
        Strategies to run, in order (default: ``params.simulation.strategies``, whose
        default is all four: shortest, distributed, decentralized, centralized).
    out_dir
        Write the run folder there (``docs/simulation.md``); ``None`` writes nothing.
    progress
        Show a progress bar per strategy on stderr.
    network, info, planner, strict
        As in :func:`simulate` (the network is loaded once and shared).

    Returns
    -------
    RunResult
        Each strategy's metrics also at the run's common horizon ``T*``
        (:func:`fleetwatch.runfolder.horizon.common_horizon_metrics`).
    """
    names = list(strategies) if strategies is not None else list(params.simulation.strategies)
    for s in names:
        check_strategy(s)
    if names != list(params.simulation.strategies):
        # The saved config says which strategies the folder holds.
        params = params.replace(**{"simulation.strategies": names})
    net = network if network is not None else load_network(params.network)
    inf = info if info is not None else information_for(net, params)
    out = RunResult(params=params)
    for s in names:
        out.results[s] = simulate(
            params, s, network=net, info=inf, planner=planner, strict=strict, progress=progress
        )
    # Every row of the run is measured over one span, the slowest strategy's horizon.
    for s, extra in common_horizon_metrics(out.metrics).items():
        out.results[s].metrics.update(extra)
    if out_dir is not None:
        out.out_dir = write_run(out_dir, params, out.results)
    return out
