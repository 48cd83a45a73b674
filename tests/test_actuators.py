"""The realistic vehicle's rotors, mixer and IMU: the mixer's geometry and its inverse, each
rotor's lag and limits, the accelerometer's specific force against the dynamics module, the
noise at the datasheet's densities, and the systems wired into a scenario's vehicle."""

import math
from dataclasses import replace

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from drake_mlmpc.model.actuators import allocate, mixer_matrix, rotor_lag_rate, specific_force
from drake_mlmpc.model.dynamics import E3, full_dynamics, rotation
from drake_mlmpc.model.params import (ImuParams, QuadrotorParams, RotorParams, VehicleModel)
from drake_mlmpc.systems.actuators import Imu, RotorActuators

PARAMS = QuadrotorParams()


def test_the_mixer_is_the_rotors_geometry_and_allocation_inverts_it():
    M = mixer_matrix(PARAMS.arm_length, 0.016)
    d = PARAMS.arm_length / math.sqrt(2)
    positions = np.array([[d, -d], [-d, d], [d, d], [-d, -d]])  # front right, rear left, ...
    for i, (x, y) in enumerate(positions):  # r x (T e3) = (y T, -x T, 0)
        np.testing.assert_allclose(M[1:3, i], [y, -x])
    command = np.array([10.0, 0.05, -0.03, 0.01])
    thrusts = allocate(command, M, 0.0, 6.25)
    np.testing.assert_allclose(M @ thrusts, command, atol=1e-12)
    # A roll torque raises the left rotors (y > 0) and lowers the right ones.
    roll = allocate([10.0, 0.2, 0.0, 0.0], M, 0.0, 6.25)
    assert roll[1] > 2.5 and roll[2] > 2.5 and roll[0] < 2.5 and roll[3] < 2.5
    clipped = allocate([10.0, 5.0, 0.0, 0.0], M, 0.0, 6.25)  # beyond what rotors have
    assert clipped.min() == 0.0 and clipped.max() == 6.25
    # Near full thrust the mixer gives up collective thrust, not torque (PX4's desaturation).
    np.testing.assert_allclose(M @ np.ones(4), [4.0, 0.0, 0.0, 0.0], atol=1e-15)
    full = allocate([24.0, 0.2, -0.1, 0.01], M, 0.0, 6.25)
    assert full.max() <= 6.25 and full.min() > 0.0
    np.testing.assert_allclose((M @ full)[1:], [0.2, -0.1, 0.01], atol=1e-12)
    assert (M @ full)[0] < 24.0
    # Yaw comes last: a yaw torque the rotors cannot give leaves roll and pitch whole.
    greedy = allocate([12.0, 0.3, -0.2, 0.5], M, 0.0, 6.25)
    np.testing.assert_allclose((M @ greedy)[:3], [12.0, 0.3, -0.2], atol=1e-12)
    assert 0.0 < (M @ greedy)[3] < 0.5 and greedy.min() >= 0.0 and greedy.max() <= 6.25
    assert np.isclose(greedy.max(), 6.25) or np.isclose(greedy.min(), 0.0)
    idle = allocate([0.5, 0.2, 0.0, 0.0], M, 0.0, 6.25)  # and near idle, the same
    assert idle.min() == pytest.approx(0.0)
    np.testing.assert_allclose((M @ idle)[1:], [0.2, 0.0, 0.0], atol=1e-12)
    assert (M @ idle)[0] > 0.5


def test_a_rotor_lags_its_command_faster_up_than_down():
    rate = rotor_lag_rate(np.array([2.0, 2.0]), np.array([3.0, 1.0]), 0.0125, 0.025)
    np.testing.assert_allclose(rate, [1.0 / 0.0125, -1.0 / 0.025])
    builder = DiagramBuilder()
    rotors = builder.AddSystem(RotorActuators(PARAMS, RotorParams()))
    hover = PARAMS.mass * PARAMS.gravity
    command = builder.AddSystem(ConstantVectorSource([hover + 4.0, 0.0, 0.0, 0.0]))
    builder.Connect(command.get_output_port(), rotors.GetInputPort("command"))
    log = LogVectorOutput(rotors.GetOutputPort("thrust_torque"), builder, 0.0005)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.15)  # 12 rising time constants
    data = log.FindLog(simulator.get_context())
    t, f = data.sample_times(), data.data()[0]
    assert f[0] == pytest.approx(hover)  # starts at hover
    at_tau = np.interp(0.0125, t, f)
    assert (at_tau - hover) / 4.0 == pytest.approx(1 - math.exp(-1), abs=0.01)
    assert f[-1] == pytest.approx(hover + 4.0, abs=1e-3)


def test_rotors_that_cannot_hover_the_vehicle_are_refused():
    with pytest.raises(ValueError, match="cannot hover"):
        RotorActuators(PARAMS, RotorParams(max_rotor_thrust=2.0))


def test_the_specific_force_is_the_dynamics_acceleration_less_gravity_in_the_body_frame():
    rng = np.random.default_rng(4)
    for _ in range(5):
        x = np.concatenate([rng.normal(size=6), rng.uniform(-0.6, 0.6, 3), rng.normal(size=3)])
        u = np.concatenate([[rng.uniform(5, 15)], rng.normal(scale=0.05, size=3)])
        f_dist = rng.normal(size=3)
        v_dot = full_dynamics(x, u, f_dist, PARAMS)[3:6]
        expected = rotation(x[6:9]).T @ (v_dot + PARAMS.gravity * E3)
        np.testing.assert_allclose(specific_force(x, u[0], f_dist, PARAMS.mass), expected,
                                   atol=1e-12)


def _imu_log(imu: ImuParams, duration: float):
    builder = DiagramBuilder()
    sensor = builder.AddSystem(Imu(PARAMS, imu, seed=3))
    state = builder.AddSystem(ConstantVectorSource(np.zeros(12)))  # level, at rest
    thrust = builder.AddSystem(ConstantVectorSource([PARAMS.mass * PARAMS.gravity, 0, 0, 0]))
    builder.Connect(state.get_output_port(), sensor.GetInputPort("state"))
    builder.Connect(thrust.get_output_port(), sensor.GetInputPort("thrust_torque"))
    log = LogVectorOutput(sensor.GetOutputPort("imu"), builder, 1.0 / imu.rate)
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(duration)
    return log.FindLog(simulator.get_context()).data().T[2:]


def test_the_imu_measures_gravity_in_hover_with_the_datasheets_white_noise():
    imu = ImuParams(accel_random_walk=0.0, gyro_random_walk=0.0, vibration_amplitude=0.0)
    samples = _imu_log(imu, 10.0)
    np.testing.assert_allclose(samples[:, 0:3].mean(axis=0), [0, 0, PARAMS.gravity], atol=0.01)
    np.testing.assert_allclose(samples[:, 3:6].mean(axis=0), 0.0, atol=2e-3)
    std_a = imu.accel_noise_density * math.sqrt(imu.rate)
    std_g = imu.gyro_noise_density * math.sqrt(imu.rate)
    np.testing.assert_allclose(samples[:, 0:3].std(axis=0), std_a, rtol=0.1)
    np.testing.assert_allclose(samples[:, 3:6].std(axis=0), std_g, rtol=0.1)


def test_the_imu_biases_walk_and_the_frame_vibrates():
    walking = _imu_log(ImuParams(accel_noise_density=0.0, gyro_noise_density=0.0,
                                 vibration_amplitude=0.0, accel_random_walk=0.5), 4.0)
    drift = walking[-1, 0:3] - walking[0, 0:3]
    assert np.all(np.abs(drift) > 1e-3) and np.all(np.abs(drift) < 5 * 0.5 * math.sqrt(4.0))
    shaking = _imu_log(ImuParams(accel_noise_density=0.0, accel_random_walk=0.0,
                                 gyro_noise_density=0.0, gyro_random_walk=0.0,
                                 vibration_amplitude=0.5, vibration_frequency=7.0), 2.0)
    assert shaking[:, 0].max() == pytest.approx(0.5, abs=0.02)


def test_a_realistic_vehicle_is_wired_in_and_ideal_is_left_as_it_was(basis, metric):
    from drake_mlmpc.flight.runner import build, fly
    from drake_mlmpc.scenario.scenario import figure8
    realistic = figure8(12.0, duration=2.0)
    realistic = replace(realistic, mpc=replace(realistic.mpc, backend="rti", period=0.02))
    assert realistic.vehicle == VehicleModel(kind="realistic")  # the default
    assert realistic.vehicle.state_prediction  # the default since 0.13
    sc = replace(realistic, vehicle=VehicleModel(kind="ideal"))
    names = {s.get_name() for s in build("nominal", realistic, basis=basis,
                                         metric=metric).diagram.GetSystems()}
    assert {"rotors", "imu", "state_delay", "state_predictor"} <= names
    assert "applied_delay" not in names
    late = replace(realistic, vehicle=replace(realistic.vehicle, state_prediction=False))
    late_names = {s.get_name() for s in build("nominal", late, basis=basis,
                                              metric=metric).diagram.GetSystems()}
    assert {"rotors", "imu", "state_delay", "applied_delay"} <= late_names
    assert "state_predictor" not in late_names
    ideal_names = {s.get_name() for s in build("nominal", sc, basis=basis,
                                               metric=metric).diagram.GetSystems()}
    assert not {"rotors", "imu", "state_delay", "applied_delay",
                "state_predictor"} & ideal_names
    ideal = fly("nominal", sc, basis, metric).metrics["rmse"]
    lagged = fly("nominal", realistic, basis, metric).metrics["rmse"]
    assert lagged != ideal and lagged < 2 * ideal  # the rotors lag; the nominal stack copes


def test_a_vehicle_kind_or_delay_that_cannot_be_is_refused():
    with pytest.raises(ValueError, match="vehicle kind"):
        VehicleModel(kind="heavy")
    with pytest.raises(ValueError, match="state_delay"):
        VehicleModel(kind="realistic", state_delay=0.007)
    with pytest.raises(ValueError, match="time constant 0.002 s"):
        from drake_mlmpc.scenario.scenario import figure8
        replace(figure8(1.0), vehicle=VehicleModel(
            kind="realistic", rotors=RotorParams(time_constant_up=0.002)))


def test_the_state_delay_holds_its_start_then_hands_on_the_state_late():
    from drake_mlmpc.systems.actuators import StateDelay
    builder = DiagramBuilder()
    ramp = builder.AddSystem(_Ramp())
    delay = builder.AddSystem(StateDelay(0.005, 2, 1, initial=[7.0]))
    builder.Connect(ramp.get_output_port(), delay.get_input_port())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    sub = delay.GetMyContextFromRoot(context)
    # Before initialization (where the other systems' own initialization reads it): the start.
    assert delay.get_output_port().Eval(sub)[0] == 7.0
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    assert delay.get_output_port().Eval(sub)[0] == pytest.approx(0.0)  # filled with u(0)
    simulator.AdvanceTo(0.0301)
    # Two periods before the last sample, at 0.030: u(0.020) = 0.020.
    assert delay.get_output_port().Eval(sub)[0] == pytest.approx(0.020)
    with pytest.raises(ValueError, match="steps"):
        StateDelay(0.005, 0)


class _Ramp(__import__("pydrake.systems.framework", fromlist=["LeafSystem"]).LeafSystem):
    """u(t) = t."""

    def __init__(self):
        super().__init__()
        self.DeclareVectorOutputPort("u", 1, lambda c, o: o.SetFromVector([c.get_time()]))


# -- the state predictor (a flight stack's output predictor) ----------------------------------

def test_propagation_through_the_imu_is_the_kinematics_of_its_samples():
    """Constant samples: a level vehicle with specific force (1, 0, g) moves at a = (1, 0, 0)
    exactly (p0 + v0 T + a T^2 / 2); a yaw rate turns the yaw by omega T."""
    from drake_mlmpc.model.actuators import propagate_with_imu
    x = np.zeros(12)
    x[0:3], x[3:6] = [1.0, 2.0, 3.0], [0.5, -0.2, 0.1]
    g = 9.81
    samples = np.tile([1.0, 0.0, g, 0.0, 0.0, 0.0], (4, 1))
    durations = np.array([0.005, 0.005, 0.005, 0.002])
    out = propagate_with_imu(x, samples, durations, g)
    T = durations.sum()
    a = np.array([1.0, 0.0, 0.0])
    np.testing.assert_allclose(out[0:3], x[0:3] + x[3:6] * T + 0.5 * a * T * T, atol=1e-12)
    np.testing.assert_allclose(out[3:6], x[3:6] + a * T, atol=1e-12)
    turning = np.tile([0.0, 0.0, g, 0.0, 0.0, 2.0], (3, 1))
    out = propagate_with_imu(x, turning, np.full(3, 0.005), g)
    assert out[8] == pytest.approx(2.0 * 0.015, abs=1e-12) and out[11] == 2.0


def test_the_predictor_carries_the_late_state_through_the_samples_since_it():
    """steps = 2 at 5 ms: after the shifts at 0, 5 and 10 ms, at 12.5 ms the output is the
    delayed state carried through two held samples and 2.5 ms of the newest; before any
    shift, a vehicle at rest in hover stays where it is."""
    from drake_mlmpc.systems.actuators import StatePredictor
    g = 9.81
    system = StatePredictor(0.005, 2, g)
    context = system.CreateDefaultContext()
    x = np.zeros(12)
    x[2] = 1.0
    system.GetInputPort("delayed_state").FixValue(context, x)
    system.GetInputPort("imu").FixValue(context, np.array([0.0, 0.0, g, 0, 0, 0]))
    simulator = Simulator(system, context)
    simulator.Initialize()
    np.testing.assert_allclose(system.get_output_port().Eval(context), x, atol=1e-12)
    system.GetInputPort("imu").FixValue(context, np.array([0.0, 0.0, g + 2.0, 0, 0, 0]))
    simulator.AdvanceTo(0.0125)
    out = system.get_output_port().Eval(context)
    # The shift at 0 read the IMU's value of then (the new one: fixed before the advance).
    assert out[2] == pytest.approx(1.0 + 0.5 * 2.0 * 0.0125 ** 2, abs=1e-12)
    assert out[5] == pytest.approx(2.0 * 0.0125, abs=1e-12)


@pytest.mark.slow
def test_the_predicted_state_takes_the_delay_floor_away(basis, metric):
    """The noise-free figure-8 in calm air: with the state 10 ms late (no predictor) the
    full method and INDI track to about 15 mm (measured 15.4 and 14.5); carried to now with
    the IMU (the default since 0.13), to under a third of that (measured 1.3 and 1.5 mm),
    as on the ideal vehicle."""
    from drake_mlmpc.flight.runner import build, fly
    from drake_mlmpc.scenario.scenario import figure8
    predicted = figure8(0.0, duration=4.0)
    predicted = replace(predicted, mpc=replace(predicted.mpc, backend="rti", period=0.2))
    assert predicted.vehicle.state_prediction
    base = replace(predicted, vehicle=replace(predicted.vehicle, state_prediction=False))
    names = {s.get_name() for s in build("ml-mpc", predicted, basis=basis,
                                         metric=metric).diagram.GetSystems()}
    assert "state_predictor" in names and "applied_delay" not in names
    for config in ("ml-mpc", "indi"):
        late = fly(config, base, basis, metric).metrics["rmse"]
        now = fly(config, predicted, basis, metric).metrics["rmse"]
        assert late > 0.008 and now < late / 3, (config, late, now)


def test_the_predictor_needs_the_imu_at_the_delays_step(basis, metric):
    from drake_mlmpc.flight.runner import build
    from drake_mlmpc.scenario.scenario import figure8
    sc = figure8(0.0, duration=1.0)
    sc = replace(sc, vehicle=replace(sc.vehicle, state_prediction=True,
                                     imu=replace(sc.vehicle.imu, rate=400.0)))
    with pytest.raises(ValueError, match="state_prediction needs the IMU at 200 Hz.*400"):
        build("nominal", sc, basis=basis, metric=metric)
    with pytest.raises(ValueError, match="state_prediction"):
        VehicleModel(state_prediction="yes")
