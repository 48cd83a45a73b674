"""Wired configurations of the paper's comparison."""

from .nominal import BuiltDiagram, build_nominal_mpc

__all__ = ["BuiltDiagram", "build_nominal_mpc"]
