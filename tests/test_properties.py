"""Property-based tests (hypothesis) on the dynamics, the estimator update and the bounds."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from drake_mlmpc.model import dynamics as dyn
from drake_mlmpc.model.adaptation import kalman_predict, kalman_update
from drake_mlmpc.ccm import load_shipped_metric
from drake_mlmpc.ccm.bounds import corollary2_error_bound
from drake_mlmpc.tube.heuristic import planning_tube
from drake_mlmpc.learning import LearnedDisturbance, load_shipped_model
from drake_mlmpc.model.params import QuadrotorParams

PARAMS = QuadrotorParams()
BASIS = load_shipped_model()
METRIC = load_shipped_metric()
TUBE = planning_tube(METRIC, BASIS)
SETTINGS = settings(max_examples=60, deadline=None)


def bounded(low, high, shape):
    return arrays(np.float64, shape, elements=st.floats(low, high, allow_nan=False,
                                                         allow_infinity=False))


# The valid domain: |roll|, |pitch| < pi/2 (away from the Euler singularity), any yaw,
# speeds and rates a quadrotor reaches, inputs within the actuator limits.
positions = bounded(-50.0, 50.0, 3)
velocities = bounded(-30.0, 30.0, 3)
tilts = bounded(-1.4, 1.4, 2)
yaws = bounded(-10.0, 10.0, 1)
rates = bounded(-20.0, 20.0, 3)
thrusts = st.floats(PARAMS.min_thrust, PARAMS.max_thrust)
torques = bounded(-PARAMS.max_torque[0], PARAMS.max_torque[0], 3)
forces = bounded(-30.0, 30.0, 3)


@SETTINGS
@given(positions, velocities, tilts, yaws, rates, thrusts, torques, forces)
def test_full_dynamics_and_its_jacobian_are_finite_on_the_valid_domain(p, v, tilt, yaw, w, f, tau,
                                                                       force):
    x = np.concatenate([p, v, tilt, yaw, w])
    u = np.concatenate([[f], tau])
    xdot = dyn.full_dynamics(x, u, force, PARAMS)
    A, B, F = dyn.full_dynamics_jacobian(x, u, force, PARAMS)
    for value in (xdot, A, B, F):
        assert np.all(np.isfinite(value))


@SETTINGS
@given(st.lists(st.tuples(positions, velocities, tilts, yaws), min_size=1, max_size=6),
       st.lists(st.tuples(thrusts, bounded(-3.0, 3.0, 3)), min_size=6, max_size=6),
       st.floats(0.001, 0.2), arrays(np.float64, 8, elements=st.floats(-3.0, 3.0)))
def test_rk4_with_the_learned_model_is_finite_on_the_valid_domain(states, inputs, dt, a):
    X = np.array([np.concatenate(s) for s in states])
    X[:, 2] = np.abs(X[:, 2])  # above the ground
    U = np.array([np.concatenate([[f], r]) for f, r in inputs])[: len(X)]
    model = LearnedDisturbance(BASIS, a, np.zeros(6))
    for out in dyn.rk4_step(X, U, dt, PARAMS, model):
        assert np.all(np.isfinite(out))


@st.composite
def spd(draw, n):
    L = draw(bounded(-2.0, 2.0, (n, n)))
    return L @ L.T + draw(st.floats(1e-3, 1.0)) * np.eye(n)


@SETTINGS
@given(spd(8), st.lists(st.tuples(bounded(-5.0, 5.0, (3, 8)), bounded(-50.0, 50.0, 3)),
                        min_size=1, max_size=25),
       st.floats(0.0, 5.0), st.floats(1e-3, 10.0), st.floats(1e-3, 1.0),
       st.sampled_from([0.001, 0.01, 0.05]))
def test_the_estimator_covariance_stays_symmetric_positive_definite(P0, samples, sigma, q, r,
                                                                     dt):
    a, P = np.zeros(8), P0
    Q, R = q * np.eye(8), r * np.eye(3)
    for phi, y in samples:
        a, P = kalman_predict(a, P, sigma, Q, dt)
        a, P = kalman_update(a, P, phi, y, R, dt)
        assert np.all(np.isfinite(a)) and np.all(np.isfinite(P))
        np.testing.assert_allclose(P, P.T, atol=1e-12 * max(1.0, np.abs(P).max()))
        assert np.linalg.eigvalsh(P)[0] > 0


@SETTINGS
@given(st.floats(1e-4, 0.999), st.floats(1e-4, 0.999), st.floats(0.0, 5.0), st.floats(0.0, 1.0))
def test_the_tube_is_monotone_in_delta(d1, d2, t, e0):
    lo, hi = min(d1, d2), max(d1, d2)
    M, P = np.diag([2.0, 1.0, 3.0]), np.diag([0.5, 0.2])
    # A smaller delta (more confidence) never gives a smaller tube.
    e_lo = corollary2_error_bound(t, e0, M, P, BASIS.p_init, 0.5, 2.0, lo)
    e_hi = corollary2_error_bound(t, e0, M, P, BASIS.p_init, 0.5, 2.0, hi)
    assert e_lo >= e_hi - 1e-12 and math.isfinite(e_lo)
    offsets = np.array([t])
    tube_lo = planning_tube(METRIC, BASIS, delta=lo)(offsets, BASIS.a_init, BASIS.p_init)
    tube_hi = planning_tube(METRIC, BASIS, delta=hi)(offsets, BASIS.a_init, BASIS.p_init)
    assert tube_lo[0] >= tube_hi[0] - 1e-12
