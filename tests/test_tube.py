"""Corollary 2's tube along a flight of configuration 2 in the paper's 12 m/s crosswind."""

import numpy as np
import pytest

from drake_mlmpc.ccm.tube import tube_along_flight
from drake_mlmpc.diagrams import build_mpc_ml_cbac
from drake_mlmpc.scenarios import figure8
from drake_mlmpc.simulation import simulate

DELTA = 0.05


@pytest.fixture(scope="module")
def windy_flight(basis, metric):
    scenario = figure8(12.0, duration=6.0)
    result = simulate(build_mpc_ml_cbac(scenario, basis=basis, metric=metric))
    return scenario, basis, metric, result


@pytest.mark.slow
def test_error_stays_inside_the_tube_after_convergence(windy_flight):
    scenario, basis, metric, result = windy_flight
    assert result.failures == 0
    # The estimator has converged after 2 s (see test_estimator); d_bar bounds the
    # learned model's leftover (the held-out RMS error is ~0.1 N on 1 kg, d_bar is 5x
    # that), eps_bar the residual's finite-difference error in this noise-free run.
    check = tube_along_flight(result, metric, basis, scenario, DELTA, t_converged=2.0,
                              d_bar=0.5, eps_bar=0.1)
    assert check.alpha_bar > 0
    assert np.all(np.isfinite(check.tube)) and np.all(check.tube > 0)
    assert check.fraction >= 1 - DELTA
    # The flight really is disturbed: the tracking error is tens of centimetres.
    assert check.error.max() > 0.1


@pytest.mark.slow
def test_tube_tightens_with_a_larger_failure_probability(windy_flight):
    scenario, basis, metric, result = windy_flight
    strict = tube_along_flight(result, metric, basis, scenario, 0.01, 2.0, 0.5, 0.1)
    loose = tube_along_flight(result, metric, basis, scenario, 0.2, 2.0, 0.5, 0.1)
    assert np.all(strict.tube > loose.tube)
