"""Planner and closed-loop timing, printed as tables (``benchmarks/planner_benchmark.py``)."""

from __future__ import annotations

import os
import re
import time
from dataclasses import replace
from typing import Dict, List, Optional, Sequence

import numpy as np

from ..planner.backends import make_solver
from ..model.params import MpcParams, QuadrotorParams
from ..planner.problem import MpcProblem
from ..model.trajectories import Figure8
from ..scenario.scenario import figure8

#: Ipopt's own defaults for the options the project tunes, to measure what tuning buys.
UNTUNED_IPOPT_OPTIONS = (
    ("limited_memory_max_history", 6),
    ("mu_strategy", "monotone"),
    ("obj_scaling_factor", 1.0),
    ("nlp_scaling_method", "gradient-based"),
    ("spral_scaling", "matching"),
    ("spral_nemin", 32),
)


def planner_solve_times(mpc: MpcParams, params: QuadrotorParams = QuadrotorParams(),
                        duration: float = 16.0, trajectory=None, learned: bool = False,
                        backend: str = "ipopt",
                        count_iterations: bool = False) -> Dict[str, np.ndarray]:
    """Solves the planner along a trajectory as the closed loop would, warm-started.

    Every ``mpc.period`` the problem is solved from the state the previous plan
    predicts at that time (the first from the reference), with the reference
    sampled over the horizon. Returns solve times [s], successes, defects and the
    number of dynamics evaluations of each solve; with ``count_iterations`` (Ipopt
    only), also Ipopt's own iteration count, read from its output file (which slows
    the solves: time them in a pass without it).
    """
    trajectory = trajectory or Figure8()
    log = None
    if count_iterations and backend == "ipopt":
        import tempfile
        log = os.path.join(tempfile.mkdtemp(prefix="ipopt-"), "ipopt.txt")
        mpc = replace(mpc, ipopt_options=mpc.ipopt_options + (("output_file", log),
                                                                ("file_print_level", 3)))
    disturbance = None
    if learned:
        from ..learning import LearnedDisturbance, load_shipped_model
        basis = load_shipped_model()
        disturbance = LearnedDisturbance(basis, np.array(basis.a_init), np.zeros(6))
    mpc = replace(mpc, backend=backend)
    problem = MpcProblem(params, mpc, disturbance)
    solver = make_solver(problem, mpc)
    offsets = mpc.time_step * np.arange(mpc.horizon + 1)
    times, ok, defects, evaluations, iterations = [], [], [], [], []
    X = U = None
    x0 = trajectory.sample(0.0)[0]
    for t in np.arange(0.0, duration, mpc.period):
        reference = trajectory.sample(t + offsets)
        start = time.perf_counter()
        Xn, Un, info = solver.solve(x0, reference, X if X is not None else reference, U)
        times.append(time.perf_counter() - start)
        ok.append(info.success)
        defects.append(info.defect)
        evaluations.append(info.evaluations)
        if log is not None:
            with open(log) as f:
                found = re.findall(r"Number of Iterations\.*:\s*(\d+)", f.read())
            iterations.append(int(found[-1]) if found else -1)
        if Xn is None:
            continue
        shift = int(round(mpc.period / mpc.time_step))
        X = np.vstack([Xn[shift:], np.repeat(Xn[-1:], shift, axis=0)])
        U = np.vstack([Un[shift:], np.repeat(Un[-1:], shift, axis=0)])
        x0 = X[0]
    out = {"solve_time": np.array(times), "success": np.array(ok), "defect": np.array(defects),
           "evaluations": np.array(evaluations)}
    if log is not None:
        out["iterations"] = np.array(iterations)
    return out


def _row(name: str, r: Dict[str, np.ndarray], iterations: Optional[np.ndarray] = None) -> str:
    ms = 1000 * r["solve_time"]
    it = f"{np.mean(iterations):>10.1f}" if iterations is not None else f"{'-':>10}"
    return (f"{name:<44}{len(ms):>6d}{np.median(ms):>11.1f}{np.percentile(ms, 90):>9.1f}"
            f"{ms.max():>9.1f}{np.mean(r['evaluations']):>8.1f}{it}"
            f"{100 * np.mean(r['success']):>8.1f}")


def print_planner_benchmark(duration: float = 16.0, closed_loop: bool = True,
                            variants: Optional[Sequence] = None) -> List[str]:
    """Prints (and returns) the benchmark tables. "evals": dynamics evaluations per solve
    (iterations plus line-search trials); "Ipopt it": Ipopt's iterations per solve, from a
    second, untimed pass over the same instances."""
    if variants is None:
        variants = [("nominal, Ipopt, tuned options (default)", MpcParams(), False, "ipopt"),
                    ("nominal, Ipopt, untuned", MpcParams(ipopt_options=UNTUNED_IPOPT_OPTIONS),
                     False, "ipopt"),
                    ("ML (phi a in prediction), Ipopt", MpcParams(), True, "ipopt"),
                    ("ML, SQP (OSQP, converged)", MpcParams(), True, "sqp"),
                    ("ML, SQP real-time iteration", MpcParams(), True, "rti")]
    lines = ["Planner solve time, figure-8, horizon 20 x 0.1 s, re-planned every 0.2 s",
             f"{'configuration':<44}{'solves':>6}{'median ms':>11}{'p90 ms':>9}{'max ms':>9}"
             f"{'evals':>8}{'Ipopt it':>10}{'ok %':>8}"]
    print(lines[0])
    print(lines[1])
    for name, mpc, learned, backend in variants:
        r = planner_solve_times(mpc, duration=duration, learned=learned, backend=backend)
        iterations = None
        if backend == "ipopt":
            iterations = planner_solve_times(mpc, duration=duration, learned=learned,
                                             backend=backend, count_iterations=True)["iterations"]
        lines.append(_row(name, r, iterations))
        print(lines[-1], flush=True)
    if closed_loop:
        lines += ["", "Closed loop, figure-8 in the 12 m/s crosswind (simulated time / wall time)",
                  f"{'scenario':<28}{'sim s':>7}{'wall s':>8}{'RTF':>7}{'median solve ms':>17}"
                  f"{'p90 ms':>8}{'failed':>8}"]
        print("\n".join(lines[-3:]))
        from ..flight.artefacts import load_artefacts
        from ..flight.runner import fly
        basis, metric = load_artefacts()
        cases = [("nominal", "ipopt", 0.2), ("ml-cbac", "ipopt", 0.2), ("ml-mpc", "ipopt", 0.2),
                 ("ml-mpc", "sqp", 0.2), ("ml-mpc", "sqp", 0.02), ("ml-mpc", "rti", 0.02)]
        for config, backend, period in cases:
            sc = figure8(12.0, duration=duration)
            sc = replace(sc, name=f"{config}/{backend}@{1 / period:g}Hz",
                         mpc=replace(sc.mpc, backend=backend, period=period))
            r = fly(config, sc, basis, metric).result
            ms = 1000 * r.solve_times
            lines.append(f"{r.name:<28}{duration:>7.1f}{r.wall_time:>8.1f}{r.realtime_factor:>7.2f}"
                         f"{np.median(ms):>17.1f}{np.percentile(ms, 90):>8.1f}{r.failures:>8d}")
            print(lines[-1], flush=True)
    return lines


def _fresh(basis):
    """``basis`` with its recent evaluations forgotten, so that a timed call computes phi."""
    basis.forget_recent()
    return basis


def _best_time(fn, number: int = 2000, repeat: int = 5) -> float:
    import timeit
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def print_learning_benchmark(horizon: int = 20, train: bool = False) -> List[str]:
    """Times the numpy basis (phi, and phi with its Jacobian) over a planner horizon and,
    with ``train``, the default data set and DAIML training."""
    from ..learning import load_shipped_model
    basis = load_shipped_model()
    rng = np.random.default_rng(0)
    x = np.zeros((horizon, 9))
    x[:, 2] = rng.uniform(0.1, 1.5, horizon)
    x[:, 3:9] = rng.uniform(-0.5, 0.5, (horizon, 6))
    surface = np.zeros(6)
    lines = [f"Learned basis (numpy, {basis.h} columns, {len(basis.weights)} layers), "
             f"batch of {horizon} states",
             f"{'call':<40}{'time per call [ms]':>20}"]
    for name, fn in (("phi", lambda: basis.evaluate(x, surface)),
                     ("phi and d phi / dx", lambda: basis.evaluate_with_jacobian(x, surface)),
                     ("planner: phi a and d(phi a)/dx",
                      lambda: basis.force_and_jacobian(x, surface, basis.a_init)),
                     ("estimator: phi of one state", lambda: _fresh(basis).evaluate(x[:1],
                                                                                  surface))):
        lines.append(f"{name:<40}{1000 * _best_time(fn):>20.4f}")
    for line in lines:
        print(line, flush=True)
    if train:
        from ..flight.datagen import generate_dataset
        from ..learning.dataset import DatasetConfig
        from ..learning.training import TrainingConfig, train_daiml
        start = time.perf_counter()
        dataset = generate_dataset(DatasetConfig(), progress=False)
        gen = time.perf_counter() - start
        result = train_daiml(dataset, TrainingConfig(), progress=False)
        extra = ["", f"{'default D_meta generation [s]':<40}{gen:>20.1f}",
                 f"{'default DAIML training [s]':<40}{result.wall_time:>20.1f}"]
        for line in extra:
            print(line, flush=True)
        lines += extra
    return lines


def print_cbac_benchmark() -> List[str]:
    """Times one 100 Hz step of the Cbac control law and of the AdaptiveEstimator update
    (with the tracking term), with the shipped model and metric."""
    from ..ccm import load_shipped_metric
    from ..learning import load_shipped_model
    from ..model.params import QuadrotorParams
    from ..systems.cbac import Cbac
    from ..systems.estimator import AdaptiveEstimator
    params = QuadrotorParams()
    basis, metric = load_shipped_model(), load_shipped_metric()
    cbac = Cbac(metric, basis, params)
    est = AdaptiveEstimator(basis, params, metric=metric)
    x = np.zeros(12)
    x[2], x[3], x[6:9] = 1.0, 0.3, [0.05, -0.03, 0.1]
    x_d = x[:9] + 0.02
    u_d = np.array([params.hover_thrust, 0.0, 0.0, 0.0])
    surface = np.zeros(6)
    ctx = est.CreateDefaultContext()
    est.GetInputPort("state").FixValue(ctx, x)
    est.GetInputPort("thrust_torque").FixValue(ctx, np.array([params.hover_thrust, 0, 0, 0]))
    est.GetInputPort("desired_state").FixValue(ctx, x_d)
    # The estimator's periodic update, as Drake evaluates it. The first primes the
    # previous-velocity sample: later calls do full updates. Each timed call moves the
    # time by 1 ns, so that Drake's cache of the update is stale and it is recomputed.
    ctx.SetDiscreteState(est.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector(0).get_value())
    clock = [0.0]

    def update():
        clock[0] += 1e-9
        ctx.SetTime(clock[0])
        est.EvalUniquePeriodicDiscreteUpdate(ctx)
    # phi computed at every call (the basis would otherwise answer repeated inputs from its
    # recent evaluations; in the loop one of the two systems computes it, the other reads it).
    t_cbac = _best_time(lambda: (_fresh(basis), cbac.compute(x, x_d, u_d, basis.a_init, surface)),
                        number=1000)
    t_est = _best_time(lambda: (_fresh(basis), update()), number=1000)
    lines = ["CBAC at 100 Hz (shipped model and metric)",
             f"{'step':<40}{'time per call [ms]':>20}",
             f"{'Cbac control law (phi at x, x_d; M; K)':<40}{1000 * t_cbac:>20.4f}",
             f"{'AdaptiveEstimator update (+ tracking)':<40}{1000 * t_est:>20.4f}",
             f"{'together':<40}{1000 * (t_cbac + t_est):>20.4f}"]
    for line in lines:
        print(line, flush=True)
    return lines
