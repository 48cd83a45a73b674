"""The contraction-based adaptive controller of Theorem 1: its control law, the Drake
system that holds it at 100 Hz, and a closed-loop flight that contracts at the
metric's rate."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from drake_mlmpc.model.dynamics import rotation
from drake_mlmpc.model.params import CbacParams, QuadrotorParams
from drake_mlmpc.systems.attitude import GeometricAttitudeController
from drake_mlmpc.systems.cbac import (Cbac, cbac_control, compensated_plan, feedback_gain,
                                      residual_force)
from drake_mlmpc.systems.plant import QuadrotorPlant

PARAMS = QuadrotorParams()



def _spd(rng, n):
    A = rng.normal(size=(n, n))
    return A @ A.T + 0.5 * np.eye(n)


def _input_matrix(x, mass):
    """B(x) = [[0, 0], [R(eta) e3 / m, 0], [0, I3]], built here from the rotation matrix."""
    B = np.zeros((9, 4))
    B[3:6, 0] = rotation(x[6:9])[:, 2] / mass
    B[6:9, 1:4] = np.eye(3)
    return B


# -- the control law --------------------------------------------------------------------

def test_feedback_gain_full_and_diagonal_weight():
    rng = np.random.default_rng(0)
    B = rng.normal(size=(9, 4))
    M = _spd(rng, 9)
    R = _spd(rng, 4)
    np.testing.assert_allclose(feedback_gain(B, M, R), np.linalg.inv(R) @ B.T @ M,
                               rtol=1e-10, atol=1e-10)
    r = np.array([0.5, 1.0, 2.0, 4.0])
    expected = np.linalg.inv(np.diag(r)) @ B.T @ M
    np.testing.assert_allclose(feedback_gain(B, M, r), expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(feedback_gain(B, M, np.diag(r)), expected, rtol=1e-12,
                               atol=1e-12)


@pytest.mark.parametrize("diagonal", [True, False])
def test_cbac_control_matches_theorem1(diagonal):
    params = QuadrotorParams(mass=1.3)
    rng = np.random.default_rng(1 + diagonal)
    h = 7
    for _ in range(5):
        x_d = np.zeros(9)
        x_d[0:6] = rng.normal(size=6)
        x_d[6:8] = rng.uniform(-0.4, 0.4, 2)
        x_d[8] = rng.uniform(-math.pi, math.pi)
        x = x_d + np.concatenate([0.3 * rng.normal(size=6), 0.1 * rng.normal(size=3)])
        u_d = np.array([params.hover_thrust * rng.uniform(0.8, 1.2), *rng.normal(size=3)])
        a_hat = rng.normal(size=h)
        phi_x, phi_xd = rng.normal(size=(3, h)), rng.normal(size=(3, h))
        M = _spd(rng, 9)
        R_full = np.diag(rng.uniform(0.5, 2.0, 4)) if diagonal else _spd(rng, 4)
        R = np.diag(R_full).copy() if diagonal else R_full
        B = _input_matrix(x, params.mass)
        K = np.linalg.inv(R_full) @ B.T @ M
        matched = np.zeros(9)
        matched[3:6] = (phi_x - phi_xd) @ a_hat / params.mass
        expected = u_d - K @ (x - x_d) - np.linalg.pinv(B) @ matched
        u = cbac_control(x, x_d, u_d, a_hat, phi_x, phi_xd, M, R, params)
        np.testing.assert_allclose(u, expected, rtol=1e-9, atol=1e-9)


def test_cbac_control_is_the_plan_on_the_plan():
    rng = np.random.default_rng(3)
    h = 7
    x_d = np.concatenate([rng.normal(size=6), rng.uniform(-0.3, 0.3, 3)])
    u_d = np.array([9.3, 0.2, -0.1, 0.05])
    phi = rng.normal(size=(3, h))
    u = cbac_control(x_d.copy(), x_d, u_d, rng.normal(size=h), phi, phi.copy(), _spd(rng, 9),
                     np.ones(4), QuadrotorParams(mass=1.3))
    np.testing.assert_array_equal(u, u_d)


def test_the_residual_force_reduces_to_theorem1_and_to_the_whole_force():
    rng = np.random.default_rng(4)
    h = 7
    phi_x, phi_xd = rng.normal(size=(3, h)), rng.normal(size=(3, h))
    a_hat, a_plan = rng.normal(size=h), rng.normal(size=h)
    np.testing.assert_allclose(residual_force(phi_x, phi_xd, a_hat, a_plan),
                               phi_x @ a_hat - phi_xd @ a_plan, rtol=1e-12, atol=1e-12)
    # The plan solved with the present estimate: Theorem 1's phi_tilde a_hat, exactly.
    np.testing.assert_array_equal(residual_force(phi_x, phi_xd, a_hat, a_hat),
                                  (phi_x - phi_xd) @ a_hat)
    # A plan that predicted no learned force: all of phi(x) a_hat.
    np.testing.assert_allclose(residual_force(phi_x, phi_xd, a_hat, np.zeros(h)),
                               phi_x @ a_hat, rtol=1e-12, atol=1e-12)


def test_cbac_control_with_the_plans_coefficients_cancels_the_residual():
    params = QuadrotorParams(mass=1.3)
    rng = np.random.default_rng(5)
    h = 7
    x_d = np.concatenate([rng.normal(size=6), rng.uniform(-0.3, 0.3, 3)])
    x = x_d + 0.1 * rng.normal(size=9)
    u_d = np.array([params.hover_thrust, 0.1, -0.2, 0.05])
    a_hat, a_plan = rng.normal(size=h), rng.normal(size=h)
    phi_x, phi_xd = rng.normal(size=(3, h)), rng.normal(size=(3, h))
    M, R = _spd(rng, 9), np.ones(4)
    B = _input_matrix(x, params.mass)
    matched = np.zeros(9)
    matched[3:6] = (phi_x @ a_hat - phi_xd @ a_plan) / params.mass
    expected = u_d - np.linalg.inv(np.diag(R)) @ B.T @ M @ (x - x_d) - np.linalg.pinv(B) @ matched
    np.testing.assert_allclose(cbac_control(x, x_d, u_d, a_hat, phi_x, phi_xd, M, R, params,
                                            a_plan), expected, rtol=1e-9, atol=1e-9)
    # a_plan = a_hat is Theorem 1's law, bit for bit.
    np.testing.assert_array_equal(
        cbac_control(x, x_d, u_d, a_hat, phi_x, phi_xd, M, R, params, a_hat),
        cbac_control(x, x_d, u_d, a_hat, phi_x, phi_xd, M, R, params))


def _cbac(metric, basis, **fields):
    return Cbac(metric, basis, PARAMS, CbacParams(**fields))


def test_the_cancellations_meet_in_their_limit_cases(metric, basis):
    x, x_d, u_d, a = _fixed_inputs(basis)
    s = np.zeros(6)
    zero = np.zeros(basis.h)
    residual = _cbac(metric, basis, cancellation="residual")
    # The plan was solved with the present estimate: the residual through B^dagger is
    # Theorem 1's term ...
    np.testing.assert_array_equal(
        _cbac(metric, basis, cancellation="residual", through="pseudoinverse").compute(
            x, x_d, u_d, a, s, a),
        _cbac(metric, basis, cancellation="difference").compute(x, x_d, u_d, a, s))
    # ... and through the thrust vector it is the difference through the thrust vector.
    np.testing.assert_allclose(
        residual.compute(x, x_d, u_d, a, s, a),
        _cbac(metric, basis, cancellation="difference", through="thrust").compute(
            x, x_d, u_d, a, s), rtol=1e-12, atol=1e-12)
    # A plan that predicted no learned force (a_plan = 0, or unconnected): the whole force.
    whole = _cbac(metric, basis, cancellation="whole").compute(x, x_d, u_d, a, s)
    np.testing.assert_allclose(residual.compute(x, x_d, u_d, a, s, zero), whole,
                               rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(residual.compute(x, x_d, u_d, a, s), whole, rtol=1e-10,
                               atol=1e-10)
    # No learned force at all: every cancellation is the nominal CBAC, u_d - K (x - x_d).
    X = x[[0, 1, 2, 3, 4, 5, 6, 7, 8]]
    M = metric.metric(X, x_d, float(u_d[0]), PARAMS)
    K = feedback_gain(_input_matrix(X, PARAMS.mass), M, np.asarray(metric.input_weight))
    nominal = u_d - K @ (X - x_d)
    for fields in ({"cancellation": "difference"}, {"cancellation": "whole"},
                   {"cancellation": "residual"}, {"cancellation": "residual",
                                                  "through": "pseudoinverse"}):
        np.testing.assert_allclose(_cbac(metric, basis, **fields).compute(
            x, x_d, u_d, zero, s, zero), nominal, rtol=1e-9, atol=1e-9, err_msg=str(fields))
    # The plan's coefficients matter only where the residual is asked for.
    other = a + 0.3
    assert not np.allclose(residual.compute(x, x_d, u_d, a, s, other),
                           residual.compute(x, x_d, u_d, a, s, a))
    np.testing.assert_array_equal(
        _cbac(metric, basis).compute(x, x_d, u_d, a, s, other),
        _cbac(metric, basis).compute(x, x_d, u_d, a, s, a))


def test_cbac_params_name_a_bad_cancellation_or_route():
    with pytest.raises(ValueError, match="cancellation must be one of .*'sideways'"):
        CbacParams(cancellation="sideways")
    with pytest.raises(ValueError, match="through must be one of .*'tilt'"):
        CbacParams(through="tilt")
    assert CbacParams().route == "pseudoinverse"
    assert CbacParams(cancellation="residual").route == "thrust"
    assert CbacParams(cancellation="whole", through="pseudoinverse").route == "pseudoinverse"


# -- the Drake system --------------------------------------------------------------------

def _fixed_inputs(basis):
    x = np.zeros(12)
    x[0:3] = [0.2, -0.1, 1.1]
    x[3:6] = [0.1, 0.05, -0.1]
    x[6:9] = [0.04, -0.03, 0.3]
    x[9:12] = [0.1, -0.2, 0.05]
    x_d = np.zeros(9)
    x_d[2] = 1.0
    x_d[8] = 0.25
    u_d = np.array([PARAMS.hover_thrust, 0.0, 0.0, 0.0])
    a = 0.1 * np.asarray(basis.a_init) + 0.05
    return x, x_d, u_d, a


def _held(cbac, ctx):
    return (cbac.GetOutputPort("attitude_command").Eval(ctx).copy(),
            cbac.GetOutputPort("control").Eval(ctx).copy())


def test_cbac_system_outputs_the_held_command(metric, basis):
    cbac = Cbac(metric, basis, PARAMS)
    lead = CbacParams().attitude_lead
    x, x_d, u_d, a = _fixed_inputs(basis)
    ctx = cbac.CreateDefaultContext()
    cbac.GetInputPort("state").FixValue(ctx, x)
    cbac.GetInputPort("desired_state").FixValue(ctx, x_d)
    cbac.GetInputPort("desired_input").FixValue(ctx, u_d)
    cbac.GetInputPort("adaptation").FixValue(ctx, a)
    # The output is held discrete state: no input feeds through to any output.
    for i in range(cbac.num_input_ports()):
        for o in range(cbac.num_output_ports()):
            assert not cbac.HasDirectFeedthrough(i, o), (i, o)

    simulator = Simulator(cbac, ctx)
    simulator.AdvanceTo(0.05)
    u = cbac.compute(x, x_d, u_d, a, np.zeros(6))  # surface_state unconnected: ground at rest
    assert not np.allclose(u, u_d)  # the vehicle is off the plan, so there is feedback
    command, control = _held(cbac, ctx)
    np.testing.assert_allclose(command, np.concatenate([[u[0]], x[6:9] + lead * u[1:], u[1:]]),
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(control, u, rtol=1e-12, atol=1e-12)

    # A new measurement does not reach the output until the next 100 Hz update ...
    x2 = x.copy()
    x2[0] += 0.3
    x2[6] -= 0.05
    cbac.GetInputPort("state").FixValue(ctx, x2)
    np.testing.assert_array_equal(_held(cbac, ctx)[1], control)
    np.testing.assert_array_equal(_held(cbac, ctx)[0], command)
    # ... and then it does.
    simulator.AdvanceTo(0.05 + CbacParams().period + 1e-6)
    u2 = cbac.compute(x2, x_d, u_d, a, np.zeros(6))
    assert not np.allclose(u2, u)
    np.testing.assert_allclose(_held(cbac, ctx)[1], u2, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(_held(cbac, ctx)[0],
                               np.concatenate([[u2[0]], x2[6:9] + lead * u2[1:], u2[1:]]),
                               rtol=1e-12, atol=1e-12)

    # A NaN measurement keeps the last command.
    x3 = x2.copy()
    x3[4] = np.nan
    cbac.GetInputPort("state").FixValue(ctx, x3)
    simulator.AdvanceTo(0.2)
    command3, control3 = _held(cbac, ctx)
    assert np.all(np.isfinite(command3)) and np.all(np.isfinite(control3))
    np.testing.assert_allclose(control3, u2, rtol=1e-12, atol=1e-12)


# -- closed loop ----------------------------------------------------------------------------

HOVER = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])


def _regulate(metric, basis, cbac_params=CbacParams(), force=np.zeros(3), a_hat=None,
              a_plan=None, duration=5.0):
    """Plant + geometric attitude loop + Cbac, regulating to hover at [0, 0, 1] from an offset
    under a constant true ``force`` with a fixed a_hat (default 0) and plan coefficients
    a_plan (None: unconnected); logged at 100 Hz."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(QuadrotorPlant(PARAMS))
    attitude = builder.AddSystem(GeometricAttitudeController(PARAMS))
    cbac = builder.AddSystem(Cbac(metric, basis, PARAMS, cbac_params))
    builder.Connect(plant.get_output_port(), attitude.GetInputPort("state"))
    builder.Connect(plant.get_output_port(), cbac.GetInputPort("state"))
    builder.Connect(cbac.GetOutputPort("attitude_command"),
                    attitude.GetInputPort("attitude_command"))
    builder.Connect(attitude.GetOutputPort("thrust_torque"), plant.GetInputPort("thrust_torque"))
    inputs = [("desired_state", HOVER),
              ("desired_input", np.array([PARAMS.hover_thrust, 0.0, 0.0, 0.0])),
              ("adaptation", np.zeros(basis.h) if a_hat is None else a_hat)]
    if a_plan is not None:
        inputs.append(("plan_adaptation", a_plan))
    for name, value in inputs:
        source = builder.AddSystem(ConstantVectorSource(value))
        builder.Connect(source.get_output_port(), cbac.GetInputPort(name))
    if np.any(force):
        source = builder.AddSystem(ConstantVectorSource(np.asarray(force, dtype=float)))
        builder.Connect(source.get_output_port(), plant.GetInputPort("disturbance_force"))
    logger = LogVectorOutput(plant.get_output_port(), builder, 0.01)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    ctx = simulator.get_mutable_context()
    x0 = np.zeros(12)
    x0[0:3] = [0.3, -0.2, 1.2]
    x0[3:6] = [0.2, 0.0, 0.0]
    x0[6] = 0.05
    plant.set_initial_state(plant.GetMyMutableContextFromRoot(ctx), x0)
    simulator.AdvanceTo(duration)
    log = logger.FindLog(ctx)
    return log.sample_times(), log.data().T


@pytest.fixture(scope="module")
def hover_flight(metric, basis):
    """No disturbance, a_hat = 0 (Theorem 1's CBAC); 5 s."""
    return _regulate(metric, basis)


def _assert_contracts(metric, t, X, target):
    """|x(t) - target| <= 1.1 sqrt(omega) |e(0)| exp(-alpha t) + 1 cm (see below)."""
    E = X[:, :9] - target
    err = np.linalg.norm(E, axis=1)
    eig = np.linalg.eigvalsh(metric.metric(X[0, :9], target))
    bound = 1.1 * math.sqrt(eig[-1] / eig[0]) * err[0] * np.exp(-metric.alpha * t) + 0.01
    assert np.all(err <= bound), t[err > bound]
    assert err[-1] < 0.05 * err[0]
    return err


#: A constant force the learned basis holds exactly: phi's last three columns are I_3.
FORCE = np.array([1.0, -0.8, 0.5])


def _constant(basis, force):
    a = np.zeros(basis.h)
    a[basis.h_net:] = force
    return a


def test_the_residual_cancellation_contracts_under_a_known_constant_force(metric, basis):
    # The plan (a hover) predicted no force (a_plan = 0); the estimate holds the true one.
    # The residual phi(x) a_hat - phi(x_d) a_plan = F goes through the thrust vector: the
    # loop contracts at the metric's rate to the hover tilted into F.
    t, X = _regulate(metric, basis, CbacParams(cancellation="residual"), FORCE,
                     _constant(basis, FORCE), np.zeros(basis.h))
    u_d = np.array([PARAMS.hover_thrust, 0.0, 0.0, 0.0])
    target, _ = compensated_plan(HOVER, u_d, FORCE, PARAMS)
    assert np.linalg.norm(target[6:8]) > 0.05  # a real tilt, not the hover
    err = _assert_contracts(metric, t, X, target)
    assert np.linalg.norm(X[-1, 0:3] - HOVER[0:3]) < 1e-3
    # A plan that predicted the force (a_plan = a_hat) leaves nothing to cancel: below a
    # hover plan that did not fly with it, the vehicle is pushed off by F (Theorem 1's
    # difference term is zero for a constant force), so the test above can fail.
    _, Y = _regulate(metric, basis, CbacParams(cancellation="residual"), FORCE,
                     _constant(basis, FORCE), _constant(basis, FORCE), duration=3.0)
    _, Z = _regulate(metric, basis, CbacParams(cancellation="difference"), FORCE,
                     _constant(basis, FORCE), duration=3.0)
    for W in (Y, Z):
        assert np.linalg.norm(W[-1, 0:3] - HOVER[0:3]) > 0.05
    np.testing.assert_allclose(Y[-1, 0:3], Z[-1, 0:3], atol=2e-3)
    assert err[0] > 0.3


def test_closed_loop_contracts_at_the_synthesized_rate(metric, hover_flight):
    t, X = hover_flight
    assert t[0] == 0.0 and t[-1] == pytest.approx(5.0)
    assert np.all(np.isfinite(X))
    E = X[:, :9] - HOVER
    err = np.linalg.norm(E, axis=1)
    alpha = metric.alpha
    M0 = metric.metric(X[0, :9], HOVER)
    eig = np.linalg.eigvalsh(M0)
    omega = eig[-1] / eig[0]
    # |e(t)| <= sqrt(omega) |e(0)| exp(-alpha t): the Euclidean form of the exponential
    # contraction of Theorem 1 (10 % and 1 cm of slack for the attitude loop realising eta_u
    # with a lag, which the reduced model does not have). It holds from t = 0, no time shift.
    bound = 1.1 * math.sqrt(omega) * err[0] * np.exp(-alpha * t) + 0.01
    assert np.all(err <= bound), t[err > bound]
    # The Riemannian energy V = e^T M(x, x_d) e decays like exp(-2 alpha t) (same 10 %).
    V = np.array([e @ metric.metric(x[:9], HOVER) @ e for e, x in zip(E, X)])
    assert np.all(V <= 1.1 * V[0] * np.exp(-2 * alpha * t) + 1e-6)
    # It really converges, and it is not a trivially slow bound: 5 s is 6 time constants.
    assert err[-1] < 0.05 * err[0]
    assert err[np.searchsorted(t, 2.0)] < 0.5 * err[0]
