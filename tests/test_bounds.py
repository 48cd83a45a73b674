"""Theorem 1's rate, Corollary 1's D_bar and Corollary 2's e_bar against hand values, and
e_bar against a Monte-Carlo of a system where every constant is known."""

import math

import numpy as np
import pytest
from scipy.stats import chi2

from drake_mlmpc.ccm.bounds import corollary1_bound, corollary2_error_bound, theorem1_rate


def _hand_rate(alpha, p, q, r, phi, mass):
    """Theorem 1 with M = I_9, h = 1, P = p, Q = q, R = r I_3, worked by hand.

    In the block metric diag(I, 1/p), sym(N) has eigenvalue 2 alpha on the 8 directions
    orthogonal to phi_x = [0; phi/m; 0], and on span(phi_x) x a the 2 x 2 block
    [[2 alpha, sqrt(p) |phi_x|], [sqrt(p) |phi_x|, q/p + p |phi|^2 / r]]; alpha_bar is half
    the smallest eigenvalue."""
    c = q / p + p * float(phi @ phi) / r
    b = math.sqrt(p) * float(np.linalg.norm(phi)) / mass
    small = 0.5 * ((2 * alpha + c) - math.sqrt((2 * alpha - c) ** 2 + 4 * b * b))
    return 0.5 * min(2 * alpha, small)


@pytest.mark.parametrize("alpha,p,q,r,phi,mass", [
    (2.0, 0.5, 0.3, 0.2, np.array([1.0, -0.5, 0.2]), 1.0),
    (0.7, 4.0, 0.01, 1.0, np.array([0.0, 0.3, 0.0]), 1.3),
    (5.0, 0.1, 2.0, 0.05, np.array([2.0, 0.0, 1.0]), 0.8),
])
def test_theorem1_rate_matches_the_hand_computation(alpha, p, q, r, phi, mass):
    got = theorem1_rate(np.eye(9), np.array([[p]]), np.array([[q]]), r * np.eye(3),
                        phi[:, None], mass, alpha)
    assert got == pytest.approx(_hand_rate(alpha, p, q, r, phi, mass), rel=1e-10)


def test_theorem1_rate_drops_to_sigma_like_values_for_unexcited_parameters():
    # With h = 2 and the second column of phi zero, a_2 is never excited: its block
    # of sym(N) is q/p^2 * p = q/p alone, so alpha_bar <= q / (2 p). This is why, with
    # rank-3 phi and h = 8, five directions hold Theorem 1's rate near zero (README).
    phi = np.array([[1.0, 0.0], [0.0, 0.0], [0.5, 0.0]])
    p, q = 2.0, 0.02
    got = theorem1_rate(np.eye(9), p * np.eye(2), q * np.eye(2), np.eye(3), phi, 1.0, 3.0)
    assert got == pytest.approx(0.5 * q / p, rel=1e-9)


def test_corollary1_bound_is_the_sum_of_its_terms():
    # D <= lambda_max(M)(d + b varphi a / m) + phi eps lambda_max(R^-1) + sigma lambda_max(P^-1) a
    M = np.diag([2.0] + [1.0] * 8)
    R = np.diag([0.5, 1.0, 2.0])
    P = np.diag([4.0, 8.0])
    got = corollary1_bound(M, P, R, sigma=0.01, d_bar=0.1, eps_bar=0.2, phi_bar=1.5, a_sup=3.0,
                           b_bar=1.0, mass=1.2, varphi_bar=0.4)
    hand = 2.0 * (0.1 + 0.4 * 3.0 / 1.2) + 1.5 * 0.2 * 2.0 + 0.01 * 0.25 * 3.0
    assert got == pytest.approx(hand, rel=1e-12)
    assert hand == pytest.approx(2.8075)


def test_corollary2_bound_matches_the_hand_value():
    # lambda_cal_M = sqrt(max/min eig of diag(M, P^-1)) = sqrt(4 / 0.5), lambda_min = 0.5.
    M = np.diag([4.0, 1.0, 1.0])
    P = np.diag([2.0])
    P_meta = np.diag([0.25])
    delta, alpha, D, e0 = 0.05, 1.5, 0.6, 0.3
    lam, lam_min = math.sqrt(4.0 / 0.5), 0.5
    radius = math.sqrt(chi2.ppf(1 - delta, 1) * 0.25)
    for t in (0.0, 0.4, 3.0):
        hand = (math.exp(-alpha * t) * lam * (e0 + radius)
                + (1 - math.exp(-alpha * t)) * D / (alpha * lam_min))
        assert float(corollary2_error_bound(t, e0, M, P, P_meta, alpha, D, delta)) == \
            pytest.approx(hand, rel=1e-12)


def _simulate(alpha, D, e0, disturbance, T=4.0, dt=1e-3):
    """e_dot = -alpha e + w(t, e) with |w| <= D in R^2 (forward Euler, fine step)."""
    e = np.array([e0, 0.0])
    out = [np.linalg.norm(e)]
    for k in range(int(T / dt)):
        e = e + dt * (-alpha * e + disturbance(k * dt, e))
        out.append(np.linalg.norm(e))
    return np.arange(len(out)) * dt, np.array(out)


def test_corollary2_bounds_a_contracting_system_and_is_tight_in_the_worst_case():
    """A system contracting at alpha in the identity metric (M = I, so lambda_cal_M = 1),
    driven by a disturbance of norm <= D, with the parameter set a point (P_meta ~ 0):
    Corollary 2's e_bar is e0 exp(-alpha t) + (1 - exp(-alpha t)) D / alpha. Random
    disturbances stay inside; the worst one (w = D e/|e|) reaches it, so the bound is
    tight here (within 1 %), not merely valid."""
    alpha, D, e0 = 2.0, 0.5, 0.1
    M, P, P_meta = np.eye(2), np.eye(1), 1e-14 * np.eye(1)
    rng = np.random.default_rng(0)
    worst_ratio = 0.0
    for trial in range(20):
        phase = rng.uniform(0, 2 * np.pi, 2)
        freq = rng.uniform(0.2, 5.0, 2)

        def w(t, e, phase=phase, freq=freq):
            v = np.sin(freq * t + phase)
            return D * v / max(np.linalg.norm(v), 1.0)
        t, err = _simulate(alpha, D, e0, w)
        bound = corollary2_error_bound(t, e0, M, P, P_meta, alpha, D, 0.05)
        assert np.all(err <= bound + 1e-9)
        worst_ratio = max(worst_ratio, float(np.max(err / bound)))
    t, err = _simulate(alpha, D, e0, lambda t, e: D * e / max(np.linalg.norm(e), 1e-12))
    bound = corollary2_error_bound(t, e0, M, P, P_meta, alpha, D, 0.05)
    assert np.all(err <= bound * (1 + 1e-3))
    assert err[-1] >= 0.99 * bound[-1]  # the worst case attains it
    assert worst_ratio < 1.0
