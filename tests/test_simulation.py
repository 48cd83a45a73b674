"""Closed-loop flights of the nominal configuration on the paper's figure-8.

One full figure-8 (8 s) each, calm and with the paper's 12 m/s crosswind.

Threshold for the calm flight: 5 cm RMSE. The planner sees the true model
except for ground effect, so what is left is the tracking lag of the position
loop and the ground-effect push at the 0.12 m dip; 5 cm is under a third of the
rotor radius, a sixth of the paper's nominal-MPC RMSE (0.297 m, with wind),
and three times what the configuration achieves here, so a regression that
triples the error fails.
"""

import numpy as np
import pytest

from drake_mlmpc.diagrams.nominal import build_nominal_mpc
from drake_mlmpc.scenario.scenario import figure8
from drake_mlmpc.flight.simulation import simulate

DURATION = 8.0
CALM_RMSE_LIMIT = 0.05


@pytest.fixture(scope="module")
def calm():
    return simulate(build_nominal_mpc(figure8(0.0, duration=DURATION)))


@pytest.fixture(scope="module")
def windy():
    return simulate(build_nominal_mpc(figure8(12.0, duration=DURATION)))


@pytest.mark.slow
def test_calm_figure8_is_tracked(calm):
    assert calm.failures == 0
    assert calm.solves == round(DURATION / 0.2)
    assert calm.rmse < CALM_RMSE_LIMIT
    # It really flew the figure: the x and z spans match the reference's.
    span = calm.states[:, [0, 2]].max(axis=0) - calm.states[:, [0, 2]].min(axis=0)
    ref_span = calm.references[:, [0, 2]].max(axis=0) - calm.references[:, [0, 2]].min(axis=0)
    np.testing.assert_allclose(span, ref_span, rtol=0.05)


@pytest.mark.slow
def test_ground_effect_pushes_the_vehicle_up_at_the_dip(calm):
    low = calm.references[:, 2] < 0.2
    assert np.any(low)
    # Near the ground the vehicle flies above the reference: unmodelled extra thrust.
    assert np.mean(calm.states[low, 2] - calm.references[low, 2]) > 0.005


@pytest.mark.slow
def test_crosswind_makes_the_nominal_configuration_measurably_worse(calm, windy):
    assert windy.failures == 0
    assert windy.rmse > 3.0 * calm.rmse
    assert windy.rmse > 0.08
    # The error is the drift downwind (+y), which the nominal planner cannot know about.
    assert np.mean(windy.states[len(windy.states) // 2:, 1]) > 0.08
