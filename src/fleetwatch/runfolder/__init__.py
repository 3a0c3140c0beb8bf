"""The run-folder contract shared by the simulator, the figures and the experiments.

A run folder is what ``fleetwatch run --out RUN_DIR`` writes: the parameters, the
metrics and the Parquet logs of every strategy (:mod:`~fleetwatch.runfolder.schema`,
``docs/simulation.md``). The simulator writes it with :func:`write_run`; figures,
replay, report and recompute read it with :func:`load_run`.
"""

from fleetwatch._errors import RunFolderError as RunFolderError
from fleetwatch.runfolder.horizon import common_horizon_metrics as common_horizon_metrics
from fleetwatch.runfolder.metrics import metrics_from_logs as metrics_from_logs
from fleetwatch.runfolder.read import Frame as Frame
from fleetwatch.runfolder.read import RunFolder as RunFolder
from fleetwatch.runfolder.read import StrategyRun as StrategyRun
from fleetwatch.runfolder.read import folder_version as folder_version
from fleetwatch.runfolder.read import load_run as load_run
from fleetwatch.runfolder.read import read_frame as read_frame
from fleetwatch.runfolder.recompute import RECOMPUTED_KEYS as RECOMPUTED_KEYS
from fleetwatch.runfolder.recompute import recompute_metrics as recompute_metrics
from fleetwatch.runfolder.schema import FORMAT_VERSION as FORMAT_VERSION
from fleetwatch.runfolder.schema import METRIC_KEYS as METRIC_KEYS
from fleetwatch.runfolder.schema import STRATEGY_ORDER as STRATEGY_ORDER
from fleetwatch.runfolder.schema import TABLES as TABLES
from fleetwatch.runfolder.schema import TIMING_KEYS as TIMING_KEYS
from fleetwatch.runfolder.table import format_markdown as format_markdown
from fleetwatch.runfolder.table import format_text as format_text
from fleetwatch.runfolder.write import StrategyOutput as StrategyOutput
from fleetwatch.runfolder.write import write_run as write_run
from fleetwatch.runfolder.write import write_strategy as write_strategy

__all__ = [
    "FORMAT_VERSION",
    "METRIC_KEYS",
    "RECOMPUTED_KEYS",
    "STRATEGY_ORDER",
    "TABLES",
    "TIMING_KEYS",
    "Frame",
    "RunFolder",
    "RunFolderError",
    "StrategyOutput",
    "StrategyRun",
    "common_horizon_metrics",
    "folder_version",
    "format_markdown",
    "format_text",
    "load_run",
    "metrics_from_logs",
    "read_frame",
    "recompute_metrics",
    "write_run",
    "write_strategy",
]
