"""Tests of the adaptation law's pure functions (drake_mlmpc.model.adaptation).

* The discrete two-step filter identifies a on synthetic data y = phi a + noise.
* As dt -> 0 the discrete recursion (R_d = R / dt) converges, at first order,
  to the continuous law: P to the Riccati solution of covariance_rate, a_hat to
  the solution of adaptation_rate, both integrated here with solve_ivp.
* The tracking term P (B B^+ phi_tilde)^T M e against an independent numpy
  computation, and its entry into kalman_update.
* measured_residual inverts the translational dynamics.
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy.integrate import solve_ivp

from drake_mlmpc.model.adaptation import (adaptation_rate, covariance_rate, kalman_predict,
                                          kalman_update, measured_residual, tracking_term)
from drake_mlmpc.model.dynamics import reduced_input_matrix, rotation, thrust_direction
from drake_mlmpc.model.params import QuadrotorParams

PARAMS = QuadrotorParams()


def _run_filter(a0, P0, phi_of_k, y_of_k, sigma, Q, R, dt, steps):
    a, P = np.array(a0, dtype=float), np.array(P0, dtype=float)
    for k in range(steps):
        a, P = kalman_predict(a, P, sigma, Q, dt)
        a, P = kalman_update(a, P, phi_of_k(k), y_of_k(k), R, dt)
    return a, P


# -- identification on synthetic data -------------------------------------------------------

def test_filter_identifies_coefficients_from_noisy_synthetic_data():
    rng = np.random.default_rng(1234)
    h, dt, noise = 5, 0.01, 0.05
    steps = 2000  # 20 s of 100 Hz samples
    a_true = np.array([1.0, -2.0, 0.5, 3.0, -1.0])
    Q = 1e-4 * np.eye(h)
    R = noise ** 2 * dt * np.eye(3)  # R / dt is the per-sample noise covariance
    phis = rng.normal(size=(steps, 3, h))
    ys = np.einsum("kij,j->ki", phis, a_true) + rng.normal(scale=noise, size=(steps, 3))
    P0 = np.eye(h)
    a, P = _run_filter(np.zeros(h), P0, lambda k: phis[k], lambda k: ys[k], 0.0, Q, R, dt,
                       steps)
    assert np.all(np.isfinite(a)) and np.all(np.isfinite(P))
    assert np.linalg.norm(a - a_true) < 0.05 * np.linalg.norm(a_true)
    # The covariance stays symmetric positive definite and shrinks by orders of magnitude.
    assert_allclose(P, P.T, atol=1e-15)
    assert np.linalg.eigvalsh(P).min() > 0
    assert np.trace(P) < 1e-2 * np.trace(P0)


def test_filter_without_information_does_not_converge():
    """Control for the test above: with phi = 0 the data carry no information, so a stays
    at its initial value and P grows by Q dt per step (the test above can fail)."""
    h, dt, steps = 5, 0.01, 200
    Q = 1e-4 * np.eye(h)
    R = 0.05 ** 2 * dt * np.eye(3)
    a0 = np.array([0.1, 0.2, 0.3, 0.4, 0.5])
    a, P = _run_filter(a0, np.eye(h), lambda k: np.zeros((3, h)), lambda k: np.ones(3), 0.0,
                       Q, R, dt, steps)
    assert_allclose(a, a0, rtol=0, atol=1e-15)
    assert_allclose(P, np.eye(h) + steps * dt * Q, rtol=1e-12)


# -- convergence to the continuous law ---------------------------------------------------------

H = 4
SIGMA = 0.2
T_END = 1.0
DTS = (1e-2, 1e-3, 1e-4)


@pytest.fixture(scope="module")
def continuous_problem():
    rng = np.random.default_rng(7)
    phi = rng.normal(size=(3, H))
    assert np.linalg.matrix_rank(phi) == 3  # one direction of a is unobserved: Q and sigma act there
    Q = 0.3 * np.eye(H)
    R = 0.5 * np.eye(3)
    P0 = np.diag([2.0, 1.0, 0.5, 1.5])
    a0 = np.array([0.3, -0.2, 0.1, 0.5])
    y = np.array([1.0, -0.5, 2.0])

    def rhs(t, z):
        a, P = z[:H], z[H:].reshape(H, H)
        return np.concatenate([adaptation_rate(a, P, phi, y, SIGMA, R),
                               covariance_rate(P, phi, SIGMA, Q, R).ravel()])

    sol = solve_ivp(rhs, (0.0, T_END), np.concatenate([a0, P0.ravel()]), method="DOP853",
                    rtol=1e-10, atol=1e-12)
    assert sol.success
    a_cont, P_cont = sol.y[:H, -1], sol.y[H:, -1].reshape(H, H)

    # P alone, integrated separately, as the brief's Riccati reference.
    sol_P = solve_ivp(lambda t, p: covariance_rate(p.reshape(H, H), phi, SIGMA, Q, R).ravel(),
                      (0.0, T_END), P0.ravel(), method="DOP853", rtol=1e-10, atol=1e-12)
    assert sol_P.success
    assert_allclose(sol_P.y[:, -1].reshape(H, H), P_cont, rtol=1e-8, atol=1e-10)

    discrete = {}
    for dt in DTS:
        steps = int(round(T_END / dt))
        discrete[dt] = _run_filter(a0, P0, lambda k: phi, lambda k: y, SIGMA, Q, R, dt, steps)
    return dict(phi=phi, Q=Q, R=R, P0=P0, a0=a0, y=y, a_cont=a_cont, P_cont=P_cont,
                discrete=discrete)


def test_covariance_does_not_depend_on_measurements(continuous_problem):
    c = continuous_problem
    _, P_zero_y = _run_filter(c["a0"], c["P0"], lambda k: c["phi"], lambda k: np.zeros(3),
                              SIGMA, c["Q"], c["R"], 1e-2, 100)
    assert_allclose(P_zero_y, c["discrete"][1e-2][1], rtol=0, atol=1e-14)


def test_covariance_converges_to_riccati_solution(continuous_problem):
    c = continuous_problem
    P_cont = c["P_cont"]
    # Sanity: the solution moved far from P0, so matching it is not trivial.
    assert np.linalg.norm(P_cont - c["P0"]) > 0.5 * np.linalg.norm(c["P0"])
    errors = [np.linalg.norm(c["discrete"][dt][1] - P_cont) / np.linalg.norm(P_cont)
              for dt in DTS]
    for coarse, fine in zip(errors, errors[1:]):
        assert fine < coarse / 5.0, errors
    assert errors[-1] < 1e-3, errors


def test_estimate_converges_to_continuous_adaptation_law(continuous_problem):
    c = continuous_problem
    a_cont = c["a_cont"]
    assert np.linalg.norm(a_cont - c["a0"]) > 0.5 * np.linalg.norm(c["a0"])
    errors = [np.linalg.norm(c["discrete"][dt][0] - a_cont) / np.linalg.norm(a_cont)
              for dt in DTS]
    for coarse, fine in zip(errors, errors[1:]):
        assert fine < coarse / 5.0, errors  # first order: ~10x per decade
    assert errors[-1] < 1e-3, errors


# -- the tracking term ----------------------------------------------------------------------------

def _random_tracking_inputs(rng, h=6):
    A = rng.normal(size=(h, h))
    P = A @ A.T + 0.1 * np.eye(h)
    C = rng.normal(size=(9, 9))
    M = C @ C.T + 0.5 * np.eye(9)
    x = rng.normal(size=9)
    x[6:9] = rng.uniform(-0.6, 0.6, size=3)
    x_d = x + rng.normal(scale=0.3, size=9)
    phi_x = rng.normal(size=(3, h))
    phi_xd = rng.normal(size=(3, h))
    return P, M, x, x_d, phi_x, phi_xd


#: A vehicle with mass != 1 so that the 1/m of phi_tilde is exercised.
HEAVY = QuadrotorParams(mass=1.7, max_thrust=40.0)


def test_tracking_term_vanishes_without_tracking_error():
    rng = np.random.default_rng(3)
    P, M, x, x_d, phi_x, phi_xd = _random_tracking_inputs(rng)
    h = P.shape[0]
    assert_array_equal(tracking_term(P, phi_x, phi_xd, x, x.copy(), M, HEAVY), np.zeros(h))
    assert_array_equal(tracking_term(P, phi_x, phi_x.copy(), x, x_d, M, HEAVY), np.zeros(h))


@pytest.mark.parametrize("params", [PARAMS, HEAVY], ids=["unit_mass", "heavy"])
def test_tracking_term_matches_independent_computation(params):
    rng = np.random.default_rng(4)
    for _ in range(5):
        P, M, x, x_d, phi_x, phi_xd = _random_tracking_inputs(rng)
        h = P.shape[0]
        B = reduced_input_matrix(x, params)
        assert B.shape == (9, 4)
        phi_tilde = np.zeros((9, h))
        phi_tilde[3:6] = (phi_x - phi_xd) / params.mass
        expected = P @ (B @ np.linalg.pinv(B) @ phi_tilde).T @ M @ (x - x_d)
        got = tracking_term(P, phi_x, phi_xd, x, x_d, M, params)
        assert got.shape == (h,)
        assert np.linalg.norm(expected) > 1e-3  # a non-trivial comparison
        assert_allclose(got, expected, rtol=1e-9, atol=1e-12)


def test_tracking_term_keeps_only_the_thrust_axis_component():
    """B B^+ projects the velocity rows of phi_tilde onto the thrust axis r3(eta): a force
    difference perpendicular to r3 cannot be compensated and gives no tracking term."""
    rng = np.random.default_rng(5)
    P, M, x, x_d, phi_x, _ = _random_tracking_inputs(rng)
    r3 = thrust_direction(x[6:9])
    perp = np.eye(3) - np.outer(r3, r3)
    dphi = rng.normal(size=phi_x.shape)
    got = tracking_term(P, phi_x, phi_x - perp @ dphi, x, x_d, M, HEAVY)
    assert_allclose(got, 0.0, atol=1e-12)
    got_parallel = tracking_term(P, phi_x, phi_x - np.outer(r3, r3) @ dphi, x, x_d, M,
                                  HEAVY)
    assert np.linalg.norm(got_parallel) > 1e-3


def test_kalman_update_adds_dt_times_tracking():
    rng = np.random.default_rng(6)
    h, dt = 6, 0.01
    A = rng.normal(size=(h, h))
    P_pred = A @ A.T + 0.1 * np.eye(h)
    a_pred = rng.normal(size=h)
    phi = rng.normal(size=(3, h))
    y = rng.normal(size=3)
    R = 0.02 * np.eye(3)
    tracking = rng.normal(size=h)
    a0, P0 = kalman_update(a_pred, P_pred, phi, y, R, dt)
    a1, P1 = kalman_update(a_pred, P_pred, phi, y, R, dt, tracking)
    assert_allclose(a1 - a0, dt * tracking, rtol=1e-12, atol=1e-15)
    assert_array_equal(P1, P0)  # the tracking term does not touch the covariance
    assert not np.allclose(a1, a0)


# -- the measured residual ------------------------------------------------------------------------

def test_measured_residual_recovers_true_force():
    params = QuadrotorParams(mass=1.3, gravity=9.81)
    eta = np.array([0.15, -0.1, 0.7])
    f_u = 13.2
    thrust_vec = rotation(eta) @ np.array([0.0, 0.0, f_u])
    assert_allclose(thrust_vec, thrust_direction(eta) * f_u, atol=1e-12)
    f_true = np.array([0.8, -1.4, 0.35])
    dt = 0.01
    dv = dt * (thrust_vec + f_true - params.mass * params.gravity * np.array([0, 0, 1.0])) \
        / params.mass
    y = measured_residual(dv, dt, thrust_vec, params)
    assert_allclose(y, f_true, rtol=0, atol=1e-12)
    # Batched: several (velocity change, thrust) pairs at once.
    forces = np.array([f_true, -f_true, np.zeros(3)])
    thrusts = np.array([thrust_vec, 0.5 * thrust_vec, thrust_vec])
    dvs = dt * (thrusts + forces - params.mass * params.gravity * np.array([0, 0, 1.0])) \
        / params.mass
    assert_allclose(measured_residual(dvs, dt, thrusts, params), forces, rtol=0, atol=1e-12)
