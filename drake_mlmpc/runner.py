"""The one runner: ``drake-mlmpc run figure8|landing|obstacles``, campaigns and benchmarks.

:func:`fly` builds a configuration of the registry (:mod:`drake_mlmpc.configurations`)
for a scenario, simulates it and scores it. An experiment is a list of scenarios flown
by each requested configuration (:func:`run_experiment`); the results go to a table on
stdout, optionally to JSON (a stable schema, see :data:`JSON_SCHEMA`), PNG plots and a
standalone Meshcat HTML replay.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, replace
from typing import Dict, List, Optional, Sequence

import numpy as np

from .configurations import get as get_configuration
from .configurations import names as configuration_names
from .scenarios import Scenario, figure8, landing_on, obstacle_course
from .simulation import RunResult, simulate

#: Identifier of the JSON layout written by :func:`results_json`; bump on any change.
JSON_SCHEMA = "drake-mlmpc/run/2"
#: The keys every run carries in the JSON (landing and obstacle runs add their own, and
#: a configuration whose planner claims a tube adds ``tube_violation_fraction``).
RUN_KEYS = ("configuration", "scenario", "rmse", "max_error", "final_error",
            "solve_time_median_ms", "solve_time_p90_ms", "fallbacks", "solves",
            "realtime_factor", "overruns", "saturated_samples", "skipped_estimator_updates")
EXPERIMENTS = ("figure8", "landing", "obstacles")


def experiment_scenarios(name: str, backend: str = "ipopt",
                         duration: Optional[float] = None) -> List[Scenario]:
    """The scenarios of an experiment, with the planner back end set."""
    if name == "figure8":
        scenarios = [figure8(12.0, duration=16.0)]
    elif name == "landing":
        scenarios = [landing_on("ground"), landing_on("platform")]
    elif name == "obstacles":
        scenarios = [obstacle_course(12.0)]
    else:
        raise ValueError(f"unknown experiment {name!r}; choose from {EXPERIMENTS}")
    return [with_backend(s, backend, duration) for s in scenarios]


def with_backend(scenario: Scenario, backend: str, duration: Optional[float] = None) -> Scenario:
    """``scenario`` with the planner back end set (RTI re-plans at 50 Hz) and, if given,
    the flight time."""
    mpc = replace(scenario.mpc, backend=backend)
    if backend == "rti":
        mpc = replace(mpc, period=0.02)
    return replace(scenario, mpc=mpc, duration=duration or scenario.duration)


@dataclass(frozen=True)
class Run:
    """One flight: the configuration's name, the scenario, what the simulation produced
    and the numbers :func:`run_metrics` scored it with."""

    configuration: str
    scenario: Scenario
    result: RunResult
    metrics: Dict[str, float]


def load_artefacts(model: Optional[str] = None, metric_file: Optional[str] = None,
                   basis=None, metric=None):
    """(basis, metric): the given ``basis`` and ``metric`` objects, else read from the
    files ``model`` and ``metric_file`` (None: the shipped ones); a file that cannot be
    used raises ModelFileError or MetricFileError naming it."""
    from .ccm import load_metric
    from .learning import load_model
    return (load_model(model) if basis is None else basis,
            load_metric(metric_file) if metric is None else metric)


def build(configuration: str, scenario: Scenario, meshcat=None, basis=None, metric=None,
          disturbance=None):
    """The diagram of the registered ``configuration`` (e.g. "nominal", "ml-cbac",
    "ml-mpc") for ``scenario``; ``disturbance``: a callable scenario -> LeafSystem in place
    of the built-in disturbance source."""
    return get_configuration(configuration).build(scenario, meshcat=meshcat, basis=basis,
                                                  metric=metric, disturbance=disturbance)


def fly(configuration: str, scenario: Scenario, basis=None, metric=None, meshcat=None,
        disturbance=None, progress: bool = False) -> Run:
    """Builds ``configuration`` for ``scenario``, simulates it (recording into ``meshcat``
    if given) and scores it (:func:`run_metrics`, with the planner's tube)."""
    built = build(configuration, scenario, meshcat, basis, metric, disturbance)
    result = simulate(built, meshcat=meshcat, progress=progress)
    return Run(configuration, scenario, result,
               run_metrics(result, scenario, built.tube, getattr(built, "tubes", None)))


def run_metrics(result: RunResult, scenario: Scenario, tube=None,
                tubes: Optional[Dict[str, object]] = None) -> Dict[str, object]:
    """The numbers reported for one run; with the planner's ``tube``, also the fraction of
    samples where the position error to the plan, |p - p_d|, left the tube e_bar(tau)
    at the time tau since the last replan.

    With a logged ``plan_positions`` signal: ``plan_errors``, the run's largest error m_k
    of every knot k = 0..N (:func:`~drake_mlmpc.conformal.run_plan_errors`, the tube's
    calibration data; ``plan_errors_cov`` the same per unit sigma_F when a tube knows phi),
    and for every tube in ``tubes`` (name -> tube): ``{name}_tube_exceeded`` (1 if any
    error of the run left it) and ``{name}_tube_width`` (its mean radius at the horizon's
    end [m])."""
    err = np.linalg.norm(result.states[:, 0:3] - result.references[:, 0:3], axis=1)
    last = result.times >= result.times[-1] - 1.0
    ms = 1000 * np.asarray(result.solve_times)
    m = {"rmse": result.rmse, "max_error": result.max_error,
         "final_error": float(np.mean(err[last])),
         "solve_time_median_ms": float(np.median(ms)) if len(ms) else float("nan"),
         "solve_time_p90_ms": float(np.percentile(ms, 90)) if len(ms) else float("nan"),
         "fallbacks": int(result.failures), "solves": int(result.solves),
         "realtime_factor": float(result.realtime_factor)}
    for name in ("overruns", "skipped_estimator_updates", "saturated_samples"):
        if name in result.counters:
            m[name] = int(result.counters[name])
    if scenario.is_landing:
        motion = scenario.reference
        dz = result.states[:, 2] - result.references[:, 2]
        m["final_height_error"] = float(np.mean(np.abs(dz[last])))
        t_touch = (motion.start_height - motion.final_height) / max(motion.descent_rate, 1e-9)
        k = min(int(np.searchsorted(result.times, t_touch)), len(result.times) - 1)
        surface_vz = motion.surface(result.times[k])[0, 5]
        m["touchdown_vertical_speed"] = float(result.states[k, 5] - surface_vz)
    goal = getattr(scenario.reference, "goal", None)
    if goal is not None:  # a transit: the first time within 0.1 m of the goal [s]
        near = np.linalg.norm(result.states[:, 0:3] - np.asarray(goal), axis=1) < 0.1
        m["time_to_goal"] = float(result.times[np.argmax(near)]) if near.any() else float("nan")
    if scenario.obstacles:
        for i, o in enumerate(scenario.obstacles):
            m[f"min_clearance_{i}"] = float(o.clearance(result.states[:, 0:3]).min())
    if tube is not None and "desired_state" in result.signals:
        h = int(round(np.sqrt(result.signals["covariance"].shape[1])))
        tau = np.mod(result.times, scenario.mpc.period)
        radius = np.array([tube(np.array([t]), a, P.reshape(h, h))[0] for t, a, P in zip(
            tau, result.signals["adaptation"], result.signals["covariance"])])
        off = np.linalg.norm(result.states[:, 0:3] - result.signals["desired_state"][:, 0:3], axis=1)
        m["tube_violation_fraction"] = float(np.mean(off > radius))
    if "plan_positions" in result.signals and "desired_state" in result.signals:
        m.update(plan_error_metrics(result, scenario, tubes or {}))
        if tubes:
            m["tube"] = next((name for name, t in tubes.items() if t is tube),
                             "none" if tube is None else "other")
    return m


def plan_error_metrics(result: RunResult, scenario: Scenario,
                       tubes: Dict[str, object]) -> Dict[str, object]:
    """The tube metrics of :func:`run_metrics` (see there)."""
    from .conformal import WARMUP, force_std, format_errors, scored_errors
    sig = result.signals
    dt, period = scenario.mpc.time_step, scenario.mpc.period
    scored = scored_errors(result.times, result.states[:, 0:3], sig["desired_state"],
                           sig["plan_positions"], dt)
    out: Dict[str, object] = {"plan_errors": format_errors(scored.largest())}
    if "covariance" not in sig or "adaptation" not in sig:
        return out
    late = result.times >= WARMUP - 1e-9
    h = int(round(np.sqrt(sig["covariance"].shape[1])))
    Ps, a_hats = sig["covariance"][late].reshape(-1, h, h), sig["adaptation"][late]
    phi = next((t.phi_hover for t in tubes.values()
                if getattr(t, "phi_hover", None) is not None), None)
    if phi is not None:
        sigma = np.array([force_std(phi, P) for P in Ps])
        out["plan_errors_cov"] = format_errors(scored.largest(sigma))
    at_start = np.clip(np.searchsorted(scored.times, scored.starts - 1e-9), 0,
                       len(scored.times) - 1)
    offsets = dt * np.arange(scored.errors.shape[1])
    tau = np.mod(scored.times, period)
    errors = scored.errors[:, 1:]
    for name, t in tubes.items():
        radii = np.array([t(offsets, a_hats[i], Ps[i]) for i in at_start]
                         ).reshape(len(at_start), len(offsets))
        beyond = bool(np.any((errors > radii[:, 1:]) & np.isfinite(errors)))
        r0 = np.array([t(np.array([tt]), a, P)[0] for tt, a, P in zip(tau, a_hats, Ps)])
        beyond = beyond or bool(np.any(scored.within > r0))
        out[f"{name}_tube_exceeded"] = int(beyond)
        out[f"{name}_tube_width"] = float(np.mean(radii[:, -1])) if len(radii) else float("nan")
    return out


def run_experiment(name: str, configurations: Optional[Sequence[str]] = None,
                   backend: str = "ipopt", html: Optional[str] = None,
                   plots: Optional[str] = None, progress: bool = True,
                   duration: Optional[float] = None,
                   scenarios: Optional[Sequence[Scenario]] = None, basis=None, metric=None,
                   disturbance=None) -> List[Run]:
    """Flies every scenario of ``name`` with every configuration (default: all registered),
    with the same learned model and metric throughout, as in the paper (``basis``,
    ``metric``; None: the shipped ones). ``html``: write the replay of the last
    configuration's first scenario there; ``plots``: a folder for the PNGs.
    ``scenarios``: fly these (e.g. from a scenario file) instead of the experiment's,
    with ``backend`` applied; ``disturbance``: as in :func:`build`."""
    configurations = configuration_names() if configurations is None else tuple(configurations)
    for c in configurations:
        get_configuration(c)  # an unknown name fails before any flight
    basis, metric = load_artefacts(basis=basis, metric=metric)
    if scenarios is None:
        scenarios = experiment_scenarios(name, backend, duration)
    else:
        scenarios = [with_backend(s, backend, duration) for s in scenarios]
    meshcat = None
    if html is not None:
        from pydrake.geometry import Meshcat
        meshcat = Meshcat()
    runs = []
    for si, scenario in enumerate(scenarios):
        for ci, config in enumerate(configurations):
            record = meshcat is not None and si == 0 and ci == len(configurations) - 1
            named = replace(scenario, name=f"{config}:{scenario.name}")
            run = fly(config, named, basis, metric, meshcat if record else None, disturbance,
                      progress)
            runs.append(replace(run, scenario=scenario))
            if record:
                meshcat.Delete("/drake/mlmpc/plan")
                os.makedirs(os.path.dirname(os.path.abspath(html)), exist_ok=True)
                with open(html, "w") as f:
                    f.write(meshcat.StaticHtml())
    if plots is not None:
        write_plots(runs, plots, name)
    return runs


def results_json(runs: List[Run], experiment: str, backend: str) -> dict:
    """The results in the stable layout of :data:`JSON_SCHEMA`."""
    return {"schema": JSON_SCHEMA, "experiment": experiment, "backend": backend,
            "runs": [{"configuration": r.configuration, "scenario": r.scenario.name,
                      **{k: (None if isinstance(v, float) and not np.isfinite(v) else v)
                         for k, v in r.metrics.items()}} for r in runs]}


def format_table(runs: List[Run]) -> str:
    extra = sorted({k for r in runs for k, v in r.metrics.items()
                    if isinstance(v, (int, float, np.number))} - set(RUN_KEYS))
    head = (f"{'configuration':<14}{'scenario':<20}{'RMSE m':>9}{'max m':>8}{'final m':>9}"
            f"{'solve med ms':>13}{'p90 ms':>8}{'fallbacks':>10}{'overruns':>9}{'saturated':>10}"
            f"{'RTF':>6}")
    head += "".join(f"{k:>26}" for k in extra)
    lines = [head]
    for r in runs:
        m = r.metrics
        line = (f"{r.configuration:<14}{r.scenario.name:<20}{m['rmse']:>9.4f}{m['max_error']:>8.3f}"
                f"{m['final_error']:>9.4f}{m['solve_time_median_ms']:>13.1f}"
                f"{m['solve_time_p90_ms']:>8.1f}{m['fallbacks']:>10d}{m['overruns']:>9d}"
                f"{m['saturated_samples']:>10d}{m['realtime_factor']:>6.2f}")
        line += "".join(f"{m.get(k, float('nan')):>26.4f}" for k in extra)
        lines.append(line)
    return "\n".join(lines)


def write_plots(runs: List[Run], folder: str, experiment: str) -> List[str]:
    """trajectory vs reference, position error over time, a_hat over time (one PNG each)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(folder, exist_ok=True)
    paths = []
    fig, ax = plt.subplots(figsize=(7, 5))
    vertical = experiment != "obstacles"
    i, j = (0, 2) if vertical else (0, 1)
    seen = set()
    for r in runs:
        if r.scenario.name not in seen:
            ax.plot(r.result.references[:, i], r.result.references[:, j], "k--", lw=1)
            seen.add(r.scenario.name)
        ax.plot(r.result.states[:, i], r.result.states[:, j], color=colour(r.configuration),
                label=f"{r.configuration}:{r.scenario.name} (RMSE {r.metrics['rmse']:.3f} m)")
    for o in (runs[0].scenario.obstacles if runs else ()):
        ax.add_patch(plt.Circle((o.centre[i], o.centre[j]), o.radius, color="r", alpha=0.3))
    ax.set(xlabel="x [m]", ylabel="z [m]" if vertical else "y [m]",
           title=f"{experiment}: trajectory against the reference (dashed)")
    ax.set_aspect("equal", adjustable="datalim")
    paths.append(_save(fig, ax, folder, f"{experiment}_trajectory.png"))
    for kind, ylabel, title in (("error", "|p - p_r| [m]", "position error"),
                                ("adaptation", "|a_hat|", "online adaptation")):
        fig, ax = plt.subplots(figsize=(8, 4))
        for r in runs:
            if kind == "error":
                y = np.linalg.norm(r.result.states[:, 0:3] - r.result.references[:, 0:3], axis=1)
            else:
                a = r.result.signals.get("adaptation")
                if a is None:
                    continue
                y = np.linalg.norm(a, axis=1)
            ax.plot(r.result.times, y, color=colour(r.configuration),
                    label=f"{r.configuration}:{r.scenario.name}")
        ax.set(xlabel="t [s]", ylabel=ylabel, title=f"{experiment}: {title}")
        paths.append(_save(fig, ax, folder, f"{experiment}_{kind}.png"))
    return paths


def colour(configuration: str) -> str:
    """The configuration's colour in every plot: its place in the registry."""
    names = configuration_names()
    return f"C{names.index(configuration) % 10}" if configuration in names else "k"


def _save(fig, ax, folder: str, name: str) -> str:
    import matplotlib.pyplot as plt
    ax.grid(True, alpha=0.3)
    if ax.get_lines():
        ax.legend(fontsize=7)
    path = os.path.join(folder, name)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def write_json(runs: List[Run], path: str, experiment: str, backend: str) -> None:
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as f:
        json.dump(results_json(runs, experiment, backend), f, indent=2, sort_keys=True)
