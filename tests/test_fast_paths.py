"""The speed-ups keep the results: the QP in OSQP's own form solves the same QPs as Drake's
OsqpSolver, single-state kinematics equal the batched ones, phi looked up equals phi
computed, the planner's state is immutable, and the fixed-step integrator flies the same
figure-8 as the error-controlled one."""

import copy
import dataclasses
import math

from dataclasses import replace

import numpy as np
import pytest

from drake_mlmpc.model import dynamics
from drake_mlmpc.learning.basis import LearnedDisturbance
from drake_mlmpc.model.params import IntegratorParams, MpcParams, QuadrotorParams, WindProfile
from drake_mlmpc.model.obstacles import Obstacle
from drake_mlmpc.planner.problem import MpcProblem, Plan
from drake_mlmpc.model.trajectories import Figure8, hermite_position
from drake_mlmpc.planner.sqp import SqpSolver
from drake_mlmpc.systems.mpc import PlannerState

PARAMS = QuadrotorParams()


def _figure8_instances(mpc, count=6):
    """(x0, reference) along the figure-8, 0.2 s apart."""
    offsets = mpc.time_step * np.arange(mpc.horizon + 1)
    out = []
    for t in 0.2 * np.arange(count):
        reference = Figure8().sample(t + offsets)
        out.append((reference[0], reference))
    return out


@pytest.mark.parametrize("other", ["drake", "condensed"])
@pytest.mark.parametrize("rti", [False, True])
@pytest.mark.parametrize("case", ["nominal", "learned", "obstacles-and-terminal-set",
                                  "weak-torque"])
def test_every_qp_interface_gives_the_same_plans(basis, case, rti, other):
    """The same warm-started sequence of QPs through OSQP's own form and through Drake's
    OsqpSolver or the condensed QP (DAQP): plans agree to polishing's accuracy (1e-12
    measured for Drake's, 1e-10 for the condensed one), including the obstacle rows, the
    terminal box and the rows of the plan's angular acceleration (binding with 0.05 N m
    of torque)."""
    mpc = MpcParams()
    disturbance, obstacles = None, ()
    params = PARAMS
    if case == "weak-torque":
        params = replace(PARAMS, max_thrust=12.0, max_torque=(0.05, 0.05, 0.05))
    if case != "nominal":
        disturbance = LearnedDisturbance(basis, np.array(basis.a_init), np.zeros(6))
    if case == "obstacles-and-terminal-set":
        mpc = MpcParams(terminal_position_tolerance=0.05, terminal_velocity_tolerance=0.1)
        obstacles = (Obstacle((0.6, 0.3, 0.0), 0.15, "cylinder"),
                     Obstacle((-0.5, -0.2, 1.0), 0.2, "sphere"))
    # A point vehicle (collision radius 0): the figure-8 passes closer to these obstacles
    # than the default body's 0.29 m, which would make the instances infeasible.
    params = replace(params, collision_radius=0.0) if obstacles else params
    problem = MpcProblem(params, mpc, disturbance, obstacles)
    problem.set_obstacle_margins(np.linspace(0.0, 0.05, mpc.horizon))
    native = SqpSolver(problem, mpc.sqp_iterations, rti=rti, qp="osqp")
    drake = SqpSolver(problem, mpc.sqp_iterations, rti=rti, qp=other)
    guesses = {"osqp": (None, None), "drake": (None, None)}
    for x0, reference in _figure8_instances(mpc):
        plans = {}
        for name, solver in (("osqp", native), ("drake", drake)):
            X0, U0 = guesses[name]
            X, U, info = solver.solve(x0, reference, X0 if X0 is not None else reference, U0)
            assert X is not None, (name, info.status)
            plans[name] = (X, U)
            guesses[name] = (np.vstack([X[2:], X[-1:], X[-1:]]), np.vstack([U[2:], U[-1:], U[-1:]]))
        np.testing.assert_allclose(plans["osqp"][1], plans["drake"][1], rtol=0, atol=1e-7)
        np.testing.assert_allclose(plans["osqp"][0], plans["drake"][0], rtol=0, atol=1e-7)
        if case == "weak-torque":
            D, limit = problem.description.rate_change_rows()
            binding = np.abs(D @ plans["osqp"][1].ravel()) / limit
            assert 0.999 < binding.max() <= 1.0 + 1e-7, binding.max()
        if case == "obstacles-and-terminal-set":
            X = plans["osqp"][0]
            assert np.all(np.abs(X[-1, 0:3] - reference[-1, 0:3]) <= 0.05 + 1e-4)
            for o in obstacles:  # the linearized rows are conservative for convex obstacles
                assert o.clearance(X[1:, 0:3]).min() >= -1e-3


def test_qp_interface_is_checked():
    problem = MpcProblem(PARAMS, MpcParams())
    with pytest.raises(ValueError, match="'cplex'"):
        SqpSolver(problem, qp="cplex")
    with pytest.raises(ValueError, match="'cplex'"):
        MpcParams(qp="cplex")


def test_single_state_kinematics_equal_the_batched_ones():
    """The math-module path for one eta against numpy's batched path."""
    rng = np.random.default_rng(3)
    etas = rng.uniform([-0.8, -0.8, -math.pi], [0.8, 0.8, math.pi], size=(50, 3))
    for fn in (dynamics.rotation, dynamics.thrust_direction, dynamics.euler_rate_matrix,
               dynamics.euler_rate_matrix_inverse, dynamics.thrust_direction_jacobian):
        batched = fn(etas)
        single = np.array([fn(eta) for eta in etas])
        np.testing.assert_allclose(single, batched, rtol=0, atol=1e-15, err_msg=fn.__name__)
    R = dynamics.rotation(etas[0])
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(dynamics.euler_rate_matrix(etas[0])
                               @ dynamics.euler_rate_matrix_inverse(etas[0]), np.eye(3),
                               atol=1e-13)



def test_single_value_shortcuts_equal_the_batched_forms():
    """The one-direction path of euler_from_thrust_direction and the one-fraction path of
    hermite_position (math-module floats) against their batched numpy forms."""
    rng = np.random.default_rng(4)
    directions = rng.normal(size=(50, 3))
    directions[:, 2] = np.abs(directions[:, 2]) + 0.2
    yaws = rng.uniform(-math.pi, math.pi, 50)
    batched = dynamics.euler_from_thrust_direction(directions, yaws)
    single = np.array([dynamics.euler_from_thrust_direction(d, y)
                       for d, y in zip(directions, yaws)])
    np.testing.assert_allclose(single, batched, rtol=0, atol=1e-14)
    p0, v0, p1, v1 = rng.normal(size=(4, 3))
    fractions = rng.uniform(0.0, 1.0, 20)
    batched = hermite_position(p0, v0, p1, v1, 0.1, fractions)
    single = np.array([hermite_position(p0, v0, p1, v1, 0.1, float(s)) for s in fractions])
    np.testing.assert_allclose(single, batched, rtol=0, atol=1e-14)

def test_cached_inertia_and_wind_direction_are_read_only():
    J = PARAMS.inertia_matrix
    assert J is PARAMS.inertia_matrix  # computed once
    np.testing.assert_allclose(PARAMS.inertia_inverse @ J, np.eye(3), atol=1e-12)
    with pytest.raises(ValueError):
        J[0, 0] = 1.0
    d = WindProfile(direction=(0.0, 3.0, 4.0)).unit_direction
    np.testing.assert_allclose(d, [0.0, 0.6, 0.8])
    with pytest.raises(ValueError):
        d[0] = 1.0


def test_recent_phi_is_the_phi_of_a_fresh_evaluation(basis):
    """A batch evaluated again is looked up: the same bits as a fresh evaluation of that
    batch, as a copy the caller may change; other batches are computed."""
    rng = np.random.default_rng(0)
    x = rng.uniform(-0.5, 0.5, (2, 9))
    x[:, 2] += 1.0
    s = np.zeros(6)
    fresh = dataclasses.replace(basis)  # its own (empty) memory
    first = fresh.evaluate(x, s)
    again = fresh.evaluate(x, s)
    np.testing.assert_array_equal(again, first)
    again[:] = 0.0  # the caller's copy
    np.testing.assert_array_equal(fresh.evaluate(x, s), first)
    # A different state or surface is a different batch.
    y = x.copy()
    y[1, 3] += 1e-3
    assert not np.array_equal(fresh.evaluate(y, s), first)
    other_surface = np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
    assert not np.array_equal(fresh.evaluate(x, other_surface), first)
    # The memory stays small whatever is evaluated.
    for k in range(40):
        fresh.evaluate(x + k, s)
    assert len(fresh._recent) <= 8


def test_plans_and_planner_state_are_immutable():
    plan = Plan.hold(np.zeros(9), PARAMS, MpcParams())
    with pytest.raises(ValueError):
        plan.states[0, 0] = 1.0
    state = PlannerState(plan)
    assert copy.deepcopy(state) is state and copy.deepcopy(plan) is plan


def test_integrator_params_are_checked():
    with pytest.raises(ValueError, match="'euler'"):
        IntegratorParams(scheme="euler")
    with pytest.raises(ValueError, match="runge_kutta2"):
        IntegratorParams(scheme="runge_kutta2", fixed_step=False)
    with pytest.raises(ValueError, match="max_step"):
        IntegratorParams(max_step=0.0)


@pytest.mark.slow
def test_fixed_step_rk2_flies_the_figure8_as_the_error_controlled_rk3(basis, metric):
    """4 s of the full method with RTI: RK2 in fixed 10 ms steps against the former
    error-controlled RK3 (1e-4): positions within 1e-3 m all along (measured 8e-5 m over the
    16 s flight against a 1e-8 reference), RMSE within 1e-4 m."""
    from drake_mlmpc.flight.runner import fly
    from drake_mlmpc.scenario.scenario import figure8
    sc = figure8(12.0, duration=4.0)
    sc = dataclasses.replace(sc, mpc=dataclasses.replace(sc.mpc, backend="rti", period=0.02))
    runs = {}
    for name, integrator in (("rk2", IntegratorParams()),
                             ("rk3", IntegratorParams("runge_kutta3", 0.01, False, 1e-4))):
        runs[name] = fly("ml-mpc", dataclasses.replace(sc, integrator=integrator), basis,
                         metric).result
    a, b = runs["rk2"], runs["rk3"]
    n = min(len(a.states), len(b.states))
    assert np.max(np.linalg.norm(a.states[:n, 0:3] - b.states[:n, 0:3], axis=1)) < 1e-3
    assert abs(a.rmse - b.rmse) < 1e-4
    assert not np.array_equal(a.states[:n], b.states[:n])  # two integrators did fly


def test_the_feature_jacobian_pulled_back_by_blocks_equals_the_full_product(basis):
    """pull_back_through_features (the blocks of d z / d x) against G @ d z / d x, and the
    planner's phi a with the dynamics' thrust direction handed in against it computed."""
    from drake_mlmpc.learning.features import (features_and_jacobian, features_and_jacobian_blocks,
                                               pull_back_through_features)
    rng = np.random.default_rng(5)
    x = rng.normal(size=(30, 9)) * 0.4
    x[:, 2] = rng.uniform(0.0, 3.0, 30)  # both sides of the clipped height
    surface = np.array([0.0, 0.0, 0.4, 0.0, 0.0, 0.0])
    z, J = features_and_jacobian(x, surface)
    z_b, dr3, slope = features_and_jacobian_blocks(x, surface)
    G = rng.normal(size=(30, 3, 7))
    np.testing.assert_array_equal(z_b, z)
    np.testing.assert_allclose(pull_back_through_features(G, dr3, slope), G @ J, rtol=0,
                               atol=1e-14)
    a = rng.normal(size=basis.h)
    kinematics = dynamics.thrust_direction_and_jacobian(x[:, 6:9])
    for given, computed in zip(basis.force_and_jacobian(x, surface, a, kinematics),
                               basis.force_and_jacobian(x, surface, a)):
        np.testing.assert_array_equal(given, computed)
    # And against finite differences of the force.
    force, jac = basis.force_and_jacobian(x, surface, a)
    eps = 1e-6
    for i in range(9):
        dx = np.zeros(9)
        dx[i] = eps
        fd = (basis.force(x + dx, surface, a) - basis.force(x - dx, surface, a)) / (2 * eps)
        near_clip = np.abs(x[:, 2] - surface[2] - 2.0) < 2 * eps
        np.testing.assert_allclose(jac[~near_clip, :, i], fd[~near_clip], atol=1e-6)
