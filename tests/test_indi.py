"""INDI, the practitioners' wind controller: its filter, its increment, a force step it
rejects (and does not without the increment), the figure-8 in a 12 m/s wind, and the
planner it flies on obstacle courses."""

import math
from dataclasses import replace

import numpy as np
import pytest
from pydrake.systems.framework import LeafSystem

from drake_mlmpc.flight import configurations
from drake_mlmpc.flight.runner import build, fly
from drake_mlmpc.model.params import IndiParams, VehicleModel
from drake_mlmpc.model.trajectories import Figure8
from drake_mlmpc.scenario.scenario import Scenario
from drake_mlmpc.systems.indi import indi_thrust_vector, lowpass_coefficients, lowpass_step

STEP = np.array([2.0, 0.0, 0.0])  # [N], from t = 1 s
HOVER = Scenario(name="hover", duration=3.0,
                 reference=Figure8(centre=(0.0, 0.0, 1.0), amplitude_x=0.0, amplitude_z=0.0))


class ForceStep(LeafSystem):
    """A known disturbance: ``STEP`` from t = 1 s. Ports: state -> disturbance_force."""

    def __init__(self):
        super().__init__()
        self.DeclareVectorInputPort("state", 12)
        self.DeclareVectorOutputPort("disturbance_force", 3, self._calc,
                                     prerequisites_of_calc={self.time_ticket()})

    def _calc(self, context, output):
        output.SetFromVector(STEP if context.get_time() >= 1.0 else np.zeros(3))


def test_the_filter_is_a_unit_gain_butterworth_that_cuts_above_its_cutoff():
    b, a = lowpass_coefficients(30.0, 200.0)
    assert b.sum() / a.sum() == pytest.approx(1.0)
    t = np.arange(0, 2.0, 1 / 200.0)
    for frequency, gain in ((2.0, 1.0), (90.0, 0.1)):
        x, z, y = np.sin(2 * math.pi * frequency * t), np.zeros((2, 1)), []
        for v in x:
            out, z = lowpass_step(np.array([v]), z, b, a)
            y.append(out[0])
        amplitude = np.abs(np.array(y[200:])).max()
        assert (amplitude > 0.95) if gain == 1.0 else (amplitude < gain)
    with pytest.raises(ValueError, match="half the rate"):
        lowpass_coefficients(120.0, 200.0)


def test_the_increment_adds_the_missing_acceleration_to_the_applied_thrust():
    applied, measured, wanted = np.array([0.0, 0.0, 9.81]), np.array([0.3, 0.0, 0.0]), np.zeros(3)
    np.testing.assert_allclose(indi_thrust_vector(applied, measured, wanted, 1.0),
                               [-0.3, 0.0, 9.81])


def _step_deflection(params, vehicle="realistic"):
    """(mean, largest) x error over the last second, a second after the step [m]."""
    run = fly("indi", replace(HOVER, vehicle=VehicleModel(kind=vehicle)), params=params,
              disturbance=lambda s: ForceStep())
    late = run.result.times >= 2.0
    error = run.result.states[late, 0] - run.result.references[late, 0]
    return error.mean(), np.abs(error).max()


@pytest.mark.parametrize("vehicle", ["ideal", "realistic"])
def test_indi_rejects_a_force_step_and_a_pd_without_the_increment_does_not(vehicle):
    """2 N from t = 1 s: INDI cancels it within a second (the measured acceleration holds it;
    what is left is the IMU's noise, bias and vibration through the increment: under a
    millimetre on the ideal vehicle, under a tenth of the sag on the realistic one, whose
    rotors lag and whose state arrives late); the same loop without the increment sags
    F / (m k_p) downwind (4.1 cm at the tuned k_p = 49)."""
    sag = STEP[0] / (HOVER.quadrotor.mass * IndiParams().k_p)
    mean, largest = _step_deflection(None, vehicle)
    if vehicle == "ideal":
        assert abs(mean) < 0.001 and largest < 0.005
    else:
        assert abs(mean) < 0.1 * sag and largest < 0.3 * sag, (mean, largest)
    mean_pd, _ = _step_deflection({"increment": False}, vehicle)
    assert mean_pd == pytest.approx(sag, rel=0.1)


def test_indi_is_registered_with_its_parameters_and_flies_a_plan_on_obstacle_courses():
    assert configurations.get("indi").params == IndiParams()
    from drake_mlmpc.scenario.scenario import preset
    course = replace(preset("pillar"), duration=0.5)
    names = {s.get_name() for s in build("indi", course).diagram.GetSystems()}
    assert "planner" in names  # the reference crosses the pillar: INDI flies the nominal plan
    free = {s.get_name() for s in build("indi", HOVER).diagram.GetSystems()}
    assert "planner" not in free and {"indi", "imu", "feed_forward"} <= free


@pytest.mark.slow
def test_indi_flies_the_windy_figure8_within_3_mm_on_the_ideal_vehicle():
    """The target on the ideal vehicle (a textbook INDI flies 2.1 mm there), at the gains
    tuned on the realistic one."""
    from drake_mlmpc.scenario.experiments import experiment_scenarios
    scenario = replace(experiment_scenarios("figure8", "rti")[0],
                       vehicle=VehicleModel(kind="ideal"))
    run = fly("indi", scenario)
    assert run.metrics["rmse"] <= 0.003, run.metrics["rmse"]


@pytest.mark.slow
def test_indi_on_the_realistic_vehicle_is_its_increment():
    """The windy figure-8 on the realistic vehicle: the increment takes the error to under
    half that of the same loop without it (measured 15.2 against 43.0 mm: the rotors' lag,
    the late state and the IMU's noise and vibration leave less to the increment than the
    ideal vehicle does, where it is 2.3 mm)."""
    from drake_mlmpc.scenario.experiments import experiment_scenarios
    scenario = experiment_scenarios("figure8", "rti")[0]
    assert scenario.vehicle.realistic
    with_increment = fly("indi", scenario).metrics["rmse"]
    without = fly("indi", scenario, params={"increment": False}).metrics["rmse"]
    assert with_increment < 0.5 * without, (with_increment, without)
