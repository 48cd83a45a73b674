"""Contraction metric: the SDC model it is built on, Problem 1's synthesis, the shipped
metric, bad input, and the bounds of Theorem 1 and Corollaries 1-2.

The synthesis runs on a 2^6 = 64-point grid (a few seconds); the default 729-point
grid is only exercised through the shipped metric, which the CLI produced with it.
"""

import math
import os

import numpy as np
import pytest
from scipy.stats import chi2

from drake_mlmpc.ccm.bounds import (block_metric_constants, chi2_radius, corollary1_bound,
                                    corollary2_error_bound, in_uncertainty_set, parameter_bound,
                                    projection_bound, theorem1_lmi_holds, theorem1_matrices,
                                    theorem1_rate)
from drake_mlmpc.ccm.metric import (SHIPPED_METRIC, ContractionMetric, MetricFileError,
                                    yaw_rotation_9)
from drake_mlmpc.ccm.synthesis import (SynthesisConfig, SynthesisError, contraction_residual,
                                       grid_residuals, synthesize, verify)
from drake_mlmpc.model.dynamics import (input_matrix_pseudoinverse, reduced_dynamics,
                                        reduced_input_matrix, reduced_input_projection,
                                        reduced_input_pseudoinverse, sdc_matrix,
                                        thrust_direction_hessian, thrust_direction_jacobian)
from drake_mlmpc.model.params import QuadrotorParams

PARAMS = QuadrotorParams()
SMALL_GRID = dict(roll_d=(-0.2, 0.2), pitch_d=(-0.2, 0.2), attitude_error=(-0.1, 0.1),
                  thrust_scale=(0.8, 1.2), alphas=(0.5, 1.0), verify_points=300)



def _random_pair(rng, attitude_error=0.1, yaw=None, tilt=0.3):
    """(x, x_d) of the reduced model inside the metric's domain."""
    x_d = np.zeros(9)
    x_d[0:6] = rng.normal(size=6)
    x_d[6:8] = rng.uniform(-tilt, tilt, 2)
    x_d[8] = rng.uniform(-math.pi, math.pi) if yaw is None else yaw
    x = x_d.copy()
    x[0:6] += 0.1 * rng.normal(size=6)
    x[6:9] += rng.uniform(-attitude_error, attitude_error, 3)
    return x, x_d


# -- the SDC model -------------------------------------------------------------------------

def test_thrust_direction_hessian_matches_finite_differences_of_the_jacobian():
    rng = np.random.default_rng(0)
    h = 1e-6
    for _ in range(5):
        eta = rng.uniform([-1.0, -1.0, -math.pi], [1.0, 1.0, math.pi])
        H = thrust_direction_hessian(eta)
        fd = np.zeros((3, 3, 3))
        for k in range(3):
            step = np.zeros(3)
            step[k] = h
            fd[:, :, k] = (thrust_direction_jacobian(eta + step)
                           - thrust_direction_jacobian(eta - step)) / (2 * h)
        np.testing.assert_allclose(H, fd, atol=1e-8)
        np.testing.assert_allclose(H, H.transpose(0, 2, 1), atol=1e-14)


def _sdc_remainder(x, x_d, u_d):
    A = sdc_matrix(x, x_d, u_d[0], PARAMS)
    exact = reduced_dynamics(x, u_d, PARAMS) - reduced_dynamics(x_d, u_d, PARAMS)
    return A @ (x - x_d) - exact


def test_sdc_remainder_is_third_order_in_the_attitude_error():
    rng = np.random.default_rng(1)
    for _ in range(10):
        x_d = np.zeros(9)
        x_d[0:6] = rng.normal(size=6)
        x_d[6:8] = rng.uniform(-0.4, 0.4, 2)
        x_d[8] = rng.uniform(-math.pi, math.pi)
        u_d = np.array([rng.uniform(0.7, 1.3) * PARAMS.hover_thrust, *rng.normal(size=3)])
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        dpv = 0.3 * rng.normal(size=6)
        errors = []
        for s in (0.2, 0.1, 0.05):
            x = x_d.copy()
            x[0:6] += dpv
            x[6:9] += s * direction
            r = _sdc_remainder(x, x_d, u_d)
            # Only the velocity rows carry a remainder (the (f_u/m) o(|eta_tilde|^2) term).
            assert np.all(r[0:3] == 0.0) and np.all(r[6:9] == 0.0)
            errors.append(np.linalg.norm(r))
        assert errors[0] > 0
        # Halving s divides a third-order remainder by ~8 (a second-order one by 4).
        assert errors[0] / errors[1] >= 6.0
        assert errors[1] / errors[2] >= 6.0
        # And it is small: |r| <= (f_u/m) |eta_tilde|^3 (third derivatives of r3 are <= 1 each).
        assert errors[0] <= u_d[0] / PARAMS.mass * 0.2 ** 3 * 3


def test_sdc_is_exact_without_attitude_error():
    rng = np.random.default_rng(2)
    for _ in range(10):
        x, x_d = _random_pair(rng)
        x[6:9] = x_d[6:9]
        x[0:6] = x_d[0:6] + rng.normal(size=6)
        u_d = np.array([rng.uniform(0.7, 1.3) * PARAMS.hover_thrust, *rng.normal(size=3)])
        np.testing.assert_array_equal(_sdc_remainder(x, x_d, u_d), np.zeros(9))


# -- B^dagger --------------------------------------------------------------------------------

def _assert_penrose(B, X):
    np.testing.assert_allclose(B @ X @ B, B, atol=1e-12)
    np.testing.assert_allclose(X @ B @ X, X, atol=1e-12)
    np.testing.assert_allclose((B @ X).T, B @ X, atol=1e-12)
    np.testing.assert_allclose((X @ B).T, X @ B, atol=1e-12)


def test_input_matrix_pseudoinverse_is_the_moore_penrose_inverse():
    rng = np.random.default_rng(3)
    for _ in range(5):
        B = rng.normal(size=(9, 4))
        X = input_matrix_pseudoinverse(B)
        assert X.shape == (4, 9)
        np.testing.assert_allclose(X, np.linalg.pinv(B), atol=1e-12)
        _assert_penrose(B, X)


@pytest.mark.parametrize("mass", [1.0, 1.7, 0.45])
def test_reduced_input_pseudoinverse_and_projection_closed_forms(mass):
    params = QuadrotorParams(mass=mass)
    rng = np.random.default_rng(4)
    for _ in range(5):
        x, _ = _random_pair(rng)
        x[6:8] = rng.uniform(-1.2, 1.2, 2)
        B = reduced_input_matrix(x, params)
        pinv = np.linalg.pinv(B)
        X = reduced_input_pseudoinverse(x, params)
        np.testing.assert_allclose(X, pinv, atol=1e-12)
        np.testing.assert_allclose(input_matrix_pseudoinverse(B), pinv, atol=1e-12)
        _assert_penrose(B, X)
        np.testing.assert_allclose(reduced_input_projection(x), B @ pinv, atol=1e-12)


# -- synthesis on a small grid ------------------------------------------------------------

@pytest.fixture(scope="module")
def small_metric():
    return synthesize(SynthesisConfig(**SMALL_GRID), PARAMS, progress=False)


def test_small_grid_synthesis_satisfies_the_lmi_at_every_grid_point(small_metric):
    assert small_metric.alpha in SMALL_GRID["alphas"]
    assert small_metric.kind == "pointwise"
    residuals = grid_residuals(small_metric, PARAMS)
    assert residuals.shape == (2 ** 6,)
    assert np.all(residuals <= 0.0), residuals.max()
    # The residual really measures the condition: at twice the rate something fails.
    R = np.diag(small_metric.input_weight)
    coords = [a[0] for a in small_metric.axes]
    x_d = np.zeros(9)
    x_d[6:8] = coords[0:2]
    x = x_d.copy()
    x[6:9] += coords[2:5]
    A, B = sdc_matrix(x, x_d, coords[5], PARAMS), reduced_input_matrix(x, PARAMS)
    M = small_metric.metric(x, x_d, coords[5], PARAMS)
    assert contraction_residual(A, B, M, R, small_metric.alpha) <= 0
    assert contraction_residual(A, B, M, R, 5 * small_metric.alpha) > 0


def test_small_grid_metric_holds_on_held_out_points(small_metric):
    assert verify(small_metric, PARAMS, n=SMALL_GRID["verify_points"]) >= 0.99


def test_small_grid_constant_metric_satisfies_the_condition_on_the_grid(small_metric):
    if small_metric.constant_w_bar is None:
        pytest.skip("no constant metric was feasible on this grid")
    constant = small_metric.with_kind("constant")
    assert constant.rate == small_metric.constant_alpha > 0
    assert np.all(grid_residuals(constant, PARAMS) <= 0.0)
    assert verify(constant, PARAMS, n=100) >= 0.99
    # One metric everywhere: M does not depend on the attitude error.
    rng = np.random.default_rng(5)
    x1, x_d = _random_pair(rng, yaw=0.0)
    x2 = x_d.copy()
    x2[6:9] -= 0.05
    np.testing.assert_allclose(constant.metric(x1, x_d), constant.metric(x2, x_d), atol=1e-12)


def test_small_grid_metric_is_well_conditioned_and_positive_definite(small_metric):
    assert small_metric.omega_chi >= 1.0
    eig = np.linalg.eigvalsh(small_metric.w_bar.reshape(-1, 9, 9))
    assert np.all(eig >= 1.0 - 1e-5)  # W_bar >= I, to the solvers' accuracy (SCS ~1e-6)
    nu_max = small_metric.metadata["config"]["nu_max"]
    assert np.all(small_metric.nu > 0) and np.all(small_metric.nu <= nu_max * (1 + 1e-6))
    rng = np.random.default_rng(6)
    for _ in range(10):
        x, x_d = _random_pair(rng)
        M = small_metric.metric(x, x_d)
        np.testing.assert_allclose(M, M.T, atol=1e-10 * np.abs(M).max())
        assert np.linalg.eigvalsh(0.5 * (M + M.T))[0] > 0
    # At a grid point the metric is the stored one: M = nu W_bar^-1.
    index = (1, 0, 1, 0, 0, 1)
    coords = [a[i] for a, i in zip(small_metric.axes, index)]
    x_d = np.zeros(9)
    x_d[6:8] = coords[0:2]
    x = x_d.copy()
    x[6:9] += coords[2:5]
    np.testing.assert_allclose(small_metric.metric(x, x_d, coords[5]),
                               small_metric.nu[index] * np.linalg.inv(small_metric.w_bar[index]),
                               rtol=1e-10, atol=1e-12)


def test_yaw_symmetry_of_the_metric_and_of_the_contraction_condition(small_metric):
    rng = np.random.default_rng(7)
    R = np.diag(small_metric.input_weight)
    thrust = PARAMS.hover_thrust * 1.1
    for psi in (0.7, -2.3, math.pi):
        x0, x_d0 = _random_pair(rng, attitude_error=0.1, yaw=0.0, tilt=0.2)  # inside the grid
        T = yaw_rotation_9(psi)
        # The same pair with the vehicle turned by psi about the vertical.
        x_d = T @ x_d0
        x_d[8] = psi
        x = T @ x0
        x[8] = x0[8] + psi
        M0 = small_metric.metric(x0, x_d0, thrust)
        M = small_metric.metric(x, x_d, thrust)
        np.testing.assert_allclose(M, T @ M0 @ T.T, atol=1e-10 * np.abs(M0).max())
        # The dynamics themselves are symmetric: A -> T A T^T, B -> T B ...
        A0, B0 = sdc_matrix(x0, x_d0, thrust, PARAMS), reduced_input_matrix(x0, PARAMS)
        A, B = sdc_matrix(x, x_d, thrust, PARAMS), reduced_input_matrix(x, PARAMS)
        np.testing.assert_allclose(A, T @ A0 @ T.T, atol=1e-12)
        np.testing.assert_allclose(B, T @ B0, atol=1e-12)
        # ... so the contraction residual is the same for the rotated pair.
        r0 = contraction_residual(A0, B0, M0, R, small_metric.alpha)
        r = contraction_residual(A, B, M, R, small_metric.alpha)
        assert r == pytest.approx(r0, abs=1e-9)
        assert r <= 1e-7


# -- the shipped metric ------------------------------------------------------------------

@pytest.fixture(scope="module")
def shipped(metric):
    return metric


def test_shipped_metric_verifies_on_held_out_points(shipped):
    assert shipped.alpha > 0
    assert shipped.kind == "pointwise"
    assert verify(shipped, PARAMS, n=500) >= 0.99
    assert os.path.getsize(SHIPPED_METRIC) < 5 * 1024 * 1024


# -- bad input -----------------------------------------------------------------------------

@pytest.mark.parametrize("alpha", [0.0, -1.0, float("nan")])
def test_non_positive_rates_are_rejected(alpha):
    with pytest.raises(ValueError, match="alpha"):
        SynthesisConfig(alphas=(alpha,))


def test_synthesize_rejects_a_negative_alpha():
    with pytest.raises(ValueError, match="alpha"):
        synthesize(SynthesisConfig(**SMALL_GRID), PARAMS, alpha=-1.0, progress=False)


@pytest.mark.parametrize("grid", [dict(roll_d=(-1.6, 0.0)), dict(pitch_d=(1.5708,)),
                                  dict(pitch_d=(-math.pi / 2, 0.0))])
def test_grids_outside_the_model_validity_are_rejected(grid):
    with pytest.raises(ValueError, match=r"validity|pi/2"):
        SynthesisConfig(**grid)


def test_an_infeasible_rate_raises_synthesis_error():
    config = SynthesisConfig(**dict(SMALL_GRID, alphas=(50.0,)), nu_max=1.0)
    with pytest.raises(SynthesisError, match=r"alpha|grid point"):
        synthesize(config, PARAMS, progress=False)
    with pytest.raises(SynthesisError, match=r"alpha|grid point"):
        synthesize(config, PARAMS, alpha=50.0, progress=False)


def _shipped_arrays():
    def load():
        with np.load(SHIPPED_METRIC, allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    return load()


def test_an_unmodified_copy_of_the_metric_file_loads(tmp_path):
    path = str(tmp_path / "copy.npz")
    np.savez(path, **_shipped_arrays())
    metric = ContractionMetric.load(path)
    assert metric.w_bar.shape == tuple(len(a) for a in metric.axes) + (9, 9)


def test_a_wrong_w_bar_shape_raises_metric_file_error(tmp_path):
    arrays = _shipped_arrays()
    arrays["w_bar"] = arrays["w_bar"][..., :8, :8]
    path = str(tmp_path / "bad_w_bar.npz")
    np.savez(path, **arrays)
    with pytest.raises(MetricFileError, match="w_bar"):
        ContractionMetric.load(path)


@pytest.mark.parametrize("keep", [0, 100, 0.5])
def test_a_truncated_metric_file_raises_metric_file_error(tmp_path, keep):
    path = str(tmp_path / "copy.npz")
    np.savez(path, **_shipped_arrays())
    with open(path, "rb") as f:
        data = f.read()
    n = int(len(data) * keep) if isinstance(keep, float) else keep
    truncated = str(tmp_path / "truncated.npz")
    with open(truncated, "wb") as f:
        f.write(data[:n])
    with pytest.raises(MetricFileError):
        ContractionMetric.load(truncated)


# -- Theorem 1 -----------------------------------------------------------------------------

def _theorem1_case(h=4, phi_scale=0.1, seed=8):
    rng = np.random.default_rng(seed)
    M = 2.0 * np.eye(9)
    P = 0.5 * np.eye(h)
    Q = np.eye(h)
    R = np.eye(3)
    phi = phi_scale * rng.normal(size=(3, h))
    return M, P, Q, R, phi


def test_theorem1_rate_without_basis_is_hand_computable():
    # phi = 0: N = diag(2 alpha M, P^-1 Q P^-1) = diag(4 alpha I, 4 I), cal_M = diag(2 I, 2 I),
    # so the LMI holds up to alpha_bar = min(alpha, 1).
    M, P, Q, R, phi = _theorem1_case(phi_scale=0.0)
    assert theorem1_rate(M, P, Q, R, phi, 1.0, 0.8) == pytest.approx(0.8, rel=1e-12)
    assert theorem1_rate(M, P, Q, R, phi, 1.0, 3.0) == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("alpha", [0.8, 1.5])
def test_theorem1_lmi_holds_up_to_the_rate(alpha):
    M, P, Q, R, phi = _theorem1_case()
    mass = 1.3
    rate = theorem1_rate(M, P, Q, R, phi, mass, alpha)
    assert 0 < rate < min(alpha, 1.0)  # the coupling through phi costs some rate
    assert theorem1_lmi_holds(M, P, Q, R, phi, mass, alpha, 0.99 * rate)
    assert not theorem1_lmi_holds(M, P, Q, R, phi, mass, alpha, 1.01 * rate)
    assert not theorem1_lmi_holds(M, P, Q, R, phi, mass, alpha, 0.0)
    # Independently: -N + 2 alpha_bar cal_M <= 0 iff the quadratic form is negative.
    N, cal_M = theorem1_matrices(M, P, Q, R, phi, mass, alpha)

    def top_eigenvalue(alpha_bar):
        S = -N + 2 * alpha_bar * cal_M
        return np.linalg.eigvalsh(0.5 * (S + S.T))[-1]

    assert top_eigenvalue(0.99 * rate) < 0
    assert top_eigenvalue(1.01 * rate) > 0
    assert abs(top_eigenvalue(rate)) < 1e-9


# -- S_P and Corollaries 1-2 -----------------------------------------------------------------

def _covariance(k, seed, scale=1.0):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(k, k))
    return scale * (A @ A.T / k + 0.1 * np.eye(k))


@pytest.mark.parametrize("delta", [0.1, 0.01])
def test_chi2_radius_formula(delta):
    P = _covariance(6, 9)
    expected = math.sqrt(chi2.ppf(1 - delta, 6) * np.linalg.eigvalsh(P).max())
    assert chi2_radius(P, delta) == pytest.approx(expected, rel=1e-12)
    a_hat = np.arange(6.0)
    assert parameter_bound(a_hat, P, delta) == pytest.approx(np.linalg.norm(a_hat) + expected)
    with pytest.raises(ValueError):
        chi2_radius(P, 0.0)
    with pytest.raises(ValueError):
        chi2_radius(P, 1.0)


def test_uncertainty_set_holds_the_right_fraction_of_samples():
    k, delta, n = 6, 0.1, 20000
    P = _covariance(k, 10)
    rng = np.random.default_rng(11)
    a_hat = rng.normal(size=k)
    samples = rng.multivariate_normal(a_hat, P, size=n)
    inside = np.array([in_uncertainty_set(a, a_hat, P, delta) for a in samples])
    assert abs(inside.mean() - (1 - delta)) < 0.02
    # Everything in S_P lies within the Euclidean radius.
    r = chi2_radius(P, delta)
    assert np.all(np.linalg.norm(samples[inside] - a_hat, axis=1) <= r + 1e-12)
    assert in_uncertainty_set(a_hat, a_hat, P, delta)


def _bound_case(p_scale=1.0, delta=0.1):
    """e_bar(t) with D_bar from Corollary 1 for a covariance P = p_scale I."""
    M = np.diag(np.linspace(1.0, 10.0, 9))
    h = 5
    P = p_scale * np.eye(h)
    R = 0.02 * np.eye(3)
    a_hat = np.full(h, 0.5)
    a_sup = parameter_bound(a_hat, P, delta)
    D_bar = corollary1_bound(M, P, R, sigma=0.01, d_bar=0.2, eps_bar=0.3, phi_bar=1.5,
                             a_sup=a_sup)
    return M, P, D_bar


def test_corollary2_limits():
    M, P, D_bar = _bound_case()
    P_meta = _covariance(5, 12)
    alpha_bar, delta, e0 = 0.8, 0.05, 0.4
    eig = np.concatenate([np.linalg.eigvalsh(M), 1.0 / np.linalg.eigvalsh(P)])
    lam_cal_M, lam_min = math.sqrt(eig.max() / eig.min()), eig.min()
    assert block_metric_constants(M, P) == pytest.approx((lam_cal_M, lam_min))
    e_bar0 = corollary2_error_bound(0.0, e0, M, P, P_meta, alpha_bar, D_bar, delta)
    assert e_bar0 == pytest.approx(lam_cal_M * (e0 + chi2_radius(P_meta, delta)), rel=1e-12)
    e_inf = corollary2_error_bound(1e3, e0, M, P, P_meta, alpha_bar, D_bar, delta)
    assert e_inf == pytest.approx(D_bar / (alpha_bar * lam_min), rel=1e-12)
    t = np.linspace(0.0, 20.0, 201)
    e_bar = corollary2_error_bound(t, e0, M, P, P_meta, alpha_bar, D_bar, delta)
    assert e_bar.shape == t.shape
    # A convex combination of the two ends, approached monotonically.
    lo, hi = sorted((e_bar0, e_inf))
    assert np.all(e_bar >= lo - 1e-12) and np.all(e_bar <= hi + 1e-12)
    assert np.all(np.diff(e_bar) * np.sign(e_inf - e_bar0) >= -1e-12)


def test_corollary2_grows_with_the_covariance_and_the_confidence():
    P_meta = _covariance(5, 13)
    alpha_bar, e0 = 0.8, 0.3
    t = np.linspace(0.0, 10.0, 51)
    previous = None
    for p_scale in (0.5, 2.0, 8.0):
        M, P, D_bar = _bound_case(p_scale)
        e_bar = corollary2_error_bound(t, e0, M, P, P_meta, alpha_bar, D_bar, 0.1)
        if previous is not None:
            assert np.all(e_bar > previous)
        previous = e_bar
    M, P, D_loose = _bound_case(2.0, delta=0.1)
    _, _, D_tight = _bound_case(2.0, delta=0.01)
    assert D_tight > D_loose
    e_loose = corollary2_error_bound(t, e0, M, P, P_meta, alpha_bar, D_loose, 0.1)
    e_tight = corollary2_error_bound(t, e0, M, P, P_meta, alpha_bar, D_tight, 0.01)
    assert np.all(e_tight > e_loose)


@pytest.mark.parametrize("alpha_bar", [0.0, -0.5])
def test_corollary2_rejects_non_positive_rates(alpha_bar):
    M, P, D_bar = _bound_case()
    with pytest.raises(ValueError, match="alpha_bar"):
        corollary2_error_bound(1.0, 0.1, M, P, np.eye(5), alpha_bar, D_bar, 0.1)


def test_corollary1_bound_formula_and_monotonicity():
    M = 0.5 * np.diag(np.arange(1.0, 10.0))       # lambda_max(M) = 4.5
    P = np.diag([0.2, 0.5, 1.0])                   # lambda_max(P^-1) = 5
    R = np.diag([2.0, 4.0, 8.0])                   # lambda_max(R^-1) = 0.5
    base = dict(sigma=0.01, d_bar=0.3, eps_bar=0.4, phi_bar=2.0, a_sup=3.0, b_bar=1.0,
                mass=1.5)
    # With varphi_bar = sup |phi(x) - phi(x_d)| = 2:
    # 4.5 (0.3 + 1 * 2 * 3 / 1.5) + 2 * 0.4 * 0.5 + 0.01 * 5 * 3 = 19.35 + 0.4 + 0.15
    assert corollary1_bound(M, P, R, **base, varphi_bar=2.0) == pytest.approx(19.9, rel=1e-12)
    # Without it, |phi(x) - phi(x_d)| <= 2 phi_bar = 4: 4.5 (0.3 + 8) + 0.55
    assert corollary1_bound(M, P, R, **base) == pytest.approx(37.9, rel=1e-12)
    for varphi in (None, 2.0):
        D0 = corollary1_bound(M, P, R, **base, varphi_bar=varphi)
        for name in ("d_bar", "eps_bar", "phi_bar", "a_sup"):
            larger = dict(base, **{name: base[name] * 1.5})
            assert corollary1_bound(M, P, R, **larger, varphi_bar=varphi) > D0, name
    assert (corollary1_bound(M, P, R, **base, varphi_bar=3.0)
            > corollary1_bound(M, P, R, **base, varphi_bar=2.0))
    zero = dict(base, d_bar=0.0, eps_bar=0.0, phi_bar=0.0, a_sup=0.0)
    assert corollary1_bound(M, P, R, **zero) == 0.0


def test_projection_bound_of_the_reduced_input_matrix_is_one():
    rng = np.random.default_rng(14)
    for _ in range(5):
        x, _ = _random_pair(rng)
        B = reduced_input_matrix(x, PARAMS)
        assert projection_bound(B) == pytest.approx(1.0, abs=1e-12)
        Pr = np.eye(9) - B @ np.linalg.pinv(B)
        np.testing.assert_allclose(Pr @ Pr, Pr, atol=1e-12)  # a projection
    assert projection_bound(np.eye(4)) == pytest.approx(0.0, abs=1e-12)
