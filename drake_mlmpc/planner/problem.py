"""The planner's optimal control problem (Problem 2 of the paper) as a MathematicalProgram.

:class:`MpcProblem` builds the program once: decision variables
X = [x_0..x_N] (reduced states) and U = [u_0..u_{N-1}], a single whole-horizon
dynamics constraint x_{k+1} = f_k(x_k, u_k) (eq. ch6_p_1) evaluated by the
batched RK4 of :mod:`drake_mlmpc.model.dynamics` with an explicit gradient sparsity
pattern, one quadratic tracking cost J (eq. ch6_8) and bounding boxes for
U (eq. ch6_p_3) and the tilt, and the bounds the rotors' torque sets on the plan's
angular motion (:func:`attitude_authority_bounds`). Each solve only updates the
initial-state bounds and the cost's linear term (the reference), and warm-starts Ipopt.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Optional

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.solvers import IpoptSolver, MathematicalProgram, SolverOptions

from ..model.dynamics import (REDUCED_INPUT_SIZE, REDUCED_STATE_SIZE, DisturbanceModel,
                              hover_input, rk4_step)
from ..model.params import MpcParams, QuadrotorParams
from ..model.trajectories import hermite_position

#: The planner's state and input sizes: the reduced model's x = [p, v, eta], u = [f_u, eta_u].
NX, NU = REDUCED_STATE_SIZE, REDUCED_INPUT_SIZE

#: Ipopt options measured to be fastest on this problem (benchmarks/planner_benchmark.py):
#: Drake's Ipopt has SPRAL and a limited-memory Hessian only. A long L-BFGS history
#: and a scaled-down objective cut the iteration count; SPRAL's default scaling and
#: node amalgamation cost more than they save on a KKT system of ~450 rows. The
#: objective's scaling is relative (:func:`ipopt_options`).
DEFAULT_IPOPT_OPTIONS = (
    ("print_level", 0),
    ("limited_memory_max_history", 50),
    ("mu_strategy", "adaptive"),
    ("nlp_scaling_method", "none"),
    ("spral_scaling", "none"),
    ("spral_nemin", 4),
)

#: Ipopt's obj_scaling_factor times the largest position weight: 0.03 was measured fastest
#: at weight 20, and the cost grows with the weight, so the scaled objective Ipopt sees
#: stays the same whatever the weights (at weight 1000, 0.0006: 380 against 530 ms per
#: solve with 0.03, which hit the iteration cap).
OBJECTIVE_SCALING_TIMES_WEIGHT = 0.6


def ipopt_options(mpc: MpcParams) -> tuple:
    """(name, value) of every Ipopt option the planner sets, in order: tol and max_iter,
    :data:`DEFAULT_IPOPT_OPTIONS`, obj_scaling_factor (:data:`OBJECTIVE_SCALING_TIMES_WEIGHT`
    over the largest position weight), then ``mpc.ipopt_options``, which override."""
    scaling = OBJECTIVE_SCALING_TIMES_WEIGHT / max(max(mpc.position_weight), 1e-9)
    return (("tol", mpc.tolerance), ("max_iter", int(mpc.max_iterations)),
            *DEFAULT_IPOPT_OPTIONS, ("obj_scaling_factor", scaling), *mpc.ipopt_options)


def attitude_authority_bounds(params: QuadrotorParams, mpc: MpcParams):
    """The bounds the vehicle's torque sets on the plan: its collective and its angular acceleration.

    Returns (largest collective thrust [N], (3,) largest change from one step to the next
    of the planned Euler rates' roll + pitch, roll - pitch and yaw [rad/s]), or
    (max_thrust, inf) with ``mpc.attitude_authority`` None.

    Problem 2's input is [f_u, eta_dot] held over each step, so the plan's angular
    acceleration is the change of eta_dot between steps over dt; the attitude loop can give
    at most tau / J of it. With share s = ``mpc.attitude_authority`` of that for the plan
    (the rest is the loop's feedback), with tau_rp the roll and pitch torque the vehicle
    gives at the hover thrust, min(max_torque_x, max_torque_y, 4 (l / sqrt 2) delta)
    (delta = the rotors' headroom min(max_thrust - m g, m g - min_thrust) / 4, each of
    four rotors in an X shifted by +-delta), and J_rp the larger of J_xx, J_yy:
    |d roll_dot| + |d pitch_dot| <= dt s tau_rp / J_rp, the rotors' diamond (an X's
    rotors give |tau_x| + |tau_y| <= 4 (l / sqrt 2) delta: half as much of each about a
    diagonal), written as |d roll_dot +- d pitch_dot| <= that; and |d yaw_dot| <= dt s
    max_torque_z / J_zz. A box on each axis instead lets the plan tilt about a diagonal
    faster than about an axis, and the plan turns its yaw to use it. The collective is
    bounded at max_thrust - 4 delta_s, leaving free the rotors' thrust the plan's share of
    roll torque needs, delta_s = s tau_rp / (4 l / sqrt 2). Near hover the Euler rates
    are the body rates (the bound ignores their coupling at a tilt). A bound the rate box
    already implies (4 and 2 max_euler_rate) is returned as inf, and the problem leaves
    its rows out."""
    if mpc.attitude_authority is None:
        return float(params.max_thrust), np.full(3, np.inf)
    share = float(mpc.attitude_authority)
    lever = 4.0 * params.arm_length / math.sqrt(2.0)  # torque per newton of every rotor's shift
    weight = params.hover_thrust
    headroom = min(params.max_thrust - weight, weight - params.min_thrust) / 4.0
    torque = min(params.max_torque[0], params.max_torque[1], lever * headroom)
    inertia = np.diagonal(params.inertia_matrix)
    change = mpc.time_step * share * np.array([torque / max(inertia[0], inertia[1])] * 2
                                              + [params.max_torque[2] / inertia[2]])
    change[change >= np.array([4.0, 4.0, 2.0]) * mpc.max_euler_rate] = np.inf
    collective = float(params.max_thrust - 4.0 * share * torque / lever)
    if not collective > weight * (1.0 + 1e-9):
        raise ValueError(
            f"attitude_authority {share!r} leaves the plan no thrust above the weight: its "
            f"collective bound {collective:.3g} N <= m g = {weight:.3g} N (max_thrust "
            f"{params.max_thrust!r} N); lower attitude_authority or raise max_thrust")
    return collective, change


@dataclass(frozen=True)
class Plan:
    """A planned trajectory in the reduced state: x_d(t_0 + k dt) and u_d on [t_k, t_{k+1}).

    Fields:
        start_time: t_0 [s].
        time_step: dt [s].
        states: (N+1, 9) planned states [p, v, eta].
        inputs: (N, 4) planned inputs [f_u, eta_u], held over each step.
        coefficients: (N, h) the learned force's coefficients a each step was predicted
            with (an ML-MPC's a_hat, or its a_dot model's a(t_k)); None: the plan predicted
            no learned force (a nominal planner's, or a hold).
    """

    start_time: float
    time_step: float
    states: np.ndarray
    inputs: np.ndarray
    coefficients: Optional[np.ndarray] = None

    def __post_init__(self):
        for name in ("states", "inputs", "coefficients"):
            if getattr(self, name) is None:
                continue
            a = np.array(getattr(self, name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        if self.coefficients is not None and (
                self.coefficients.ndim != 2 or len(self.coefficients) != len(self.inputs)):
            raise ValueError(f"coefficients must have shape (N, h) with N = "
                             f"{len(self.inputs)}, got {self.coefficients.shape}")

    def __deepcopy__(self, memo) -> "Plan":
        # Immutable (frozen, read-only arrays): Drake copies the planner's abstract state
        # at every update, and a copy of an immutable value is the value itself.
        return self

    @property
    def end_time(self) -> float:
        return self.start_time + self.time_step * len(self.inputs)

    @staticmethod
    def hold(x: np.ndarray, params: QuadrotorParams, mpc: MpcParams, t: float = 0.0) -> "Plan":
        """A plan that hovers at the position and attitude of ``x`` (9)."""
        x = np.array(x[:9], dtype=float)
        x[3:6] = 0.0
        return Plan(t, mpc.time_step, np.tile(x, (mpc.horizon + 1, 1)),
                    np.tile(hover_input(params), (mpc.horizon, 1)))

    def _locate(self, t: float):
        s = (t - self.start_time) / self.time_step
        k = min(max(math.floor(s), 0), len(self.inputs) - 1)
        tau = min(max(s - k, 0.0), 1.0)
        return k, tau

    def state_at(self, t: float) -> np.ndarray:
        """x_d(t): cubic Hermite in position (with the planned velocities as slopes),
        linear in velocity and attitude (exact for eta_dot = eta_u held); held
        constant outside the plan."""
        if t >= self.end_time:
            return self.states[-1].copy()
        k, s = self._locate(t)
        return self._interpolate(k, s)

    def _interpolate(self, k, s) -> np.ndarray:
        """state_at on step(s) k at fraction(s) s of the step (scalars or arrays)."""
        x0, x1 = self.states[k], self.states[k + 1]
        w = np.asarray(s, dtype=float)[..., None]
        out = (1 - w) * x0 + w * x1
        out[..., 0:3] = hermite_position(x0[..., 0:3], x0[..., 3:6], x1[..., 0:3], x1[..., 3:6],
                                         self.time_step, s)
        return out

    def input_at(self, t: float) -> np.ndarray:
        """u_d(t), zero-order hold over each step (the planner's model)."""
        k, _ = self._locate(t)
        return self.inputs[k].copy()

    def coefficients_at(self, t: float, h: int) -> np.ndarray:
        """a_plan(t): the coefficients the plan's step at t was predicted with (held over
        each step, as the prediction held them); zeros (h) for a plan that predicted no
        learned force."""
        if self.coefficients is None:
            return np.zeros(h)
        k, _ = self._locate(t)
        return self.coefficients[k].copy()

    def shifted(self, t: float, mpc: MpcParams) -> "tuple[np.ndarray, np.ndarray]":
        """The plan re-sampled on the grid t + k dt: the warm start of the next solve
        (:meth:`state_at` and :meth:`input_at` at each grid time, in one pass)."""
        times = t + mpc.time_step * np.arange(mpc.horizon + 1)
        s = (times - self.start_time) / self.time_step
        k = np.clip(np.floor(s), 0, len(self.inputs) - 1).astype(int)
        X = self._interpolate(k, np.clip(s - k, 0.0, 1.0))
        X[times >= self.end_time] = self.states[-1]
        return X, self.inputs[k[:-1]].copy()


@dataclass(frozen=True)
class SolveInfo:
    """What one solve did.

    Fields:
        success: the solution is used (Ipopt converged, or stopped at its
            iteration cap with a dynamics defect below ``accept_tolerance``).
        status: the solver's status text.
        solve_time: wall-clock time of the solve [s].
        defect: largest dynamics-constraint violation of the returned iterate [-].
        cost: the cost J of the returned iterate.
        evaluations: distinct points at which the solve evaluated the dynamics
            (Ipopt: its iterations plus line-search trials; SQP: its linearizations) [-].
    """

    success: bool
    status: str
    solve_time: float
    defect: float
    cost: float
    evaluations: int = 0


@dataclass(frozen=True)
class ProblemDescription:
    """Problem 2 as data, for a solver of an :class:`MpcProblem` (read-only).

    The decision vector is z = [x_0, ..., x_N, u_0, ..., u_{N-1}] (each knot's entries in
    order); ``state_columns`` and ``input_columns`` index it.

    Fields:
        params: the vehicle the planner believes in.
        mpc: the planner's settings (horizon N, time step dt, weights, bounds).
        state_weights: (N+1, 9) diagonals of Q_m at each knot (Q_N = terminal_scale Q_m last).
        input_weight: (4,) diagonal of R_m.
        input_reference: (4,) u_ref, the hover input [N, rad/s] the input cost is centred on.
        input_lower, input_upper: (4,) bounds on every u_k [N, rad/s] (eq. ch6_p_3), the
            collective's upper one :func:`attitude_authority_bounds`'.
        rate_change_limit: (3,) bounds on the change between steps of the planned Euler
            rates' roll + pitch, roll - pitch and yaw [rad/s]
            (:func:`attitude_authority_bounds`; inf: no rows).
        max_tilt: bound on the planned roll and pitch of x_1..x_N [rad].
        state_columns: (N+1, 9) where x_k's entries sit in z.
        input_columns: (N, 4) where u_k's entries sit in z.
        obstacles: the obstacles kept out of the plan (eq. ch6_p_2).
    """

    params: QuadrotorParams
    mpc: MpcParams
    state_weights: np.ndarray
    input_weight: np.ndarray
    input_reference: np.ndarray
    input_lower: np.ndarray
    input_upper: np.ndarray
    rate_change_limit: np.ndarray
    max_tilt: float
    state_columns: np.ndarray
    input_columns: np.ndarray
    obstacles: tuple

    @staticmethod
    def of(params: QuadrotorParams, mpc: MpcParams, obstacles=()) -> "ProblemDescription":
        N = mpc.horizon
        Q = np.diag(mpc.stage_weight)
        collective, rate_change = attitude_authority_bounds(params, mpc)
        arrays = dict(
            state_weights=np.vstack([np.tile(Q, (N, 1)), mpc.terminal_scale * Q]),
            input_weight=np.diag(mpc.input_weight).copy(),
            input_reference=hover_input(params),
            input_lower=np.array([params.min_thrust] + [-mpc.max_euler_rate] * 3),
            input_upper=np.array([collective] + [mpc.max_euler_rate] * 3),
            rate_change_limit=np.asarray(rate_change, dtype=float),
            state_columns=np.arange((N + 1) * NX).reshape(N + 1, NX),
            input_columns=(N + 1) * NX + np.arange(N * NU).reshape(N, NU))
        for a in arrays.values():
            a.setflags(write=False)
        return ProblemDescription(params, mpc, max_tilt=float(mpc.max_tilt),
                                  obstacles=tuple(obstacles), **arrays)

    @property
    def horizon(self) -> int:
        return self.mpc.horizon

    @property
    def kept_radii(self) -> np.ndarray:
        """(J,) r_j + R, each obstacle's radius grown by the body's (eq. ch6_p_2) [m].

        The distance each obstacle's centre keeps the plan's knots from before the tube
        inflates it further; R is the body's collision radius
        (:attr:`~drake_mlmpc.model.params.QuadrotorParams.body_radius`)."""
        return np.array([o.grown_radius(self.params.body_radius) for o in self.obstacles],
                        dtype=float)

    @property
    def size(self) -> int:
        """Length of z."""
        return (self.horizon + 1) * NX + self.horizon * NU

    def split(self, z: np.ndarray):
        """(X (N+1, 9), U (N, 4)) of the decision vector ``z``."""
        n = (self.horizon + 1) * NX
        return z[:n].reshape(self.horizon + 1, NX), z[n:].reshape(self.horizon, NU)

    def variable_bounds(self):
        """(lower (nz,), upper (nz,)): the fixed bounds on z, the input box (eq. ch6_p_3)
        on every u_k and the tilt bound on the roll and pitch of x_1..x_N; -inf/inf on
        every other entry (x_0 and the terminal set are set per solve)."""
        lower, upper = np.full(self.size, -np.inf), np.full(self.size, np.inf)
        inputs, tilt = self.input_columns.ravel(), self.state_columns[1:, 6:8].ravel()
        lower[inputs] = np.tile(self.input_lower, self.horizon)
        upper[inputs] = np.tile(self.input_upper, self.horizon)
        lower[tilt], upper[tilt] = -self.max_tilt, self.max_tilt
        return lower, upper

    def rate_change_rows(self):
        """The rows of the bounds on the planned Euler rates' change between steps
        (:func:`attitude_authority_bounds`) over the inputs: (D (m, N NU), limit (m,)) with
        -limit <= D U.ravel() <= limit, for each step k = 0..N-2 the rows d roll_dot +
        d pitch_dot, d roll_dot - d pitch_dot and d yaw_dot (those bounded); None where no
        row is bounded (or N = 1)."""
        # Each row's signs on the input's columns [f_u, roll_dot, pitch_dot, yaw_dot].
        signs = np.array([[0, 1, 1, 0], [0, 1, -1, 0], [0, 0, 0, 1]], dtype=float)
        kinds = np.flatnonzero(np.isfinite(self.rate_change_limit))
        N = self.horizon
        if not len(kinds) or N < 2:
            return None
        D = np.zeros((N - 1, len(kinds), N, NU))
        for k in range(N - 1):
            D[k, :, k + 1] = signs[kinds]
            D[k, :, k] = -signs[kinds]
        return (D.reshape((N - 1) * len(kinds), N * NU),
                np.tile(self.rate_change_limit[kinds], N - 1))

    def add_rate_change(self, prog: MathematicalProgram, U):
        """Adds :meth:`rate_change_rows` over the input variables ``U`` (N, 4); None where
        there are none."""
        rows = self.rate_change_rows()
        if rows is None:
            return None
        D, limit = rows
        return prog.AddLinearConstraint(D, -limit, limit, U.ravel())

    def add_bounds(self, prog: MathematicalProgram, X, U):
        """Adds the initial-state box (returned, for its bounds to be set per solve), the
        input bounds and the tilt bounds (:meth:`variable_bounds`) over the decision
        variables ``X``, ``U``."""
        initial = prog.AddBoundingBoxConstraint(np.zeros(NX), np.zeros(NX), X[0])
        lower, upper = self.variable_bounds()
        for columns, variables in ((self.input_columns.ravel(), U.ravel()),
                                   (self.state_columns[1:, 6:8].ravel(), X[1:, 6:8].ravel())):
            prog.AddBoundingBoxConstraint(lower[columns], upper[columns], variables)
        return initial

    @property
    def has_terminal_set(self) -> bool:
        """Whether Problem 2 carries the terminal set X_goal (eq. ocp_goal)."""
        return (math.isfinite(self.mpc.terminal_position_tolerance)
                or math.isfinite(self.mpc.terminal_velocity_tolerance))

    def add_terminal_set(self, prog: MathematicalProgram, X):
        """Adds the terminal set of eq. ocp_goal as a box on x_N's position and velocity
        (its bounds set per solve by :meth:`terminal_bounds`); None without one."""
        if not self.has_terminal_set:
            return None
        return prog.AddBoundingBoxConstraint(np.full(6, -np.inf), np.full(6, np.inf),
                                             X[self.horizon, 0:6])

    def terminal_bounds(self, reference: np.ndarray):
        """X_goal(x_r(N)) of eq. ocp_goal, the paper's ball |x_d(N) - x_r(N)| <= eps_l taken
        as a box: |p_d(N) - p_r(N)|_inf <= terminal_position_tolerance and the same on the
        velocity. Returns (lower (6,), upper (6,)) for x_N[0:6]."""
        r = np.asarray(reference, dtype=float)[self.horizon, 0:6]
        tol = np.array([self.mpc.terminal_position_tolerance] * 3
                       + [self.mpc.terminal_velocity_tolerance] * 3)
        return r - tol, r + tol


class MpcProblem:
    """Problem 2 of the paper on the reduced model, built once, solved many times.

    Args:
        params: the vehicle.
        mpc: horizon, weights, bounds and solver settings.
        disturbance: optional force model f_d(x) with its Jacobian (see
            :data:`~drake_mlmpc.model.dynamics.DisturbanceModel`); ``None`` is the
            paper's nominal planner that ignores disturbances. The ML-MPC passes a
            :class:`~drake_mlmpc.learning.LearnedDisturbance` whose a_hat and surface
            it updates before each solve.
        obstacles: obstacles kept out of the plan, |p_k - o_j| >= r_j + R + e_bar_k with R the
            body's collision radius (eq. ch6_p_2); the margins e_bar_k are set with
            :meth:`set_obstacle_margins`.
    """

    def __init__(self, params: QuadrotorParams, mpc: MpcParams,
                 disturbance: Optional[DisturbanceModel] = None, obstacles=()):
        d = ProblemDescription.of(params, mpc, obstacles)
        self._description = d
        self._params, self._mpc = params, mpc
        self.disturbance = disturbance
        self._obstacles = d.obstacles
        N = mpc.horizon
        self._N = N
        prog = MathematicalProgram()
        self._X = prog.NewContinuousVariables(N + 1, NX, "x")
        self._U = prog.NewContinuousVariables(N, NU, "u")
        self._vars = np.concatenate([self._X.ravel(), self._U.ravel()])
        nz = d.size
        self._nz = nz
        # Where each entry of z (knot by knot) sits in prog.decision_variables(): a matrix
        # variable is stored column by column there, and Drake reads an initial guess (and
        # lays out a solution) in that order.
        self._order = np.asarray(prog.FindDecisionVariableIndices(self._vars))

        # Dynamics defects d_k = x_{k+1} - f_k(x_k, u_k), one constraint over the horizon.
        # Its gradient sparsity is the union of the nonzeros of the step Jacobians at a
        # few random points (structural for the reduced model; a disturbance model
        # adds its own dependencies), so Ipopt factorizes only what is there.
        self._block_mask = self._step_jacobian_mask()
        r_loc, c_loc = np.nonzero(self._block_mask)
        rows, cols = [], []
        for k in range(N):
            block_cols = np.concatenate([d.state_columns[k], d.input_columns[k],
                                         d.state_columns[k + 1]])
            rows.append(k * NX + r_loc)
            cols.append(block_cols[c_loc])
        self._jac_rows = np.concatenate(rows)
        self._jac_cols = np.concatenate(cols)
        self._mask_rows, self._mask_cols = r_loc, c_loc
        self._prog = prog
        self._dynamics = None
        self.set_dynamics_constraint(self.evaluate_dynamics)
        self._cache_key = None
        self._cache = None
        self._evaluations = 0

        # Tracking cost J: sum_k |x_k - r_k|^2_Q + |x_N - r_N|^2_{Q_N} + sum_k |u_k - u_hover|^2_R,
        # one small quadratic cost per knot: Drake evaluates each cost's gradient with
        # AutoDiff over its own variables, so one dense horizon-wide cost would cost O(nz^3).
        R, u_ref = d.input_weight, d.input_reference
        self._state_costs = [
            prog.AddQuadraticCost(2.0 * np.diag(d.state_weights[k]), np.zeros(NX), 0.0,
                                  self._X[k], is_convex=True)
            for k in range(N + 1)]
        self._input_costs = [
            prog.AddQuadraticCost(2.0 * np.diag(R), -2.0 * R * u_ref,
                                  float(u_ref @ (R * u_ref)), self._U[k], is_convex=True)
            for k in range(N)]

        self._initial = d.add_bounds(prog, self._X, self._U)
        self._terminal = d.add_terminal_set(prog, self._X)
        d.add_rate_change(prog, self._U)

        # Obstacles inflated by the tube (eq. ch6_p_2): |S_j (p_k - o_j)| >= r_j + R + e_k (the
        # distance itself, not its square: unit gradients keep Ipopt well scaled).
        self._obstacle_constraint = None
        self._margins = np.zeros(N)
        if self._obstacles:
            positions = self._X[1:, 0:3].ravel()
            J = len(self._obstacles)
            self._obstacle_constraint = prog.AddConstraint(
                self._eval_obstacles, np.zeros(N * J), np.full(N * J, np.inf), positions,
                description="obstacles")
            self.set_obstacle_margins(np.zeros(N))

        self._solver = IpoptSolver()
        options = SolverOptions()
        sid = IpoptSolver.id()
        for name, value in ipopt_options(mpc):
            options.SetOption(sid, name, value)
        if math.isfinite(mpc.max_solve_time):
            options.SetOption(sid, "max_cpu_time", float(mpc.max_solve_time))
        self._options = options

    @property
    def description(self) -> ProblemDescription:
        """The problem as data (weights, bounds, column maps, obstacles), read-only."""
        return self._description

    @property
    def dynamics_sparsity(self) -> np.ndarray:
        """(9, 22) bool: the structural nonzeros of d d_k / d [x_k, u_k, x_{k+1}] (a copy),
        the pattern of the dynamics constraint's gradient."""
        return self._block_mask.copy()

    @property
    def obstacle_margins(self) -> np.ndarray:
        """The current inflation e_bar_k of the obstacles at knots 1..N [m] (a copy)."""
        return self._margins.copy()

    @property
    def prog(self) -> MathematicalProgram:
        return self._prog

    @property
    def obstacles(self):
        return self._obstacles

    @property
    def params(self) -> QuadrotorParams:
        """The vehicle the problem plans for."""
        return self._params

    @property
    def mpc_params(self) -> MpcParams:
        """The horizon, weights, bounds and solver settings."""
        return self._mpc

    @property
    def states(self) -> np.ndarray:
        """(N+1, 9) the decision variables X of the reduced states."""
        return self._X

    @property
    def inputs(self) -> np.ndarray:
        """(N, 4) the decision variables U of the inputs."""
        return self._U

    @property
    def decision_variables(self) -> np.ndarray:
        """The decision vector z = [X (knot by knot), U] that the dynamics constraint and
        :attr:`description` use."""
        return self._vars

    def set_dynamics_constraint(self, function=None) -> None:
        """Removes the whole-horizon dynamics constraint from the program and, with
        ``function``, adds it again as ``function`` over :attr:`decision_variables` with the
        same bounds (the defects are zero) and gradient sparsity. ``function`` is called as
        Drake calls a constraint: with floats, or with AutoDiffXd for the Jacobian
        (:meth:`evaluate_dynamics` is the problem's own; a wrapper around it can time or
        count the solver's evaluations). Without ``function`` the caller adds dynamics of its
        own (e.g. one constraint per knot)."""
        if self._dynamics is not None:
            self._prog.RemoveConstraint(self._dynamics)
            self._dynamics = None
        if function is None:
            return
        n = self._N * NX
        self._dynamics = self._prog.AddConstraint(function, np.zeros(n), np.zeros(n), self._vars,
                                                  description="dynamics")
        self._dynamics.evaluator().SetGradientSparsityPattern(
            list(zip(self._jac_rows.tolist(), self._jac_cols.tolist())))

    # -- dynamics constraint -------------------------------------------------

    def set_obstacle_margins(self, margins: np.ndarray) -> None:
        """Inflates every obstacle at knot k = 1..N by ``margins[k-1]`` (the tube e_bar)."""
        if self._obstacle_constraint is None:
            return
        margins = np.asarray(margins, dtype=float).reshape(self._N)
        self._margins = margins.copy()
        radii = self.description.kept_radii
        lb = (radii[None, :] + np.maximum(margins, 0.0)[:, None]).ravel()
        self._obstacle_constraint.evaluator().UpdateLowerBound(lb)

    def _eval_obstacles(self, p):
        autodiff = p.dtype == object
        value = ExtractValue(p).ravel() if autodiff else p
        P = value.reshape(self._N, 3)
        out = np.zeros((self._N, len(self._obstacles)))
        jac = np.zeros((self._N, len(self._obstacles), self._N, 3))
        for j, o in enumerate(self._obstacles):
            d = (P - np.asarray(o.centre)) * o.selector()
            dist = np.maximum(np.linalg.norm(d, axis=1), 1e-9)
            out[:, j] = dist
            jac[np.arange(self._N), j, np.arange(self._N), :] = d / dist[:, None]
        if not autodiff:
            return out.ravel()
        J = jac.reshape(self._N * len(self._obstacles), 3 * self._N) @ ExtractGradient(p)
        return InitializeAutoDiff(out.ravel(), J).ravel()

    def _step_jacobian_mask(self) -> np.ndarray:
        """Nonzero pattern (9 x 22) of d d_k / d [x_k, u_k, x_{k+1}].

        With a disturbance model, a dense random linear force stands in for it, so
        that the pattern covers any state dependence the model may have."""
        rng = np.random.default_rng(0)
        x = rng.uniform(-0.5, 0.5, size=(4, NX))
        x[:, 0:3] += rng.uniform(0.2, 2.0, size=(4, 3))
        u = np.column_stack([rng.uniform(5.0, 15.0, 4), rng.uniform(-0.5, 0.5, (4, 3))])
        stand_in = None
        if self.disturbance is not None:
            C = rng.uniform(0.5, 1.0, size=(3, NX))
            stand_in = lambda xs: (xs @ C.T, np.broadcast_to(C, (len(xs), 3, NX)))
        _, A, B = rk4_step(x, u, self._mpc.time_step, self._params, stand_in)
        mask = np.zeros((NX, 2 * NX + NU), dtype=bool)
        mask[:, :NX] = np.any(A != 0, axis=0)
        mask[:, NX:NX + NU] = np.any(B != 0, axis=0)
        mask[:, NX + NU:] = np.eye(NX, dtype=bool)
        return mask

    def _rollout_defects(self, z: np.ndarray):
        """Defects and the values of their Jacobian's nonzeros, cached for the last z.

        Ipopt asks for the constraint value and its Jacobian at the same point in
        separate calls; RK4 computes both at once, so the second call is free.
        """
        key = z.tobytes()
        if self._cache_key == key:
            return self._cache
        self._evaluations += 1
        N = self._N
        X, U = self._description.split(z)
        x_next, A, B = rk4_step(X[:-1], U, self._mpc.time_step, self._params, self.disturbance)
        d = (X[1:] - x_next).ravel()
        blocks = np.concatenate([-A, -B, np.broadcast_to(np.eye(NX), (N, NX, NX))], axis=2)
        values = blocks[:, self._mask_rows, self._mask_cols].ravel()
        self._cache_key, self._cache = key, (d, values)
        return d, values

    def defects(self, z: np.ndarray) -> np.ndarray:
        """Dynamics defects (9N) at the decision vector z (the cached RK4 rollout)."""
        return self._rollout_defects(np.asarray(z, dtype=float))[0].copy()

    def defects_and_jacobian(self, z: np.ndarray):
        """Dynamics defects (9N) and their dense Jacobian (9N x nz) at the decision vector z."""
        d, values = self._rollout_defects(np.asarray(z, dtype=float))
        J = np.zeros((len(d), self._nz))
        J[self._jac_rows, self._jac_cols] = values
        return d, J

    def evaluate_dynamics(self, z):
        """The dynamics constraint's function, as Drake calls it: the defects (9N) at the
        decision vector z of floats, or with their Jacobian for z of AutoDiffXd."""
        if z.dtype != object:
            return self.defects(z)
        value = ExtractValue(z).ravel()
        d, J = self.defects_and_jacobian(value)
        grad = ExtractGradient(z)
        if grad.shape != (self._nz, self._nz) or not is_identity_gradient(grad):
            J = J @ grad
        return InitializeAutoDiff(d, J).ravel()

    # -- solve ---------------------------------------------------------------
    def solve(self, x0: np.ndarray, reference: np.ndarray,
              guess_states: Optional[np.ndarray] = None,
              guess_inputs: Optional[np.ndarray] = None):
        """Solves from the reduced state ``x0`` (9) to track ``reference`` ((N+1), 9).

        Returns (states (N+1, 9), inputs (N, 4), :class:`SolveInfo`). Never raises
        for a failing solve: ``info.success`` is False instead.
        """
        N = self._N
        start = time.perf_counter()
        x0 = np.asarray(x0, dtype=float)
        reference = np.asarray(reference, dtype=float).reshape(N + 1, NX)
        if not (np.all(np.isfinite(x0)) and np.all(np.isfinite(reference))):
            return None, None, SolveInfo(False, "non-finite input", time.perf_counter() - start,
                                         math.inf, math.inf)
        self._cache_key = None  # the disturbance parameters may have changed since
        self._initial.evaluator().set_bounds(x0, x0)
        if self._terminal is not None:
            self._terminal.evaluator().set_bounds(*self._description.terminal_bounds(reference))
        for k, cost in enumerate(self._state_costs):
            w, r = self._description.state_weights[k], reference[k]
            cost.evaluator().UpdateCoefficients(2.0 * np.diag(w), -2.0 * w * r,
                                                float(r @ (w * r)), is_convex=True)
        if guess_states is None:
            guess_states = np.tile(x0, (N + 1, 1))
        if guess_inputs is None:
            guess_inputs = np.tile(hover_input(self._params), (N, 1))
        guess_states = np.array(guess_states, dtype=float)
        guess_states[0] = x0
        guess = np.empty(self._nz)  # in the program's variable order
        guess[self._order] = np.concatenate([guess_states.ravel(),
                                             np.asarray(guess_inputs, dtype=float).ravel()])
        self._evaluations = 0
        try:
            result = self._solver.Solve(self._prog, guess, self._options)
        except Exception as err:  # a solver exception never escapes a simulation
            return None, None, SolveInfo(False, f"exception: {err}", time.perf_counter() - start,
                                         math.inf, math.inf, self._evaluations)
        evaluations = self._evaluations
        z = result.get_x_val()[self._order]
        states, inputs = self._description.split(z)
        finite = bool(np.all(np.isfinite(z)))
        defect = float(np.max(np.abs(self.defects(z)))) if finite else math.inf
        status = str(result.get_solution_result())
        details = result.get_solver_details()
        status_code = getattr(details, "status", None)
        # details.status is Ipopt's SolverReturn: 0 success, 1 iteration limit (used when the
        # dynamics defect is small; Drake already counts an acceptable point as success).
        accepted = finite and (result.is_success() or
                               (status_code == 1 and defect <= self._mpc.accept_tolerance))
        info = SolveInfo(bool(accepted), f"{status} (ipopt {status_code})",
                         time.perf_counter() - start, defect, float(result.get_optimal_cost()),
                         evaluations)
        return states.copy(), inputs.copy(), info


def is_identity_gradient(M: np.ndarray) -> bool:
    """Whether the AutoDiff gradient ``M`` is the identity (Drake's, for the variables
    themselves), so that a Jacobian needs no chain rule."""
    n = M.shape[0]
    return (np.count_nonzero(M) == n and np.all(np.diagonal(M) == 1.0))
