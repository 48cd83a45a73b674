"""The RTI's QP, solved by OSQP as the planner does and by other solvers, on the same
instances, side by side in one run.

    python benchmarks/qp_solvers.py [--duration 4]

The instances are the QPs the planner actually solved: ml-mpc with RTI at 50 Hz flies the
figure-8 in the 12 m/s crosswind and every QP it hands OSQP is recorded (P, q, A, l, u and
the warm start). Each is then solved again by OSQP set up afresh (what a solver pays when
it cannot keep its factorisation), by Clarabel (interior point), PIQP (proximal interior
point) and ProxQP (proxsuite, sparse), each from scratch, all at their default
tolerances, plus Clarabel at 1e-10 as the reference the solutions are compared with. The
in-loop OSQP time (warm-started, matrices updated in place) is the planner's own. The
table gives the median and 90th-percentile time per solve and the largest distance of each
solver's solution from the reference. piqp and proxsuite are not dependencies: a solver
that is not installed is left out and said so.
"""

import argparse
import time
from dataclasses import replace

import numpy as np
import scipy.sparse as sp


def record_instances(duration: float):
    """The QPs (dicts of P, q, A, l, u, guess, the in-loop solution and time) of one flight."""
    from drake_mlmpc import sqp
    from drake_mlmpc.artefacts import load_artefacts
    from drake_mlmpc.runner import fly
    from drake_mlmpc.scenarios import figure8
    instances = []
    original = sqp.OsqpQp.solve

    def solve(self, guess):
        P, q, A, l, u = self.matrices()
        tic = time.perf_counter()
        z, status = original(self, guess)
        elapsed = time.perf_counter() - tic
        instances.append({"P": P, "q": q, "A": A, "l": l, "u": u,
                          "guess": np.array(guess, dtype=float), "z": z, "time": elapsed})
        return z, status

    sqp.OsqpQp.solve = solve
    try:
        basis, metric = load_artefacts()
        sc = figure8(12.0, duration=duration)
        sc = replace(sc, mpc=replace(sc.mpc, backend="rti", period=0.02))
        fly("ml-mpc", sc, basis, metric)
    finally:
        sqp.OsqpQp.solve = original
    return instances


def _finite(v, big=1e20):
    return np.clip(v, -big, big)


def solve_osqp(inst):
    import osqp
    from drake_mlmpc.sqp import DEFAULT_OSQP_OPTIONS
    s = osqp.OSQP()
    s.setup(inst["P"], inst["q"], inst["A"], _finite(inst["l"], 1e30), _finite(inst["u"], 1e30),
            **DEFAULT_OSQP_OPTIONS)
    s.warm_start(x=inst["guess"])
    return np.array(s.solve(raise_error=False).x)


def _clarabel(inst, tol=None):
    import clarabel
    A, l, u = inst["A"], inst["l"], inst["u"]
    eq = np.isfinite(l) & np.isfinite(u) & (l == u)
    up = np.isfinite(u) & ~eq
    lo = np.isfinite(l) & ~eq
    Aall = sp.vstack([A[eq], A[up], -A[lo]]).tocsc()
    b = np.concatenate([u[eq], u[up], -l[lo]])
    cones = [clarabel.ZeroConeT(int(eq.sum())), clarabel.NonnegativeConeT(int(up.sum() + lo.sum()))]
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    if tol is not None:
        settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = tol
    solver = clarabel.DefaultSolver(sp.triu(inst["P"]).tocsc(), inst["q"], Aall, b, cones, settings)
    return np.array(solver.solve().x)


def solve_clarabel(inst):
    return _clarabel(inst)


def solve_piqp(inst):
    import piqp
    A, l, u = inst["A"], inst["l"], inst["u"]
    eq = np.isfinite(l) & np.isfinite(u) & (l == u)
    ineq = ~eq
    solver = piqp.SparseSolver()
    solver.settings.verbose = False
    solver.setup(inst["P"], inst["q"], A[eq].tocsc(), u[eq], A[ineq].tocsc(),
                 _finite(l[ineq]), _finite(u[ineq]))
    solver.solve()
    return np.array(solver.result.x)


def solve_proxqp(inst):
    import proxsuite
    A, l, u = inst["A"], inst["l"], inst["u"]
    eq = np.isfinite(l) & np.isfinite(u) & (l == u)
    ineq = ~eq
    n = inst["P"].shape[0]
    qp = proxsuite.proxqp.sparse.QP(n, int(eq.sum()), int(ineq.sum()))
    qp.settings.verbose = False
    qp.init(inst["P"], inst["q"], A[eq].tocsc(), u[eq], A[ineq].tocsc(), _finite(l[ineq]),
            _finite(u[ineq]))
    qp.solve()
    return np.array(qp.results.x)


SOLVERS = (("OSQP, set up afresh", solve_osqp), ("Clarabel", solve_clarabel),
           ("PIQP", solve_piqp), ("ProxQP (sparse)", solve_proxqp))


def table(duration: float = 4.0) -> str:
    instances = [i for i in record_instances(duration) if i["z"] is not None]
    reference = [_clarabel(i, 1e-10) for i in instances]
    lines = [f"RTI's QP on {len(instances)} instances from a {duration:g} s figure-8 (ml-mpc, "
             "12 m/s crosswind): time per solve and distance from the reference",
             f"{'solver':<34}{'median ms':>10}{'p90 ms':>9}{'max |z - z_ref|':>17}"]
    loop = np.array([i["time"] for i in instances]) * 1e3
    diff = max(float(np.max(np.abs(i["z"] - r))) for i, r in zip(instances, reference))
    lines.append(f"{'OSQP in the loop (warm, updated)':<34}{np.median(loop):>10.3f}"
                 f"{np.percentile(loop, 90):>9.3f}{diff:>17.2e}")
    for name, fn in SOLVERS:
        try:
            times, worst = [], 0.0
            for inst, ref in zip(instances, reference):
                tic = time.perf_counter()
                z = fn(inst)
                times.append((time.perf_counter() - tic) * 1e3)
                worst = max(worst, float(np.max(np.abs(z - ref))))
        except ImportError as err:
            lines.append(f"{name:<34}  not installed ({err.name})")
            continue
        t = np.array(times)
        lines.append(f"{name:<34}{np.median(t):>10.3f}{np.percentile(t, 90):>9.3f}"
                     f"{worst:>17.2e}")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=4.0, help="flight length [s]")
    args = parser.parse_args(argv)
    print(table(args.duration))


if __name__ == "__main__":
    main()
