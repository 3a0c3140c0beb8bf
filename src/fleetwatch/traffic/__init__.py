"""Car traffic from Eclipse SUMO as ground truth for the fleet's traffic information.

The drones' reward (paper eq. 1) is a proxy for what the fleet learns about traffic.
This package checks it against a simulated city: it bridges a fleetwatch network to
SUMO (:mod:`.bridge`), draws a seeded car demand with a peak (:mod:`.demand`), runs
SUMO and records the true state per segment direction and minute (:mod:`.simulate`,
:mod:`.record`, :mod:`.build`). ``docs/traffic.md`` documents the model.

Everything that runs SUMO needs the ``traffic`` extra (``pip install
"fleetwatch[traffic]"``); reading a recorded study needs only pyarrow.
"""

from __future__ import annotations

from fleetwatch.traffic._sumo import TrafficError
from fleetwatch.traffic.beta import beta_from_traffic, beta_from_traffic_data
from fleetwatch.traffic.bridge import SumoNetwork, arc_edge_id, sumo_network, sumo_network_from_osm
from fleetwatch.traffic.build import build_traffic
from fleetwatch.traffic.data import TrafficData, load_traffic, traffic_from_arrays
from fleetwatch.traffic.demand import Trips, demand_rate, make_trips
from fleetwatch.traffic.estimators import KalmanEstimator, RelaxationEstimator, VariablePrior, calibrate_prior
from fleetwatch.traffic.evaluate import EvaluationOptions, StrategyEvaluation, evaluate_run_scans
from fleetwatch.traffic.online_beta import OnlineBeta, information_with_beta, scan_value
from fleetwatch.traffic.settings import TrafficParams
from fleetwatch.traffic.streets import STREET_PROFILES, StreetProfile, street_profiles
from fleetwatch.traffic.study import run_traffic_study

__all__ = [
    "STREET_PROFILES",
    "EvaluationOptions",
    "KalmanEstimator",
    "OnlineBeta",
    "RelaxationEstimator",
    "StrategyEvaluation",
    "StreetProfile",
    "SumoNetwork",
    "TrafficData",
    "TrafficError",
    "TrafficParams",
    "Trips",
    "VariablePrior",
    "arc_edge_id",
    "beta_from_traffic",
    "beta_from_traffic_data",
    "build_traffic",
    "calibrate_prior",
    "demand_rate",
    "evaluate_run_scans",
    "information_with_beta",
    "load_traffic",
    "make_trips",
    "run_traffic_study",
    "scan_value",
    "street_profiles",
    "sumo_network",
    "sumo_network_from_osm",
    "traffic_from_arrays",
]
