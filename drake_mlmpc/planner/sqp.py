"""A Gauss-Newton SQP back end for the planner's problem, with a real-time-iteration mode.

The problem definition is the :class:`~drake_mlmpc.planner.problem.MpcProblem`'s: its
weights, bounds, dynamics (the batched RK4 with phi a_hat and its Jacobians) and
obstacles. Each iteration linearizes the dynamics defects and the obstacle
distances at the current iterate and solves the resulting QP. By default
(``qp="condensed"``, :class:`CondensedQp`) the states are eliminated and the dense QP
in the inputs is solved exactly by DAQP's dual active set; with ``qp="osqp"`` the QP
is set up once in OSQP's own form (:class:`OsqpQp`: the constant Hessian and one
constraint matrix of fixed sparsity whose values, bounds and linear cost are updated
in place, warm-started); with ``qp="drake"`` that QP is a MathematicalProgram built
once, its constraints updated with ``UpdateCoefficients`` and solved by Drake's
``OsqpSolver``, which re-assembles OSQP's matrices from the program at every Solve
(the cross-check of the second, and slower: ``benchmarks/peers.py`` times both).
The tracking cost is already quadratic, so the Gauss-Newton Hessian is exact
for it. The returned plan is the last QP's; its defect against the nonlinear model is
reported (and bounds success).

``rti=True`` is the real-time iteration: one QP per call, from the previous
plan shifted in time.
"""

from __future__ import annotations

import math
import time
from typing import Optional

import numpy as np
import scipy.sparse as sp
from pydrake.solvers import MathematicalProgram, OsqpSolver, SolverOptions

from ..model.dynamics import rk4_step
from ..model.params import QP_INTERFACES
from .problem import NX, NU, MpcProblem, SolveInfo


#: OSQP settings of the QP. A small rho with termination checked every 10 iterations
#: (adapting rho every 50) halves the ADMM iterations against OSQP's defaults (rho 0.1,
#: checks every 25) on this problem; polishing then recovers the exact active-set
#: solution. Two Ruiz equilibration passes instead of ten: OSQP re-equilibrates at every
#: update of the constraint matrix, i.e. at every linearization; two are faster and
#: take fewer ADMM iterations for the same polished plans (``benchmarks/peers.py``
#: and ``tests/test_mpc.py``).
DEFAULT_OSQP_OPTIONS = {"eps_abs": 1e-4, "eps_rel": 1e-4, "max_iter": 4000, "verbose": 0,
                        "rho": 0.01, "check_termination": 10, "adaptive_rho_interval": 50,
                        "polishing": 1, "scaling": 2}


class OsqpQp:
    """The SQP's QP in OSQP's own form, set up once and updated in place.

    min 1/2 z^T P z + q^T z  s.t.  l <= A z <= u, with z the decision vector of
    the :class:`~drake_mlmpc.planner.problem.ProblemDescription` and A stacked as

    * the linearized dynamics, x_{k+1} - A_k x_k - B_k u_k = c_k (N 9 rows, each
      knot's 9 x 22 block over [x_k, u_k, x_{k+1}] with the structural nonzeros of
      the step Jacobians, so the sparsity never changes);
    * one row per bounded entry of z: x_0 (set per solve), the terminal set, the
      inputs and the tilt of x_1..x_N;
    * the linearized obstacle distances, n_kj . p_k >= b_kj (3 entries a row);
    * the bound on each planned Euler rate's change between steps (the description's
      :meth:`~drake_mlmpc.planner.problem.ProblemDescription.rate_change_rows`, constant).

    P = 2 diag(w) is constant. Each iteration sets the dynamics and obstacle values
    (one ``update`` of A's values in its fixed CSC order), the bounds and q; OSQP
    warm-starts from the guess and keeps its previous dual iterate.
    """

    def __init__(self, description, weights: np.ndarray, settings: dict,
                 block_mask: Optional[np.ndarray] = None):
        import osqp
        d = description
        N, nz = d.horizon, d.size
        J = len(d.obstacles)
        # The dynamics rows keep the blocks' structural nonzeros only (``block_mask``, the
        # 9 x 22 pattern of the step Jacobians; None: dense blocks).
        mask = (np.ones((NX, 2 * NX + NU), dtype=bool) if block_mask is None
                else np.asarray(block_mask, dtype=bool))
        self._mask_rows, self._mask_cols = np.nonzero(mask)
        rows, cols = [], []
        for k in range(N):
            block = np.concatenate([d.state_columns[k], d.input_columns[k],
                                    d.state_columns[k + 1]])
            rows.append(k * NX + self._mask_rows)
            cols.append(block[self._mask_cols])
        n_dyn = N * NX
        # One row per bounded entry of z: x_0, the terminal box, the inputs and the tilt.
        box_lower, box_upper = d.variable_bounds()
        bounded = np.zeros(nz, dtype=bool)
        bounded[d.state_columns[0]] = True
        if d.has_terminal_set:
            bounded[d.state_columns[N, 0:6]] = True
        bounded |= np.isfinite(box_lower) | np.isfinite(box_upper)
        box_columns = np.flatnonzero(bounded)
        row_of = np.full(nz, -1)
        row_of[box_columns] = n_dyn + np.arange(len(box_columns))
        rows.append(row_of[box_columns])
        cols.append(box_columns)
        first_obstacle_row = n_dyn + len(box_columns)
        for k in range(N):
            for j in range(J):
                rows.append(np.full(3, first_obstacle_row + k * J + j))
                cols.append(d.state_columns[k + 1, 0:3])
        first_change_row = first_obstacle_row + N * J
        change = d.rate_change_rows()
        change_values = np.zeros(0)
        if change is not None:
            D, change_limit = change
            r, c = np.nonzero(D)
            rows.append(first_change_row + r)
            cols.append(d.input_columns.ravel()[c])
            change_values = D[r, c]
        n_obstacle_values = 3 * N * J
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        self._m = first_change_row + (0 if change is None else len(change_limit))
        n_dyn_values = N * len(self._mask_rows)
        self._values = np.zeros(len(rows))
        self._values[n_dyn_values:n_dyn_values + len(box_columns)] = 1.0
        self._dyn_slice = slice(0, n_dyn_values)
        obstacles_start = n_dyn_values + len(box_columns)
        self._obs_slice = slice(obstacles_start, obstacles_start + n_obstacle_values)
        self._values[obstacles_start + n_obstacle_values:] = change_values
        marker = sp.csc_matrix((np.arange(1, len(rows) + 1, dtype=float), (rows, cols)),
                               shape=(self._m, nz))
        self._csc_order = marker.data.astype(int) - 1
        self._indices, self._indptr = marker.indices, marker.indptr
        A = sp.csc_matrix((self._values[self._csc_order], marker.indices, marker.indptr),
                          shape=(self._m, nz))
        self._lower = np.full(self._m, -np.inf)
        self._upper = np.full(self._m, np.inf)
        self._lower[n_dyn:first_obstacle_row] = box_lower[box_columns]
        self._upper[n_dyn:first_obstacle_row] = box_upper[box_columns]
        if change is not None:
            self._lower[first_change_row:] = -change_limit
            self._upper[first_change_row:] = change_limit
        self._dyn_rows = slice(0, n_dyn)
        self._obs_rows = slice(first_obstacle_row, first_change_row)
        self._x0_rows = row_of[d.state_columns[0]]
        self._terminal_rows = row_of[d.state_columns[N, 0:6]]
        P = sp.diags(2.0 * np.asarray(weights, dtype=float), format="csc")
        self._P = P
        self._solver = osqp.OSQP()
        self._solver.setup(P, np.zeros(nz), A, np.maximum(self._lower, -1e30),
                           np.minimum(self._upper, 1e30), **settings)

    def set_cost(self, q: np.ndarray) -> None:
        self._q = np.asarray(q, dtype=float)

    def set_initial_state(self, x0: np.ndarray) -> None:
        self._lower[self._x0_rows] = x0
        self._upper[self._x0_rows] = x0

    def set_terminal_box(self, lower: np.ndarray, upper: np.ndarray) -> None:
        self._lower[self._terminal_rows] = lower
        self._upper[self._terminal_rows] = upper

    def set_dynamics(self, blocks: np.ndarray, rhs: np.ndarray) -> None:
        """``blocks`` (N, 9, 22): each knot's [-A_k, -B_k, I]; ``rhs`` (9 N): c_k."""
        self._values[self._dyn_slice] = blocks[:, self._mask_rows, self._mask_cols].ravel()
        self._lower[self._dyn_rows] = rhs
        self._upper[self._dyn_rows] = rhs

    def set_obstacles(self, normals: np.ndarray, lower: np.ndarray) -> None:
        """``normals`` (N J, 3): the rows n_kj over p_k; ``lower`` (N J): b_kj."""
        self._values[self._obs_slice] = normals.ravel()
        self._lower[self._obs_rows] = lower

    def matrices(self):
        """(P, q, A, l, u) of the QP the next :meth:`solve` hands OSQP, as scipy CSC
        matrices and arrays (infinite bounds kept): for benchmarks and checks."""
        A = sp.csc_matrix((self._values[self._csc_order], self._indices, self._indptr),
                          shape=(self._m, self._P.shape[0]))
        return self._P, self._q.copy(), A, self._lower.copy(), self._upper.copy()

    def solve(self, guess: np.ndarray):
        """(z or None, status text) from the primal guess ``guess``."""
        s = self._solver
        s.update(q=self._q, l=self._lower, u=self._upper, Ax=self._values[self._csc_order])
        s.warm_start(x=guess)
        result = s.solve(raise_error=False)
        self.info = result.info  # the last solve's OSQP info (iterations, polish status)
        status = str(result.info.status)
        if result.info.status_val != 1:  # OSQP_SOLVED (as Drake's OsqpSolver counts success)
            return None, status
        return np.array(result.x), status


class CondensedQp:
    """The same QP as :class:`OsqpQp` with the states eliminated: a dense QP in the N NU
    inputs, solved by DAQP (a dual active-set solver), with the same methods.

    The linearized dynamics x_{k+1} = A_k x_k + B_k u_k + c_k give every state as an
    affine function of the inputs, X_{1..N} = G U + g, with G block lower-triangular
    (G_{k+1} = A_k G_k, its block k being B_k) and g the free response from x_0; one
    matrix product per stage builds both. The tracking cost becomes
    1/2 U^T (G^T Q G + R) U + (G^T (Q g + q_x) + q_u)^T U, the input box stays a box
    (DAQP's simple bounds) and the tilt, terminal and obstacle rows become rows of G (the
    rate-change rows are over U already).
    What is left is N NU = 80 variables, not 269: small enough for a dense active-set
    solve, which ends on the exact active-set solution (what OSQP's polishing
    recovers). It starts cold: warm-starting from the previous solve's multipliers saves
    DAQP iterations on the obstacle courses but no measurable time (it takes 1 to 3).
    A failed solve (infeasible, or DAQP's iteration limit) returns None, as
    :class:`OsqpQp` does.
    """

    #: DAQP settings over its defaults: an iteration limit (the Hessian is positive
    #: definite, R being so, and needs no proximal regularisation).
    SETTINGS = {"iter_limit": 1000}

    def __init__(self, description, weights: np.ndarray, settings: Optional[dict] = None):
        import daqp
        self._daqp = daqp
        d = description
        N = d.horizon
        self._N, self._nz = N, d.size
        self._settings = dict(self.SETTINGS, **dict(settings or {}))
        self._xcols = d.state_columns
        self._ucols = d.input_columns.ravel()
        w = np.asarray(weights, dtype=float)
        self._q_state = 2.0 * w[d.state_columns[1:].ravel()]  # diag Q over x_1..x_N
        self._r_input = 2.0 * w[self._ucols]                    # diag R over U
        lower, upper = d.variable_bounds()
        self._u_lower = lower[self._ucols]
        self._u_upper = upper[self._ucols]
        # The state rows: every bounded entry of x_1..x_N (the tilt) and the terminal box.
        x_lower = lower[d.state_columns[1:]].copy()            # (N, NX)
        x_upper = upper[d.state_columns[1:]].copy()
        bounded = np.isfinite(x_lower) | np.isfinite(x_upper)
        if d.has_terminal_set:
            bounded[N - 1, 0:6] = True
        self._x_lower, self._x_upper = x_lower, x_upper
        self._state_rows = np.flatnonzero(bounded.ravel())     # into X_{1..N}.ravel()
        self._change = d.rate_change_rows()                     # rows over U itself, or None
        self._J = len(d.obstacles)
        self._G = np.zeros((N, NX, N * NU))
        self._g = np.zeros((N, NX))
        self._normals = None
        self._obs_lower = None
        self._x0 = np.zeros(NX)

    def set_cost(self, q: np.ndarray) -> None:
        q = np.asarray(q, dtype=float)
        self._qx = q[self._xcols[1:].ravel()]
        self._qu = q[self._ucols]

    def set_initial_state(self, x0: np.ndarray) -> None:
        self._x0 = np.asarray(x0, dtype=float).copy()

    def set_terminal_box(self, lower: np.ndarray, upper: np.ndarray) -> None:
        self._x_lower[-1, 0:6] = lower
        self._x_upper[-1, 0:6] = upper

    def set_dynamics(self, blocks: np.ndarray, rhs: np.ndarray) -> None:
        """``blocks`` (N, 9, 22): each knot's [-A_k, -B_k, I]; ``rhs`` (9 N): c_k."""
        self._A = -blocks[:, :, 0:NX]
        self._B = -blocks[:, :, NX:NX + NU]
        self._c = np.asarray(rhs, dtype=float).reshape(self._N, NX)

    def set_obstacles(self, normals: np.ndarray, lower: np.ndarray) -> None:
        """``normals`` (N J, 3): the rows n_kj over p_k; ``lower`` (N J): b_kj."""
        self._normals = np.asarray(normals, dtype=float).reshape(self._N, self._J, 3)
        self._obs_lower = np.asarray(lower, dtype=float)

    def _condense(self) -> None:
        """G and g of X_{1..N} = G U + g from the dynamics and x_0 (one product a stage)."""
        N, A, B, c = self._N, self._A, self._B, self._c
        G, g = self._G, self._g
        G[0, :, 0:NU] = B[0]
        g[0] = A[0] @ self._x0 + c[0]
        for k in range(1, N):
            n = k * NU
            G[k, :, :n] = A[k] @ G[k - 1, :, :n]
            G[k, :, n:n + NU] = B[k]
            g[k] = A[k] @ g[k - 1] + c[k]

    def dense(self):
        """(H, f, C, lower, upper) of the condensed QP min 1/2 U^T H U + f^T U subject to
        the input box (the first N NU entries of ``lower``, ``upper``) and
        lower <= C U <= upper (the rest): for benchmarks and checks."""
        self._condense()
        N = self._N
        G = self._G.reshape(N * NX, N * NU)
        g = self._g.ravel()
        Gq = G * np.sqrt(self._q_state)[:, None]
        H = Gq.T @ Gq
        H[np.diag_indices_from(H)] += self._r_input
        f = G.T @ (self._q_state * g + self._qx) + self._qu
        rows = [G[self._state_rows]]
        lo = [self._x_lower.ravel()[self._state_rows] - g[self._state_rows]]
        up = [self._x_upper.ravel()[self._state_rows] - g[self._state_rows]]
        if self._J and self._normals is not None:
            P = self._G[:, 0:3, :]                             # positions' rows (N, 3, nU)
            rows.append(np.einsum("kjc,kcu->kju", self._normals, P).reshape(-1, N * NU))
            gp = np.einsum("kjc,kc->kj", self._normals, self._g[:, 0:3]).ravel()
            lo.append(self._obs_lower - gp)
            up.append(np.full(len(gp), np.inf))
        if self._change is not None:
            D, limit = self._change
            rows.append(D)
            lo.append(-limit)
            up.append(limit)
        C = np.vstack(rows)
        lower = np.concatenate([self._u_lower] + lo)
        upper = np.concatenate([self._u_upper] + up)
        return H, f, C, lower, upper

    def solve(self, guess: np.ndarray):
        """(z or None, status text); ``guess`` is unused (a linearization's QP is solved
        exactly from its own data)."""
        H, f, C, lower, upper = self.dense()
        big = 1e30
        lower = np.maximum(lower, -big)
        upper = np.minimum(upper, big)
        U, _, exitflag, _ = self._daqp.solve(H, f, C, upper, lower, **self._settings)
        if exitflag != 1:  # 1: optimal; otherwise infeasible, unbounded or out of iterations
            return None, f"daqp exitflag {exitflag}"
        U = np.asarray(U, dtype=float)
        X = (self._G.reshape(self._N * NX, -1) @ U + self._g.ravel()).reshape(self._N, NX)
        z = np.empty(self._nz)
        z[self._xcols[0]] = self._x0
        z[self._xcols[1:].ravel()] = X.ravel()
        z[self._ucols] = U
        return z, "solved"


class DrakeQp:
    """The same QP as :class:`OsqpQp`, as a MathematicalProgram built once and solved by
    Drake's OsqpSolver (which re-assembles OSQP's matrices from the program at every Solve):
    the cross-check of :class:`OsqpQp`, with the same methods."""

    def __init__(self, description, weights: np.ndarray, settings: dict):
        d = description
        N, nz = d.horizon, d.size
        self._N, self._nz = N, nz
        qp = MathematicalProgram()
        X = qp.NewContinuousVariables(N + 1, NX, "x")
        U = qp.NewContinuousVariables(N, NU, "u")
        variables = np.concatenate([X.ravel(), U.ravel()])
        # sum w (z - target)^2: the constant Hessian as small per-knot blocks (one dense
        # nz x nz Hessian costs Drake a pass over all its entries at every Solve) and the
        # reference-dependent linear term as one linear cost, updated per solve.
        for k in range(N + 1):
            qp.AddQuadraticCost(2.0 * np.diag(d.state_weights[k]), np.zeros(NX), 0.0,
                                X[k], is_convex=True)
        for k in range(N):
            qp.AddQuadraticCost(2.0 * np.diag(d.input_weight), np.zeros(NU), 0.0, U[k],
                                is_convex=True)
        self._cost = qp.AddLinearCost(np.zeros(nz), 0.0, variables)
        # Dynamics rows: x_{k+1} - A_k x_k - B_k u_k = f(xb, ub) - A_k xb - B_k ub.
        rows, cols = [], []
        for k in range(N):
            r = k * NX + np.arange(NX)
            block = np.concatenate([d.state_columns[k], d.input_columns[k],
                                    d.state_columns[k + 1]])
            rr, cc = np.meshgrid(r, block, indexing="ij")  # row-major, as blocks.ravel()
            rows.append(rr.ravel())
            cols.append(cc.ravel())
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        # The pattern is fixed: build the CSC structure once and keep the permutation
        # that takes the blocks' values (row-major) to CSC order.
        A0 = sp.csc_matrix((np.arange(1, len(rows) + 1, dtype=float), (rows, cols)),
                           shape=(N * NX, nz))
        self._csc_order = A0.data.astype(int) - 1
        self._csc_indices, self._csc_indptr = A0.indices.copy(), A0.indptr.copy()
        self._dyn = qp.AddLinearEqualityConstraint(A0, np.zeros(N * NX), variables)
        self._initial = d.add_bounds(qp, X, U)
        self._terminal = d.add_terminal_set(qp, X)
        d.add_rate_change(qp, U)
        self._obs = None
        J = len(d.obstacles)
        if J:
            self._obs = qp.AddLinearConstraint(np.zeros((N * J, 3 * N)), np.full(N * J, -np.inf),
                                               np.full(N * J, np.inf), X[1:, 0:3].ravel())
        self._qp = qp
        # Where each of the variables sits in the program's decision vector: get_x_val()[_order]
        # is the solution in knot order, much cheaper than GetSolution.
        self._order = np.asarray(qp.FindDecisionVariableIndices(variables))
        self._solver = OsqpSolver()
        self._options = SolverOptions()
        for name, value in settings.items():
            self._options.SetOption(OsqpSolver.id(), name, value)

    def set_cost(self, q: np.ndarray) -> None:
        self._cost.evaluator().UpdateCoefficients(q, 0.0)

    def set_initial_state(self, x0: np.ndarray) -> None:
        self._initial.evaluator().set_bounds(x0, x0)

    def set_terminal_box(self, lower: np.ndarray, upper: np.ndarray) -> None:
        self._terminal.evaluator().set_bounds(lower, upper)

    def set_dynamics(self, blocks: np.ndarray, rhs: np.ndarray) -> None:
        A = sp.csc_matrix((blocks.ravel()[self._csc_order], self._csc_indices,
                           self._csc_indptr), shape=(self._N * NX, self._nz))
        self._dyn.evaluator().UpdateCoefficients(A, rhs)

    def set_obstacles(self, normals: np.ndarray, lower: np.ndarray) -> None:
        N = self._N
        J = len(normals) // N
        G = np.zeros((N, J, 3 * N))
        for k in range(N):
            G[k, :, 3 * k:3 * k + 3] = normals.reshape(N, J, 3)[k]
        self._obs.evaluator().UpdateCoefficients(G.reshape(N * J, 3 * N), lower,
                                                 np.full(N * J, np.inf))

    def solve(self, guess: np.ndarray):
        """(z in knot order or None, status text) from the primal guess ``guess``."""
        ordered = np.empty(self._nz)  # in the program's variable order
        ordered[self._order] = guess
        result = self._solver.Solve(self._qp, ordered, self._options)
        if not result.is_success():
            return None, str(result.get_solution_result())
        return result.get_x_val()[self._order], "solved"


class SqpSolver:
    """Gauss-Newton SQP on an :class:`MpcProblem` (same ``solve`` signature).

    Args:
        problem: the problem definition (weights, bounds, disturbance, obstacles).
        max_iterations: QP iterations per solve in converged mode.
        step_tolerance: stop when the largest input change of an iteration is below it.
        rti: real-time iteration: one QP per solve, except a solve without a previous plan
            (no ``guess_inputs``), which iterates up to ``max_iterations`` QPs as the
            converged mode does: there is nothing for a single iteration to refine yet.
        defect_tolerance: largest dynamics defect (of the nonlinear model, at the returned
            plan) for a converged-mode solve to count as a success; default 10 times the
            problem's ``accept_tolerance``. RTI does not check it (its single
            linearization leaves a defect of the order of the step; the next call's
            linearization starts from the nonlinear model again).
        osqp_options: OSQP settings overriding :data:`DEFAULT_OSQP_OPTIONS`.
        qp: one of :data:`QP_INTERFACES`: "condensed" (the default: the states
            eliminated, a dense QP in the inputs solved by DAQP, :class:`CondensedQp`;
            ``osqp_options`` do not apply to it), "osqp" (the QP in OSQP's own form,
            :class:`OsqpQp`) or "drake" (a MathematicalProgram solved by Drake's
            OsqpSolver, :class:`DrakeQp`): the same QPs.
    """

    def __init__(self, problem: MpcProblem, max_iterations: int = 5,
                 step_tolerance: float = 1e-3, rti: bool = False,
                 defect_tolerance: Optional[float] = None,
                 osqp_options: Optional[dict] = None, qp: str = "condensed"):
        if max_iterations < 1:
            raise ValueError(f"max_iterations must be >= 1, got {max_iterations!r}")
        if qp not in QP_INTERFACES:
            raise ValueError(f"qp must be one of {list(QP_INTERFACES)}, got {qp!r}")
        self._p = problem
        self._max_iter = 1 if rti else int(max_iterations)
        self._first_iter = int(max_iterations)
        self._tol = step_tolerance
        self.rti = rti
        d = problem.description
        self._d = d
        if defect_tolerance is None:
            defect_tolerance = 10 * d.mpc.accept_tolerance
        self.defect_tolerance = float(defect_tolerance)
        N = d.horizon
        self._N = N
        self._w = np.concatenate([d.state_weights.ravel(), np.tile(d.input_weight, N)])
        settings = dict(DEFAULT_OSQP_OPTIONS, **dict(osqp_options or {}))
        if qp == "osqp":
            self._qp = OsqpQp(d, self._w, settings, problem.dynamics_sparsity)
        elif qp == "drake":
            self._qp = DrakeQp(d, self._w, settings)
        else:
            self._qp = CondensedQp(d, self._w)

    def _rollout(self, x0: np.ndarray, U: np.ndarray) -> np.ndarray:
        X = np.zeros((self._N + 1, NX))
        X[0] = x0
        disturbance = self._p.disturbance
        step = getattr(disturbance, "step", None)  # a model that varies along the horizon
        for k in range(self._N):
            X[k + 1] = rk4_step(X[k][None], U[k][None], self._d.mpc.time_step, self._d.params,
                                step(k) if step is not None else disturbance)[0][0]
        return X

    def _linearize(self, Xb: np.ndarray, Ub: np.ndarray, margins: np.ndarray) -> None:
        """Sets the QP's dynamics rows (and obstacle rows) to their linearization at
        (Xb, Ub): x_{k+1} - A_k x_k - B_k u_k = f(xb_k, ub_k) - A_k xb_k - B_k ub_k and
        n_kj . p_k >= n_kj . o_j + r_j + e_k, n_kj the unit normal at pb_k."""
        N = self._N
        x_next, A, B = rk4_step(Xb[:-1], Ub, self._d.mpc.time_step, self._d.params,
                                self._p.disturbance)
        blocks = np.concatenate([-A, -B, np.broadcast_to(np.eye(NX), (N, NX, NX))], axis=2)
        beq = (x_next - np.einsum("kij,kj->ki", A, Xb[:-1])
               - np.einsum("kij,kj->ki", B, Ub)).ravel()
        normals = lower = None
        obstacles = self._d.obstacles
        if obstacles:
            centres = np.array([o.centre for o in obstacles])  # (J, 3)
            selectors = np.array([o.selector() for o in obstacles])
            radii = self._d.kept_radii
            d = (Xb[1:, None, 0:3] - centres[None]) * selectors[None]  # (N, J, 3)
            n = d / np.maximum(np.linalg.norm(d, axis=2), 1e-9)[..., None]
            lower = (np.einsum("kjc,jc->kj", n, centres) + radii[None]
                     + np.maximum(margins, 0.0)[:, None]).ravel()
            normals = n.reshape(-1, 3)
        self._qp.set_dynamics(blocks, beq)
        if normals is not None:
            self._qp.set_obstacles(normals, lower)

    def solve(self, x0: np.ndarray, reference: np.ndarray,
              guess_states: Optional[np.ndarray] = None,
              guess_inputs: Optional[np.ndarray] = None):
        """As :meth:`MpcProblem.solve`; never raises for a failing solve."""
        start = time.perf_counter()
        N = self._N
        x0 = np.asarray(x0, dtype=float)
        reference = np.asarray(reference, dtype=float).reshape(N + 1, NX)
        if not (np.all(np.isfinite(x0)) and np.all(np.isfinite(reference))):
            return None, None, SolveInfo(False, "non-finite input", time.perf_counter() - start,
                                         math.inf, math.inf)
        target = np.concatenate([reference.ravel(), np.tile(self._d.input_reference, N)])
        self._qp.set_cost(-2.0 * self._w * target)
        self._qp.set_initial_state(x0)
        if self._d.has_terminal_set:
            self._qp.set_terminal_box(*self._d.terminal_bounds(reference))
        Ub = (np.tile(self._d.input_reference, (N, 1)) if guess_inputs is None
              else np.array(guess_inputs, dtype=float))
        Xb = (np.array(guess_states, dtype=float) if guess_states is not None
              else self._rollout(x0, Ub))
        Xb[0] = x0
        margins = self._p.obstacle_margins
        status, iterations, step = "not run", 0, math.inf
        try:
            cap = self._first_iter if guess_inputs is None else self._max_iter
            for iterations in range(1, cap + 1):
                self._linearize(Xb, Ub, margins)
                z_qp, qp_status = self._qp.solve(np.concatenate([Xb.ravel(), Ub.ravel()]))
                if z_qp is None:
                    status = f"QP failed: {qp_status}"
                    return None, None, SolveInfo(False, status, time.perf_counter() - start,
                                                 math.inf, math.inf)
                X_new, U_new = self._d.split(z_qp)
                step = float(np.max(np.abs(U_new - Ub)))
                Ub, Xb = U_new, X_new
                status = "converged" if step < self._tol else "iteration cap"
                if step < self._tol:
                    break
        except Exception as err:  # never raise inside a simulation
            return None, None, SolveInfo(False, f"exception: {err}", time.perf_counter() - start,
                                         math.inf, math.inf)
        X = Xb
        z = np.concatenate([X.ravel(), Ub.ravel()])
        if self.rti:
            # The next call linearizes at this plan and so measures its defect; checking it
            # here would double the cost of a real-time iteration.
            defect = float("nan")
            ok = bool(np.all(np.isfinite(z)))
        else:
            defect = float(np.max(np.abs(self._p.defects(z))))
            ok = bool(np.all(np.isfinite(z))) and defect <= self.defect_tolerance
        cost = float(np.sum(self._w * (z - target) ** 2))
        return (X, Ub, SolveInfo(ok, f"sqp {status} after {iterations} QP(s), last step {step:.2e}",
                                 time.perf_counter() - start, defect, cost, iterations))
