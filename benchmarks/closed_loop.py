"""Closed-loop speed: real-time factors per configuration, the integration error, the time split.

    python benchmarks/closed_loop.py [--duration 16] [--no-integration] [--no-split]

1. Real-time factor (simulated time / wall time) of the 16 s figure-8 in the 12 m/s
   crosswind for each configuration and back end, flown twice in one run: with the
   project's settings (fixed-step RK2 at 10 ms, the QP handed to OSQP in its own form)
   and with the former ones (Drake's error-controlled RK3 at 1e-4 accuracy with 10 ms
   steps at most, the QP through Drake's OsqpSolver). The code's other speed-ups
   (cheaper single-state kinematics, phi shared by the CBAC and the estimator, immutable
   planner state) apply to both columns. RMSE of both, and their difference. The last
   row flies the RTI with its QP condensed (``MpcParams.qp = "condensed"``).
2. The integration error: the full method with RTI on the figure-8 and the whole-force
   ML-CBAC with Ipopt on the ground landing, each flown with a tight reference integrator
   (RK3, accuracy 1e-8, steps <= 2 ms) and with each candidate; the largest deviation of
   position and attitude from the reference flight, the change of the RMSE and of the
   final error (the last second's mean), and the number of derivative evaluations.
3. Where the wall time of the full method with RTI goes: wall time per system (each
   system's callbacks timed, the time of the systems it evaluates included), and the
   time to build its diagram, which a campaign pays per run.
"""

import argparse
import logging
import time
from dataclasses import replace

import numpy as np
from pydrake.systems.analysis import Simulator

from drake_mlmpc.model.params import IDEAL_VEHICLE, IntegratorParams
from drake_mlmpc.flight.artefacts import load_artefacts
from drake_mlmpc.flight.runner import build, fly
from drake_mlmpc.scenario.scenario import figure8
from drake_mlmpc.flight.simulation import configure_integrator

#: The integrator of releases up to 0.3: error-controlled RK3, 10 ms steps at most.
FORMER_INTEGRATOR = IntegratorParams("runge_kutta3", 0.01, False, 1e-4)
CASES = (("nominal", "ipopt", 0.2), ("ml-cbac", "ipopt", 0.2), ("ml-mpc", "ipopt", 0.2),
         ("ml-mpc", "sqp", 0.2), ("ml-mpc", "sqp", 0.02), ("ml-mpc", "rti", 0.02),
         ("ml-mpc", "rti", 0.02, "condensed"))


def scenario_for(backend: str, period: float, duration: float, integrator=None, qp="osqp"):
    sc = figure8(12.0, duration=duration)
    # The ideal vehicle, the one the recorded timings (and the peers) fly.
    sc = replace(sc, mpc=replace(sc.mpc, backend=backend, period=period, qp=qp),
                 vehicle=IDEAL_VEHICLE)
    return sc if integrator is None else replace(sc, integrator=integrator)


def realtime_factors(duration: float, basis, metric):
    lines = [f"Closed loop, figure-8 ({duration:g} s) in the 12 m/s crosswind: real-time factor "
             "(simulated / wall time)",
             f"{'configuration':<24}{'RTF':>7}{'former':>8}{'ratio':>7}{'RMSE m':>10}"
             f"{'former':>10}{'|diff| m':>10}{'solve ms':>10}"]
    print("\n".join(lines), flush=True)
    for config, backend, period, *qp in CASES:
        qp = qp[0] if qp else "osqp"
        now = fly(config, scenario_for(backend, period, duration, qp=qp), basis, metric).result
        former = fly(config, scenario_for(backend, period, duration, FORMER_INTEGRATOR,
                                          "drake" if backend != "ipopt" else "osqp"),
                     basis, metric).result
        name = f"{config}/{backend}@{1 / period:g}Hz" + ("" if qp == "osqp" else f" {qp}")
        lines.append(f"{name:<24}{now.realtime_factor:>7.2f}{former.realtime_factor:>8.2f}"
                     f"{now.realtime_factor / former.realtime_factor:>7.2f}{now.rmse:>10.5f}"
                     f"{former.rmse:>10.5f}{abs(now.rmse - former.rmse):>10.1e}"
                     f"{1000 * np.median(now.solve_times):>10.2f}")
        print(lines[-1], flush=True)
    lines.append("former: error-controlled RK3 (1e-4) and, for SQP/RTI, the QP through Drake's "
                 "OsqpSolver")
    print(lines[-1])
    return lines


def _flight(scenario, basis, metric, config="ml-mpc"):
    built = build(config, scenario, None, basis, metric)
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    plant = built.system("plant")
    plant.set_initial_state(plant.GetMyMutableContextFromRoot(context), scenario.start_state())
    configure_integrator(simulator, scenario.integrator)
    start = time.perf_counter()
    simulator.Initialize()
    simulator.AdvanceTo(scenario.duration)
    wall = time.perf_counter() - start
    X = built.state_logger.FindLog(context).data().T
    R = built.reference_logger.FindLog(context).data().T
    n = min(len(X), len(R))
    err = np.linalg.norm(X[:n, :3] - R[:n, :3], axis=1)
    rmse = float(np.sqrt(np.mean(err ** 2)))
    times = built.state_logger.FindLog(context).sample_times()[:n]
    final = float(np.mean(err[times >= times[-1] - 1.0]))
    evaluations = simulator.get_integrator().get_num_derivative_evaluations()
    return X[:n], rmse, final, wall, evaluations


def integration_error(duration: float, basis, metric):
    """The flights of each integrator against a tight reference: the figure-8 (full method,
    RTI) and the landing on the ground (whole-force ML-CBAC, Ipopt at 5 Hz)."""
    from drake_mlmpc.scenario.experiments import experiment_scenarios
    cases = (("figure-8, full method, RTI at 50 Hz", "ml-mpc",
              scenario_for("rti", 0.02, duration)),
             ("landing on the ground, ml-cbac, Ipopt at 5 Hz", "ml-cbac",
              replace(experiment_scenarios("landing", "ipopt")[0], vehicle=IDEAL_VEHICLE)))
    reference = IntegratorParams("runge_kutta3", 0.002, False, 1e-8)
    lines = []
    for title, config, base in cases:
        X_ref, rmse_ref, final_ref, _, n_ref = _flight(replace(base, integrator=reference),
                                                       basis, metric, config)
        lines += ["", f"Integration error, {title}, {base.duration:g} s, against RK3 at 1e-8 "
                  f"with steps <= 2 ms ({n_ref} evaluations, RMSE {rmse_ref:.5f} m, final "
                  f"error {final_ref:.5f} m)",
                  f"{'integrator':<34}{'max |dp| m':>11}{'max |deta| rad':>15}{'dRMSE m':>10}"
                  f"{'dfinal m':>10}{'evals':>7}{'wall s':>8}"]
        print("\n".join(lines[-3:]), flush=True)
        for label, integrator in (("RK3 error-controlled 1e-4 (former)", FORMER_INTEGRATOR),
                                  ("RK2 fixed 10 ms (default)", IntegratorParams()),
                                  ("RK3 fixed 10 ms", IntegratorParams("runge_kutta3", 0.01, True)),
                                  ("RK2 fixed 5 ms", IntegratorParams("runge_kutta2", 0.005, True))):
            X, rmse, final, wall, n = _flight(replace(base, integrator=integrator), basis,
                                              metric, config)
            m = min(len(X), len(X_ref))
            dp = np.max(np.linalg.norm(X[:m, 0:3] - X_ref[:m, 0:3], axis=1))
            deta = np.max(np.abs(X[:m, 6:9] - X_ref[:m, 6:9]))
            lines.append(f"{label:<34}{dp:>11.1e}{deta:>15.1e}{rmse - rmse_ref:>10.1e}"
                         f"{final - final_ref:>10.1e}{n:>7d}{wall:>8.2f}")
            print(lines[-1], flush=True)
    return lines


def time_split(duration: float, basis, metric):
    """Wall time in each system's callbacks (inclusive of what they evaluate) for the full
    method with RTI, by wrapping the callbacks with timers for one flight."""
    from drake_mlmpc.systems import attitude, cbac, disturbance, estimator, mpc, plant, references
    timed = [(plant.QuadrotorPlant, "DoCalcTimeDerivatives", "plant derivatives (all below)"),
             (attitude.GeometricAttitudeController, "_calc_result", "attitude loop"),
             (disturbance.WindGroundEffectSource, "_calc_force", "disturbance source"),
             (mpc.NominalMpc, "_replan", "planner: re-plan (solve included)"),
             (estimator.AdaptiveEstimator, "_update", "estimator update (100 Hz)"),
             (estimator.AdaptiveEstimator, "_calc_force", "estimator: logged phi a_hat"),
             (cbac.Cbac, "_update", "CBAC (100 Hz)"),
             (references.ReferenceSource, "_calc_reference", "reference (100 Hz log)"),
             (references.ReferenceSource, "_calc_horizon", "reference horizon (50 Hz)"),
             (mpc.NominalMpc, "_calc_desired_state", "planner: desired state")]
    totals, originals = {}, []

    def wrapped(f, label):
        def call(self, *args):
            start = time.perf_counter()
            try:
                return f(self, *args)
            finally:
                entry = totals.setdefault(label, [0.0, 0])
                entry[0] += time.perf_counter() - start
                entry[1] += 1
        return call

    for cls, name, label in timed:
        originals.append((cls, name, getattr(cls, name)))
        setattr(cls, name, wrapped(getattr(cls, name), label))
    solve = []
    try:
        run = fly("ml-mpc", scenario_for("rti", 0.02, duration), basis, metric).result
        solve = run.solve_times
    finally:
        for cls, name, f in originals:
            setattr(cls, name, f)
    lines = ["", f"Where the wall time goes: full method, RTI at 50 Hz, {duration:g} s "
             f"(timed flight: {run.wall_time:.2f} s wall, RTF {run.realtime_factor:.2f})",
             f"{'callback':<40}{'s':>7}{'calls':>7}{'us/call':>9}{'% wall':>8}"]
    for label, (t, n) in sorted(totals.items(), key=lambda kv: -kv[1][0]):
        lines.append(f"{label:<40}{t:>7.3f}{n:>7d}{1e6 * t / n:>9.1f}"
                     f"{100 * t / run.wall_time:>8.1f}")
    lines.append(f"{'of which the QP solves (RTI)':<40}{np.sum(solve):>7.3f}{len(solve):>7d}"
                 f"{1e6 * np.mean(solve):>9.1f}{100 * np.sum(solve) / run.wall_time:>8.1f}")
    lines.append("The attitude loop and disturbance source run inside the plant's derivatives "
                 "and again at the 100 Hz events.")
    scenario = scenario_for("rti", 0.02, duration)
    start = time.perf_counter()
    for _ in range(10):
        build("ml-mpc", scenario, None, basis, metric)
    per_build = (time.perf_counter() - start) / 10
    lines.append(f"Building the diagram (what a campaign does per run): {1000 * per_build:.1f} ms, "
                 f"{100 * per_build / run.wall_time:.2f} % of this flight's wall time.")
    print("\n".join(lines), flush=True)
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=16.0, help="figure-8 length [s]")
    parser.add_argument("--no-integration", action="store_true")
    parser.add_argument("--no-split", action="store_true")
    args = parser.parse_args(argv)
    logging.getLogger("drake").setLevel(logging.ERROR)
    basis, metric = load_artefacts()
    lines = realtime_factors(args.duration, basis, metric)
    if not args.no_integration:
        lines += integration_error(args.duration, basis, metric)
    if not args.no_split:
        lines += time_split(args.duration, basis, metric)
    return lines


if __name__ == "__main__":
    main()
