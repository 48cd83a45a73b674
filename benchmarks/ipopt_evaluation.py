"""Where a Drake Ipopt solve of the planner's problem spends its time, and what was tried.

    python benchmarks/ipopt_evaluation.py [--duration 16] [--problems nominal ml]

1. Ipopt's own timing statistics (``print_timing_statistics``) summed over the figure-8's
   solves and divided by the solves: function evaluations (the dynamics constraint's
   values and Jacobian through Drake's AutoDiff round trip into Python; the costs) against
   Ipopt's linear algebra (SPRAL factorizations and back-solves of the limited-memory
   KKT system) and the rest, with the time spent inside the project's Python callback.
2. Alternatives, each solving the same instances interleaved with the default (so both
   see the same machine load): median solve time and the ratio to the default.
   * per-knot dynamics: 20 constraints over their own 22 variables (x_k, u_k, x_{k+1}),
     fed from one batched RK4 per iterate by a collector constraint over all variables
     that Drake evaluates first (with doubles for the values, and returning a constant
     for the Jacobian pass, so its AutoDiff input is never converted);
   * Ipopt options: monotone mu from 1e-3, a looser constr_viol_tol (Drake sets 1.05e-10
     when the caller does not), the "extended" limited-memory augmented system.
"""

import argparse
import logging
import os
import re
import tempfile
import time
from dataclasses import replace

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

from drake_mlmpc.planner import problem as planning
from drake_mlmpc.model.dynamics import rk4_step
from drake_mlmpc.learning import LearnedDisturbance, load_shipped_model
from drake_mlmpc.model.params import MpcParams, QuadrotorParams
from drake_mlmpc.model.trajectories import Figure8

NX, NU = planning.NX, planning.NU
TIMERS = ("OverallAlgorithm", "Function Evaluations", "Equality constraint Jacobian",
          "Equality constraints", "Objective function", "PDSystemSolverTotal",
          "LinearSystemFactorization", "LinearSystemBackSolve")


class PerKnotProblem(planning.MpcProblem):
    """The MpcProblem with its whole-horizon dynamics constraint replaced by one constraint
    per knot over that knot's 22 variables, the values and Jacobian blocks coming from one
    batched RK4 per iterate (computed by a collector constraint Drake evaluates first)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        prog, N = self.prog, self.mpc_params.horizon
        X, U = self.states, self.inputs
        self.set_dynamics_constraint(None)
        self._knot_keys = [None] * N
        self._collector = prog.AddConstraint(self._collect, np.array([-np.inf]),
                                             np.array([np.inf]), self.decision_variables,
                                             description="dynamics batch")
        self._collector.evaluator().SetGradientSparsityPattern([])
        self._zero = InitializeAutoDiff(np.zeros(1),
                                        np.zeros((1, self.description.size))).ravel()
        rows, cols = np.nonzero(self.dynamics_sparsity)
        pattern = list(zip(rows.tolist(), cols.tolist()))
        for k in range(N):
            v = np.concatenate([X[k], U[k], X[k + 1]])
            c = prog.AddConstraint(lambda z, k=k: self._eval_knot(k, z), np.zeros(NX),
                                   np.zeros(NX), v, description=f"dynamics {k}")
            c.evaluator().SetGradientSparsityPattern(pattern)
        self.batch_misses = 0

    def _collect(self, z):
        if z.dtype == object:  # the Jacobian pass: the values pass at this point came first
            return self._zero
        X, U = self.description.split(np.asarray(z, dtype=float))
        x_next, A, B = rk4_step(X[:-1], U, self.mpc_params.time_step, self.params,
                                self.disturbance)
        self._knot_defects = X[1:] - x_next
        self._knot_blocks = np.concatenate(
            [-A, -B, np.broadcast_to(np.eye(NX), (len(U), NX, NX))], axis=2)
        rows = np.concatenate([X[:-1], U, X[1:]], axis=1)
        self._knot_keys = [row.tobytes() for row in rows]
        return np.zeros(1)

    def _eval_knot(self, k, v):
        autodiff = v.dtype == object
        value = ExtractValue(v).ravel() if autodiff else v
        if self._knot_keys[k] == value.tobytes():
            d, block = self._knot_defects[k], self._knot_blocks[k]
        else:  # not this iterate's batch: this knot alone
            self.batch_misses += 1
            x, u = value[:NX], value[NX:NX + NU]
            x_next, A, B = rk4_step(x[None], u[None], self.mpc_params.time_step, self.params,
                                    self.disturbance)
            d = value[NX + NU:] - x_next[0]
            block = np.concatenate([-A[0], -B[0], np.eye(NX)], axis=1)
        if not autodiff:
            return d.copy()
        grad = ExtractGradient(v)
        if not (grad.shape == (2 * NX + NU,) * 2 and planning.is_identity_gradient(grad)):
            block = block @ grad
        return InitializeAutoDiff(d, block).ravel()

    def solve(self, *args, **kwargs):
        self._knot_keys = [None] * self.mpc_params.horizon
        return super().solve(*args, **kwargs)


def _disturbance(name, basis):
    if name == "nominal":
        return None
    return LearnedDisturbance(basis, np.array(basis.a_init), np.zeros(6))


def _instances(mpc, duration):
    offsets = mpc.time_step * np.arange(mpc.horizon + 1)
    return [Figure8().sample(t + offsets) for t in np.arange(0.0, duration, mpc.period)]


def ipopt_split(name, basis, duration):
    """Ipopt's timing statistics per solve along the figure-8 (warm-started as in the loop)."""
    log = os.path.join(tempfile.mkdtemp(prefix="ipopt-"), "ipopt.txt")
    mpc = replace(MpcParams(), ipopt_options=(("output_file", log), ("file_print_level", 3),
                                              ("print_timing_statistics", "yes")))
    problem = planning.MpcProblem(QuadrotorParams(), mpc, _disturbance(name, basis))
    inside = [0.0]
    evaluate = problem.evaluate_dynamics

    def timed(z):
        start = time.perf_counter()
        try:
            return evaluate(z)
        finally:
            inside[0] += time.perf_counter() - start

    # The dynamics constraint again, calling the timed function.
    problem.set_dynamics_constraint(timed)
    sums = dict.fromkeys(TIMERS, 0.0)
    iterations, wall, count = 0, 0.0, 0
    X = U = None
    shift = int(round(mpc.period / mpc.time_step))
    for reference in _instances(mpc, duration):
        x0 = reference[0] if X is None else X[0]
        start = time.perf_counter()
        Xn, Un, _ = problem.solve(x0, reference, X if X is not None else reference, U)
        wall += time.perf_counter() - start
        count += 1
        with open(log) as f:
            text = f.read()
        for key in TIMERS:
            m = re.search(re.escape(key) + r"\.*:\s*[\d.]+ \(sys:\s*[\d.]+ wall:\s*([\d.]+)\)",
                          text)
            if m:
                sums[key] += float(m.group(1))
        iterations += int(re.findall(r"Number of Iterations\.*:\s*(\d+)", text)[-1])
        X = np.vstack([Xn[shift:], np.repeat(Xn[-1:], shift, axis=0)])
        U = np.vstack([Un[shift:], np.repeat(Un[-1:], shift, axis=0)])
    ms = {k: 1000 * v / count for k, v in sums.items()}
    lines = [f"Ipopt's time split, {name} problem, {count} solves ({iterations / count:.1f} "
             f"iterations each; timing statistics on: {1000 * wall / count:.1f} ms per solve)",
             f"  Ipopt overall                          {ms['OverallAlgorithm']:7.2f} ms",
             f"  function evaluations                   {ms['Function Evaluations']:7.2f} ms"
             f" ({100 * ms['Function Evaluations'] / ms['OverallAlgorithm']:.0f} %)",
             f"    dynamics Jacobian (AutoDiff)         {ms['Equality constraint Jacobian']:7.2f}"
             f" ms, {ms['Equality constraint Jacobian'] / (iterations / count):.2f} ms per "
             "iteration",
             f"    dynamics values (doubles)            {ms['Equality constraints']:7.2f} ms",
             f"    costs                                {ms['Objective function']:7.2f} ms",
             f"    of which in the project's callback   {1000 * inside[0] / count:7.2f} ms",
             f"  linear algebra (PD system, SPRAL)      {ms['PDSystemSolverTotal']:7.2f} ms"
             f" (factorizations {ms['LinearSystemFactorization']:.2f}, back-solves "
             f"{ms['LinearSystemBackSolve']:.2f})"]
    print("\n".join(lines), flush=True)
    return lines


def alternatives(name, basis, duration):
    """Median solve time of each alternative, interleaved with the default on the same
    instances and warm starts (the default's plan is flown)."""
    disturbance = _disturbance(name, basis)
    base = MpcParams()
    variants = {
        "default (whole-horizon dynamics constraint)": planning.MpcProblem(
            QuadrotorParams(), base, disturbance),
        "per-knot dynamics, one batch per iterate": PerKnotProblem(
            QuadrotorParams(), base, disturbance),
        "Ipopt: monotone mu from 1e-3": planning.MpcProblem(QuadrotorParams(), replace(
            base, ipopt_options=(("mu_strategy", "monotone"), ("mu_init", 1e-3))), disturbance),
        "Ipopt: constr_viol_tol 1e-6": planning.MpcProblem(QuadrotorParams(), replace(
            base, ipopt_options=(("constr_viol_tol", 1e-6),)), disturbance),
        "Ipopt: extended L-BFGS augmented system": planning.MpcProblem(QuadrotorParams(), replace(
            base, ipopt_options=(("limited_memory_aug_solver", "extended"),)), disturbance),
    }
    names = list(variants)
    times = {k: [] for k in names}
    plans = {k: [] for k in names}
    X = U = None
    shift = int(round(base.period / base.time_step))
    for i, reference in enumerate(_instances(base, duration)):
        x0 = reference[0] if X is None else X[0]
        order = names[i % len(names):] + names[:i % len(names)]
        for key in order:
            start = time.perf_counter()
            Xk, Uk, _ = variants[key].solve(x0, reference, X if X is not None else reference, U)
            times[key].append(time.perf_counter() - start)
            plans[key].append(Uk)
            if key == names[0]:
                Xn, Un = Xk, Uk
        X = np.vstack([Xn[shift:], np.repeat(Xn[-1:], shift, axis=0)])
        U = np.vstack([Un[shift:], np.repeat(Un[-1:], shift, axis=0)])
    reference_ms = 1000 * np.median(times[names[0]])
    lines = [f"Tries, {name} problem (interleaved on the same {len(times[names[0]])} instances)",
             f"  {'variant':<46}{'median ms':>10}{'ratio':>7}{'max |du|':>10}"]
    for key in names:
        du = max(np.max(np.abs(a - b)) for a, b in zip(plans[key], plans[names[0]]))
        ms = 1000 * np.median(times[key])
        lines.append(f"  {key:<46}{ms:>10.1f}{ms / reference_ms:>7.2f}{du:>10.1e}")
    misses = variants["per-knot dynamics, one batch per iterate"].batch_misses
    lines.append(f"  (per-knot: {misses} knot evaluations outside the iterate's batch)")
    print("\n".join(lines), flush=True)
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=16.0)
    parser.add_argument("--problems", nargs="+", choices=("nominal", "ml"),
                        default=["nominal", "ml"])
    args = parser.parse_args(argv)
    logging.getLogger("drake").setLevel(logging.ERROR)
    basis = load_shipped_model()
    lines = []
    for name in args.problems:
        lines += ipopt_split(name, basis, args.duration) + [""]
        lines += alternatives(name, basis, args.duration) + [""]
    return lines


if __name__ == "__main__":
    main()
