"""The learned model and the contraction metric a run flies: given objects, files, or the
shipped ones."""

from __future__ import annotations

from typing import Optional


def load_artefacts(model: Optional[str] = None, metric_file: Optional[str] = None,
                   basis=None, metric=None):
    """(basis, metric): the given ``basis`` and ``metric`` objects, else read from the
    files ``model`` and ``metric_file`` (None: the shipped ones); a file that cannot be
    used raises ModelFileError or MetricFileError naming it."""
    # Imported here: the ccm package brings cvxpy, which a run loading no file never needs.
    from ..ccm import load_metric
    from ..learning import load_model
    return (load_model(model) if basis is None else basis,
            load_metric(metric_file) if metric is None else metric)
