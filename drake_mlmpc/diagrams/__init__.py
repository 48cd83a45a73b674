"""Wired configurations of the paper's comparison (the registry of named configurations is
:mod:`drake_mlmpc.configurations`)."""

from .adaptive import build_ml_mpc, build_mpc_ml_cbac
from .nominal import build_nominal_mpc
from .wiring import BuiltDiagram, DisturbanceFactory, Viewer

__all__ = ["BuiltDiagram", "DisturbanceFactory", "build_nominal_mpc", "build_mpc_ml_cbac",
           "build_ml_mpc", "Viewer"]
