"""Contraction metric synthesis (Problem 1), the fitted metric, and the bounds of Theorem 1
and Corollaries 1-2."""

from .bounds import (chi2_radius, corollary1_bound, corollary2_error_bound, in_uncertainty_set,
                     parameter_bound, theorem1_lmi_holds, theorem1_rate)
from .metric import (SHIPPED_METRIC, ContractionMetric, MetricFileError, load_metric,
                     load_shipped_metric, yaw_rotation_9)
from .synthesis import SynthesisConfig, SynthesisError, contraction_residual, synthesize, verify

__all__ = ["chi2_radius", "corollary1_bound", "corollary2_error_bound", "in_uncertainty_set",
           "parameter_bound", "theorem1_lmi_holds", "theorem1_rate", "SHIPPED_METRIC",
           "ContractionMetric", "MetricFileError", "load_metric", "load_shipped_metric", "yaw_rotation_9",
           "SynthesisConfig", "SynthesisError", "contraction_residual", "synthesize", "verify"]
