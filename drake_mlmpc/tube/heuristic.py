"""The position tube the ML-MPC inflates obstacles with: Corollary 2's structure, bounded in
position (the heuristic tube; the calibrated one is :mod:`drake_mlmpc.tube.calibrated`'s)."""

from __future__ import annotations

import math

import numpy as np

from .scores import force_std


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
