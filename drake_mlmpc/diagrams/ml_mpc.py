"""Configuration 3 of the paper, the full method: ML-MPC + CBAC + adaptive estimator
(built by :func:`drake_mlmpc.diagrams.ml_cbac.build_ml_mpc`, which shares its wiring with
configuration 2)."""

from .ml_cbac import build_ml_mpc

__all__ = ["build_ml_mpc"]
