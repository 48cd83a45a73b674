"""Tests of the AdaptiveEstimator LeafSystem (drake_mlmpc.systems.estimator).

The unit tests run the estimator alone with fixed inputs. A vehicle held at a
constant state (velocity change zero) with thrust vector r3(eta) f_u is, by
the residual y = m dv/dt - (r3 f_u - m g e3), pushed by the constant force
f = m g e3 - r3(eta) f_u; the estimator must learn it. The slow test closes the
loop with the nominal MPC in a 12 m/s wind step.
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from pydrake.systems.analysis import Simulator

from drake_mlmpc.model.adaptation import (kalman_predict, kalman_update, measured_residual,
                                          tracking_term)
from drake_mlmpc.diagrams.nominal import build_nominal_mpc
from drake_mlmpc.model.dynamics import thrust_direction
from drake_mlmpc.model.params import EstimatorParams, QuadrotorParams, WindProfile
from drake_mlmpc.model.trajectories import Figure8
from drake_mlmpc.scenario.scenario import Scenario
from drake_mlmpc.flight.simulation import simulate
from drake_mlmpc.systems.estimator import AdaptiveEstimator

PARAMS = QuadrotorParams()
E3 = np.array([0.0, 0.0, 1.0])
#: The paper's law, a random walk of a (the default), and the optional model of a_dot.
RANDOM_WALK = EstimatorParams(rate_time_constant=0.0, rate_process_noise=0.0)
RATE_MODEL = EstimatorParams(rate_time_constant=0.25, rate_process_noise=200.0)


@pytest.fixture(scope="module")
def basis(basis):
    assert basis.h == 8
    return basis


def _hover_state(eta=(0.0, 0.0, 0.0), z=1.0):
    x = np.zeros(12)
    x[2] = z
    x[6:9] = eta
    return x


def _held_vehicle(eta=(0.1, -0.05, 0.3), f_u=9.5):
    """A vehicle held still at ``eta`` with thrust ``f_u``, and the force that holds it."""
    x = _hover_state(eta)
    f = PARAMS.mass * PARAMS.gravity * E3 - thrust_direction(x[6:9]) * f_u
    return x, np.array([f_u, 0.0, 0.0, 0.0]), f


def _simulator(est, state, thrust, surface=None, desired=None):
    context = est.CreateDefaultContext()
    est.GetInputPort("state").FixValue(context, np.asarray(state, dtype=float))
    est.GetInputPort("thrust_torque").FixValue(context, np.asarray(thrust, dtype=float))
    if surface is not None:
        est.GetInputPort("surface_state").FixValue(context, np.asarray(surface, dtype=float))
    if desired is not None:
        est.GetInputPort("desired_state").FixValue(context, np.asarray(desired, dtype=float))
    simulator = Simulator(est, context)
    simulator.Initialize()
    return simulator


def _outputs(est, context):
    return dict(a=est.GetOutputPort("adaptation").Eval(context).copy(),
                P=est.GetOutputPort("covariance").Eval(context).copy(),
                force=est.GetOutputPort("disturbance_estimate").Eval(context).copy(),
                skipped=float(est.GetOutputPort("skipped_updates").Eval(context)[0]))


# -- closed loop -------------------------------------------------------------------------------

@pytest.mark.slow
def test_estimate_tracks_wind_step_in_closed_loop(basis):
    scenario = Scenario(
        name="step", duration=5.0,
        wind=WindProfile(kind="step", speed=12.0, speed_before=0.0, start_time=1.0,
                         direction=(0.6, 0.8, 0.0)),
        reference=Figure8(amplitude_x=0.0, amplitude_z=0.0, centre=(0.0, 0.0, 1.0)))
    built = build_nominal_mpc(scenario, estimator_basis=basis)
    est = built.system("estimator")
    est_context = est.GetMyContextFromRoot(built.diagram.CreateDefaultContext())
    assert not est.GetInputPort("desired_state").HasValue(est_context)  # runs unconnected
    r = simulate(built)
    assert r.true_force is not None and r.estimate is not None
    assert r.true_force.shape == r.estimate.shape == (len(r.times), 3)
    assert np.all(np.isfinite(r.estimate))
    f_norm = np.linalg.norm(r.true_force, axis=1)
    before, after = r.times < 1.0, r.times >= 3.0
    # The step is real: calm before, more than 1.5 N after (so the check below means something).
    assert f_norm[before].max() < 0.05
    assert f_norm[r.times >= 1.2].min() > 1.5
    assert after.sum() >= 190
    err = np.linalg.norm(r.estimate - r.true_force, axis=1)
    assert np.all(err[after] < 0.1 * f_norm[after]), err[after].max()
    # And the estimate starts from not knowing the step: just after it, it is far off.
    just_after = (r.times >= 1.0) & (r.times < 1.02)
    assert err[just_after].max() > 0.5 * f_norm[just_after].min()


# -- the estimator alone ------------------------------------------------------------------------

def test_hover_with_unconnected_optional_inputs(basis):
    est = AdaptiveEstimator(basis, PARAMS)
    simulator = _simulator(est, _hover_state(), [PARAMS.mass * PARAMS.gravity, 0, 0, 0])
    context = simulator.get_mutable_context()
    assert not est.GetInputPort("surface_state").HasValue(context)
    assert not est.GetInputPort("desired_state").HasValue(context)
    simulator.AdvanceTo(0.5)
    out = _outputs(est, context)
    for key in ("a", "P", "force"):
        assert np.all(np.isfinite(out[key])), key
    assert out["skipped"] == 0
    # Balanced hover: no force, and the estimate is driven to it.
    assert np.linalg.norm(out["force"]) < 0.02
    P = out["P"].reshape(basis.h, basis.h)
    assert_allclose(P, P.T, atol=1e-12)
    assert np.linalg.eigvalsh(P).min() > 0


@pytest.mark.parametrize("law", ["random walk", "a_dot model"])
def test_learns_constant_force_of_held_vehicle(basis, law):
    x, u, f = _held_vehicle()
    assert np.linalg.norm(f) > 0.5
    est = AdaptiveEstimator(basis, PARAMS, RANDOM_WALK if law == "random walk" else RATE_MODEL)
    simulator = _simulator(est, x, u)
    context = simulator.get_mutable_context()
    initial = _outputs(est, context)
    assert np.linalg.norm(initial["force"] - f) > 0.3 * np.linalg.norm(f)
    simulator.AdvanceTo(0.5)
    out = _outputs(est, context)
    assert out["skipped"] == 0
    assert np.linalg.norm(out["force"] - f) < 0.03 * np.linalg.norm(f)
    if law == "random walk":
        # The information in the data shrinks P from its initial value. (With the model of
        # a_dot, a's covariance takes in the rate's spread, q tau / 2 per direction, and
        # grows where the data do not reach.)
        assert np.trace(out["P"].reshape(basis.h, basis.h)) < np.trace(basis.p_init)


def test_first_update_is_the_discrete_law_on_the_measured_residual(basis):
    """One update by hand: the sample at t = 0 is stored, the one at t = 0.01 updates a and P
    with y from the velocity change and the mean of the two thrust vectors, phi at the
    current state over the connected surface."""
    params = QuadrotorParams(mass=1.4, max_thrust=40.0)
    est_params = EstimatorParams(period=0.01, sigma=0.3, process_noise=0.2,
                                 measurement_noise=0.05, rate_time_constant=0.0,
                                 rate_process_noise=0.0)  # the paper's law
    est = AdaptiveEstimator(basis, params, est_params)
    x0 = _hover_state(eta=(0.05, 0.02, 0.1), z=0.8)
    x1 = x0.copy()
    x1[3:6] = [0.02, -0.01, 0.03]
    x1[6:9] = [0.08, -0.03, 0.12]
    u0, u1 = np.array([13.0, 0, 0, 0]), np.array([14.5, 0, 0, 0])
    surface = np.array([0.0, 0.0, 0.4, 0.0, 0.0, 0.1])  # 0.4 m under the vehicle
    simulator = _simulator(est, x0, u0, surface=surface)
    context = simulator.get_mutable_context()
    simulator.AdvanceTo(0.005)
    out0 = _outputs(est, context)
    assert_array_equal(out0["a"], basis.a_init)  # the first sample only stores
    est.GetInputPort("state").FixValue(context, x1)
    est.GetInputPort("thrust_torque").FixValue(context, u1)
    simulator.AdvanceTo(0.015)
    out1 = _outputs(est, context)

    dt, h = est_params.period, basis.h
    mean_thrust = 0.5 * (thrust_direction(x0[6:9]) * u0[0] + thrust_direction(x1[6:9]) * u1[0])
    y = measured_residual(x1[3:6] - x0[3:6], dt, mean_thrust, params)
    phi = basis.evaluate(x1[:9], surface)[0]
    assert not np.allclose(phi, basis.evaluate(x1[:9], np.zeros(6))[0])
    a_pred, P_pred = kalman_predict(basis.a_init, basis.p_init, est_params.sigma,
                                    est_params.process_noise * np.eye(h), dt)
    a, P = kalman_update(a_pred, P_pred, phi, y, est_params.measurement_noise * np.eye(3), dt)
    assert not np.allclose(a, basis.a_init)
    assert_allclose(out1["a"], a, rtol=1e-10, atol=1e-12)
    assert_allclose(out1["P"], P.ravel(), rtol=1e-10, atol=1e-12)
    assert out1["skipped"] == 0


@pytest.mark.parametrize("port", ["state", "thrust_torque"])
def test_non_finite_measurements_are_skipped(basis, port):
    x, u, _ = _held_vehicle()
    bad_x, bad_u = x.copy(), u.copy()
    if port == "state":
        bad_x[4] = np.nan
    else:
        bad_u[0] = np.nan
    est = AdaptiveEstimator(basis, PARAMS)
    simulator = _simulator(est, bad_x, bad_u)
    context = simulator.get_mutable_context()
    simulator.AdvanceTo(0.2)
    out = _outputs(est, context)
    # 100 Hz for 0.2 s: every sample skipped (the one at t = 0.2 may or may not be taken).
    assert 20 <= out["skipped"] <= 21, out["skipped"]
    assert_array_equal(out["a"], basis.a_init)
    assert_array_equal(out["P"], basis.p_init.ravel())
    assert np.all(np.isfinite(out["a"])) and np.all(np.isfinite(out["P"]))

    # Valid measurements again: updates resume and the skip count stops growing.
    est.GetInputPort("state").FixValue(context, x)
    est.GetInputPort("thrust_torque").FixValue(context, u)
    skipped_before = out["skipped"]
    simulator.AdvanceTo(0.4)
    out2 = _outputs(est, context)
    assert out2["skipped"] == skipped_before
    assert not np.array_equal(out2["a"], basis.a_init)
    assert np.all(np.isfinite(out2["a"])) and np.all(np.isfinite(out2["P"]))
    assert np.all(np.isfinite(out2["force"]))


def test_tracking_term_needs_metric_and_desired_state(basis):
    x, u, _ = _held_vehicle()
    x_d = x[:9].copy()
    x_d[2] += 0.3   # 0.3 m below the desired height ...
    x_d[3:6] = [0.4, -0.3, 0.5]  # ... and slower than desired, so phi(x) != phi(x_d)
    assert not np.allclose(basis.evaluate(x[:9], np.zeros(6))[0],
                           basis.evaluate(x_d, np.zeros(6))[0])

    def metric(xr, xd):
        return np.eye(9)

    def run(metric_fn, desired):
        est = AdaptiveEstimator(basis, PARAMS, metric=metric_fn)
        simulator = _simulator(est, x, u, desired=desired)
        simulator.AdvanceTo(0.2)
        return _outputs(est, simulator.get_context())

    plain = run(None, None)
    plain_with_desired = run(None, x_d)
    with_tracking = run(metric, x_d)
    metric_only = run(metric, None)
    on_target = run(metric, x[:9].copy())
    assert with_tracking["skipped"] == plain["skipped"] == 0
    # Without a metric the desired state is ignored; with one but no desired state, too.
    assert_array_equal(plain_with_desired["a"], plain["a"])
    assert_array_equal(metric_only["a"], plain["a"])
    # With zero tracking error the term is zero.
    # x == x_d: phi_tilde vanishes (to rounding: phi(x) is evaluated in a batch with phi(x_d)).
    np.testing.assert_allclose(on_target["a"], plain["a"], rtol=0, atol=1e-12)
    # Both present and an offset: the tracking term changes a_hat (but not P).
    assert np.linalg.norm(with_tracking["a"] - plain["a"]) > 1e-4
    assert_allclose(with_tracking["P"], plain["P"], rtol=1e-12, atol=1e-14)

    # After the first update (t = 0 stores the sample, t = 0.01 updates), the difference is
    # exactly dt times the tracking term at the predicted covariance.
    def first_update(metric_fn):
        est = AdaptiveEstimator(basis, PARAMS, RANDOM_WALK, metric=metric_fn)
        simulator = _simulator(est, x, u, desired=x_d)
        simulator.AdvanceTo(0.015)
        return _outputs(est, simulator.get_context())

    est_params = RANDOM_WALK
    dt = est_params.period
    _, P_pred = kalman_predict(basis.a_init, basis.p_init, est_params.sigma,
                               est_params.process_noise * np.eye(basis.h), dt)
    phi_x = basis.evaluate(x[:9], np.zeros(6))[0]
    phi_xd = basis.evaluate(x_d, np.zeros(6))[0]
    expected = dt * tracking_term(P_pred, phi_x, phi_xd, x[:9], x_d, np.eye(9), PARAMS)
    assert np.linalg.norm(expected) > 1e-5
    diff = first_update(metric)["a"] - first_update(None)["a"]
    assert_allclose(diff, expected, rtol=1e-9, atol=1e-14)


def test_construction_errors(basis):
    h = basis.h
    with pytest.raises(ValueError, match="a_init"):
        AdaptiveEstimator(basis, PARAMS, a_init=np.zeros(h + 1))
    with pytest.raises(ValueError, match="a_init"):
        AdaptiveEstimator(basis, PARAMS, a_init=np.zeros((h, 1)))
    not_pd = np.eye(h)
    not_pd[2, 2] = -0.1
    with pytest.raises(ValueError, match="p_init"):
        AdaptiveEstimator(basis, PARAMS, p_init=not_pd)
    with pytest.raises(ValueError, match="p_init"):
        AdaptiveEstimator(basis, PARAMS, p_init=np.zeros((h, h)))
    with pytest.raises(ValueError, match="p_init"):
        AdaptiveEstimator(basis, PARAMS, p_init=np.eye(h - 1))
    with pytest.raises(ValueError, match="period"):
        EstimatorParams(period=0)
    with pytest.raises(ValueError, match="period"):
        EstimatorParams(period=-0.01)
    # Valid custom initial values are accepted and used.
    a0 = np.linspace(-1.0, 1.0, h)
    est = AdaptiveEstimator(basis, PARAMS, a_init=a0, p_init=2.0 * np.eye(h))
    context = est.CreateDefaultContext()
    assert_array_equal(est.GetOutputPort("adaptation").Eval(context), a0)
    assert_array_equal(est.GetOutputPort("covariance").Eval(context), 2.0 * np.eye(h).ravel())


def test_the_estimators_start_is_the_params_prior_and_scaled_covariance(basis):
    h = basis.h
    for params, a0, P0 in (
            (EstimatorParams(), basis.a_init, basis.p_init),
            (EstimatorParams(prior="zero", initial_covariance_scale=4.0), np.zeros(h),
             4.0 * np.asarray(basis.p_init))):
        est = AdaptiveEstimator(basis, PARAMS, params)
        context = est.CreateDefaultContext()
        assert_array_equal(est.GetOutputPort("adaptation").Eval(context), a0)
        assert_allclose(est.GetOutputPort("covariance").Eval(context), np.ravel(P0),
                        rtol=1e-15)
    # Explicit initial values still win.
    est = AdaptiveEstimator(basis, PARAMS, EstimatorParams(prior="zero"), a_init=basis.a_init)
    assert_array_equal(est.GetOutputPort("adaptation").Eval(est.CreateDefaultContext()),
                       basis.a_init)
    with pytest.raises(ValueError, match="prior must be 'trained' or 'zero', got 'mean'"):
        EstimatorParams(prior="mean")
    with pytest.raises(ValueError, match="initial_covariance_scale"):
        EstimatorParams(initial_covariance_scale=0.0)


def test_disturbance_estimate_is_basis_force_of_current_context(basis):
    x, u, _ = _held_vehicle()
    est = AdaptiveEstimator(basis, PARAMS)
    surface = np.array([0.1, -0.2, 0.6, 0.0, 0.0, 0.0])  # 0.4 m under the vehicle: in ground effect
    simulator = _simulator(est, x, u, surface=surface)
    context = simulator.get_mutable_context()
    simulator.AdvanceTo(0.1)
    a = est.GetOutputPort("adaptation").Eval(context).copy()
    assert not np.allclose(a, basis.a_init)

    def estimate():
        return est.GetOutputPort("disturbance_estimate").Eval(context).copy()

    expected = basis.force(x[:9][None], surface, a)[0]
    assert_allclose(estimate(), expected, rtol=1e-12, atol=1e-14)
    # The output follows the state input directly (feedthrough), with a unchanged.
    x2 = x.copy()
    x2[3:6] = [1.0, -0.5, 0.2]
    x2[6:9] = [-0.2, 0.1, 0.0]
    est.GetInputPort("state").FixValue(context, x2)
    expected2 = basis.force(x2[:9][None], surface, a)[0]
    assert not np.allclose(expected2, expected)
    assert_allclose(estimate(), expected2, rtol=1e-12, atol=1e-14)
    # ... and the surface input.
    surface2 = surface.copy()
    surface2[2] = 0.9
    est.GetInputPort("surface_state").FixValue(context, surface2)
    expected3 = basis.force(x2[:9][None], surface2, a)[0]
    assert not np.allclose(expected3, expected2)
    assert_allclose(estimate(), expected3, rtol=1e-12, atol=1e-14)


def test_disturbance_estimate_uses_ground_at_rest_without_surface(basis):
    x, u, _ = _held_vehicle()
    x[2] = 0.3  # low enough that the surface height matters
    est = AdaptiveEstimator(basis, PARAMS)
    context = est.CreateDefaultContext()
    est.GetInputPort("state").FixValue(context, x)
    got = est.GetOutputPort("disturbance_estimate").Eval(context)
    assert_allclose(got, basis.force(x[:9][None], np.zeros(6), basis.a_init)[0],
                    rtol=1e-12, atol=1e-14)
    raised = np.zeros(6)
    raised[2] = 0.2
    assert not np.allclose(got, basis.force(x[:9][None], raised, basis.a_init)[0])
