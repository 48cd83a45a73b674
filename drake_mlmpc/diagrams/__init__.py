"""Wired configurations of the paper's comparison."""

from .ml_cbac import build_mpc_ml_cbac
from .nominal import BuiltDiagram, build_nominal_mpc

__all__ = ["BuiltDiagram", "build_nominal_mpc", "build_mpc_ml_cbac"]
