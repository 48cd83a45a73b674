"""Problem 1 of the paper in cvxpy: pointwise contraction metrics, a line search over alpha,
the constant-metric baseline, and verification on held-out points.

For a given alpha, at each grid point (eta_d, eta_tilde, f_u):

    min_{nu > 0, omega_chi, W_bar}  omega_chi
    s.t.  2 sym(A W_bar) - 2 nu B R^-1 B^T <= -2 alpha W_bar        (eq. W_C1, W_bar_dot = 0)
          I <= W_bar <= omega_chi I,   nu <= nu_max

with A = A(x, x_d, u_d) of section IV and B = B(x). Pointwise solutions take
W_bar_dot = 0, as the pointwise approach of the paper does; (eq. W_C2) holds
for the constant metric exactly. nu_max bounds the feedback gain
|K| = |R^-1 B^T M| <= nu_max |R^-1| |B|: without it omega_chi can always be
traded for unbounded gains. The problem is solved with alpha (1 + margin) so
that the interpolated metric keeps alpha between grid points.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import asdict, dataclass
from typing import List, Optional, Sequence, Tuple

import warnings

import cvxpy as cp
import numpy as np

from ..model.dynamics import reduced_input_matrix, sdc_matrix
from ..model.params import QuadrotorParams
from ..core.progress import Progress
from .metric import GRID_AXES, ContractionMetric


class SynthesisError(RuntimeError):
    """Problem 1 is infeasible at some grid points."""


@dataclass(frozen=True)
class SynthesisConfig:
    """Grid and settings of the metric synthesis.

    Fields:
        roll_d, pitch_d: grid of the desired roll and pitch [rad], |.| < pi/2.
        attitude_error: grid of each component of eta_tilde [rad].
        thrust_scale: grid of f_u as multiples of m g [-].
        alphas: candidate contraction rates of the line search [1/s], all > 0.
        nu_max: bound on nu (and so on the gain) [-].
        input_weight: diagonal of R in K = R^-1 B^T M [-] over [f_u, roll, pitch, yaw
            rates]. The yaw rate's weight is 10: the yaw block of the contraction LMI is
            decoupled, the condition holds with it as with 1 (checked on held-out points),
            and it divides the yaw gain (143 1/s with 1) by 10. With a weight of 1, 3 mrad
            of attitude noise made 1.3 rad/s of yaw-rate command noise and, at 3x the
            campaign's noise, clipped the 0.2 N m yaw torque in 30 % of the samples.
        margin: relative margin on alpha used in the synthesis [-].
        smoothing: weight pulling each pointwise W_bar towards the reference metric [-].
        score_tolerance: the line search takes the fastest alpha whose score
            alpha / sqrt(omega_chi) is within this fraction of the best: when the tube
            hardly changes, a faster certified rate is worth more [-].
        solver: cvxpy solver name (an open one: CLARABEL or SCS).
        verify_points: held-out random points for the verification [-].
        seed: seed of the held-out points.
    """

    roll_d: Tuple[float, ...] = (-0.3, 0.0, 0.3)
    pitch_d: Tuple[float, ...] = (-0.3, 0.0, 0.3)
    attitude_error: Tuple[float, ...] = (-0.15, 0.0, 0.15)
    thrust_scale: Tuple[float, ...] = (0.7, 1.0, 1.3)
    alphas: Tuple[float, ...] = (1.0, 1.3, 1.6, 2.0)
    nu_max: float = 150.0
    input_weight: Tuple[float, ...] = (1.0, 1.0, 1.0, 10.0)
    margin: float = 0.1
    smoothing: float = 10.0
    score_tolerance: float = 0.1
    solver: str = "CLARABEL"
    verify_points: int = 2000
    seed: int = 0

    def __post_init__(self):
        for a in self.alphas:
            if not a > 0:
                raise ValueError(f"contraction rates alpha must be positive, got {a!r}")
        for name in ("roll_d", "pitch_d"):
            values = getattr(self, name)
            bad = [v for v in values if not abs(v) < math.pi / 2]
            if bad:
                raise ValueError(f"{name} grid {values!r} leaves the model's validity "
                                 f"(|roll|, |pitch| < pi/2): {bad!r}")
        if any(abs(v) >= math.pi / 4 for v in self.attitude_error):
            raise ValueError(f"attitude_error grid {self.attitude_error!r} must stay below pi/4 "
                             "(the SDC uses a second-order expansion)")
        if min(self.thrust_scale) <= 0:
            raise ValueError(f"thrust_scale must be positive, got {self.thrust_scale!r}")
        if not self.nu_max > 0:
            raise ValueError(f"nu_max must be positive, got {self.nu_max!r}")
        if len(self.input_weight) != 4 or min(self.input_weight) <= 0:
            raise ValueError(f"input_weight must be 4 positive values, got {self.input_weight!r}")
        if not self.margin >= 0:
            raise ValueError(f"margin must be non-negative, got {self.margin!r}")
        if not 0 <= self.score_tolerance < 1:
            raise ValueError(f"score_tolerance must lie in [0, 1), got {self.score_tolerance!r}")

    def axes(self, params: QuadrotorParams) -> Tuple[np.ndarray, ...]:
        e = np.array(sorted(self.attitude_error))
        return (np.array(sorted(self.roll_d)), np.array(sorted(self.pitch_d)), e, e, e,
                params.hover_thrust * np.array(sorted(self.thrust_scale)))


def grid_system(coords: Sequence[float], params: QuadrotorParams):
    """A(x, x_d, u_d) and B(x) at grid coordinates (roll_d, pitch_d, eta_tilde, f_u), yaw 0."""
    x_d = np.zeros(9)
    x_d[6:8] = coords[0:2]
    x = x_d.copy()
    x[6:9] += np.asarray(coords[2:5])
    return sdc_matrix(x, x_d, coords[5], params), reduced_input_matrix(x, params)


def contraction_residual(A: np.ndarray, B: np.ndarray, M: np.ndarray, R: np.ndarray,
                         alpha: float) -> float:
    """Largest eigenvalue of 2 sym(A W) - 2 B R^-1 B^T + 2 alpha W with W = M^-1, divided by
    lambda_max(W): <= 0 iff the contraction condition (eq. W_C1 with W_dot = 0, equivalently
    2 sym(M (A - B K)) <= -2 alpha M for K = R^-1 B^T M) holds."""
    W = np.linalg.inv(M)
    W = 0.5 * (W + W.T)
    S = A @ W + W @ A.T - 2.0 * B @ np.linalg.solve(R, B.T) + 2.0 * alpha * W
    return float(np.linalg.eigvalsh(0.5 * (S + S.T))[-1] / np.linalg.eigvalsh(W)[-1])


class Problem1:
    """Problem 1 as a parametrised cvxpy problem (built once, re-solved per point).

    With ``smoothing`` > 0 the objective is omega_chi + smoothing |W_bar - W_ref|_F:
    Problem 1's optimum is not unique, and neighbouring grid points can pick very
    different optimal W_bar, whose interpolation then fails the LMI in between;
    pulling every point towards one reference metric makes the field smooth.
    """

    def __init__(self, nu_max: float, solver: str, smoothing: float = 0.0):
        self.A = cp.Parameter((9, 9))
        self.G = cp.Parameter((9, 9), PSD=True)
        self.alpha = cp.Parameter(nonneg=True)
        self.W_ref = cp.Parameter((9, 9), symmetric=True, value=np.eye(9))
        self.W = cp.Variable((9, 9), symmetric=True)
        self.nu = cp.Variable(nonneg=True)
        self.chi = cp.Variable()
        lmi = self.A @ self.W + self.W @ self.A.T - 2 * self.nu * self.G + 2 * self.alpha * self.W
        objective = self.chi
        if smoothing > 0:
            objective = objective + smoothing * cp.norm(self.W - self.W_ref, "fro")
        self.problem = cp.Problem(cp.Minimize(objective), [
            0.5 * (lmi + lmi.T) << 0, self.W >> np.eye(9), self.W << self.chi * np.eye(9),
            self.nu <= nu_max])
        self.solver = solver

    def solve(self, A: np.ndarray, B: np.ndarray, R: np.ndarray, alpha: float):
        """(W_bar, nu, omega_chi), or None if infeasible or the solver failed."""
        self.A.value = A
        G = B @ np.linalg.solve(R, B.T)
        self.G.value = 0.5 * (G + G.T)
        self.alpha.value = alpha
        # SCS (the fallback) is first-order: ask for accuracy comparable to Clarabel's.
        kwargs = {"eps_abs": 1e-7, "eps_rel": 1e-7, "max_iters": 20000} if self.solver == "SCS" else {}
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # inaccurate solutions count as failures
                self.problem.solve(solver=self.solver, **kwargs)
        except cp.error.SolverError:
            return None
        if self.problem.status != cp.OPTIMAL or self.W.value is None:
            return None
        return 0.5 * (self.W.value + self.W.value.T), float(self.nu.value), float(self.chi.value)


def solve_constant_metric(points: List[Tuple[np.ndarray, np.ndarray]], R: np.ndarray,
                          alpha: float, nu_max: float, solver: str):
    """One W_bar and nu satisfying (eq. W_C1) at every (A, B) of ``points``; None if infeasible."""
    W = cp.Variable((9, 9), symmetric=True)
    nu = cp.Variable(nonneg=True)
    chi = cp.Variable()
    cons = [W >> np.eye(9), W << chi * np.eye(9), nu <= nu_max]
    for A, B in points:
        G = B @ np.linalg.solve(R, B.T)
        lmi = A @ W + W @ A.T - 2 * nu * (0.5 * (G + G.T)) + 2 * alpha * W
        cons.append(0.5 * (lmi + lmi.T) << 0)
    problem = cp.Problem(cp.Minimize(chi), cons)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            problem.solve(solver=solver)
    except cp.error.SolverError:
        return None
    if problem.status != cp.OPTIMAL:
        return None
    return 0.5 * (W.value + W.value.T), float(nu.value), float(chi.value)


def _grid(config: SynthesisConfig, params: QuadrotorParams, corners_only: bool = False):
    axes = config.axes(params)
    if corners_only:
        axes = tuple(np.unique([a[0], a[-1]]) for a in axes)
    indices = list(itertools.product(*[range(len(a)) for a in axes]))
    return axes, indices


def line_search_alpha(config: SynthesisConfig, params: QuadrotorParams,
                      progress: bool = False):
    """For each candidate alpha, the constant metric on the grid's corners (A is affine in
    f_u and in eta_tilde, so the corners carry the condition); returns (best alpha, table
    of (alpha, omega_chi, score)). The score alpha / sqrt(omega_chi) is what the error
    tube of Corollary 2 scales with (radius ~ sqrt(omega_chi) D / alpha); infeasible
    alphas score 0."""
    axes, indices = _grid(config, params, corners_only=True)
    R = np.diag(config.input_weight)
    systems = [grid_system([axes[d][i] for d, i in enumerate(ix)], params) for ix in indices]
    table = []
    with Progress(len(config.alphas), "line search on alpha", "alpha", enabled=progress) as bar:
        for alpha in config.alphas:
            sol = solve_constant_metric(systems, R, alpha * (1 + config.margin), config.nu_max,
                                        config.solver)
            chi = math.inf if sol is None else sol[2]
            table.append((float(alpha), chi, alpha / math.sqrt(chi) if sol is not None else 0.0))
            bar.update(1)
    best = max(table, key=lambda row: row[2])
    if best[2] == 0.0:
        raise SynthesisError(f"Problem 1 is infeasible for every alpha in {config.alphas!r}")
    return best[0], table


def synthesize(config: SynthesisConfig = SynthesisConfig(),
               params: QuadrotorParams = QuadrotorParams(), alpha: Optional[float] = None,
               progress: bool = True) -> ContractionMetric:
    """Line search (unless ``alpha`` is given); then the constant metric on the whole grid
    and the pointwise metrics, each pulled towards the constant one. If the best alpha
    fails on the whole grid the next best is tried. Raises :class:`SynthesisError`
    naming the infeasible points."""
    start = time.perf_counter()
    if alpha is not None:
        if not alpha > 0:
            raise ValueError(f"alpha must be positive, got {alpha!r}")
        return _synthesize_at(config, params, float(alpha), [], start, progress)
    _, table = line_search_alpha(config, params, progress)
    error, rejected = None, []
    best = max(row[2] for row in table)
    near = [row for row in table if row[2] >= (1 - config.score_tolerance) * best > 0]
    rest = [row for row in table if row not in near]
    # Fastest rate among the near-best scores first, then the others by score.
    order = sorted(near, key=lambda row: -row[0]) + sorted(rest, key=lambda row: -row[2])
    for a, _, score in order:
        if score == 0.0:
            break
        try:
            metric = _synthesize_at(config, params, a, table, start, progress)
            metric.metadata["rejected_alphas"] = rejected
            return metric
        except SynthesisError as err:
            error = err
            rejected.append({"alpha": a, "reason": str(err)})
    raise error


def _synthesize_at(config, params, alpha, table, start, progress) -> ContractionMetric:
    axes, indices = _grid(config, params)
    R = np.diag(config.input_weight)
    a_syn = alpha * (1 + config.margin)
    shape = tuple(len(a) for a in axes)
    coords = [[axes[d][i] for d, i in enumerate(ix)] for ix in indices]
    systems = [grid_system(c, params) for c in coords]
    with Progress(1, "constant metric", "problem", enabled=progress) as bar:
        constant = solve_constant_metric(systems, R, a_syn, config.nu_max, config.solver)
        bar.update(1)
    if constant is None:
        hover = [0.0, 0.0, 0.0, 0.0, 0.0, params.hover_thrust]
        reference = Problem1(config.nu_max, config.solver).solve(
            *grid_system(hover, params), R, a_syn)
        if reference is None:
            raise SynthesisError(f"Problem 1 is infeasible at hover for alpha = {alpha:g}")
        w_ref = reference[0]
    else:
        w_ref = constant[0]
    w_bar = np.zeros(shape + (9, 9))
    nu = np.zeros(shape)
    solver = Problem1(config.nu_max, config.solver, config.smoothing)
    solver.W_ref.value = w_ref
    failed = []
    bar = Progress(len(indices), "pointwise metrics", "point", enabled=progress)
    for index, c, (A, B) in zip(indices, coords, systems):
        sol = solver.solve(A, B, R, a_syn)
        if sol is None:  # re-solving a parametrised problem can fail where a fresh one does not
            for name in dict.fromkeys((config.solver, "SCS")):  # then the other open solver
                fresh = Problem1(config.nu_max, name, config.smoothing)
                fresh.W_ref.value = w_ref
                sol = fresh.solve(A, B, R, a_syn)
                if sol is not None:
                    break
        if sol is None:
            failed.append(dict(zip(GRID_AXES, map(float, c))))
        else:
            w_bar[index], nu[index] = sol[0], sol[1]
        bar.update(1)
    bar.close()
    if failed:
        shown = "; ".join(str(f) for f in failed[:5])
        raise SynthesisError(f"Problem 1 is infeasible at {len(failed)} of {len(indices)} grid "
                             f"points for alpha = {alpha:g} (synthesised at {a_syn:g}), e.g. {shown}")
    constant_alpha = alpha if constant is not None else None
    if constant is None:  # the baseline at the fastest lower rate that one metric achieves
        for a in sorted((row[0] for row in table if row[0] < alpha), reverse=True):
            constant = solve_constant_metric(systems, R, a * (1 + config.margin),
                                             config.nu_max, config.solver)
            if constant is not None:
                constant_alpha = a
                break
    wall = time.perf_counter() - start
    meta = {"config": asdict(config), "line_search": table, "synthesis_wall_time": wall}
    return ContractionMetric(axes, w_bar, nu, float(alpha),
                             None if constant is None else constant[0],
                             None if constant is None else constant[1],
                             np.array(config.input_weight, dtype=float), "pointwise", meta,
                             constant_alpha)


def random_grid_points(metric: ContractionMetric, n: int, seed: int) -> List[np.ndarray]:
    """Uniform random coordinates inside the metric's grid box, plus a random yaw."""
    rng = np.random.default_rng(seed)
    lo = np.array([a[0] for a in metric.axes])
    hi = np.array([a[-1] for a in metric.axes])
    pts = rng.uniform(lo, hi, size=(n, len(lo)))
    yaws = rng.uniform(-math.pi, math.pi, n)
    return [np.concatenate([p, [y]]) for p, y in zip(pts, yaws)]


def verify(metric: ContractionMetric, params: QuadrotorParams = QuadrotorParams(),
           n: int = 2000, seed: int = 1, tolerance: float = 1e-7) -> float:
    """Fraction of held-out random points (random yaw included) where the contraction
    condition holds at the metric's rate (``metric.rate``) for its ``kind``."""
    R = np.diag(metric.input_weight)
    ok = 0
    for point in random_grid_points(metric, n, seed):
        coords, yaw = point[:6], point[6]
        x_d = np.zeros(9)
        x_d[6:9] = [coords[0], coords[1], yaw]
        x = x_d.copy()
        x[6:9] += coords[2:5]
        A = sdc_matrix(x, x_d, coords[5], params)
        B = reduced_input_matrix(x, params)
        M = metric.metric(x, x_d, coords[5], params)
        if contraction_residual(A, B, M, R, metric.rate) <= tolerance:
            ok += 1
    return ok / n


def grid_residuals(metric: ContractionMetric, params: QuadrotorParams = QuadrotorParams()):
    """contraction_residual at every grid point (yaw 0) for the metric's kind."""
    R = np.diag(metric.input_weight)
    shape = tuple(len(a) for a in metric.axes)
    out = []
    for index in itertools.product(*[range(n) for n in shape]):
        coords = np.array([metric.axes[d][i] for d, i in enumerate(index)])
        A, B = grid_system(coords, params)
        x_d = np.zeros(9)
        x_d[6:8] = coords[0:2]
        x = x_d.copy()
        x[6:9] += coords[2:5]
        out.append(contraction_residual(A, B, metric.metric(x, x_d, coords[5], params), R,
                                        metric.rate))
    return np.array(out)
