"""Tests of drake_mlmpc.model.dynamics: rotations, Euler-rate map, models, Jacobians and RK4."""

import numpy as np
import pytest
import scipy.linalg
from numpy.testing import assert_allclose, assert_array_equal
from pydrake.math import RollPitchYaw
from scipy.integrate import solve_ivp

from drake_mlmpc.model import dynamics as dyn
from drake_mlmpc.model.params import QuadrotorParams

PARAMS = QuadrotorParams()
# A vehicle with a full (non-diagonal) inertia, so that the gyroscopic terms
# and the Jacobian of J^-1 (J w x w) are exercised off the diagonal.
PARAMS_FULL_INERTIA = QuadrotorParams(
    mass=1.3, inertia=((0.010, 0.001, -0.0005), (0.001, 0.012, 0.0008),
                       (-0.0005, 0.0008, 0.020)))


def _random_eta(rng, n=None, max_pitch=1.2, max_angle=2.5):
    size = (3,) if n is None else (n, 3)
    eta = rng.uniform(-max_angle, max_angle, size=size)
    eta[..., 1] = rng.uniform(-max_pitch, max_pitch, size=size[:-1])
    return eta


def _random_full_state(rng):
    x = np.empty(12)
    x[0:3] = rng.normal(size=3)
    x[3:6] = rng.normal(size=3)
    x[6:9] = _random_eta(rng)
    x[9:12] = rng.normal(scale=2.0, size=3)
    return x


def _random_reduced(rng, K):
    x = np.empty((K, 9))
    x[:, 0:3] = rng.normal(size=(K, 3))
    x[:, 3:6] = rng.normal(size=(K, 3))
    x[:, 6:9] = _random_eta(rng, K, max_pitch=1.0, max_angle=1.0)
    u = np.empty((K, 4))
    u[:, 0] = rng.uniform(5.0, 15.0, size=K)
    u[:, 1:4] = rng.normal(scale=0.5, size=(K, 3))
    return x, u


def _central_jacobian(fun, z, eps=1e-6):
    z = np.asarray(z, dtype=float)
    f0 = np.asarray(fun(z))
    J = np.zeros(f0.shape + z.shape)
    for i in range(z.size):
        dz = np.zeros_like(z)
        dz.flat[i] = eps
        J[..., i] = (np.asarray(fun(z + dz)) - np.asarray(fun(z - dz))) / (2 * eps)
    return J


# --------------------------------------------------------------------------- rotations


def test_rotation_is_special_orthogonal_and_matches_drake_rpy():
    rng = np.random.default_rng(0)
    for _ in range(20):
        eta = rng.uniform(-np.pi, np.pi, size=3)
        eta[1] = rng.uniform(-1.5, 1.5)
        R = dyn.rotation(eta)
        assert R.shape == (3, 3)
        assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
        R_drake = RollPitchYaw(eta[0], eta[1], eta[2]).ToRotationMatrix().matrix()
        assert_allclose(R, R_drake, atol=1e-12)


def test_rotation_elementary_axes():
    # Pure yaw of 90 deg maps body x to inertial y; pure roll of 90 deg maps body z to -y.
    assert_allclose(dyn.rotation([0.0, 0.0, np.pi / 2]) @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0],
                    atol=1e-15)
    assert_allclose(dyn.rotation([np.pi / 2, 0.0, 0.0]) @ [0.0, 0.0, 1.0], [0.0, -1.0, 0.0],
                    atol=1e-15)
    assert_allclose(dyn.rotation([0.0, np.pi / 2, 0.0]) @ [0.0, 0.0, 1.0], [1.0, 0.0, 0.0],
                    atol=1e-15)


def test_rotation_batched_equals_per_row():
    rng = np.random.default_rng(1)
    etas = _random_eta(rng, 7)
    R = dyn.rotation(etas)
    assert R.shape == (7, 3, 3)
    for k in range(7):
        assert_allclose(R[k], dyn.rotation(etas[k]), rtol=0, atol=1e-15)
        assert_allclose(R[k], RollPitchYaw(*etas[k]).ToRotationMatrix().matrix(), atol=1e-12)


def test_thrust_direction_is_third_column_batched():
    rng = np.random.default_rng(2)
    etas = _random_eta(rng, 6)
    r3 = dyn.thrust_direction(etas)
    assert r3.shape == (6, 3)
    assert_allclose(r3, dyn.rotation(etas)[:, :, 2], atol=1e-15)
    for k in range(6):
        assert_allclose(dyn.thrust_direction(etas[k]), dyn.rotation(etas[k])[:, 2], atol=1e-15)


def test_thrust_direction_jacobian_finite_differences():
    rng = np.random.default_rng(3)
    for _ in range(10):
        eta = _random_eta(rng)
        J_fd = _central_jacobian(dyn.thrust_direction, eta)
        assert_allclose(dyn.thrust_direction_jacobian(eta), J_fd, rtol=1e-6, atol=1e-8)
    etas = _random_eta(rng, 4)
    J = dyn.thrust_direction_jacobian(etas)
    for k in range(4):
        assert_allclose(J[k], dyn.thrust_direction_jacobian(etas[k]), atol=1e-15)
    # The fused pass the planner uses returns the same r3 as the rotation's third column.
    r3, J2 = dyn.thrust_direction_and_jacobian(etas)
    assert_allclose(r3, dyn.rotation(etas)[:, :, 2], atol=1e-15)
    assert_allclose(J2, J, atol=0)


# --------------------------------------------------------------------------- Euler rates


def test_euler_rate_matrix_against_exponential_map_kinematics():
    """eta_dot = R_T(eta) omega, checked by integrating R_dot = R [omega]x exactly."""
    rng = np.random.default_rng(4)
    h = 1e-5
    for _ in range(15):
        eta = rng.uniform(-2.0, 2.0, size=3)
        eta[1] = rng.uniform(-1.2, 1.2)
        omega = rng.normal(scale=1.5, size=3)
        R = dyn.rotation(eta)
        eta_plus = dyn.euler_from_rotation(R @ scipy.linalg.expm(dyn.skew(omega) * h))
        eta_minus = dyn.euler_from_rotation(R @ scipy.linalg.expm(-dyn.skew(omega) * h))
        eta_dot_fd = (eta_plus - eta_minus) / (2 * h)
        assert_allclose(dyn.euler_rate_matrix(eta) @ omega, eta_dot_fd, rtol=0, atol=1e-6)


def test_euler_rate_matrix_inverse_is_inverse():
    rng = np.random.default_rng(5)
    etas = _random_eta(rng, 10)
    M = dyn.euler_rate_matrix(etas)
    Minv = dyn.euler_rate_matrix_inverse(etas)
    assert M.shape == Minv.shape == (10, 3, 3)
    for k in range(10):
        assert_allclose(M[k] @ Minv[k], np.eye(3), atol=1e-10)
        assert_allclose(Minv[k] @ M[k], np.eye(3), atol=1e-10)
        assert_allclose(Minv[k], np.linalg.inv(M[k]), rtol=1e-9, atol=1e-10)


def test_euler_from_rotation_round_trips():
    rng = np.random.default_rng(6)
    for _ in range(20):
        eta = rng.uniform(-3.0, 3.0, size=3)
        eta[1] = rng.uniform(-1.5, 1.5)
        assert_allclose(dyn.euler_from_rotation(dyn.rotation(eta)), eta, atol=1e-10)


def test_skew_and_vee():
    rng = np.random.default_rng(7)
    a, b = rng.normal(size=3), rng.normal(size=3)
    assert_allclose(dyn.skew(a) @ b, np.cross(a, b), atol=1e-14)
    assert_allclose(dyn.vee(dyn.skew(a)), a, atol=0)


# --------------------------------------------------------------------------- full model


@pytest.mark.parametrize("params", [PARAMS, PARAMS_FULL_INERTIA], ids=["diag", "full"])
def test_full_dynamics_jacobian_finite_differences(params):
    rng = np.random.default_rng(8)
    for _ in range(6):
        x = _random_full_state(rng)
        u = np.concatenate([[rng.uniform(2.0, 20.0)], rng.normal(scale=0.3, size=3)])
        f = rng.normal(size=3)
        A, B, D = dyn.full_dynamics_jacobian(x, u, f, params)
        assert A.shape == (12, 12) and B.shape == (12, 4) and D.shape == (12, 3)
        A_fd = _central_jacobian(lambda z: dyn.full_dynamics(z, u, f, params), x)
        B_fd = _central_jacobian(lambda z: dyn.full_dynamics(x, z, f, params), u)
        D_fd = _central_jacobian(lambda z: dyn.full_dynamics(x, u, z, params), f)
        assert_allclose(A, A_fd, rtol=1e-6, atol=1e-6)
        assert_allclose(B, B_fd, rtol=1e-6, atol=1e-6)
        assert_allclose(D, D_fd, rtol=1e-6, atol=1e-6)


def test_full_dynamics_gyroscopic_term():
    # With zero torque, J omega_dot = J omega x omega; check against a direct evaluation.
    params = PARAMS_FULL_INERTIA
    J = params.inertia_matrix
    omega = np.array([1.0, -2.0, 0.5])
    x = np.zeros(12)
    x[9:12] = omega
    xdot = dyn.full_dynamics(x, [0.0, 0.0, 0.0, 0.0], np.zeros(3), params)
    assert_allclose(J @ xdot[9:12], np.cross(J @ omega, omega), atol=1e-12)
    assert np.linalg.norm(xdot[9:12]) > 1e-3  # non-trivial for a non-spherical body


def test_hover_equilibrium_full_and_reduced():
    for params in (PARAMS, PARAMS_FULL_INERTIA):
        x = np.zeros(12)
        x[0:3] = [0.3, -1.0, 2.0]
        u = np.array([params.mass * params.gravity, 0.0, 0.0, 0.0])
        assert_allclose(dyn.full_dynamics(x, u, np.zeros(3), params), np.zeros(12),
                        rtol=0, atol=1e-12)
        xr = x[:9]
        assert_allclose(dyn.reduced_dynamics(xr, dyn.hover_input(params), params), np.zeros(9),
                        rtol=0, atol=1e-12)
        assert_allclose(dyn.reduced_dynamics(xr, dyn.hover_input(params), params, np.zeros(3)),
                        np.zeros(9), rtol=0, atol=1e-12)
    # Off the equilibrium it is not zero (sanity check that the test can fail).
    u = dyn.hover_input(PARAMS) * 1.1
    assert dyn.reduced_dynamics(np.zeros(9), u, PARAMS)[5] > 0.9


# --------------------------------------------------------------------------- reduced model


def test_reduced_dynamics_jacobian_finite_differences():
    rng = np.random.default_rng(9)
    x, u = _random_reduced(rng, 5)
    A, B = dyn.reduced_dynamics_jacobian(x, u, PARAMS)
    assert A.shape == (5, 9, 9) and B.shape == (5, 9, 4)
    for k in range(5):
        A_fd = _central_jacobian(lambda z: dyn.reduced_dynamics(z, u[k], PARAMS), x[k])
        B_fd = _central_jacobian(lambda z: dyn.reduced_dynamics(x[k], z, PARAMS), u[k])
        assert_allclose(A[k], A_fd, rtol=1e-6, atol=1e-7)
        assert_allclose(B[k], B_fd, rtol=1e-6, atol=1e-7)
        # Unbatched call agrees with the batched one.
        Ak, Bk = dyn.reduced_dynamics_jacobian(x[k], u[k], PARAMS)
        assert_allclose(Ak, A[k], atol=1e-15)
        assert_allclose(Bk, B[k], atol=1e-15)


def _linear_disturbance(C, c0):
    """A smooth state-dependent force model: force = C x + c0 + 0.1 sin(x_0) e_z."""
    def model(x):
        x = np.atleast_2d(x)
        force = x @ C.T + c0
        force[:, 2] += 0.1 * np.sin(x[:, 0])
        jac = np.broadcast_to(C, (x.shape[0], 3, 9)).copy()
        jac[:, 2, 0] += 0.1 * np.cos(x[:, 0])
        return force, jac
    return model


def test_reduced_dynamics_jacobian_with_disturbance_jacobian():
    rng = np.random.default_rng(10)
    C = rng.normal(scale=0.5, size=(3, 9))
    c0 = rng.normal(size=3)
    model = _linear_disturbance(C, c0)
    x, u = _random_reduced(rng, 4)
    force, jac = model(x)
    A, B = dyn.reduced_dynamics_jacobian(x, u, PARAMS, jac)
    A0, _ = dyn.reduced_dynamics_jacobian(x, u, PARAMS)
    assert not np.allclose(A, A0)  # the disturbance Jacobian must contribute
    for k in range(4):
        def f_x(z):
            fz, _ = model(z)
            return dyn.reduced_dynamics(z, u[k], PARAMS, fz[0])
        A_fd = _central_jacobian(f_x, x[k])
        B_fd = _central_jacobian(lambda z: dyn.reduced_dynamics(x[k], z, PARAMS, force[k]), u[k])
        assert_allclose(A[k], A_fd, rtol=1e-6, atol=1e-7)
        assert_allclose(B[k], B_fd, rtol=1e-6, atol=1e-7)


def test_reduced_dynamics_disturbance_enters_velocity_only():
    rng = np.random.default_rng(11)
    x, u = _random_reduced(rng, 3)
    f = rng.normal(size=(3, 3))
    diff = dyn.reduced_dynamics(x, u, PARAMS, f) - dyn.reduced_dynamics(x, u, PARAMS)
    assert_allclose(diff[:, 3:6], f / PARAMS.mass, atol=1e-14)
    assert_array_equal(diff[:, 0:3], 0.0)
    assert_array_equal(diff[:, 6:9], 0.0)


@pytest.mark.parametrize("with_disturbance", [False, True])
def test_rk4_step_jacobians_finite_differences(with_disturbance):
    rng = np.random.default_rng(12)
    K, dt = 5, 0.1
    x, u = _random_reduced(rng, K)
    model = None
    if with_disturbance:
        model = _linear_disturbance(rng.normal(scale=0.5, size=(3, 9)), rng.normal(size=3))
    x_next, Ax, Bu = dyn.rk4_step(x, u, dt, PARAMS, model)
    assert x_next.shape == (K, 9) and Ax.shape == (K, 9, 9) and Bu.shape == (K, 9, 4)
    for k in range(K):
        Ax_fd = _central_jacobian(lambda z: dyn.rk4_step(z[None], u[k][None], dt, PARAMS, model)[0][0],
                                  x[k])
        Bu_fd = _central_jacobian(lambda z: dyn.rk4_step(x[k][None], z[None], dt, PARAMS, model)[0][0],
                                  u[k])
        assert_allclose(Ax[k], Ax_fd, rtol=1e-6, atol=1e-7)
        assert_allclose(Bu[k], Bu_fd, rtol=1e-6, atol=1e-7)
    if with_disturbance:
        x_plain, Ax_plain, _ = dyn.rk4_step(x, u, dt, PARAMS)
        assert not np.allclose(x_plain, x_next)
        assert not np.allclose(Ax_plain, Ax)


def test_rk4_accuracy_against_solve_ivp():
    rng = np.random.default_rng(13)
    x0 = np.concatenate([rng.normal(size=3), rng.normal(size=3), [0.2, -0.1, 0.4]])
    u = np.array([11.0, 0.3, -0.2, 0.5])
    dt, steps = 0.01, 100
    x = x0[None].copy()
    for _ in range(steps):
        x, _, _ = dyn.rk4_step(x, u[None], dt, PARAMS)
    sol = solve_ivp(lambda t, z: dyn.reduced_dynamics(z, u, PARAMS), (0.0, dt * steps), x0,
                    method="DOP853", rtol=1e-9, atol=1e-12)
    assert sol.success
    assert_allclose(x[0], sol.y[:, -1], rtol=0, atol=1e-6)
    # The trajectory moves substantially, so the comparison is not trivial.
    assert np.linalg.norm(sol.y[:, -1] - x0) > 1.0


def test_rk4_accuracy_with_disturbance():
    rng = np.random.default_rng(14)
    model = _linear_disturbance(rng.normal(scale=0.3, size=(3, 9)), rng.normal(size=3))
    x0 = np.concatenate([rng.normal(size=3), rng.normal(size=3), [0.1, 0.2, -0.3]])
    u = np.array([9.0, -0.2, 0.1, 0.3])
    x = x0[None].copy()
    for _ in range(100):
        x, _, _ = dyn.rk4_step(x, u[None], 0.01, PARAMS, model)

    def rhs(t, z):
        return dyn.reduced_dynamics(z, u, PARAMS, model(z)[0][0])
    sol = solve_ivp(rhs, (0.0, 1.0), x0, method="DOP853", rtol=1e-9, atol=1e-12)
    assert_allclose(x[0], sol.y[:, -1], rtol=0, atol=1e-6)


# --------------------------------------------------------------------------- full vs reduced


def test_full_and_reduced_models_agree():
    rng = np.random.default_rng(15)
    for _ in range(10):
        x = _random_full_state(rng)
        f_u = rng.uniform(2.0, 20.0)
        tau = rng.normal(scale=0.2, size=3)
        f = rng.normal(size=3)
        xdot_full = dyn.full_dynamics(x, np.concatenate([[f_u], tau]), f, PARAMS)
        eta_u = dyn.euler_rate_matrix(x[6:9]) @ x[9:12]
        xdot_red = dyn.reduced_dynamics(x[:9], np.concatenate([[f_u], eta_u]), PARAMS, f)
        assert_allclose(xdot_full[0:6], xdot_red[0:6], rtol=1e-12, atol=1e-12)
        assert_allclose(xdot_full[6:9], eta_u, rtol=1e-12, atol=1e-12)
        assert_allclose(xdot_red[6:9], eta_u, rtol=0, atol=0)
        assert_allclose(dyn.reduced_state(x), x[:9], atol=0)
