"""Wired configurations of the paper's comparison (the registry of named configurations is
:mod:`drake_mlmpc.flight.configurations`), and the wiring helpers a configuration of one's
own is built from (:mod:`~drake_mlmpc.diagrams.wiring`: the scenario's vehicle, its
reference, its loggers, an estimator, the Meshcat drawing)."""

from ..core.moved import module_getattr as _module_getattr
from .adaptive import build_ml_mpc, build_mpc_ml_cbac
from .nominal import build_nominal_mpc
from .wiring import (BuiltDiagram, DisturbanceFactory, Vehicle, Viewer, add_estimator,
                     add_imu, add_loggers, add_plant_loop, add_reference, add_scenario_vehicle,
                     add_tracking, add_visualization, check_scenario, make_disturbance)

__all__ = ["BuiltDiagram", "DisturbanceFactory", "build_nominal_mpc", "build_mpc_ml_cbac",
           "build_ml_mpc", "Viewer", "Vehicle", "add_estimator", "add_imu", "add_loggers",
           "add_plant_loop", "add_reference", "add_scenario_vehicle", "add_tracking",
           "add_visualization", "check_scenario", "make_disturbance"]


# Names this module held before 0.10 (or 0.5) import from their new places, with a warning.
__getattr__ = _module_getattr(__name__)
