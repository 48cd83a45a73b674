"""The project's planner back ends against CasADi 3.8.2 on the same optimal control problem.

    python benchmarks/peers.py [--duration 16] [--problems nominal ml] [--skip-check]

Problem 2 of the paper (the planner's problem, :class:`drake_mlmpc.planner.problem.MpcProblem`) is
transcribed in CasADi from the problem's own data (:class:`ProblemDescription`: weights,
bounds, horizon, time step, vehicle) and, for the ML problem, from the shipped network's
weights, so that both sides minimise the same function subject to the same constraints:

* decision vector: x_0..x_N (9 each: p, v, eta) and u_0..u_{N-1} (4 each: f_u, eta_u);
* dynamics defects x_{k+1} - RK4(x_k, u_k) of the reduced model, with the disturbance
  force phi(x) a_hat inside the RK4 for the ML problem;
* cost sum_k |x_k - r_k|^2_{Q_k} + sum_k |u_k - u_hover|^2_R;
* x_0 fixed, input box, roll and pitch of x_1..x_N within +-max_tilt (and the terminal
  box where the problem has one).

The run has three parts:

1. Instances: the figure-8 is flown with the project's Ipopt as
   :func:`drake_mlmpc.report.timing.planner_solve_times` does (re-planned every
   ``mpc.period``, warm-started with the previous plan shifted), recording each solve's
   x0, reference and warm start. Every solver then replays the same recorded instances
   with the same warm starts (solver-internal warm starts are each solver's own).
2. Same-problem check: at random points near the figure-8 the CasADi objective, defects
   and defect Jacobian against the project's (``defects_and_jacobian``, and the cost the
   project's Ipopt reports), then a few instances solved to a tight tolerance by both.
3. Timings: wall-clock time of each solve call (``time.perf_counter`` around it), its
   iterations, success and the returned plan's defect, per solver; the CasADi solvers are
   built once, outside the timing, and every solver gets one untimed warm-up solve.
4. The target ratios again, solve by solve: the compared solvers take turns on each
   instance (the fastest of five rounds each), and the ratio is the median of the
   per-instance ratios with a bootstrap interval. The tables time each solver's instances
   in one block, seconds apart, and a shared machine's slow phases (up to twice) then move
   the block ratios by half from run to run; taking turns cancels them.
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import math
import os
import re
import sys
import tempfile
import time
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence

import numpy as np

try:
    import casadi as ca
except ImportError:  # the module stays importable; main() says what to install
    ca = None

from drake_mlmpc.learning.features import MAX_HEIGHT
from drake_mlmpc.model.params import MpcParams, QuadrotorParams
from drake_mlmpc.planner.problem import NU, NX, MpcProblem, ipopt_options
from drake_mlmpc.model.trajectories import Figure8
from drake_mlmpc.planner.sqp import SqpSolver

PROBLEMS = ("nominal", "ml")

MISSING_CASADI = ("benchmarks/peers.py needs CasADi 3.8.2: pip install -e '.[bench]' "
                  "(or pip install casadi==3.8.2)")


# -- problems and instances -------------------------------------------------------------

def build_problem(name: str, params: QuadrotorParams = QuadrotorParams(),
                  mpc: MpcParams = MpcParams()):
    """The project's problem ``name`` ("nominal": no disturbance model; "ml": phi(x) a_hat
    with the shipped model and a_hat = a_init over a flat ground). Returns
    (MpcProblem, basis or None, a_hat or None, surface or None)."""
    if name == "nominal":
        return MpcProblem(params, mpc, None), None, None, None
    if name != "ml":
        raise ValueError(f"problem must be one of {PROBLEMS}, got {name!r}")
    from drake_mlmpc.learning import LearnedDisturbance, load_shipped_model
    basis = load_shipped_model()
    a_hat, surface = np.array(basis.a_init, dtype=float), np.zeros(6)
    problem = MpcProblem(params, mpc, LearnedDisturbance(basis, a_hat.copy(), surface.copy()))
    return problem, basis, a_hat, surface


@dataclass(frozen=True)
class Instance:
    """One solve of the closed loop: from ``x0`` (9) track ``reference`` (N+1, 9), warm
    started with ``guess_states`` (N+1, 9) and ``guess_inputs`` (N, 4; None for the first
    solve, which starts from hover as the project's solvers do)."""

    time: float
    x0: np.ndarray
    reference: np.ndarray
    guess_states: np.ndarray
    guess_inputs: Optional[np.ndarray]


def record_instances(problem: MpcProblem, duration: float = 16.0,
                     trajectory=None) -> List[Instance]:
    """Flies ``trajectory`` (default the figure-8) with ``problem.solve`` as
    :func:`drake_mlmpc.report.timing.planner_solve_times` does and records every solve.

    Every ``mpc.period`` the problem is solved from the state the previous plan predicts
    at that time (the first from the reference), with the reference sampled over the
    horizon; the warm start is the previous plan shifted by period / dt knots (the
    reference for the first solve)."""
    trajectory = trajectory or Figure8()
    mpc = problem.description.mpc
    offsets = mpc.time_step * np.arange(mpc.horizon + 1)
    shift = int(round(mpc.period / mpc.time_step))
    instances = []
    X = U = None
    x0 = trajectory.sample(0.0)[0]
    for t in np.arange(0.0, duration, mpc.period):
        reference = trajectory.sample(t + offsets)
        guess_states = X if X is not None else reference
        instances.append(Instance(float(t), np.array(x0), reference, np.array(guess_states),
                                  None if U is None else np.array(U)))
        Xn, Un, _ = problem.solve(x0, reference, guess_states, U)
        if Xn is None:
            continue
        X = np.vstack([Xn[shift:], np.repeat(Xn[-1:], shift, axis=0)])
        U = np.vstack([Un[shift:], np.repeat(Un[-1:], shift, axis=0)])
        x0 = X[0]
    return instances


def description_objective(description, z: np.ndarray, reference: np.ndarray) -> float:
    """The cost of Problem 2 as the :class:`ProblemDescription` defines it:
    sum_k w_k (x_k - r_k)^2 + sum_k R (u_k - u_ref)^2 (what MpcProblem's quadratic costs
    encode: AddQuadraticCost(2 diag(w), -2 w r, r w r))."""
    X, U = description.split(np.asarray(z, dtype=float))
    return float(np.sum(description.state_weights * (X - reference) ** 2)
                 + np.sum(description.input_weight * (U - description.input_reference) ** 2))


# -- the CasADi transcription -----------------------------------------------------------

class CasadiOcp:
    """Problem 2 as a CasADi NLP, in the stage-wise variable order fatrop needs.

    The NLP's variables are w = [x_0, u_0, x_1, u_1, ..., x_{N-1}, u_{N-1}, x_N] (``perm``
    maps the project's z to it: w = z[perm]); its parameter p is the reference (N+1, 9)
    flattened; its constraints g are the defects x_{k+1} - F(x_k, u_k) in the project's
    row order (stage by stage), all equalities; x_0, the inputs, the tilt and the terminal
    box are simple bounds (:meth:`bounds`).

    Attributes:
        nlp: the NLP dict {"x", "p", "f", "g"} (MX) for ``casadi.nlpsol``.
        step: F(x, u), the RK4 step as a CasADi Function.
        perm: (nz,) w = z[perm].
        expand: whether solvers should expand the NLP to SX (True for the nominal model,
            whose step is a few hundred scalar operations; False with the network, whose
            dense layers evaluate faster as matrix operations in MX).
        equality: (9N,) all True, for fatrop's structure detection.
    """

    def __init__(self, description, basis=None, a_hat=None, surface=None):
        if ca is None:
            raise ImportError(MISSING_CASADI)
        d = description
        if d.obstacles:
            raise ValueError("the CasADi transcription covers Problem 2 without obstacles")
        self.description = d
        N = d.horizon
        self.N, self.nz = N, d.size
        self.perm = np.concatenate(
            [np.concatenate([d.state_columns[k], d.input_columns[k]]) for k in range(N)]
            + [d.state_columns[N]])
        self.expand = basis is None
        self.step = _rk4_function(d.params, d.mpc.time_step, basis, a_hat, surface)

        w = ca.MX.sym("w", self.nz)
        p = ca.MX.sym("r", NX * (N + 1))
        stride = NX + NU
        X = [w[stride * k:stride * k + NX] for k in range(N + 1)]
        U = [w[stride * k + NX:stride * (k + 1)] for k in range(N)]
        X_next = self.step.map(N)(ca.horzcat(*X[:-1]), ca.horzcat(*U))
        g = ca.vertcat(*[X[k + 1] - X_next[:, k] for k in range(N)])
        f = 0
        for k in range(N + 1):
            f += ca.sum1(ca.DM(d.state_weights[k]) * (X[k] - p[NX * k:NX * (k + 1)]) ** 2)
        u_ref = ca.DM(d.input_reference)
        for k in range(N):
            f += ca.sum1(ca.DM(d.input_weight) * (U[k] - u_ref) ** 2)
        self.nlp = {"x": w, "p": p, "f": f, "g": g}
        self.equality = [True] * (NX * N)
        self._f = ca.Function("objective", [w, p], [f])
        self._g = ca.Function("defects", [w], [g])
        self._jac = ca.Function("defects_jacobian", [w], [g, ca.jacobian(g, w)])

        lower, upper = np.full(self.nz, -np.inf), np.full(self.nz, np.inf)
        for k in range(N):
            lower[d.input_columns[k]], upper[d.input_columns[k]] = d.input_lower, d.input_upper
        tilt = d.state_columns[1:, 6:8].ravel()
        lower[tilt], upper[tilt] = -d.max_tilt, d.max_tilt
        self._lower, self._upper = lower, upper

    def gauss_newton_hessian(self):
        """The Gauss-Newton Hessian of the Lagrangian, lam_f * d^2 f / dw^2 (constant: the
        cost is quadratic; the constraints' curvature left out), as a Function with
        sqpmethod's ``hess_lag`` signature (x, p, lam_f, lam_g) -> hess_gamma_x_x."""
        w, p = self.nlp["x"], self.nlp["p"]
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", NX * self.N)
        H = lam_f * ca.hessian(self.nlp["f"], w)[0]
        return ca.Function("nlp_hess_l", [w, p, lam_f, lam_g], [H],
                           ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])

    # The project's z <-> the NLP's w.
    def to_w(self, z: np.ndarray) -> np.ndarray:
        return np.asarray(z, dtype=float)[self.perm]

    def to_z(self, w: np.ndarray) -> np.ndarray:
        z = np.empty(self.nz)
        z[self.perm] = np.asarray(w, dtype=float).ravel()
        return z

    def bounds(self, x0: np.ndarray, reference: np.ndarray):
        """(lbx, ubx) in w order: x_0 = ``x0``, the input and tilt boxes, and the
        terminal box around ``reference``'s last knot where the problem has one."""
        d = self.description
        lower, upper = self._lower.copy(), self._upper.copy()
        lower[d.state_columns[0]] = upper[d.state_columns[0]] = x0
        if d.has_terminal_set:
            lo, hi = d.terminal_bounds(reference)
            lower[d.state_columns[d.horizon, 0:6]] = lo
            upper[d.state_columns[d.horizon, 0:6]] = hi
        return lower[self.perm], upper[self.perm]

    # Evaluations in the project's z order, for the same-problem check.
    def objective(self, z: np.ndarray, reference: np.ndarray) -> float:
        return float(self._f(self.to_w(z), np.asarray(reference, dtype=float).ravel()))

    def defects(self, z: np.ndarray) -> np.ndarray:
        return np.array(self._g(self.to_w(z))).ravel()

    def defects_and_jacobian(self, z: np.ndarray):
        """Defects (9N) and their dense Jacobian (9N x nz), columns in z order."""
        g, J = self._jac(self.to_w(z))
        Jz = np.zeros((NX * self.N, self.nz))
        Jz[:, self.perm] = np.array(ca.densify(J))
        return np.array(g).ravel(), Jz


def casadi_problem(description, basis=None, a_hat=None, surface=None) -> CasadiOcp:
    """The CasADi NLP of ``description`` (an MpcProblem's :class:`ProblemDescription`),
    with the disturbance force phi(x) a_hat of ``basis`` (a DisturbanceBasis; None: the
    nominal model) over ``surface`` (6,; default flat ground at z = 0)."""
    return CasadiOcp(description, basis, a_hat, surface)


def _network_function(basis, a_hat, surface):
    """f_d(x) = phi(x) a_hat as a CasADi Function of the features (7,) -> force (3,), MX.

    phi = [N(z) reshaped to 3 x h_net | I_3] (drake_mlmpc.learning.basis), N the ReLU MLP
    of the basis' weights and biases; a_hat is folded into the last layer as
    ``DisturbanceBasis.force_and_jacobian`` does, so the network has 3 outputs."""
    a = np.asarray(a_hat, dtype=float)
    h_net = basis.h_net
    W_last = basis.weights[-1].reshape(3, h_net, -1)
    b_last = basis.biases[-1].reshape(3, h_net)
    W_out = np.einsum("ijn,j->in", W_last, a[:h_net])
    b_out = b_last @ a[:h_net] + a[h_net:]
    z = ca.MX.sym("z", len(basis.weights[0][0]))
    act = z
    for W, b in zip(basis.weights[:-1], basis.biases[:-1]):
        act = ca.fmax(ca.mtimes(ca.DM(W), act) + ca.DM(b), 0.0)
    force = ca.mtimes(ca.DM(W_out), act) + ca.DM(b_out)
    return ca.Function("phi_a", [z], [force])


def _rk4_function(params: QuadrotorParams, dt: float, basis=None, a_hat=None, surface=None):
    """F(x, u): one RK4 step of the reduced model with u held (drake_mlmpc.model.dynamics.rk4_step),
    x_dot = [v, R(eta) e3 f_u / m + f_d(x) / m - g e3, eta_u]; SX without a disturbance
    model, MX with the network (its dense layers as matrix products)."""
    m, gravity = params.mass, params.gravity
    network = None
    surface_z = 0.0
    if basis is not None:
        network = _network_function(basis, a_hat, surface)
        surface_z = 0.0 if surface is None else float(np.asarray(surface)[2])
    Sym = ca.SX if network is None else ca.MX

    def rhs(x, u):
        v, eta = x[3:6], x[6:9]
        cr, sr = ca.cos(eta[0]), ca.sin(eta[0])
        cp, sp = ca.cos(eta[1]), ca.sin(eta[1])
        cy, sy = ca.cos(eta[2]), ca.sin(eta[2])
        r3 = ca.vertcat(cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr)
        acc = r3 / m * u[0] - ca.DM([0.0, 0.0, gravity])
        if network is not None:
            features = ca.vertcat(v, r3, ca.fmin(x[2] - surface_z, MAX_HEIGHT))
            acc = acc + network(features) / m
        return ca.vertcat(v, acc, u[1:4])

    x, u = Sym.sym("x", NX), Sym.sym("u", NU)
    k1 = rhs(x, u)
    k2 = rhs(x + 0.5 * dt * k1, u)
    k3 = rhs(x + 0.5 * dt * k2, u)
    k4 = rhs(x + dt * k3, u)
    return ca.Function("F", [x, u], [x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)])


# -- solvers ----------------------------------------------------------------------------

@dataclass
class SolveRecord:
    """One timed solve: wall time [s], iterations, success, the plan z (project order),
    its largest dynamics defect and its cost (description objective), and CasADi's own
    timing split where there is one."""

    time: float
    iterations: float
    success: bool
    z: Optional[np.ndarray]
    defect: float
    cost: float
    split: Optional[Dict[str, float]] = None


def _ipopt_termination(mpc: MpcParams) -> dict:
    """Ipopt's termination options as the project's Ipopt runs them (Drake sets only what
    the project passes: tol and max_iter; the rest are Ipopt's defaults)."""
    return {"ipopt.tol": float(mpc.tolerance), "ipopt.max_iter": int(mpc.max_iterations)}


def casadi_solver_specs(mpc: MpcParams, ocp: CasadiOcp) -> Dict[str, tuple]:
    """The CasADi solvers compared: name -> (plugin, options). All warm-started from the
    same guess with zero multipliers; termination as the project's Ipopt where the solver
    has the same notion (tol, max_iter)."""
    common = {"print_time": False, "record_time": True, "expand": ocp.expand,
              "error_on_fail": False}
    ipopt_common = dict(common, **{"ipopt.print_level": 0, "ipopt.sb": "yes",
                                   "ipopt.linear_solver": "mumps"}, **_ipopt_termination(mpc))
    exact = dict(ipopt_common, **{"ipopt.hessian_approximation": "exact"})
    # The project's options (planning.ipopt_options) where they apply: the SPRAL ones do
    # not (MUMPS), print_level, tol and max_iter are set above.
    project = dict(ipopt_common, **{"ipopt.hessian_approximation": "limited-memory"})
    for name, value in ipopt_options(mpc):
        if not name.startswith("spral") and name not in ("print_level", "tol", "max_iter"):
            project[f"ipopt.{name}"] = value
    fatrop = dict(common, structure_detection="auto", equality=ocp.equality,
                  fatrop={"print_level": 0, "tol": float(mpc.tolerance),
                          "max_iter": int(mpc.max_iterations)})
    sqp = dict(common, qpsol="qrqp", hessian_approximation="exact",
               max_iter=int(mpc.max_iterations), tol_pr=float(mpc.tolerance),
               tol_du=float(mpc.tolerance), print_header=False, print_iteration=False,
               print_status=False,
               qpsol_options={"print_iter": False, "print_header": False,
                              "print_info": False, "error_on_fail": False})
    # Gauss-Newton: the cost's (constant) Hessian only, the project SQP's model of the
    # problem, through sqpmethod's hess_lag option (fatrop has no such option).
    gauss_newton = dict(sqp, hess_lag=ocp.gauss_newton_hessian())
    return {"CasADi Ipopt, exact Hessian": ("ipopt", exact),
            "CasADi Ipopt, project options": ("ipopt", project),
            "CasADi fatrop, exact Hessian": ("fatrop", fatrop),
            "CasADi sqpmethod (qrqp), exact Hessian": ("sqpmethod", sqp),
            "CasADi sqpmethod (qrqp), Gauss-Newton": ("sqpmethod", gauss_newton)}


class CasadiSolver:
    """A CasADi nlpsol on a :class:`CasadiOcp`, built once, with the project's ``solve``
    arguments (x0, reference, guess_states, guess_inputs)."""

    def __init__(self, ocp: CasadiOcp, plugin: str, options: dict, name: str = "solver"):
        self.ocp, self.plugin = ocp, plugin
        self.solver = ca.nlpsol(_function_name(name), plugin, ocp.nlp, options)
        ng = NX * ocp.N
        self._zeros_x, self._zeros_g = np.zeros(ocp.nz), np.zeros(ng)
        self._hover = np.asarray(ocp.description.input_reference, dtype=float)

    def arguments(self, x0, reference, guess_states, guess_inputs) -> dict:
        """The nlpsol call's arguments for one instance (outside the timing)."""
        N = self.ocp.N
        X = np.array(guess_states, dtype=float)
        X[0] = x0
        U = (np.tile(self._hover, (N, 1)) if guess_inputs is None
             else np.asarray(guess_inputs, dtype=float))
        lbx, ubx = self.ocp.bounds(x0, reference)
        return dict(x0=self.ocp.to_w(np.concatenate([X.ravel(), U.ravel()])),
                    p=np.asarray(reference, dtype=float).ravel(), lbx=lbx, ubx=ubx,
                    lbg=self._zeros_g, ubg=self._zeros_g, lam_x0=self._zeros_x,
                    lam_g0=self._zeros_g)

    def solve_timed(self, arguments: dict):
        """(z, wall time [s], stats) of one call."""
        start = time.perf_counter()
        sol = self.solver(**arguments)
        elapsed = time.perf_counter() - start
        return self.ocp.to_z(np.array(sol["x"]).ravel()), elapsed, self.solver.stats()


def _function_name(label: str) -> str:
    """A valid CasADi Function name for a solver label ("CasADi Ipopt, exact Hessian" ->
    "CasADi_Ipopt_exact_Hessian")."""
    return re.sub(r"_+", "_", re.sub(r"[^A-Za-z0-9]", "_", label)).strip("_") or "solver"


def _split(stats: dict) -> Dict[str, float]:
    """CasADi's own timing: its total wall time and the part spent evaluating the NLP's
    functions (f, g, their derivatives, the Hessian) [s]."""
    functions = sum(v for k, v in stats.items()
                    if k.startswith("t_wall_nlp_") or k == "t_wall_callback_fun")
    return {"total": float(stats.get("t_wall_total", float("nan"))), "functions": functions}


def _accepted(success: bool, status: str, defect: float, mpc: MpcParams) -> bool:
    """The project's acceptance rule: converged, or stopped at the iteration cap with a
    defect below accept_tolerance."""
    if success:
        return True
    capped = "maximum_iter" in status.lower() or "max_iter" in status.lower()
    return capped and defect <= mpc.accept_tolerance


def run_casadi(solver: CasadiSolver, problem: MpcProblem,
               instances: Sequence[Instance]) -> List[SolveRecord]:
    """Replays ``instances`` with a CasADi solver (one untimed warm-up solve first)."""
    d, mpc = problem.description, problem.description.mpc
    args = [solver.arguments(i.x0, i.reference, i.guess_states, i.guess_inputs)
            for i in instances]
    solver.solve_timed(args[0])
    records = []
    for instance, a in zip(instances, args):
        z, elapsed, stats = solver.solve_timed(a)
        finite = bool(np.all(np.isfinite(z)))
        defect = float(np.max(np.abs(problem.defects(z)))) if finite else math.inf
        status = str(stats.get("return_status", ""))
        ok = finite and _accepted(bool(stats.get("success", False)), status, defect, mpc)
        records.append(SolveRecord(elapsed, float(stats.get("iter_count", -1)), ok, z, defect,
                                   description_objective(d, z, instance.reference)
                                   if finite else math.inf, _split(stats)))
    return records


def run_project(solver, problem: MpcProblem, instances: Sequence[Instance],
                iterations: Optional[Sequence[float]] = None) -> List[SolveRecord]:
    """Replays ``instances`` with a project back end (``MpcProblem`` or ``SqpSolver``), one
    untimed warm-up solve first. Iterations: ``iterations`` where given (Ipopt's, from an
    untimed pass), else the solve's ``evaluations`` (the SQP's QPs)."""
    d = problem.description
    first = instances[0]
    solver.solve(first.x0, first.reference, first.guess_states, first.guess_inputs)
    records = []
    for n, i in enumerate(instances):
        start = time.perf_counter()
        X, U, info = solver.solve(i.x0, i.reference, i.guess_states, i.guess_inputs)
        elapsed = time.perf_counter() - start
        z = None if X is None else np.concatenate([X.ravel(), U.ravel()])
        defect = math.inf if z is None else float(np.max(np.abs(problem.defects(z))))
        cost = math.inf if z is None else description_objective(d, z, i.reference)
        it = iterations[n] if iterations is not None else info.evaluations
        records.append(SolveRecord(elapsed, float(it), bool(info.success), z, defect, cost))
    return records


def ipopt_iterations(name: str, params: QuadrotorParams, mpc: MpcParams,
                     instances: Sequence[Instance]) -> List[int]:
    """The project's Ipopt iterations per instance, read from Ipopt's output file in a
    separate, untimed pass (as ``planner_solve_times(count_iterations=True)`` does)."""
    log = os.path.join(tempfile.mkdtemp(prefix="ipopt-"), "ipopt.txt")
    logged = dataclasses.replace(mpc, ipopt_options=mpc.ipopt_options + (
        ("output_file", log), ("file_print_level", 3)))
    problem = build_problem(name, params, logged)[0]
    counts = []
    for i in instances:
        problem.solve(i.x0, i.reference, i.guess_states, i.guess_inputs)
        with open(log) as f:
            found = re.findall(r"Number of Iterations\.*:\s*(\d+)", f.read())
        counts.append(int(found[-1]) if found else -1)
    return counts


# -- the same-problem check -------------------------------------------------------------

def random_points(description, count: int = 20, seed: int = 0,
                  trajectory=None) -> List[tuple]:
    """``count`` (z, reference) pairs: states near the figure-8 reference of a random time
    (and a few lifted above the features' height clip), inputs near hover within bounds."""
    rng = np.random.default_rng(seed)
    trajectory = trajectory or Figure8()
    d = description
    N, dt = d.horizon, d.mpc.time_step
    points = []
    for n in range(count):
        reference = trajectory.sample(rng.uniform(0.0, 8.0) + dt * np.arange(N + 1))
        X = reference + np.concatenate([rng.normal(0.0, 0.1, (N + 1, 3)),
                                        rng.normal(0.0, 0.3, (N + 1, 3)),
                                        rng.normal(0.0, 0.1, (N + 1, 3))], axis=1)
        if n % 5 == 4:
            X[:, 2] += 2.0  # above MAX_HEIGHT: the clipped branch of the height feature
        U = np.tile(d.input_reference, (N, 1)) + np.column_stack(
            [rng.normal(0.0, 1.0, N), rng.normal(0.0, 0.5, (N, 3))])
        U = np.clip(U, d.input_lower, d.input_upper)
        points.append((np.concatenate([X.ravel(), U.ravel()]), reference))
    return points


def compare_at_points(problem: MpcProblem, ocp: CasadiOcp, points) -> Dict[str, float]:
    """Largest differences between the CasADi transcription and the project over ``points``:
    relative objective (against the description's cost), absolute defects and defect
    Jacobian (against ``problem.defects_and_jacobian``), and the Jacobian's relative error."""
    d = problem.description
    out = {"objective_rel": 0.0, "defects_abs": 0.0, "jacobian_abs": 0.0, "jacobian_rel": 0.0}
    for z, reference in points:
        f_ref = description_objective(d, z, reference)
        out["objective_rel"] = max(out["objective_rel"],
                                   abs(ocp.objective(z, reference) - f_ref) / abs(f_ref))
        g_ref, J_ref = problem.defects_and_jacobian(z)
        g, J = ocp.defects_and_jacobian(z)
        out["defects_abs"] = max(out["defects_abs"], float(np.max(np.abs(g - g_ref))))
        err = float(np.max(np.abs(J - J_ref)))
        out["jacobian_abs"] = max(out["jacobian_abs"], err)
        out["jacobian_rel"] = max(out["jacobian_rel"], err / float(np.max(np.abs(J_ref))))
    return out


def tight_solve_pair(name: str, params: QuadrotorParams, ocp: CasadiOcp,
                     instances: Sequence[Instance], casadi_ipopt: Optional[CasadiSolver] = None,
                     tolerance: float = 1e-10) -> List[Dict[str, float]]:
    """Solves ``instances`` with the project's Ipopt and CasADi's Ipopt (exact Hessian),
    both at ``tolerance``, and returns per instance the largest plan differences (states,
    inputs), the costs' relative difference and the relative difference between the
    CasADi objective at the project's plan and the cost the project's Ipopt reports."""
    tight = dataclasses.replace(MpcParams(), tolerance=tolerance, max_iterations=3000)
    problem = build_problem(name, params, tight)[0]
    if casadi_ipopt is None:
        casadi_ipopt = tight_casadi_ipopt(ocp, tolerance)
    out = []
    for i in instances:
        X, U, info = problem.solve(i.x0, i.reference, i.guess_states, i.guess_inputs)
        z_c, _, stats = casadi_ipopt.solve_timed(
            casadi_ipopt.arguments(i.x0, i.reference, i.guess_states, i.guess_inputs))
        X_c, U_c = ocp.description.split(z_c)
        z_p = np.concatenate([X.ravel(), U.ravel()])
        f_p, f_c = ocp.objective(z_p, i.reference), ocp.objective(z_c, i.reference)
        out.append({"states": float(np.max(np.abs(X - X_c))),
                    "inputs": float(np.max(np.abs(U - U_c))),
                    "cost_rel": abs(f_p - f_c) / abs(f_p),
                    "reported_cost_rel": abs(f_p - info.cost) / abs(info.cost),
                    "project_ok": bool(info.success), "casadi_ok": bool(stats["success"])})
    return out


def tight_casadi_ipopt(ocp: CasadiOcp, tolerance: float = 1e-10) -> CasadiSolver:
    """CasADi Ipopt, exact Hessian, MUMPS, at ``tolerance`` (max 3000 iterations)."""
    options = {"print_time": False, "expand": ocp.expand, "error_on_fail": False,
               "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.linear_solver": "mumps",
               "ipopt.tol": tolerance, "ipopt.max_iter": 3000}
    return CasadiSolver(ocp, "ipopt", options, "tight_ipopt")


def same_problem_check(name: str, problem: MpcProblem, ocp: CasadiOcp,
                       instances: Sequence[Instance], params: QuadrotorParams,
                       count: int = 20, solves: int = 3) -> List[str]:
    """The printed same-problem check of one problem: values at ``count`` random points,
    then ``solves`` instances solved to 1e-10 by both Ipopts."""
    values = compare_at_points(problem, ocp, random_points(problem.description, count))
    lines = [f"  {name}: {count} random points: objective rel. diff {values['objective_rel']:.1e}, "
             f"defects max abs diff {values['defects_abs']:.1e}, Jacobian max abs diff "
             f"{values['jacobian_abs']:.1e} (rel. {values['jacobian_rel']:.1e})"]
    picks = [instances[k] for k in np.linspace(0, len(instances) - 1, solves).astype(int)]
    pairs = tight_solve_pair(name, params, ocp, picks)
    worst = {k: max(p[k] for p in pairs) for k in ("states", "inputs", "cost_rel",
                                                   "reported_cost_rel")}
    ok = all(p["project_ok"] and p["casadi_ok"] for p in pairs)
    lines.append(f"  {name}: {solves} instances at tol 1e-10 (project Ipopt vs CasADi Ipopt "
                 f"exact): plan max diff states {worst['states']:.1e}, inputs "
                 f"{worst['inputs']:.1e}; cost rel. diff {worst['cost_rel']:.1e}; CasADi "
                 f"objective vs the project's reported cost {worst['reported_cost_rel']:.1e}"
                 f"{'' if ok else ' (a solve did not converge)'}")
    return lines


# -- timings ----------------------------------------------------------------------------

@dataclass
class Row:
    """A table row: a solver's records over the instances."""

    name: str
    records: List[SolveRecord]

    @property
    def ms(self) -> np.ndarray:
        return 1000.0 * np.array([r.time for r in self.records])

    @property
    def median(self) -> float:
        return float(np.median(self.ms))


def time_solvers(name: str, params: QuadrotorParams, mpc: MpcParams,
                 instances: Sequence[Instance], problem: MpcProblem, ocp: CasadiOcp,
                 progress=print):
    """Times every solver on ``instances``. Returns (rows, notes): one :class:`Row` per
    solver that ran, and a line per solver that could not be built (with why), plus the
    CasADi build times."""
    rows, notes = [], []
    iterations = ipopt_iterations(name, params, mpc, instances)
    rows.append(Row("project Ipopt (Drake, default options)",
                    run_project(problem, problem, instances, iterations)))
    progress(f"    {rows[-1].name}: {rows[-1].median:.1f} ms")
    rows.append(Row(f"project SQP (OSQP, up to {mpc.sqp_iterations} QPs)",
                    run_project(SqpSolver(problem, mpc.sqp_iterations, qp="osqp"), problem,
                                instances)))
    progress(f"    {rows[-1].name}: {rows[-1].median:.1f} ms")
    rows.append(Row("project RTI (OSQP, one QP)",
                    run_project(SqpSolver(problem, mpc.sqp_iterations, rti=True, qp="osqp"),
                                problem, instances)))
    progress(f"    {rows[-1].name}: {rows[-1].median:.1f} ms")
    # The same two back ends with the QP condensed (the states eliminated, DAQP).
    rows.append(Row(f"project SQP condensed (DAQP, up to {mpc.sqp_iterations} QPs)",
                    run_project(SqpSolver(problem, mpc.sqp_iterations, qp="condensed"),
                                problem, instances)))
    progress(f"    {rows[-1].name}: {rows[-1].median:.1f} ms")
    rows.append(Row("project RTI condensed (DAQP, one QP)",
                    run_project(SqpSolver(problem, mpc.sqp_iterations, rti=True,
                                          qp="condensed"), problem, instances)))
    progress(f"    {rows[-1].name}: {rows[-1].median:.1f} ms")
    # The same two back ends handing their QPs to Drake's OsqpSolver (the former interface).
    rows.append(Row(f"project SQP via Drake OsqpSolver (up to {mpc.sqp_iterations})",
                    run_project(SqpSolver(problem, mpc.sqp_iterations, qp="drake"), problem,
                                instances)))
    progress(f"    {rows[-1].name}: {rows[-1].median:.1f} ms")
    rows.append(Row("project RTI via Drake OsqpSolver",
                    run_project(SqpSolver(problem, mpc.sqp_iterations, rti=True, qp="drake"),
                                problem, instances)))
    progress(f"    {rows[-1].name}: {rows[-1].median:.1f} ms")
    for label, (plugin, options) in casadi_solver_specs(mpc, ocp).items():
        start = time.perf_counter()
        try:
            solver = CasadiSolver(ocp, plugin, options, label)
            records = run_casadi(solver, problem, instances)
        except Exception as err:  # a solver that cannot be set up is reported, not fatal
            notes.append(f"{label}: skipped ({type(err).__name__}: "
                         f"{str(err).strip().splitlines()[0][:160]})")
            progress(f"    {notes[-1]}")
            continue
        rows.append(Row(label, records))
        notes.append(f"{label}: built and run in {time.perf_counter() - start:.1f} s")
        if plugin == "fatrop":
            stats = solver.solver.stats()
            notes.append(f"{label}: structure detected: N {stats['N']}, nx "
                         f"{_runs(stats['nx'])}, nu {_runs(stats['nu'])}, ng {_runs(stats['ng'])}")
        progress(f"    {label}: {rows[-1].median:.1f} ms")
    return rows, notes


def _runs(values) -> str:
    """[9, 9, 9, 0] -> "9 x3, 0"."""
    out, values = [], list(values)
    for v in values:
        if out and out[-1][0] == v:
            out[-1][1] += 1
        else:
            out.append([v, 1])
    return ", ".join(f"{v}" + (f" x{n}" if n > 1 else "") for v, n in out)


def table(name: str, rows: Sequence[Row], reference: Row) -> List[str]:
    """The timing table of one problem; 'cost +%' is the median cost excess over the
    project Ipopt's plan of the same instance, 'defect' the median of the plans' largest
    dynamics defect, ratio the median over ``reference``'s."""
    base_cost = np.array([r.cost for r in reference.records])
    lines = [f"{'solver (' + name + ')':<42}{'median ms':>10}{'p90 ms':>9}{'iter':>7}"
             f"{'ok %':>7}{'cost +%':>9}{'defect':>9}{'/ ' + 'Ipopt':>9}",
             "-" * 102]
    for row in rows:
        ms = row.ms
        cost = np.array([r.cost for r in row.records])
        excess = 100.0 * np.median((cost - base_cost) / base_cost)
        lines.append(f"{row.name:<42}{np.median(ms):>10.2f}{np.percentile(ms, 90):>9.2f}"
                     f"{np.mean([r.iterations for r in row.records]):>7.1f}"
                     f"{100.0 * np.mean([r.success for r in row.records]):>7.1f}"
                     f"{excess:>9.3f}{np.median([r.defect for r in row.records]):>9.1e}"
                     f"{row.median / reference.median:>9.3f}")
    return lines


def casadi_split_lines(rows: Sequence[Row]) -> List[str]:
    """CasADi's own account of its solves: median total and function-evaluation time."""
    lines = []
    for row in rows:
        splits = [r.split for r in row.records if r.split is not None]
        if not splits:
            continue
        total = np.median([s["total"] for s in splits]) * 1000.0
        functions = np.median([s["functions"] for s in splits]) * 1000.0
        lines.append(f"  {row.name:<40} t_wall_total {total:7.2f} ms, of which NLP function "
                     f"evaluations {functions:7.2f} ms ({100.0 * functions / total:4.1f} %)")
    return lines


def target_ratios(name: str, rows: Sequence[Row]) -> List[str]:
    """The ratios the comparison is about: ML: project Ipopt / CasADi Ipopt exact, project
    SQP / best CasADi solver; nominal: project SQP / fatrop, project RTI / fatrop."""
    by = {r.name.split(" (")[0] if r.name.startswith("project") else r.name: r for r in rows}
    casadi = [r for r in rows if r.name.startswith("CasADi")
              and np.mean([s.success for s in r.records]) >= 0.95]
    pairs = []
    if name == "ml":
        pairs.append(("project Ipopt", "CasADi Ipopt, exact Hessian"))
        if casadi:
            best = min(casadi, key=lambda r: r.median)
            pairs.append(("project SQP", best.name))
            pairs.append(("project SQP condensed", best.name))
    else:
        pairs += [(f"project {method}", "CasADi fatrop, exact Hessian")
                  for method in ("SQP", "SQP condensed", "RTI", "RTI condensed")]
    lines = []
    for a, b in pairs:
        if a in by and b in by:
            lines.append(f"  {name}: {a} / {b} = {by[a].median:.2f} / {by[b].median:.2f} ms "
                         f"= {by[a].median / by[b].median:.3f}")
        else:
            lines.append(f"  {name}: {a} / {b}: not available ({b} did not run)")
    return lines


def interleaved_times(solvers: Dict[str, object], instances: Sequence[Instance],
                      rounds: int = 5) -> Dict[str, np.ndarray]:
    """Per solver, each instance's fastest of ``rounds`` solves [ms], the solvers taking
    turns solve by solve (instance by instance, in a rotating order) so that a phase in
    which the shared machine runs slowly slows them all alike. ``solvers`` maps a name to a
    project back end (``SqpSolver``) or a :class:`CasadiSolver`; each gets one untimed
    warm-up solve first. Every solve starts from the instance's recorded warm start, so the
    order of the calls changes only their timing."""
    calls = {}
    for name, solver in solvers.items():
        if isinstance(solver, CasadiSolver):
            args = [solver.arguments(i.x0, i.reference, i.guess_states, i.guess_inputs)
                    for i in instances]
            calls[name] = [lambda a=a, s=solver: s.solver(**a) for a in args]
        else:
            calls[name] = [lambda i=i, s=solver: s.solve(i.x0, i.reference, i.guess_states,
                                                         i.guess_inputs) for i in instances]
        calls[name][0]()
    names = list(calls)
    best = {name: np.full(len(instances), np.inf) for name in names}
    for r in range(rounds):
        for n in range(len(instances)):
            shift = (n + r) % len(names)
            for name in names[shift:] + names[:shift]:
                start = time.perf_counter()
                calls[name][n]()
                elapsed = 1000.0 * (time.perf_counter() - start)
                best[name][n] = min(best[name][n], elapsed)
    return best


def paired_ratio(a: np.ndarray, b: np.ndarray, resamples: int = 2000, seed: int = 0):
    """(median of the per-instance ratios a/b, its 95 % bootstrap interval)."""
    ratios = np.asarray(a) / np.asarray(b)
    rng = np.random.default_rng(seed)
    draws = np.median(rng.choice(ratios, size=(resamples, len(ratios))), axis=1)
    low, high = np.percentile(draws, [2.5, 97.5])
    return float(np.median(ratios)), float(low), float(high)


def interleaved_ratio_lines(name: str, problem: MpcProblem, ocp: CasadiOcp, mpc: MpcParams,
                            instances: Sequence[Instance], rows: Sequence[Row],
                            rounds: int = 5) -> List[str]:
    """The target ratios again, measured solve by solve in turns (:func:`interleaved_times`):
    nominal: the project's SQP and RTI (OSQP and condensed) against fatrop; ML: the
    project's SQP (both QPs) against the fastest CasADi solver of the block timing."""
    project = {
        "project SQP": SqpSolver(problem, mpc.sqp_iterations, qp="osqp"),
        "project SQP condensed": SqpSolver(problem, mpc.sqp_iterations, qp="condensed")}
    if name == "ml":
        casadi = [r for r in rows if r.name.startswith("CasADi")
                  and np.mean([s.success for s in r.records]) >= 0.95]
        if not casadi:
            return [f"  {name}: no CasADi solver converged: no interleaved ratio"]
        peer = min(casadi, key=lambda r: r.median).name
    else:
        peer = "CasADi fatrop, exact Hessian"
        project["project RTI"] = SqpSolver(problem, mpc.sqp_iterations, rti=True, qp="osqp")
        project["project RTI condensed"] = SqpSolver(problem, mpc.sqp_iterations, rti=True,
                                                     qp="condensed")
    specs = casadi_solver_specs(mpc, ocp)
    if peer not in specs:
        return [f"  {name}: {peer} is not available: no interleaved ratio"]
    plugin, options = specs[peer]
    try:
        solvers = dict(project, **{peer: CasadiSolver(ocp, plugin, options, peer)})
    except Exception as err:  # a peer that cannot be built is reported, not fatal
        return [f"  {name}: {peer} could not be built ({type(err).__name__})"]
    times = interleaved_times(solvers, instances, rounds)
    lines = []
    for label in project:
        ratio, low, high = paired_ratio(times[label], times[peer])
        lines.append(f"  {name}: {label} / {peer} = {ratio:.3f} [{low:.3f}, {high:.3f}] "
                     f"({np.median(times[label]):.2f} / {np.median(times[peer]):.2f} ms)")
    return lines


# -- entry point ------------------------------------------------------------------------

def main(argv=None) -> List[str]:
    """Runs the benchmark; prints and returns its lines."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=16.0,
                        help="figure-8 length [s] (one solve per mpc.period)")
    parser.add_argument("--problems", nargs="+", choices=PROBLEMS, default=list(PROBLEMS))
    parser.add_argument("--skip-check", action="store_true",
                        help="skip the same-problem check")
    args = parser.parse_args(argv)
    if ca is None:
        print(MISSING_CASADI, file=sys.stderr)
        raise SystemExit(2)
    # Each project solve stopped at Ipopt's iteration cap logs a hint; the table counts them.
    logging.getLogger("drake").setLevel(logging.ERROR)
    start = time.perf_counter()
    params, mpc = QuadrotorParams(), MpcParams()
    lines: List[str] = []

    def emit(*new):
        for line in new:
            print(line, flush=True)
        lines.extend(new)

    emit(f"Problem 2 on the figure-8 ({args.duration:g} s, re-planned every {mpc.period:g} s, "
         f"horizon {mpc.horizon} x {mpc.time_step:g} s): project back ends vs CasADi "
         f"{ca.__version__}", "")
    setups = {}
    for name in args.problems:
        problem, basis, a_hat, surface = build_problem(name, params, mpc)
        d = problem.description
        if d.has_terminal_set:
            emit(f"  {name}: with the terminal set (a box on x_N: simple bounds here)")
        instances = record_instances(problem, args.duration)
        ocp = casadi_problem(d, basis, a_hat, surface)
        setups[name] = (problem, ocp, instances)
    emit(f"Instances: {', '.join(f'{n} {len(s[2])}' for n, s in setups.items())} solves, "
         "recorded with the project's Ipopt; every solver replays them with the same warm "
         "starts.", "")
    if not args.skip_check:
        emit("Same-problem check (CasADi transcription vs the project)")
        for name, (problem, ocp, instances) in setups.items():
            emit(*same_problem_check(name, problem, ocp, instances, params))
        emit("")
    summary, interleaved = [], []
    for name, (problem, ocp, instances) in setups.items():
        emit(f"Timing, {name} problem ({len(instances)} instances, one untimed warm-up "
             "solve per solver)")
        rows, notes = time_solvers(name, params, mpc, instances, problem, ocp)
        emit("", *table(name, rows, rows[0]), "")
        emit("  iter: Ipopt/fatrop/sqpmethod iterations (project Ipopt: from an untimed pass "
             "with Ipopt's output file); project SQP/RTI: QPs solved", *(
                 f"  {n}" for n in notes))
        emit("CasADi's own time split (medians)", *casadi_split_lines(rows), "")
        summary += target_ratios(name, rows)
        interleaved += interleaved_ratio_lines(name, problem, ocp, mpc, instances, rows)
    emit("CasADi set-up: nominal step F(x, u) in SX, expanded; ML step in MX with the network "
         "as dense matrix products (not expanded: faster than SX here); all derivatives by "
         "CasADi's AD; Ipopt with MUMPS; sqpmethod with qrqp, exact or Gauss-Newton (the "
         "cost's Hessian, via hess_lag) Hessian; fatrop with structure_detection 'auto'.", "")
    emit("Ratios of medians (each solver's instances in one block, as in the tables)",
         *summary, "")
    emit("Ratios solve by solve (the solvers in turns on each instance, the fastest of 5 "
         "rounds each; the median of the per-instance ratios, 95 % bootstrap interval)",
         *interleaved, "")
    emit(f"Total run time {time.perf_counter() - start:.0f} s")
    return lines


if __name__ == "__main__":
    main()
