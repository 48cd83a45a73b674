"""The planner's QP, solved by OSQP as the planner does and by other solvers, on the same
instances, side by side in one run.

    python benchmarks/qp_solvers.py [--duration 4]

The instances are the QPs the planner actually solved, in three flights of ml-mpc in the
12 m/s crosswind: RTI at 50 Hz on the figure-8, RTI at 50 Hz on the pillar course (where
the obstacle rows bind), and the converged SQP at 5 Hz on the figure-8 (up to five QPs a
solve). Every QP handed to OSQP is recorded (P, q, A, l, u, the warm start, and the
calls that set it up). Each is then solved again by

* the condensed QP (``MpcParams.qp = "condensed"``: the states eliminated, DAQP's dual
  active set on the 80 inputs), replayed from the recorded calls in order, as in the loop,
  its condensing included in its time;
* OSQP set up afresh (what a solver pays when it cannot keep its factorisation), Clarabel
  (interior point), PIQP (proximal interior point) and ProxQP (proxsuite, sparse), each
  from scratch at its default tolerances;

plus Clarabel at 1e-10 as the reference the solutions are compared with: the distance
from its solution, the cost above its cost (the largest over the instances; negative:
every solve found a lower cost than the reference did) and the largest constraint
violation. The in-loop
OSQP time (warm-started, matrices updated in place) is the planner's own; "polished" is
the share of its solves where polishing found the active set (the others stop at OSQP's
1e-4 tolerance). The table gives the median and 90th-percentile time per solve. piqp and proxsuite are
not dependencies: a solver that is not installed is left out and said so.
"""

import argparse
import time
from dataclasses import replace

import numpy as np
import scipy.sparse as sp

#: The QP's set-up calls the recording keeps, in the order the SQP makes them.
SETUP_CALLS = ("set_cost", "set_initial_state", "set_terminal_box", "set_dynamics",
               "set_obstacles")


def flights(duration: float):
    """(title, config, scenario) of the three recorded flights."""
    from drake_mlmpc.scenario.experiments import experiment_scenarios
    from drake_mlmpc.scenario.scenario import figure8
    sc = figure8(12.0, duration=duration)
    pillar = experiment_scenarios("binding", "rti")[0]
    return (("RTI 50 Hz, figure-8", replace(sc, mpc=replace(sc.mpc, backend="rti",
                                                           period=0.02))),
            ("RTI 50 Hz, pillar course", replace(pillar, duration=min(pillar.duration,
                                                                     duration))),
            ("SQP 5 Hz, figure-8", replace(sc, mpc=replace(sc.mpc, backend="sqp",
                                                          period=0.2))))


def record_instances(duration: float, scenario=None):
    """The QPs (dicts of P, q, A, l, u, guess, the set-up calls, the in-loop solution, time
    and polish status) of one ml-mpc flight (the figure-8 with RTI by default) flown on
    OSQP (``qp="osqp"``, whatever the scenario's QP), and the (description, weights) the
    planner's QP was built with."""
    from drake_mlmpc.planner import sqp
    from drake_mlmpc.flight.artefacts import load_artefacts
    from drake_mlmpc.flight.runner import fly
    if scenario is None:
        scenario = flights(duration)[0][1]
    scenario = replace(scenario, mpc=replace(scenario.mpc, qp="osqp"))
    instances, calls, built = [], {}, []
    originals = {name: getattr(sqp.OsqpQp, name) for name in SETUP_CALLS + ("solve", "__init__")}

    def recording(name):
        def call(self, *args):
            calls[name] = [np.array(a, dtype=float) for a in args]
            return originals[name](self, *args)
        return call

    def init(self, description, weights, *args, **kwargs):
        built.append((description, np.array(weights, dtype=float)))
        calls.clear()
        return originals["__init__"](self, description, weights, *args, **kwargs)

    def solve(self, guess):
        P, q, A, l, u = self.matrices()
        tic = time.perf_counter()
        z, status = originals["solve"](self, guess)
        elapsed = time.perf_counter() - tic
        instances.append({"P": P, "q": q, "A": A, "l": l, "u": u,
                          "guess": np.array(guess, dtype=float), "z": z, "time": elapsed,
                          "calls": {k: [a.copy() for a in v] for k, v in calls.items()},
                          "polished": self.info.status_polish == 1})
        return z, status

    for name in SETUP_CALLS:
        setattr(sqp.OsqpQp, name, recording(name))
    sqp.OsqpQp.__init__, sqp.OsqpQp.solve = init, solve
    try:
        basis, metric = load_artefacts()
        fly("ml-mpc", scenario, basis, metric)
    finally:
        for name, f in originals.items():
            setattr(sqp.OsqpQp, name, f)
    return instances, built[-1]


def _finite(v, big=1e20):
    return np.clip(v, -big, big)


def solve_osqp(inst):
    import osqp
    from drake_mlmpc.planner.sqp import DEFAULT_OSQP_OPTIONS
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


def condensed_solver(built):
    """The condensed QP (``qp="condensed"``) built as the planner builds it."""
    from drake_mlmpc.planner.sqp import CondensedQp
    description, weights = built
    return CondensedQp(description, weights)


def solve_condensed(inst, qp):
    """Replays one instance's set-up calls on ``qp`` and solves it (condensing included)."""
    for name in SETUP_CALLS:
        if name in inst["calls"]:
            getattr(qp, name)(*inst["calls"][name])
    z, _ = qp.solve(inst["guess"])
    return z


SOLVERS = (("OSQP, set up afresh", solve_osqp), ("Clarabel", solve_clarabel),
           ("PIQP", solve_piqp), ("ProxQP (sparse)", solve_proxqp))


def _cost(inst, z):
    return float(0.5 * z @ (inst["P"] @ z) + inst["q"] @ z)


def _violation(inst, z):
    Az = inst["A"] @ z
    return float(max(np.max(inst["l"] - Az), np.max(Az - inst["u"]), 0.0))


def _row(name, times_ms, worst, gap, violation):
    t = np.asarray(times_ms)
    return (f"{name:<40}{np.median(t):>10.3f}{np.percentile(t, 90):>9.3f}{worst:>12.1e}"
            f"{gap:>12.1e}{violation:>11.1e}")


def flight_table(title: str, scenario, duration: float) -> list:
    recorded, built = record_instances(duration, scenario)
    instances = [i for i in recorded if i["z"] is not None]
    reference = [_clarabel(i, 1e-10) for i in instances]
    ref_cost = [_cost(i, r) for i, r in zip(instances, reference)]
    polished = sum(i["polished"] for i in instances)
    lines = ["", f"{title}: {len(instances)} QPs ({len(recorded) - len(instances)} failed in the "
             f"loop), {duration:g} s, ml-mpc, 12 m/s crosswind",
             f"{'solver':<40}{'median ms':>10}{'p90 ms':>9}{'|z - z_ref|':>12}"
             f"{'cost - ref':>12}{'violation':>11}"]

    def measure(name, solve, loop_times=None):
        times, worst, gap, violation = [], 0.0, -np.inf, 0.0
        for inst, ref, c in zip(instances, reference, ref_cost):
            tic = time.perf_counter()
            z = solve(inst)
            times.append((time.perf_counter() - tic) * 1e3)
            if z is None:
                worst = gap = violation = np.inf
                continue
            worst = max(worst, float(np.max(np.abs(z - ref))))
            gap = max(gap, _cost(inst, z) - c)
            violation = max(violation, _violation(inst, z))
        return _row(name, times if loop_times is None else loop_times, worst, gap, violation)

    # The in-loop row: the planner's own solutions and times.
    lines.append(measure(f"OSQP in the loop ({polished}/{len(instances)} polished)",
                         lambda inst: inst["z"], [1e3 * i["time"] for i in instances]))
    solvers = (("condensed, DAQP (qp=\"condensed\")",
                lambda inst, qp=condensed_solver(built): solve_condensed(inst, qp)),) + SOLVERS
    for name, fn in solvers:
        try:
            lines.append(measure(name, fn))
        except ImportError as err:
            lines.append(f"{name:<40}  not installed ({err.name})")
    return lines


def table(duration: float = 4.0) -> str:
    lines = ["The planner's QP, the same instances by each solver: time per solve and the "
             "largest distance from Clarabel at 1e-10"]
    for title, scenario in flights(duration):
        lines += flight_table(title, scenario, duration)
        print("\n".join(lines), flush=True)
        lines = []
    return ""


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=4.0, help="flight length [s]")
    args = parser.parse_args(argv)
    table(args.duration)


if __name__ == "__main__":
    main()
