"""The baselines a practitioner would fly instead of the full method: a PID position loop, a
disturbance-observer MPC (phi = [0 | I3]) and a controller cancelling the whole learned
force (Neural-Fly-like); their formulas, and that none silently becomes another."""

import itertools
from dataclasses import replace

import numpy as np
import pytest

from drake_mlmpc.model.dynamics import (euler_from_thrust_direction, reduced_input_pseudoinverse,
                                        thrust_direction)
from drake_mlmpc.model.params import CbacParams, QuadrotorParams, TrackingGains, WindProfile
from drake_mlmpc.model.trajectories import Figure8
from drake_mlmpc.flight.runner import build, fly
from drake_mlmpc.scenario.scenario import Scenario, figure8
from drake_mlmpc.systems.cbac import Cbac, NominalEquivalentState, compensated_plan
from drake_mlmpc.systems.mpc import MlMpc
from drake_mlmpc.systems.tracking import TrackingController, integrate_position_error

PARAMS = QuadrotorParams()
PID = TrackingGains(k_integral=(12.0, 12.0, 12.0), max_integral_acceleration=3.0)
BASELINES = ("nominal", "nominal-pid", "offset-free", "ml-cbac", "ml-cbac-diff", "ml-mpc",
             "ml-mpc-paper")


# -- the PID ------------------------------------------------------------------------------

def test_the_integrator_integrates_and_is_clamped_for_anti_windup():
    z = np.zeros(3)
    e = np.array([0.1, -0.2, 0.0])
    for _ in range(10):
        z = integrate_position_error(z, e, 0.01, PID)
    np.testing.assert_allclose(z, 10 * 0.01 * e, atol=1e-15)
    for _ in range(10_000):  # a persistent error winds it up only to the clamp
        z = integrate_position_error(z, e, 0.01, PID)
    np.testing.assert_allclose(PID.k_integral * z, [3.0, -3.0, 0.0])
    # An axis with k_i = 0 has no integrator at all.
    pi = TrackingGains(k_integral=(0.0, 2.0, 0.0))
    np.testing.assert_array_equal(integrate_position_error(np.zeros(3), e, 0.01, pi),
                                  [0.0, -0.002, 0.0])
    assert not TrackingGains().has_integral and PID.has_integral


def test_the_pid_adds_k_i_times_the_integrated_error_to_the_reference():
    from pydrake.systems.analysis import Simulator
    pid = TrackingController(PARAMS, PID)
    ctx = pid.CreateDefaultContext()
    x = np.zeros(12)
    x[2] = 1.0
    x_d = np.zeros(9)
    x_d[2] = 1.0
    x_r = x_d.copy()
    x_r[1] = 0.05  # 5 cm to the reference, none to the plan
    pid.GetInputPort("state").FixValue(ctx, x)
    pid.GetInputPort("desired_state").FixValue(ctx, x_d)
    pid.GetInputPort("desired_input").FixValue(ctx, [PARAMS.hover_thrust, 0, 0, 0])
    pid.GetInputPort("reference").FixValue(ctx, x_r)
    sim = Simulator(pid, ctx)
    sim.AdvanceTo(0.5 - 1e-9)  # 50 updates at 0.00, 0.01, ..., 0.49
    z = ctx.get_discrete_state(0).get_value()
    np.testing.assert_allclose(z, [0.0, 50 * 0.01 * 0.05, 0.0], rtol=1e-12)
    f_u, roll = pid.GetOutputPort("attitude_command").Eval(ctx)[0:2]
    # a_cmd = K_i z along +y: the thrust tilts towards +y (negative roll) by atan(a / g).
    np.testing.assert_allclose(roll, -np.arctan(12.0 * z[1] / PARAMS.gravity), rtol=1e-9)
    # The PD alone (no integral state) ignores the reference.
    pd = TrackingController(PARAMS, TrackingGains())
    assert pd.num_discrete_state_groups() == 0


# -- the whole-force cancellation ---------------------------------------------------------

def test_the_compensated_plan_takes_the_whole_force_out_of_the_thrust_vector():
    rng = np.random.default_rng(4)
    for _ in range(20):
        x_d = np.zeros(9)
        x_d[6:9] = [*rng.uniform(-0.4, 0.4, 2), rng.uniform(-3, 3)]
        u_d = np.array([rng.uniform(6, 14), *rng.uniform(-1, 1, 3)])
        force = rng.uniform(-2.5, 2.5, 3)
        x_c, u_c = compensated_plan(x_d, u_d, force, PARAMS)
        np.testing.assert_allclose(thrust_direction(x_c[6:9]) * u_c[0],
                                   thrust_direction(x_d[6:9]) * u_d[0] - force, atol=1e-12)
        assert x_c[8] == x_d[8]  # the plan's yaw, its position, velocity and rates
        np.testing.assert_array_equal(x_c[:6], x_d[:6])
        np.testing.assert_array_equal(u_c[1:], u_d[1:])
    # To first order along the thrust axis it is the matched cancellation B^dagger f.
    x_d = np.zeros(9)
    x_d[2] = 1.0
    small = np.array([0.0, 0.0, 0.01])
    _, u_c = compensated_plan(x_d, [PARAMS.hover_thrust, 0, 0, 0], small, PARAMS)
    matched = reduced_input_pseudoinverse(x_d, PARAMS)[:, 3:6] @ (small / PARAMS.mass)
    np.testing.assert_allclose(u_c[0] - PARAMS.hover_thrust, -matched[0], rtol=1e-9)


def test_the_whole_cancelling_cbac_flies_the_compensated_plan(basis, metric):
    whole = Cbac(metric, basis, PARAMS, CbacParams(cancellation="whole"))
    diff = Cbac(metric, basis, PARAMS, CbacParams(cancellation="difference"))
    x_d = np.zeros(9)
    x_d[2] = 1.0
    u_d = np.array([PARAMS.hover_thrust, 0.0, 0.0, 0.0])
    a = np.array(basis.a_init)
    surface = np.zeros(6)
    x_full = np.zeros(12)
    x_full[2] = 1.0
    # On the plan, Theorem 1's controller returns the plan; the whole-force one steers
    # towards the compensated attitude (a_init's force tilts it by about 3 degrees).
    np.testing.assert_allclose(diff.compute(x_full, x_d, u_d, a, surface), u_d, atol=1e-12)
    force = basis.evaluate(x_d[None], surface)[0] @ a
    x_c, u_c = compensated_plan(x_d, u_d, force, PARAMS)
    u = whole.compute(x_full, x_d, u_d, a, surface)
    assert np.all(np.sign(u[1:3]) == np.sign(x_c[6:8])) and np.min(np.abs(u[1:3])) > 0.05
    # At the compensated attitude (phi a_hat evaluated there: one fixed-point step of the
    # attitude-dependent phi) it returns the compensated plan's input.
    x_full[6:9] = x_c[6:9]
    force = basis.evaluate(x_c[None], surface)[0] @ a
    x_c, u_c = compensated_plan(x_d, u_d, force, PARAMS)
    x_full[6:9] = x_c[6:9]
    u = whole.compute(x_full, x_d, u_d, a, surface)
    assert abs(u[0] - u_c[0]) < 1e-3 and np.max(np.abs(u[1:])) < 1e-2, u - u_c
    with pytest.raises(ValueError, match="cancellation"):
        CbacParams(cancellation="all")


def test_the_nominal_equivalent_state_has_the_net_force_as_its_thrust(basis):
    system = NominalEquivalentState(basis, PARAMS)
    ctx = system.CreateDefaultContext()
    x = np.zeros(12)
    x[2], x[3:6], x[6:9] = 1.0, [0.5, -1.0, 0.1], [0.15, -0.1, 0.4]
    a = np.array(basis.a_init)
    system.GetInputPort("state").FixValue(ctx, x)
    system.GetInputPort("adaptation").FixValue(ctx, a)
    system.GetInputPort("thrust_torque").FixValue(ctx, [11.0, 0, 0, 0])
    out = system.GetOutputPort("nominal_state").Eval(ctx)
    force = basis.evaluate(x[None, :9], np.zeros(6))[0] @ a
    net = thrust_direction(x[6:9]) * 11.0 + force
    np.testing.assert_allclose(out[6:9], euler_from_thrust_direction(net, x[8]), atol=1e-12)
    np.testing.assert_array_equal(out[[0, 1, 2, 3, 4, 5, 8, 9, 10, 11]],
                                  x[[0, 1, 2, 3, 4, 5, 8, 9, 10, 11]])


# -- the disturbance observer ------------------------------------------------------------

def test_the_ablated_basis_is_one_constant_force_with_the_learned_prior_at_hover(basis):
    flat = basis.without_network()
    rng = np.random.default_rng(2)
    x = np.zeros((30, 9))
    x[:, 0:3] = rng.uniform(-2, 2, (30, 3))
    x[:, 2] = rng.uniform(0.05, 2, 30)
    x[:, 3:9] = rng.uniform(-1, 1, (30, 6))
    phi = flat.evaluate(x, rng.uniform(-0.2, 0.2, 6))
    expected = np.zeros((30, 3, flat.h))
    expected[:, :, basis.h_net:] = np.eye(3)
    np.testing.assert_array_equal(phi, expected)
    assert flat.network_is_zero and not basis.network_is_zero and flat.h == basis.h
    hover = np.zeros((1, 9))
    hover[0, 2] = 1.0
    phi_h = basis.evaluate(hover, np.zeros(6))[0]
    np.testing.assert_allclose(flat.a_init[basis.h_net:], phi_h @ basis.a_init, atol=1e-12)
    np.testing.assert_allclose(flat.p_init[basis.h_net:, basis.h_net:],
                               phi_h @ basis.p_init @ phi_h.T, atol=1e-12)
    assert np.linalg.eigvalsh(flat.p_init).min() > 0


# -- the configurations, built and flown --------------------------------------------------

def test_each_baseline_is_built_as_it_says(basis, metric):
    sc = figure8(12.0, duration=1.0)
    built = {c: build(c, sc, basis=basis, metric=metric) for c in BASELINES}
    has = {c: {name: b.diagram.HasSubsystemNamed(name) for name in
               ("tracking", "cbac", "estimator", "nominal_state")} for c, b in built.items()}
    assert not has["nominal"]["cbac"] and not built["nominal"].system("tracking").gains.has_integral
    assert built["nominal-pid"].system("tracking").gains.has_integral
    for c in ("offset-free", "ml-cbac", "ml-cbac-diff", "ml-mpc", "ml-mpc-paper"):
        assert has[c]["cbac"] and has[c]["estimator"] and not has[c]["tracking"]
    assert built["ml-cbac"].system("cbac").cancellation == "whole" and has["ml-cbac"]["nominal_state"]
    for c in ("ml-cbac-diff", "ml-mpc-paper"):
        assert built[c].system("cbac").cancellation == "difference" and not has[c]["nominal_state"]
    # The full method (and its ablation) cancels what its plan did not predict: the plan's
    # coefficients reach the CBAC.
    for c in ("ml-mpc", "offset-free"):
        assert built[c].system("cbac").cancellation == "residual" and not has[c]["nominal_state"]
    for c in ("offset-free", "ml-mpc", "ml-mpc-paper"):
        assert built[c].diagram.AreConnected(
            built[c].system("planner").GetOutputPort("plan_adaptation"),
            built[c].system("cbac").GetInputPort("plan_adaptation"))
        assert isinstance(built[c].system("planner"), MlMpc) and built[c].tube is not None
    for c in ("nominal", "nominal-pid", "ml-cbac", "ml-cbac-diff"):
        assert not isinstance(built[c].system("planner"), MlMpc) and built[c].tube is None
    assert built["offset-free"].system("planner").problem.disturbance.basis.network_is_zero
    assert not built["ml-mpc"].system("planner").problem.disturbance.basis.network_is_zero


@pytest.fixture(scope="module")
def windy_flights(basis, metric):
    """Every configuration on 2 s of the figure-8 in the 12 m/s crosswind, RTI at 50 Hz."""
    sc = figure8(12.0, duration=2.0)
    sc = replace(sc, mpc=replace(sc.mpc, backend="rti", period=0.02))
    return {c: fly(c, sc, basis, metric) for c in BASELINES}


@pytest.mark.slow
def test_no_two_configurations_fly_the_same(windy_flights):
    for a, b in itertools.combinations(BASELINES, 2):
        gap = np.max(np.abs(windy_flights[a].result.states - windy_flights[b].result.states))
        assert gap > 1e-4, f"{a} and {b} flew the same trajectory"


@pytest.mark.slow
def test_a_steady_force_leaves_no_steady_error_with_the_pid_or_the_cancellation(basis, metric):
    """A hover in a steady 12 m/s crosswind (about 2 N): the position PD keeps the
    vehicle downwind by about F / (m K_p); integral action and the whole-force
    cancellation remove the offset (measured over the last second of 6 s: PD 16.1 cm,
    PID 0.24 cm, ml-cbac 0.02 cm)."""
    hover = Scenario(name="hover", duration=6.0, wind=WindProfile(speed=12.0),
                     reference=Figure8(centre=(0.0, 0.0, 1.0), amplitude_x=0.0,
                                       amplitude_z=0.0))
    final = {c: fly(c, hover, basis, metric).metrics["final_error"]
             for c in ("nominal", "nominal-pid", "ml-cbac")}
    assert final["nominal"] > 0.05
    assert final["nominal-pid"] < 0.01 and final["ml-cbac"] < 0.005


def test_a_cancellation_that_does_not_fit_its_planner_is_refused(basis, metric):
    from drake_mlmpc.diagrams import build_ml_mpc, build_mpc_ml_cbac
    sc = figure8(12.0, duration=1.0)
    with pytest.raises(ValueError, match="'residual' cancels what an ML-MPC's plan did not"):
        build_mpc_ml_cbac(replace(sc, cbac=CbacParams(cancellation="residual")), basis=basis,
                          metric=metric)
    with pytest.raises(ValueError, match="'whole' is for a disturbance-unaware planner"):
        build_ml_mpc(replace(sc, cbac=CbacParams(cancellation="whole")), basis=basis,
                     metric=metric)
