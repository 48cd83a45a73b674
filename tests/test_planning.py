"""The planner: one solve, its constraint Jacobian, the plan interpolation and the fallback."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_mlmpc.model.dynamics import hover_input, rk4_step
from drake_mlmpc.model.params import MpcParams, QuadrotorParams
from drake_mlmpc.planner.problem import MpcProblem, Plan
from drake_mlmpc.model.trajectories import Figure8
from drake_mlmpc.systems.mpc import SOLVER_STATS, NominalMpc

PARAMS = QuadrotorParams()
MPC = MpcParams()


@pytest.fixture(scope="module")
def problem():
    return MpcProblem(PARAMS, MPC)


def hover_state(z=1.0):
    x = np.zeros(9)
    x[2] = z
    return x


def test_one_solve_from_hover_reaches_a_feasible_plan(problem):
    x0 = hover_state()
    target = hover_state(1.0)
    target[0] = 0.8  # a step of 0.8 m along x
    reference = np.tile(target, (MPC.horizon + 1, 1))
    X, U, info = problem.solve(x0, reference)
    assert info.success, info.status
    assert info.defect < 1e-6
    np.testing.assert_allclose(X[0], x0, atol=1e-9)
    # Feasible: the inputs, rolled out independently, reproduce the planned states.
    x = x0.copy()
    for k in range(MPC.horizon):
        x = rk4_step(x[None], U[k][None], MPC.time_step, PARAMS)[0][0]
        np.testing.assert_allclose(x, X[k + 1], atol=1e-5)
    assert np.all(U[:, 0] >= PARAMS.min_thrust - 1e-6)
    assert np.all(U[:, 0] <= PARAMS.max_thrust + 1e-6)
    assert np.all(np.abs(U[:, 1:]) <= MPC.max_euler_rate + 1e-6)
    assert np.all(np.abs(X[:, 6:8]) <= MPC.max_tilt + 1e-6)
    # It moves towards the target: ends within 10 cm of it, having started 0.8 m away.
    assert np.linalg.norm(X[-1, 0:3] - target[0:3]) < 0.1


def test_solve_tracks_the_figure8_reference(problem):
    times = 2.0 + MPC.time_step * np.arange(MPC.horizon + 1)
    reference = Figure8().sample(times)
    X, U, info = problem.solve(reference[0], reference, reference, None)
    assert info.success
    assert np.max(np.linalg.norm(X[:, 0:3] - reference[:, 0:3], axis=1)) < 0.05


def test_ipopt_starts_from_the_guess_it_is_given():
    """The initial guess reaches Ipopt in the program's own variable order (a matrix
    variable is stored column by column there): with no iteration allowed, Ipopt returns
    the guess itself. Passed in knot order, it came back 1.3 m and 8 N away."""
    problem = MpcProblem(PARAMS, MpcParams(ipopt_options=(("max_iter", 0),)))
    reference = Figure8().sample(2.0 + MPC.time_step * np.arange(MPC.horizon + 1))
    rng = np.random.default_rng(5)
    X = reference + 0.05 * rng.standard_normal(reference.shape)
    X[0] = reference[0]
    U = np.tile(hover_input(PARAMS), (MPC.horizon, 1)) + 0.2 * rng.standard_normal((MPC.horizon, 4))
    X2, U2, _ = problem.solve(reference[0], reference, X, U)
    np.testing.assert_allclose(X2, X, atol=1e-12)
    np.testing.assert_allclose(U2, U, atol=1e-12)


@pytest.mark.parametrize("learned", [False, True], ids=["nominal", "ml"])
def test_a_solve_warm_started_at_its_solution_returns_it_sooner(learned, basis):
    """Re-solving an instance from its own solution returns the same plan in fewer
    evaluations of the dynamics than the cold solve (measured with the shipped weights: 9
    against 24 nominal, 9 against 32 with phi a_hat; with 0.5's thrust weight 0.05, 6
    against 17 and 15 against 19; an interior-point method moves off a warm start to its
    barrier path first). With the guess scrambled into knot order, the nominal re-solve
    took 40 and ended 2.3 m from the plan."""
    from drake_mlmpc.learning import LearnedDisturbance
    disturbance = LearnedDisturbance(basis, np.array(basis.a_init), np.zeros(6)) if learned \
        else None
    problem = MpcProblem(PARAMS, MPC, disturbance)
    reference = Figure8().sample(2.0 + MPC.time_step * np.arange(MPC.horizon + 1))
    X, U, cold = problem.solve(reference[0], reference, reference, None)
    assert cold.success, cold.status
    X2, U2, warm = problem.solve(reference[0], reference, X, U)
    assert warm.success, warm.status
    np.testing.assert_allclose(X2, X, atol=5e-3)
    np.testing.assert_allclose(U2, U, atol=2e-2)
    assert warm.evaluations < cold.evaluations, (warm.evaluations, cold.evaluations)
    assert warm.evaluations <= (11 if not learned else 17)


def test_constraint_jacobian_matches_finite_differences_and_pattern(problem):
    rng = np.random.default_rng(3)
    N = MPC.horizon
    X = np.tile(hover_state(), (N + 1, 1)) + 0.1 * rng.standard_normal((N + 1, 9))
    U = np.tile(hover_input(PARAMS), (N, 1)) + 0.3 * rng.standard_normal((N, 4))
    z = np.concatenate([X.ravel(), U.ravel()])
    d, J = problem.defects_and_jacobian(z)
    h = 1e-6
    J_fd = np.zeros_like(J)
    for i in range(len(z)):
        e = np.zeros_like(z)
        e[i] = h
        J_fd[:, i] = (problem.defects_and_jacobian(z + e)[0] - problem.defects_and_jacobian(z - e)[0]) / (2 * h)
    np.testing.assert_allclose(J, J_fd, atol=1e-6)
    pattern = np.zeros(J.shape, dtype=bool)
    pattern[problem._jac_rows, problem._jac_cols] = True
    assert not np.any((np.abs(J_fd) > 1e-9) & ~pattern), "a nonzero lies outside the sparsity pattern"


def test_non_finite_state_is_a_failed_solve_not_an_exception(problem):
    x0 = hover_state()
    x0[4] = np.nan
    X, U, info = problem.solve(x0, np.tile(hover_state(), (MPC.horizon + 1, 1)))
    assert not info.success and X is None


def test_plan_interpolation():
    rng = np.random.default_rng(0)
    N, dt = 5, 0.1
    states = rng.standard_normal((N + 1, 9))
    inputs = rng.standard_normal((N, 4))
    plan = Plan(1.0, dt, states, inputs)
    for k in range(N + 1):
        np.testing.assert_allclose(plan.state_at(1.0 + k * dt), states[k], atol=1e-12)
    for k in range(N):
        np.testing.assert_allclose(plan.input_at(1.0 + (k + 0.5) * dt), inputs[k])
    # Position is Hermite: its time derivative at a knot is the planned velocity.
    t = 1.0 + 2 * dt
    h = 1e-7  # one-sided on each side: the curvature jumps at a knot
    right = (plan.state_at(t + h)[0:3] - plan.state_at(t)[0:3]) / h
    left = (plan.state_at(t)[0:3] - plan.state_at(t - h)[0:3]) / h
    np.testing.assert_allclose(right, states[2, 3:6], atol=1e-4)
    np.testing.assert_allclose(left, states[2, 3:6], atol=1e-4)
    # Outside the plan: held.
    np.testing.assert_allclose(plan.state_at(5.0), states[-1])
    np.testing.assert_allclose(plan.state_at(0.0), states[0])
    # The warm start re-samples in one pass what state_at/input_at give one time at a time,
    # off the grid and past the plan's end.
    mpc = MpcParams(horizon=N, time_step=dt)
    for t0 in (1.0, 1.13, 1.37):
        X, U = plan.shifted(t0, mpc)
        np.testing.assert_allclose(X, [plan.state_at(t0 + k * dt) for k in range(N + 1)],
                                   atol=1e-12)
        np.testing.assert_allclose(U, [plan.input_at(t0 + k * dt) for k in range(N)], atol=0)


def make_planner_context(mpc_params, state):
    planner = NominalMpc(PARAMS, mpc_params)
    context = planner.CreateDefaultContext()
    planner.GetInputPort("state").FixValue(context, state)
    reference = np.tile(hover_state(1.0), mpc_params.horizon + 1)
    planner.GetInputPort("reference_horizon").FixValue(context, reference)
    return planner, context


def test_planner_outputs_have_no_direct_feedthrough():
    planner = NominalMpc(PARAMS, MPC)
    for i in range(planner.num_input_ports()):
        for name in ("desired_state", "desired_input", "plan", "solver_stats"):
            assert not planner.HasDirectFeedthrough(i, planner.GetOutputPort(name).get_index())


def test_planner_replans_periodically_and_counts_solves():
    x = np.zeros(12)
    x[2] = 1.0
    planner, context = make_planner_context(MPC, x)
    simulator = Simulator(planner, context)
    simulator.Initialize()
    simulator.AdvanceTo(0.5)
    stats = dict(zip(SOLVER_STATS, planner.GetOutputPort("solver_stats").Eval(context)))
    assert stats["solves"] == 3  # t = 0, 0.2, 0.4
    assert stats["failures"] == 0
    plan = planner.GetOutputPort("plan").Eval(context)
    assert plan.start_time == pytest.approx(0.4)
    np.testing.assert_allclose(planner.GetOutputPort("desired_state").Eval(context),
                               plan.state_at(0.5))


def test_failed_solves_fall_back_and_are_counted():
    x = np.zeros(12)
    x[2] = 1.0
    x[3] = np.nan  # a broken measurement: every solve fails
    planner, context = make_planner_context(MPC, x)
    simulator = Simulator(planner, context)
    simulator.Initialize()
    simulator.AdvanceTo(0.5)
    stats = dict(zip(SOLVER_STATS, planner.GetOutputPort("solver_stats").Eval(context)))
    assert stats["solves"] == 3 and stats["failures"] == 3
    desired = planner.GetOutputPort("desired_state").Eval(context)
    assert np.all(np.isfinite(desired))


def test_over_time_solves_keep_the_shifted_previous_plan():
    x = np.zeros(12)
    x[2] = 1.0
    fast = MpcParams(max_solve_time=1e-6)
    planner, context = make_planner_context(fast, x)
    simulator = Simulator(planner, context)
    simulator.Initialize()
    first = planner.GetOutputPort("plan").Eval(context)
    simulator.AdvanceTo(0.5)
    stats = dict(zip(SOLVER_STATS, planner.GetOutputPort("solver_stats").Eval(context)))
    assert stats["failures"] == stats["solves"] == 3
    assert planner.GetOutputPort("plan").Eval(context).start_time == first.start_time


def test_a_plan_carries_the_coefficients_it_was_predicted_with():
    N, h = 4, 5
    states, inputs = np.zeros((N + 1, 9)), np.ones((N, 4))
    A = np.arange(N * h, dtype=float).reshape(N, h)
    plan = Plan(1.0, 0.1, states, inputs, A)
    assert not plan.coefficients.flags.writeable
    np.testing.assert_array_equal(plan.coefficients_at(1.25, h), A[2])  # held over a step
    np.testing.assert_array_equal(plan.coefficients_at(0.0, h), A[0])  # before: the first
    np.testing.assert_array_equal(plan.coefficients_at(9.0, h), A[-1])  # after: the last
    # A plan that predicted no learned force (a nominal planner's, a hold): zeros.
    np.testing.assert_array_equal(Plan(1.0, 0.1, states, inputs).coefficients_at(1.2, h),
                                  np.zeros(h))
    with pytest.raises(ValueError, match=r"coefficients must have shape \(N, h\) with N = 4"):
        Plan(1.0, 0.1, states, inputs, np.zeros((3, h)))
