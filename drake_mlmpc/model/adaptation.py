"""The online adaptation law of Theorem 1 and the measured residual it learns from.

Continuous law (eqs. adapt_law, dotP):
    a_hat_dot = -sigma a_hat + P phi^T R^-1 (y - phi a_hat) + P (B B^dagger phi_tilde)^T M e
    P_dot     = -2 sigma P + Q - P phi^T R^-1 phi P

Discrete two-step form run at the estimator's rate dt (the paper's 100 Hz, after
Neural-Fly's supplement S4); optionally on s = [a; a_dot] with a first-order model of
a_dot (:func:`kalman_predict_with_rate`), y = [phi 0] s:
    predict:  a^- = (1 - sigma dt) a,   P^- = (1 - sigma dt)^2 P + Q dt
    update:   K = P^- phi^T (phi P^- phi^T + R_d)^-1,  R_d = R / dt,
              a = a^- + K (y - phi a^-) + dt P^- (B B^dagger phi_tilde)^T M e,
              P = (I - K phi) P^- (I - K phi)^T + K R_d K^T   (Joseph form).

R_d = R / dt because R is the spectral density of the continuous measurement
noise: averaging white noise of density R over dt gives covariance R / dt.
With it, K = dt P phi^T R^-1 + O(dt^2) and the discrete recursion is a
first-order integrator of the continuous law: it converges to it as dt -> 0
(tests/test_adaptation.py).
"""

from __future__ import annotations

from typing import Optional, Tuple

import numpy as np

from .dynamics import E3, reduced_input_projection
from .params import QuadrotorParams


def measured_residual(velocity_change: np.ndarray, duration: float,
                      mean_thrust_vector: np.ndarray, params: QuadrotorParams) -> np.ndarray:
    """y = m dv/dt - (R(eta) e3 f_u - m g e3): the residual of eq. (D_i_dataset) [N].

    ``velocity_change`` over ``duration`` [s] is the measured (finite-differenced)
    acceleration; ``mean_thrust_vector`` is R(eta) e3 f_u averaged over the same
    interval. Works on batches (..., 3).
    """
    accel = np.asarray(velocity_change, dtype=float) / duration
    return params.mass * accel - (np.asarray(mean_thrust_vector, dtype=float)
                                  - params.mass * params.gravity * E3)


def adaptation_rate(a_hat: np.ndarray, P: np.ndarray, phi: np.ndarray, y: np.ndarray,
                    sigma: float, R: np.ndarray, tracking: Optional[np.ndarray] = None) -> np.ndarray:
    """Right-hand side of eq. (adapt_law): -sigma a + P phi^T R^-1 (y - phi a) [+ tracking term]."""
    rate = -sigma * a_hat + P @ phi.T @ np.linalg.solve(R, y - phi @ a_hat)
    if tracking is not None:
        rate = rate + tracking
    return rate


def covariance_rate(P: np.ndarray, phi: np.ndarray, sigma: float, Q: np.ndarray,
                    R: np.ndarray) -> np.ndarray:
    """Right-hand side of eq. (dotP): -2 sigma P + Q - P phi^T R^-1 phi P."""
    return -2.0 * sigma * P + Q - P @ phi.T @ np.linalg.solve(R, phi @ P)


def tracking_term(P: np.ndarray, phi_x: np.ndarray, phi_xd: np.ndarray, x: np.ndarray,
                  x_d: np.ndarray, M: np.ndarray, params: QuadrotorParams) -> np.ndarray:
    """P (B B^dagger phi_tilde)^T M e of eq. (adapt_law), on the reduced state.

    phi maps a to a force [N]; in the reduced state it enters v_dot as phi / m,
    so phi_tilde = [0; (phi(x) - phi(x_d)) / m; 0] (9 x h). B = B(x) of section IV.
    """
    # phi_tilde has only velocity rows, so B B^dagger phi_tilde needs only the projection's
    # velocity block (r3 r3^T, see dynamics.reduced_input_projection).
    Pi_v = reduced_input_projection(x)[3:6, 3:6]
    e = np.asarray(x, dtype=float) - np.asarray(x_d, dtype=float)
    Me = M @ e
    return P @ ((Pi_v @ ((phi_x - phi_xd) / params.mass)).T @ Me[3:6])


def kalman_predict(a_hat: np.ndarray, P: np.ndarray, sigma: float, Q: np.ndarray,
                   dt: float) -> Tuple[np.ndarray, np.ndarray]:
    """Prediction step of the discrete law: a^- = (1 - sigma dt) a, P^- = (1 - sigma dt)^2 P + Q dt."""
    decay = 1.0 - sigma * dt
    return decay * a_hat, decay * decay * P + Q * dt


def kalman_predict_with_rate(s: np.ndarray, P: np.ndarray, sigma: float, tau: float,
                             Q: np.ndarray, Q_rate: np.ndarray, dt: float
                             ) -> Tuple[np.ndarray, np.ndarray]:
    """Prediction step for s = [a; a_dot] (2h) with a first-order model of a_dot:
    a^- = (1 - sigma dt) a + dt a_dot, a_dot^- = (1 - dt / tau) a_dot, and
    P^- = F P F^T + diag(Q, Q_rate) dt with F that transition."""
    h = len(s) // 2
    F = np.zeros((2 * h, 2 * h))
    F[:h, :h] = (1.0 - sigma * dt) * np.eye(h)
    F[:h, h:] = dt * np.eye(h)
    F[h:, h:] = (1.0 - dt / tau) * np.eye(h)
    W = np.zeros((2 * h, 2 * h))
    W[:h, :h], W[h:, h:] = Q * dt, Q_rate * dt
    return F @ s, F @ P @ F.T + W


def predicted_coefficients(a_hat: np.ndarray, a_dot: np.ndarray, tau: float,
                           offsets: np.ndarray) -> np.ndarray:
    """E[a(t + s)] = a + a_dot tau (1 - exp(-s / tau)) under the first-order model of
    a_dot, at the time ``offsets`` s (K,) ahead: (K, h)."""
    grow = tau * (1.0 - np.exp(-np.asarray(offsets, dtype=float) / tau))
    return np.asarray(a_hat)[None, :] + grow[:, None] * np.asarray(a_dot)[None, :]


def kalman_update(a_pred: np.ndarray, P_pred: np.ndarray, phi: np.ndarray, y: np.ndarray,
                  R: np.ndarray, dt: float, tracking: Optional[np.ndarray] = None
                  ) -> Tuple[np.ndarray, np.ndarray]:
    """Measurement step with R_d = R / dt and the Joseph-form covariance; ``tracking`` is the
    already-computed P^- (B B^dagger phi_tilde)^T M e, added times dt."""
    R_d = R / dt
    phi_P = phi @ P_pred
    S = phi_P @ phi.T + R_d
    K = np.linalg.solve(S, phi_P).T
    a = a_pred + K @ (y - phi @ a_pred)
    if tracking is not None:
        a = a + dt * tracking
    I_KH = np.eye(len(a_pred)) - K @ phi
    P = I_KH @ P_pred @ I_KH.T + K @ R_d @ K.T
    return a, 0.5 * (P + P.T)
