"""The estimator's optional first-order model of a_dot and the ML-MPC's prediction with it:
the filter's transition, its tracking of a drifting a, the estimator system's outputs, and
the per-step coefficients the planner then predicts with."""

import numpy as np
import pytest

from drake_mlmpc.model.adaptation import (kalman_predict, kalman_predict_with_rate, kalman_update,
                                          predicted_coefficients)
from drake_mlmpc.model.dynamics import E3, thrust_direction
from drake_mlmpc.learning import LearnedDisturbance
from drake_mlmpc.model.params import EstimatorParams, MpcParams, QuadrotorParams
from drake_mlmpc.model.trajectories import Figure8
from drake_mlmpc.systems.estimator import AdaptiveEstimator
from drake_mlmpc.systems.mpc import MlMpc

PARAMS = QuadrotorParams()


def test_the_rate_transition_and_its_noise():
    h = 2
    s = np.array([1.0, -2.0, 0.5, 3.0])
    P = np.diag([1.0, 2.0, 3.0, 4.0])
    dt, sigma, tau = 0.01, 0.1, 0.5
    Q, Qr = 0.2 * np.eye(h), 7.0 * np.eye(h)
    s1, P1 = kalman_predict_with_rate(s, P, sigma, tau, Q, Qr, dt)
    np.testing.assert_allclose(s1[:h], (1 - sigma * dt) * s[:h] + dt * s[h:])
    np.testing.assert_allclose(s1[h:], (1 - dt / tau) * s[h:])
    F = np.block([[(1 - sigma * dt) * np.eye(h), dt * np.eye(h)],
                  [np.zeros((h, h)), (1 - dt / tau) * np.eye(h)]])
    W = np.block([[Q * dt, np.zeros((h, h))], [np.zeros((h, h)), Qr * dt]])
    np.testing.assert_allclose(P1, F @ P @ F.T + W)


def test_predicted_coefficients_follow_the_models_mean():
    a, a_dot, tau = np.array([1.0, 2.0]), np.array([0.5, -1.0]), 0.4
    pred = predicted_coefficients(a, a_dot, tau, np.array([0.0, 0.1, 100.0]))
    np.testing.assert_allclose(pred[0], a)
    np.testing.assert_allclose(pred[1], a + a_dot * tau * (1 - np.exp(-0.1 / tau)))
    np.testing.assert_allclose(pred[2], a + a_dot * tau)  # the drift levels off after ~tau


def test_the_rate_model_tracks_a_drifting_a_without_the_random_walks_lag():
    """a(t) = a0 + c t seen through y = phi a + noise: the random walk lags by a bias of
    the ramp's rate times its time constant; the rate model estimates c and does not."""
    rng = np.random.default_rng(3)
    h, dt, steps = 3, 0.01, 2000
    phi = np.eye(3)
    c = np.array([1.5, -1.5, 1.0])
    R = 0.02 * np.eye(3)
    a_rw, P_rw = np.zeros(h), np.eye(h)
    s, P_s = np.zeros(2 * h), np.eye(2 * h)
    phi_s = np.hstack([phi, np.zeros((3, h))])
    err_rw, err_s, rates = [], [], []
    for k in range(steps):
        truth = c * (k * dt)
        y = phi @ truth + rng.normal(scale=np.sqrt(0.02 / dt), size=3)
        a_rw, P_rw = kalman_predict(a_rw, P_rw, 0.0, 0.5 * np.eye(h), dt)
        a_rw, P_rw = kalman_update(a_rw, P_rw, phi, y, R, dt)
        s, P_s = kalman_predict_with_rate(s, P_s, 0.0, 2.0, 0.5 * np.eye(h), 20.0 * np.eye(h), dt)
        s, P_s = kalman_update(s, P_s, phi_s, y, R, dt)
        if k >= steps // 2:
            err_rw.append(a_rw - truth)
            err_s.append(s[:h] - truth)
            rates.append(s[h:])
    bias_rw = np.abs(np.mean(err_rw, axis=0))
    bias_s = np.abs(np.mean(err_s, axis=0))
    # The random walk trails by about the ramp's rate times sqrt(R / Q) = 0.2 s (measured
    # 0.31, 0.25, 0.16 here); the rate model's bias is a fraction of it (0.04, 0.03, 0.02).
    assert np.all(bias_rw > 0.1 * np.abs(c))
    assert bias_s.mean() < 0.35 * bias_rw.mean(), (bias_s, bias_rw)
    np.testing.assert_allclose(np.mean(rates, axis=0), c, atol=0.3)  # and knows the rate


def test_the_estimator_outputs_the_rate_and_the_covariance_of_a(basis):
    est_params = EstimatorParams(rate_time_constant=0.5, rate_process_noise=20.0)
    est = AdaptiveEstimator(basis, PARAMS, est_params)
    context = est.CreateDefaultContext()
    x = np.zeros(12)
    x[2], x[6:9] = 1.0, [0.1, -0.05, 0.3]
    f_u = 9.5
    force = PARAMS.mass * PARAMS.gravity * E3 - thrust_direction(x[6:9]) * f_u  # holds it
    est.GetInputPort("state").FixValue(context, x)
    est.GetInputPort("thrust_torque").FixValue(context, [f_u, 0, 0, 0])
    from pydrake.systems.analysis import Simulator
    simulator = Simulator(est, context)
    simulator.AdvanceTo(1.0)
    h = basis.h
    P = est.GetOutputPort("covariance").Eval(context).reshape(h, h)
    assert np.allclose(P, P.T) and np.linalg.eigvalsh(P).min() > 0
    estimate = est.GetOutputPort("disturbance_estimate").Eval(context)
    assert np.linalg.norm(estimate - force) < 0.03 * np.linalg.norm(force)
    # A constant force: the estimated rate of the force is about zero.
    rate = est.GetOutputPort("adaptation_rate").Eval(context)
    phi = basis.evaluate(x[None, :9], np.zeros(6))[0]
    assert np.linalg.norm(phi @ rate) < 0.1
    # The paper's law (a random walk of a) has no rate: its output is zero.
    plain = AdaptiveEstimator(basis, PARAMS, EstimatorParams(rate_time_constant=0.0,
                                                             rate_process_noise=0.0))
    assert np.all(plain.GetOutputPort("adaptation_rate").Eval(plain.CreateDefaultContext()) == 0)
    with pytest.raises(ValueError, match="rate_process_noise"):
        EstimatorParams(rate_time_constant=0.5, rate_process_noise=0.0)
    with pytest.raises(ValueError, match="rate_time_constant must exceed"):
        EstimatorParams(rate_time_constant=0.005, rate_process_noise=1.0)


def test_the_planner_predicts_with_the_rate_step_by_step(basis):
    mpc = MpcParams(backend="rti", period=0.02)
    a = np.array(basis.a_init)
    rate = np.linspace(-1.0, 1.0, basis.h)
    for tau, connect in ((0.5, True), (0.5, False), (0.0, True)):
        planner = MlMpc(PARAMS, mpc, basis, rate_time_constant=tau)
        context = planner.CreateDefaultContext()
        reference = Figure8().sample(mpc.time_step * np.arange(mpc.horizon + 1))
        x = np.zeros(12)
        x[:9] = reference[0]
        planner.GetInputPort("state").FixValue(context, x)
        planner.GetInputPort("reference_horizon").FixValue(context, reference.ravel())
        planner.GetInputPort("adaptation").FixValue(context, a)
        planner.GetInputPort("covariance").FixValue(context, np.eye(basis.h).ravel())
        if connect:
            planner.GetInputPort("adaptation_rate").FixValue(context, rate)
        from pydrake.systems.analysis import Simulator
        Simulator(planner, context).Initialize()  # the initialization event plans once
        used = planner.problem.disturbance.a
        if tau > 0 and connect:
            mid = mpc.time_step * (np.arange(mpc.horizon) + 0.5)
            np.testing.assert_allclose(used, predicted_coefficients(a, rate, tau, mid))
        else:
            np.testing.assert_array_equal(used, a)
        assert planner.planner_state(context).failures == 0
        # The plan carries what it was solved with, and plan_adaptation gives the step's.
        plan = planner.planner_state(context).plan
        np.testing.assert_array_equal(plan.coefficients, np.broadcast_to(used, plan.coefficients.shape))
        out = planner.GetOutputPort("plan_adaptation")
        for k in (0, 3, mpc.horizon - 1):
            context.SetTime(plan.start_time + mpc.time_step * (k + 0.5))
            np.testing.assert_array_equal(out.Eval(context), plan.coefficients[k])


def test_per_step_coefficients_give_each_knot_its_own_force(basis):
    rng = np.random.default_rng(7)
    x = rng.uniform(-1, 1, (6, 9))
    x[:, 2] += 1.5
    A = rng.normal(size=(6, basis.h))
    f, J = LearnedDisturbance(basis, A)(x)
    for k in range(6):
        fk, Jk = basis.force_and_jacobian(x[k:k + 1], np.zeros(6), A[k])
        np.testing.assert_allclose(f[k], fk[0], atol=1e-12)
        np.testing.assert_allclose(J[k], Jk[0], atol=1e-12)
    # Finite differences of the per-sample force.
    e = 1e-6
    for i in range(9):
        dx = np.zeros_like(x)
        dx[:, i] = e
        fd = (LearnedDisturbance(basis, A)(x + dx)[0] - LearnedDisturbance(basis, A)(x - dx)[0]) / (2 * e)
        np.testing.assert_allclose(J[:, :, i], fd, atol=1e-5)
    # A batch of another length is an error; step(k) is the model of step k alone.
    with pytest.raises(ValueError, match="6 per-step coefficient vectors for a batch of 1"):
        LearnedDisturbance(basis, A)(x[:1])
    f3, _ = LearnedDisturbance(basis, A).step(3)(x[3:4])
    np.testing.assert_allclose(f3[0], f[3], atol=1e-12)


def test_a_cold_start_rolls_out_each_step_with_its_own_coefficients(basis):
    from drake_mlmpc.model.dynamics import hover_input, rk4_step
    from drake_mlmpc.planner.problem import MpcProblem
    from drake_mlmpc.planner.sqp import SqpSolver
    mpc = MpcParams()
    N = mpc.horizon
    A = np.tile(basis.a_init, (N, 1)) + np.linspace(0, 1, N)[:, None] * 0.3
    problem = MpcProblem(PARAMS, mpc, LearnedDisturbance(basis, A))
    x0 = np.zeros(9)
    x0[2] = 1.0
    U = np.tile(hover_input(PARAMS), (N, 1))
    X = SqpSolver(problem)._rollout(x0, U)
    # The horizon in one batch, one coefficient vector per step, agrees with that rollout.
    x_next = rk4_step(X[:-1], U, mpc.time_step, PARAMS, problem.disturbance)[0]
    np.testing.assert_allclose(X[1:], x_next, atol=1e-12)
