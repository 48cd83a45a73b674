"""Wired configurations of the paper's comparison."""

from .ml_cbac import build_mpc_ml_cbac
from .ml_mpc import build_ml_mpc
from .nominal import BuiltDiagram, build_nominal_mpc

__all__ = ["BuiltDiagram", "build_nominal_mpc", "build_mpc_ml_cbac", "build_ml_mpc"]
