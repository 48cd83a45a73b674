"""Tests of the estimator's IMU measurement (drake_mlmpc.systems.estimator.ImuForceMeasurement
and the AdaptiveEstimator's measured_force): y = m a_IMU - f, Neural-Fly's measurement,
in place of the differenced velocity.

The unit tests run the systems alone with fixed inputs; the closed-loop test flies the
realistic vehicle in a swinging wind, where the differenced, delayed velocity lags.
"""

from dataclasses import replace

import numpy as np
import pytest
from numpy.testing import assert_allclose
from pydrake.systems.analysis import Simulator

from drake_mlmpc.model.actuators import inertial_acceleration, specific_force
from drake_mlmpc.model.adaptation import kalman_predict, kalman_update
from drake_mlmpc.model.dynamics import rotation
from drake_mlmpc.model.params import EstimatorParams, QuadrotorParams, WindProfile
from drake_mlmpc.systems.estimator import AdaptiveEstimator, ImuForceMeasurement
from drake_mlmpc.systems.indi import lowpass_coefficients

PARAMS = QuadrotorParams(mass=1.3, max_thrust=40.0)


def _state(eta=(0.12, -0.07, 0.4)):
    x = np.zeros(12)
    x[2], x[6:9] = 1.0, eta
    return x


def _imu(x, thrust, force):
    return np.concatenate([specific_force(x, thrust, force, PARAMS.mass), np.zeros(3)])


def _measurement(x, imu, applied, cutoff=30.0, rate=200.0):
    system = ImuForceMeasurement(PARAMS, cutoff, rate)
    context = system.CreateDefaultContext()
    system.GetInputPort("state").FixValue(context, x)
    system.GetInputPort("imu").FixValue(context, imu)
    system.GetInputPort("applied").FixValue(context, applied)
    simulator = Simulator(system, context)
    simulator.Initialize()
    return system, simulator


def test_inertial_acceleration_inverts_the_specific_force():
    x = _state()
    v_dot = np.array([0.4, -1.1, 0.7])  # any acceleration: the force that gives it
    thrust = 14.0
    force = PARAMS.mass * (v_dot + PARAMS.gravity * np.array([0, 0, 1.0])) \
        - rotation(x[6:9]) @ np.array([0, 0, thrust])
    assert_allclose(inertial_acceleration(specific_force(x, thrust, force, PARAMS.mass),
                                          x[6:9], PARAMS.gravity), v_dot, atol=1e-12)


def test_measured_force_is_the_force_the_imu_felt_at_steady_state():
    """Constant inputs: the filter's gain at zero frequency is one, so the output is
    m R f_IMU - R e3 f_u, the force itself, whatever the attitude."""
    x, thrust, force = _state(), 12.5, np.array([2.0, -3.5, 0.8])
    system, simulator = _measurement(x, _imu(x, thrust, force), np.array([thrust, 0, 0, 0.0]))
    simulator.AdvanceTo(0.5)
    y = system.GetOutputPort("measured_force").Eval(simulator.get_context())
    assert_allclose(y, force, atol=1e-9)


def test_each_imu_sample_is_paired_with_the_thrust_of_its_own_instant():
    """The IMU's output at a sample is the one it took a period before, so the thrust paired
    with it is the one read then: after a change of the applied thrust, the first sample
    still uses the thrust read at initialization (the filter's first output, b0 y)."""
    x, thrust, force = _state(), 12.5, np.array([2.0, -3.5, 0.8])
    system, simulator = _measurement(x, _imu(x, thrust, force), np.array([thrust, 0, 0, 0.0]))
    context = simulator.get_mutable_context()
    system.GetInputPort("applied").FixValue(context, np.array([thrust + 3.0, 0, 0, 0.0]))
    simulator.AdvanceTo(0.001)  # the sample at t = 0 only
    b, _ = lowpass_coefficients(30.0, 200.0)
    y = system.GetOutputPort("measured_force").Eval(context)
    assert_allclose(y, b[0] * force, atol=1e-12)
    simulator.AdvanceTo(0.006)  # the next one pairs the new thrust: off by 3 N along r3
    y2 = system.GetOutputPort("measured_force").Eval(context)
    assert not np.allclose(y2 / np.linalg.norm(y2), force / np.linalg.norm(force), atol=1e-3)


def test_a_non_finite_sample_holds_the_last_value():
    x, thrust, force = _state(), 12.5, np.array([2.0, -3.5, 0.8])
    system, simulator = _measurement(x, _imu(x, thrust, force), np.array([thrust, 0, 0, 0.0]))
    context = simulator.get_mutable_context()
    simulator.AdvanceTo(0.3)
    held = system.GetOutputPort("measured_force").Eval(context).copy()
    system.GetInputPort("imu").FixValue(context, np.full(6, np.nan))
    simulator.AdvanceTo(0.4)
    assert_allclose(system.GetOutputPort("measured_force").Eval(context), held, atol=0)


def test_the_estimator_updates_on_the_measured_force_with_its_own_noise(basis):
    """With measured_force connected, the first sample already updates (nothing to
    difference), on y as given, with Q and R of the IMU measurement."""
    est_params = EstimatorParams(period=0.01, sigma=0.3, process_noise=0.2,
                                 measurement_noise=0.05, imu_process_noise=7.0,
                                 imu_measurement_noise=0.003)
    est = AdaptiveEstimator(basis, PARAMS, est_params)
    context = est.CreateDefaultContext()
    x = _state()
    y = np.array([1.5, -2.0, 0.4])
    est.GetInputPort("state").FixValue(context, x)
    est.GetInputPort("thrust_torque").FixValue(context, np.array([12.0, 0, 0, 0]))
    est.GetInputPort("measured_force").FixValue(context, y)
    simulator = Simulator(est, context)
    simulator.Initialize()
    simulator.AdvanceTo(0.005)
    h, dt = basis.h, est_params.period
    phi = basis.evaluate(x[:9], np.zeros(6))[0]
    a_pred, P_pred = kalman_predict(basis.a_init, basis.p_init, est_params.sigma,
                                    7.0 * np.eye(h), dt)
    a, P = kalman_update(a_pred, P_pred, phi, y, 0.003 * np.eye(3), dt)
    assert_allclose(est.GetOutputPort("adaptation").Eval(context), a, rtol=1e-10, atol=1e-12)
    assert_allclose(est.GetOutputPort("covariance").Eval(context), P.ravel(), rtol=1e-10,
                    atol=1e-12)


def test_measurement_choice_is_checked_and_resolved():
    with pytest.raises(ValueError, match="'accelerometer'"):
        EstimatorParams(measurement="accelerometer")
    with pytest.raises(ValueError, match="imu_cutoff"):
        EstimatorParams(imu_cutoff=0.0)
    assert EstimatorParams().reads_imu(True) and not EstimatorParams().reads_imu(False)
    assert EstimatorParams(measurement="imu").reads_imu(False)
    assert not EstimatorParams(measurement="velocity").reads_imu(True)


@pytest.mark.slow
def test_the_imu_measurement_follows_a_swinging_wind_better(basis, metric):
    """The realistic vehicle (its state 10 ms late) in 12 +- 6 m/s at 0.5 Hz: the estimate
    from the IMU misses the true force by less than half what the differenced velocity's
    does (measured: 0.12 against 0.40 N), and the vehicle tracks better."""
    from drake_mlmpc.flight.runner import fly
    from drake_mlmpc.scenario.scenario import figure8
    base = figure8(12.0, duration=6.0)
    base = replace(base, wind=WindProfile(kind="sinusoid", speed=12.0, amplitude=6.0,
                                          frequency=0.5),
                   mpc=replace(base.mpc, backend="rti", period=0.02))
    errors, rmse = {}, {}
    for measurement in ("velocity", "auto"):
        sc = replace(base, estimator=replace(base.estimator, measurement=measurement))
        run = fly("ml-mpc", sc, basis, metric)
        r = run.result
        late = r.times >= 1.0
        errors[measurement] = float(np.sqrt(np.mean(np.sum(
            (r.true_force - r.estimate)[late] ** 2, axis=1))))
        rmse[measurement] = run.metrics["rmse"]
    assert errors["auto"] < 0.5 * errors["velocity"], errors
    assert rmse["auto"] < rmse["velocity"], rmse


def test_auto_reads_the_imu_on_the_realistic_vehicle_only(basis, metric):
    from drake_mlmpc.flight.runner import build
    from drake_mlmpc.model.params import IDEAL_VEHICLE
    from drake_mlmpc.scenario.scenario import figure8
    sc = figure8(8.0, duration=1.0)
    names = {}
    for label, scenario in (("realistic", sc), ("ideal", replace(sc, vehicle=IDEAL_VEHICLE)),
                            ("ideal-imu", replace(sc, vehicle=IDEAL_VEHICLE, estimator=replace(
                                sc.estimator, measurement="imu"))),
                            ("velocity", replace(sc, estimator=replace(
                                sc.estimator, measurement="velocity")))):
        diagram = build("ml-mpc", scenario, basis=basis, metric=metric).diagram
        names[label] = {s.get_name() for s in diagram.GetSystems()}
    assert "force_measurement" in names["realistic"]
    assert "force_measurement" not in names["ideal"] | names["velocity"]
    assert {"force_measurement", "imu"} <= names["ideal-imu"]


def test_a_course_on_the_heuristic_tube_refuses_the_fast_imu_filter(basis, metric):
    """The heuristic tube reads the filter's covariance: with the faster IMU filter it
    grows to metres (measured on the obstacle course: 2.5 m with Q 5, the goal never
    reached; 8.1 m with Q 500, 275 failed solves, the vehicle lost). The presets keep the steady wind's 0.05 and fly; a course with the
    default estimator is refused with the values named; the ideal vehicle (no IMU) flies."""
    from drake_mlmpc.flight.runner import build
    from drake_mlmpc.model.params import IDEAL_VEHICLE
    from drake_mlmpc.scenario.scenario import obstacle_course
    preset = obstacle_course(duration=0.5)
    assert preset.estimator.imu_process_noise == preset.estimator.process_noise == 0.05
    build("ml-mpc", preset, basis=basis, metric=metric)
    own = replace(preset, estimator=EstimatorParams())
    with pytest.raises(ValueError, match="imu_process_noise 5 .*process_noise 0.5"):
        build("ml-mpc", own, basis=basis, metric=metric)
    build("ml-mpc", replace(own, vehicle=IDEAL_VEHICLE), basis=basis, metric=metric)
    build("ml-mpc", replace(own, mpc=replace(own.mpc, tube="none")), basis=basis,
          metric=metric)
