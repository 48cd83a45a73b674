"""L1 adaptive augmentation: its adaptation law, a force step it rejects (and the baseline
loop without it does not), and the windy figure-8."""

import math
from dataclasses import replace

import numpy as np
import pytest

from drake_mlmpc.flight import configurations
from drake_mlmpc.flight.runner import fly
from drake_mlmpc.model.params import L1Params, VehicleModel
from drake_mlmpc.systems.l1 import l1_adaptation

from test_indi import HOVER, STEP, ForceStep


def test_the_adaptation_law_is_the_piecewise_constant_one_for_a_diagonal_predictor():
    """sigma = -m Phi^-1 e^(A_s T) v_tilde, Phi = A_s^-1 (e^(A_s T) - I), A_s = -a I: for a
    small T it tends to -m v_tilde / T (the force that undoes the error in one sample)."""
    a, T, m = 20.0, 0.005, 1.2
    A = -a * np.eye(3)
    expm = math.exp(-a * T) * np.eye(3)
    phi = np.linalg.inv(A) @ (expm - np.eye(3))
    error = np.array([0.01, -0.02, 0.005])
    np.testing.assert_allclose(l1_adaptation(error, m, a, T),
                               -m * np.linalg.solve(phi, expm @ error), rtol=1e-12)
    assert l1_adaptation(error, m, a, 1e-6)[0] == pytest.approx(-m * error[0] / 1e-6, rel=1e-4)


def _deflection(params, vehicle):
    run = fly("l1", replace(HOVER, vehicle=VehicleModel(kind=vehicle)), params=params,
              disturbance=lambda s: ForceStep())
    late = run.result.times >= 2.0
    return (run.result.states[late, 0] - run.result.references[late, 0]).mean()


@pytest.mark.parametrize("vehicle", ["ideal", "realistic"])
def test_l1_rejects_a_force_step_and_the_baseline_without_adaptation_does_not(vehicle):
    """2 N from t = 1 s: the baseline PD sags F / (m k_p) (5.6 cm at the tuned k_p = 36); with
    the adaptation the deflection a second later is a fifth of that or less."""
    assert configurations.get("l1").params == L1Params()
    baseline = _deflection({"adaptation": False}, vehicle)
    assert baseline == pytest.approx(STEP[0] / (HOVER.quadrotor.mass * L1Params().k_p),
                                     rel=0.1)
    assert abs(_deflection(None, vehicle)) < 0.2 * baseline


@pytest.mark.slow
@pytest.mark.parametrize("vehicle", ["ideal", "realistic"])
def test_l1_flies_the_windy_figure8_far_better_than_its_baseline(vehicle):
    """The windy figure-8: within a centimetre and a quarter of the baseline's error on the
    ideal vehicle; under half of it on the realistic one, as INDI's increment (measured 16.1
    against 56.9 mm at the tuned K_p 36: the rotors' lag and the late state leave less to
    the adaptation)."""
    from drake_mlmpc.scenario.experiments import experiment_scenarios
    scenario = replace(experiment_scenarios("figure8", "rti")[0],
                       vehicle=VehicleModel(kind=vehicle))
    adapted = fly("l1", scenario).metrics["rmse"]
    baseline = fly("l1", scenario, params={"adaptation": False}).metrics["rmse"]
    assert adapted < (0.25 if vehicle == "ideal" else 0.5) * baseline, (adapted, baseline)
    assert vehicle != "ideal" or adapted < 0.01
