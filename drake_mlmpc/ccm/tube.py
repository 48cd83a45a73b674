"""The error tube e_bar(t) of Corollary 2 evaluated along a flight, and its containment check."""

from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np

from ..dynamics import reduced_input_matrix, reduced_state
from ..params import QuadrotorParams
from .bounds import (corollary1_bound, corollary2_error_bound, force_std, parameter_bound,
                     projection_bound, theorem1_rate)


@dataclass(frozen=True)
class TubeCheck:
    """Fields: times [s] after convergence; error |x - x_d| and tube e_bar there;
    fraction of samples with error <= e_bar; alpha_bar used; D_bar used."""

    times: np.ndarray
    error: np.ndarray
    tube: np.ndarray
    fraction: float
    alpha_bar: float
    D_bar: float


def tube_along_flight(result, metric, basis, scenario, delta: float, t_converged: float,
                      d_bar: float, eps_bar: float) -> TubeCheck:
    """Corollary 2's e_bar from ``t_converged`` on, for a run of configuration 2 (which logs
    desired_state and the estimator's covariance), and how often |x - x_d| stays inside.

    The constants are taken conservatively over the evaluated window: alpha_bar is the
    smallest rate of eq. (LMI) along it, D_bar the largest Corollary 1 bound, with
    phi_bar = sup |phi|, varphi_bar = sup |phi(x) - phi(x_d)| along the window and a_sup
    from the chi-square set of the final (a_hat, P).
    ``d_bar`` bounds the unmodelled remainder d' and ``eps_bar`` the residual noise.
    """
    params: QuadrotorParams = scenario.quadrotor
    est = scenario.estimator
    h = basis.h
    t = result.times
    keep = t >= t_converged
    x = reduced_state(result.states[keep])
    x_d = result.signals["desired_state"][keep]
    a_hat = result.signals["adaptation"][keep]
    P_all = result.signals["covariance"][keep].reshape(-1, h, h)
    surface = np.zeros(6)
    phi = basis.evaluate(x, surface)
    phi_bar = float(max(np.linalg.norm(p, 2) for p in phi))
    varphi_bar = float(max(np.linalg.norm(p, 2) for p in phi - basis.evaluate(x_d, surface)))
    Q = est.process_noise * np.eye(h)
    R_est = est.measurement_noise * np.eye(3)
    stride = max(1, len(x) // 200)
    rates, bounds = [], []
    a_sup = parameter_bound(a_hat[-1], P_all[-1], delta)
    b_bar = projection_bound(reduced_input_matrix(x[0], params))
    for k in range(0, len(x), stride):
        M = metric.metric(x[k], x_d[k], None, params)
        rates.append(theorem1_rate(M, P_all[k], Q, R_est, phi[k], params.mass, metric.rate))
        bounds.append(corollary1_bound(M, P_all[k], R_est, est.sigma, d_bar, eps_bar, phi_bar,
                                       a_sup, b_bar, params.mass, varphi_bar))
    alpha_bar = float(min(rates))
    D_bar = float(max(bounds))
    M0 = metric.metric(x[0], x_d[0], None, params)
    err = np.linalg.norm(x - x_d, axis=1)
    tube = corollary2_error_bound(t[keep] - t[keep][0], float(err[0]), M0, P_all[0],
                                  basis.p_init, alpha_bar, D_bar, delta)
    return TubeCheck(t[keep], err, tube, float(np.mean(err <= tube)), alpha_bar, D_bar)


def planning_tube(metric, basis, delta: float = 0.05, d_bar: float = 0.1, e0: float = 0.05,
                  mass: float = 1.0):
    """The position tube the ML-MPC inflates obstacles with:

    e_bar_p(t_k, a_hat, P, delta) = c_p (e0 exp(-alpha t) + (1 - exp(-alpha t)) w_bar / alpha),

    the structure of Corollary 2 for the contraction part, bounded in the position
    components only: a Riemannian ball e^T M e <= r^2 reaches at most
    r sqrt(lambda_max((M^-1)_pp)) in position, and |e|_M <= sqrt(lambda_max(M)) |e|, so
    c_p = sqrt(lambda_max((M^-1)_pp) lambda_max(M)) (1.8 for the shipped metric at hover,
    against sqrt(omega_chi) = 5.0 for the whole state). The disturbance bound is taken in
    force space, w_bar = (sqrt(chi2_3(1 - delta) lambda_max(phi P phi^T)) + d_bar) / m with
    phi at hover: lambda_max(phi P phi^T) is the covariance of the estimated force, so
    unexcited directions of a do not inflate the tube. M is evaluated at hover (exact for a
    constant metric). Corollary 2's literal bound is valid but 10^2-10^3 m here (README),
    which would forbid any obstacle. Returns a callable (offsets (N,) [s], a_hat, P) -> (N,).
    """
    from scipy.stats import chi2
    if not 0 < delta < 1:
        raise ValueError(f"delta must lie in (0, 1), got {delta!r}")
    for name, value in (("d_bar", d_bar), ("e0", e0)):
        if not (math.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be finite and non-negative, got {value!r}")
    if not mass > 0:
        raise ValueError(f"mass must be positive, got {mass!r}")
    x_hover = np.zeros(9)
    x_hover[2] = 1.0
    phi = basis.evaluate(x_hover, np.zeros(6))[0]
    M = metric.metric(x_hover, x_hover)
    c_p = math.sqrt(float(np.linalg.eigvalsh(np.linalg.inv(M)[0:3, 0:3])[-1])
                    * float(np.linalg.eigvalsh(M)[-1]))
    alpha = metric.rate
    q = chi2.ppf(1 - delta, 3)

    def tube(offsets, a_hat, P):
        w_bar = (math.sqrt(q) * force_std(phi, P) + d_bar) / mass
        decay = np.exp(-alpha * np.asarray(offsets))
        return c_p * (e0 * decay + (1 - decay) * w_bar / alpha)

    tube.position_factor = c_p
    tube.phi_hover = phi
    return tube
