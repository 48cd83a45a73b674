"""Wired configurations of the paper's comparison (the registry of named configurations is
:mod:`drake_mlmpc.flight.configurations`)."""

from .adaptive import build_ml_mpc, build_mpc_ml_cbac
from .nominal import build_nominal_mpc
from .wiring import BuiltDiagram, DisturbanceFactory, Viewer
from ..core.moved import module_getattr as _module_getattr

__all__ = ["BuiltDiagram", "DisturbanceFactory", "build_nominal_mpc", "build_mpc_ml_cbac",
           "build_ml_mpc", "Viewer"]


# Names this module held before 0.10 (or 0.5) import from their new places, with a warning.
__getattr__ = _module_getattr(__name__)
