"""fleetwatch: delivery drones that monitor city traffic on the way.

The public API is re-exported here; everything else is internal.
"""

from __future__ import annotations

from fleetwatch._errors import (
    ConfigError as ConfigError,
)
from fleetwatch._errors import (
    FleetwatchError as FleetwatchError,
)
from fleetwatch._errors import (
    FleetwatchWarning as FleetwatchWarning,
)
from fleetwatch._errors import (
    MissingExtraError as MissingExtraError,
)
from fleetwatch._errors import (
    NetworkError as NetworkError,
)
from fleetwatch._errors import (
    NetworkWarning as NetworkWarning,
)
from fleetwatch._errors import (
    PlanningError as PlanningError,
)
from fleetwatch._version import __version__ as __version__
from fleetwatch.information import InformationModel as InformationModel
from fleetwatch.information import beta_from_spec as beta_from_spec
from fleetwatch.network import NetworkSummary as NetworkSummary
from fleetwatch.network import RoadNetwork as RoadNetwork
from fleetwatch.network import ShortestPaths as ShortestPaths
from fleetwatch.network import builtin_network as builtin_network
from fleetwatch.network import eixample_network as eixample_network
from fleetwatch.network import load_network as load_network
from fleetwatch.params import Parameters as Parameters

__all__ = [
    "ConfigError",
    "FleetwatchError",
    "FleetwatchWarning",
    "InformationModel",
    "MissingExtraError",
    "NetworkError",
    "NetworkSummary",
    "NetworkWarning",
    "Parameters",
    "PlanningError",
    "RoadNetwork",
    "ShortestPaths",
    "__version__",
    "beta_from_spec",
    "builtin_network",
    "eixample_network",
    "load_network",
]
