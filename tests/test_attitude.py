"""Tests of the geometric attitude controller and the acceleration-to-attitude map."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_mlmpc.model.dynamics import E3, rotation, thrust_direction
from drake_mlmpc.model.params import AttitudeGains, QuadrotorParams
from drake_mlmpc.systems.attitude import (ATTITUDE_COMMAND_SIZE, GeometricAttitudeController,
                                          attitude_control_torque)
from drake_mlmpc.systems.plant import QuadrotorPlant
from drake_mlmpc.systems.tracking import thrust_attitude_from_acceleration

PARAMS = QuadrotorParams()
DEG = math.pi / 180.0


def _attitude_error(R, R_c):
    c = (np.trace(R_c.T @ R) - 1.0) / 2.0
    return math.acos(float(np.clip(c, -1.0, 1.0)))


def _closed_loop(eta_c, params=PARAMS):
    builder = DiagramBuilder()
    plant = builder.AddSystem(QuadrotorPlant(params))
    controller = builder.AddSystem(GeometricAttitudeController(params))
    command = np.concatenate([[params.hover_thrust], eta_c, np.zeros(3)])
    source = builder.AddSystem(ConstantVectorSource(command))
    builder.Connect(plant.GetOutputPort("state"), controller.GetInputPort("state"))
    builder.Connect(controller.GetOutputPort("thrust_torque"), plant.GetInputPort("thrust_torque"))
    builder.Connect(source.get_output_port(0), controller.GetInputPort("attitude_command"))
    diagram = builder.Build()
    return diagram, plant


def _simulate_errors(eta0, eta_c, times):
    diagram, plant = _closed_loop(np.asarray(eta_c, dtype=float))
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    x0 = np.zeros(12)
    x0[2] = 10.0
    x0[6:9] = eta0
    plant.set_initial_state(plant.GetMyMutableContextFromRoot(context), x0)
    simulator.Initialize()
    R_c = rotation(np.asarray(eta_c, dtype=float))
    errors = []
    for t in times:
        simulator.AdvanceTo(t)
        x = plant.GetMyContextFromRoot(context).get_continuous_state_vector().CopyToVector()
        errors.append(_attitude_error(rotation(x[6:9]), R_c))
    return np.array(errors), x


@pytest.mark.parametrize("eta0, eta_c", [
    ((30 * DEG, 0.0, 0.0), (0.0, 0.0, 0.0)),
    ((20 * DEG, -25 * DEG, 30 * DEG), (5 * DEG, 0.0, -40 * DEG)),
], ids=["roll30", "combined_with_yaw_command"])
def test_attitude_converges(eta0, eta_c):
    errors, x_end = _simulate_errors(eta0, eta_c, [0.0, 0.5, 1.0, 1.5])
    assert errors[0] > 25 * DEG  # a genuinely large initial error
    assert errors[1] < errors[0] / 2
    assert errors[2] < errors[1] + 1e-9
    assert errors[3] < 1 * DEG
    assert np.linalg.norm(x_end[9:12]) < 0.05  # and it has come to rest


def test_attitude_controller_zero_torque_at_command():
    controller = GeometricAttitudeController(PARAMS)
    context = controller.CreateDefaultContext()
    eta = np.array([0.1, -0.2, 0.3])
    x = np.zeros(12)
    x[6:9] = eta
    controller.GetInputPort("state").FixValue(context, x)
    controller.GetInputPort("attitude_command").FixValue(
        context, np.concatenate([[8.0], eta, np.zeros(3)]))
    out = controller.GetOutputPort("thrust_torque").Eval(context)
    assert_allclose(out, [8.0, 0.0, 0.0, 0.0], atol=1e-12)
    # A small roll error gives a restoring (negative) roll torque.
    x[6] += 0.05
    controller.GetInputPort("state").FixValue(context, x)
    out = controller.GetOutputPort("thrust_torque").Eval(context)
    assert out[1] < -0.05


@pytest.mark.parametrize("eta, omega", [
    # About roll, k_R sin(170 deg) = 0.57 N m stays under the 1 N m limit (e_R
    # vanishes at 180 deg); about yaw, 1.5 sin(170 deg) = 0.26 exceeds 0.2 N m.
    ((0.0, 0.0, 170 * DEG), (0.0, 0.0, 0.0)),
    ((0.0, 0.0, -170 * DEG), (0.0, 0.0, 0.0)),
    ((90 * DEG, 0.0, 0.0), (0.0, 0.0, 0.0)),
    ((170 * DEG, 10 * DEG, -100 * DEG), (8.0, -8.0, 4.0)),
])
def test_torque_is_clipped_for_huge_error(eta, omega):
    gains = AttitudeGains()
    controller = GeometricAttitudeController(PARAMS, gains)
    context = controller.CreateDefaultContext()
    x = np.zeros(12)
    x[6:9] = eta
    x[9:12] = omega
    controller.GetInputPort("state").FixValue(context, x)
    controller.GetInputPort("attitude_command").FixValue(context, np.r_[PARAMS.hover_thrust,
                                                                        np.zeros(6)])
    out = controller.GetOutputPort("thrust_torque").Eval(context)
    limit = np.asarray(PARAMS.max_torque)
    raw = attitude_control_torque(rotation(np.asarray(eta)), np.asarray(omega), np.eye(3),
                                  np.zeros(3), PARAMS, gains)
    assert np.any(np.abs(raw) > limit)  # the unclipped torque exceeds a limit
    assert np.all(np.abs(out[1:4]) <= limit + 1e-15)
    assert_allclose(out[1:4], np.clip(raw, -limit, limit), atol=1e-14)
    # The clipped axis saturates at the limit, with the restoring sign.
    k = int(np.argmax(np.abs(raw) / limit))
    assert abs(out[1 + k]) == pytest.approx(limit[k])
    assert np.sign(out[1 + k]) == np.sign(raw[k])


def test_thrust_is_clipped():
    controller = GeometricAttitudeController(PARAMS)
    context = controller.CreateDefaultContext()
    controller.GetInputPort("state").FixValue(context, np.zeros(12))
    port = controller.GetInputPort("attitude_command")
    out = controller.GetOutputPort("thrust_torque")
    assert port.size() == ATTITUDE_COMMAND_SIZE
    port.FixValue(context, np.r_[100.0, np.zeros(6)])
    assert out.Eval(context)[0] == PARAMS.max_thrust
    port.FixValue(context, np.r_[-5.0, np.zeros(6)])
    assert out.Eval(context)[0] == PARAMS.min_thrust


def test_yaw_rate_feedforward_tracks_rotating_command():
    # With a constant commanded yaw rate the commanded body rate is R_T^-1 eta_dot;
    # a vehicle already on the command with that rate gets only the gyroscopic torque.
    controller = GeometricAttitudeController(PARAMS)
    context = controller.CreateDefaultContext()
    eta = np.array([0.0, 0.0, 0.4])
    x = np.zeros(12)
    x[6:9] = eta
    x[9:12] = [0.0, 0.0, 0.5]
    controller.GetInputPort("state").FixValue(context, x)
    controller.GetInputPort("attitude_command").FixValue(
        context, np.concatenate([[9.81], eta, [0.0, 0.0, 0.5]]))
    out = controller.GetOutputPort("thrust_torque").Eval(context)
    assert_allclose(out[1:4], np.zeros(3), atol=1e-12)


# --------------------------------------------------------------------------- acceleration map


def test_thrust_attitude_zero_acceleration_is_hover():
    f_u, eta = thrust_attitude_from_acceleration(np.zeros(3), 0.0, E3, PARAMS, 45 * DEG)
    assert f_u == pytest.approx(PARAMS.mass * PARAMS.gravity, rel=1e-14)
    assert_allclose(eta, np.zeros(3), atol=1e-14)
    _, eta = thrust_attitude_from_acceleration(np.zeros(3), 0.7, E3, PARAMS, 45 * DEG)
    assert_allclose(eta, [0.0, 0.0, 0.7], atol=1e-14)


@pytest.mark.parametrize("yaw", [0.0, 0.6])
def test_thrust_attitude_forward_acceleration(yaw):
    a = np.array([2.0, 0.0, 0.0])
    f_u, eta = thrust_attitude_from_acceleration(a, yaw, E3, PARAMS, 45 * DEG)
    F = PARAMS.mass * (a + PARAMS.gravity * E3)
    b3 = thrust_direction(eta)
    assert_allclose(b3, F / np.linalg.norm(F), atol=1e-12)
    # The commanded ZYX yaw is kept exactly, whatever the tilt direction.
    assert eta[2] == pytest.approx(yaw, abs=1e-12)
    if yaw == 0.0:
        assert eta[2] == pytest.approx(yaw, abs=1e-12)
        assert eta[1] > 0
        assert eta[1] == pytest.approx(math.atan2(2.0, PARAMS.gravity), rel=1e-12)
        assert eta[0] == pytest.approx(0.0, abs=1e-12)
    # The thrust is F projected on the current body axis.
    assert f_u == pytest.approx(F @ E3, rel=1e-12)
    f_u_aligned, _ = thrust_attitude_from_acceleration(a, yaw, b3, PARAMS, 45 * DEG)
    assert f_u_aligned == pytest.approx(np.linalg.norm(F), rel=1e-12)


@pytest.mark.parametrize("yaw, a", [(0.6, (2.0, 0.0, 0.0)), (0.0, (3.0, 3.0, 0.0)),
                                    (-2.0, (-1.0, 2.0, 1.0))])
def test_thrust_attitude_keeps_commanded_yaw_for_any_tilt(yaw, a):
    a = np.array(a)
    _, eta = thrust_attitude_from_acceleration(a, yaw, E3, PARAMS, 45 * DEG)
    assert eta[2] == pytest.approx(yaw, abs=1e-12)
    F = a + PARAMS.gravity * E3
    assert_allclose(thrust_direction(eta), F / np.linalg.norm(F), atol=1e-12)


@pytest.mark.parametrize("yaw", [0.0, 0.8, -2.0])
def test_thrust_attitude_keeps_yaw_for_acceleration_along_heading(yaw):
    heading = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    a = 2.5 * heading
    _, eta = thrust_attitude_from_acceleration(a, yaw, E3, PARAMS, 45 * DEG)
    assert eta[2] == pytest.approx(yaw, abs=1e-12)
    assert eta[0] == pytest.approx(0.0, abs=1e-12)
    assert eta[1] == pytest.approx(math.atan2(2.5, PARAMS.gravity), rel=1e-12)


def test_thrust_attitude_lateral_acceleration_rolls():
    a = np.array([0.0, 3.0, 1.0])
    _, eta = thrust_attitude_from_acceleration(a, 0.0, E3, PARAMS, 45 * DEG)
    F = a + PARAMS.gravity * E3
    assert eta[0] < 0  # positive y acceleration needs negative roll in ZYX
    assert_allclose(thrust_direction(eta), F / np.linalg.norm(F), atol=1e-12)


@pytest.mark.parametrize("a", [(20.0, 0.0, 0.0), (-15.0, 12.0, 2.0), (0.0, -40.0, -3.0)])
def test_thrust_attitude_tilt_is_clipped(a):
    max_tilt = 30 * DEG
    a = np.asarray(a)
    _, eta = thrust_attitude_from_acceleration(a, 0.0, E3, PARAMS, max_tilt)
    b3 = thrust_direction(eta)
    tilt = math.acos(float(np.clip(b3[2], -1.0, 1.0)))
    assert tilt == pytest.approx(max_tilt, abs=1e-10)
    # The horizontal direction of the thrust axis is kept.
    assert_allclose(b3[0:2] / np.linalg.norm(b3[0:2]), a[0:2] / np.linalg.norm(a[0:2]),
                    atol=1e-10)
    # Within the limit, nothing is clipped.
    _, eta_small = thrust_attitude_from_acceleration(np.array([1.0, 0.0, 0.0]), 0.0, E3, PARAMS,
                                                     max_tilt)
    assert math.acos(thrust_direction(eta_small)[2]) < max_tilt - 0.1
