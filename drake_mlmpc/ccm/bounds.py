"""Theorem 1's LMI, Corollary 1's bound D_bar, the uncertainty set S_P and Corollary 2's tube e_bar.

Conventions. phi is the learned basis as a force model (3 x h, [N]); in the
reduced state it enters v_dot as phi / m, so the state-space phi of Theorem 1
is phi_x = [0; phi / m; 0] (9 x h). P is the estimator's covariance of a_hat
(its Kalman form): the confidence set of a is the ellipsoid
(a - a_hat)^T P^-1 (a - a_hat) <= chi2_k(1 - delta), so |a - a_hat| <=
sqrt(chi2_k(1 - delta) lambda_max(P)). (The paper writes the radius with
1/lambda_min(P), i.e. with P read as an information matrix; with P the
covariance the two agree, and the tube grows with P as it should.)
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np
from scipy.stats import chi2

from ..model.dynamics import input_matrix_pseudoinverse
from ..core.moved import module_getattr as _module_getattr


def state_space_basis(phi: np.ndarray, mass: float) -> np.ndarray:
    """phi_x = [0; phi / m; 0] (9 x h) from the force basis phi (3 x h)."""
    out = np.zeros((9, phi.shape[1]))
    out[3:6] = phi / mass
    return out


def theorem1_matrices(M: np.ndarray, P: np.ndarray, Q: np.ndarray, R: np.ndarray,
                      phi: np.ndarray, mass: float, alpha: float):
    """The two sides of eq. (LMI): N = [[2 alpha M, 2 M phi_x], [0, P^-1 Q P^-1 + phi^T R^-1 phi]]
    and the block metric cal_M = diag(M, P^-1); the LMI reads -N <= -2 alpha_bar cal_M."""
    h = P.shape[0]
    P_inv = np.linalg.inv(P)
    phi_x = state_space_basis(phi, mass)
    N = np.zeros((9 + h, 9 + h))
    N[:9, :9] = 2 * alpha * M
    N[:9, 9:] = 2 * M @ phi_x
    N[9:, 9:] = P_inv @ Q @ P_inv + phi.T @ np.linalg.solve(R, phi)
    cal_M = np.zeros_like(N)
    cal_M[:9, :9] = M
    cal_M[9:, 9:] = P_inv
    return N, cal_M


def theorem1_rate(M: np.ndarray, P: np.ndarray, Q: np.ndarray, R: np.ndarray, phi: np.ndarray,
                  mass: float, alpha: float) -> float:
    """The largest alpha_bar for which eq. (LMI) holds: half the smallest generalized
    eigenvalue of sym(N) against cal_M (the quadratic form only sees sym(N)).
    Negative when no alpha_bar > 0 exists."""
    N, cal_M = theorem1_matrices(M, P, Q, R, phi, mass, alpha)
    S = 0.5 * (N + N.T)
    L = np.linalg.cholesky(0.5 * (cal_M + cal_M.T))
    Linv = np.linalg.inv(L)
    return 0.5 * float(np.linalg.eigvalsh(Linv @ S @ Linv.T)[0])


def theorem1_lmi_holds(M, P, Q, R, phi, mass, alpha, alpha_bar) -> bool:
    """Eq. (LMI): -N <= -2 alpha_bar diag(M, P^-1), for the given alpha_bar > 0."""
    return alpha_bar > 0 and theorem1_rate(M, P, Q, R, phi, mass, alpha) >= alpha_bar - 1e-12


def block_metric_constants(M: np.ndarray, P: np.ndarray):
    """(lambda_cal_M = sqrt(lambda_max / lambda_min) of diag(M, P^-1), lambda_min(cal_M))."""
    eig = np.concatenate([np.linalg.eigvalsh(M), 1.0 / np.linalg.eigvalsh(P)])
    return math.sqrt(eig.max() / eig.min()), float(eig.min())


def chi2_radius(P: np.ndarray, delta: float) -> float:
    """Radius of S_P in the Euclidean norm: sqrt(chi2_k(1 - delta) lambda_max(P)), k = dim a."""
    if not 0 < delta < 1:
        raise ValueError(f"delta must lie in (0, 1), got {delta!r}")
    return math.sqrt(chi2.ppf(1 - delta, P.shape[0]) * float(np.linalg.eigvalsh(P)[-1]))


def in_uncertainty_set(a: np.ndarray, a_hat: np.ndarray, P: np.ndarray, delta: float) -> bool:
    """a in S_P(a_hat, P, delta) = {a : (a - a_hat)^T P^-1 (a - a_hat) <= chi2_k(1 - delta)}."""
    d = np.asarray(a, dtype=float) - np.asarray(a_hat, dtype=float)
    return float(d @ np.linalg.solve(P, d)) <= chi2.ppf(1 - delta, len(d))


def parameter_bound(a_hat: np.ndarray, P: np.ndarray, delta: float) -> float:
    """sup |a| <= |a_hat| + sqrt(chi2_k(1 - delta) lambda_max(P)) (Corollary 1)."""
    return float(np.linalg.norm(a_hat)) + chi2_radius(P, delta)


def corollary1_bound(M: np.ndarray, P: np.ndarray, R: np.ndarray, sigma: float, d_bar: float,
                     eps_bar: float, phi_bar: float, a_sup: float, b_bar: float = 1.0,
                     mass: float = 1.0, varphi_bar: Optional[float] = None) -> float:
    """D_bar of Corollary 1: a bound of eq. (D) for slowly varying a (a_dot ~ 0),

    D <= lambda_max(M) (d_bar + b_bar varphi_bar a_sup / m) + phi_bar eps_bar lambda_max(R^-1)
         + sigma lambda_max(P^-1) a_sup,

    term by term from eq. (D): |M (I - B B^dagger) varphi_x a| <= lambda_max(M) b_bar
    varphi_bar / m |a| with varphi = phi(x) - phi(x_d) (the error dynamics' term, bounded by
    varphi_bar = sup |varphi|, or by 2 phi_bar when not given) and b_bar =
    lambda_max(I - B B^dagger) (= 1, a projection); |M d| <= lambda_max(M) d_bar;
    |phi^T R^-1 eps| <= phi_bar lambda_max(R^-1) eps_bar; |sigma P^-1 a| <= sigma
    lambda_max(P^-1) |a|. (The paper prints the same terms with its metric normalisation
    folded into omega_chi.)

    Args: d_bar: bound of the unmodelled remainder d' [state units / s]; eps_bar: bound of
    the residual noise |y - f_d| [N]; phi_bar: sup |phi| over the flight envelope;
    a_sup: sup |a| (see :func:`parameter_bound`); varphi_bar: sup |phi(x) - phi(x_d)|.
    """
    varphi_bar = 2.0 * phi_bar if varphi_bar is None else varphi_bar
    lam_M = float(np.linalg.eigvalsh(M)[-1])
    lam_Rinv = 1.0 / float(np.linalg.eigvalsh(R)[0])
    lam_Pinv = 1.0 / float(np.linalg.eigvalsh(P)[0])
    return (lam_M * (d_bar + b_bar * varphi_bar * a_sup / mass) + phi_bar * eps_bar * lam_Rinv
            + sigma * lam_Pinv * a_sup)


def corollary2_error_bound(t, e0: float, M: np.ndarray, P: np.ndarray, P_meta: np.ndarray,
                           alpha_bar: float, D_bar: float, delta: float):
    """e_bar(t, a_hat, P, delta) of Corollary 2:

    e_bar = exp(-alpha_bar t) (lambda_cal_M |e(0)| + lambda_cal_M
            sqrt(chi2_k(1 - delta) lambda_max(P_meta)))
            + (1 - exp(-alpha_bar t)) D_bar / (alpha_bar lambda_min(cal_M)),

    cal_M = diag(M, P^-1); the initial parameter error is bounded by the training
    covariance P_meta = P_{D_meta}. ``t`` may be an array.
    """
    if not alpha_bar > 0:
        raise ValueError(f"alpha_bar must be positive, got {alpha_bar!r}")
    lam, lam_min = block_metric_constants(M, P)
    decay = np.exp(-alpha_bar * np.asarray(t, dtype=float))
    return decay * lam * (e0 + chi2_radius(P_meta, delta)) + (1 - decay) * D_bar / (
        alpha_bar * lam_min)


def projection_bound(B: np.ndarray) -> float:
    """b_bar = lambda_max(I - B B^dagger) for one B (1 for any B with fewer columns than rows)."""
    Pr = np.eye(B.shape[0]) - B @ input_matrix_pseudoinverse(B)
    return float(np.linalg.eigvalsh(0.5 * (Pr + Pr.T))[-1])


# Names this module held before 0.10 (or 0.5) import from their new places, with a warning.
__getattr__ = _module_getattr(__name__)
