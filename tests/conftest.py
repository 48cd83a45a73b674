"""Fixtures shared by the test modules: the default vehicle, and the shipped model and
metric, loaded once per session."""

import pytest

from drake_mlmpc.model.params import QuadrotorParams


@pytest.fixture(scope="session")
def params():
    return QuadrotorParams()


@pytest.fixture(scope="session")
def basis():
    from drake_mlmpc.learning import load_shipped_model
    return load_shipped_model()


@pytest.fixture(scope="session")
def metric():
    from drake_mlmpc.ccm import load_shipped_metric
    return load_shipped_metric()
