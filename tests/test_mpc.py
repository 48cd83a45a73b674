"""The ML-MPC planner: Ipopt vs. SQP/RTI agreement, bounds, inflated obstacles, failure
handling, the use of the estimator's a_hat and a short closed loop.

Tolerances are a little above what was measured (pydrake 1.51.1, the shipped model);
each assertion says what it saw.
"""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_mlmpc.diagrams import build_ml_mpc, build_nominal_mpc
from drake_mlmpc.model.dynamics import thrust_direction
from drake_mlmpc.learning.basis import LearnedDisturbance
from drake_mlmpc.model.params import MpcParams, QuadrotorParams
from drake_mlmpc.model.obstacles import Obstacle
from drake_mlmpc.planner.problem import MpcProblem, Plan
from drake_mlmpc.model.trajectories import Figure8
from drake_mlmpc.scenario.scenario import figure8
from drake_mlmpc.flight.simulation import simulate
from drake_mlmpc.planner.sqp import SqpSolver
from drake_mlmpc.systems.mpc import SOLVER_STATS, MlMpc, NominalMpc

PARAMS = QuadrotorParams()
#: The weights the back ends' agreement below was measured at (0.5's thrust weight, 0.05):
#: how closely Ipopt at tol 1e-4, the SQP and RTI agree depends on the problem's
#: conditioning, which the weights set. The shipped weights are checked against a tightly
#: converged Ipopt in test_converged_sqp_matches_a_tightly_converged_ipopt.
MPC = MpcParams(thrust_weight=0.05)
N = MPC.horizon
FAILURES = SOLVER_STATS.index("failures")
SOLVES = SOLVER_STATS.index("solves")


def learned(basis, a=None):
    return LearnedDisturbance(basis, np.array(basis.a_init if a is None else a, dtype=float),
                              np.zeros(6))


@pytest.fixture(scope="module")
def problem(basis):
    """The ML-MPC problem (phi a_init in the prediction), no obstacles."""
    return MpcProblem(PARAMS, MPC, learned(basis))


def figure8_horizon(t0):
    return Figure8().sample(t0 + MPC.time_step * np.arange(N + 1))


def hover(z=1.0):
    x = np.zeros(9)
    x[2] = z
    return x


def max_defect(problem, X, U):
    return float(np.max(np.abs(problem.defects_and_jacobian(
        np.concatenate([X.ravel(), U.ravel()]))[0])))


# -- 1. the back ends agree ------------------------------------------------------------------

FIGURE8_TIMES = (0.5, 2.5, 4.0, 6.0)


@pytest.mark.parametrize("t0", FIGURE8_TIMES)
def test_ipopt_and_converged_sqp_give_the_same_plan(problem, t0):
    reference = figure8_horizon(t0)
    X, U, info = problem.solve(reference[0], reference, reference, None)
    Xs, Us, info_s = SqpSolver(problem).solve(reference[0], reference, reference, None)
    assert info.success, info.status
    assert info_s.success, info_s.status
    assert "converged" in info_s.status, info_s.status
    # Measured over t0 in {0.5, 1, 2.5, 4, 6}: max |dX| 6.8e-4, max |dU| 9.5e-3. The gap is
    # Ipopt's tol = 1e-4: against Ipopt at tol 1e-10 the SQP plan agrees to 2.5e-6 / 1.2e-5.
    np.testing.assert_allclose(Xs, X, rtol=0, atol=2e-3)
    np.testing.assert_allclose(Us, U, rtol=0, atol=2e-2)
    assert info_s.cost == pytest.approx(info.cost, rel=1e-3)


@pytest.mark.parametrize("mpc, atol_x, atol_u", [(MPC, 5e-5, 2e-4), (MpcParams(), 5e-4, 4e-3)],
                         ids=["measured", "shipped"])
def test_converged_sqp_matches_a_tightly_converged_ipopt(mpc, atol_x, atol_u, basis):
    tight = MpcProblem(PARAMS, dataclasses.replace(mpc, tolerance=1e-10, max_iterations=500),
                       learned(basis))
    sqp = SqpSolver(MpcProblem(PARAMS, mpc, learned(basis)))
    for t0 in (1.0, 4.0):
        reference = figure8_horizon(t0)
        X, U, info = tight.solve(reference[0], reference, reference, None)
        Xs, Us, info_s = sqp.solve(reference[0], reference, reference, None)
        assert info.success and info_s.success
        # Measured: max |dX| 2.5e-6, max |dU| 7.3e-6 (OSQP's eps 1e-4 on the last QP); with
        # the shipped thrust weight 0.01 (less penalised, a QP less well conditioned in the
        # thrust) max |dX| 2.4e-4, max |dU| 2.2e-3, the same with 5, 10 or 20 SQP iterations.
        np.testing.assert_allclose(Xs, X, rtol=0, atol=atol_x)
        np.testing.assert_allclose(Us, U, rtol=0, atol=atol_u)


@pytest.mark.parametrize("t0", FIGURE8_TIMES)
def test_rti_iterated_from_the_shifted_plan_reaches_the_converged_plan(problem, t0):
    reference = figure8_horizon(t0)
    X, U, info = problem.solve(reference[0], reference, reference, None)
    assert info.success
    plan = Plan(t0, MPC.time_step, X, U)
    t1 = t0 + MPC.period
    x1, r1 = plan.state_at(t1), figure8_horizon(t1)
    guess = plan.shifted(t1, MPC)
    X_ip, U_ip, info_ip = problem.solve(x1, r1, *guess)
    X_sq, U_sq, info_sq = SqpSolver(problem).solve(x1, r1, *guess)
    assert info_ip.success and info_sq.success
    rti = SqpSolver(problem, rti=True)
    Xr, Ur = guess
    for _ in range(3):
        Xr, Ur, info_r = rti.solve(x1, r1, Xr, Ur)
        assert info_r.success, info_r.status
        assert "after 1 QP" in info_r.status
    np.testing.assert_allclose(Xr[0], x1, rtol=0, atol=1e-9)
    # Measured after 3 calls: vs Ipopt max |dX| 3.7e-4, |dU| 4.4e-3 (one call: up to
    # 3.0e-3, 1.3e-2); vs converged SQP |dX| 8.2e-5, |dU| 7.2e-4; defect <= 2.1e-7.
    np.testing.assert_allclose(Xr, X_ip, rtol=0, atol=2e-3)
    np.testing.assert_allclose(Ur, U_ip, rtol=0, atol=2e-2)
    np.testing.assert_allclose(Xr, X_sq, rtol=0, atol=5e-4)
    np.testing.assert_allclose(Ur, U_sq, rtol=0, atol=5e-3)
    assert max_defect(problem, Xr, Ur) < 1e-5


@pytest.mark.parametrize("t0", (1.0, 4.0))
def test_rti_on_consecutive_periods_stays_near_the_converged_plan(problem, t0):
    """The real-time use: one QP per period, each from the previous RTI plan shifted."""
    reference = figure8_horizon(t0)
    X, U, info = problem.solve(reference[0], reference, reference, None)
    assert info.success
    plan = Plan(t0, MPC.time_step, X, U)
    rti = SqpSolver(problem, rti=True)
    t = t0
    for _ in range(5):
        t += MPC.period
        x, r = plan.state_at(t), figure8_horizon(t)
        guess = plan.shifted(t, MPC)
        Xr, Ur, info_r = rti.solve(x, r, *guess)
        X_ip, U_ip, info_ip = problem.solve(x, r, *guess)
        assert info_r.success and info_ip.success
        # Measured over 5 periods from t0 in {0.5, 1, 2.5, 4, 6}: max |dX| 5.9e-3,
        # max |dU| 3.9e-2, defect of the RTI plan <= 9.0e-3.
        np.testing.assert_allclose(Xr, X_ip, rtol=0, atol=1e-2)
        np.testing.assert_allclose(Ur, U_ip, rtol=0, atol=6e-2)
        assert max_defect(problem, Xr, Ur) < 2e-2
        plan = Plan(t, MPC.time_step, Xr, Ur)


# -- 2. bounds -------------------------------------------------------------------------------

STEPS = {"x+2": (2.0, 0.0, 0.0), "z+2": (0.0, 0.0, 2.0), "z-0.8": (0.0, 0.0, -0.8)}


#: The plan's collective bound: max_thrust less the rotors' thrust its share of the torque
#: takes (planner.problem.attitude_authority_bounds; 20.84 N of 25).
MAX_COLLECTIVE = MpcProblem(PARAMS, MPC).description.input_upper[0]


def assert_within_bounds(X, U, x0, atol):
    np.testing.assert_allclose(X[0], x0, rtol=0, atol=1e-9)
    assert np.all(U[:, 0] >= PARAMS.min_thrust - atol), U[:, 0].min()
    assert np.all(U[:, 0] <= MAX_COLLECTIVE + atol), U[:, 0].max()
    assert np.all(np.abs(U[:, 1:]) <= MPC.max_euler_rate + atol), np.abs(U[:, 1:]).max()
    assert np.all(np.abs(X[:, 6:8]) <= MPC.max_tilt + atol), np.abs(X[:, 6:8]).max()


@pytest.mark.parametrize("step", list(STEPS))
def test_plans_respect_the_input_and_tilt_bounds(problem, step):
    x0 = hover(1.0)
    target = x0.copy()
    target[0:3] += STEPS[step]
    reference = np.tile(target, (N + 1, 1))
    X, U, info = problem.solve(x0, reference)
    assert info.success, info.status
    # Ipopt relaxes bounds by ~1e-8 relative: measured violation <= 2.5e-7.
    assert_within_bounds(X, U, x0, 1e-6)
    # The step is demanding: the rates and tilt (x step), the max thrust (climb) or the
    # min thrust (descent) are reached.
    if step == "x+2":
        assert np.abs(U[:, 1:]).max() > MPC.max_euler_rate - 1e-3
        assert np.abs(X[:, 6:8]).max() > MPC.max_tilt - 1e-3
    elif step == "z+2":
        assert U[:, 0].max() > MAX_COLLECTIVE - 1e-3
    else:
        assert U[:, 0].min() < PARAMS.min_thrust + 1e-3
    assert np.linalg.norm(X[-1, 0:3] - target[0:3]) < 0.05

    converged = SqpSolver(problem, max_iterations=20)
    for solver in (SqpSolver(problem), converged, SqpSolver(problem, rti=True)):
        Xs, Us, info_s = solver.solve(x0, reference)
        assert Xs is not None, info_s.status
        # The QP's bounds hold for every iterate, converged or not (measured: exactly).
        assert_within_bounds(Xs, Us, x0, 1e-6)
        if not solver.rti:
            # success is exactly "the nonlinear defect is within defect_tolerance". With
            # the default 5 QPs the x step is not converged yet (defect 1.8e-2, reported
            # as a failure); with 20 it converges after 14.
            assert info_s.success == (info_s.defect <= solver.defect_tolerance)
    Xc, Uc, info_c = converged.solve(x0, reference)
    assert info_c.success, info_c.status
    assert np.linalg.norm(Xc[-1, 0:3] - target[0:3]) < 0.05


# -- 3. inflated obstacles ------------------------------------------------------------------

START = np.array([0.0, 0.0, 1.0])
GOAL = np.array([3.0, 0.0, 1.0])
# Slightly off the straight line so that the planners do not sit on a symmetric saddle.
OBSTACLES = {
    "cylinder": Obstacle((1.5, 0.05, 0.0), 0.3, "cylinder"),
    "sphere": Obstacle((1.5, 0.05, 1.0), 0.4, "sphere"),
}


def transit():
    x0 = np.zeros(9)
    x0[0:3] = START
    target = np.zeros(9)
    target[0:3] = GOAL
    return x0, np.tile(target, (N + 1, 1))


#: A point vehicle (collision radius 0): the margins' effect alone, as these numbers were
#: measured; the body's own inflation is checked in test_tube_body.py.
POINT = QuadrotorParams(collision_radius=0.0)


@pytest.fixture(scope="module", params=list(OBSTACLES))
def obstacle_problem(request, basis):
    """Solved from a cold start (no plan to shift): Ipopt takes 41-60 iterations to the
    0.3 m margin with the shipped phi (measured), past the 40 of a warm-started flight."""
    obstacle = OBSTACLES[request.param]
    return obstacle, MpcProblem(POINT, dataclasses.replace(MPC, max_iterations=100),
                                learned(basis), [obstacle])


def test_plans_keep_the_inflated_clearance(obstacle_problem):
    obstacle, problem = obstacle_problem
    x0, reference = transit()
    # The straight path from the start to the goal goes through the obstacle.
    line = START + np.linspace(0, 1, 50)[:, None] * (GOAL - START)
    assert obstacle.clearance(line).min() < -0.2
    solvers = {"ipopt": problem, "sqp": SqpSolver(problem, max_iterations=20),
               "sqp5": SqpSolver(problem), "rti": SqpSolver(problem, rti=True)}
    closest = {}
    for margin in (0.0, 0.1, 0.3):
        problem.set_obstacle_margins(np.full(N, margin))
        for name, solver in solvers.items():
            X, U, info = solver.solve(x0, reference)
            assert X is not None, (name, margin, info.status)
            clearance = obstacle.clearance(X[1:, 0:3])
            # Measured: Ipopt and converged SQP touch margin (within 1.4e-4); the 5-QP
            # SQP and RTI plans keep the linearized (tangent-plane) constraint, which is
            # conservative for a convex obstacle.
            assert np.all(clearance >= margin - 1e-3), (name, margin, clearance.min())
            if name in ("ipopt", "sqp"):
                # Converged-mode SQP needs 11-17 QPs from a cold start here (the default
                # 5 leave a defect of 1.5e-2 .. 2.9e-1 and report failure).
                assert info.success, (name, margin, info.status)
                assert np.linalg.norm(X[-1, 0:3] - GOAL) < 0.05, (name, margin, X[-1, 0:3])
                closest[name, margin] = clearance.min()
    for name in ("ipopt", "sqp"):
        # The constraint is active, and the inflation acts: margin 0 grazes the obstacle,
        # margin 0.3 keeps 0.3 m from it (measured 0.0 vs 0.3).
        assert closest[name, 0.0] < 0.02, closest
        assert closest[name, 0.3] > closest[name, 0.0] + 0.25, closest
        assert closest[name, 0.1] == pytest.approx(0.1, abs=2e-3), closest
    problem.set_obstacle_margins(np.zeros(N))


# -- 4. infeasible start inside an obstacle ---------------------------------------------------

INSIDE = np.array([1.45, 0.0, 1.0])
CYLINDER = OBSTACLES["cylinder"]
MARGIN = 0.1


def inside_start():
    x0 = np.zeros(9)
    x0[0:3] = INSIDE
    target = x0.copy()
    target[0:3] = GOAL
    return x0, np.tile(target, (N + 1, 1))


def test_solvers_report_an_infeasible_start_without_raising(basis):
    problem = MpcProblem(POINT, MPC, learned(basis), [CYLINDER])
    problem.set_obstacle_margins(np.full(N, MARGIN))
    x0, reference = inside_start()
    # Getting 0.33 m out of the inflated cylinder in 0.1 s from rest needs ~66 m/s^2.
    assert CYLINDER.clearance(x0[None, 0:3])[0] < -0.2
    for solver in (problem, SqpSolver(problem), SqpSolver(problem, rti=True),
                   SqpSolver(problem, qp="condensed"), SqpSolver(problem, rti=True, qp="condensed")):
        X, U, info = solver.solve(x0, reference)
        assert not info.success, info.status
        if X is not None:
            assert X.shape == (N + 1, 9) and U.shape == (N, 4)


def run_planner(system, context, duration=0.5):
    simulator = Simulator(system, context)
    simulator.AdvanceTo(duration)  # must not raise
    stats = system.GetOutputPort("solver_stats").Eval(context)
    desired = system.GetOutputPort("desired_state").Eval(context)
    return stats, desired


def fix_common_inputs(system, context, x0, reference):
    state = np.zeros(12)
    state[0:9] = x0
    system.GetInputPort("state").FixValue(context, state)
    system.GetInputPort("reference_horizon").FixValue(context, reference.ravel())


@pytest.mark.parametrize("backend,qp", [("ipopt", "osqp"), ("sqp", "osqp"), ("rti", "osqp"),
                                        ("rti", "condensed")])
def test_ml_mpc_counts_failures_for_a_start_inside_an_obstacle(basis, backend, qp):
    mpc = dataclasses.replace(MPC, backend=backend, qp=qp)
    planner = MlMpc(PARAMS, mpc, basis, [CYLINDER],
                    tube=lambda offsets, a, P: np.full(len(offsets), MARGIN))
    context = planner.CreateDefaultContext()
    x0, reference = inside_start()
    fix_common_inputs(planner, context, x0, reference)
    planner.GetInputPort("adaptation").FixValue(context, basis.a_init)
    planner.GetInputPort("covariance").FixValue(context, basis.p_init.ravel())
    stats, desired = run_planner(planner, context)
    assert stats[SOLVES] >= 3  # t = 0 (initialization), 0.2, 0.4
    assert stats[FAILURES] == stats[SOLVES], stats
    assert np.all(np.isfinite(desired))
    # Nothing to shift: the fallback hovers where the vehicle is.
    np.testing.assert_allclose(desired[0:3], INSIDE, atol=1e-9)
    np.testing.assert_allclose(planner.problem.obstacle_margins, MARGIN)


def test_nominal_mpc_with_obstacles_counts_failures_for_a_start_inside(basis):
    problem = MpcProblem(PARAMS, MPC, None, [CYLINDER])
    problem.set_obstacle_margins(np.full(N, MARGIN))
    planner = NominalMpc(PARAMS, MPC, problem)
    context = planner.CreateDefaultContext()
    fix_common_inputs(planner, context, *inside_start())
    stats, desired = run_planner(planner, context)
    assert stats[SOLVES] >= 3
    assert stats[FAILURES] == stats[SOLVES], stats
    assert np.all(np.isfinite(desired))


# -- 5. solver failure falls back and counts --------------------------------------------------

@pytest.mark.parametrize("backend", ["sqp", "rti"])
def test_sqp_backends_fall_back_on_a_nan_state(backend):
    mpc = dataclasses.replace(MPC, backend=backend)
    planner = NominalMpc(PARAMS, mpc)
    context = planner.CreateDefaultContext()
    state = np.zeros(12)
    state[2] = 1.0
    state[4] = np.nan
    planner.GetInputPort("state").FixValue(context, state)
    planner.GetInputPort("reference_horizon").FixValue(context, np.tile(hover(1.0), N + 1))
    stats, desired = run_planner(planner, context, duration=0.6)
    assert stats[SOLVES] >= 3
    assert stats[FAILURES] == stats[SOLVES], stats
    assert np.all(np.isfinite(desired))
    # The state is not finite: the fallback hovers at the reference.
    np.testing.assert_allclose(desired[0:3], [0.0, 0.0, 1.0], atol=1e-9)
    assert math.isinf(stats[SOLVER_STATS.index("last_defect")])


# -- 6. the estimator's a_hat and the surface reach the plan ----------------------------------

def first_plan(basis, adaptation, z=1.0, surface=None):
    planner = MlMpc(PARAMS, MPC, basis)
    context = planner.CreateDefaultContext()
    x0 = hover(z)
    fix_common_inputs(planner, context, x0, np.tile(x0, (N + 1, 1)))
    planner.GetInputPort("adaptation").FixValue(context, np.asarray(adaptation, dtype=float))
    planner.GetInputPort("covariance").FixValue(context, basis.p_init.ravel())
    if surface is not None:
        planner.GetInputPort("surface_state").FixValue(context, np.asarray(surface, dtype=float))
    Simulator(planner, context).Initialize()
    stats = planner.GetOutputPort("solver_stats").Eval(context)
    assert stats[SOLVES] == 1 and stats[FAILURES] == 0, stats
    return planner.GetOutputPort("plan").Eval(context)


def test_ml_mpc_plans_with_the_estimators_a_hat(basis):
    a_strong = 5.0 * np.asarray(basis.a_init)
    plan_zero = first_plan(basis, np.zeros(basis.h))
    plan_strong = first_plan(basis, a_strong)
    # No modelled force: the hover plan stays level.
    assert np.abs(plan_zero.states[:, 6:8]).max() < 1e-3
    # With 5 a_init the model predicts ~2.5 N sideways at hover (measured (-2.25, -0.97) N).
    X, U = plan_strong.states, plan_strong.inputs
    force = basis.force(X, np.zeros(6), a_strong)
    f_xy = force[-2, 0:2]
    assert np.linalg.norm(f_xy) > 2.0
    # The plan tilts into the force (measured roll -0.081, pitch 0.197 rad) so that the
    # thrust's horizontal part cancels it and the vehicle holds position.
    assert np.abs(X[-1, 6:8]).max() > 0.15
    thrust_xy = (U[-1, 0] * thrust_direction(X[-1, 6:9]))[0:2]
    cos = thrust_xy @ -f_xy / (np.linalg.norm(thrust_xy) * np.linalg.norm(f_xy))
    assert cos > 0.98, cos
    assert 0.8 < np.linalg.norm(thrust_xy) / np.linalg.norm(f_xy) < 1.2
    assert np.abs(X[:, 0:3] - hover(1.0)[0:3]).max() < 0.05
    # A non-finite a_hat keeps the previous one (a_init at construction).
    plan_nan = first_plan(basis, np.full(basis.h, np.nan))
    plan_init = first_plan(basis, basis.a_init)
    np.testing.assert_allclose(plan_nan.states, plan_init.states, atol=1e-12)


def test_ml_mpc_plans_with_the_surface_under_the_vehicle(basis):
    # At 0.15 m over the surface the learned ground effect lifts the vehicle: the planned
    # hover thrust drops (measured 9.28 N vs 9.73 N with the surface 3 m below).
    near = first_plan(basis, basis.a_init, z=0.15, surface=np.zeros(6))
    far = first_plan(basis, basis.a_init, z=0.15, surface=[0.0, 0.0, -3.0, 0.0, 0.0, 0.0])
    assert near.inputs[0, 0] < far.inputs[0, 0] - 0.2, (near.inputs[0, 0], far.inputs[0, 0])
    # Unconnected surface_state is the ground at rest.
    unconnected = first_plan(basis, basis.a_init, z=0.15)
    np.testing.assert_allclose(unconnected.inputs, near.inputs, atol=1e-9)


# -- 7. closed loop ---------------------------------------------------------------------------

@pytest.mark.slow
def test_closed_loop_ml_mpc_with_rti_beats_the_nominal_configuration():
    scenario = figure8(12.0, duration=3.0)
    ml = simulate(build_ml_mpc(dataclasses.replace(
        scenario, mpc=MpcParams(backend="rti", period=0.02))))
    nominal = simulate(build_nominal_mpc(scenario))
    assert ml.solves >= 140  # 3 s at 50 Hz
    assert ml.failures == 0
    assert np.all(np.isfinite(ml.states))
    # Measured: RMSE 0.024 m (max 0.055 m) vs the nominal configuration's 0.146 m.
    assert ml.rmse < 0.06, ml.rmse
    assert ml.rmse < 0.5 * nominal.rmse, (ml.rmse, nominal.rmse)
