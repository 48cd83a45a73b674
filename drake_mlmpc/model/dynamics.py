"""The quadrotor's dynamics, written once and shared by every part of the project.

Conventions (section II of the paper):

* Full state ``x = [p, v, eta, omega]`` in R^12: inertial position p [m] and
  velocity v [m/s], ZYX Euler angles ``eta = [roll, pitch, yaw]`` [rad] with
  ``R(eta) = Rz(yaw) Ry(pitch) Rx(roll)`` (body to inertial), body angular
  velocity omega [rad/s].
* Full input ``u = [f_u, tau_u]``: collective thrust along the body z axis [N]
  and body torque [N m].
* Reduced state ``x = [p, v, eta]`` in R^9 and input ``u = [f_u, eta_u]`` with
  ``eta_dot = eta_u`` [rad/s] (section IV), used by the planner, the contraction
  controller and the metric synthesis.
* Disturbances enter as an inertial force f_dist [N] on the translational
  dynamics (``f_d = [0, f_dist/m, 0]`` in the input-affine form).

All functions are pure numpy and accept a leading batch dimension where noted,
so that the planner can evaluate a whole horizon in one call.
"""

from __future__ import annotations

import math
from typing import Callable, Optional, Tuple

import numpy as np

from .params import QuadrotorParams

E3 = np.array([0.0, 0.0, 1.0])

#: Sizes of the state and input vectors.
FULL_STATE_SIZE = 12
FULL_INPUT_SIZE = 4
REDUCED_STATE_SIZE = 9
REDUCED_INPUT_SIZE = 4

#: A disturbance model for the reduced dynamics: maps a batch of reduced
#: states (K, 9) to the force (K, 3) [N] and its Jacobian (K, 3, 9). A model whose
#: ``accepts_thrust_direction`` is true is also handed the states' (r3, d r3 / d eta)
#: as ``thrust_direction=``, which :func:`rk4_step` computes for the dynamics anyway.
DisturbanceModel = Callable[[np.ndarray], Tuple[np.ndarray, np.ndarray]]


_EYE3 = np.eye(3)
_EYE9 = np.eye(9)
# The constant parts of B(x), B(x)^dagger and B B^dagger of the reduced model (copied, then
# the state-dependent entries set).
_INPUT_MATRIX_TEMPLATE = np.zeros((9, 4))
_INPUT_MATRIX_TEMPLATE[6:9, 1:4] = _EYE3
_PSEUDOINVERSE_TEMPLATE = np.zeros((4, 9))
_PSEUDOINVERSE_TEMPLATE[1:4, 6:9] = _EYE3
_PROJECTION_TEMPLATE = np.zeros((9, 9))
_PROJECTION_TEMPLATE[6:9, 6:9] = _EYE3
for _constant in (_EYE3, _EYE9, _INPUT_MATRIX_TEMPLATE, _PSEUDOINVERSE_TEMPLATE,
                  _PROJECTION_TEMPLATE):
    _constant.setflags(write=False)


def skew(w: np.ndarray) -> np.ndarray:
    """The matrix [w]x with [w]x b = w x b."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for two 3-vectors (numpy's general ``cross`` costs ~15 us a call)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def vee(S: np.ndarray) -> np.ndarray:
    """Inverse of :func:`skew` for a skew-symmetric matrix."""
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


def rotation(eta: np.ndarray) -> np.ndarray:
    """Body-to-inertial rotation R(eta) = Rz(yaw) Ry(pitch) Rx(roll) (eq. system).

    ``eta`` has shape (..., 3); the result has shape (..., 3, 3).
    """
    eta = np.asarray(eta, dtype=float)
    cr, sr, cp, sp, cy, sy = _euler_trig(eta)
    R = np.empty(eta.shape[:-1] + (3, 3))
    R[..., 0, 0] = cy * cp
    R[..., 0, 1] = cy * sp * sr - sy * cr
    R[..., 0, 2] = cy * sp * cr + sy * sr
    R[..., 1, 0] = sy * cp
    R[..., 1, 1] = sy * sp * sr + cy * cr
    R[..., 1, 2] = sy * sp * cr - cy * sr
    R[..., 2, 0] = -sp
    R[..., 2, 1] = cp * sr
    R[..., 2, 2] = cp * cr
    return R


def thrust_direction(eta: np.ndarray) -> np.ndarray:
    """The body z axis in the inertial frame, r3(eta) = R(eta) e3, shape (..., 3)."""
    eta = np.asarray(eta, dtype=float)
    return _thrust_direction_from(*_euler_trig(eta))


def _euler_trig(eta: np.ndarray):
    """(cos, sin) of roll, pitch and yaw: cr, sr, cp, sp, cy, sy (floats for one eta: the
    math module costs a tenth of numpy's ufuncs on scalars, and every 100 Hz and
    integrator call is on one state)."""
    if eta.ndim == 1:
        r, p, y = eta.tolist()
        return (math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y))
    return (np.cos(eta[..., 0]), np.sin(eta[..., 0]), np.cos(eta[..., 1]),
            np.sin(eta[..., 1]), np.cos(eta[..., 2]), np.sin(eta[..., 2]))


def _thrust_direction_from(cr, sr, cp, sp, cy, sy) -> np.ndarray:
    """r3 = R(eta) e3 from the Euler angles' cosines and sines."""
    r3 = np.empty(np.shape(cr) + (3,))
    r3[..., 0] = cy * sp * cr + sy * sr
    r3[..., 1] = sy * sp * cr - cy * sr
    r3[..., 2] = cp * cr
    return r3


def thrust_direction_jacobian(eta: np.ndarray) -> np.ndarray:
    """J(eta) = d r3 / d eta, shape (..., 3, 3) (the Jacobian of section IV)."""
    return thrust_direction_and_jacobian(eta)[1]


def thrust_direction_and_jacobian(eta: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """(r3(eta) (..., 3), J(eta) (..., 3, 3)) from one evaluation of the sines and cosines."""
    eta = np.asarray(eta, dtype=float)
    cr, sr, cp, sp, cy, sy = trig = _euler_trig(eta)
    spcr, spsr = sp * cr, sp * sr
    r3 = _thrust_direction_from(*trig)
    J = np.empty(eta.shape[:-1] + (3, 3))
    J[..., 0, 0] = -cy * spsr + sy * cr
    J[..., 1, 0] = -sy * spsr - cy * cr
    J[..., 2, 0] = -cp * sr
    J[..., 0, 1] = cy * cp * cr
    J[..., 1, 1] = sy * cp * cr
    J[..., 2, 1] = -spcr
    J[..., 0, 2] = -r3[..., 1]
    J[..., 1, 2] = r3[..., 0]
    J[..., 2, 2] = 0.0
    return r3, J


def thrust_direction_hessian(eta: np.ndarray) -> np.ndarray:
    """H(eta) = d^2 r3 / d eta^2, H[i, j, k] = d^2 r3_i / (d eta_j d eta_k) (section IV).

    Shape (3, 3, 3) for a single eta.
    """
    cr, sr = np.cos(eta[0]), np.sin(eta[0])
    cp, sp = np.cos(eta[1]), np.sin(eta[1])
    cy, sy = np.cos(eta[2]), np.sin(eta[2])
    r3 = thrust_direction(eta)
    H = np.zeros((3, 3, 3))
    H[:, 0, 0] = -r3
    H[:, 0, 1] = H[:, 1, 0] = [-cy * cp * sr, -sy * cp * sr, sp * sr]
    H[:, 0, 2] = H[:, 2, 0] = [sy * sp * sr + cy * cr, -cy * sp * sr + sy * cr, 0.0]
    H[:, 1, 1] = [-cy * sp * cr, -sy * sp * cr, -cp * cr]
    H[:, 1, 2] = H[:, 2, 1] = [-sy * cp * cr, cy * cp * cr, 0.0]
    H[:, 2, 2] = [-cy * sp * cr - sy * sr, -sy * sp * cr + cy * sr, 0.0]
    return H


def euler_rate_matrix(eta: np.ndarray) -> np.ndarray:
    """R_T(eta): maps body angular velocity to ZYX Euler-angle rates, eta_dot = R_T omega (eq. system).

    Singular at pitch = +-pi/2, outside the paper's domain T.
    """
    eta = np.asarray(eta, dtype=float)
    cr, sr, cp, sp, _, _ = _euler_trig(eta)
    tp = sp / cp
    M = np.zeros(eta.shape[:-1] + (3, 3))
    M[..., 0, 0] = 1.0
    M[..., 0, 1] = sr * tp
    M[..., 0, 2] = cr * tp
    M[..., 1, 1] = cr
    M[..., 1, 2] = -sr
    M[..., 2, 1] = sr / cp
    M[..., 2, 2] = cr / cp
    return M


def euler_rate_matrix_inverse(eta: np.ndarray) -> np.ndarray:
    """R_T(eta)^-1: maps Euler-angle rates to body angular velocity."""
    eta = np.asarray(eta, dtype=float)
    cr, sr, cp, sp, _, _ = _euler_trig(eta)
    M = np.zeros(eta.shape[:-1] + (3, 3))
    M[..., 0, 0] = 1.0
    M[..., 0, 2] = -sp
    M[..., 1, 1] = cr
    M[..., 1, 2] = sr * cp
    M[..., 2, 1] = -sr
    M[..., 2, 2] = cr * cp
    return M


def _euler_rate_matrix_derivatives(eta: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """d R_T / d roll and d R_T / d pitch (R_T does not depend on yaw)."""
    cr, sr = np.cos(eta[0]), np.sin(eta[0])
    cp, sp, tp = np.cos(eta[1]), np.sin(eta[1]), np.tan(eta[1])
    d_roll = np.array([[0.0, cr * tp, -sr * tp], [0.0, -sr, -cr], [0.0, cr / cp, -sr / cp]])
    sec2 = 1.0 / cp**2
    d_pitch = np.array([[0.0, sr * sec2, cr * sec2], [0.0, 0.0, 0.0],
                        [0.0, sr * sp * sec2, cr * sp * sec2]])
    return d_roll, d_pitch


def euler_from_rotation(R: np.ndarray) -> np.ndarray:
    """ZYX Euler angles [roll, pitch, yaw] of rotation matrices (..., 3, 3) (inverse of
    :func:`rotation`), shape (..., 3)."""
    R = np.asarray(R, dtype=float)
    pitch = -np.arcsin(np.clip(R[..., 2, 0], -1.0, 1.0))
    roll = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    yaw = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    return np.stack([roll, pitch, yaw], axis=-1)


def euler_from_thrust_direction(direction: np.ndarray, yaw) -> np.ndarray:
    """ZYX Euler angles with the given yaw whose thrust axis r3(eta) is parallel to ``direction``.

    In the yaw-rotated frame r3 = [sin(pitch) cos(roll), -sin(roll), cos(pitch) cos(roll)],
    so roll = asin(-d_y'), pitch = atan2(d_x', d_z'). Batched over (..., 3).
    """
    d = np.asarray(direction, dtype=float)
    if d.ndim == 1 and np.ndim(yaw) == 0:  # one direction: the math module (see _euler_trig)
        d0, d1, d2 = d.tolist()
        yaw = float(yaw)
        cy, sy = math.cos(yaw), math.sin(yaw)
        n = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        dy = -sy * d0 + cy * d1
        return np.array([math.asin(min(max(-dy / n, -1.0), 1.0)),
                         math.atan2(cy * d0 + sy * d1, d2), yaw])
    yaw = np.broadcast_to(np.asarray(yaw, dtype=float), d.shape[:-1])
    cy, sy = np.cos(yaw), np.sin(yaw)
    dx = cy * d[..., 0] + sy * d[..., 1]
    dy = -sy * d[..., 0] + cy * d[..., 1]
    n = np.linalg.norm(d, axis=-1)
    roll = np.arcsin(np.clip(-dy / n, -1.0, 1.0))
    pitch = np.arctan2(dx, d[..., 2])
    return np.stack([roll, pitch, yaw], axis=-1)


def full_dynamics(x: np.ndarray, u: np.ndarray, f_dist: np.ndarray,
                  params: QuadrotorParams) -> np.ndarray:
    """Time derivative of the 12-state model, eq. (system) with tau_dist = 0:

    p_dot = v;  m v_dot = R(eta) [0, 0, f_u] + f_dist - m g e3;
    eta_dot = R_T(eta) omega;  J omega_dot = J omega x omega + tau_u.
    """
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    f_dist = np.asarray(f_dist, dtype=float)
    m, g = params.mass, params.gravity
    J = params.inertia_matrix
    v, eta, omega = x[3:6], x[6:9], x[9:12]
    f_u, tau = u[0], u[1:4]
    xdot = np.empty(12)
    xdot[0:3] = v
    xdot[3:6] = (thrust_direction(eta) * f_u + f_dist) / m - g * E3
    xdot[6:9] = euler_rate_matrix(eta) @ omega
    xdot[9:12] = params.inertia_inverse @ (cross3(J @ omega, omega) + tau)
    return xdot


def full_dynamics_jacobian(x: np.ndarray, u: np.ndarray, f_dist: np.ndarray,
                           params: QuadrotorParams) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Jacobians of :func:`full_dynamics`: (d/dx (12x12), d/du (12x4), d/df_dist (12x3))."""
    x = np.asarray(x, dtype=float)
    m = params.mass
    J = params.inertia_matrix
    Jinv = np.linalg.inv(J)
    eta, omega = x[6:9], x[9:12]
    f_u = float(u[0])
    A = np.zeros((12, 12))
    A[0:3, 3:6] = np.eye(3)
    A[3:6, 6:9] = thrust_direction_jacobian(eta) * f_u / m
    d_roll, d_pitch = _euler_rate_matrix_derivatives(eta)
    A[6:9, 6] = d_roll @ omega
    A[6:9, 7] = d_pitch @ omega
    A[6:9, 9:12] = euler_rate_matrix(eta)
    A[9:12, 9:12] = Jinv @ (skew(J @ omega) - skew(omega) @ J)
    B = np.zeros((12, 4))
    B[3:6, 0] = thrust_direction(eta) / m
    B[9:12, 1:4] = Jinv
    D = np.zeros((12, 3))
    D[3:6, :] = np.eye(3) / m
    return A, B, D


def reduced_state(x_full: np.ndarray) -> np.ndarray:
    """The reduced state [p, v, eta] of a full state (drops omega)."""
    return np.asarray(x_full, dtype=float)[..., :9]


def reduced_drift(x: np.ndarray, params: QuadrotorParams) -> np.ndarray:
    """f(x) = [v, -g e3, 0] of the reduced model (section IV), shape (..., 9)."""
    x = np.asarray(x, dtype=float)
    f = np.zeros_like(x)
    f[..., 0:3] = x[..., 3:6]
    f[..., 5] = -params.gravity
    return f


def reduced_input_matrix(x: np.ndarray, params: QuadrotorParams,
                         r3: Optional[np.ndarray] = None) -> np.ndarray:
    """B(x) = [[0, 0], [R(eta) e3 / m, 0], [0, I3]] of the reduced model (section IV), shape (..., 9, 4).

    ``r3`` is R(eta) e3 where the caller has it already."""
    x = np.asarray(x, dtype=float)
    if x.ndim == 1:
        B = _INPUT_MATRIX_TEMPLATE.copy()
    else:
        B = np.zeros(x.shape[:-1] + (9, 4))
        B[..., 6:9, 1:4] = _EYE3
    B[..., 3:6, 0] = (thrust_direction(x[..., 6:9]) if r3 is None else r3) / params.mass
    return B


def reduced_dynamics(x: np.ndarray, u: np.ndarray, params: QuadrotorParams,
                     f_dist: Optional[np.ndarray] = None,
                     B: Optional[np.ndarray] = None) -> np.ndarray:
    """x_dot = f(x) + B(x) u + [0, f_dist/m, 0] (eq. system_input_affine, reduced), batched.

    ``B`` is :func:`reduced_input_matrix` at ``x`` where the caller has it already."""
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    if B is None:
        B = reduced_input_matrix(x, params)
    xdot = reduced_drift(x, params) + np.einsum("...ij,...j->...i", B, u)
    if f_dist is not None:
        xdot[..., 3:6] += np.asarray(f_dist, dtype=float) / params.mass
    return xdot


def reduced_dynamics_jacobian(x: np.ndarray, u: np.ndarray, params: QuadrotorParams,
                              f_dist_jacobian: Optional[np.ndarray] = None
                              ) -> Tuple[np.ndarray, np.ndarray]:
    """Jacobians of :func:`reduced_dynamics`: d/dx (..., 9, 9) and d/du (..., 9, 4).

    ``f_dist_jacobian`` (..., 3, 9) is the Jacobian of a state-dependent
    disturbance force, added to the velocity rows.
    """
    _, A, B = reduced_dynamics_with_jacobians(x, u, params, None, f_dist_jacobian)
    return A, B


def reduced_dynamics_with_jacobians(x: np.ndarray, u: np.ndarray, params: QuadrotorParams,
                                    f_dist: Optional[np.ndarray] = None,
                                    f_dist_jacobian: Optional[np.ndarray] = None,
                                    thrust_direction: Optional[tuple] = None):
    """(:func:`reduced_dynamics`, and its Jacobians d/dx and d/du) in one pass, batched.

    The Jacobian d/dx is [[0, I, 0], [d f_dist/dp / m, d f_dist/dv / m, (f_u/m) J(eta)
    + d f_dist/d eta / m], [0, 0, 0]]; d/du is B(x). ``thrust_direction`` is
    :func:`thrust_direction_and_jacobian` of ``x`` where the caller has it already.
    """
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    r3, J = (thrust_direction_and_jacobian(x[..., 6:9]) if thrust_direction is None
             else thrust_direction)
    B = reduced_input_matrix(x, params, r3)
    xdot = reduced_dynamics(x, u, params, f_dist, B)
    A = np.zeros(x.shape[:-1] + (9, 9))
    A[..., 0:3, 3:6] = _EYE3
    A[..., 3:6, 6:9] = J * (u[..., 0] / params.mass)[..., None, None]
    if f_dist_jacobian is not None:
        A[..., 3:6, :] += np.asarray(f_dist_jacobian) / params.mass
    return xdot, A, B


def _reduced_rhs(x, u, params, disturbance):
    kinematics = thrust_direction_and_jacobian(x[..., 6:9])
    if disturbance is None:
        return reduced_dynamics_with_jacobians(x, u, params, thrust_direction=kinematics)
    if getattr(disturbance, "accepts_thrust_direction", False):
        force, dforce = disturbance(x, thrust_direction=kinematics)
    else:
        force, dforce = disturbance(x)
    return reduced_dynamics_with_jacobians(x, u, params, force, dforce, kinematics)


def rk4_step(x: np.ndarray, u: np.ndarray, dt: float, params: QuadrotorParams,
             disturbance: Optional[DisturbanceModel] = None
             ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One RK4 step of the reduced model with the input held, for a batch of (x, u).

    Args:
        x: reduced states, shape (K, 9).
        u: inputs, shape (K, 4).
        dt: step [s].
        disturbance: optional state-dependent force model (see
            :data:`DisturbanceModel`), held inside the step.

    Returns:
        (x_next (K, 9), dx_next/dx (K, 9, 9), dx_next/du (K, 9, 4)): the
        discretized dynamics f_k of eq. (ch6_p_1) and its exact Jacobians.
    """
    x = np.atleast_2d(np.asarray(x, dtype=float))
    u = np.atleast_2d(np.asarray(u, dtype=float))
    K = x.shape[0]
    eye = np.broadcast_to(_EYE9, (K, 9, 9))
    k1, A1, B1 = _reduced_rhs(x, u, params, disturbance)
    k1x, k1u = A1, B1
    x2 = x + 0.5 * dt * k1
    k2, A2, B2 = _reduced_rhs(x2, u, params, disturbance)
    k2x = A2 @ (eye + 0.5 * dt * k1x)
    k2u = A2 @ (0.5 * dt * k1u) + B2
    x3 = x + 0.5 * dt * k2
    k3, A3, B3 = _reduced_rhs(x3, u, params, disturbance)
    k3x = A3 @ (eye + 0.5 * dt * k2x)
    k3u = A3 @ (0.5 * dt * k2u) + B3
    x4 = x + dt * k3
    k4, A4, B4 = _reduced_rhs(x4, u, params, disturbance)
    k4x = A4 @ (eye + dt * k3x)
    k4u = A4 @ (dt * k3u) + B4
    x_next = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    Ax = eye + dt / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x)
    Bu = dt / 6.0 * (k1u + 2 * k2u + 2 * k3u + k4u)
    return x_next, Ax, Bu


def sdc_matrix(x: np.ndarray, x_d: np.ndarray, thrust: float, params: QuadrotorParams) -> np.ndarray:
    """The state-dependent coefficient A(x, x_d, u_d) of section IV (eq. sdc_inexact).

    f(x) + B(x) u_d - f(x_d) - B(x_d) u_d = A (x - x_d) + eps_A with
    A = [[0, I, 0], [0, 0, (f_u/m)(J(eta_d) + 1/2 eta_tilde^T H(eta_d))], [0, 0, 0]],
    where ``thrust`` is u_d's f_u, (eta_tilde^T H)_ij = sum_k eta_tilde_k H_ijk, and
    eps_A = [0, (f_u/m) o(|eta_tilde|^2), 0].
    """
    eta_d = np.asarray(x_d, dtype=float)[6:9]
    eta_t = np.asarray(x, dtype=float)[6:9] - eta_d
    A = np.zeros((9, 9))
    A[0:3, 3:6] = np.eye(3)
    second = 0.5 * np.einsum("ijk,k->ij", thrust_direction_hessian(eta_d), eta_t)
    A[3:6, 6:9] = thrust / params.mass * (thrust_direction_jacobian(eta_d) + second)
    return A


def input_matrix_pseudoinverse(B: np.ndarray) -> np.ndarray:
    """B^dagger = (B^T B)^-1 B^T, the Moore-Penrose inverse of a full-column-rank B (Theorem 1)."""
    return np.linalg.solve(B.T @ B, B.T)


def reduced_input_projection(x: np.ndarray) -> np.ndarray:
    """B(x) B(x)^dagger of the reduced model in closed form: diag(0, r3 r3^T, I3) (9 x 9),
    the projection onto the directions the inputs act in (tested against the generic form)."""
    r3 = thrust_direction(np.asarray(x, dtype=float)[6:9])
    Pi = _PROJECTION_TEMPLATE.copy()
    Pi[3:6, 3:6] = np.outer(r3, r3)
    return Pi


def reduced_input_pseudoinverse(x: np.ndarray, params: QuadrotorParams) -> np.ndarray:
    """B(x)^dagger of the reduced model in closed form (4 x 9).

    B = [[0, 0], [r3/m, 0], [0, I3]] has orthogonal column blocks and |r3| = 1, so
    B^T B = diag(1/m^2, I3) and B^dagger = [[0, m r3^T, 0], [0, 0, I3]]; equal to
    :func:`input_matrix_pseudoinverse` of :func:`reduced_input_matrix` (tested), at a
    fraction of the cost in the 100 Hz loop.
    """
    Bd = _PSEUDOINVERSE_TEMPLATE.copy()
    Bd[0, 3:6] = params.mass * thrust_direction(np.asarray(x, dtype=float)[6:9])
    return Bd


def hover_input(params: QuadrotorParams) -> np.ndarray:
    """Reduced input that holds the vehicle level at rest: [m g, 0, 0, 0]."""
    return np.array([params.hover_thrust, 0.0, 0.0, 0.0])
