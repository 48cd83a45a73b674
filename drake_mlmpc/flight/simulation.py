"""Running a built diagram: Drake's Simulator over the scenario's flight, its logs gathered
into a :class:`RunResult` (scoring it is :func:`~drake_mlmpc.flight.metrics.run_metrics`'s)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import EventStatus

from ..diagrams.wiring import BuiltDiagram, as_viewer


@dataclass(frozen=True)
class RunResult:
    """What a simulation run produced.

    Fields:
        name: the scenario's name.
        times: (T,) log times [s].
        states: (T, 12) plant states.
        references: (T, 9) reference x_r(t).
        rmse: root-mean-square position error |p - p_r| over the run [m].
        max_error: largest position error [m].
        solves, failures: planner solve counts at the end of the run.
        solve_times: (S,) wall-clock time of each logged solve [s].
        wall_time: wall-clock time of the simulation [s].
        realtime_factor: simulated time / wall time [-].
        true_force: (T, 3) the true disturbance force [N] (the "disturbance" system's).
        estimate: (T, 3) the estimator's disturbance_estimate phi a_hat [N], when the
            diagram has an estimator.
        signals: data of the diagram's further named loggers, (T, n) each.
        signal_times: {name: (T_name,) sample times [s]} of each of ``signals`` (a
            logger at the planner's period has its own).
        solve_log: (S, 5) the planner's solver_stats
            (:data:`~drake_mlmpc.systems.mpc.SOLVER_STATS`) logged every re-planning
            period; solve_log_times: (S,) their times [s].
        disturbance_source: the class name of the diagram's "disturbance" system.
        counters: the fault counters at the end of the run: "fallbacks" (failed or
            injected-failure solves, the previous plan flown), "overruns" (re-planning
            instants skipped while a delayed solve was in flight),
            "skipped_estimator_updates" (non-finite samples; absent without an
            estimator) and "saturated_samples" (100 Hz samples with the attitude
            loop's output clipped to the actuator limits).
    """

    name: str
    times: np.ndarray
    states: np.ndarray
    references: np.ndarray
    rmse: float
    max_error: float
    solves: int
    failures: int
    solve_times: np.ndarray
    wall_time: float
    realtime_factor: float
    true_force: Optional[np.ndarray] = None
    estimate: Optional[np.ndarray] = None
    signals: dict = field(default_factory=dict)
    counters: dict = field(default_factory=dict)
    signal_times: dict = field(default_factory=dict)
    solve_log: Optional[np.ndarray] = None
    solve_log_times: Optional[np.ndarray] = None
    disturbance_source: str = ""


def _progress_monitor(bar):
    def monitor(context):
        bar.set(round(context.get_time(), 2))
        return EventStatus.Succeeded()
    return monitor


def position_rmse(states: np.ndarray, references: np.ndarray) -> float:
    """sqrt(mean_k |p_k - p_r,k|^2) [m] over logged samples."""
    err = np.asarray(states)[:, 0:3] - np.asarray(references)[:, 0:3]
    return float(np.sqrt(np.mean(np.sum(err * err, axis=1))))


def simulate(built: BuiltDiagram, duration: float | None = None, meshcat=None,
             progress: bool = False, label: Optional[str] = None) -> RunResult:
    """Simulates ``built`` from the scenario's start state; with ``meshcat``, records
    the run (a Meshcat, or a :class:`~drake_mlmpc.diagrams.Viewer`'s) so that it can be
    saved with ``meshcat.StaticHtml()``; with ``progress``,
    draws a progress bar over simulated time on stderr (when it is a terminal), labelled
    ``label`` (default: the scenario's name)."""
    scenario = built.scenario
    duration = scenario.duration if duration is None else duration
    viewer = as_viewer(meshcat)
    meshcat = viewer.meshcat if viewer is not None else None
    diagram = built.diagram
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant = built.system("plant")
    plant.set_initial_state(plant.GetMyMutableContextFromRoot(context), scenario.start_state())
    configure_integrator(simulator, scenario.integrator)
    if meshcat is not None:
        meshcat.StartRecording(set_visualizations_while_recording=False)
    bar = None
    if progress:
        from ..core.progress import Progress
        bar = Progress(duration, label or scenario.name, "s simulated", fractional=True)
        if bar.shown:
            simulator.set_monitor(_progress_monitor(bar))
    start = time.perf_counter()
    try:
        simulator.Initialize()
        simulator.AdvanceTo(duration)
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - start
    if meshcat is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()
    states = built.state_logger.FindLog(context)
    refs = built.reference_logger.FindLog(context)
    stats = built.stats_logger.FindLog(context) if built.stats_logger is not None else None
    X = states.data().T
    R = refs.data().T
    n = min(len(X), len(R))
    X, R = X[:n], R[:n]
    err = np.linalg.norm(X[:, 0:3] - R[:, 0:3], axis=1)
    S = stats.data().T if stats is not None else np.zeros((0, 5))
    final = _planner_state(built, context)
    extra = {}
    if built.force_logger is not None:
        extra["true_force"] = built.force_logger.FindLog(context).data().T[:n]
    if built.estimate_logger is not None:
        extra["estimate"] = built.estimate_logger.FindLog(context).data().T[:n]
    logs = {k: log.FindLog(context) for k, log in built.loggers.items()}
    extra["signals"] = {k: log.data().T[:n] for k, log in logs.items()}
    extra["signal_times"] = {k: log.sample_times()[:n] for k, log in logs.items()}
    extra["solve_log"] = S
    extra["solve_log_times"] = stats.sample_times() if stats is not None else np.zeros(0)
    extra["disturbance_source"] = type(built.system("disturbance")).__name__
    extra["counters"] = fault_counters(built, context)
    return RunResult(scenario.name, states.sample_times()[:n], X, R, position_rmse(X, R),
                     float(err.max()), final["solves"], final["failures"],
                     S[:, 2] if len(S) else np.zeros(0), wall, duration / wall, **extra)


def configure_integrator(simulator: Simulator, params) -> None:
    """Sets ``simulator``'s integrator from an :class:`~drake_mlmpc.model.params.IntegratorParams`."""
    integrator = ResetIntegratorFromFlags(simulator, params.scheme, params.max_step)
    integrator.set_fixed_step_mode(params.fixed_step)
    if not params.fixed_step:
        integrator.set_target_accuracy(params.accuracy)


def _planner_state(built: BuiltDiagram, context) -> dict:
    """The planner's solves, failures and overruns at the end of a run (zeros for a diagram
    without a subsystem named "planner")."""
    if not built.diagram.HasSubsystemNamed("planner"):
        return {"solves": 0, "failures": 0, "overruns": 0}
    planner = built.system("planner")
    state = planner.planner_state(planner.GetMyContextFromRoot(context))
    return {"solves": state.solves, "failures": state.failures, "overruns": state.overruns}


def fault_counters(built: BuiltDiagram, context) -> dict:
    """The fault counters (see :class:`RunResult`) of ``built`` in the root ``context``."""
    state = _planner_state(built, context)
    counters = {"fallbacks": int(state["failures"]), "overruns": int(state["overruns"])}
    diagram = built.diagram
    if diagram.HasSubsystemNamed("estimator"):
        est = built.system("estimator")
        counters["skipped_estimator_updates"] = int(est.GetOutputPort("skipped_updates").Eval(
            est.GetMyContextFromRoot(context))[0])
    if diagram.HasSubsystemNamed("saturation_counter"):
        sat = built.system("saturation_counter")
        counters["saturated_samples"] = int(sat.GetOutputPort("count").Eval(
            sat.GetMyContextFromRoot(context))[0])
    return counters
